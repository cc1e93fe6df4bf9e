// Where a luxel may be sampled (Scene::openCluster, the test of placeLuxelSample): as q3map2's
// ClusterForPointExt, only opaque brushes close space; a translucent solid brush (glass, a grate, a clip
// hull with a translucent shader) does not. oacmpdm2 wraps its curved columns in such brushes; their
// luxels were all occluded and the columns black where q3map2 lights them (its lightmaps 26.7 -> 29.1 dB).
#include <cstdio>

#include <gtest/gtest.h>

#include "bsp/bsp_tree.h"
#include "q3light/direct.h"
#include "q3light/scene.h"
#include "test_bounce_support.h"

namespace {

TEST(LuxelSamples, OnlyOpaqueBrushesCloseSpace) {
    q3test::LoadedMap m = q3test::loadShippedOacmpMap("oacmpdm2", "luxel_samples", {"-fast"});
    const bsp::Bsp& b = *m.bsp;
    const bsp::Model& world = b.models[0];
    size_t translucent = 0, opaque = 0;
    for (int bi = world.firstBrush; bi < world.firstBrush + world.numBrushes; ++bi) {
        const int32_t contents = b.shaders[size_t(b.brushes[size_t(bi)].shaderNum)].contentFlags;
        if (!(contents & bsp::kContentsSolid)) continue;
        // The brush's centre: the mean of its faces' corners.
        glm::dvec3 sum(0.0);
        int corners = 0;
        for (const auto& face : q3l::brushFaceWindings(b, bi))
            for (const glm::dvec3& p : face) {
                sum += p;
                ++corners;
            }
        if (corners == 0) continue;
        const glm::vec3 centre(sum / double(corners));
        if (m.scene->clusterAt(centre) < 0) continue; // in a solid leaf: closed either way
        if (!bsp::insideSolidBrush(b, centre, bsp::BrushKind::Solid, -0.5f)) continue;
        const int cluster = m.scene->openCluster(centre, q3l::kLuxelEpsilon);
        if (contents & bsp::kContentsTranslucent) {
            ++translucent;
            if (!bsp::insideSolidBrush(b, centre, bsp::BrushKind::OpaqueSolid)) {
                EXPECT_GE(cluster, 0) << "inside translucent brush " << bi << " only";
            }
        } else {
            ++opaque;
            EXPECT_LT(cluster, 0) << "inside opaque brush " << bi;
        }
    }
    std::printf(
        "[measured] oacmpdm2: centres of %zu translucent and %zu opaque solid brushes in open leaves\n",
        translucent, opaque);
    EXPECT_GT(translucent, 0u);
    EXPECT_GT(opaque, 0u);
}

} // namespace
