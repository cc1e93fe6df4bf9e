// The radiosity solver: the furnace's geometric series for several reflectances and bounce counts within a
// noise bound derived from the estimator, the error's 1/√rays fall, energy conservation in closed rooms,
// stability (reflectance near and at 1, tiny/huge/sliver patches, coordinates near 65536), colour bleeding
// in the Cornell box, gathering for surfaces rays cannot land on, determinism, and the binary's lightmaps.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "q3light/bounce.h"
#include "q3light/patch.h"
#include "test_bounce_support.h"

namespace {

using q3l::BounceSettings;
using q3l::BounceStats;
using q3l::LuxelLight;
using q3test::loadBounceMap;
using q3test::LoadedMap;

// The default bounce scale makes r = 0.5515 ρ.
constexpr double kDefaultScale = 0.25 * 562.5 / 255.0;

// Σ_{b=1..n} r^b
double geometricSum(double r, int n) {
    double sum = 0, term = 1;
    for (int b = 1; b <= n; ++b)
        sum += term *= r;
    return sum;
}

void setReflectance(LoadedMap& m, float rho) {
    for (q3l::SurfaceMaterial& material : m.scene->materials)
        material.reflectance = glm::vec3(rho);
}

struct Solved {
    LuxelLight light;
    q3l::BounceSolution solution;
    BounceStats stats;
};

Solved solve(const LoadedMap& m, LuxelLight light, const BounceSettings& settings) {
    BounceStats stats;
    q3l::BounceSolution solution = q3l::solveBounce(*m.scene, *m.tracer, m.layout, light, settings, stats);
    return {std::move(light), std::move(solution), stats};
}

// Predicted standard deviation of a patch's indirect light in a uniform closed room (all patches emitting
// E, reflectance r, every ray landing): every ray of a bounce carries the power w = A_tot r E / R₁ (R₁ the
// first bounce's rays), the hits on patch i in bounce b are ≈ Poisson with mean E r^b A_i / w, so
// Var ΔL_i^(b) = w E r^b / A_i and, the bounces' hits being independent,
//     σ_i² = (A_tot r E² / (R₁ A_i)) Σ_{b=1..N} r^b.
// Stratified sampling makes the real spread smaller; the noise carried over from earlier bounces is
// spread over the whole room and is much smaller still.
std::vector<double> predictedSigma(const q3l::PatchSet& patches, double E, double r, int bounces,
                                   int raysPerPatch) {
    double totalArea = 0;
    for (const auto& p : patches.patches())
        totalArea += p.area;
    const double firstRays = double(raysPerPatch) * double(patches.size());
    std::vector<double> sigma;
    for (const auto& p : patches.patches())
        sigma.push_back(E * std::sqrt(totalArea * r / (firstRays * p.area) * geometricSum(r, bounces)));
    return sigma;
}

double meanMappedLuxel(const q3l::LightmapLayout& layout, const LuxelLight& light, int channel = 0) {
    double sum = 0;
    size_t n = 0;
    for (size_t g = 0; g < layout.grids.size(); ++g)
        for (size_t k = 0; k < light.perGrid[g].size(); ++k)
            if (layout.grids[g].mapped[k]) {
                sum += light.perGrid[g][k][channel];
                ++n;
            }
    return sum / double(n);
}

TEST(BounceFurnace, GeometricSeriesForSeveralReflectancesAndBounces) {
    LoadedMap m = loadBounceMap("furnace", {"-backsplash", "0", "0"});
    constexpr double E = 37.5;
    constexpr int kRays = 256;
    for (const float rho : {0.5f, 0.9f, 0.99f}) {
        setReflectance(m, rho);
        const double r = kDefaultScale * rho;
        for (const int bounces : {1, 2, 4, 8}) {
            BounceSettings settings;
            settings.maxBounces = bounces;
            settings.raysPerPatch = kRays;
            settings.patchSize = 32.0f;
            const Solved s = solve(m, q3test::uniformLight(m.layout, glm::vec3(float(E))), settings);
            ASSERT_EQ(s.stats.iterations, bounces);
            const double expected = E * geometricSum(r, bounces);
            const auto sigma = predictedSigma(s.solution.patches(), E, r, bounces, kRays);
            double sumZ2 = 0, maxZ = 0, sigmaMax = 0;
            for (size_t p = 0; p < sigma.size(); ++p) {
                const double z = (s.solution.indirect()[p].x - expected) / sigma[p];
                sumZ2 += z * z;
                maxZ = std::max(maxZ, std::abs(z));
                sigmaMax = std::max(sigmaMax, sigma[p]);
            }
            const double rmsZ = std::sqrt(sumZ2 / double(sigma.size()));
            EXPECT_LT(rmsZ, 1.0) << "ρ " << rho << ", " << bounces << " bounces";
            EXPECT_LT(maxZ, 5.0) << "ρ " << rho << ", " << bounces << " bounces";
            // The luxels: E plus the series; each interpolates patches, so within their bound.
            const double total = E + expected;
            double maxLuxelError = 0;
            for (size_t g = 0; g < m.layout.grids.size(); ++g)
                for (size_t k = 0; k < s.light.perGrid[g].size(); ++k) {
                    if (!m.layout.grids[g].mapped[k]) continue;
                    const glm::vec3 c = s.light.perGrid[g][k];
                    ASSERT_TRUE(std::isfinite(c.x) && c.x == c.y && c.y == c.z);
                    maxLuxelError = std::max(maxLuxelError, std::abs(double(c.x) - total));
                }
            EXPECT_LT(maxLuxelError, 5.0 * sigmaMax) << "ρ " << rho << ", " << bounces << " bounces";
            // The mean: energy is conserved up to the rounding of ray counts.
            EXPECT_NEAR(meanMappedLuxel(m.layout, s.light), total, 0.002 * total + 3.0 * sigmaMax / 40.0);
            std::printf(
                "ρ %.2f r %.4f N %d: expected %.3f, mean luxel %.3f, max luxel error %.3f, patch RMS z %.2f "
                "max z %.2f (σ max %.3f), %s\n",
                rho, r, bounces, total, meanMappedLuxel(m.layout, s.light), maxLuxelError, rmsZ, maxZ,
                sigmaMax, s.stats.summary().c_str());
        }
    }
}

TEST(BounceFurnace, ErrorFallsLikeInverseSquareRootOfRays) {
    LoadedMap m = loadBounceMap("furnace", {"-backsplash", "0", "0"});
    setReflectance(m, 0.9f);
    const double r = kDefaultScale * 0.9, E = 37.5;
    constexpr int kBounces = 2;
    const double expected = E * geometricSum(r, kBounces);
    std::vector<double> rays, rms;
    for (const int n : {16, 64, 256, 1024}) {
        BounceSettings settings;
        settings.maxBounces = kBounces;
        settings.raysPerPatch = n;
        settings.patchSize = 32.0f;
        settings.minLandings = 0; // the shooting estimator alone (no gathering for small patches)
        const Solved s = solve(m, q3test::uniformLight(m.layout, glm::vec3(float(E))), settings);
        double sum = 0, area = 0;
        for (size_t p = 0; p < s.solution.patches().size(); ++p) {
            const double a = s.solution.patches()[p].area, d = s.solution.indirect()[p].x - expected;
            sum += a * d * d;
            area += a;
        }
        rays.push_back(std::log(double(n)));
        rms.push_back(std::log(std::sqrt(sum / area)));
        std::printf("%4d rays per patch: area-weighted RMS error %.4f (%.3f %%)\n", n, std::sqrt(sum / area),
                    100 * std::sqrt(sum / area) / expected);
    }
    // Least-squares slope of log RMS against log rays: −½ for independent rays.
    const double mx = std::accumulate(rays.begin(), rays.end(), 0.0) / 4,
                 my = std::accumulate(rms.begin(), rms.end(), 0.0) / 4;
    double sxy = 0, sxx = 0;
    for (size_t k = 0; k < 4; ++k) {
        sxy += (rays[k] - mx) * (rms[k] - my);
        sxx += (rays[k] - mx) * (rays[k] - mx);
    }
    const double slope = sxy / sxx;
    EXPECT_LT(slope, -0.4);
    EXPECT_GT(slope, -1.0);
    std::printf("slope of log RMS error against log rays: %.3f\n", slope);
}

// Σ_i A_i ΔL_i = Σ_j A_j r_j E_j for one bounce in a closed room: every ray lands.
void checkEnergyConservation(const char* map, std::vector<std::string> args, double tolerance) {
    LoadedMap m = loadBounceMap(map, std::move(args));
    m.lightDirect();
    BounceSettings settings;
    settings.maxBounces = 1;
    settings.raysPerPatch = 256;
    settings.patchSize = 32.0f;
    settings.minLandings = 0; // the landed power itself, not gathered estimates
    const Solved s = solve(m, m.direct, settings);
    const q3l::PatchSet& patches = s.solution.patches();
    glm::dvec3 emitted(0.0), received(0.0);
    for (size_t p = 0; p < patches.size(); ++p) {
        const auto& patch = patches[p];
        const q3l::SurfaceMaterial& material = m.scene->materials[size_t(patch.surface)];
        const glm::vec3 r = q3l::effectiveReflectance(material, settings.bounceScale);
        // The patch's emission: the area-weighted mean of its unburied luxels' direct light.
        const glm::dvec3 e(patches.meanOverPatch(p, m.direct.perGrid[size_t(patch.grid)]));
        emitted += glm::dvec3(r) * e * patch.area;
        received += glm::dvec3(s.solution.indirect()[p]) * patch.area;
    }
    for (int c = 0; c < 3; ++c) {
        ASSERT_GT(emitted[c], 0.0) << map;
        EXPECT_NEAR(received[c] / emitted[c], 1.0, tolerance) << map << " channel " << c;
    }
    std::printf("%s: received / emitted power after one bounce %.5f %.5f %.5f\n", map, received.x / emitted.x,
                received.y / emitted.y, received.z / emitted.z);
}

TEST(BounceEnergy, ConservedInClosedRooms) {
    checkEnergyConservation("furnace_white", {}, 2e-3);
    // Backsplash off: the copy under the Cornell box's lamp lights the ceiling around the lamp, whose rays
    // partly land on the lamp's caulked sides (2 units high, no patches) and are absorbed there: 0.6 % of
    // the power, the geometry's loss, not the solver's.
    checkEnergyConservation("cornell_bright", {"-backsplash", "0", "0"}, 5e-3);
    checkEnergyConservation("stress_huge", {}, 5e-3);
}

TEST(BounceStability, StressBrightConvergesTowardItsLimit) {
    // ρ = 252/255 = 0.988 with the bounce scale that makes r = ρ: the series converges slowly, to 7.5/(1−r).
    LoadedMap m = loadBounceMap("stress_bright", {"-backsplash", "0", "0"});
    BounceSettings settings;
    settings.bounceScale = float(0.25 / kDefaultScale);
    settings.maxBounces = 1000;
    settings.raysPerPatch = 16;
    settings.patchSize = 64.0f;
    const double r =
        q3l::effectiveReflectance(m.scene->materials[size_t(m.layout.grids[0].surface)], settings.bounceScale)
            .x;
    ASSERT_NEAR(r, 252.0 / 255.0, 1e-4);
    const Solved s = solve(m, q3test::uniformLight(m.layout, glm::vec3(7.5f)), settings);
    // Stopped by the tolerance (unshot power 1e-4 of the first bounce's), long before 1000 bounces.
    EXPECT_LT(s.stats.iterations, 1000);
    EXPECT_LE(s.stats.unshotFraction, settings.tolerance);
    const double limit = 7.5 / (1 - r), expected = 7.5 * (1 + geometricSum(r, s.stats.iterations));
    EXPECT_NEAR(expected, limit, 0.01 * limit);
    double lo = 1e30, hi = 0;
    for (size_t g = 0; g < m.layout.grids.size(); ++g)
        for (size_t k = 0; k < s.light.perGrid[g].size(); ++k)
            if (m.layout.grids[g].mapped[k]) {
                const float v = s.light.perGrid[g][k].x;
                ASSERT_TRUE(std::isfinite(v));
                lo = std::min(lo, double(v));
                hi = std::max(hi, double(v));
            }
    const double mean = meanMappedLuxel(m.layout, s.light);
    EXPECT_NEAR(mean, expected, 0.01 * expected);
    // Per patch: σ/L ≈ r √((1 − r) / rays per patch) ≈ 2.7 %; 5σ.
    EXPECT_GT(lo, 0.85 * expected);
    EXPECT_LT(hi, 1.15 * expected);
    std::printf("stress_bright: limit %.2f, %d bounces expected %.2f, mean %.2f, range [%.2f, %.2f]; %s\n",
                limit, s.stats.iterations, expected, mean, lo, hi, s.stats.summary().c_str());
}

TEST(BounceStability, AlbedoNearOneStaysFinite) {
    LoadedMap m = loadBounceMap("furnace", {"-backsplash", "0", "0"});
    setReflectance(m, float(0.999 / kDefaultScale));
    BounceSettings settings;
    settings.maxBounces = 60;
    settings.raysPerPatch = 32;
    settings.patchSize = 64.0f;
    const Solved s = solve(m, q3test::uniformLight(m.layout, glm::vec3(37.5f)), settings);
    EXPECT_EQ(s.stats.iterations, 60);
    const double expected = 37.5 * (1 + geometricSum(0.999, 60));
    const double mean = meanMappedLuxel(m.layout, s.light);
    EXPECT_NEAR(mean, expected, 0.01 * expected);
    for (size_t g = 0; g < m.layout.grids.size(); ++g)
        for (const glm::vec3& c : s.light.perGrid[g]) {
            ASSERT_TRUE(std::isfinite(c.x) && c.x >= 0.0f);
            ASSERT_LT(c.x, 1.2 * expected);
        }
    std::printf("r = 0.999, 60 bounces: expected %.2f, mean %.2f\n", expected, mean);
}

TEST(BounceStability, RefusesReflectanceOfOneOrMore) {
    LoadedMap m = loadBounceMap("furnace", {"-backsplash", "0", "0"});
    setReflectance(m, float(1.0 / kDefaultScale));
    BounceSettings settings;
    settings.maxBounces = 2;
    LuxelLight light = q3test::uniformLight(m.layout, glm::vec3(37.5f));
    BounceStats stats;
    try {
        q3l::solveBounce(*m.scene, *m.tracer, m.layout, light, settings, stats);
        FAIL() << "r = 1 was accepted";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("textures/q3light_test/emit_gray90"), std::string::npos)
            << e.what();
        EXPECT_NE(std::string(e.what()).find("reflectance"), std::string::npos) << e.what();
    }
    // Just below 1 is accepted.
    setReflectance(m, float(0.9999 / kDefaultScale));
    EXPECT_NO_THROW(q3l::solveBounce(*m.scene, *m.tracer, m.layout, light, settings, stats));
}

