// The lighting model q3view renders, as plain data plus CPU versions of its formulas (the GLSL in
// shaders/lighting.glsl evaluates the same ones; tests compare the two).
//
//   I  = Ia·Ka·Od + Σ fatt·Ip·[ Kd·Od·(N·L) + Ks·Os·(N·H)^n ],  H = (L+V)/|L+V|
//   fatt = min(1, 1/(c1 + c2·d + c3·d²))                          d: light to point, map units
//   I' = S·I + (1−S)·Ifog,  S = SA for d ≤ dA, SB for d ≥ dB, linear between    d: eye to point
//
// Ia is the baked light (lightmap or vertex colour after the overbright shift) times `ambient`.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

namespace q3view {

// The most dynamic point lights a frame takes (the shader's array size).
constexpr int kMaxLights = 16;

struct PointLight {
    glm::vec3 position{0.0f};                // map units
    glm::vec3 color{1.0f};                   // 0..1 per channel
    float intensity = 1.0f;                  // Ip = color × intensity
    glm::vec3 attenuation{1.0f, 0.0f, 0.0f}; // c1, c2 (per map unit), c3 (per map unit²)
    bool followCamera = false;               // placed at the eye every frame
};

struct Material {
    float ka = 1.0f;               // ambient reflection of the baked light
    float kd = 0.6f;               // diffuse
    float ks = 0.3f;               // specular
    float shininess = 32.0f;       // n, > 0
    glm::vec3 specularColor{1.0f}; // Os
};

struct FogParams {
    bool enabled = false;
    float nearScale = 1.0f;             // SA
    float farScale = 0.0f;              // SB
    float nearDistance = 256.0f;        // dA, map units
    float farDistance = 4096.0f;        // dB, map units
    glm::vec3 color{0.5f, 0.5f, 0.55f}; // Ifog
};

enum class ViewMode { Engine, Lightmap, Texture, Flat, Gouraud, Phong, Diff };

// "engine", "lightmap", … as accepted by --mode; throws std::invalid_argument for anything else.
ViewMode parseViewMode(std::string_view name);
const char* viewModeName(ViewMode mode);
bool isDynamicMode(ViewMode mode); // flat, gouraud, phong

struct RenderSettings {
    ViewMode mode = ViewMode::Engine;
    Material material;
    std::vector<PointLight> lights; // at most kMaxLights are used
    FogParams fog;
    glm::vec3 ambient{1.0f}; // multiplies the baked light Ia
    bool wireframe = false;  // overlay the triangle edges
    glm::vec3 wireColor{1.0f, 1.0f, 1.0f};
    glm::vec3 clearColor{0.0f};
    double time = 0.0; // shader time, seconds (tcMod, rgbGen wave, animMap)
    int overbrightBits =
        0;              // the display's overbright bits: identityLight = 1/2^bits, the ramp shifts by them
    float gamma = 1.0f; // the display's gamma ramp (r_gamma)
};

// The display's gamma ramp as the engine builds it: 255·(i/255)^(1/gamma) + 0.5, shifted left by the
// overbright bits, clamped to 255.
std::array<uint8_t, 256> gammaRamp(float gamma, int overbrightBits);

// fatt = min(1, 1/(c1 + c2·d + c3·d²)); a non-positive denominator gives 1.
float attenuationFactor(const glm::vec3& c, float distance);
// S at eye distance `distance` (the depth-cue scale; 1 when fog is disabled).
float depthCueScale(const FogParams& fog, float distance);
glm::vec3 applyDepthCue(const FogParams& fog, const glm::vec3& color, float distance);

// The dynamic terms at one point: Σ fatt·Ip·Kd·(N·L) (to be multiplied by Od) and Σ fatt·Ip·Ks·(N·H)^n
// (to be multiplied by Os). Lights behind the surface (N·L ≤ 0) add nothing.
struct DynamicLight {
    glm::vec3 diffuse{0.0f};
    glm::vec3 specular{0.0f};
};
DynamicLight evaluateDynamicLight(const std::vector<PointLight>& lights, const Material& material,
                                  const glm::vec3& point, const glm::vec3& unitNormal, const glm::vec3& eye);
// Full I (before the depth cue, clamped to 0..1) for diffuse colour od and baked light ia.
glm::vec3 shadePoint(const std::vector<PointLight>& lights, const Material& material, const glm::vec3& point,
                     const glm::vec3& unitNormal, const glm::vec3& eye, const glm::vec3& od,
                     const glm::vec3& ia);

// The engine's R_ColorShiftLightingBytes: each channel shifted left by `shift` bits and, if any exceeds
// 255, all three scaled so the largest is 255 (the hue is kept). shift 1 = mapOverBrightBits 2 −
// r_overBrightBits 1.
std::array<uint8_t, 3> colorShiftLighting(const std::array<uint8_t, 3>& rgb, int shift);
// The same over packed RGB (stride 3) or RGBA (stride 4; alpha untouched) bytes.
void colorShiftLightingBytes(uint8_t* bytes, size_t pixelCount, int stride, int shift);

} // namespace q3view
