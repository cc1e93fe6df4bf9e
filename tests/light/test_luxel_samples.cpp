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

// Whether p lies on one of surface si's index triangles, seen along axis `axis`.
bool onTriangles(const bsp::Bsp& b, size_t si, int axis, const glm::vec3& p) {
    const bsp::Surface& s = b.surfaces[si];
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (int t = 0; t + 2 < s.numIndexes; t += 3) {
        glm::dvec2 c[3];
        for (int k = 0; k < 3; ++k) {
            const float* x =
                b.drawVerts[size_t(s.firstVert + b.drawIndexes[size_t(s.firstIndex + t + k)])].xyz;
            c[k] = {x[u], x[v]};
        }
        // Signs of the three edge functions: all one way (or on an edge) inside.
        int positive = 0, negative = 0;
        for (int k = 0; k < 3; ++k) {
            const glm::dvec2 e = c[(k + 1) % 3] - c[k], d = glm::dvec2(p[u], p[v]) - c[k];
            const double cross = e.x * d.y - e.y * d.x;
            positive += cross > 1e-6;
            negative += cross < -1e-6;
        }
        if (positive == 0 || negative == 0) return true;
    }
    return false;
}

// q3map2 samples a luxel at its lattice centre whenever that is open (MapSingleLuxel). A luxel whose part
// of the surface is not the whole luxel (a post, a hole, a cut corner) has its surface point elsewhere,
// and the centre may not be in sight of that point: still, where the centre lies over the surface, it is
// the sample, as q3map2's. oacmpdm5's stone walls beside its posts (surfaces 834, 835 of the parity input)
// read q3map2's values to the unit with it, 2.8-3.0 off before.
TEST(LuxelSamples, AnOpenLatticeCentreOverItsSurfaceIsTheSample) {
    q3test::LoadedMap m = q3test::loadShippedOacmpMap("oacmpdm5", "lattice_centres", {"-fast"});
    const bsp::Bsp& b = *m.bsp;
    const q3l::DirectLighting& direct = m.compile->direct();
    size_t centres = 0, outOfSight = 0;
    for (const q3l::LuxelGrid& g : m.layout.grids) {
        if (!g.onLattice() || b.surfaces[size_t(g.surface)].surfaceType != bsp::SurfacePlanar) continue;
        const std::vector<int>& clusters = direct.surfaceClusters(g.surface);
        for (int j = 0; j < g.height; ++j)
            for (int i = 0; i < g.width; ++i) {
                const size_t k = g.index(i, j);
                if (!g.mapped[k] || g.ring(i, j)) continue;
                const glm::vec3 centre = g.latticeCentre(i, j);
                if (glm::distance(centre, g.samplePosition[k]) <= 1e-3f) continue; // a whole luxel
                if (!onTriangles(b, size_t(g.surface), g.projectionAxis, centre)) continue;
                const auto open =
                    q3l::placeLuxelSample(*m.scene, g, clusters, centre, g.normal[k], 1.0f, false);
                if (!open) continue;
                ++centres;
                const auto sample = q3l::luxelSample(*m.scene, *m.tracer, g, clusters, i, j);
                ASSERT_TRUE(sample.has_value());
                EXPECT_EQ(sample->position, open->position)
                    << "surface " << g.surface << " luxel " << i << " " << j;
                // The surface point, lifted as the centre is: out of sight of the centre for some.
                const glm::vec3 lift = open->position - centre;
                outOfSight += !m.tracer->clearBetween(g.samplePosition[k] + lift, open->position);
            }
    }
    std::printf(
        "[measured] %zu luxels sampled at a lattice centre over their surface, %zu of them out of sight of "
        "the surface point\n",
        centres, outOfSight);
    EXPECT_GT(centres, 1000u);
    EXPECT_GT(outOfSight, 0u); // where the rule decides
}

} // namespace