TEST(BounceStability, TinyHugeAndSliverPatchesStayFinite) {
    // A closed 1024³ box with coarse luxels, and inside it: a 0.125² plate, a 0.01-wide sliver, a 2-unit
    // block with 1-unit luxels. Uniform light: the box must still hold the furnace's series.
    q3test::SyntheticScene s;
    s.addRectangle({0, 0, 0}, {1024, 1024, 0}, {0, 0, 1});
    s.addRectangle({0, 0, 1024}, {1024, 1024, 1024}, {0, 0, -1});
    s.addRectangle({0, 0, 0}, {0, 1024, 1024}, {1, 0, 0});
    s.addRectangle({1024, 0, 0}, {1024, 1024, 1024}, {-1, 0, 0});
    s.addRectangle({0, 0, 0}, {1024, 0, 1024}, {0, 1, 0});
    s.addRectangle({0, 1024, 0}, {1024, 1024, 1024}, {0, -1, 0});
    s.addRectangle({500, 500, 300}, {500.125f, 500.125f, 300}, {0, 0, 1});
    s.addRectangle({500, 500, 300}, {500.125f, 500.125f, 300}, {0, 0, -1});
    s.addPolygon({{100, 100, 200}, {900, 100.01f, 200}, {100, 100.02f, 200}}, {0, 0, 1});
    s.addRectangle({300, 300, 400}, {302, 302, 400}, {0, 0, 1});
    s.finish(64.0f, glm::vec3(0.8f));
    for (size_t i = 6; i < s.scene->materials.size(); ++i)
        s.scene->materials[i].sampleSize = 1.0f;
    std::vector<q3l::LightmapRequest> requests;
    for (size_t i = 0; i < s.bsp->surfaces.size(); ++i)
        requests.push_back({int(i), s.scene->materials[i].sampleSize, std::nullopt});
    s.layout = q3l::allocateLightmaps(*s.bsp, requests);
    LuxelLight light = q3test::uniformLight(s.layout, glm::vec3(50.0f));
    BounceSettings settings;
    settings.maxBounces = 4;
    settings.raysPerPatch = 256;
    settings.patchSize = 32.0f;
    BounceStats stats;
    const q3l::BounceSolution solution =
        q3l::solveBounce(*s.scene, *s.tracer, s.layout, light, settings, stats);
    const double r = kDefaultScale * 0.8, expected = 50.0 * (1 + geometricSum(r, 4));
    for (size_t g = 0; g < s.layout.grids.size(); ++g)
        for (size_t k = 0; k < light.perGrid[g].size(); ++k) {
            const glm::vec3 c = light.perGrid[g][k];
            ASSERT_TRUE(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z)) << "grid " << g;
            ASSERT_GE(c.x, 50.0f) << "grid " << g;
            ASSERT_LT(c.x, 1.5 * expected) << "grid " << g;
        }
    // The box's own luxels (grids 0–5): the series, the small things inside hardly matter.
    double sum = 0;
    size_t n = 0;
    for (size_t g = 0; g < 6; ++g)
        for (size_t k = 0; k < light.perGrid[g].size(); ++k)
            if (s.layout.grids[g].mapped[k]) {
                sum += light.perGrid[g][k].x;
                ++n;
            }
    EXPECT_NEAR(sum / double(n), expected, 0.01 * expected);
    // The small surfaces got light too (the upward plate sees the ceiling; the sliver has no area worth a
    // patch and gathers per luxel).
    for (size_t g = 6; g < s.layout.grids.size(); ++g) {
        double most = 0;
        for (size_t k = 0; k < light.perGrid[g].size(); ++k)
            if (s.layout.grids[g].mapped[k]) most = std::max(most, double(light.perGrid[g][k].x));
        EXPECT_GT(most, 50.0 + 0.5 * (expected - 50.0)) << "grid " << g;
    }
    for (const glm::vec3& v : solution.indirect())
        ASSERT_TRUE(std::isfinite(v.x) && v.x >= 0.0f);
}

