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
#include "q3light/sampling.h"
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

// The dirt of the sun map's floor centre, lit with -dirtdebug (the lightmap holds 255 × the dirt factor):
// the room is 1024 × 1024 × 512 with a sky ceiling, and q3map2's dirt rays stop where they enter the BSP's
// solid space, sky brushes too. So with -dirtdepth 1024 the 49 ordered rays from 1 unit above the floor
// reach the ceiling or a wall at distances the box gives, and every one of them counts.
TEST(Dirt, SkyBrushesDarkenAsSolidDoesAndDirtDebugShowsTheFactor) {
    constexpr float kDepth = 1024.0f, kHalf = 512.0f, kCeiling = 512.0f, kLift = 1.0f;
    const glm::vec3 origin(0.0f, 0.0f, kLift);
    glm::vec3 t, b;
    q3l::sampling::upVectorFrame(kUp, t, b);
    const std::vector<glm::vec3> directions = q3l::dirtDirections(0, 0);
    float occlusion = 0.0f, skyShare = 0.0f;
    for (const glm::vec3& d : directions) {
        const glm::vec3 w = t * d.x + b * d.y + kUp * d.z;
        float hit = (kCeiling - origin.z) / w.z; // the sky
        bool sky = true;
        for (int axis = 0; axis < 2; ++axis)
            if (std::abs(w[axis]) > 1e-6f && (kHalf - std::abs(origin[axis])) / std::abs(w[axis]) < hit) {
                hit = (kHalf - std::abs(origin[axis])) / std::abs(w[axis]);
                sky = false;
            }
        if (hit >= kDepth) continue;
        occlusion += 1.0f - hit / kDepth;
        if (sky) skyShare += 1.0f - hit / kDepth;
    }
    occlusion /= float(directions.size());
    skyShare /= float(directions.size());
    const float expected = 255.0f * (1.0f - occlusion);
    const bsp::Bsp debug = q3test::compileTestMap("sun", "-dirty -dirtdebug -dirtdepth 1024 -nogrid");
    const float centre = luminance(sample(debug, glm::vec3(0.0f, 0.0f, 0.0f), kUp));
    std::printf(
        "[measured] floor centre dirt %.2f of 255, expected %.2f (the sky's part of the occlusion %.3f)\n",
        centre, expected, skyShare);
    ASSERT_GT(skyShare, 0.1f) << "the test needs rays that reach the sky first";
    EXPECT_NEAR(centre, expected, 2.0f);
    // Without -dirtdebug the same factor darkens the light: the lit floor is the plain floor times it.
    const bsp::Bsp plain = q3test::compileTestMap("sun", "-nogrid");
    const bsp::Bsp dirty = q3test::compileTestMap("sun", "-dirty -dirtdepth 1024 -nogrid");
    const float plainCentre = luminance(sample(plain, glm::vec3(0.0f), kUp));
    ASSERT_GT(plainCentre, 20.0f);
    EXPECT_NEAR(luminance(sample(dirty, glm::vec3(0.0f), kUp)), plainCentre * centre / 255.0f, 2.0f);
}
