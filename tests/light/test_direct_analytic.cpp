// Direct light on the analytic test maps against closed-form answers (see maps/testmaps and
// shared/README.md). The reference values are computed here from the light model's equations, with an
// independent visibility test, not taken from the compiler.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>
#include <gtest/gtest.h>

#include "q3light/lightgrid.h"
#include "q3light/lights.h"
#include "support/test_support.h"

namespace {

constexpr float kPi = 3.14159265358979f;

// The light a lightmap byte stands for: bytes are truncated (q3map2's ColorToBytes), so b holds [b, b + 1)
// and its middle is the estimate.
glm::vec3 lightOf(const glm::vec3& bytes) {
    return bytes + glm::vec3(0.5f);
}

// Segment–box overlap (slab test), for the pillar's shadow.
bool segmentHitsBox(glm::vec3 a, glm::vec3 b, glm::vec3 lo, glm::vec3 hi) {
    float t0 = 0.0f, t1 = 1.0f;
    const glm::vec3 d = b - a;
    for (int k = 0; k < 3; ++k) {
        if (std::abs(d[k]) < 1e-9f) {
            if (a[k] < lo[k] || a[k] > hi[k]) return false;
            continue;
        }
        float u0 = (lo[k] - a[k]) / d[k], u1 = (hi[k] - a[k]) / d[k];
        if (u0 > u1) std::swap(u0, u1);
        t0 = std::max(t0, u0);
        t1 = std::min(t1, u1);
        if (t0 > t1) return false;
    }
    return true;
}

struct TestLight {
    glm::vec3 origin;
    float light;
    glm::vec3 color;
    bool linear = false;
    bool spot = false;
    glm::vec3 target{0.0f};
    float radius = 64.0f;
};

// The q3map2 point-light model (shared/README.md), written out again for the test.
glm::vec3 pointLightAt(const TestLight& l, glm::vec3 p, glm::vec3 n) {
    const glm::vec3 d = l.origin - p;
    const float dist = glm::length(d);
    const float cosTheta = glm::dot(n, d / dist);
    if (cosTheta <= 0.0f) return glm::vec3(0.0f);
    const float photons = l.light * 7500.0f;
    // A linear light (spawnflags 1) has no angle term in q3map2's Quake 3 model.
    float value = l.linear ? photons / 8000.0f - dist
                           : photons * cosTheta / (std::max(dist, 16.0f) * std::max(dist, 16.0f));
    if (l.spot) {
        const glm::vec3 axis = glm::normalize(l.target - l.origin);
        const float along = glm::dot(p - l.origin, axis);
        const float cone = (l.radius + 16.0f) / glm::length(l.target - l.origin) * along;
        const float off = glm::length((p - l.origin) - axis * along);
        if (along <= 0.0f || off >= cone) return glm::vec3(0.0f);
        if (off > cone - 32.0f) value *= (cone - off) / 32.0f;
    }
    // q3map2's point lights drop a contribution of 1.0 or less (their "fast" flag, on by default).
    if (value <= 1.0f) return glm::vec3(0.0f);
    return l.color * value;
}

// Form factor from a point to a parallel rectangle with one corner straight above it (sides a, b, height h).
double cornerFormFactor(double a, double b, double h) {
    const double A = a / h, B = b / h;
    return (A / std::sqrt(1 + A * A) * std::atan(B / std::sqrt(1 + A * A)) +
            B / std::sqrt(1 + B * B) * std::atan(A / std::sqrt(1 + B * B))) /
           (2.0 * kPi);
}

// Point at (x, y) below the rectangle [x0,x1]×[y0,y1] at height h, by superposition of corner rectangles.
double parallelRectFormFactor(double x, double y, double x0, double x1, double y0, double y1, double h) {
    auto signedCorner = [&](double dx, double dy) {
        const double s = (dx < 0 ? -1.0 : 1.0) * (dy < 0 ? -1.0 : 1.0);
        return s * cornerFormFactor(std::abs(dx), std::abs(dy), h);
    };
    return signedCorner(x1 - x, y1 - y) - signedCorner(x0 - x, y1 - y) - signedCorner(x1 - x, y0 - y) +
           signedCorner(x0 - x, y0 - y);
}

void expectNear(const glm::vec3& got, const glm::vec3& want, float tolerance, const std::string& where) {
    for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(got[k], want[k], tolerance) << where << " channel " << k;
}

} // namespace