TEST(BounceStability, RealStressMapsStayFinite) {
    for (const char* map : {"stress_tiny", "stress_huge"}) {
        LoadedMap m = loadBounceMap(map);
        m.lightDirect();
        BounceSettings settings;
        settings.maxBounces = 3;
        settings.raysPerPatch = 64;
        settings.patchSize = 32.0f;
        const Solved s = solve(m, m.direct, settings);
        double added = 0;
        for (size_t g = 0; g < m.layout.grids.size(); ++g)
            for (size_t k = 0; k < s.light.perGrid[g].size(); ++k) {
                const glm::vec3 c = s.light.perGrid[g][k], d = m.direct.perGrid[g][k];
                ASSERT_TRUE(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z)) << map;
                ASSERT_GE(c.x, d.x) << map;
                added += c.x - d.x;
            }
        EXPECT_GT(added, 0.0) << map;
        for (const glm::vec3& v : s.solution.indirect())
            ASSERT_TRUE(std::isfinite(v.x) && v.x >= 0.0f) << map;
    }
}

TEST(BounceCornell, RedAndGreenBleedOntoTheFloor) {
    LoadedMap m = loadBounceMap("cornell_bright");
    m.lightDirect();
    BounceSettings settings;
    settings.maxBounces = 2;
    settings.raysPerPatch = 256;
    settings.patchSize = 32.0f;
    const Solved s = solve(m, m.direct, settings);
    // Floor luxels (normal up, z ≈ 0) within 100 units of the red wall (x = 0) and of the green one (x =
    // 552).
    glm::dvec3 directRed(0.0), bouncedRed(0.0), directGreen(0.0), bouncedGreen(0.0);
    for (size_t g = 0; g < m.layout.grids.size(); ++g) {
        const q3l::LuxelGrid& grid = m.layout.grids[g];
        if (grid.planeNormal.z < 0.99f) continue;
        for (size_t k = 0; k < grid.position.size(); ++k) {
            const glm::vec3 p = grid.position[k];
            if (!grid.mapped[k] || p.z > 1.0f) continue;
            if (p.x < 100.0f) {
                directRed += glm::dvec3(m.direct.perGrid[g][k]);
                bouncedRed += glm::dvec3(s.light.perGrid[g][k]);
            } else if (p.x > 452.0f) {
                directGreen += glm::dvec3(m.direct.perGrid[g][k]);
                bouncedGreen += glm::dvec3(s.light.perGrid[g][k]);
            }
        }
    }
    ASSERT_GT(directRed.x, 0.0);
    ASSERT_GT(directGreen.x, 0.0);
    const double directRG = directRed.x / directRed.y, bouncedRG = bouncedRed.x / bouncedRed.y;
    const double directGR = directGreen.y / directGreen.x, bouncedGR = bouncedGreen.y / bouncedGreen.x;
    EXPECT_GT(bouncedRG, 1.05 * directRG);
    EXPECT_GT(bouncedGR, 1.05 * directGR);
    std::printf(
        "floor by the red wall: R/G %.3f direct, %.3f with 2 bounces; by the green wall: G/R %.3f, %.3f\n",
        directRG, bouncedRG, directGR, bouncedGR);
}

