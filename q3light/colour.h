// The byte conversion of light, in q3map2's order (its ColorToBytes), so lightmaps, vertex colours and
// grid cells land on the same bytes:
//   c ← c · brightness                       (-brightness × q3map_lightmapBrightness; vertices: -vertexscale
//                                             × q3map_vertexScale; grid: -gridscale …)
//   c ← k · (c − 128) + 128                  -contrast C, k = 259 (C + 255) / (255 (259 − C))
//   c ← max(c, 0)
//   c ← 255 · (c / 255)^(1/gamma)            -gamma
//   c ← c · 255 (1 − e^(−m/exposure)) / m    -exposure ≠ 0, m the largest channel (the hue kept)
//   c ← s · c + (1 − s) · (0.3086, 0.6094, 0.0820)·c, then max(c, 0)   -saturation s (linear luminance)
//   c ← c / compensate                       -compensate
//   c ← c · 255 / m where m > 255            the clamp keeps the hue
//   byte ← ⌊c⌋                               truncated, as q3map2 stores it
//   (-sRGBlight: byte ← ⌊255 · srgb(c / 255) + ½⌋ instead, the sRGB encoding of the linear value)
#pragma once

#include <array>
#include <cstdint>

#include <glm/vec3.hpp>

namespace q3l {

struct ColourPipeline {
    float gamma = 1.0f;
    float exposure = 0.0f;
    float compensate = 1.0f;
    float contrastFactor = 1.0f; // k above (1: none)
    float saturation = 1.0f;
    float lightmapBrightness = 1.0f; // -brightness: every lightmap's brightness before its shader's
    float vertexScale = 1.0f;        // -vertexscale: every vertex colour's before its shader's
    bool srgb = false;               // -sRGBlight: bytes sRGB-encoded

    // `light` in linear 0–255 units (any value; NaN and negatives become 0).
    std::array<uint8_t, 3> toBytes(glm::vec3 light, float brightness = 1.0f) const;
};

// q3map2's -contrast C (clamped to ±255) as the factor k.
float contrastFactor(float contrast);

// The sRGB transfer function and its inverse, on 0..1 values (IEC 61966-2-1, q3map2's constants).
float linearFromSrgb(float c);
float srgbFromLinear(float c);
glm::vec3 linearFromSrgb(const glm::vec3& c);

} // namespace q3l
