// Dirt mapping (-dirty): darkens inside corners, leaves open surfaces alone, changes nothing when off, and
// respects q3map_noDirty. On the pointlights map (1024 × 1024 × 512 room, 300-light at (-256, -256, 256)).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "q3light/dirt.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

const glm::vec3 kUp(0.0f, 0.0f, 1.0f);
// Open floor under the light: the nearest wall or pillar face is over 190 units away (> dirtdepth 128).
const glm::vec3 kOpenFloor(-256.0f, -256.0f, 0.0f);
// Floor 8 units from the wall x = -512: an inside corner.
const glm::vec3 kCornerFloor(-504.0f, -256.0f, 0.0f);

float luminance(const glm::vec3& c) {
    return (c.x + c.y + c.z) / 3.0f;
}

glm::vec3 sample(const bsp::Bsp& b, const glm::vec3& p, const glm::vec3& n) {
    const std::optional<glm::vec3> v = q3test::lightmapAt(b, p, n);
    EXPECT_TRUE(v.has_value()) << "no lightmapped surface at " << p.x << " " << p.y << " " << p.z;
    return v.value_or(glm::vec3(0.0f));
}

// Compiles pointlights with the test shaders edited by `editShaders` (the script's text in, out).
bsp::Bsp compileWithShaders(const std::string& args,
                            const std::function<std::string(std::string)>& editShaders) {
    const fs::path dir = q3test::tempDir("dirt_shaders");
    fs::copy(q3test::testMapsBase(), dir, fs::copy_options::recursive);
    const fs::path script = dir / "baseq3" / "scripts" / "q3light_test.shader";
    std::stringstream text;
    text << std::ifstream(script).rdbuf();
    std::ofstream(script, std::ios::trunc) << editShaders(text.str());
    const fs::path map = dir / "baseq3" / "maps" / "pointlights.map";
    std::string output;
    const std::string command =
        q3test::q3lightBinary() + " -light " + args + " -fs_basepath " + dir.string() + " " + map.string();
    EXPECT_EQ(q3test::run(command, &output), 0) << command << "\n" << output;
    return bsp::readBsp((dir / "baseq3" / "maps" / "pointlights.bsp").string());
}

TEST(Dirt, DarkensInsideCornerNotOpenFloor) {
    const bsp::Bsp plain = q3test::compileTestMap("pointlights", "");
    const bsp::Bsp dirty = q3test::compileTestMap("pointlights", "-dirty");
    const float openPlain = luminance(sample(plain, kOpenFloor, kUp));
    const float openDirty = luminance(sample(dirty, kOpenFloor, kUp));
    const float cornerPlain = luminance(sample(plain, kCornerFloor, kUp));
    const float cornerDirty = luminance(sample(dirty, kCornerFloor, kUp));
    std::printf("[measured] open floor %.2f → %.2f, corner floor %.2f → %.2f\n", openPlain, openDirty,
                cornerPlain, cornerDirty);
    ASSERT_GT(openPlain, 20.0f);
    ASSERT_GT(cornerPlain, 5.0f);
    EXPECT_NEAR(openDirty, openPlain, 1.0f) << "nothing within dirtdepth of the open floor";
    EXPECT_LT(cornerDirty, 0.8f * cornerPlain) << "the floor beside the wall is occluded over half its cone";
    // The wall just above the floor darkens too.
    const glm::vec3 wall(-512.0f, -256.0f, 8.0f), wallNormal(1.0f, 0.0f, 0.0f);
    EXPECT_LT(luminance(sample(dirty, wall, wallNormal)), 0.8f * luminance(sample(plain, wall, wallNormal)));
}

TEST(Dirt, DeeperAndScaledDirtIsDarker) {
    const bsp::Bsp dirty = q3test::compileTestMap("pointlights", "-dirty");
    const bsp::Bsp strong =
        q3test::compileTestMap("pointlights", "-dirty -dirtdepth 256 -dirtscale 2 -dirtgain 0.5");
    const glm::vec3 nearCorner(-480.0f, -256.0f, 0.0f);
    const float normal = luminance(sample(dirty, nearCorner, kUp)),
                stronger = luminance(sample(strong, nearCorner, kUp));
    std::printf("[measured] 32 units from the wall: defaults %.2f, depth 256 scale 2 gain 0.5 %.2f\n", normal,
                stronger);
    EXPECT_LT(stronger, normal - 1.0f);
}