TEST(BounceGather, SurfacesRaysCannotLandOnGatherTheSameLight) {
    // A closed box, uniform light, and inside a floating plate that does not occlude (like a patch without
    // -patchshadows): it must gather what the box's own surfaces receive (N bounces in a uniform field).
    q3test::SyntheticScene s;
    s.addRectangle({0, 0, 0}, {512, 512, 0}, {0, 0, 1});
    s.addRectangle({0, 0, 512}, {512, 512, 512}, {0, 0, -1});
    s.addRectangle({0, 0, 0}, {0, 512, 512}, {1, 0, 0});
    s.addRectangle({512, 0, 0}, {512, 512, 512}, {-1, 0, 0});
    s.addRectangle({0, 0, 0}, {512, 0, 512}, {0, 1, 0});
    s.addRectangle({0, 512, 0}, {512, 512, 512}, {0, -1, 0});
    const int plate = s.addRectangle({200, 200, 256}, {312, 312, 256}, {0, 0, 1});
    s.finish(16.0f, glm::vec3(0.9f));
    // Drop the plate from the occluders.
    q3l::OccluderMesh& mesh = s.scene->opaque;
    q3l::OccluderMesh kept;
    for (size_t t = 0; t < mesh.triangleCount(); ++t) {
        if (mesh.triangleSurface[t] == plate) continue;
        const uint32_t base = uint32_t(kept.positions.size());
        for (int c = 0; c < 3; ++c) {
            kept.positions.push_back(mesh.positions[mesh.indices[3 * t + size_t(c)]]);
            kept.st.push_back(glm::vec2(0.0f));
        }
        kept.indices.insert(kept.indices.end(), {base, base + 1, base + 2});
        kept.triangleSurface.push_back(mesh.triangleSurface[t]);
    }
    mesh = kept;
    s.tracer = std::make_unique<q3l::RayTracer>(*s.scene);
    LuxelLight light = q3test::uniformLight(s.layout, glm::vec3(37.5f));
    BounceSettings settings;
    settings.maxBounces = 3;
    settings.raysPerPatch = 256;
    settings.patchSize = 32.0f;
    settings.gatherRays = 512;
    BounceStats stats;
    const q3l::BounceSolution solution =
        q3l::solveBounce(*s.scene, *s.tracer, s.layout, light, settings, stats);
    const double r = kDefaultScale * 0.9, expected = 37.5 * geometricSum(r, 3);
    int plates = 0;
    for (size_t p = 0; p < solution.patches().size(); ++p) {
        if (solution.patches()[p].surface != plate) continue;
        EXPECT_FALSE(solution.patches()[p].receives);
        EXPECT_NEAR(solution.indirect()[p].x, expected, 0.03 * expected);
        ++plates;
    }
    EXPECT_GT(plates, 0);
    // indirectAt at the box's centre and the light grid's sphere gather: the same field.
    const glm::vec3 centre(256, 256, 300);
    EXPECT_NEAR(solution.indirectAt(centre, {0, 0, 1}, 1024).x, expected, 0.03 * expected);
    EXPECT_NEAR(solution.indirectAt(centre, {1, 0, 0}, 1024).x, expected, 0.03 * expected);
    glm::vec3 up(0.0f), side(0.0f);
    solution.forEachIncoming(centre, 4096, [&](const glm::vec3& dir, const glm::vec3& colour) {
        up += colour * std::max(0.0f, dir.z);
        side += colour * std::max(0.0f, -dir.y);
    });
    EXPECT_NEAR(up.x, expected, 0.05 * expected);
    EXPECT_NEAR(side.x, expected, 0.05 * expected);
}

