#include "q3light/colour.h"

#include <algorithm>
#include <cmath>

namespace q3l {

float contrastFactor(float contrast) {
    const float c = std::clamp(contrast, -255.0f, 255.0f);
    return 259.0f * (c + 255.0f) / (255.0f * (259.0f - c));
}

std::array<uint8_t, 3> ColourPipeline::toBytes(glm::vec3 light, float brightness) const {
    glm::vec3 c = light * brightness;
    if (contrastFactor != 1.0f) c = contrastFactor * (c - 128.0f) + 128.0f;
    for (int k = 0; k < 3; ++k)
        if (!(c[k] > 0.0f)) c[k] = 0.0f; // NaN and negatives
    if (gamma != 1.0f)
        for (int k = 0; k < 3; ++k)
            c[k] = 255.0f * std::pow(c[k] / 255.0f, 1.0f / gamma);
    if (exposure != 0.0f)
        if (const float m = std::max({c.x, c.y, c.z}); m > 0.0f)
            c *= (1.0f - std::exp(-m / exposure)) * 255.0f / m;
    if (saturation != 1.0f) {
        // Luminance weights for linear colour (not NTSC's, which are for gamma 2.2).
        const float grey = 0.3086f * c.x + 0.6094f * c.y + 0.0820f * c.z;
        c = saturation * c + (1.0f - saturation) * grey;
        for (int k = 0; k < 3; ++k)
            c[k] = std::max(c[k], 0.0f);
    }
    c /= compensate;
    // The clamp keeps the hue, after compensate: -compensate 2 keeps values up to 510 apart.
    if (const float m = std::max({c.x, c.y, c.z}); m > 255.0f) c *= 255.0f / m;
    std::array<uint8_t, 3> out;
    for (int k = 0; k < 3; ++k) {
        if (srgb) {
            out[size_t(k)] = uint8_t(std::clamp(
                std::floor(srgbFromLinear(std::clamp(c[k], 0.0f, 255.0f) / 255.0f) * 255.0f + 0.5f), 0.0f,
                255.0f));
            continue;
        }
        out[size_t(k)] = uint8_t(std::clamp(c[k], 0.0f, 255.0f)); // truncated: a byte b holds [b, b + 1)
    }
    return out;
}

float linearFromSrgb(float c) {
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

float srgbFromLinear(float c) {
    return c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

glm::vec3 linearFromSrgb(const glm::vec3& c) {
    return {linearFromSrgb(c.x), linearFromSrgb(c.y), linearFromSrgb(c.z)};
}

} // namespace q3l
