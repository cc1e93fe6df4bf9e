// The command line's light scales follow q3map2: -pointscale, -areascale, -skyscale, -bouncescale and
// -scale multiply the defaults (7500 photons per unit of "light", 0.25, 1, 0.25), so a build menu written
// for q3map2 lights the same. -bouncescale 1.81333 is the shared README's "r = ρ".
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "q3light/bounce.h"
#include "q3light/options.h"
#include "support/test_support.h"

namespace {

q3l::LightOptions parse(std::vector<std::string> args) {
    args.insert(args.begin(), {"q3light", "-light"});
    args.push_back("maps/x.map");
    std::vector<char*> argv;
    for (std::string& a : args)
        argv.push_back(a.data());
    return *q3l::parseLightOptions(int(argv.size()), argv.data());
}

} // namespace

TEST(LightOptions, ScalesMultiplyQ3map2sDefaults) {
    const q3l::LightOptions defaults = parse({});
    EXPECT_EQ(defaults.pointScale, 7500.0f);
    EXPECT_EQ(defaults.areaScale, 0.25f);
    EXPECT_EQ(defaults.bounceScale, 0.25f);
    const q3l::LightOptions o =
        parse({"-pointscale", "2", "-areascale", "0.5", "-skyscale", "3", "-bouncescale", "2"});
    EXPECT_EQ(o.pointScale, 15000.0f);
    EXPECT_EQ(o.areaScale, 0.125f);
    EXPECT_EQ(o.skyScale, 3.0f);
    EXPECT_EQ(o.bounceScale, 0.5f);
    // q3map2's short spellings.
    const q3l::LightOptions shortNames = parse({"-point", "2", "-area", "0.5", "-sky", "3"});
    EXPECT_EQ(shortNames.pointScale, 15000.0f);
    EXPECT_EQ(shortNames.areaScale, 0.125f);
    EXPECT_EQ(shortNames.skyScale, 3.0f);
    // -scale scales every light, bounced light included.
    const q3l::LightOptions all = parse({"-scale", "2", "-bouncescale", "1.5"});
    EXPECT_EQ(all.scale, 2.0f);
    EXPECT_EQ(all.bounceScale, 0.75f);
}

TEST(LightOptions, BounceScaleOf1Point81333MakesTheReflectanceTheAlbedo) {
    q3l::SurfaceMaterial white;
    white.reflectance = glm::vec3(1.0f);
    const q3l::LightOptions o = parse({"-bouncescale", "1.81333"});
    EXPECT_NEAR(q3l::effectiveReflectance(white, o).x, 1.0f, 1e-4f);
    EXPECT_NEAR(q3l::effectiveReflectance(white, parse({})).x, 0.5515f, 1e-4f);
}

// The binary: -pointscale 2 doubles the light of stress_huge's one inverse-square light (a 150 light at the
// centre of a 256³ room: 68.7 at the floor's centre, so 137.3 doubled, still under 255).
TEST(LightOptions, PointScaleDoublesTheLight) {
    const bsp::Bsp base = q3test::compileTestMap("stress_huge", "-fast");
    const bsp::Bsp doubled = q3test::compileTestMap("stress_huge", "-fast -pointscale 2");
    const glm::vec3 centre(60000.0f);
    int checked = 0;
    for (float x = -96; x <= 96; x += 32)
        for (float y = -96; y <= 96; y += 32) {
            const glm::vec3 p = centre + glm::vec3(x, y, -128.0f);
            const auto a = q3test::lightmapAt(base, p, {0, 0, 1});
            const auto b = q3test::lightmapAt(doubled, p, {0, 0, 1});
            ASSERT_TRUE(a && b) << x << " " << y;
            EXPECT_NEAR(b->x, 2.0f * a->x, 1.5f) << x << " " << y;
            ++checked;
        }
    EXPECT_EQ(checked, 49);
}
