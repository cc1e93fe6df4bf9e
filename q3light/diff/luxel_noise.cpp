#include "q3light/diff/luxel_noise.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <glm/vec2.hpp>

namespace q3l::diff {

namespace {

// |h| in quarter units (the last bin open) and the sum of h², gathered into a LuxelNoise.
struct NoiseHistogram {
    std::array<uint64_t, 256> bins{};
    double sumSquares = 0;
    uint64_t n = 0;
    void add(double highPass) {
        sumSquares += highPass * highPass;
        ++bins[std::min<size_t>(255, size_t(std::abs(highPass) * 4.0))];
        ++n;
    }
    LuxelNoise figures() const {
        LuxelNoise out;
        out.values = n;
        if (n == 0) return out;
        out.rms = std::sqrt(sumSquares / double(n));
        auto percentileOf = [&](double q) {
            uint64_t accumulated = 0;
            for (size_t i = 0; i < bins.size(); ++i) {
                accumulated += bins[i];
                if (double(accumulated) >= q * double(n)) return double(i) / 4.0;
            }
            return 64.0;
        };
        out.p50 = percentileOf(0.5);
        out.p75 = percentileOf(0.75);
        return out;
    }
};

constexpr int kSide = bsp::kLightmapSize;
constexpr size_t kPageBytes = size_t(kSide) * kSide * 3;

// The high-pass of texel (x, y), channel c, of a page: the texel less the mean of its 8 neighbours.
double highPassAt(const uint8_t* page, int x, int y, int c) {
    auto at = [&](int tx, int ty) { return double(page[(size_t(ty) * kSide + size_t(tx)) * 3 + size_t(c)]); };
    double around = 0;
    for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
            if (dx != 0 || dy != 0) around += at(x + dx, y + dy);
    return at(x, y) - around / 8.0;
}

// Marks in `owner` (one int per texel of a page, −1 free, −2 claimed twice) the texels whose centres lie in
// the triangle with lightmap coordinates a, b, c (0–1 over the page).
void claimTriangle(std::vector<int32_t>& owner, int32_t surface, glm::vec2 a, glm::vec2 b, glm::vec2 c) {
    a *= float(kSide), b *= float(kSide), c *= float(kSide);
    const float area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (!(std::abs(area) > 1e-9f)) return;
    const int x0 = std::max(0, int(std::floor(std::min({a.x, b.x, c.x}))));
    const int x1 = std::min(kSide - 1, int(std::ceil(std::max({a.x, b.x, c.x}))));
    const int y0 = std::max(0, int(std::floor(std::min({a.y, b.y, c.y}))));
    const int y1 = std::min(kSide - 1, int(std::ceil(std::max({a.y, b.y, c.y}))));
    auto edge = [](glm::vec2 p, glm::vec2 q, glm::vec2 r) {
        return (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x);
    };
    for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
            const glm::vec2 p(float(x) + 0.5f, float(y) + 0.5f);
            const float u = edge(b, c, p) / area, v = edge(c, a, p) / area, w = edge(a, b, p) / area;
            if (u < 0.0f || v < 0.0f || w < 0.0f) continue;
            int32_t& o = owner[size_t(y) * kSide + size_t(x)];
            o = (o == -1 || o == surface) ? surface : -2;
        }
}

} // namespace

LuxelNoise luxelNoiseWithinSurfaces(const bsp::Bsp& bsp) {
    const int pages = int(bsp.lightmaps.size() / kPageBytes);
    std::vector<std::vector<int32_t>> owner(size_t(std::max(pages, 0)));
    auto lightmapAt = [&](int vertex) {
        const bsp::DrawVert& v = bsp.drawVerts[size_t(vertex)];
        return glm::vec2(v.lightmap[0], v.lightmap[1]);
    };
    for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
        const bsp::Surface& s = bsp.surfaces[i];
        if (s.lightmapNum < 0 || s.lightmapNum >= pages || s.numVerts <= 0 ||
            size_t(s.firstVert) + size_t(s.numVerts) > bsp.drawVerts.size())
            continue;
        std::vector<int32_t>& o = owner[size_t(s.lightmapNum)];
        if (o.empty()) o.assign(size_t(kSide) * kSide, -1);
        if (s.surfaceType == bsp::SurfacePatch) {
            for (int r = 0; r + 1 < s.patchHeight; ++r)
                for (int q = 0; q + 1 < s.patchWidth; ++q) {
                    const int k = s.firstVert + r * s.patchWidth + q;
                    if (k + s.patchWidth + 1 >= s.firstVert + s.numVerts) continue;
                    claimTriangle(o, int32_t(i), lightmapAt(k), lightmapAt(k + 1),
                                  lightmapAt(k + s.patchWidth));
                    claimTriangle(o, int32_t(i), lightmapAt(k + 1), lightmapAt(k + s.patchWidth + 1),
                                  lightmapAt(k + s.patchWidth));
                }
            continue;
        }
        for (int t = 0; t + 2 < s.numIndexes; t += 3) {
            const size_t at = size_t(s.firstIndex) + size_t(t);
            if (at + 2 >= bsp.drawIndexes.size()) break;
            const int a = s.firstVert + bsp.drawIndexes[at], b = s.firstVert + bsp.drawIndexes[at + 1],
                      c = s.firstVert + bsp.drawIndexes[at + 2];
            if (std::max({a, b, c}) >= s.firstVert + s.numVerts || std::min({a, b, c}) < s.firstVert)
                continue;
            claimTriangle(o, int32_t(i), lightmapAt(a), lightmapAt(b), lightmapAt(c));
        }
    }
    NoiseHistogram histogram;
    for (int p = 0; p < pages; ++p) {
        const std::vector<int32_t>& o = owner[size_t(p)];
        if (o.empty()) continue;
        const uint8_t* page = bsp.lightmaps.data() + size_t(p) * kPageBytes;
        for (int y = 1; y + 1 < kSide; ++y)
            for (int x = 1; x + 1 < kSide; ++x) {
                const int32_t surface = o[size_t(y) * kSide + size_t(x)];
                if (surface < 0) continue;
                bool inside = true;
                for (int dy = -1; dy <= 1 && inside; ++dy)
                    for (int dx = -1; dx <= 1 && inside; ++dx)
                        inside = o[size_t(y + dy) * kSide + size_t(x + dx)] == surface;
                if (!inside) continue;
                for (int c = 0; c < 3; ++c)
                    histogram.add(highPassAt(page, x, y, c));
            }
    }
    return histogram.figures();
}

LuxelNoise luxelNoise(const bsp::Bsp& bsp) {
    const int pages = int(bsp.lightmaps.size() / kPageBytes);
    NoiseHistogram histogram;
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
        for (int y = y0 + 1; y < y0 + h - 1; ++y)
            for (int x = x0 + 1; x < x0 + w - 1; ++x)
                for (int c = 0; c < 3; ++c)
                    histogram.add(highPassAt(page, x, y, c));
    }
    return histogram.figures();
}

} // namespace q3l::diff