TEST(BounceCurved, BezierFloorTakesPartLikeAFlatOne) {
    // A closed box whose floor is a (flat) Bezier patch that occludes (as with -patchshadows): rays land on
    // it through the nearest-luxel lookup; the uniform field's series must hold on it.
    q3test::SyntheticScene s;
    s.addRectangle({0, 0, 512}, {512, 512, 512}, {0, 0, -1});
    s.addRectangle({0, 0, 0}, {0, 512, 512}, {1, 0, 0});
    s.addRectangle({512, 0, 0}, {512, 512, 512}, {-1, 0, 0});
    s.addRectangle({0, 0, 0}, {512, 0, 512}, {0, 1, 0});
    s.addRectangle({0, 512, 0}, {512, 512, 512}, {0, -1, 0});
    // 3 × 3 controls, a slight bulge up in the middle.
    bsp::Surface patch{};
    patch.surfaceType = bsp::SurfacePatch;
    patch.patchWidth = patch.patchHeight = 3;
    patch.firstVert = int32_t(s.bsp->drawVerts.size());
    patch.numVerts = 9;
    for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 3; ++a) {
            bsp::DrawVert v{};
            v.xyz[0] = 256.0f * float(a);
            v.xyz[1] = 256.0f * float(b);
            v.xyz[2] = (a == 1 && b == 1) ? 16.0f : 0.0f;
            v.normal[2] = 1.0f;
            s.bsp->drawVerts.push_back(v);
        }
    s.bsp->surfaces.push_back(patch);
    s.finish(16.0f, glm::vec3(0.9f));
    const int floor = int(s.bsp->surfaces.size()) - 1;
    const std::span<const bsp::DrawVert> controls(&s.bsp->drawVerts[size_t(patch.firstVert)], 9);
    const q3l::PatchMesh mesh = q3l::tessellatePatch(controls, 3, 3, 8);
    for (size_t k = 0; k + 2 < mesh.indices.size(); k += 3) {
        const uint32_t base = uint32_t(s.scene->opaque.positions.size());
        for (int c = 0; c < 3; ++c) {
            s.scene->opaque.positions.push_back(mesh.vertices[mesh.indices[k + size_t(c)]].position);
            s.scene->opaque.st.push_back(glm::vec2(0.0f));
        }
        s.scene->opaque.indices.insert(s.scene->opaque.indices.end(), {base, base + 1, base + 2});
        s.scene->opaque.triangleSurface.push_back(floor);
    }
    s.tracer = std::make_unique<q3l::RayTracer>(*s.scene);
    LuxelLight light = q3test::uniformLight(s.layout, glm::vec3(37.5f));
    BounceSettings settings;
    settings.maxBounces = 2;
    settings.raysPerPatch = 256;
    settings.patchSize = 32.0f;
    BounceStats stats;
    const q3l::BounceSolution solution =
        q3l::solveBounce(*s.scene, *s.tracer, s.layout, light, settings, stats);
    const double r = kDefaultScale * 0.9, expected = 37.5 * geometricSum(r, 2);
    double floorArea = 0, floorSum = 0;
    for (size_t p = 0; p < solution.patches().size(); ++p) {
        const auto& patchInfo = solution.patches()[p];
        if (patchInfo.surface != floor) continue;
        EXPECT_TRUE(patchInfo.receives);
        floorArea += patchInfo.area;
        floorSum += patchInfo.area * solution.indirect()[p].x;
    }
    ASSERT_GT(floorArea, 512.0 * 512.0 * 0.99);
    // The bulge is 16 units in 512: the field is uniform to within its form factors' change, ~1 %.
    EXPECT_NEAR(floorSum / floorArea, expected, 0.02 * expected);
}

