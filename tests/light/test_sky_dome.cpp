// The sky dome (q3map_skylight V iterations) as q3map2 lights it: N = 4(it−1)² + 1 suns of V/N each, it − 1
// rings of 4(it − 1) suns at elevations (k + ½) · 90°/it, the azimuth advancing by a step per sun and by a
// further step/(it − 1) per ring, and one sun at the zenith; each sun's colour from the sky box's images.
// The references below are written out again from that description.
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "q3light/sky_probes.h"
#include "test_bounce_support.h"

namespace {

constexpr double kPi = std::numbers::pi;

// q3map2's sum over its suns, Σ max(0, n·ωᵢ) / N, for a unit normal n.
double q3map2Suns(int iterations, const glm::dvec3& n) {
    const int rings = iterations - 1, perRing = 4 * (iterations - 1);
    const int suns = rings * perRing + 1;
    const double step = 2 * kPi / perRing;
    double sum = std::max(n.z, 0.0), azimuth = 0;
    for (int k = 0; k < rings; ++k) {
        const double e = (k + 0.5) * (kPi / 2) / iterations;
        for (int j = 0; j < perRing; ++j, azimuth += step)
            sum += std::max(0.0, glm::dot(n, glm::dvec3(std::cos(e) * std::cos(azimuth),
                                                        std::cos(e) * std::sin(azimuth), std::sin(e))));
        azimuth += step / rings;
    }
    return sum / suns;
}

TEST(SkyDome, IsQ3map2sSunsInItsLayout) {
    for (int iterations : {2, 3, 8}) {
        const std::vector<q3l::SunLight> suns = q3l::skyDomeSuns(100.0f, iterations, glm::vec3(1, 1, 0.9f));
        const int rings = iterations - 1, perRing = 4 * rings;
        ASSERT_EQ(int(suns.size()), rings * perRing + 1);
        double azimuth = 0;
        for (int k = 0; k < rings; ++k) {
            const double e = (k + 0.5) * 90.0 / iterations * kPi / 180;
            for (int j = 0; j < perRing; ++j, azimuth += 2 * kPi / perRing) {
                const q3l::SunLight& s = suns[size_t(k * perRing + j)];
                EXPECT_NEAR(std::asin(s.direction.z), e, 1e-5);
                EXPECT_NEAR(s.direction.x, std::cos(e) * std::cos(azimuth), 1e-5);
                EXPECT_NEAR(s.direction.y, std::cos(e) * std::sin(azimuth), 1e-5);
                EXPECT_FLOAT_EQ(s.intensity, 100.0f / float(suns.size()));
                EXPECT_EQ(s.color, glm::vec3(1, 1, 0.9f));
            }
            azimuth += 2 * kPi / perRing / rings;
        }
        EXPECT_GT(suns.back().direction.z, std::cos(0.2 * kPi / 180)); // the zenith, leaning a little
    }
    EXPECT_TRUE(q3l::skyDomeSuns(0.0f, 8, glm::vec3(1)).empty());
    EXPECT_EQ(q3l::skyDomeSuns(10.0f, 1, glm::vec3(1)).size(), 5u); // iterations clamped to 2
}

// Nothing in the way: every point gets q3map2's sum (to the zenith's 0.14° lean), and all points alike
// (no sampling noise).
TEST(SkyDome, GivesQ3map2sSumOnAnOpenFloorWallAndSlope) {
    q3test::LoadedMap m = q3test::loadTestMap("sun");
    for (int iterations : {2, 3, 8}) {
        m.lights.suns = q3l::skyDomeSuns(100.0f, iterations, glm::vec3(1.0f));
        const q3l::DirectLighting direct(*m.scene, m.lights, *m.tracer);
        for (const glm::vec3 normal : {glm::vec3(0, 0, 1), glm::vec3(1, 0, 0), glm::vec3(0.6f, 0, 0.8f)}) {
            std::vector<q3l::SamplePoint> points;
            for (int i = 0; i < 64; ++i)
                points.push_back({glm::vec3(float(i % 8) * 7.3f, float(i / 8) * 5.1f, 3.0f), normal});
            q3l::DirectStats stats;
            std::vector<glm::vec3> light(points.size());
            direct.lightPoints(points, direct.allLights(), /*receiveShadows=*/false, light, stats);
            const double want = 100 * q3map2Suns(iterations, normal);
            for (const glm::vec3& l : light)
                ASSERT_NEAR(l.x, want, 1e-3 * want + 0.02)
                    << "iterations " << iterations << ", normal " << normal.x;
            EXPECT_EQ(stats.shadowRays, 0u);
        }
    }
    // A floor under the whole sky gets 0.59 V at it = 8, not V: q3map2's sky is not a uniform radiance.
    EXPECT_NEAR(100 * q3map2Suns(8, {0, 0, 1}), 58.87, 0.01);
}

// A grid cell takes each sun whole (no cosine): just below the court's 1024² opening it sees the suns
// above 3.6° of elevation, all of them at it = 3, so it receives V, from straight above on balance.
TEST(SkyDome, GridCellUnderTheOpeningTakesEverySunWhole) {
    q3test::LoadedMap m = q3test::loadTestMap("sun");
    m.lights.suns = q3l::skyDomeSuns(100.0f, 3, glm::vec3(1.0f));
    const q3l::DirectLighting direct(*m.scene, m.lights, *m.tracer);
    const glm::vec3 cell(0, 0, 480);
    q3l::DirectStats stats;
    glm::vec3 total(0.0f), weighted(0.0f);
    for (const auto& a : direct.lightArrivals(std::span(&cell, 1), direct.allLights(), stats)) {
        total += a.color;
        weighted += a.direction * a.color.x;
    }
    EXPECT_NEAR(total.x, 100.0f, 0.01f);
    const glm::vec3 up = glm::normalize(weighted);
    EXPECT_GT(up.z, std::cos(0.5 * kPi / 180)) << up.x << " " << up.y << " " << up.z;
}

TEST(SkyDome, PointsFacingDownTraceNoRays) {
    q3test::LoadedMap m = q3test::loadTestMap("sun");
    m.lights.suns = q3l::skyDomeSuns(100.0f, 3, glm::vec3(1.0f));
    const q3l::DirectLighting direct(*m.scene, m.lights, *m.tracer);
    const std::vector<q3l::SamplePoint> points(64, {glm::vec3(0, 0, 256), glm::vec3(0, 0, -1)});
    q3l::DirectStats stats;
    std::vector<glm::vec3> light(points.size());
    direct.lightPoints(points, direct.allLights(), true, light, stats);
    EXPECT_EQ(stats.shadowRays, 0u);
    for (const glm::vec3& l : light)
        EXPECT_EQ(l.x, 0.0f);
}

// Six uniform 8×8 sky images, one colour each.
std::array<std::optional<bsp::Image>, 6> skyFaces(const std::array<glm::vec3, 6>& colours) {
    std::array<std::optional<bsp::Image>, 6> faces;
    for (size_t f = 0; f < 6; ++f) {
        bsp::Image image;
        image.width = image.height = 8;
        for (int k = 0; k < 64; ++k)
            for (int c = 0; c < 4; ++c)
                image.rgba.push_back(c < 3 ? uint8_t(colours[f][c]) : 255);
        faces[f] = image;
    }
    return faces;
}

// q3map2's default for a dome (its "sample colour"): each sun takes the sky box's colour toward it, the
// dome scaled so that the largest channel of any sun is 1; q3map_lightRGB does not count then.
TEST(SkyDome, SunsTakeTheSkyBoxColourTowardThem) {
    // One colour everywhere: every sun gets its hue, the brightest sun normalised to 1. (A probe's colour
    // carries its cosine to the face's axis, so suns toward a face's centre read up to 2 % brighter than
    // those toward its edges.)
    const glm::vec3 c(100, 150, 200);
    const auto uniform = q3l::SkyProbes::fromImages(skyFaces({c, c, c, c, c, c}));
    ASSERT_TRUE(uniform);
    float brightest = 0.0f;
    for (const q3l::SunLight& s : q3l::skyDomeSuns(220.0f, 8, glm::vec3(1, 0, 0), &*uniform)) {
        EXPECT_NEAR(s.color.x / s.color.z, 0.5f, 1e-4f);
        EXPECT_NEAR(s.color.y / s.color.z, 0.75f, 1e-4f);
        EXPECT_GT(s.color.z, 0.97f);
        brightest = std::max(brightest, s.color.z);
    }
    EXPECT_FLOAT_EQ(brightest, 1.0f);
    // Faces in the order lf (−x), rt (+x), ft (−y), bk (+y), up (+z), dn (−z): red above, the sides
    // green, blue only on the front (−y) face. The zenith is the reddest sun, the lowest ring the
    // greenest, and a low sun toward −y is bluer than one toward +y.
    const glm::vec3 red(255, 0, 0), green(0, 255, 0), front(0, 255, 255);
    const auto faces = q3l::SkyProbes::fromImages(skyFaces({green, green, front, green, red, green}));
    ASSERT_TRUE(faces);
    EXPECT_GT(faces->colour({0, 0, 1}, {0, 0, 1}).x, 0.9f * faces->colour({0, 0, 1}, {0, 0, 1}).y + 0.01f);
    const glm::vec3 low(std::cos(0.1f), 0, std::sin(0.1f));
    EXPECT_GT(faces->colour(low, {0, 0, 1}).y, 2.0f * faces->colour(low, {0, 0, 1}).x);
    const glm::vec3 towardFront = faces->colour({0, -std::cos(0.1f), std::sin(0.1f)}, {0, 0, 1});
    const glm::vec3 towardBack = faces->colour({0, std::cos(0.1f), std::sin(0.1f)}, {0, 0, 1});
    EXPECT_GT(towardFront.z, 0.5f * towardFront.y);
    EXPECT_LT(towardBack.z, 0.01f * towardBack.y);
    // A missing image: no probes (the dome keeps the shader's colour).
    auto missing = skyFaces({c, c, c, c, c, c});
    missing[3].reset();
    EXPECT_FALSE(q3l::SkyProbes::fromImages(missing));
}

} // namespace
