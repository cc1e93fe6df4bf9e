#version 330 core
// One stage of an engine shader (mode engine): the stage's image at its generated and modified texture
// coordinates times its rgbGen/alphaGen colour, the alpha test; GL blending then combines it with what the
// earlier stages drew. Also the fog pass of a fog volume and the fog adjustment of blended stages.
#define VERTEX_DATA_BLOCK in VertexData
#define VERTEX_DATA_NAME fragmentIn
#pragma include "vertex_data.glsl"

const int MAX_TEX_MODS = 8;

uniform vec3 uEye;
uniform vec3 uViewForward;        // unit view direction
uniform sampler2D uDiffuseMap;    // the stage's image (texture or white)
uniform sampler2DArray uLightmaps;
uniform bool uStageLightmap;      // the image is the surface's lightmap page
uniform vec4 uStageColor;         // rgbGen / alphaGen values that do not depend on the vertex
uniform int uColorSource;         // 0 uStageColor, 1 vertex colour × uVertexScale, 2 (1 − vertex) × uVertexScale
uniform float uVertexScale;       // identityLight for rgbGen vertex, 1 for exactVertex
uniform int uAlphaSource;         // 0 uStageColor.a, 1 vertex alpha, 2 1 − vertex alpha
uniform int uTcGen;               // 0 base, 1 lightmap, 2 environment, 3 vector
uniform vec3 uTcVector[2];
uniform int uTexModCount;
uniform int uTexModTurbulent[MAX_TEX_MODS];
uniform vec3 uTexModRow0[MAX_TEX_MODS];
uniform vec3 uTexModRow1[MAX_TEX_MODS];
uniform vec2 uTexModTurb[MAX_TEX_MODS]; // amplitude, phase + time · frequency
uniform int uAlphaFunc;           // 0 none, 1 GT0, 2 LT128, 3 GE128

// Fog volume: plane (inward normal, distance: t = dot(p, n) + d ≥ 0 inside), 1/(8·depthForOpaque).
uniform int uFogMode;             // 0 off, 1 fog pass, 2 modulate RGB, 3 modulate alpha, 4 modulate RGBA,
                                  // 5 fog pass of a fogged sky: the fog at the sky box, uSkyDistance away
uniform float uSkyDistance;      // the engine's sky box: its faces this far from the eye
uniform vec4 uFogVolumeColor;
uniform float uFogTcScale;
uniform bool uFogHasSurface;
uniform vec4 uFogPlane;

out vec4 fragmentColor;

const float PI = 3.14159265358979;

// The engine's sine table: 1024 entries over 1023 steps, looked up by truncation.
float tableSin(float cycles) {
    float index = mod(floor(cycles * 1024.0), 1024.0);
    return sin(index * 2.0 * PI / 1023.0);
}

vec2 generatedSt() {
    if (uTcGen == 1)
        return fragmentIn.lightmapSt;
    if (uTcGen == 2) {
        vec3 viewer = normalize(uEye - fragmentIn.worldPosition);
        vec3 n = normalize(fragmentIn.normal);
        vec3 reflected = n * 2.0 * dot(n, viewer) - viewer;
        return vec2(0.5 + reflected.y * 0.5, 0.5 - reflected.z * 0.5);
    }
    if (uTcGen == 3)
        return vec2(dot(fragmentIn.worldPosition, uTcVector[0]), dot(fragmentIn.worldPosition, uTcVector[1]));
    return fragmentIn.st;
}

vec2 modifiedSt(vec2 st) {
    vec3 p = fragmentIn.worldPosition;
    for (int i = 0; i < uTexModCount; ++i) {
        if (uTexModTurbulent[i] != 0) {
            float amplitude = uTexModTurb[i].x, now = uTexModTurb[i].y;
            st = vec2(st.x + tableSin((p.x + p.z) / 1024.0 + now) * amplitude,
                      st.y + tableSin(p.y / 1024.0 + now) * amplitude);
        } else {
            st = vec2(dot(uTexModRow0[i], vec3(st, 1.0)), dot(uTexModRow1[i], vec3(st, 1.0)));
        }
    }
    return st;
}

// The engine's fog density for distance coordinate s and depth coordinate t (R_FogFactor).
float fogFactor(float s, float t) {
    s -= 1.0 / 512.0;
    if (s < 0.0 || t < 1.0 / 32.0)
        return 0.0;
    if (t < 31.0 / 32.0)
        s *= (t - 1.0 / 32.0) / (30.0 / 32.0);
    s = min(s * 8.0, 1.0);
    return sqrt(floor(s * 255.0) / 255.0);
}

// The engine's fog coordinates at world point p: s grows with the depth along the view, t with the depth
// below the fog plane (cut at the plane when the eye is outside).
vec2 fogCoordinates(vec3 p) {
    float s = dot(p - uEye, uViewForward) * uFogTcScale + 1.0 / 512.0;
    float eyeT = uFogHasSurface ? dot(uEye, uFogPlane.xyz) + uFogPlane.w : 1.0;
    float t = uFogHasSurface ? dot(p, uFogPlane.xyz) + uFogPlane.w : 1.0;
    if (eyeT < 0.0)
        t = t < 1.0 ? 1.0 / 32.0 : 1.0 / 32.0 + 30.0 / 32.0 * t / (t - eyeT);
    else
        t = t < 0.0 ? 1.0 / 32.0 : 31.0 / 32.0;
    return vec2(s, t);
}

