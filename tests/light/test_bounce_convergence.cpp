// Radiosity to convergence and its robustness: -bouncetolerance stops when the unshot power falls below a
// fraction of the emitted power (stress_bright, r = ρ = 0.988, converges to its limit), each bounce's
// unshot power is reported, -bounceseed changes only the noise, and emission that is NaN or infinite, or
// a room near ±65536, gives finite light.
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "q3light/bounce.h"
#include "test_bounce_support.h"

namespace {

using q3l::BounceSettings;
using q3l::BounceStats;
using q3l::LuxelLight;
using q3test::loadBounceMap;
using q3test::LoadedMap;

// The options reach the solver's settings.
TEST(BounceTolerance, OptionsSetTheToleranceAndTheSeed) {
    LoadedMap defaults = loadBounceMap("furnace");
    const BounceSettings d = q3l::bounceSettings(defaults.options);
    EXPECT_NEAR(d.tolerance, 1e-4, 1e-9);
    EXPECT_EQ(d.seed, BounceSettings::kDefaultSeed);
    LoadedMap set = loadBounceMap("furnace", {"-bouncetolerance", "0.001", "-bounceseed", "7"});
    const BounceSettings s = q3l::bounceSettings(set.options);
    EXPECT_NEAR(s.tolerance, 1e-3, 1e-9);
    EXPECT_NE(s.seed, d.seed);
}

// Stops at the first bounce whose unshot power is at most the tolerance: in a uniform room with r = ρ the
// unshot power before bounce b is r^(b−1) of the emitted.
TEST(BounceTolerance, StopsWhenTheUnshotPowerFallsBelowTheTolerance) {
    LoadedMap m = loadBounceMap("stress_bright", {"-backsplash", "0", "0"});
    BounceSettings settings;
    settings.bounceScale = 1.81333f * 0.25f;
    settings.maxBounces = 1000;
    settings.raysPerPatch = 16;
    settings.patchSize = 64.0f;
    settings.tolerance = 0.01;
    const double r =
        q3l::effectiveReflectance(m.scene->materials[size_t(m.layout.grids[0].surface)], settings.bounceScale)
            .x;
    LuxelLight light = q3test::uniformLight(m.layout, glm::vec3(7.5f));
    BounceStats stats;
    q3l::solveBounce(*m.scene, *m.tracer, m.layout, light, settings, stats);
    ASSERT_EQ(stats.unshotPerBounce.size(), size_t(stats.iterations));
    EXPECT_EQ(stats.unshotPerBounce.front(), 1.0);
    for (size_t b = 1; b < stats.unshotPerBounce.size(); ++b) {
        // In a closed uniform room the unshot power falls by r a bounce: every ray lands; only the
        // random rounding of the patches' ray counts (each patch's last ray is shot with the probability
        // of its fraction: a relative standard deviation under 1/√rays) makes it noisy.
        const double rays =
            double(settings.raysPerPatch) * double(stats.patches) * stats.unshotPerBounce[b - 1];
        EXPECT_NEAR(stats.unshotPerBounce[b] / stats.unshotPerBounce[b - 1], r, 5.0 * r / std::sqrt(rays))
            << b;
        EXPECT_GT(stats.unshotPerBounce[b], settings.tolerance) << b;
    }
    EXPECT_LE(stats.unshotFraction, settings.tolerance);
    const double bounces = std::log(settings.tolerance) / std::log(r); // r^b = tolerance
    // The unshot power is a product of noisy ratios: within a few per cent of r^b.
    EXPECT_NEAR(double(stats.iterations), bounces, 0.05 * bounces);
    std::printf("tolerance %.3g: %d bounces (r^b = tolerance at b = %.1f), %s\n", settings.tolerance,
                stats.iterations, bounces, stats.summary().c_str());
}

// The case: stress_bright with every light scaled by 0.25 so that the limit 0.25 · 7.5 / (1 − ρ) =
// 159.4 stays below 255, -bounce 1000 -bouncetolerance 0.001: the lightmaps converge to it (the light
// still missing is about ρ · 0.001 of it), and the summary lists each bounce's unshot power.
TEST(BounceTolerance, BinaryStressBrightConvergesToItsLimit) {
    std::string output;
    const bsp::Bsp lit =
        q3test::compileTestMap("stress_bright",
                               "-backsplash 0 0 -bouncescale 1.81333 -scale 0.25 -bounce 1000 "
                               "-bouncetolerance 0.001 -bouncerays 16 -bouncepatch 32",
                               &output);
    const double rho = 252.0 / 255.0, limit = 0.25 * 7.5 / (1 - rho);
    const std::vector<std::pair<glm::vec3, glm::vec3>> probes = {
        {{0, 0, 0}, {0, 0, 1}},        {{100, -60, 0}, {0, 0, 1}},   {{0, 0, 512}, {0, 0, -1}},
        {{-90, 120, 512}, {0, 0, -1}}, {{-256, 0, 256}, {1, 0, 0}},  {{256, 50, 300}, {-1, 0, 0}},
        {{0, -256, 256}, {0, 1, 0}},   {{-40, 256, 180}, {0, -1, 0}}};
    double sum = 0;
    for (const auto& [point, normal] : probes) {
        const auto value = q3test::lightmapAt(lit, point, normal);
        ASSERT_TRUE(value);
        EXPECT_NEAR(value->x, limit, 0.05 * limit) << point.x << " " << point.y << " " << point.z;
        sum += value->x;
    }
    const double mean = sum / double(probes.size());
    EXPECT_NEAR(mean, limit, 0.02 * limit);
    const size_t line = output.find("unshot power per bounce");
    ASSERT_NE(line, std::string::npos) << output;
    EXPECT_NE(output.find("[1 0.98", line), std::string::npos) << output;
    std::printf("stress_bright -scale 0.25 to tolerance 0.001: probes' mean %.2f, limit %.2f\n%s", mean,
                limit, output.substr(output.rfind("  bounce:")).c_str());
}

// -bounceseed: the same seed gives the same bytes, another one other noise of the same mean.
TEST(BounceSeed, AnotherSeedChangesOnlyTheNoise) {
    const std::string args = "-backsplash 0 0 -bounce 2 -bouncerays 16";
    const bsp::Bsp a = q3test::compileTestMap("furnace", args);
    const bsp::Bsp again = q3test::compileTestMap("furnace", args + " -bounceseed 0");
    const bsp::Bsp b = q3test::compileTestMap("furnace", args + " -bounceseed 12345");
    ASSERT_EQ(a.lightmaps.size(), b.lightmaps.size());
    EXPECT_EQ(a.lightmaps, again.lightmaps);
    EXPECT_NE(a.lightmaps, b.lightmaps);
    double meanA = 0, meanB = 0;
    for (size_t i = 0; i < a.lightmaps.size(); ++i) {
        meanA += a.lightmaps[i];
        meanB += b.lightmaps[i];
    }
    EXPECT_NEAR(meanA / meanB, 1.0, 0.01);
}

// Emission that is NaN, infinite or negative counts as none, in a room whose corners are near ±65536 (an
// ulp there is 1/128 unit): the light stays finite, and the finite emitters' light follows the furnace's
// series.
TEST(BounceStability, NonFiniteEmissionAndFarCoordinatesGiveFiniteLight) {
    q3test::SyntheticScene s;
    const glm::vec3 lo(65024.0f, -65536.0f, 65024.0f), hi(65536.0f, -65024.0f, 65536.0f);
    s.addRectangle(lo, {hi.x, hi.y, lo.z}, {0, 0, 1});
    s.addRectangle({lo.x, lo.y, hi.z}, hi, {0, 0, -1});
    s.addRectangle(lo, {lo.x, hi.y, hi.z}, {1, 0, 0});
    s.addRectangle({hi.x, lo.y, lo.z}, hi, {-1, 0, 0});
    s.addRectangle(lo, {hi.x, lo.y, hi.z}, {0, 1, 0});
    s.addRectangle({lo.x, hi.y, lo.z}, hi, {0, -1, 0});
    s.finish(16.0f, glm::vec3(0.8f));
    LuxelLight light = q3test::uniformLight(s.layout, glm::vec3(40.0f));
    // Every 7th luxel of every grid emits NaN, +inf, −inf or a negative value.
    const float bad[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                         -std::numeric_limits<float>::infinity(), -1e30f};
    size_t spoiled = 0;
    for (std::vector<glm::vec3>& grid : light.perGrid)
        for (size_t k = 0; k < grid.size(); k += 7)
            grid[k] = glm::vec3(bad[spoiled++ % 4]);
    BounceSettings settings;
    settings.maxBounces = 3;
    settings.raysPerPatch = 64;
    settings.patchSize = 32.0f;
    BounceStats stats;
    const q3l::BounceSolution solution =
        q3l::solveBounce(*s.scene, *s.tracer, s.layout, light, settings, stats);
    EXPECT_EQ(stats.iterations, 3);
    for (const glm::vec3& v : solution.indirect())
        ASSERT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && v.x >= 0.0f);
    // The good luxels got the bounces of 6/7 of the emission (the spoiled ones count as 0).
    const double r = 0.25 * 562.5 / 255.0 * 0.8;
    const double expected = 40.0 * (6.0 / 7.0) * (r + r * r + r * r * r);
    double sum = 0;
    size_t n = 0;
    for (size_t g = 0; g < s.layout.grids.size(); ++g)
        for (size_t k = 0; k < light.perGrid[g].size(); ++k) {
            if (k % 7 == 0 || !s.layout.grids[g].mapped[k]) continue;
            const glm::vec3 c = light.perGrid[g][k];
            ASSERT_TRUE(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z));
            sum += c.x - 40.0;
            ++n;
        }
    EXPECT_NEAR(sum / double(n), expected, 0.05 * expected);
    std::printf("far room, 1 in 7 luxels NaN/inf: bounced %.3f (expected %.3f); %s\n", sum / double(n),
                expected, stats.summary().c_str());
}

} // namespace
