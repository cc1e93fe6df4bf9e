// The radiosity solver is linear in the light: scaling every light by k scales the bounced light by k, from
// k = 0.01 to 100, in the solver itself (stress_bright and the furnace, uniform direct light), through the
// options (-scale k scales the light, never the reflectance), and in the binary's lightmaps.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "q3light/bounce.h"
#include "test_bounce_support.h"

namespace {

using q3l::BounceSettings;
using q3l::BounceStats;
using q3l::LuxelLight;
using q3test::loadBounceMap;
using q3test::LoadedMap;

LuxelLight solveLight(const LoadedMap& m, LuxelLight light, const BounceSettings& settings) {
    BounceStats stats;
    q3l::solveBounce(*m.scene, *m.tracer, m.layout, light, settings, stats);
    return light;
}

// Per mapped luxel: light after the bounces minus the light before them.
std::vector<double> bouncedLight(const LoadedMap& m, const LuxelLight& before, const LuxelLight& after) {
    std::vector<double> out;
    for (size_t g = 0; g < m.layout.grids.size(); ++g)
        for (size_t k = 0; k < after.perGrid[g].size(); ++k)
            if (m.layout.grids[g].mapped[k])
                for (int c = 0; c < 3; ++c)
                    out.push_back(double(after.perGrid[g][k][c]) - double(before.perGrid[g][k][c]));
    return out;
}

double mean(const std::vector<double>& v) {
    double sum = 0;
    for (double x : v)
        sum += x;
    return v.empty() ? 0.0 : sum / double(v.size());
}

// Solves `m` on uniform direct light E·k for each k and checks that the bounced light is k times the
// bounced light at k = 1, luxel by luxel (float rounding only: the rays, their counts and their landings do
// not depend on the light's level).
void checkLinear(const LoadedMap& m, float E, const BounceSettings& settings, double expectedMean,
                 double meanTolerance = 0.02, std::vector<double> ks = {0.01, 0.05, 0.25, 4.0, 100.0}) {
    const LuxelLight unit = q3test::uniformLight(m.layout, glm::vec3(E));
    const std::vector<double> reference = bouncedLight(m, unit, solveLight(m, unit, settings));
    EXPECT_NEAR(mean(reference), expectedMean, meanTolerance * expectedMean);
    for (const double k : ks) {
        const LuxelLight scaled = q3test::uniformLight(m.layout, glm::vec3(float(k) * E));
        const std::vector<double> bounced = bouncedLight(m, scaled, solveLight(m, scaled, settings));
        ASSERT_EQ(bounced.size(), reference.size());
        double worst = 0;
        for (size_t i = 0; i < bounced.size(); ++i)
            worst = std::max(worst, std::abs(bounced[i] - k * reference[i]) / (k * expectedMean));
        // Relative to the mean bounced light: float rounding of light added to k·E.
        EXPECT_LT(worst, 1e-4) << "k " << k;
        EXPECT_NEAR(mean(bounced) / (k * mean(reference)), 1.0, 1e-5) << "k " << k;
        std::printf("k %g: mean bounced %.6g (k × reference %.6g), worst luxel deviation %.2e of the mean\n",
                    k, mean(bounced), k * mean(reference), worst);
    }
}

// Σ_{b=1..n} r^b
double geometricSum(double r, int n) {
    double sum = 0, term = 1;
    for (int b = 1; b <= n; ++b)
        sum += term *= r;
    return sum;
}

TEST(BounceLinearity, StressBrightBouncedLightScalesWithTheLight) {
    // ρ = 0.988 with the bounce scale that makes r = ρ, 8 bounces: the series gives 7.5 Σ r^b = 56.9 bounced.
    LoadedMap m = loadBounceMap("stress_bright", {"-backsplash", "0", "0"});
    BounceSettings settings;
    settings.bounceScale = 1.81333f * 0.25f;
    settings.maxBounces = 8;
    settings.raysPerPatch = 32;
    const double r =
        q3l::effectiveReflectance(m.scene->materials[size_t(m.layout.grids[0].surface)], settings.bounceScale)
            .x;
    checkLinear(m, 7.5f, settings, 7.5 * geometricSum(r, 8));
}

TEST(BounceLinearity, FurnaceBouncedLightScalesWithTheLight) {
    LoadedMap m = loadBounceMap("furnace", {"-backsplash", "0", "0"});
    BounceSettings settings;
    settings.maxBounces = 4;
    settings.raysPerPatch = 32;
    const double r =
        q3l::effectiveReflectance(m.scene->materials[size_t(m.layout.grids[0].surface)], settings.bounceScale)
            .x;
    checkLinear(m, 37.5f, settings, 37.5 * geometricSum(r, 4));
}

// The -fast cut-off (fast_bounce.h) depends on the geometry, and on the light only where what a piece
// re-emits passes white (q3map2's colour-gradient halving: (max − min) · max of ρ L / 255 over it above
// 0.75): below that the solver stays linear with it. Here E = 37.5 · k with ρ = 0.9 stays under white
// for k up to 4 (at k = 100 the second bounce's noise passes the gradient test and q3map2's rule cuts
// more). In the 512-unit furnace q3map2 keeps nearly every piece's contribution: F · 140.6 > 1 but for
// far pieces seen at grazing angles near the edges, which take 2.3 % of the bounced light (the mean:
// 95–100 % of the series).
TEST(BounceLinearity, FurnaceWithTheFastCutScalesWithTheLight) {
    LoadedMap m = loadBounceMap("furnace", {"-backsplash", "0", "0"});
    BounceSettings settings;
    settings.maxBounces = 4;
    settings.raysPerPatch = 32;
    settings.fastCut = true;
    const double r =
        q3l::effectiveReflectance(m.scene->materials[size_t(m.layout.grids[0].surface)], settings.bounceScale)
            .x;
    checkLinear(m, 37.5f, settings, 0.975 * 37.5 * geometricSum(r, 4), 0.025 / 0.975,
                {0.01, 0.05, 0.25, 4.0});
}

// -scale k through the options: the direct pass's light and the settings the command line makes. The
// bounced light must follow the direct light (before the fix, -scale also scaled the reflectance, so
// stress_bright's bounced light fell like k^(n+1) per bounce: 2.48 instead of 16.1 at k = 0.25). The k
// here keep every direct contribution above the direct pass's cut-off (-cutoff, q3map2's model: below
// about k = 0.1 it drops stress_bright's dim area-light pieces); the solver's own linearity down to
// k = 0.01 is tested above.
TEST(BounceLinearity, ScaleOptionScalesTheBouncedLightNotTheReflectance) {
    const std::vector<std::string> common = {"-backsplash", "0", "0", "-bouncescale", "1.81333"};
    auto bouncedMean = [&](const std::string& scale, double& directMean, float& bounceScale) {
        std::vector<std::string> args = common;
        args.insert(args.end(), {"-scale", scale});
        LoadedMap m = loadBounceMap("stress_bright", args);
        m.lightDirect();
        BounceSettings settings = q3l::bounceSettings(m.options);
        bounceScale = settings.bounceScale;
        settings.maxBounces = 8;
        const LuxelLight after = solveLight(m, m.direct, settings);
        double direct = 0;
        size_t n = 0;
        for (size_t g = 0; g < m.layout.grids.size(); ++g)
            for (size_t k = 0; k < m.direct.perGrid[g].size(); ++k)
                if (m.layout.grids[g].mapped[k]) {
                    direct += m.direct.perGrid[g][k].x;
                    ++n;
                }
        directMean = direct / double(n);
        return mean(bouncedLight(m, m.direct, after));
    };
    double direct1 = 0;
    float bounceScale1 = 0;
    const double bounced1 = bouncedMean("1", direct1, bounceScale1);
    for (const double k : {0.25, 4.0, 100.0}) {
        double directK = 0;
        float bounceScaleK = 0;
        const double bouncedK = bouncedMean(fmt::format("{}", k), directK, bounceScaleK);
        EXPECT_EQ(bounceScaleK, bounceScale1) << "-scale " << k << " changed the reflectance";
        // The direct light follows k but for the area pieces that fall under the direct pass's 0.05
        // cut-off at small k (under 1 % at k = 0.25); the bounce must follow the direct light exactly.
        ASSERT_NEAR(directK / direct1, k, 1e-2 * k) << "-scale " << k;
        EXPECT_NEAR(bouncedK / bounced1, directK / direct1, 2e-3 * k) << "-scale " << k;
        std::printf("-scale %g: direct mean %.5g (× %.4f), bounced mean %.5g (× %.4f)\n", k, directK,
                    directK / direct1, bouncedK, bouncedK / bounced1);
    }
}

// The binary: stress_bright's interior after 8 bounces with r = ρ reads about the series, 64.4 (q3map2
// 2.5.17n: 64.0 at these four points), and with every light scaled by 0.25 a quarter of it (q3map2: 16.0).
TEST(BounceLinearity, BinaryStressBrightScaledByAQuarterReadsAQuarter) {
    const std::vector<std::pair<glm::vec3, glm::vec3>> probes = {{{0, 0, 0}, {0, 0, 1}},
                                                                 {{0, 0, 512}, {0, 0, -1}},
                                                                 {{-256, 0, 256}, {1, 0, 0}},
                                                                 {{0, 256, 256}, {0, -1, 0}}};
    auto probeMean = [&](const std::string& scale) {
        const bsp::Bsp lit = q3test::compileTestMap(
            "stress_bright", "-backsplash 0 0 -bouncescale 1.81333 -bounce 8 -scale " + scale);
        double sum = 0;
        for (const auto& [point, normal] : probes) {
            const auto value = q3test::lightmapAt(lit, point, normal);
            EXPECT_TRUE(value);
            if (value) sum += value->x;
        }
        return sum / double(probes.size());
    };
    const double full = probeMean("1"), quarter = probeMean("0.25");
    std::printf("stress_bright interior: %.2f at -scale 1, %.2f at -scale 0.25\n", full, quarter);
    // The bounced light (all but the direct 7.5) within 5 % of q3map2's (64.0 − 7.5), as the radiosity
    // issue asks; the series 7.5 (1 − r⁹) / (1 − r) = 64.4 within 6 % (the edge luxels, sampled on the
    // walls' planes as q3map2 samples them, read low and bounce less).
    EXPECT_NEAR(full - 7.5, 64.0 - 7.5, 0.05 * (64.0 - 7.5));
    EXPECT_NEAR(full, 64.4, 0.06 * 64.4);
    EXPECT_NEAR(quarter, full / 4, 0.04 * full / 4 + 0.5);
}

} // namespace
