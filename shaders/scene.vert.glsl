#version 330 core
// Transforms, passes the surface attributes on, and for Gouraud shading evaluates the dynamic light per
// vertex. Compiled twice: as is, and with FLAT_SHADING (then scene.geom.glsl lights each triangle).
#pragma include "lighting.glsl"

layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec2 aSt;
layout(location = 3) in vec2 aLightmapSt;
layout(location = 4) in vec4 aBakedColor;
layout(location = 5) in float aLightmapLayer;
layout(location = 6) in vec3 aHeat;

uniform mat4 uViewProjection;
uniform int uShading; // 1: Gouraud (light here), 2: Phong (light per fragment), 0: none
uniform bool uFollowEye; // positions are relative to the eye (the engine's sky box)

#define VERTEX_DATA_BLOCK out VertexData
#define VERTEX_DATA_NAME vertexOut
#pragma include "vertex_data.glsl"

void main() {
    vec3 position = uFollowEye ? aPosition + uEye : aPosition;
    vertexOut.worldPosition = position;
    vertexOut.normal = aNormal;
    vertexOut.st = aSt;
    vertexOut.lightmapSt = aLightmapSt;
    vertexOut.bakedColor = aBakedColor;
    vertexOut.lightmapLayer = aLightmapLayer;
    vertexOut.heat = aHeat;
    vec3 diffuse = vec3(0.0);
    vec3 specular = vec3(0.0);
    if (uShading == 1)
        dynamicLight(position, normalize(aNormal), diffuse, specular);
    vertexOut.diffuseLight = diffuse;
    vertexOut.specularLight = specular;
    gl_Position = uViewProjection * vec4(position, 1.0);
}
