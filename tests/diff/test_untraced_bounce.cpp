// The bounce between patch meshes, against recorded q3map2 figures (fingerprints of its lit maps).
#include <cstdio>
#include <utility>

#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "q3light/diff/fingerprint.h"
#include "support/test_support.h"

namespace {

// Patch meshes are not in the tracer (without -patchshadows): their patches shoot, but no gather sees
// them, so one patch lit nothing of another. q3map2's bounce lights reach past every patch; q3light's
// gatherers now take the untraced surfaces' bounce lights (bounce_lights.h). Recorded with q3map2 2.5.17n
// (`-fast` and `-fast -bounce 2` on its own BSP-stage output of oacmpdm8), the bounced light per point of
// three floor patches (the fingerprint's points, bench/bounced_light): 236 +3.67, 162 +4.60, 232 +8.92;
// before, q3light's read +0.82, +1.30 and +5.41.
TEST(UntracedBounce, PatchesTakeTheBounceOfOtherPatchesAsQ3map2Gives) {
    const bsp::Bsp unbounced = q3test::lightParityMap("oacmpdm8", "-fast", "untraced_bounce_direct");
    const bsp::Bsp bounced = q3test::lightParityMap("oacmpdm8", "-fast -bounce 2", "untraced_bounce");
    const q3l::diff::Fingerprint before = q3l::diff::fingerprintOf(unbounced, "oacmpdm8 -fast", "");
    const q3l::diff::Fingerprint after = q3l::diff::fingerprintOf(bounced, "oacmpdm8 -fast -bounce 2", "");
    for (auto [surface, q3map2] : {std::pair{236, 3.67}, std::pair{162, 4.60}, std::pair{232, 8.92}}) {
        const glm::vec3 added = after.surfaces[size_t(surface)].mean - before.surfaces[size_t(surface)].mean;
        const double grey = (double(added.x) + double(added.y) + double(added.z)) / 3.0;
        std::printf("[measured] oacmpdm8 floor patch %d: bounced light %+.2f per point (q3map2 %+.2f)\n",
                    surface, grey, q3map2);
        EXPECT_NEAR(grey, q3map2, 0.15 * q3map2) << "surface " << surface;
    }
}

} // namespace
