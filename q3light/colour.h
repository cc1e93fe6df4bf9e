// The byte conversion of light (q3map2's colour pipeline), so lightmaps land in the same 0–255 range:
//   c ← c · brightness                       (q3map_lightmapBrightness / vertexScale; 1 by default)
//   c ← 255 · (c / 255)^(1/gamma)            when -gamma ≠ 1
//   exposure > 0:  c ← 255 · (1 − e^(−c/exposure)) per channel;  else: c ← c · 255 / max(c) when max(c) > 255
//                                            (the clamp keeps the hue)
//   c ← c / compensate                       -compensate
//   byte ← trunc(c), clamped to 0..255      (q3map2 truncates)
#pragma once

#include <array>
#include <cstdint>

#include <glm/vec3.hpp>

namespace q3l {

struct ColourPipeline {
    float gamma = 1.0f;
    float exposure = 0.0f;
    float compensate = 1.0f;

    // `light` in linear 0–255 units (any non-negative value; NaN and negatives become 0).
    std::array<uint8_t, 3> toBytes(glm::vec3 light, float brightness = 1.0f) const;
};

} // namespace q3l
