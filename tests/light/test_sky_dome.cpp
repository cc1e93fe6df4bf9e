// The sky dome (q3map_skylight V iterations) in q3map2's units. q3map2 lights with 4(it−1)² + 1 suns of V/N
// each: it − 1 rings of 4(it − 1) suns at elevations (k + ½) · 90°/it, the azimuth advancing by a step per
// sun and by a further step/(it − 1) per ring, and one sun at the zenith. q3light samples the continuous
// form of that layout; with nothing in the way both must give the same light on a floor and on a wall.
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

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

TEST(SkyDome, GivesQ3map2sLightOnAnOpenFloorAndWall) {
    q3test::LoadedMap m = q3test::loadTestMap("sun");
    for (int iterations : {2, 3, 8}) {
        m.lights.skies = {{100.0f, glm::vec3(1.0f), iterations}};
        m.lights.skySamples = 32;
        const q3l::DirectLighting direct(*m.scene, m.lights, *m.tracer);
        for (const glm::vec3 normal : {glm::vec3(0, 0, 1), glm::vec3(1, 0, 0), glm::vec3(0.6f, 0, 0.8f)}) {
            // Unshadowed, at 256 points: each point's jitter differs, their mean is the expectation.
            std::vector<q3l::SamplePoint> points;
            for (int i = 0; i < 256; ++i)
                points.push_back({glm::vec3(float(i % 16) * 7.3f, float(i / 16) * 5.1f, 3.0f), normal});
            q3l::DirectStats stats;
            const std::vector<glm::vec3> light = direct.skyLight(points, /*receiveShadows=*/false, stats);
            double mean = 0;
            for (const glm::vec3& l : light)
                mean += l.x / double(light.size());
            // q3map2's value for this normal, averaged over the wall's azimuth (its suns sit at fixed
            // azimuths; ours are spread evenly).
            double want = 0;
            for (int a = 0; a < 64; ++a) {
                const double az = 2 * kPi * a / 64, h = std::hypot(double(normal.x), double(normal.y));
                want += 100 * q3map2Suns(iterations, {h * std::cos(az), h * std::sin(az), normal.z}) / 64;
            }
            // The continuous layout against the discrete one: 1.6 % apart at it = 2, 0.2 % at it = 8.
            EXPECT_NEAR(mean, want, 0.03 * want)
                << "iterations " << iterations << ", normal " << normal.x << " " << normal.z;
            EXPECT_EQ(stats.shadowRays, 0u);
        }
    }
    // A floor under the whole sky gets 0.59 V at it = 8, not V: q3map2's sky is not a uniform radiance.
    EXPECT_NEAR(100 * q3map2Suns(8, {0, 0, 1}), 58.87, 0.01);
}

// A grid cell takes each of q3map2's suns whole (no cosine): just below the court's 1024² opening it sees
// the sky above 3.6° of elevation, so it receives about V, from straight above.
TEST(SkyDome, GridCellUnderTheOpeningTakesTheWholeSkyFromAbove) {
    q3test::LoadedMap m = q3test::loadTestMap("sun");
    m.lights.suns.clear();
    m.lights.skies = {{100.0f, glm::vec3(1.0f), 3}};
    m.lights.skySamples = 16;
    const q3l::DirectLighting direct(*m.scene, m.lights, *m.tracer);
    const glm::vec3 cell(0, 0, 480);
    q3l::DirectStats stats;
    glm::vec3 total(0.0f), weighted(0.0f);
    for (const auto& a : direct.lightArrivals(std::span(&cell, 1), direct.allLights(), stats)) {
        total += a.color;
        weighted += a.direction * a.color.x;
    }
    // 16/17 of the (e, φ) rectangle's mean, all of it but the rows below 3.6° (of 60°), plus the zenith's
    // 1/17.
    const double want = 100 * (16.0 / 17 * (1 - 3.6 / 60) + 1.0 / 17);
    EXPECT_NEAR(total.x, want, 0.08 * want);
    const glm::vec3 up = glm::normalize(weighted);
    EXPECT_GT(up.z, std::cos(2.0 * kPi / 180)) << up.x << " " << up.y << " " << up.z;
    // On a floor (cosine-weighted) the same sky gives about half of that.
    const std::vector<q3l::SamplePoint> floor(1, {glm::vec3(0, 0, 1), glm::vec3(0, 0, 1)});
    EXPECT_LT(direct.skyLight(floor, true, stats)[0].x, 0.6f * total.x);
}

TEST(SkyDome, PointsFacingDownTraceNoRays) {
    q3test::LoadedMap m = q3test::loadTestMap("sun");
    m.lights.skies = {{100.0f, glm::vec3(1.0f), 3}};
    const q3l::DirectLighting direct(*m.scene, m.lights, *m.tracer);
    const std::vector<q3l::SamplePoint> points(64, {glm::vec3(0, 0, 256), glm::vec3(0, 0, -1)});
    q3l::DirectStats stats;
    const std::vector<glm::vec3> light = direct.skyLight(points, true, stats);
    EXPECT_EQ(stats.shadowRays, 0u);
    for (const glm::vec3& l : light)
        EXPECT_EQ(l.x, 0.0f);
}

} // namespace
