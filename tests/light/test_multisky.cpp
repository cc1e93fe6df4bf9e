// q3map2's multisky: a sky shader's suns shine in only through that shader's sky surfaces (a sun ray counts
// where its nearest sky surface has the sun's shader); -onesky lets every sky in every sun. oacmpdm4 has two
// sky shaders with the same straight-down q3map_sun: every sunlit surface read twice q3map2's sun
// (lightmaps +4.8 on the mean, 26.4 dB; the grid's directed light +26), and 39.2 dB with multisky.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "reliability/scene_builder.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
constexpr int kSurfSky = 0x4, kSurfNoLightmap = 0x400;

float luminance(const glm::vec3& c) {
    return (c.x + c.y + c.z) / 3.0f;
}

TEST(Multisky, ASunShinesThroughItsOwnSkyOnly) {
    // The room's ceiling at 256; below it two sky panels side by side, each of its own shader, each with a
    // sun straight down.
    q3rel::SceneBuilder s;
    s.room(glm::vec3(-256, -256, 0), glm::vec3(256, 256, 256));
    s.quad({-256, -256, 250}, {256, 0, 0}, {0, 512, 0}, {0, 0, -1}, "textures/q3light_test/sky_a",
           kSurfSky | kSurfNoLightmap);
    s.quad({0, -256, 250}, {256, 0, 0}, {0, 512, 0}, {0, 0, -1}, "textures/q3light_test/sky_b",
           kSurfSky | kSurfNoLightmap);
    const fs::path root = q3test::tempDir("multisky");
    const fs::path map = s.write(root, "multisky");
    {
        std::ofstream script(map.parent_path().parent_path() / "scripts" / "q3light_multisky.shader");
        for (const char* name : {"sky_a", "sky_b"})
            script << "textures/q3light_test/" << name
                   << "\n{\n\tsurfaceparm sky\n\tsurfaceparm nolightmap\n\tq3map_sun 1 1 1 60 0 90\n"
                      "\tskyparms - 512 -\n}\n";
    }
    const glm::vec3 under(-128, 0, 0), up(0, 0, 1);
    const bsp::Bsp multisky = q3rel::compile(map, "-nogrid");
    const bsp::Bsp oneSky = q3rel::compile(map, "-nogrid -onesky");
    const auto a = q3test::lightmapAt(multisky, under, up), b = q3test::lightmapAt(oneSky, under, up);
    ASSERT_TRUE(a.has_value() && b.has_value());
    std::printf("[measured] floor under sky A: %.1f (its own sun), with -onesky %.1f (both suns)\n",
                luminance(*a), luminance(*b));
    ASSERT_GT(luminance(*a), 20.0f);
    EXPECT_NEAR(luminance(*b), 2.0f * luminance(*a), 2.0f);
}

} // namespace
