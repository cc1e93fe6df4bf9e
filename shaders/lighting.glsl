// Shared by every q3view stage (pulled in by `#pragma include "lighting.glsl"`, see viewer/shader_sources.h):
// the Phong illumination model with attenuation, and the depth cue. Map units throughout.
//
//   I  = Ia·Ka·Od + Σ fatt·Ip·[ Kd·Od·(N·L) + Ks·Os·(N·H)^n ],  H = (L + V)/|L + V|
//   fatt = min(1, 1/(c1 + c2·d + c3·d²))
//   I' = S·I + (1 − S)·Ifog

const int MAX_LIGHTS = 16;

uniform vec3 uEye;                          // camera position
uniform int uLightCount;
uniform vec3 uLightPosition[MAX_LIGHTS];
uniform vec3 uLightIntensity[MAX_LIGHTS];   // Ip: colour × intensity
uniform vec3 uLightAttenuation[MAX_LIGHTS]; // c1, c2, c3
uniform float uKa;
uniform float uKd;
uniform float uKs;
uniform float uShininess;                   // n

uniform bool uFogEnabled;
uniform vec3 uFogColor;
uniform vec2 uFogDistance;                  // dA, dB
uniform vec2 uFogScale;                     // SA, SB

float attenuation(vec3 c, float d) {
    float denominator = c.x + c.y * d + c.z * d * d;
    return denominator <= 0.0 ? 1.0 : min(1.0, 1.0 / denominator);
}

// The dynamic terms at point p with unit normal n: Σ fatt·Ip·Kd·(N·L) and Σ fatt·Ip·Ks·(N·H)^n, to be
// multiplied by Od and Os.
void dynamicLight(vec3 p, vec3 n, out vec3 diffuse, out vec3 specular) {
    diffuse = vec3(0.0);
    specular = vec3(0.0);
    vec3 v = normalize(uEye - p);
    for (int i = 0; i < uLightCount; ++i) {
        vec3 toLight = uLightPosition[i] - p;
        float d = length(toLight);
        vec3 l = d > 1e-4 ? toLight / d : n;
        float nDotL = dot(n, l);
        if (nDotL <= 0.0)
            continue;
        vec3 h = normalize(l + v);
        vec3 ip = uLightIntensity[i] * attenuation(uLightAttenuation[i], d);
        diffuse += ip * uKd * nDotL;
        specular += ip * uKs * pow(max(dot(n, h), 0.0), uShininess);
    }
}

// S: SA up to dA, SB from dB, linear between; d is the eye-to-point distance.
float depthCueScale(float d) {
    if (d <= uFogDistance.x)
        return uFogScale.x;
    if (d >= uFogDistance.y)
        return uFogScale.y;
    return mix(uFogScale.x, uFogScale.y, (d - uFogDistance.x) / (uFogDistance.y - uFogDistance.x));
}

vec3 depthCue(vec3 color, float d) {
    if (!uFogEnabled)
        return color;
    float s = depthCueScale(d);
    return s * color + (1.0 - s) * uFogColor;
}