TEST(BounceDeterminism, SameLightForAnyThreadCount) {
    LoadedMap m = loadBounceMap("cornell_bright");
    m.lightDirect();
    BounceSettings settings;
    settings.maxBounces = 3;
    settings.raysPerPatch = 32;
    settings.patchSize = 32.0f;
    LuxelLight one, many;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        one = solve(m, m.direct, settings).light;
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 4);
        many = solve(m, m.direct, settings).light;
    }
    ASSERT_EQ(one.perGrid.size(), many.perGrid.size());
    for (size_t g = 0; g < one.perGrid.size(); ++g)
        ASSERT_TRUE(one.perGrid[g] == many.perGrid[g]) << "grid " << g;
    // And a different seed gives different noise (the seed is used).
    settings.seed ^= 1;
    const LuxelLight other = solve(m, m.direct, settings).light;
    bool differs = false;
    for (size_t g = 0; g < one.perGrid.size() && !differs; ++g)
        differs = one.perGrid[g] != other.perGrid[g];
    EXPECT_TRUE(differs);
}

TEST(BounceDeterminism, ZeroBouncesLeaveTheLightAlone) {
    LoadedMap m = loadBounceMap("cornell_bright");
    m.lightDirect();
    BounceSettings settings;
    settings.maxBounces = 0;
    const Solved s = solve(m, m.direct, settings);
    EXPECT_EQ(s.stats.iterations, 0);
    for (size_t g = 0; g < m.direct.perGrid.size(); ++g)
        ASSERT_TRUE(s.light.perGrid[g] == m.direct.perGrid[g]);
}

