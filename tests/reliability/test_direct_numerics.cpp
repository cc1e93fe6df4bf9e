// Numerical robustness of direct light on purpose-built scenes (SceneBuilder): sample points exactly on
// edges and on coincident surfaces, a light exactly on a surface and one inside solid, thin walls, a patch
// standing on a brush, and maps at the coordinate limits (±65536). Expected values come from symmetry
// (two points the point light reaches at the same distance and angle must get the same light) or from
// the point-light formula value = light · 7500 · cos θ / d² (docs/lightmaps.md).
#include <cmath>
#include <cstdlib>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "reliability/process.h"
#include "reliability/scene_builder.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using q3rel::lightmapOfSurfaceAt;
using q3rel::SceneBuilder;

constexpr float kIntensity = 300.0f;

float pointLight(const glm::vec3& light, const glm::vec3& point, const glm::vec3& normal) {
    const glm::vec3 d = light - point;
    const float dist = glm::length(d);
    const float c = glm::dot(normal, d / dist);
    return c <= 0.0f ? 0.0f : kIntensity * 7500.0f * c / (std::max(dist, 16.0f) * std::max(dist, 16.0f));
}

float luma(const glm::vec3& c) {
    return (c.r + c.g + c.b) / 3.0f;
}

// The lightmap value of a surface at a point; fails the test when the surface does not cover it.
float at(const bsp::Bsp& b, int surface, const glm::vec3& p) {
    const auto v = lightmapOfSurfaceAt(b, surface, p);
    if (!v) {
        ADD_FAILURE() << "surface " << surface << " has no lightmap at (" << p.x << " " << p.y << " " << p.z
                      << ")";
        return -1.0f;
    }
    for (int k = 0; k < 3; ++k)
        EXPECT_TRUE(std::isfinite((*v)[k]) && (*v)[k] >= 0.0f && (*v)[k] <= 255.0f);
    return luma(*v);
}

// Where the scenes are written: a temporary folder, or $Q3REL_SCENES (kept, to look at them afterwards).
fs::path scenesRoot() {
    static const fs::path root = [] {
        if (const char* keep = std::getenv("Q3REL_SCENES")) {
            fs::create_directories(keep);
            return fs::path(keep);
        }
        return q3test::tempDir("numerics");
    }();
    return root;
}

// The room every scene starts from: inside [-256, 256]² × [0, 256], 16-unit solid walls, inner faces drawn.
// Surfaces 0..5: floor, ceiling, -x, +x, -y, +y walls.
SceneBuilder roomScene(const glm::vec3& offset = glm::vec3(0.0f)) {
    SceneBuilder s;
    s.room(offset + glm::vec3(-256, -256, 0), offset + glm::vec3(256, 256, 256));
    return s;
}

constexpr int kFloor = 0, kPlusXWall = 3;

// Points on a floor/wall edge and on coincident surfaces get the light their symmetric twins get.
TEST(DirectNumerics, EdgeAndCoincidentSamplesAreLitLikeTheirTwins) {
    SceneBuilder s = roomScene();
    // A second floor exactly on the first, over its middle.
    const int twin = s.quad({-64, -64, 0}, {128, 0, 0}, {0, 128, 0}, {0, 0, 1});
    const glm::vec3 light(128, 0, 64);
    s.light(light, kIntensity);
    const bsp::Bsp b = q3rel::compile(s.write(scenesRoot(), "edges"), "");
    ASSERT_FALSE(b.surfaces.empty());

    // Floor: the point where it meets the +x wall (128 from the light's foot) and its mirror image.
    const float junction = at(b, kFloor, {256, 0, 0}), mirror = at(b, kFloor, {0, 0, 0});
    EXPECT_NEAR(mirror, pointLight(light, {0, 0, 0}, {0, 0, 1}), 0.1f * mirror + 2.0f);
    EXPECT_GE(junction, 0.85f * mirror) << "the floor is darkened where it meets the wall";
    EXPECT_LE(junction, 1.25f * mirror);
    // Wall: its bottom edge (on the floor) and the point as far above the light as the edge is below.
    const float bottom = at(b, kPlusXWall, {256, 0, 0}), top = at(b, kPlusXWall, {256, 0, 128});
    EXPECT_NEAR(top, pointLight(light, {256, 0, 128}, {-1, 0, 0}), 0.1f * top + 2.0f);
    EXPECT_GE(bottom, 0.85f * top) << "the wall is darkened where it meets the floor";
    EXPECT_LE(bottom, 1.25f * top);
    // Wall corner at the -y wall: the same distance as the point at +y.
    EXPECT_NEAR(at(b, kPlusXWall, {256, -256, 64}), at(b, kPlusXWall, {256, 256, 64}), 3.0f);
    // Coincident floors: both lit as the one floor would be.
    for (const glm::vec3 p : {glm::vec3(0, 0, 0), glm::vec3(60, 60, 0), glm::vec3(-64, 0, 0)}) {
        const float a = at(b, kFloor, p), c = at(b, twin, p);
        EXPECT_NEAR(c, a, 0.1f * a + 2.0f) << "coincident surface at " << p.x << " " << p.y;
        EXPECT_NEAR(a, pointLight(light, p, {0, 0, 1}), 0.1f * a + 2.0f) << p.x << " " << p.y;
    }
}