TEST(Dirt, JitteredModeDarkensCornerToo) {
    const bsp::Bsp ordered = q3test::compileTestMap("pointlights", "-dirty");
    const bsp::Bsp jittered = q3test::compileTestMap("pointlights", "-dirty -dirtmode 1");
    const float a = luminance(sample(ordered, kCornerFloor, kUp));
    const float b = luminance(sample(jittered, kCornerFloor, kUp));
    std::printf("[measured] corner floor: mode 0 %.2f, mode 1 %.2f\n", a, b);
    // Both estimate the same cone integral.
    EXPECT_NEAR(a, b, 0.15f * a + 1.0f);
    // Deterministic: the same compile twice gives the same bytes.
    const bsp::Bsp again = q3test::compileTestMap("pointlights", "-dirty -dirtmode 1 -threads 1");
    EXPECT_EQ(jittered.lightmaps, again.lightmaps);
}

TEST(Dirt, OptionsWithoutDirtyChangeNothing) {
    const bsp::Bsp plain = q3test::compileTestMap("pointlights", "");
    const bsp::Bsp tuned =
        q3test::compileTestMap("pointlights", "-dirtdepth 64 -dirtscale 2 -dirtgain 0.5 -dirtmode 1");
    EXPECT_EQ(plain.lightmaps, tuned.lightmaps);
    ASSERT_EQ(plain.drawVerts.size(), tuned.drawVerts.size());
    for (size_t v = 0; v < plain.drawVerts.size(); ++v)
        EXPECT_EQ(std::memcmp(plain.drawVerts[v].color, tuned.drawVerts[v].color, 4), 0);
}

TEST(Dirt, NoDirtyShaderIsNotDarkened) {
    // Every surface of pointlights is gray50: with q3map_noDirty on it, -dirty changes nothing.
    auto noDirty = [](std::string text) {
        const std::string head = "textures/q3light_test/gray50\n{\n";
        const size_t at = text.find(head);
        EXPECT_NE(at, std::string::npos);
        if (at != std::string::npos) text.insert(at + head.size(), "\tq3map_noDirty\n");
        return text;
    };
    const bsp::Bsp plain = compileWithShaders("", noDirty);
    const bsp::Bsp dirty = compileWithShaders("-dirty", noDirty);
    EXPECT_EQ(plain.lightmaps, dirty.lightmaps);
}

TEST(Dirt, FactorFormula) {
    const q3l::DirtSettings defaults;
    EXPECT_FLOAT_EQ(q3l::dirtFactor(0.0f, defaults), 1.0f);
    EXPECT_FLOAT_EQ(q3l::dirtFactor(0.25f, defaults), 0.75f);
    q3l::DirtSettings s;
    s.gain = 2.0f;
    s.scale = 2.0f;
    EXPECT_FLOAT_EQ(q3l::dirtFactor(0.5f, s), 0.5f); // 1 − 2 · 0.5²
    EXPECT_FLOAT_EQ(q3l::dirtFactor(0.9f, s), 0.0f); // clamped
    // Directions: mode 0 is 49 fixed unit vectors within 88° of +z; mode 1 64, seeded.
    const auto ordered = q3l::dirtDirections(0, 7);
    ASSERT_EQ(ordered.size(), 49u);
    for (const glm::vec3& d : ordered) {
        EXPECT_NEAR(glm::length(d), 1.0f, 1e-5f);
        EXPECT_GE(d.z, std::cos(88.0f * 3.14159265f / 180.0f) - 1e-5f);
    }
    EXPECT_EQ(q3l::dirtDirections(1, 7).size(), 64u);
    EXPECT_EQ(q3l::dirtDirections(1, 7), q3l::dirtDirections(1, 7));
    EXPECT_NE(q3l::dirtDirections(1, 7), q3l::dirtDirections(1, 8));
}

} // namespace
