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

namespace {

// The lightmapped grid of the surface with shader `shader` whose vertices all lie on the plane
// axis = `at`, facing `facing` along that axis; -1 when none.
int gridOnPlane(const q3test::LoadedMap& m, const char* shader, int axis, float at, float facing) {
    const bsp::Bsp& b = *m.bsp;
    for (size_t gi = 0; gi < m.layout.grids.size(); ++gi) {
        const bsp::Surface& s = b.surfaces[size_t(m.layout.grids[gi].surface)];
        if (std::string(b.shaders[size_t(s.shaderNum)].name) != shader) continue;
        bool onPlane = s.numVerts > 0;
        for (int v = 0; v < s.numVerts; ++v) {
            const bsp::DrawVert& dv = b.drawVerts[size_t(s.firstVert + v)];
            onPlane = onPlane && std::abs(dv.xyz[axis] - at) < 0.01f && dv.normal[axis] * facing > 0.99f;
        }
        if (onPlane) return int(gi);
    }
    return -1;
}

} // namespace

// q3map2 culls a raw lightmap's lights by the clusters of all its surfaces (IlluminateRawLightmap's
// lightClusters). On oacmpdm6 a trench 49 units wide runs over a glowing floor; its wall at y = -57.5 lies
// half a unit outside the integer bounds of every leaf that lists it, so its surfaces have no clusters of
// their own, and the raw lightmap they share takes the clusters of the surfaces above them on the same
// wall, which do not see the floor. q3map2 leaves that wall black (shipped and relit alike); the wall
// facing it is lit to 184-255 by the same floor in both tools.
TEST(SurfaceClusters, ARawLightmapsLightsAreThoseItsSurfacesClustersSee) {
    q3test::LoadedMap m = q3test::loadShippedOacmpMap("oacmpdm6", "raw_lightmap_clusters", {"-fast"});
    const q3l::DirectLighting& direct = m.compile->direct();
    const int wall = gridOnPlane(m, "textures/q3j/white", 1, -57.5f, 1.0f);
    const int facing = gridOnPlane(m, "textures/q3j/white", 1, -8.5f, -1.0f);
    ASSERT_GE(wall, 0);
    ASSERT_GE(facing, 0);
    const q3l::LuxelGrid& g = m.layout.grids[size_t(wall)];
    EXPECT_TRUE(direct.surfaceClusters(g.surface).empty());
    const std::vector<int> raw = direct.rawLightmapClusters(m.layout, g);
    EXPECT_FALSE(raw.empty());
    std::vector<int> members;
    for (int member : m.layout.raws[size_t(g.raw)].grids) {
        const std::vector<int>& own = direct.surfaceClusters(m.layout.grids[size_t(member)].surface);
        members.insert(members.end(), own.begin(), own.end());
    }
    std::sort(members.begin(), members.end());
    members.erase(std::unique(members.begin(), members.end()), members.end());
    EXPECT_EQ(raw, members);

    m.compile->runThrough(q3l::Stage::Direct);
    const q3l::LuxelLight& light = m.compile->result().luxels;
    auto brightest = [&](int gi, bool darkest) {
        const q3l::LuxelGrid& grid = m.layout.grids[size_t(gi)];
        float v = darkest ? 1e30f : 0.0f;
        for (size_t k = 0; k < grid.mapped.size(); ++k)
            if (grid.mapped[k]) {
                const glm::vec3 c = light.perGrid[size_t(gi)][k];
                const float x = std::max({c.x, c.y, c.z});
                v = darkest ? std::min(v, x) : std::max(v, x);
            }
        return v;
    };
    std::printf(
        "[measured] oacmpdm6's trench: wall at y = -57.5 brightest %.1f, the wall facing it darkest %.1f\n",
        brightest(wall, false), brightest(facing, true));
    EXPECT_LT(brightest(wall, false), 1.0f);    // q3map2: 0 (it read 188-255 with its own clusters)
    EXPECT_GT(brightest(facing, true), 150.0f); // q3map2: 184-255
}