// The engine's sky box faces (rt, lf, bk, ft, up, dn): the direction of face coordinates st in −1..1.
vec3 skyFaceDirection(int face, vec2 st) {
    if (face == 0) return vec3(1.0, -st.x, st.y);
    if (face == 1) return vec3(-1.0, st.x, st.y);
    if (face == 2) return vec3(st.x, 1.0, st.y);
    if (face == 3) return vec3(-st.x, -1.0, st.y);
    if (face == 4) return vec3(-st.y, -st.x, 1.0);
    return vec3(st.y, -st.x, -1.0);
}

// The face a view direction meets and its face coordinates there.
int skyFaceOf(vec3 d, out vec2 st) {
    vec3 a = abs(d);
    if (a.x >= a.y && a.x >= a.z) {
        st = d.x > 0.0 ? vec2(-d.y, d.z) / a.x : vec2(d.y, d.z) / a.x;
        return d.x > 0.0 ? 0 : 1;
    }
    if (a.y >= a.z) {
        st = d.y > 0.0 ? vec2(d.x, d.z) / a.y : vec2(-d.x, d.z) / a.y;
        return d.y > 0.0 ? 2 : 3;
    }
    st = d.z > 0.0 ? vec2(-d.y, -d.x) / a.z : vec2(-d.y, d.x) / a.z;
    return d.z > 0.0 ? 4 : 5;
}

// A fogged sky: the engine computes the fog coordinates at the vertices of its 8 × 8 box cells and
// interpolates them over each cell's two triangles; so does this, for the cell the view ray meets.
vec2 skyFogCoordinates() {
    vec2 st;
    int face = skyFaceOf(normalize(fragmentIn.worldPosition - uEye), st);
    vec2 cell = clamp(floor((st + 1.0) * 4.0), 0.0, 7.0);
    vec2 local = (st + 1.0) * 4.0 - cell;
    // The cell's triangles: (0,0) (1,0) (0,1) below the diagonal, (1,1) (0,1) (1,0) above it; the value is
    // that of the first corner plus the steps to the other two, weighted by the distances along them.
    bool upper = local.x + local.y > 1.0;
    vec2 corner0 = upper ? vec2(1.0, 1.0) : vec2(0.0, 0.0);
    vec2 cornerS = upper ? vec2(0.0, 1.0) : vec2(1.0, 0.0);
    vec2 cornerT = upper ? vec2(1.0, 0.0) : vec2(0.0, 1.0);
    vec2 weights = upper ? 1.0 - local : local;
    vec2 f0 = fogCoordinates(uEye + skyFaceDirection(face, (cell + corner0) / 4.0 - 1.0) * uSkyDistance);
    vec2 fs = fogCoordinates(uEye + skyFaceDirection(face, (cell + cornerS) / 4.0 - 1.0) * uSkyDistance);
    vec2 ft = fogCoordinates(uEye + skyFaceDirection(face, (cell + cornerT) / 4.0 - 1.0) * uSkyDistance);
    return f0 + (fs - f0) * weights.x + (ft - f0) * weights.y;
}

float fogDensity() {
    vec2 st = uFogMode == 5 ? skyFogCoordinates() : fogCoordinates(fragmentIn.worldPosition);
    return fogFactor(st.x, st.y);
}

void main() {
    if (uFogMode == 1 || uFogMode == 5) {
        fragmentColor = vec4(uFogVolumeColor.rgb, fogDensity());
        return;
    }
    vec2 st = modifiedSt(generatedSt());
    vec4 texel = uStageLightmap ? vec4(texture(uLightmaps, vec3(st, fragmentIn.lightmapLayer)).rgb, 1.0)
                                : texture(uDiffuseMap, st);
    vec4 color = uStageColor;
    if (uColorSource == 1)
        color.rgb = fragmentIn.bakedColor.rgb * uVertexScale;
    else if (uColorSource == 2)
        color.rgb = (1.0 - fragmentIn.bakedColor.rgb) * uVertexScale;
    if (uAlphaSource == 1)
        color.a = fragmentIn.bakedColor.a;
    else if (uAlphaSource == 2)
        color.a = 1.0 - fragmentIn.bakedColor.a;
    vec4 result = texel * color;
    if ((uAlphaFunc == 1 && result.a <= 0.0) || (uAlphaFunc == 2 && result.a >= 0.5) ||
        (uAlphaFunc == 3 && result.a < 0.5))
        discard;
    if (uFogMode >= 2 && uFogMode <= 4) {
        float keep = 1.0 - fogDensity();
        if (uFogMode == 2 || uFogMode == 4)
            result.rgb *= keep;
        if (uFogMode == 3 || uFogMode == 4)
            result.a *= keep;
    }
    fragmentColor = result;
}
