#version 330 core
// Flat shading: one normal per triangle (from its edges) and the dynamic light evaluated once, at the
// centroid; the result reaches the fragments through `flat` varyings, so each face has one colour.
#pragma include "lighting.glsl"

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

#define VERTEX_DATA_BLOCK in VertexData
#define VERTEX_DATA_NAME vertexIn[]
#pragma include "vertex_data.glsl"

#define VERTEX_DATA_BLOCK out VertexData
#define VERTEX_DATA_NAME vertexOut
#pragma include "vertex_data.glsl"

void main() {
    vec3 p0 = vertexIn[0].worldPosition;
    vec3 p1 = vertexIn[1].worldPosition;
    vec3 p2 = vertexIn[2].worldPosition;
    vec3 vertexNormals = vertexIn[0].normal + vertexIn[1].normal + vertexIn[2].normal;
    vec3 edgeCross = cross(p1 - p0, p2 - p0);
    // Either winding: the face normal takes the side the vertex normals point to.
    vec3 faceNormal = length(edgeCross) > 1e-12 ? normalize(edgeCross) : normalize(vertexNormals);
    if (dot(faceNormal, vertexNormals) < 0.0)
        faceNormal = -faceNormal;
    vec3 diffuse;
    vec3 specular;
    dynamicLight((p0 + p1 + p2) / 3.0, faceNormal, diffuse, specular);
    for (int i = 0; i < 3; ++i) {
        vertexOut.worldPosition = vertexIn[i].worldPosition;
        vertexOut.normal = faceNormal;
        vertexOut.st = vertexIn[i].st;
        vertexOut.lightmapSt = vertexIn[i].lightmapSt;
        vertexOut.bakedColor = vertexIn[i].bakedColor;
        vertexOut.lightmapLayer = vertexIn[i].lightmapLayer;
        vertexOut.heat = vertexIn[i].heat;
        vertexOut.diffuseLight = diffuse;
        vertexOut.specularLight = specular;
        gl_Position = gl_in[i].gl_Position;
        EmitVertex();
    }
    EndPrimitive();
}
