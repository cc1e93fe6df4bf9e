#include "q3light/bounce_lights.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <tbb/parallel_for.h>

#include "q3light/area_lights.h"

namespace q3l {

namespace {

// q3map2's RADIOSITY_MIN: a piece whose colour (ρ · L / 255) is shorter than this makes no light.
constexpr float kRadiosityMin = 0.0001f;

} // namespace

LightSet bounceLightSet(const Scene& scene, const PatchSet& patches, const FastBounceCut& pieces,
                        std::span<const glm::vec3> radiosity, float areaCutoff, bool q3map2Envelope) {
    const LightmapLayout& layout = patches.layout();
    // Each piece lies on one surface, so one grid's luxels add to its pieces alone: the grids in parallel,
    // each grid's luxels in order (the same sums for any thread count).
    const size_t count = pieces.pieceCount();
    std::vector<glm::dvec3> sum(count, glm::dvec3(0.0));
    std::vector<uint32_t> luxels(count, 0);
    tbb::parallel_for(size_t(0), layout.grids.size(), [&](size_t g) {
        const LuxelGrid& grid = layout.grids[g];
        for (int j = 0; j < grid.height; ++j)
            for (int i = 0; i < grid.width; ++i) {
                const size_t k = grid.index(i, j);
                if (!grid.mapped[k]) continue;
                const int patch = patches.patchAtLuxel(g, i, j);
                if (patch < 0) continue;
                const int piece = pieces.pieceAt(size_t(patch), grid.position[k]);
                if (piece < 0) continue;
                sum[size_t(piece)] += glm::dvec3(patches.interpolate(g, i, j, radiosity));
                ++luxels[size_t(piece)];
            }
    });

    LightSet set;
    set.areaCutoff = areaCutoff;
    for (size_t k = 0; k < count; ++k) {
        if (luxels[k] == 0) continue;
        AreaLight l = pieces.light(k);
        if (!(l.value > 0.0f)) continue;
        // value · colour is the radiosity: q3map2's light.add times its colour ρ · L / 255.
        l.color = glm::vec3(sum[k] / double(luxels[k])) / l.value;
        if (!std::isfinite(glm::length(l.color)) || glm::length(l.color) < kRadiosityMin) continue;
        l.cluster = lightCluster(scene, l.origin);
        if (scene.hasClusters && l.cluster < 0) continue; // q3map2 drops lights left in solid
        l.envelope = envelopeOf(l, areaCutoff, q3map2Envelope);
        l.style = 0;
        set.areas.push_back(l);
    }
    return set;
}

} // namespace q3l
