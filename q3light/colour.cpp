#include "q3light/colour.h"

#include <algorithm>
#include <cmath>

namespace q3l {

std::array<uint8_t, 3> ColourPipeline::toBytes(glm::vec3 light, float brightness) const {
    float c[3] = {light.x * brightness, light.y * brightness, light.z * brightness};
    for (float& v : c)
        if (!(v > 0.0f)) v = 0.0f; // NaN and negatives
    if (gamma != 1.0f)
        for (float& v : c)
            v = 255.0f * std::pow(v / 255.0f, 1.0f / gamma);
    if (exposure > 0.0f) {
        for (float& v : c)
            v = 255.0f * (1.0f - std::exp(-v / exposure));
    } else {
        const float m = std::max({c[0], c[1], c[2]});
        if (m > 255.0f)
            for (float& v : c)
                v *= 255.0f / m;
    }
    std::array<uint8_t, 3> out;
    for (int k = 0; k < 3; ++k) {
        // Truncated, not rounded, as q3map2's ColorToBytes converts: a byte b holds [b, b + 1).
        const float v = std::clamp(c[k] / compensate, 0.0f, 255.0f);
        out[size_t(k)] = uint8_t(v);
    }
    return out;
}

} // namespace q3l
