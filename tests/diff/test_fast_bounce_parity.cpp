// q3map2's -fast bounce, against its recorded figure: on cornell_bright (the Cornell box lit by a 3000
// surface-light panel) q3map2 2.5.17n's `-fast -bounce 2` adds 6.149 units to the mean of the lightmaps
// that its `-fast` writes (../shared/peer/pair.sh cornell_bright -fast and -fast -bounce 2, 2026-12-17,
// `q3light diff` of the two). Without q3map2's -fast cut of its bounce lights q3light added 11.4, with the
// cut but not its colour-gradient halving (the panel's neighbourhood is brighter than white) 8.1
// (fast_bounce.h, docs/radiosity.md).
#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "q3light/diff/lighting_diff.h"
#include "support/test_support.h"

namespace {

TEST(FastBounceParity, CornellBrightBouncesAsMuchAsQ3map2s) {
    constexpr double kQ3map2Bounced = 6.149;
    const bsp::Bsp direct = q3test::compileTestMap("cornell_bright", "-fast -threads 2");
    const bsp::Bsp bounced = q3test::compileTestMap("cornell_bright", "-fast -bounce 2 -threads 2");
    const q3l::diff::DiffReport report = q3l::diff::compareLighting(direct, bounced);
    std::printf("cornell_bright -fast -bounce 2 adds %.3f on the mean of the lightmaps (q3map2 %.3f)\n",
                report.lightmap.mean, kQ3map2Bounced);
    EXPECT_NEAR(report.lightmap.mean, kQ3map2Bounced, 0.05 * kQ3map2Bounced);
}

} // namespace
