// The ring of a planar grid (LuxelGrid::ring, q3map2's second mapping pass): unmapped luxels beside mapped
// ones are lit at their own lattice centres, past the surface's edge, not filled from their neighbours.
#include <cstdio>

#include <gtest/gtest.h>

#include "q3light/direct.h"
#include "test_bounce_support.h"

namespace {

TEST(LatticeRing, RingLuxelsHoldTheLightAtTheirLatticeCentres) {
    q3test::LoadedMap m = q3test::loadShippedOacmpMap("oacmpdm5", "lattice_ring", {"-fast"});
    const q3l::DirectLighting& direct = m.compile->direct();
    q3l::LightmapDirectStats stats;
    const q3l::LuxelLight light = q3l::lightLuxels(direct, m.layout, {1, 1, false}, stats);
    size_t ring = 0, checked = 0, unlikeNeighbours = 0;
    for (size_t gi = 0; gi < m.layout.grids.size(); ++gi) {
        const q3l::LuxelGrid& g = m.layout.grids[gi];
        q3l::DirectStats candidateStats;
        const q3l::LightCandidates candidates = direct.candidatesForGrid(m.layout, g, candidateStats);
        const bool receiveShadows = m.scene->materials[size_t(g.surface)].receiveShadows;
        for (int j = 0; j < g.height; ++j)
            for (int i = 0; i < g.width; ++i) {
                if (!g.ring(i, j)) continue;
                ++ring;
                EXPECT_FALSE(g.mapped[g.index(i, j)]);
                const auto sample =
                    q3l::placeLuxelSample(*m.scene, g, direct.surfaceClusters(g.surface),
                                          g.latticeCentre(i, j), g.normal[g.index(i, j)], 1.0f);
                if (!sample) continue; // occluded: filled from its neighbours, as q3map2 fills it
                glm::vec3 want(0.0f);
                direct.lightPoints(std::span(&*sample, 1), candidates, receiveShadows, std::span(&want, 1),
                                   candidateStats);
                const glm::vec3 got = light.perGrid[gi][g.index(i, j)];
                EXPECT_NEAR(got.x, want.x, 1e-3f) << "grid " << gi << " luxel " << i << " " << j;
                EXPECT_NEAR(got.y, want.y, 1e-3f);
                EXPECT_NEAR(got.z, want.z, 1e-3f);
                ++checked;
                // Not what filling from the mapped neighbours would give.
                glm::vec3 sum(0.0f);
                int n = 0;
                for (int b = -1; b <= 1; ++b)
                    for (int a = -1; a <= 1; ++a) {
                        const int x = i + a, y = j + b;
                        if (x < 0 || y < 0 || x >= g.width || y >= g.height || !g.mapped[g.index(x, y)])
                            continue;
                        sum += light.perGrid[gi][g.index(x, y)];
                        ++n;
                    }
                const glm::vec3 d = glm::abs(got - sum / float(n));
                unlikeNeighbours += std::max({d.x, d.y, d.z}) > 1.0f;
            }
    }
    std::printf(
        "oacmpdm5: %zu ring luxels, %zu with an open lattice centre checked, %zu unlike the mean of "
        "their mapped neighbours by over a unit\n",
        ring, checked, unlikeNeighbours);
    EXPECT_GT(ring, 100u);
    EXPECT_GT(checked, ring / 2);
    EXPECT_GT(unlikeNeighbours, 10u);
}

} // namespace
