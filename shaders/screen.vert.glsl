#version 330 core
// A triangle covering the viewport, from gl_VertexID alone (no vertex buffer): for full-screen passes.
out vec2 screenSt;

void main() {
    vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    screenSt = corner;
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