// A light exactly on the floor: the floor sees it edge-on (no light), the walls as usual.
TEST(DirectNumerics, LightExactlyOnASurface) {
    SceneBuilder s = roomScene();
    const glm::vec3 light(0, 0, 0);
    s.light(light, kIntensity);
    const bsp::Bsp b = q3rel::compile(s.write(scenesRoot(), "onsurface"), "");
    ASSERT_FALSE(b.surfaces.empty());
    for (const glm::vec3 p : {glm::vec3(0, 0, 0), glm::vec3(8, 0, 0), glm::vec3(100, 50, 0)})
        EXPECT_LT(at(b, kFloor, p), 4.0f) << "grazing light on the floor at " << p.x << " " << p.y;
    for (const glm::vec3 p : {glm::vec3(256, 0, 32), glm::vec3(256, 0, 128), glm::vec3(256, 100, 64)}) {
        const float want = pointLight(light, p, {-1, 0, 0});
        const float got = at(b, kPlusXWall, p);
        EXPECT_NEAR(got, want, 0.15f * want + 2.0f) << "wall at " << p.y << " " << p.z;
    }
}

// A light inside a solid wall lights nothing in the room.
TEST(DirectNumerics, LightInsideSolidDoesNotLeak) {
    SceneBuilder s = roomScene();
    s.light({264, 0, 64}, kIntensity); // inside the +x wall slab [256, 272]
    const bsp::Bsp b = q3rel::compile(s.write(scenesRoot(), "insolid"), "");
    ASSERT_FALSE(b.surfaces.empty());
    for (const glm::vec3 p : {glm::vec3(0, 0, 0), glm::vec3(250, 0, 0), glm::vec3(255.9f, 10, 0)})
        EXPECT_LT(at(b, kFloor, p), 3.0f) << "light leaks out of the solid onto the floor at " << p.x;
    EXPECT_LT(at(b, kPlusXWall, {256, 0, 64}), 3.0f);
    EXPECT_LT(at(b, 2, {-256, 0, 64}), 3.0f) << "the far wall is lit through the solid";
}

// A 2-unit brush splits the room: the side without the light stays dark, up to the wall itself.
TEST(DirectNumerics, ThinWallDoesNotLeak) {
    SceneBuilder s;
    s.room({-256, -256, 0}, {256, 256, 256});
    // The room's one floor quad would span both sides: light each side's own floor instead.
    const int left = s.quad({-256, -256, 0.0f}, {256, 0, 0}, {0, 512, 0}, {0, 0, 1});
    const int right = s.quad({2, -256, 0.0f}, {254, 0, 0}, {0, 512, 0}, {0, 0, 1});
    s.drawnBox({0, -256, 0}, {2, 256, 256});
    const glm::vec3 light(-128, 0, 64);
    s.light(light, kIntensity);
    const bsp::Bsp b = q3rel::compile(s.write(scenesRoot(), "thinwall"), "");
    ASSERT_FALSE(b.surfaces.empty());
    const float lit = at(b, left, {-2, 0, 0});
    EXPECT_NEAR(lit, pointLight(light, {-2, 0, 0}, {0, 0, 1}), 0.15f * lit + 2.0f);
    for (float x : {2.0f, 3.0f, 6.0f, 12.0f, 64.0f, 200.0f})
        EXPECT_LT(at(b, right, {x, 0, 0}), 3.0f) << "light leaks through the thin wall at x = " << x;
}