TEST(DirectAnalytic, PointLightsMatchTheFormulaWithPillarShadows) {
    const bsp::Bsp lit = q3test::compileTestMap("pointlights", "");
    const std::vector<TestLight> lights = {
        {{-256, -256, 256}, 300, {1, 1, 1}},
        {{256, -256, 256}, 500, {1, 0.5f, 0.2f}},
        {{-256, 256, 256}, 300, {1, 1, 1}, true},
        {{256, 256, 320}, 1000, {1, 1, 1}, false, true, {256, 256, 8}, 96},
    };
    const glm::vec3 pillarLo(-64, -64, 0), pillarHi(64, 64, 512);
    int checked = 0, shadowed = 0;
    for (int y = -448; y <= 448; y += 64)
        for (int x = -448; x <= 448; x += 64) {
            const glm::vec3 p(float(x), float(y), 0.0f);
            if (std::abs(x) <= 80 && std::abs(y) <= 80) continue; // under and at the pillar's foot
            glm::vec3 want(0.0f);
            for (const TestLight& l : lights) {
                if (segmentHitsBox(p + glm::vec3(0, 0, 0.5f), l.origin, pillarLo, pillarHi)) {
                    ++shadowed;
                    continue;
                }
                want += pointLightAt(l, p, {0, 0, 1});
            }
            want = glm::min(want, glm::vec3(255.0f));
            const auto got = q3test::lightmapAt(lit, p, {0, 0, 1});
            ASSERT_TRUE(got) << "no lightmapped floor at " << x << " " << y;
            expectNear(*got, want, 1.0f + 0.01f * std::max({want.x, want.y, want.z}),
                       "floor " + std::to_string(x) + " " + std::to_string(y));
            ++checked;
        }
    EXPECT_GT(checked, 150);
    EXPECT_GT(shadowed, 10); // the pillar really shadows some of the points checked
}

TEST(DirectAnalytic, SpotlightConeIsLitInsideAndDarkOutside) {
    const bsp::Bsp lit = q3test::compileTestMap("pointlights", "");
    // On the axis: the spot (1000 · 7500 / 320²) plus the other lights; 160 units off axis: no spot.
    const TestLight spot{{256, 256, 320}, 1000, {1, 1, 1}, false, true, {256, 256, 8}, 96};
    const auto onAxis = q3test::lightmapAt(lit, {256, 256, 0}, {0, 0, 1});
    const auto outside = q3test::lightmapAt(lit, {416, 256, 0}, {0, 0, 1});
    ASSERT_TRUE(onAxis && outside);
    const float spotOnAxis = pointLightAt(spot, {256, 256, 0}, {0, 0, 1}).x;
    EXPECT_NEAR(spotOnAxis, 73.24f, 0.05f);
    EXPECT_GT(onAxis->x - outside->x, spotOnAxis * 0.7f);
}

