#include "q3light/seams.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "q3light/hash_grid.h"

namespace q3l {

namespace {

constexpr float kNormalAgreement = 0.98f; // cos of about 11.5°
constexpr float kMatchFraction = 0.01f;   // of the smaller sample size
constexpr float kCellSize = 0.5f;         // spatial hash cell, map units

struct SeamLuxel {
    glm::vec3 point;
    uint32_t grid;
    uint32_t luxel;
};

// True when a mapped luxel lies within two luxels of an unmapped one or of the grid's edge.
bool nearBorder(const LuxelGrid& g, int i, int j) {
    for (int b = -2; b <= 2; ++b)
        for (int a = -2; a <= 2; ++a) {
            const int x = i + a, y = j + b;
            if (x < 0 || y < 0 || x >= g.width || y >= g.height || !g.mapped[g.index(x, y)]) return true;
        }
    return false;
}

} // namespace

SeamStats stitchSeams(const LightmapLayout& layout, std::vector<std::vector<glm::vec3>>& light,
                      const SeamConnected& connected) {
    SeamStats stats;
    // The border luxels, grid by grid in parallel, then in grid order.
    std::vector<std::vector<SeamLuxel>> perGrid(layout.grids.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, layout.grids.size(), 8), [&](const tbb::blocked_range<
                                                                                 size_t>& r) {
        for (size_t gi = r.begin(); gi != r.end(); ++gi) {
            const LuxelGrid& g = layout.grids[gi];
            for (int j = 0; j < g.height; ++j)
                for (int i = 0; i < g.width; ++i)
                    if (g.mapped[g.index(i, j)] && nearBorder(g, i, j))
                        perGrid[gi].push_back({g.latticeCentre(i, j), uint32_t(gi), uint32_t(g.index(i, j))});
        }
    });
    std::vector<SeamLuxel> luxels;
    for (const auto& list : perGrid)
        luxels.insert(luxels.end(), list.begin(), list.end());
    stats.candidates = luxels.size();
    // The spatial hash as a sorted list of (cell, luxel): a cell's luxels are one equal range.
    std::vector<std::pair<uint64_t, uint32_t>> cells(luxels.size());
    for (uint32_t n = 0; n < luxels.size(); ++n) {
        const glm::vec3& p = luxels[n].point;
        cells[n] = {gridCellKey(gridCell(p.x, kCellSize), gridCell(p.y, kCellSize), gridCell(p.z, kCellSize)),
                    n};
    }
    std::sort(cells.begin(), cells.end());
    // New values from the old ones, one slot per luxel: the order of visits (and threads) does not matter.
    std::vector<glm::vec3> stitched(luxels.size());
    std::vector<uint8_t> changed(luxels.size(), 0);
    tbb::parallel_for(
        tbb::blocked_range<uint32_t>(0, uint32_t(luxels.size()), 256),
        [&](const tbb::blocked_range<uint32_t>& r) {
            for (uint32_t n = r.begin(); n != r.end(); ++n) {
                const SeamLuxel& a = luxels[n];
                const LuxelGrid& ga = layout.grids[a.grid];
                const glm::vec3 na = ga.normal[a.luxel];
                glm::vec3 sum = light[a.grid][a.luxel];
                int count = 1;
                // Only the cells within the match tolerance of the point (at most this luxel's; a cell per
                // axis unless the point lies that close to a cell wall).
                const float reach = std::min(kMatchFraction * ga.sampleSize, kCellSize);
                const glm::vec3 lo = a.point - glm::vec3(reach), hi = a.point + glm::vec3(reach);
                for (int64_t z = gridCell(lo.z, kCellSize); z <= gridCell(hi.z, kCellSize); ++z)
                    for (int64_t y = gridCell(lo.y, kCellSize); y <= gridCell(hi.y, kCellSize); ++y)
                        for (int64_t x = gridCell(lo.x, kCellSize); x <= gridCell(hi.x, kCellSize); ++x) {
                            const uint64_t key = gridCellKey(x, y, z);
                            auto it = std::lower_bound(cells.begin(), cells.end(),
                                                       std::pair<uint64_t, uint32_t>(key, 0));
                            for (; it != cells.end() && it->first == key; ++it) {
                                const uint32_t m = it->second;
                                const SeamLuxel& b = luxels[m];
                                if (b.grid == a.grid) continue;
                                const LuxelGrid& gb = layout.grids[b.grid];
                                const float tolerance = std::min(
                                    kMatchFraction * std::min(ga.sampleSize, gb.sampleSize), kCellSize);
                                if (glm::length(a.point - b.point) > tolerance) continue;
                                if (glm::dot(na, gb.normal[b.luxel]) < kNormalAgreement) continue;
                                if (connected && !connected(ga.samplePosition[a.luxel], na,
                                                            gb.samplePosition[b.luxel], gb.normal[b.luxel]))
                                    continue;
                                sum += light[b.grid][b.luxel];
                                ++count;
                            }
                        }
                if (count > 1) {
                    stitched[n] = sum / float(count);
                    changed[n] = 1;
                }
            }
        });
    size_t updates = 0;
    for (uint32_t n = 0; n < luxels.size(); ++n)
        if (changed[n]) {
            light[luxels[n].grid][luxels[n].luxel] = stitched[n];
            ++updates;
        }
    stats.stitched = updates;
    return stats;
}

} // namespace q3l
