// The Monte Carlo form-factor estimator (the solver's own ray sampling and hit → patch mapping) against
// analytic form factors, and its reciprocity and row sums in closed rooms (the furnace; the stress_huge
// room near ±65536).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "q3light/bounce.h"
#include "q3light/radiosity_patches.h"
#include "test_bounce_support.h"

namespace {

using q3l::PatchOptions;
using q3l::PatchSet;
using q3test::SyntheticScene;

constexpr double kPi = std::numbers::pi;

// Differential area to a parallel rectangle a × b whose corner lies on the area's normal at distance c:
// X = a / c, Y = b / c.
double pointToCornerRectangle(double X, double Y) {
    const double sx = std::sqrt(1 + X * X), sy = std::sqrt(1 + Y * Y);
    return (X / sx * std::atan(Y / sx) + Y / sy * std::atan(X / sy)) / (2 * kPi);
}

// Two parallel, coaxial, equal rectangles a × b at distance c: X = a / c, Y = b / c.
double parallelRectangles(double X, double Y) {
    const double x2 = X * X, y2 = Y * Y;
    return 2 / (kPi * X * Y) *
           (0.5 * std::log((1 + x2) * (1 + y2) / (1 + x2 + y2)) +
            X * std::sqrt(1 + y2) * std::atan(X / std::sqrt(1 + y2)) +
            Y * std::sqrt(1 + x2) * std::atan(Y / std::sqrt(1 + x2)) - X * std::atan(X) - Y * std::atan(Y));
}

// From a rectangle of width w to a perpendicular one of height h sharing its edge of length l (Hottel's
// formula): W = w / l, H = h / l.
double perpendicularRectangles(double W, double H) {
    const double w2 = W * W, h2 = H * H, s = std::sqrt(w2 + h2);
    const double logTerm = std::log((1 + w2) * (1 + h2) / (1 + w2 + h2)) +
                           w2 * std::log(w2 * (1 + w2 + h2) / ((1 + w2) * (w2 + h2))) +
                           h2 * std::log(h2 * (1 + w2 + h2) / ((1 + h2) * (w2 + h2)));
    return (W * std::atan(1 / W) + H * std::atan(1 / H) - s * std::atan(1 / s) + 0.25 * logTerm) / (kPi * W);
}

// The form factor from the (single) patch of surface `from` to the patch of surface `to`, and its binomial
// standard error.
struct Estimate {
    double value = 0.0, standardError = 0.0;
};
Estimate formFactor(const SyntheticScene& s, const PatchSet& patches, int from, int to, int rays) {
    const int source = patches.blocks(size_t(patches.gridOfSurface(from))).patchOfBlock[0];
    const int target = patches.blocks(size_t(patches.gridOfSurface(to))).patchOfBlock[0];
    EXPECT_GE(source, 0);
    EXPECT_GE(target, 0);
    Estimate e;
    for (const auto& [j, f] : q3l::estimateFormFactors(patches, *s.tracer, size_t(source), rays, 12345))
        if (j == target) e.value = f;
    const double p = std::clamp(e.value, 1.0 / rays, 1.0 - 1.0 / rays);
    e.standardError = std::sqrt(p * (1 - p) / rays);
    return e;
}

// One patch per surface.
const PatchOptions kWholeSurfaces{1e6f};
constexpr int kRays = 1 << 16;

TEST(FormFactorFormulas, MatchTabulatedValues) {
    // Textbook values (Howell's catalogue): unit squares parallel at distance 1, perpendicular with a
    // common edge; a point below the centre of a square of side 2c (the plates map: 0.2395 at side c... see
    // shared/README: a 256² emitter 256 above gives F = 0.2395).
    EXPECT_NEAR(parallelRectangles(1, 1), 0.19982, 5e-5);
    EXPECT_NEAR(perpendicularRectangles(1, 1), 0.20004, 5e-5);
    EXPECT_NEAR(4 * pointToCornerRectangle(0.5, 0.5), 0.2395, 1e-4);
}

TEST(FormFactor, PointToParallelSquare) {
    // A 0.5-unit source (a point at this scale) 256 units below the centre of a 256² square, and another
    // below the corner of a 256 × 128 rectangle.
    SyntheticScene s;
    const int centreSource = s.addRectangle({-0.25f, -0.25f, 0}, {0.25f, 0.25f, 0}, {0, 0, 1});
    const int centreTarget = s.addRectangle({-128, -128, 256}, {128, 128, 256}, {0, 0, -1});
    const int cornerSource = s.addRectangle({999.75f, -0.25f, 0}, {1000.25f, 0.25f, 0}, {0, 0, 1});
    const int cornerTarget = s.addRectangle({1000, 0, 256}, {1256, 128, 256}, {0, 0, -1});
    s.finish(16.0f);
    const PatchSet patches(*s.scene, s.layout, kWholeSurfaces);

    const Estimate centre = formFactor(s, patches, centreSource, centreTarget, kRays);
    EXPECT_NEAR(centre.value, 4 * pointToCornerRectangle(0.5, 0.5), 3 * centre.standardError);
    const Estimate corner = formFactor(s, patches, cornerSource, cornerTarget, kRays);
    // Corner of the source's square is 0.25 off the rectangle's corner: F changes by O(0.25/256) there.
    EXPECT_NEAR(corner.value, pointToCornerRectangle(1.0, 0.5), 3 * corner.standardError + 2e-4);
}

TEST(FormFactor, ParallelCoaxialSquares) {
    for (const float distance : {64.0f, 32.0f, 128.0f}) {
        SyntheticScene s;
        const int bottom = s.addRectangle({0, 0, 0}, {64, 64, 0}, {0, 0, 1});
        const int top = s.addRectangle({0, 0, distance}, {64, 64, distance}, {0, 0, -1});
        s.finish(16.0f);
        const PatchSet patches(*s.scene, s.layout, kWholeSurfaces);
        const double X = 64.0 / distance;
        const Estimate up = formFactor(s, patches, bottom, top, kRays);
        const Estimate down = formFactor(s, patches, top, bottom, kRays);
        EXPECT_NEAR(up.value, parallelRectangles(X, X), 3 * up.standardError) << "distance " << distance;
        EXPECT_NEAR(down.value, parallelRectangles(X, X), 3 * down.standardError) << "distance " << distance;
    }
}

TEST(FormFactor, PerpendicularRectanglesSharingAnEdge) {
    struct Case {
        float width, height, edge; // floor width (x), wall height (z), common edge length (y)
    };
    for (const Case c : {Case{64, 64, 64}, Case{64, 32, 128}, Case{128, 64, 32}}) {
        SyntheticScene s;
        const int floor = s.addRectangle({0, 0, 0}, {c.width, c.edge, 0}, {0, 0, 1});
        const int wall = s.addRectangle({0, 0, 0}, {0, c.edge, c.height}, {1, 0, 0});
        s.finish(16.0f);
        const PatchSet patches(*s.scene, s.layout, kWholeSurfaces);
        const double W = c.width / c.edge, H = c.height / c.edge;
        const Estimate toWall = formFactor(s, patches, floor, wall, kRays);
        EXPECT_NEAR(toWall.value, perpendicularRectangles(W, H), 3 * toWall.standardError)
            << c.width << "×" << c.edge << " floor to " << c.height << " wall";
        const Estimate toFloor = formFactor(s, patches, wall, floor, kRays);
        EXPECT_NEAR(toFloor.value, perpendicularRectangles(H, W), 3 * toFloor.standardError)
            << c.height << " wall to " << c.width << "×" << c.edge << " floor";
    }
}

TEST(FormFactor, ErrorFallsLikeInverseSquareRootOfRays) {
    // Over many seeds: the RMS error at 16× the rays must be at least ~3× smaller (1/√n gives 4×;
    // stratification can only help).
    SyntheticScene s;
    const int floor = s.addRectangle({0, 0, 0}, {64, 64, 0}, {0, 0, 1});
    const int wall = s.addRectangle({0, 0, 0}, {0, 64, 64}, {1, 0, 0});
    s.finish(16.0f);
    const PatchSet patches(*s.scene, s.layout, kWholeSurfaces);
    const double exact = perpendicularRectangles(1, 1);
    const int source = patches.blocks(size_t(patches.gridOfSurface(floor))).patchOfBlock[0];
    const int target = patches.blocks(size_t(patches.gridOfSurface(wall))).patchOfBlock[0];
    auto rmsError = [&](int rays) {
        double sum = 0;
        constexpr int kSeeds = 64;
        for (int seed = 0; seed < kSeeds; ++seed) {
            double f = 0;
            for (const auto& [j, value] :
                 q3l::estimateFormFactors(patches, *s.tracer, size_t(source), rays, seed))
                if (j == target) f = value;
            sum += (f - exact) * (f - exact);
        }
        return std::sqrt(sum / kSeeds);
    };
    const double coarse = rmsError(64), fine = rmsError(1024);
    // And the coarse error itself is below the binomial (independent rays) standard error.
    EXPECT_LT(coarse, 1.2 * std::sqrt(exact * (1 - exact) / 64));
    EXPECT_GT(coarse / fine, 3.0) << "RMS error " << coarse << " at 64 rays, " << fine << " at 1024";
    std::printf("F = %.5f: RMS error %.5f at 64 rays, %.5f at 1024 (binomial %.5f, %.5f)\n", exact, coarse,
                fine, std::sqrt(exact * (1 - exact) / 64), std::sqrt(exact * (1 - exact) / 1024));
}

// Row sums and reciprocity in a closed room.
void checkClosedRoom(const q3test::LoadedMap& m, double minRowSum) {
    const PatchSet patches(*m.scene, m.layout, PatchOptions{32.0f});
    ASSERT_GT(patches.size(), 100u);
    constexpr int kRowRays = 1024;
    std::vector<std::vector<std::pair<int, double>>> rows(patches.size());
    double sum = 0, lowest = 1;
    for (size_t p = 0; p < patches.size(); ++p) {
        rows[p] = q3l::estimateFormFactors(patches, *m.tracer, p, kRowRays, 99);
        double row = 0;
        for (const auto& [j, f] : rows[p])
            row += f;
        sum += row;
        lowest = std::min(lowest, row);
    }
    // Every ray from inside a closed room lands on a patch: Σ_j F_ij = 1 (a ray lost is a leak).
    EXPECT_GT(lowest, minRowSum);
    EXPECT_GT(sum / double(patches.size()), 1.0 - (1.0 - minRowSum) / 10);

    // Reciprocity A_i F_ij = A_j F_ji, for pairs on different faces, with more rays: z-scores.
    constexpr int kPairRays = 16384;
    auto factor = [&](size_t i, size_t j) {
        for (const auto& [k, f] : q3l::estimateFormFactors(patches, *m.tracer, i, kPairRays, 7))
            if (size_t(k) == j) return f;
        return 0.0;
    };
    double sumZ2 = 0;
    int pairs = 0;
    for (size_t k = 0; k < 40; ++k) {
        // A patch spread over the room, and from its coarse row: the patch of another face it sees most
        // (even k) or one it sees little (odd k).
        const size_t i = (k * 9973) % patches.size();
        std::vector<std::pair<double, int>> others;
        for (const auto& [j, f] : rows[i])
            if (glm::dot(patches[i].normal, patches[size_t(j)].normal) < 0.99f && f >= 2e-3)
                others.emplace_back(f, j);
        if (others.empty()) continue;
        std::sort(others.begin(), others.end());
        const size_t j = size_t(k % 2 == 0 ? others.back().second : others[others.size() / 4].second);
        const double fij = factor(i, j), fji = factor(j, i);
        const double ai = patches[i].area, aj = patches[j].area;
        const double variance = ai * ai * std::max(fij, 1.0 / kPairRays) * (1 - fij) / kPairRays +
                                aj * aj * std::max(fji, 1.0 / kPairRays) * (1 - fji) / kPairRays;
        const double z = (ai * fij - aj * fji) / std::sqrt(variance);
        EXPECT_LT(std::abs(z), 4.0) << "patches " << i << ", " << j << ": A F = " << ai * fij << " vs "
                                    << aj * fji;
        sumZ2 += z * z;
        ++pairs;
    }
    EXPECT_GE(pairs, 20);
    // Mean z² is ≈ 1 for independent binomial errors, less with stratified rays.
    EXPECT_LT(sumZ2 / pairs, 2.0);
    std::printf("%zu patches: lowest row sum %.6f, mean %.7f; reciprocity: mean z² %.3f over %d pairs\n",
                patches.size(), lowest, sum / double(patches.size()), sumZ2 / pairs, pairs);
}

TEST(FormFactor, FurnaceRowSumsAndReciprocity) {
    checkClosedRoom(q3test::loadTestMap("furnace", {"-backsplash", "0", "0"}), 0.999);
}

TEST(FormFactor, RowSumsAndReciprocityNear65536) {
    // The stress_huge room is centred at (60000, 60000, 60000): float precision at its coarsest.
    checkClosedRoom(q3test::loadTestMap("stress_huge"), 0.995);
}

} // namespace
