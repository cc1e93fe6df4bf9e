#include "lighting.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <glm/geometric.hpp>

namespace q3view {

namespace {

struct ModeName {
    ViewMode mode;
    const char* name;
};
constexpr ModeName kModeNames[] = {
    {ViewMode::Engine, "engine"}, {ViewMode::Lightmap, "lightmap"}, {ViewMode::Texture, "texture"},
    {ViewMode::Flat, "flat"},     {ViewMode::Gouraud, "gouraud"},   {ViewMode::Phong, "phong"},
    {ViewMode::Diff, "diff"},
};

} // namespace

ViewMode parseViewMode(std::string_view name) {
    for (const ModeName& entry : kModeNames)
        if (name == entry.name) return entry.mode;
    throw std::invalid_argument("unknown mode '" + std::string(name) +
                                "' (engine, lightmap, texture, flat, gouraud, phong, diff)");
}

const char* viewModeName(ViewMode mode) {
    for (const ModeName& entry : kModeNames)
        if (mode == entry.mode) return entry.name;
    return "?";
}

bool isDynamicMode(ViewMode mode) {
    return mode == ViewMode::Flat || mode == ViewMode::Gouraud || mode == ViewMode::Phong;
}

float attenuationFactor(const glm::vec3& c, float distance) {
    const float denominator = c.x + c.y * distance + c.z * distance * distance;
    if (denominator <= 0.0f) return 1.0f;
    return std::min(1.0f, 1.0f / denominator);
}

float depthCueScale(const FogParams& fog, float distance) {
    if (!fog.enabled) return 1.0f;
    if (distance <= fog.nearDistance) return fog.nearScale;
    if (distance >= fog.farDistance) return fog.farScale;
    const float t = (distance - fog.nearDistance) / (fog.farDistance - fog.nearDistance);
    return fog.nearScale + (fog.farScale - fog.nearScale) * t;
}

glm::vec3 applyDepthCue(const FogParams& fog, const glm::vec3& color, float distance) {
    const float s = depthCueScale(fog, distance);
    return s * color + (1.0f - s) * fog.color;
}

DynamicLight evaluateDynamicLight(const std::vector<PointLight>& lights, const Material& material,
                                  const glm::vec3& point, const glm::vec3& unitNormal, const glm::vec3& eye) {
    DynamicLight result;
    const glm::vec3 toEye = glm::normalize(eye - point);
    const size_t count = std::min(lights.size(), size_t(kMaxLights));
    for (size_t i = 0; i < count; ++i) {
        const PointLight& light = lights[i];
        const glm::vec3 toLight = light.position - point;
        const float distance = glm::length(toLight);
        const glm::vec3 l = distance > 1e-4f ? toLight / distance : unitNormal;
        const float nDotL = glm::dot(unitNormal, l);
        if (nDotL <= 0.0f) continue;
        const glm::vec3 h = glm::normalize(l + toEye);
        const glm::vec3 ip = light.color * light.intensity * attenuationFactor(light.attenuation, distance);
        result.diffuse += ip * material.kd * nDotL;
        result.specular +=
            ip * material.ks * std::pow(std::max(glm::dot(unitNormal, h), 0.0f), material.shininess);
    }
    return result;
}

glm::vec3 shadePoint(const std::vector<PointLight>& lights, const Material& material, const glm::vec3& point,
                     const glm::vec3& unitNormal, const glm::vec3& eye, const glm::vec3& od,
                     const glm::vec3& ia) {
    const DynamicLight dynamic = evaluateDynamicLight(lights, material, point, unitNormal, eye);
    const glm::vec3 color =
        ia * material.ka * od + dynamic.diffuse * od + dynamic.specular * material.specularColor;
    return glm::clamp(color, glm::vec3(0.0f), glm::vec3(1.0f));
}

std::array<uint8_t, 3> colorShiftLighting(const std::array<uint8_t, 3>& rgb, int shift) {
    int r = int(rgb[0]) << shift, g = int(rgb[1]) << shift, b = int(rgb[2]) << shift;
    const int largest = std::max({r, g, b});
    if (largest > 255) {
        // Integer arithmetic as the engine does it: c * 255 / max.
        r = r * 255 / largest;
        g = g * 255 / largest;
        b = b * 255 / largest;
    }
    return {uint8_t(r), uint8_t(g), uint8_t(b)};
}

void colorShiftLightingBytes(uint8_t* bytes, size_t pixelCount, int stride, int shift) {
    for (size_t i = 0; i < pixelCount; ++i) {
        uint8_t* pixel = bytes + i * size_t(stride);
        const std::array<uint8_t, 3> shifted = colorShiftLighting({pixel[0], pixel[1], pixel[2]}, shift);
        std::copy(shifted.begin(), shifted.end(), pixel);
    }
}

std::array<uint8_t, 256> gammaRamp(float gamma, int overbrightBits) {
    std::array<uint8_t, 256> ramp{};
    for (int i = 0; i < 256; ++i) {
        int value = gamma == 1.0f ? i : int(255.0f * std::pow(float(i) / 255.0f, 1.0f / gamma) + 0.5f);
        value <<= std::max(overbrightBits, 0);
        ramp[size_t(i)] = uint8_t(std::clamp(value, 0, 255));
    }
    return ramp;
}

} // namespace q3view
