// -patchshadows: Bezier patches occlude through a flat tessellation of their surface. Their own luxels are
// sampled 1 unit off the curved surface, so the facets must lie closer to it than that: at 8 segments a
// subpatch, a wide curved band lay up to 2.5 units inside its own arc and shadowed its luxels (oacmpdm8's
// pool rims, −54 against q3map2 with -fast -patchshadows: lightmaps −5.1 / 24.1 dB, after +0.1 / 37.4 dB).
// q3map2 samples its luxels on the same facets it traces against, so it has no such gap.
#include <array>
#include <cstdio>

#include <gtest/gtest.h>

#include "q3light/patch.h"
#include "reliability/scene_builder.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

// A quarter cylinder of radius 512 around the z axis, 128 high, facing its axis, with a point light on
// the axis: the mean light over the band's lightmap rectangle (its luxels between the facets' vertices
// are the ones an occluder tessellation too coarse shadows).
float bandMean(bool patchShadows) {
    q3rel::SceneBuilder s;
    constexpr float R = 512, H = 128;
    std::array<glm::vec3, 9> controls, normals;
    const glm::vec3 arc[3] = {{R, 0, 0}, {R, R, 0}, {0, R, 0}};
    for (int row = 0; row < 3; ++row)
        for (int column = 0; column < 3; ++column) {
            controls[size_t(row * 3 + column)] = arc[column] + glm::vec3(0, 0, H * float(row) / 2.0f);
            normals[size_t(row * 3 + column)] = -glm::vec3(arc[column].x, arc[column].y, 0);
        }
    const int band = s.patch(controls, normals);
    s.light({0, 0, H / 2}, 3000);
    const fs::path root = q3test::tempDir(patchShadows ? "patch_shadows_on" : "patch_shadows_off");
    const bsp::Bsp lit =
        q3rel::compile(s.write(root, "band"), patchShadows ? "-nogrid -patchshadows" : "-nogrid");
    const bsp::Surface& surface = lit.surfaces[size_t(band)];
    EXPECT_GE(surface.lightmapNum, 0);
    if (surface.lightmapNum < 0) return 0.0f;
    double sum = 0;
    int n = 0;
    for (int y = surface.lightmapY; y < surface.lightmapY + surface.lightmapHeight; ++y)
        for (int x = surface.lightmapX; x < surface.lightmapX + surface.lightmapWidth; ++x) {
            const uint8_t* texel = lit.lightmaps.data() + size_t(surface.lightmapNum) * bsp::kLightmapBytes +
                                   (size_t(y) * bsp::kLightmapSize + size_t(x)) * 3;
            sum += (texel[0] + texel[1] + texel[2]) / 3.0;
            ++n;
        }
    EXPECT_GT(n, 16);
    return n > 0 ? float(sum / n) : 0.0f;
}

TEST(PatchShadows, ACurvedBandDoesNotShadowItsOwnLuxels) {
    const float open = bandMean(false), occluding = bandMean(true);
    std::printf("[measured] curved band's mean: %.1f without -patchshadows, %.1f with\n", open, occluding);
    ASSERT_GT(open, 20.0f);
    EXPECT_NEAR(occluding, open, 1.0f);
}

TEST(PatchShadows, TheOccluderTessellationFollowsTheCurve) {
    // The quarter cylinder's subpatch: 8 segments leave its facets R (1 − cos(45°/8)) ≈ 2.5 units inside the
    // arc at the middle of the band (a quadratic Bezier is near that circle); within 0.25 units needs 32.
    std::vector<bsp::DrawVert> controls(9);
    const glm::vec3 arc[3] = {{512, 0, 0}, {512, 512, 0}, {0, 512, 0}};
    for (int row = 0; row < 3; ++row)
        for (int column = 0; column < 3; ++column) {
            const glm::vec3 p = arc[column] + glm::vec3(0, 0, 64.0f * float(row));
            for (int a = 0; a < 3; ++a)
                controls[size_t(row * 3 + column)].xyz[a] = p[a];
        }
    EXPECT_EQ(q3l::subdivisionsWithin(controls, 3, 3, 0.25f), 32);
    EXPECT_EQ(q3l::subdivisionsWithin(controls, 3, 3, 3.0f), 8);
    // A flat patch needs no more than the base.
    for (int row = 0; row < 3; ++row)
        for (int column = 0; column < 3; ++column) {
            controls[size_t(row * 3 + column)].xyz[0] = 256.0f * float(column);
            controls[size_t(row * 3 + column)].xyz[1] = 0.0f;
        }
    EXPECT_EQ(q3l::subdivisionsWithin(controls, 3, 3, 0.25f), 8);
}

} // namespace
