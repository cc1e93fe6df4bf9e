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

out VertexData {
    vec3 worldPosition;
    vec3 normal;
    vec2 st;
    vec2 lightmapSt;
    vec4 bakedColor;
    flat float lightmapLayer;
    flat vec3 heat;
    SHADED vec3 diffuseLight;
    SHADED vec3 specularLight;
} vertexOut;

void main() {
    vertexOut.worldPosition = aPosition;
    vertexOut.normal = aNormal;
    vertexOut.st = aSt;
    vertexOut.lightmapSt = aLightmapSt;
    vertexOut.bakedColor = aBakedColor;
    vertexOut.lightmapLayer = aLightmapLayer;
    vertexOut.heat = aHeat;
    vec3 diffuse = vec3(0.0);
    vec3 specular = vec3(0.0);
    if (uShading == 1)
        dynamicLight(aPosition, normalize(aNormal), diffuse, specular);
    vertexOut.diffuseLight = diffuse;
    vertexOut.specularLight = specular;
    gl_Position = uViewProjection * vec4(aPosition, 1.0);
}
