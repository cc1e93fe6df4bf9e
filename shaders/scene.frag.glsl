#version 330 core
// Combines texture (Od), baked light (Ia) and the dynamic terms per view mode, then applies the depth cue.
#pragma include "lighting.glsl"

#define VERTEX_DATA_BLOCK in VertexData
#define VERTEX_DATA_NAME fragmentIn
#pragma include "vertex_data.glsl"

// 0 engine (texture × baked), 1 baked light only, 2 texture only, 3 dynamic (Phong model),
// 4 diff heat map, 5 solid colour (wireframe overlay).
uniform int uMode;
uniform int uShading;          // as in scene.vert.glsl; flat shading comes from the geometry shader
uniform sampler2D uDiffuseMap;
uniform sampler2DArray uLightmaps;
uniform vec3 uObjectColor;     // multiplies the texture: Od
uniform vec3 uSpecularColor;   // Os
uniform vec3 uAmbient;         // multiplies the baked light: Ia
uniform bool uAlphaTest;
uniform vec3 uSolidColor;

out vec4 fragmentColor;

vec3 bakedLight() {
    if (fragmentIn.lightmapLayer >= 0.0)
        return texture(uLightmaps, vec3(fragmentIn.lightmapSt, fragmentIn.lightmapLayer)).rgb;
    if (fragmentIn.lightmapLayer > -1.5)
        return fragmentIn.bakedColor.rgb;
    return vec3(1.0);
}

void main() {
    vec4 texel = texture(uDiffuseMap, fragmentIn.st);
    if (uAlphaTest && texel.a < 0.5)
        discard;
    vec3 od = texel.rgb * uObjectColor;
    vec3 ia = bakedLight() * uAmbient;
    vec3 toEye = uEye - fragmentIn.worldPosition;
    vec3 color;
    if (uMode == 0) {
        color = od * ia;
    } else if (uMode == 1) {
        color = ia;
    } else if (uMode == 2) {
        color = od;
    } else if (uMode == 3) {
        vec3 diffuse = fragmentIn.diffuseLight;
        vec3 specular = fragmentIn.specularLight;
#ifndef FLAT_SHADING
        if (uShading == 2)
            dynamicLight(fragmentIn.worldPosition, normalize(fragmentIn.normal), diffuse, specular);
#endif
        color = ia * uKa * od + diffuse * od + specular * uSpecularColor;
    } else if (uMode == 4) {
        // Shape cue so the geometry stays readable under the flat per-surface colours.
        float facing = abs(dot(normalize(fragmentIn.normal), normalize(toEye)));
        color = fragmentIn.heat * (0.35 + 0.65 * facing);
    } else {
        color = uSolidColor;
    }
    color = clamp(color, 0.0, 1.0);
    fragmentColor = vec4(depthCue(color, length(toEye)), 1.0);
}
