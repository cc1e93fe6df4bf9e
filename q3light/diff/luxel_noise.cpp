#include "q3light/diff/luxel_noise.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace q3l::diff {

LuxelNoise luxelNoise(const bsp::Bsp& bsp) {
    constexpr int kSide = bsp::kLightmapSize;
    constexpr size_t kPageBytes = size_t(kSide) * kSide * 3;
    const int pages = int(bsp.lightmaps.size() / kPageBytes);
    std::array<uint64_t, 256> histogram{}; // |h| in quarter units, the last bin open
    double sumSquares = 0;
    uint64_t n = 0;
    for (const bsp::Surface& s : bsp.surfaces) {
        if (s.lightmapNum < 0 || s.lightmapNum >= pages || s.numVerts <= 0) continue;
        float minU = 1e30f, minV = 1e30f, maxU = -1e30f, maxV = -1e30f;
        for (int k = 0; k < s.numVerts; ++k) {
            const bsp::DrawVert& v = bsp.drawVerts[size_t(s.firstVert + k)];
            minU = std::min(minU, v.lightmap[0] * kSide);
            maxU = std::max(maxU, v.lightmap[0] * kSide);
            minV = std::min(minV, v.lightmap[1] * kSide);
            maxV = std::max(maxV, v.lightmap[1] * kSide);
        }
        if (!std::isfinite(minU + maxU + minV + maxV)) continue;
        int x0 = std::max(0, int(std::floor(minU))), y0 = std::max(0, int(std::floor(minV)));
        const int x1 = std::min(kSide, int(std::ceil(maxU))), y1 = std::min(kSide, int(std::ceil(maxV)));
        int w = x1 - x0, h = y1 - y0;
        if (w < 5 || h < 5) continue;
        // One ring off the rectangle's edge, then texels with all 8 neighbours inside what is left.
        ++x0, ++y0, w -= 2, h -= 2;
        const uint8_t* page = bsp.lightmaps.data() + size_t(s.lightmapNum) * kPageBytes;
        auto at = [&](int x, int y, int c) {
            return double(page[(size_t(y) * kSide + size_t(x)) * 3 + size_t(c)]);
        };
        for (int y = y0 + 1; y < y0 + h - 1; ++y)
            for (int x = x0 + 1; x < x0 + w - 1; ++x)
                for (int c = 0; c < 3; ++c) {
                    double around = 0;
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx)
                            around += at(x + dx, y + dy, c);
                    const double v = at(x, y, c);
                    const double highPass = v - (around - v) / 8.0;
                    sumSquares += highPass * highPass;
                    ++histogram[std::min<size_t>(255, size_t(std::abs(highPass) * 4.0))];
                    ++n;
                }
    }
    LuxelNoise out;
    out.values = n;
    if (n == 0) return out;
    out.rms = std::sqrt(sumSquares / double(n));
    auto percentileOf = [&](double q) {
        uint64_t accumulated = 0;
        for (size_t i = 0; i < histogram.size(); ++i) {
            accumulated += histogram[i];
            if (double(accumulated) >= q * double(n)) return double(i) / 4.0;
        }
        return 64.0;
    };
    out.p50 = percentileOf(0.5);
    out.p75 = percentileOf(0.75);
    return out;
}

} // namespace q3l::diff
