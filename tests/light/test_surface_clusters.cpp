// A surface's PVS clusters (DirectLighting::surfaceClusters), which its samples must see: the clusters of the
// leaves that list it and whose bounds meet its bounds, as q3map2 collects them. The BSP stage also lists
// brush models' surfaces in a leaf without bounds; counting that leaf confined a door's samples to its
// cluster, and its luxels beyond sight of it went black (oacmpdm5: a door read 0 where q3map2 reads 24-37).
#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "bsp/vec_math.h"
#include "q3light/direct.h"
#include "test_bounce_support.h"

namespace {

struct Bounds {
    glm::vec3 mins{1e30f}, maxs{-1e30f};
    bool meets(const bsp::Leaf& leaf) const {
        for (int a = 0; a < 3; ++a)
            if (maxs[a] < float(leaf.mins[a]) || mins[a] > float(leaf.maxs[a])) return false;
        return true;
    }
};

TEST(SurfaceClusters, OnlyLeavesWhoseBoundsMeetTheSurfaceCount) {
    q3test::LoadedMap m = q3test::loadShippedOacmpMap("oacmpdm5", "surface_clusters", {"-fast"});
    const bsp::Bsp& b = *m.bsp;
    const q3l::DirectLighting& direct = m.compile->direct();
    std::vector<Bounds> bounds(b.surfaces.size());
    for (size_t si = 0; si < b.surfaces.size(); ++si)
        for (int v = 0; v < b.surfaces[si].numVerts; ++v) {
            const glm::vec3 p = bsp::toVec3(b.drawVerts[size_t(b.surfaces[si].firstVert + v)].xyz);
            bounds[si].mins = glm::min(bounds[si].mins, p);
            bounds[si].maxs = glm::max(bounds[si].maxs, p);
        }
    // Per surface, the clusters of the leaves that list it, with and without the bounds test.
    std::vector<std::vector<int>> meeting(b.surfaces.size()), listing(b.surfaces.size());
    for (const bsp::Leaf& leaf : b.leafs) {
        if (leaf.cluster < 0) continue;
        for (int k = 0; k < leaf.numLeafSurfaces; ++k) {
            const size_t si = size_t(b.leafSurfaces[size_t(leaf.firstLeafSurface + k)]);
            listing[si].push_back(leaf.cluster);
            if (bounds[si].meets(leaf)) meeting[si].push_back(leaf.cluster);
        }
    }
    size_t confined = 0, confinedLuxels = 0, confinedSampled = 0;
    for (size_t si = 0; si < b.surfaces.size(); ++si) {
        for (auto* list : {&meeting[si], &listing[si]}) {
            std::sort(list->begin(), list->end());
            list->erase(std::unique(list->begin(), list->end()), list->end());
        }
        EXPECT_EQ(direct.surfaceClusters(int(si)), meeting[si]) << "surface " << si;
        if (meeting[si] == listing[si]) continue;
        ++confined;
        for (const q3l::LuxelGrid& g : m.layout.grids) {
            if (size_t(g.surface) != si) continue;
            for (int j = 0; j < g.height; ++j)
                for (int i = 0; i < g.width; ++i) {
                    if (!g.mapped[g.index(i, j)]) continue;
                    ++confinedLuxels;
                    confinedSampled +=
                        q3l::luxelSample(*m.scene, *m.tracer, g, direct.surfaceClusters(g.surface), i, j)
                            .has_value();
                }
        }
    }
    std::printf("[measured] %zu surfaces listed in a leaf their bounds do not meet; %zu of their %zu luxels "
                "sampled\n",
                confined, confinedSampled, confinedLuxels);
    ASSERT_GT(confined, 0u) << "oacmpdm5 has brush models listed in a leaf without bounds";
    ASSERT_GT(confinedLuxels, 0u);
    EXPECT_GT(double(confinedSampled), 0.88 * double(confinedLuxels)); // 90.7 % (2026-12-18)
}

} // namespace
