#version 330 core
// The display's gamma ramp over a copy of the finished frame: each channel byte looked up in the 256-entry
// ramp (gamma, then the overbright shift, clamped), as the engine's hardware gamma does.
in vec2 screenSt;

uniform sampler2D uFrame; // the frame, unit 0
uniform sampler2D uRamp;  // 256 × 1, unit 2

out vec4 fragmentColor;

float lookUp(float value) {
    return texelFetch(uRamp, ivec2(int(value * 255.0 + 0.5), 0), 0).r;
}

void main() {
    vec3 color = texture(uFrame, screenSt).rgb;
    fragmentColor = vec4(lookUp(color.r), lookUp(color.g), lookUp(color.b), 1.0);
}
