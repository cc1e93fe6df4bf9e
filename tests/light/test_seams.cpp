// Seams: two coplanar floor surfaces with different shaders meet at an edge. With the second in a BSP model
// of its own (an entity: another raw lightmap) each has its own grid; stitching makes the lightmaps agree
// across the edge, and --no-seams shows the step it removes. In one model they share one raw lightmap
// (q3map2's merging, lightmap_alloc.h): stitched, the edge's luxels are then the same texels.
//
// The map is made here from pointlights.bsp: its floor (one 1024² surface at z = 0) is cut at x = X into
// two surfaces, the second with another shader, and the .map beside it holds one light, low over the cut,
// so the light changes fast across it.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "q3light/seams.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

const glm::vec3 kUp(0.0f, 0.0f, 1.0f);
constexpr float kLightY = -300.0f; // the pillar stands at |x|, |y| <= 64

int findFloor(const bsp::Bsp& b) {
    for (size_t i = 0; i < b.surfaces.size(); ++i) {
        const bsp::Surface& s = b.surfaces[i];
        const bsp::DrawVert& v = b.drawVerts[size_t(s.firstVert)];
        if (s.surfaceType == bsp::SurfacePlanar && v.normal[2] > 0.99f && std::abs(v.xyz[2]) < 0.01f)
            return int(i);
    }
    return -1;
}

// Writes the cut map into a fresh game folder and returns the BSP path. `ownModel`: the second half is BSP
// model 1.
fs::path writeCutFloorMap(float cutX, bool ownModel) {
    const fs::path dir = q3test::tempDir("seams");
    fs::copy(q3test::testMapsBase(), dir, fs::copy_options::recursive);
    const fs::path maps = dir / "baseq3" / "maps";
    bsp::Bsp b = bsp::readBsp((maps / "pointlights.bsp").string());
    const int floor = findFloor(b);
    EXPECT_GE(floor, 0);
    if (floor < 0) return {};
    EXPECT_EQ(b.models.size(), 1u);
    EXPECT_EQ(b.models[0].firstSurface + b.models[0].numSurfaces, int(b.surfaces.size()));

    // The second half: a copy of the floor's vertices and indexes with x = -512 moved to the cut.
    bsp::Surface second = b.surfaces[size_t(floor)];
    second.firstVert = int(b.drawVerts.size());
    second.firstIndex = int(b.drawIndexes.size());
    for (int k = 0; k < second.numVerts; ++k) {
        bsp::DrawVert v = b.drawVerts[size_t(b.surfaces[size_t(floor)].firstVert + k)];
        if (v.xyz[0] < cutX) v.xyz[0] = cutX;
        b.drawVerts.push_back(v);
    }
    for (int k = 0; k < second.numIndexes; ++k)
        b.drawIndexes.push_back(b.drawIndexes[size_t(b.surfaces[size_t(floor)].firstIndex + k)]);
    // The first half: x = 512 moved to the cut.
    for (int k = 0; k < b.surfaces[size_t(floor)].numVerts; ++k) {
        bsp::DrawVert& v = b.drawVerts[size_t(b.surfaces[size_t(floor)].firstVert + k)];
        if (v.xyz[0] > cutX) v.xyz[0] = cutX;
    }
    bsp::Shader white = b.shaders[size_t(second.shaderNum)];
    std::memset(white.name, 0, sizeof(white.name));
    std::strcpy(white.name, "textures/q3light_test/white");
    second.shaderNum = int(b.shaders.size());
    b.shaders.push_back(white);
    b.surfaces.push_back(second);
    if (ownModel) {
        bsp::Model model = b.models[0];
        model.firstSurface = int32_t(b.surfaces.size() - 1);
        model.numSurfaces = 1;
        model.firstBrush = model.numBrushes = 0;
        b.models.push_back(model);
    } else {
        b.models[0].numSurfaces += 1;
    }
    bsp::validateBsp(b, "seam test map");
    const fs::path bspPath = maps / "seam.bsp";
    bsp::writeBspAtomic(b, bspPath.string());
    // One light, 48 units above the floor and 32 to the side of the cut, away from the pillar.
    std::ofstream(maps / "seam.map") << "{\n\"classname\" \"worldspawn\"\n}\n"
                                     << "{\n\"classname\" \"light\"\n\"origin\" \"" << cutX + 32.0f << " "
                                     << kLightY << " 48\"\n\"light\" \"60\"\n}\n";
    return bspPath;
}

bsp::Bsp light(const fs::path& bspPath, const std::string& args) {
    std::string output;
    const std::string command = q3test::q3lightBinary() + " -light " + args + " -fs_basepath " +
                                bspPath.parent_path().parent_path().parent_path().string() + " " +
                                bspPath.string();
    EXPECT_EQ(q3test::run(command, &output), 0) << command << "\n" << output;
    return bsp::readBsp(bspPath.string());
}

float luminance(const glm::vec3& c) {
    return (c.x + c.y + c.z) / 3.0f;
}

// The largest difference, over points along the cut, between the lightmap just left and just right of it.
// q3test::lightmapAt accepts points up to 10⁻⁴ (barycentric) outside a triangle: 0.05 units on this 520-unit
// floor half, so the points lie 0.25 units off the cut.
constexpr float kOffset = 0.25f;
float stepAcross(const bsp::Bsp& b, float cutX) {
    float largest = 0.0f;
    for (float y = kLightY - 64.0f; y <= kLightY + 64.0f; y += 16.0f) {
        const std::optional<glm::vec3> left = q3test::lightmapAt(b, glm::vec3(cutX - kOffset, y, 0.0f), kUp);
        const std::optional<glm::vec3> right = q3test::lightmapAt(b, glm::vec3(cutX + kOffset, y, 0.0f), kUp);
        EXPECT_TRUE(left && right);
        if (!left || !right) continue;
        largest = std::max(largest, std::abs(luminance(*left) - luminance(*right)));
    }
    return largest;
}