// The binary: the furnace's lightmap bytes after N bounces, at interior points of all six faces.
TEST(BounceBinary, FurnaceLightmapsFollowTheSeries) {
    // The expected value uses the direct pass's own area-weighted mean light (its luxels on the faces'
    // edges read low, which lowers what is reflected), and the material's reflectance: 230/255 · 0.5515.
    LoadedMap m = loadBounceMap("furnace", {"-backsplash", "0", "0"});
    m.lightDirect();
    const q3l::PatchSet patches(*m.scene, m.layout);
    double weighted = 0, area = 0;
    for (size_t g = 0; g < m.layout.grids.size(); ++g)
        for (size_t k = 0; k < m.direct.perGrid[g].size(); ++k) {
            weighted += m.direct.perGrid[g][k].x * patches.luxelArea(g)[k];
            area += patches.luxelArea(g)[k];
        }
    const double meanDirect = weighted / area;
    const double r =
        q3l::effectiveReflectance(m.scene->materials[size_t(m.layout.grids[0].surface)], 0.25f).x;
    const std::vector<std::pair<glm::vec3, glm::vec3>> probes = {
        {{0, 0, 0}, {0, 0, 1}},        {{100, -60, 0}, {0, 0, 1}},   {{0, 0, 512}, {0, 0, -1}},
        {{-90, 120, 512}, {0, 0, -1}}, {{-256, 0, 256}, {1, 0, 0}},  {{256, 50, 300}, {-1, 0, 0}},
        {{0, -256, 256}, {0, 1, 0}},   {{-40, 256, 180}, {0, -1, 0}}};
    for (const int bounces : {1, 4}) {
        const bsp::Bsp lit =
            q3test::compileTestMap("furnace", "-bounce " + std::to_string(bounces) + " -backsplash 0 0");
        const double expected = 37.5 + meanDirect * geometricSum(r, bounces);
        // The default rays per patch n: σ per patch ≈ 37.5 √(r Σ r^b / n) (3.2 for 4 bounces at 64); ±
        // rounding.
        const double sigma =
            37.5 * std::sqrt(r * geometricSum(r, bounces) / double(q3l::BounceSettings{}.raysPerPatch));
        double sum = 0;
        for (const auto& [point, normal] : probes) {
            const auto value = q3test::lightmapAt(lit, point, normal);
            ASSERT_TRUE(value) << point.x << " " << point.y << " " << point.z;
            EXPECT_NEAR(value->x, expected, 5 * sigma + 0.5)
                << bounces << " bounces at " << point.x << " " << point.y << " " << point.z;
            sum += value->x;
        }
        const double mean = sum / double(probes.size());
        EXPECT_NEAR(mean, expected, 5 * sigma / std::sqrt(double(probes.size())) + 0.5);
        std::printf("%d bounces: expected %.2f (mean direct %.3f, r %.4f), probes' mean %.2f, σ %.2f\n",
                    bounces, expected, meanDirect, r, mean, sigma);
    }
}