// A flat patch standing on the floor brush: its bottom edge (where it meets the brush) gets the light its
// top edge gets (the light is level with its middle), and the floor in front of it is not darkened.
TEST(DirectNumerics, PatchMeetingABrushDoesNotBleedShadow) {
    SceneBuilder s = roomScene();
    const int patch = s.flatPatch({128, -64, 0}, {0, 128, 0}, {0, 0, 128}, {-1, 0, 0});
    const glm::vec3 light(0, 0, 64);
    s.light(light, kIntensity);
    const bsp::Bsp b = q3rel::compile(s.write(scenesRoot(), "patch"), "-patchshadows");
    ASSERT_FALSE(b.surfaces.empty());
    ASSERT_GE(b.surfaces.at(size_t(patch)).lightmapNum, 0) << "the patch got no lightmap";
    const float top = at(b, patch, {128, 0, 128}), bottom = at(b, patch, {128, 0, 0}),
                middle = at(b, patch, {128, 0, 64});
    EXPECT_NEAR(middle, pointLight(light, {128, 0, 64}, {-1, 0, 0}), 0.15f * middle + 2.0f);
    EXPECT_GE(bottom, 0.85f * top) << "the patch is darkened where it meets the floor";
    EXPECT_LE(bottom, 1.2f * top);
    // Floor just in front of the patch against its mirror image behind the light.
    const float front = at(b, kFloor, {126, 0, 0}), twin = at(b, kFloor, {-126, 0, 0});
    EXPECT_GE(front, 0.85f * twin) << "the patch's shadow bleeds onto the floor in front of it";
    // And behind it the patch casts its shadow (-patchshadows).
    EXPECT_LT(at(b, kFloor, {200, 0, 0}), 0.2f * twin);
}

// The same room at the corners of the ±65536 world: the same light, within a byte or two.
TEST(DirectNumerics, CoordinateLimitsGiveTheSameLight) {
    const glm::vec3 light(128, 0, 64);
    auto lit = [&](const glm::vec3& offset, const std::string& name) {
        SceneBuilder s = roomScene(offset);
        s.light(offset + light, kIntensity);
        return q3rel::compile(s.write(scenesRoot(), name), "");
    };
    const bsp::Bsp centre = lit(glm::vec3(0.0f), "limits_centre");
    ASSERT_FALSE(centre.surfaces.empty());
    // The walls' outer faces reach exactly ±65536.
    for (const glm::vec3 offset : {glm::vec3(65264, 65264, 65264), glm::vec3(-65264, 65264, -65520)}) {
        const bsp::Bsp far = lit(offset, offset.x > 0 ? "limits_plus" : "limits_minus");
        ASSERT_FALSE(far.surfaces.empty());
        for (const glm::vec3 p :
             {glm::vec3(0, 0, 0), glm::vec3(256, 0, 0), glm::vec3(-200, 150, 0), glm::vec3(100, -256, 0)})
            EXPECT_NEAR(at(far, kFloor, offset + p), at(centre, kFloor, p), 3.0f)
                << "floor at " << p.x << " " << p.y;
        for (const glm::vec3 p : {glm::vec3(256, 0, 0), glm::vec3(256, 0, 128), glm::vec3(256, 200, 250)})
            EXPECT_NEAR(at(far, kPlusXWall, offset + p), at(centre, kPlusXWall, p), 3.0f)
                << "wall at " << p.y << " " << p.z;
    }
}

// One floor spanning the whole world, -65536 to 65536: lit in bounded time and memory, brightest under
// the light, never brighter far away.
TEST(DirectNumerics, WorldSpanningFloorIsLitSensibly) {
    SceneBuilder s;
    s.solidBox({-65536, -65536, -16}, {65536, 65536, 0});
    const int floor = s.quad({-65536, -65536, 0}, {131072, 0, 0}, {0, 131072, 0}, {0, 0, 1});
    s.light({0, 0, 256}, 30000.0f);
    q3rel::ProcessOptions o;
    const fs::path map = s.write(scenesRoot(), "worldfloor");
    o.argv = {q3test::q3lightBinary(), "-light", "-fs_basepath", scenesRoot().string(), map.string()};
    o.timeoutSeconds = 120;
    o.addressSpaceBytes = uint64_t(4) << 30;
    const q3rel::ProcessResult r = q3rel::runProcess(o);
    ASSERT_EQ(r.exitCode, 0) << r.describe() << "\n" << r.output;
    EXPECT_LT(r.maxRssKiB, 3L << 20) << r.describe();
    const bsp::Bsp b = bsp::readBsp(fs::path(map).replace_extension(".bsp").string());
    const float under = at(b, floor, {0, 0, 0});
    EXPECT_GT(under, 0.0f);
    float previous = under;
    for (float x : {4096.0f, 16384.0f, 65535.0f}) {
        const float v = at(b, floor, {x, 0, 0});
        EXPECT_LE(v, previous + 1.0f) << "brighter farther from the light at x = " << x;
        previous = v;
    }
    EXPECT_LT(at(b, floor, {-65535, -65535, 0}), 1.0f);
}

} // namespace