class Seams : public ::testing::TestWithParam<float> {};

// Each half has a raw lightmap of its own, whose grid starts at its low corner (q3map2's): with the cut at 0
// the halves' luxel centres coincide (it lies 32 luxels from the floor's edge at -512), at 8 they do not (0,
// 16 and 8, 24). Either way a luxel that overhangs the cut is lit at its own lattice centre, in the open
// past the cut (placeLuxelSample), as the luxel of the other half there is: both grids hold the light of
// the same field, and the halves agree without stitching. (Until luxels were sampled on their surface's
// part, the step was 27.6 without stitching; stitching is for the luxels still sampled there, the test
// below.)
TEST_P(Seams, NoStepAcrossTheSharedEdge) {
    const float cutX = GetParam();
    const fs::path bspPath = writeCutFloorMap(cutX, true);
    ASSERT_FALSE(bspPath.empty());
    const bsp::Bsp unstitched = light(bspPath, "--no-seams");
    const float before = stepAcross(unstitched, cutX);
    const bsp::Bsp stitched = light(bspPath, "");
    const float after = stepAcross(stitched, cutX);
    const std::optional<glm::vec3> atCut =
        q3test::lightmapAt(stitched, glm::vec3(cutX - kOffset, kLightY, 0.0f), kUp);
    std::printf("[measured] cut at x = %g: step %.2f without stitching, %.2f with (light there %.1f)\n", cutX,
                before, after, atCut ? luminance(*atCut) : 0.0f);
    ASSERT_TRUE(atCut);
    EXPECT_GT(luminance(*atCut), 60.0f);
    EXPECT_LT(after, 2.0f);
    EXPECT_LT(before, 2.0f);
    // Two surfaces, two grids, one shader each.
    const int floor = findFloor(stitched);
    ASSERT_GE(floor, 0);
    EXPECT_NE(stitched.surfaces[size_t(floor)].shaderNum, stitched.surfaces.back().shaderNum);
}

INSTANTIATE_TEST_SUITE_P(CutPositions, Seams, ::testing::Values(0.0f, 8.0f));

// In one model the halves share a raw lightmap: stitched, their edge luxels agree and are stored as the same
// texels (no step, the same lightmap coordinates at the corners on the cut). With supersamples they still
// disagree a little there unstitched (a step of 5.1 against 1.7 stitched: the subsamples past the cut sit on
// the lattice, as one sample does, the others of those luxels stay on their own surface), so they are stored
// apart (lightmap_alloc.h, storedLightmaps) and the step shows.
TEST(Seams, CoplanarSurfacesOfOneModelShareTheirEdgeTexels) {
    const fs::path bspPath = writeCutFloorMap(8.0f, false);
    ASSERT_FALSE(bspPath.empty());
    const bsp::Bsp stitched = light(bspPath, "-super 2");
    const bsp::Bsp unstitched = light(bspPath, "-super 2 --no-seams");
    const float after = stepAcross(stitched, 8.0f), before = stepAcross(unstitched, 8.0f);
    std::printf("[measured] one model, -super 2, cut at x = 8: step %.2f without stitching, %.2f with\n",
                before, after);
    EXPECT_LT(after, 2.0f);
    EXPECT_GT(before, 2.5f * std::max(after, 1.0f));
    const int floor = findFloor(stitched);
    ASSERT_GE(floor, 0);
    const bsp::Surface &a = stitched.surfaces[size_t(floor)], &b = stitched.surfaces.back();
    EXPECT_NE(a.shaderNum, b.shaderNum);
    EXPECT_EQ(a.lightmapNum, b.lightmapNum);
    // A corner on the cut, a vertex of both, has the same lightmap coordinates in both.
    int shared = 0;
    for (int i = 0; i < a.numVerts; ++i)
        for (int k = 0; k < b.numVerts; ++k) {
            const bsp::DrawVert &va = stitched.drawVerts[size_t(a.firstVert + i)],
                                &vb = stitched.drawVerts[size_t(b.firstVert + k)];
            if (std::memcmp(va.xyz, vb.xyz, sizeof va.xyz) != 0) continue;
            ++shared;
            EXPECT_FLOAT_EQ(va.lightmap[0], vb.lightmap[0]);
            EXPECT_FLOAT_EQ(va.lightmap[1], vb.lightmap[1]);
        }
    EXPECT_GE(shared, 2);
}

TEST(SeamPoint, IsTheLatticeCentreOnThePlane) {
    q3l::LuxelGrid g;
    g.width = 3;
    g.height = 2;
    g.projectionAxis = 2;
    g.sampleSize = 16.0f;
    g.worldOrigin = glm::vec3(32.0f, -16.0f, 10.0f);
    g.sVector = glm::vec3(16.0f, 0.0f, 0.0f);
    g.tVector = glm::vec3(0.0f, 16.0f, 0.0f);
    g.planeNormal = glm::normalize(glm::vec3(0.0f, 1.0f, 1.0f)); // z falls by one per unit of y
    g.position.assign(6, glm::vec3(0.0f));
    const glm::vec3 p = g.latticeCentre(2, 1);
    EXPECT_FLOAT_EQ(p.x, 64.0f);
    EXPECT_FLOAT_EQ(p.y, 0.0f);
    EXPECT_NEAR(p.z, 10.0f - 16.0f, 1e-4f);
}

} // namespace