// -bouncegrid: the furnace's light field is uniform, so every grid cell's light (ambient + directed, what
// a model facing the light gets) grows by the factor the walls' luxels grow by; without it the grid keeps
// the direct light only.
TEST(BounceBinary, BounceGridAddsTheIndirectLightToTheGrid) {
    const auto gridMean = [](const bsp::Bsp& b) {
        double sum = 0;
        for (const bsp::GridPoint& g : b.lightGrid)
            sum += double(g.ambient[0]) + double(g.directed[0]);
        return sum / double(std::max<size_t>(b.lightGrid.size(), 1));
    };
    const auto wallMean = [](const bsp::Bsp& b) {
        double sum = 0;
        int n = 0;
        for (const glm::vec3 p : {glm::vec3(0, 0, 0), glm::vec3(100, -60, 0), glm::vec3(0, 0, 512)})
            if (const auto v = q3test::lightmapAt(b, p, p.z > 0 ? glm::vec3(0, 0, -1) : glm::vec3(0, 0, 1))) {
                sum += v->x;
                ++n;
            }
        return n ? sum / n : 0.0;
    };
    const bsp::Bsp direct = q3test::compileTestMap("furnace", "-backsplash 0 0");
    const bsp::Bsp bounced = q3test::compileTestMap("furnace", "-bounce 2 -backsplash 0 0");
    const bsp::Bsp gridded = q3test::compileTestMap("furnace", "-bounce 2 -bouncegrid -backsplash 0 0");
    ASSERT_FALSE(direct.lightGrid.empty());
    ASSERT_EQ(direct.lightGrid.size(), gridded.lightGrid.size());
    EXPECT_EQ(gridMean(bounced), gridMean(direct)) << "the grid changed without -bouncegrid";
    const double luxelGain = wallMean(bounced) / wallMean(direct);
    const double gridGain = gridMean(gridded) / gridMean(direct);
    EXPECT_GT(luxelGain, 1.5);
    EXPECT_NEAR(gridGain, luxelGain, 0.1 * luxelGain);
    std::printf("furnace -bounce 2: luxels × %.3f, grid × %.3f with -bouncegrid\n", luxelGain, gridGain);
}

// q3map2's own figures for furnace_white (shared/README.md): mean 16.3 direct, 37 after 8 bounces. Our
// mean is over points spread evenly over the six inner faces (the lamp included); q3map2's outermost luxels
// read ~27 % low, so its direct mean sits a little under ours.
TEST(BounceBinary, FurnaceWhiteMatchesQ3map2sFigures) {
    const auto faceMean = [](const bsp::Bsp& b) {
        double sum = 0;
        int n = 0;
        for (float u = -248; u <= 248; u += 16)
            for (float v = 8; v <= 504; v += 16) {
                const float w = u, h = v - 256.0f; // floor/ceiling use (u, h) over [-256, 256]²
                const std::pair<glm::vec3, glm::vec3> probes[6] = {
                    {{w, h, 0}, {0, 0, 1}},    {{w, h, 512}, {0, 0, -1}}, {{-256, w, v}, {1, 0, 0}},
                    {{256, w, v}, {-1, 0, 0}}, {{w, -256, v}, {0, 1, 0}}, {{w, 256, v}, {0, -1, 0}}};
                for (const auto& [point, normal] : probes)
                    if (const auto value = q3test::lightmapAt(b, point, normal)) {
                        sum += value->x;
                        ++n;
                    }
            }
        EXPECT_EQ(n, 6 * 32 * 32);
        return sum / std::max(n, 1);
    };
    const double direct = faceMean(q3test::compileTestMap("furnace_white", ""));
    const double bounced = faceMean(q3test::compileTestMap("furnace_white", "-bounce 8"));
    std::printf("furnace_white: mean %.2f direct (q3map2 16.3), %.2f after 8 bounces (q3map2 37)\n", direct,
                bounced);
    EXPECT_NEAR(direct, 16.3, 0.08 * 16.3);
    EXPECT_GE(direct, 16.3 * 0.98);
    EXPECT_NEAR(bounced, 37.0, 0.05 * 37.0);
}

TEST(BounceBinary, ReflectanceOfOneOrMoreIsAClearError) {
    // -bouncescale 10 makes bounceScale 2.5 and r = 5.5 ρ: refused, naming the shader.
    const auto dir = q3test::tempDir("bounce_refuse");
    std::filesystem::copy(q3test::testMapsBase(), dir, std::filesystem::copy_options::recursive);
    std::string output;
    const int status =
        q3test::run(q3test::q3lightBinary() + " -light -bounce 2 -bouncescale 10 -fs_basepath " +
                        dir.string() + " " + (dir / "baseq3/maps/furnace.map").string(),
                    &output);
    EXPECT_NE(status, 0);
    EXPECT_NE(output.find("emit_gray90"), std::string::npos) << output;
    EXPECT_NE(output.find("reflectance"), std::string::npos) << output;
}

} // namespace
