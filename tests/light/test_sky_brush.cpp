// A sky brush is solid, as q3map2 traces it: its drawn sky face lets the sky in, but a ray that enters
// the brush without meeting that face (from a point on the face, whose surface lies inside the 1.5-unit
// inhibit radius) stops there. q3map2 samples a luxel on the plane of a wall it touches where its lattice
// centre lies there: on oacmpdm8 the tops of the walls along its sky brushes, 3 units wide at 24-unit
// luxels, have every luxel's centre on the sky face, so they see only the sky in front of it. q3light lit
// them through the sky brush (+46 over q3map2 on one of them), and never sampled on a face it touches.
// maps/testmaps ledge_sky and ledge_opaque (their .map made by q3map2's BSP stage: -bsp -meta, -vis): a
// 3-unit ledge top along a sky brush or an opaque wall, under a sky dome; the figures are q3map2 2.5.17n's
// `-light -fast` of the same BSPs.
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "reliability/scene_builder.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

// q3light -light -fast on a copy of maps/testmaps' NAME; the lit BSP.
bsp::Bsp lightTestMap(const std::string& name) {
    const fs::path root = q3test::tempDir("sky_brush_" + name);
    fs::remove_all(root);
    fs::copy(q3test::sourceDir() / "maps/testmaps", root, fs::copy_options::recursive);
    return q3rel::compile(root / "baseq3/maps" / (name + ".map"), "-fast -nogrid");
}

struct Reading {
    const char* what;
    glm::vec3 point;
    glm::vec3 q3map2; // q3map2 2.5.17n -light -fast, bilinear as the engine reads its page
};

void expectAsQ3map2(const bsp::Bsp& lit, const std::string& name, const std::vector<Reading>& readings) {
    for (const Reading& r : readings) {
        const auto value = q3test::lightmapAt(lit, r.point, {0, 0, 1});
        ASSERT_TRUE(value.has_value()) << name << ": " << r.what;
        std::printf("[measured] %s, %s: %.1f %.1f %.1f (q3map2 %.1f %.1f %.1f)\n", name.c_str(), r.what,
                    value->x, value->y, value->z, r.q3map2.x, r.q3map2.y, r.q3map2.z);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR((*value)[c], r.q3map2[c], 1.0f) << name << ": " << r.what << ", channel " << c;
    }
}

TEST(SkyBrush, ALedgeAgainstASkyWallSeesTheSkyInFrontOnlyAsQ3map2s) {
    // Sampled on the sky face, the ledge reads little more than against an opaque wall (21 26 42), where
    // through the sky brush it read as the open floor in front of a sky wall.
    expectAsQ3map2(lightTestMap("ledge_sky"), "ledge_sky",
                   {{"ledge top", {-254.5f, 0, 128}, {24.0f, 29.8f, 48.0f}},
                    {"floor", {0, 0, 0}, {21.0f, 26.0f, 42.0f}}});
    expectAsQ3map2(lightTestMap("ledge_opaque"), "ledge_opaque",
                   {{"ledge top", {-254.5f, 0, 128}, {21.0f, 26.0f, 42.0f}},
                    {"floor", {0, 0, 0}, {8.0f, 11.0f, 17.0f}}});
}

} // namespace
