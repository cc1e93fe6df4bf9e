// -samples N (AdaptiveSampler): q3map2's adaptive subsampling, decided light by light at each light's own
// edges, on oacmpdm5 as OpenArena ships it (224 point lights, hard shadows of pillars and ledges).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "q3light/adaptive_samples.h"
#include "q3light/direct.h"
#include "test_bounce_support.h"

namespace {

// The direct light of every luxel with only the point lights `keep(index)` accepts, sampled per `settings`.
template <typename Keep>
q3l::LuxelLight lightWith(const q3test::LoadedMap& m, Keep&& keep, int samples,
                          q3l::LightmapDirectStats* stats = nullptr) {
    q3l::LightSet lights = m.lights;
    lights.points.clear();
    for (size_t i = 0; i < m.lights.points.size(); ++i)
        if (keep(i)) lights.points.push_back(m.lights.points[i]);
    const q3l::DirectLighting direct(*m.scene, lights, *m.tracer);
    q3l::LightmapDirectStats own;
    return q3l::lightLuxels(direct, m.layout, {1, samples, false}, stats ? *stats : own);
}

struct Dm5 {
    q3test::LoadedMap map = q3test::loadShippedOacmpMap("oacmpdm5", "adaptive_samples", {"-fast"});
};
const Dm5& dm5() {
    static const Dm5 loaded;
    return loaded;
}

// q3map2 decides each light's subsamples from that light's values alone, so the change -samples makes is
// the sum of what it makes to each light by itself: lit by two halves of the lights apart, the refinements
// add up to the refinement of both together (to float rounding). A test on the summed light (luxels that
// differ from a neighbour by some units) refines where two lights' edges add up, and not where a bright
// light hides a dim one's edge; it fails this.
TEST(AdaptiveSamples, RefineEachLightAtItsOwnEdges) {
    const q3test::LoadedMap& m = dm5().map;
    auto even = [](size_t i) { return i % 2 == 0; };
    auto odd = [](size_t i) { return i % 2 == 1; };
    auto all = [](size_t) { return true; };
    const q3l::LuxelLight a1 = lightWith(m, even, 1), a2 = lightWith(m, even, 2);
    const q3l::LuxelLight b1 = lightWith(m, odd, 1), b2 = lightWith(m, odd, 2);
    q3l::LightmapDirectStats stats;
    const q3l::LuxelLight both1 = lightWith(m, all, 1), both2 = lightWith(m, all, 2, &stats);
    size_t changed = 0, luxels = 0;
    double worst = 0.0;
    for (size_t gi = 0; gi < m.layout.grids.size(); ++gi)
        for (size_t k = 0; k < both1.perGrid[gi].size(); ++k) {
            if (!m.layout.grids[gi].mapped[k]) continue;
            ++luxels;
            const glm::vec3 together = both2.perGrid[gi][k] - both1.perGrid[gi][k];
            const glm::vec3 apart =
                (a2.perGrid[gi][k] - a1.perGrid[gi][k]) + (b2.perGrid[gi][k] - b1.perGrid[gi][k]);
            const glm::vec3 d = glm::abs(together - apart);
            worst = std::max(worst, double(std::max({d.x, d.y, d.z})));
            if (std::max({std::abs(together.x), std::abs(together.y), std::abs(together.z)}) > 1.0f)
                ++changed;
        }
    std::printf("oacmpdm5 -samples 2: %zu of %zu luxels change by over a unit, %llu subsamples; largest "
                "departure from the sum of the halves %.2g units\n",
                changed, luxels, (unsigned long long)stats.adaptiveSamples, worst);
    EXPECT_GT(changed, 1000u); // the shadow edges of a real map
    EXPECT_LT(changed, luxels / 10);
    EXPECT_LT(worst, 1e-3);
}

// A luxel none of whose 2×2 stamps is partly lit and partly dark by a light keeps that light's first value
// exactly: with one light, every luxel with an open sample whose 3×3 block is lit all through (or dark all
// through) is the same with -samples 2 as without, and the luxels that change all lie at the light's edges.
TEST(AdaptiveSamples, LeaveLuxelsOffEveryEdgeAsTheyWere) {
    const q3test::LoadedMap& m = dm5().map;
    // The light whose refinement changes the most luxels (a light in the open, with shadows around it).
    size_t best = 0, bestChanged = 0;
    for (size_t light = 0; light < m.lights.points.size(); light += 16) {
        auto only = [light](size_t i) { return i == light; };
        const q3l::LuxelLight one = lightWith(m, only, 1), two = lightWith(m, only, 2);
        size_t changed = 0;
        for (size_t gi = 0; gi < one.perGrid.size(); ++gi)
            for (size_t k = 0; k < one.perGrid[gi].size(); ++k)
                changed += one.perGrid[gi][k] != two.perGrid[gi][k];
        if (changed > bestChanged) best = light, bestChanged = changed;
    }
    ASSERT_GT(bestChanged, 20u);
    auto only = [best](size_t i) { return i == best; };
    const q3l::LuxelLight one = lightWith(m, only, 1), two = lightWith(m, only, 2);
    size_t uniform = 0, changed = 0, changedAtEdges = 0;
    for (size_t gi = 0; gi < one.perGrid.size(); ++gi) {
        const q3l::LuxelGrid& g = m.layout.grids[gi];
        for (int j = 1; j + 1 < g.height; ++j)
            for (int i = 1; i + 1 < g.width; ++i) {
                int lit = 0, mapped = 0;
                for (int b = -1; b <= 1; ++b)
                    for (int a = -1; a <= 1; ++a) {
                        const size_t k = g.index(i + a, j + b);
                        mapped += g.mapped[k];
                        const glm::vec3 v = one.perGrid[gi][k];
                        lit += v.x + v.y + v.z > 0.0f;
                    }
                if (mapped < 9) continue;
                const size_t k = g.index(i, j);
                // An occluded luxel (no open sample) takes its neighbours' mean after their refinement.
                if (!q3l::placeLuxelSample(*m.scene, g, m.compile->direct().surfaceClusters(g.surface),
                                           g.samplePosition[k], g.normal[k], 1.0f))
                    continue;
                const bool same = one.perGrid[gi][k] == two.perGrid[gi][k];
                if (lit == 0 || lit == 9) {
                    ++uniform;
                    EXPECT_TRUE(same) << "grid " << gi << " luxel " << i << " " << j;
                } else if (!same) {
                    ++changedAtEdges;
                }
                changed += !same;
            }
    }
    std::printf("oacmpdm5 light %zu alone: %zu luxels inside lit or dark blocks unchanged; %zu changed, "
                "all at its edges\n",
                best, uniform, changed);
    EXPECT_GT(uniform, 1000u);
    EXPECT_GT(changedAtEdges, 10u);
    EXPECT_EQ(changed, changedAtEdges);
}

// -samples N subsamples N − 1 levels deep: a third level adds subsamples where the second level's stamps
// still straddle an edge, and brings the luxels there nearer the limit (the fraction of each luxel's area
// the light reaches): the change from 2 to 3 is smaller than the change from 1 to 2.
TEST(AdaptiveSamples, DeeperLevelsConverge) {
    const q3test::LoadedMap& m = dm5().map;
    auto all = [](size_t) { return true; };
    q3l::LightmapDirectStats s2, s3, s4;
    const q3l::LuxelLight one = lightWith(m, all, 1), two = lightWith(m, all, 2, &s2),
                          three = lightWith(m, all, 3, &s3), four = lightWith(m, all, 4, &s4);
    auto rms = [&](const q3l::LuxelLight& x, const q3l::LuxelLight& y) {
        double sum = 0.0;
        size_t n = 0;
        for (size_t gi = 0; gi < x.perGrid.size(); ++gi)
            for (size_t k = 0; k < x.perGrid[gi].size(); ++k) {
                const glm::vec3 d = x.perGrid[gi][k] - y.perGrid[gi][k];
                sum += double(glm::dot(d, d)) / 3.0;
                ++n;
            }
        return std::sqrt(sum / double(n));
    };
    const double d12 = rms(one, two), d23 = rms(two, three), d34 = rms(three, four);
    std::printf("oacmpdm5 -samples 2/3/4: %llu / %llu / %llu subsamples; RMS change 1->2 %.3f, 2->3 %.3f, "
                "3->4 %.3f units\n",
                (unsigned long long)s2.adaptiveSamples, (unsigned long long)s3.adaptiveSamples,
                (unsigned long long)s4.adaptiveSamples, d12, d23, d34);
    EXPECT_GT(s3.adaptiveSamples, s2.adaptiveSamples);
    EXPECT_GT(s4.adaptiveSamples, s3.adaptiveSamples);
    EXPECT_GT(d12, 0.0);
    EXPECT_LT(d23, d12);
    EXPECT_LT(d34, d23);
}

// q3map2 judges -samples' stamps over the raw lightmap, across its surfaces: on oacmpdm8 the strips' end
// luxels beside the arm of a U-shaped glowing patch lie behind the arm's piece (AreaLights tests), but the
// wall's luxel next to them in the same raw lightmap (another surface, or the raw lightmap's ring past the
// strip's rectangle) is in front of it, so the stamp is partly lit and the end luxels take subsamples a
// quarter luxel out, where the arm reaches. Judged within each surface's own luxels they were not refined:
// (27 28 29) and (22 23 23) where q3map2 reads (76 79 81) and (59 60 61) (q3map2 2.5.17n, -fast -samples 2,
// the input of maps/parity).
TEST(AdaptiveSamples, StampsReachOverTheSurfaceNextDoor) {
    const bsp::Bsp lit = q3test::lightParityMap("oacmpdm8", "-fast -samples 2", "adaptive_raw_neighbours");
    const double lower = q3test::stripEndsDifference(lit, 17.25f, {76, 79, 81}, {77, 81, 82});
    const double upper = q3test::stripEndsDifference(lit, 248.0f, {59, 60, 61}, {58, 59, 59});
    std::printf(
        "[measured] oacmpdm8 strips' ends with -samples 2: largest difference from q3map2 %.0f, %.0f\n",
        lower, upper);
    EXPECT_LE(lower, 4.0);
    EXPECT_LE(upper, 4.0);
}

} // namespace
