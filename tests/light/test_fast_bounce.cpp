// q3map2's -fast cut-off of bounced light (q3light/fast_bounce.h), against the analytic form factor of the
// plates map's emitter and against the series in a room where nothing is cut.
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "q3light/fast_bounce.h"
#include "test_bounce_support.h"

namespace {

using q3test::loadBounceMap;
using q3test::LoadedMap;

// The form factor of a square of side a from a point on its axis at distance c, facing it: four times the
// corner formula, (4/π) · X/√(1+X²) · atan(X/√(1+X²)) with X = a / 2c.
double squareFormFactor(double a, double c) {
    const double x = a / (2.0 * c), s = x / std::sqrt(1.0 + x * x);
    return 4.0 / M_PI * s * std::atan(s);
}

// The plates map's emitter is a 256² square facing down: two index triangles, no side of their bounds over
// 256, so two bounce pieces of q3map2's. From a point under its centre each triangle has half the square's
// form factor; q3map2 keeps a piece where F · 562.5 · 0.25 > 1, so the cut falls at the distance c* where
// F_square(c*) / 2 · 140.625 = 1 (about 1200 units).
TEST(FastBounceCut, KeepsAPieceWhereItsFormFactorTimesItsValueExceedsTheTolerance) {
    LoadedMap m = loadBounceMap("plates");
    const q3l::PatchSet patches(*m.scene, m.layout);
    const q3l::FastBounceCut cut(*m.scene, patches, 0.25f, 1.0f);
    int emitterPatch = -1;
    for (size_t p = 0; p < patches.size(); ++p)
        if (m.scene->materials[size_t(patches[p].surface)].shaderName.find("emit_white") !=
            std::string::npos) {
            emitterPatch = int(p);
            break;
        }
    ASSERT_GE(emitterPatch, 0);
    const q3l::RadiosityPatch& patch = patches[size_t(emitterPatch)];
    const int piece = cut.pieceAt(size_t(emitterPatch), patch.centre);
    ASSERT_GE(piece, 0);
    // The emitter's centre: the mean of its patches' centres (its grid covers the square).
    glm::dvec3 centre(0.0);
    double area = 0;
    for (size_t p = 0; p < patches.size(); ++p)
        if (patches[p].surface == patch.surface) {
            centre += glm::dvec3(patches[p].centre) * patches[p].area;
            area += patches[p].area;
        }
    centre /= area;
    EXPECT_NEAR(area, 256.0 * 256.0, 1.0);

    const double value = q3l::kBounceLightValue * 0.25;
    double lo = 300.0, hi = 5000.0; // F / 2 · value falls through 1 between them
    for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (squareFormFactor(256.0, mid) / 2.0 * value > 1.0 ? lo : hi) = mid;
    }
    const double threshold = lo;
    std::printf("emitter centre (%.1f %.1f %.1f), cut at %.1f units below it\n", centre.x, centre.y, centre.z,
                threshold);
    EXPECT_GT(threshold, 1000.0);
    EXPECT_LT(threshold, 1400.0);
    const glm::vec3 up(0.0f, 0.0f, 1.0f);
    // The piece's own origin is one unit in front of it: the distance counts from the emitter's plane.
    for (const double c : {0.9 * threshold, 0.99 * threshold})
        EXPECT_TRUE(cut.keeps(piece, glm::vec3(centre) - up * float(c), up, false)) << c;
    for (const double c : {1.01 * threshold, 1.1 * threshold, 3.0 * threshold})
        EXPECT_FALSE(cut.keeps(piece, glm::vec3(centre) - up * float(c), up, false)) << c;
    // Nothing reaches a point behind the emitter, nor a receiver turned away from it.
    EXPECT_FALSE(cut.keeps(piece, glm::vec3(centre) + up * 100.0f, -up, false));
    EXPECT_FALSE(cut.keeps(piece, glm::vec3(centre) - up * 100.0f, -up, false));
    // Twice the tolerance moves the cut to where F is half: nearer.
    const q3l::FastBounceCut strict(*m.scene, patches, 0.25f, 2.0f);
    EXPECT_FALSE(strict.keeps(strict.pieceAt(size_t(emitterPatch), patch.centre),
                              glm::vec3(centre) - up * float(0.99 * threshold), up, false));
    EXPECT_EQ(cut.keeps(-1, glm::vec3(centre) - up * 10.0f, up, false), false);
}

// A later bounce reuses the first bounce's cut where its pieces come out the same (FastBounceCut::cutsAsFor):
// under light that nowhere passes white, the gradient test halves nothing, so the cut is the geometric one;
// a hot spot on the emitter halves its pieces there, and the cut differs.
TEST(FastBounceCut, ALaterBounceCutsAsTheFirstUnlessItsLightPassesWhite) {
    LoadedMap m = loadBounceMap("plates");
    const q3l::PatchSet patches(*m.scene, m.layout);
    const q3l::FastBounceCut first(*m.scene, patches, 0.25f, 1.0f);
    std::vector<std::vector<glm::vec3>> emitted(m.layout.grids.size());
    for (size_t g = 0; g < emitted.size(); ++g)
        emitted[g].assign(size_t(m.layout.grids[g].width) * size_t(m.layout.grids[g].height), glm::vec3(20.0f));
    EXPECT_TRUE(first.cutsAsFor(*m.scene, patches, 0.25f, emitted));
    const q3l::FastBounceCut dim(*m.scene, patches, 0.25f, 1.0f, &emitted);
    EXPECT_EQ(dim.pieceCount(), first.pieceCount());

    int emitterGrid = -1;
    for (size_t p = 0; p < patches.size() && emitterGrid < 0; ++p)
        if (m.scene->materials[size_t(patches[p].surface)].shaderName.find("emit_white") != std::string::npos)
            emitterGrid = patches[p].grid;
    ASSERT_GE(emitterGrid, 0);
    const q3l::LuxelGrid& grid = m.layout.grids[size_t(emitterGrid)];
    for (int j = 0; j < grid.height; ++j)
        for (int i = 0; i < grid.width; ++i)
            emitted[size_t(emitterGrid)][grid.index(i, j)] = glm::vec3((i + j) % 2 ? 0.0f : 5000.0f);
    const q3l::FastBounceCut hot(*m.scene, patches, 0.25f, 1.0f, &emitted);
    EXPECT_GT(hot.pieceCount(), first.pieceCount());
    EXPECT_FALSE(first.cutsAsFor(*m.scene, patches, 0.25f, emitted));
}

} // namespace