// The sun court with the sky shader's q3map_sun replaced by `skyLines` (a q3map_skylight), lit.
bsp::Bsp compileSkyCourt(const std::string& tag, const std::string& skyLines) {
    namespace fs = std::filesystem;
    const fs::path dir = q3test::tempDir(tag);
    fs::copy(q3test::testMapsBase(), dir, fs::copy_options::recursive);
    const fs::path script = dir / "baseq3" / "scripts" / "q3light_test.shader";
    std::string text;
    {
        std::ifstream in(script);
        text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    const std::string sun = "q3map_sun 1 1 1 200 45 60";
    EXPECT_NE(text.find(sun), std::string::npos);
    if (text.find(sun) != std::string::npos) text.replace(text.find(sun), sun.size(), skyLines);
    std::ofstream(script) << text;
    const fs::path map = dir / "baseq3" / "maps" / "sun.map";
    std::string output;
    EXPECT_EQ(
        q3test::run(q3test::q3lightBinary() + " -light -fs_basepath " + dir.string() + " " + map.string(),
                    &output),
        0)
        << output;
    return bsp::readBsp((dir / "baseq3" / "maps" / "sun.bsp").string());
}

// The sun court lit by a white sky dome (q3map_skylight 100 8) instead of its sun. A floor point sees the
// sky through the court's open top, the 1024² square at the walls' height 512: it gets q3map2's sum over
// its 197 suns of 100/197 each, cosine-weighted, of those whose ray leaves through the opening (the sky box
// has no images: the dome takes q3map_lightRGB).
TEST(DirectAnalytic, SkyDomeLightsTheCourtThroughItsOpening) {
    const bsp::Bsp lit = compileSkyCourt("map_skydome", "q3map_skylight 100 8\n\tq3map_lightRGB 1 1 1");
    const std::vector<q3l::SunLight> suns = q3l::skyDomeSuns(100.0f, 8, glm::vec3(1.0f));
    auto want = [&](double x, double y) {
        double sum = 0;
        for (const q3l::SunLight& s : suns) {
            const double t = 512 / double(s.direction.z); // up to the opening's height
            const double hx = x + t * s.direction.x, hy = y + t * s.direction.y;
            if (std::abs(hx) < 512 && std::abs(hy) < 512) sum += s.intensity * s.direction.z;
        }
        return sum;
    };
    double sumError = 0, sumWant = 0, worst = 0;
    int samples = 0;
    for (int i = -7; i <= 7; ++i)
        for (int j = -7; j <= 7; ++j) {
            const glm::vec3 p(float(i) * 64.0f + 5.0f, float(j) * 64.0f - 3.0f, 0.0f);
            const auto bytes = q3test::lightmapAt(lit, p, {0, 0, 1});
            ASSERT_TRUE(bytes);
            const std::optional<glm::vec3> got = lightOf(*bytes);
            const double w = want(p.x, p.y);
            // Each sun is 0.51 units: between luxel centres a sun's shadow edge can sit on either side.
            EXPECT_NEAR(got->x, w, 1.5 + 0.01 * w) << "at " << p.x << " " << p.y;
            sumError += got->x - w;
            sumWant += w;
            worst = std::max(worst, std::abs(got->x - w));
            ++samples;
        }
    EXPECT_LT(std::abs(sumError) / sumWant, 0.01) << samples << " luxels";
    std::printf("sky dome court: %d floor luxels, mean error %+.2f %%, worst %.2f units\n", samples,
                100.0 * sumError / sumWant, worst);
}

// Without q3map_lightRGB a sky dome takes the colour of the sky shader's image (q3map_lightimage
// sky.tga, (128, 160, 255)) normalised to a largest channel of 1, as surface lights do.
TEST(DirectAnalytic, SkyDomeTakesTheSkyImagesColour) {
    const bsp::Bsp lit = compileSkyCourt("map_skydome_colour", "q3map_skylight 400 3");
    // (The test sky has no skyparms far box, so the dome takes the shader's colour, not its images'.)
    for (glm::vec3 p : {glm::vec3(0, 0, 0), glm::vec3(-256, 128, 0), glm::vec3(300, -300, 0)}) {
        const auto bytes = q3test::lightmapAt(lit, p, {0, 0, 1});
        ASSERT_TRUE(bytes);
        const std::optional<glm::vec3> got = lightOf(*bytes);
        ASSERT_GT(got->z, 10.0f);
        // Each byte is within half a unit of its middle: the ratio within 0.5 (1 + ratio) / z of it more.
        for (auto [channel, ratio] : {std::pair{got->x, 128.0f / 255.0f}, std::pair{got->y, 160.0f / 255.0f}})
            EXPECT_NEAR(channel / got->z, ratio, 0.02f + 0.5f * (1.0f + ratio) / got->z);
    }
}

TEST(DirectAnalytic, SunLightsTheCourtAndTheWallsFacingIt) {
    const bsp::Bsp lit = q3test::compileTestMap("sun", "");
    // Floor: 200 · sin 60° where the sky is in view along the sun direction.
    const float floorWant = 200.0f * std::sin(60.0f * kPi / 180.0f);
    for (glm::vec3 p :
         {glm::vec3(0, 0, 0), glm::vec3(-256, -256, 0), glm::vec3(128, -64, 0), glm::vec3(-400, 96, 0)}) {
        const auto got = q3test::lightmapAt(lit, p, {0, 0, 1});
        ASSERT_TRUE(got);
        expectNear(*got, glm::vec3(floorWant), 1.5f, "sun floor");
    }
    // Walls at x = -512 (normal +x) and y = -512 (normal +y): 200 · cos60° · cos45°.
    const float wallWant = 200.0f * 0.5f * std::cos(45.0f * kPi / 180.0f);
    for (auto [p, n] : {std::pair{glm::vec3(-512, 0, 256), glm::vec3(1, 0, 0)},
                        std::pair{glm::vec3(0, -512, 256), glm::vec3(0, 1, 0)}}) {
        const auto got = q3test::lightmapAt(lit, p, n);
        ASSERT_TRUE(got);
        expectNear(*got, glm::vec3(wallWant), 1.5f, "sun wall");
    }
    // The walls facing away from the sun, and the floor in the shadow of the +x wall, get nothing.
    const auto away = q3test::lightmapAt(lit, {512, 0, 256}, {-1, 0, 0});
    ASSERT_TRUE(away);
    EXPECT_LT(away->x, 0.5f);
    const auto shadow = q3test::lightmapAt(lit, {480, 480, 0}, {0, 0, 1});
    ASSERT_TRUE(shadow);
    EXPECT_LT(shadow->x, 0.5f);
}

TEST(DirectAnalytic, AreaLightGivesTheExactFormFactorOnTheFloor) {
    for (auto [map, value] : {std::pair{"plates", 100.0}, std::pair{"plates_bright", 1000.0}}) {
        const bsp::Bsp lit = q3test::compileTestMap(map, "-backsplash 0 0");
        int checked = 0;
        for (int y = -240; y <= 240; y += 48)
            for (int x = -240; x <= 240; x += 48) {
                const double f = parallelRectFormFactor(x, y, -128, 128, -128, 128, 256);
                const float want = std::min(float(0.75 * value * f), 255.0f);
                const auto bytes = q3test::lightmapAt(lit, glm::vec3(float(x), float(y), 0.0f), {0, 0, 1});
                ASSERT_TRUE(bytes) << map << " " << x << " " << y;
                // A clamped 255 stands for 255.
                const glm::vec3 got = want >= 255.0f ? *bytes : lightOf(*bytes);
                EXPECT_NEAR(got.x, want, 0.75f + 0.01f * want) << map << " at " << x << " " << y;
                ++checked;
            }
        EXPECT_EQ(checked, 121);
    }
    // The values the test-map README states, as a cross-check of the reference itself.
    EXPECT_NEAR(0.75 * 100 * parallelRectFormFactor(0, 0, -128, 128, -128, 128, 256), 17.96, 0.01);
    EXPECT_NEAR(0.75 * 1000 * parallelRectFormFactor(128, 0, -128, 128, -128, 128, 256), 135.3, 0.1);
}

// The default backsplash (shared/README.md): a copy of the emitter 23 units in front of it, facing back,
// with 0.35 of its value. It lights the emitter's own face by the exact form factor of that copy and adds
// nothing to the floor (it faces away from it).
TEST(DirectAnalytic, BacksplashLightsTheEmitterAndNotTheFloor) {
    const bsp::Bsp lit = q3test::compileTestMap("plates", "");
    int checked = 0;
    for (int y = -112; y <= 112; y += 32)
        for (int x = -112; x <= 112; x += 32) {
            const double f = parallelRectFormFactor(x, y, -128, 128, -128, 128, 23);
            const float want = float(0.75 * 0.35 * 100 * f);
            const auto got = q3test::lightmapAt(lit, glm::vec3(float(x), float(y), 256.0f), {0, 0, -1});
            ASSERT_TRUE(got) << "emitter at " << x << " " << y;
            EXPECT_NEAR(lightOf(*got).x, want, 0.75f + 0.02f * want) << "emitter at " << x << " " << y;
            const double floorF = parallelRectFormFactor(x, y, -128, 128, -128, 128, 256);
            const auto floor = q3test::lightmapAt(lit, glm::vec3(float(x), float(y), 0.0f), {0, 0, 1});
            ASSERT_TRUE(floor);
            EXPECT_NEAR(lightOf(*floor).x, 0.75 * 100 * floorF, 0.75 + 0.01 * 0.75 * 100 * floorF)
                << "floor at " << x << " " << y;
            ++checked;
        }
    EXPECT_EQ(checked, 64);
    // The emitter's centre: F = 0.974 of the copy 23 units away.
    EXPECT_NEAR(0.75 * 0.35 * 100 * parallelRectFormFactor(0, 0, -128, 128, -128, 128, 23), 25.57, 0.01);
}

TEST(DirectAnalytic, FurnaceDirectLightIsUniformInsideTheFaces) {
    // Six emitting faces, backsplash off: each inner point sees emitters over its whole hemisphere, so
    // E = 0.75 · 50 · ΣF = 37.5 everywhere more than 8 units from a wall. Nearer, q3map2's model takes a
    // wall's form factor from 8 units out of that wall (its "pushed origin", so that surfaces meeting an
    // emitter do not go black at the seam): the sum is no longer exact there, a little low. At a corner,
    // whose luxel is sampled on both walls' planes, q3map2 reads 27 (2.5.17n, `-backsplash 0 0`, all four
    // corners).
    const bsp::Bsp lit = q3test::compileTestMap("furnace", "-backsplash 0 0");
    int checked = 0;
    for (int b = -256; b <= 256; b += 32)
        for (int a = -256; a <= 256; a += 32) {
            const auto got = q3test::lightmapAt(lit, glm::vec3(float(a), float(b), 0.0f), {0, 0, 1});
            if (!got) continue;
            const bool inside = std::abs(a) < 240 && std::abs(b) < 240;
            const bool corner = std::abs(a) == 256 && std::abs(b) == 256;
            if (inside)
                expectNear(*got, glm::vec3(37.5f), 1.0f,
                           "furnace floor " + std::to_string(a) + " " + std::to_string(b));
            else
                EXPECT_GT(got->x, corner ? 27.0f - 1.0f : 0.85f * 37.5f) << "furnace floor " << a << " " << b;
            EXPECT_LE(got->x, 38.0f);
            ++checked;
        }
    EXPECT_GT(checked, 200);
}

TEST(DirectAnalytic, FarFromTheOriginThePrecisionHolds) {
    // 256³ room centred at 60000³, a 150 light at its centre: face centres get 150 · 7500 / 127² (a luxel's
    // light is gathered one unit off its surface, q3map2's lightmap sample offset).
    const bsp::Bsp lit = q3test::compileTestMap("stress_huge", "");
    const float want = 150.0f * 7500.0f / (127.0f * 127.0f);
    const glm::vec3 c(60000.0f);
    for (auto [offset, n] : {std::pair{glm::vec3(0, 0, -128), glm::vec3(0, 0, 1)},
                             std::pair{glm::vec3(0, 0, 128), glm::vec3(0, 0, -1)},
                             std::pair{glm::vec3(-128, 0, 0), glm::vec3(1, 0, 0)},
                             std::pair{glm::vec3(0, 128, 0), glm::vec3(0, -1, 0)}}) {
        const auto got = q3test::lightmapAt(lit, c + offset, n);
        ASSERT_TRUE(got);
        expectNear(*got, glm::vec3(want), 1.0f, "stress_huge face");
    }
}

TEST(DirectAnalytic, TinyGeometryStaysFinite) {
    const bsp::Bsp lit = q3test::compileTestMap("stress_tiny", "");
    int lightmapped = 0;
    for (const bsp::Surface& s : lit.surfaces) {
        if (s.lightmapNum < 0) continue;
        ++lightmapped;
        EXPECT_GE(s.lightmapWidth, 1);
        EXPECT_GE(s.lightmapHeight, 1);
        EXPECT_LE(s.lightmapX + s.lightmapWidth, bsp::kLightmapSize);
        EXPECT_LE(s.lightmapY + s.lightmapHeight, bsp::kLightmapSize);
    }
    EXPECT_GT(lightmapped, 0);
    for (const bsp::DrawVert& v : lit.drawVerts) {
        EXPECT_TRUE(std::isfinite(v.lightmap[0]) && std::isfinite(v.lightmap[1]));
        EXPECT_GE(v.lightmap[0], 0.0f);
        EXPECT_LE(v.lightmap[0], 1.0f);
    }
}

// The light grid of the sun court: a cell the sun reaches gets the sun's 200 as its directed colour (a model
// facing the sun) and the sun's direction; its ambient is q3map2's quarter of the light off that direction,
// none here, written as 1 because the engine skips cells whose ambient is black (lightgrid.h). A cell in
// a wall's shadow gets nothing. As q3map2 2.5.17n does, the directed byte is exactly 200.
TEST(DirectAnalytic, SunlitGridCellsHoldTheSunAsDirectedLight) {
    const bsp::Bsp lit = q3test::compileTestMap("sun", "");
    const float elevation = glm::radians(60.0f), azimuth = glm::radians(45.0f);
    const glm::vec3 sun(std::cos(azimuth) * std::cos(elevation), std::sin(azimuth) * std::cos(elevation),
                        std::sin(elevation));
    int sunlit = 0, dark = 0;
    for (const bsp::GridPoint& g : lit.lightGrid) {
        if (g.directed[0] == 0) {
            EXPECT_EQ(g.ambient[0], 0);
            ++dark;
            continue;
        }
        if (g.directed[0] < 150) continue; // partly shadowed or nudged out of a wall
        ++sunlit;
        EXPECT_EQ(g.directed[0], 200);
        EXPECT_EQ(g.ambient[0], 1);
        EXPECT_GT(glm::dot(q3l::decodeGridDirection(g.latLong), sun), std::cos(glm::radians(3.0f)));
    }
    EXPECT_GT(sunlit, 10);
    EXPECT_GT(dark, 0);
    std::printf("sun court grid: %d sunlit cells, %d dark\n", sunlit, dark);
}

// The cornell lamp is a 2-unit brush under the ceiling: the ceiling's luxels behind it have their sample
// points (1 unit below the ceiling) inside it, and none of q3map2's half-luxel moves gets out: they are
// occluded and stay black, as q3map2 leaves them. The ceiling beside the lamp is lit by its backsplash.
TEST(DirectAnalytic, LuxelsHiddenInABrushStayDark) {
    const bsp::Bsp lit = q3test::compileTestMap("cornell_bright", "");
    for (glm::vec3 p : {glm::vec3(276, 276, 552), glm::vec3(260, 290, 552)}) {
        const auto got = q3test::lightmapAt(lit, p, {0, 0, -1});
        ASSERT_TRUE(got);
        EXPECT_LT(got->x, 1.0f) << "behind the lamp at " << p.x << " " << p.y;
    }
    const auto beside = q3test::lightmapAt(lit, {276, 200, 552}, {0, 0, -1});
    ASSERT_TRUE(beside);
    EXPECT_GT(beside->x, 50.0f);
}
