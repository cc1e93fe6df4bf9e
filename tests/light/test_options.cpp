// The command line's light scales follow q3map2: -pointscale, -areascale, -skyscale, -bouncescale and
// -scale multiply the defaults (7500 photons per unit of "light", 0.25, 1, 0.25), so a build menu written
// for q3map2 lights the same. -bouncescale 1.81333 is the shared README's "r = ρ".
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bsp/vec_math.h"
#include "q3light/bounce.h"
#include "q3light/colour.h"
#include "q3light/options.h"
#include "q3light/scene.h"
#include "reliability/scene_builder.h"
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
    EXPECT_EQ(q3l::photonsPerLightUnit(defaults), 7500.0f);
    EXPECT_EQ(q3l::areaLightScale(defaults), 0.25f);
    EXPECT_EQ(q3l::effectiveBounceScale(defaults), 0.25f);
    const q3l::LightOptions o =
        parse({"-pointscale", "2", "-areascale", "0.5", "-skyscale", "3", "-bouncescale", "2"});
    EXPECT_EQ(q3l::photonsPerLightUnit(o), 15000.0f);
    EXPECT_EQ(q3l::areaLightScale(o), 0.125f);
    EXPECT_EQ(o.skyScale, 3.0f);
    EXPECT_EQ(q3l::effectiveBounceScale(o), 0.5f);
    // q3map2's short spellings.
    const q3l::LightOptions shortNames = parse({"-point", "2", "-area", "0.5", "-sky", "3"});
    EXPECT_EQ(q3l::photonsPerLightUnit(shortNames), 15000.0f);
    EXPECT_EQ(q3l::areaLightScale(shortNames), 0.125f);
    EXPECT_EQ(shortNames.skyScale, 3.0f);
    // -scale scales every light, not the reflectance: bounced light scales with the light it comes from.
    const q3l::LightOptions all = parse({"-scale", "2", "-bouncescale", "1.5"});
    EXPECT_EQ(all.scale, 2.0f);
    EXPECT_EQ(q3l::effectiveBounceScale(all), 0.375f);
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

namespace {

std::string readText(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

} // namespace

// Radiant's build menus pass q3map2's options as written: every option of `q3map2 -help light` (and its
// common options) must parse, and name a setting of the table.
TEST(LightOptions, EveryQ3map2OptionIsAccepted) {
    std::istringstream lines(
        readText(std::string(Q3LIGHT_SOURCE_DIR) + "/tests/light/data/q3map2_options.txt"));
    int accepted = 0;
    for (std::string line; std::getline(lines, line);) {
        if (line.empty() || line[0] == '#') continue;
        std::vector<std::string> words;
        std::istringstream in(line);
        for (std::string w; in >> w;)
            words.push_back(w);
        q3l::LightOptions o;
        EXPECT_NO_THROW(o = parse(words)) << line;
        const std::string name = words[0].substr(1);
        EXPECT_TRUE(o.find(name) != nullptr || name == "novertex") << line;
        ++accepted;
    }
    EXPECT_GT(accepted, 100);
    // An option that is not q3map2's is still refused.
    EXPECT_THROW(parse({"-nosuchoption"}), std::runtime_error);
}

// docs/light-options.md holds the table as `q3light options --markdown` prints it.
TEST(LightOptions, DocsListEveryOptionOfTheTable) {
    const std::string docs = readText(std::string(Q3LIGHT_SOURCE_DIR) + "/docs/light-options.md");
    const std::string begin = "<!-- the option table: generated by `q3light options --markdown` -->\n";
    const size_t start = docs.find(begin);
    const size_t end = docs.find("<!-- end of the option table -->");
    ASSERT_NE(start, std::string::npos);
    ASSERT_NE(end, std::string::npos);
    std::string generated = q3l::lightOptionsMarkdown();
    generated.erase(0, generated.find_first_not_of('\n'));
    EXPECT_EQ(docs.substr(start + begin.size(), end - start - begin.size()), generated)
        << "regenerate the table with build/q3light/q3light options --markdown";
}

// Where a value came from: default, derived (-fast), worldspawn, command line; the command line wins.
TEST(LightOptions, SourcesOfValues) {
    using q3l::settings::Source;
    q3l::LightOptions fast = parse({"-fast"});
    EXPECT_EQ(fast.bounceRays.value(), 32);
    EXPECT_EQ(fast.bounceRays.source(), Source::Derived);
    EXPECT_EQ(parse({}).bounceRays.value(), 64);
    const q3l::LightOptions explicitRays = parse({"-fast", "-bouncerays", "100"});
    EXPECT_EQ(explicitRays.bounceRays.value(), 100);
    EXPECT_EQ(explicitRays.bounceRays.source(), Source::CommandLine);

    bsp::Entity world;
    world.set("classname", "worldspawn");
    world.set("gridsize", "32 32 64");
    world.set("_keepLights", "1");
    world.set("_minlight", "not a number");
    q3l::LightOptions o = parse({"-keeplights"});
    const std::vector<std::string> warnings = q3l::applyWorldspawnKeys(o, world, "x.bsp");
    EXPECT_EQ(o.gridSize.value(), glm::vec3(32, 32, 64));
    EXPECT_EQ(o.gridSize.source(), Source::Worldspawn);
    EXPECT_EQ(o.keepLights.source(), Source::CommandLine); // given on the command line: worldspawn ignored
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("x.bsp: worldspawn _minlight"), std::string::npos) << warnings[0];
    EXPECT_EQ(o.minLight.value(), 0.0f);
    // A copy keeps every value and source.
    const q3l::LightOptions copy = o;
    EXPECT_EQ(copy.gridSize.value(), glm::vec3(32, 32, 64));
    EXPECT_EQ(copy.gridSize.source(), Source::Worldspawn);
    EXPECT_EQ(copy.bspPath, o.bspPath);
}

// The recorded command line leaves out the thread count, which changes no byte of the output.
TEST(LightOptions, RecordedCommandLineHasNoThreadCount) {
    EXPECT_EQ(parse({"-fast", "-threads", "3", "-bounce", "2"}).commandLine,
              "-light -fast -bounce 2 maps/x.map");
}

// q3map2's -novertex takes an optional number.
TEST(LightOptions, NoVertexTakesAnOptionalValue) {
    const q3l::LightOptions bare = parse({"-novertex"});
    EXPECT_TRUE(bare.noVertex);
    EXPECT_EQ(bare.input, "maps/x.map");
    const q3l::LightOptions valued = parse({"-novertex", "0.5"});
    EXPECT_TRUE(valued.noVertex);
    EXPECT_EQ(valued.noVertexLight.value(), 0.5f);
    EXPECT_EQ(valued.input, "maps/x.map");
}

namespace {

// Two closed rooms: a point light 128 over the floor of one, a spotlight (a light with a target straight
// below) over the other; the floor under each, -fast, with the extra options.
std::pair<float, float> floorsUnderPointAndSpot(const std::string& options) {
    q3rel::SceneBuilder s;
    s.room({-640, -128, 0}, {-384, 128, 256});
    s.room({384, -128, 0}, {640, 128, 256});
    s.light({-512, 0, 128}, 100);
    bsp::Entity spot;
    spot.set("classname", "light");
    spot.set("origin", "512 0 128");
    spot.set("light", "100");
    spot.set("target", "below");
    s.entity(spot);
    bsp::Entity target;
    target.set("classname", "info_null");
    target.set("origin", "512 0 0");
    target.set("targetname", "below");
    s.entity(target);
    const std::filesystem::path map = s.write(
        q3test::tempDir("point_and_spot_" + std::to_string(std::hash<std::string>{}(options))), "pointspot");
    const bsp::Bsp lit = q3rel::compile(map, "-fast -nogrid " + options);
    const auto point = q3test::lightmapAt(lit, {-512, 0, 0}, {0, 0, 1});
    const auto under = q3test::lightmapAt(lit, {512, 0, 0}, {0, 0, 1});
    EXPECT_TRUE(point && under) << options;
    return {point ? point->x : -1.0f, under ? under->x : -1.0f};
}

} // namespace

// q3map2's -sphericalscale multiplies the point lights without a target, -spotscale the spotlights (and
// -pointscale both); -sunonly keeps the sun and sky light alone.
TEST(LightOptions, SpotScaleAndSphericalScaleEachTakeTheirLightsAndSunOnlyTheSun) {
    const auto [point, spot] = floorsUnderPointAndSpot("");
    std::printf("[measured] floor under the point light %.1f, under the spotlight %.1f\n", point, spot);
    ASSERT_GT(point, 20.0f);
    ASSERT_GT(spot, 20.0f);
    ASSERT_LT(std::max(point, spot), 120.0f); // doubled, still under white
    const auto [pointS, spotS] = floorsUnderPointAndSpot("-spotscale 2");
    EXPECT_NEAR(pointS, point, 1.0f);
    EXPECT_NEAR(spotS, 2.0f * spot, 1.5f);
    const auto [pointP, spotP] = floorsUnderPointAndSpot("-sphericalscale 2");
    EXPECT_NEAR(pointP, 2.0f * point, 1.5f);
    EXPECT_NEAR(spotP, spot, 1.0f);
    const auto [pointSun, spotSun] = floorsUnderPointAndSpot("-sunonly");
    EXPECT_EQ(pointSun, 0.0f);
    EXPECT_EQ(spotSun, 0.0f);
}

// -notrace: no shadows, as q3map2's (its traces test no occlusion): a point light behind a wall lights the
// floor beyond it as if the wall were not there, E = photons · cosθ / d² (lights.h).
TEST(LightOptions, NoTraceCastsNoShadows) {
    q3rel::SceneBuilder s;
    s.room({-256, -128, 0}, {256, 128, 256});
    s.solidBox({-8, -128, 0}, {8, 128, 256}); // a wall across the room
    s.light({-72, 0, 128}, 100);
    const std::filesystem::path map = s.write(q3test::tempDir("notrace"), "notrace");
    const glm::vec3 beyond(72, 0, 0), up(0, 0, 1);
    const auto shadowed = q3test::lightmapAt(q3rel::compile(map, "-fast -nogrid"), beyond, up);
    const auto open = q3test::lightmapAt(q3rel::compile(map, "-fast -nogrid -notrace"), beyond, up);
    ASSERT_TRUE(shadowed && open);
    const double d = std::hypot(144.0, 128.0), expected = 100 * 7500.0 * (128.0 / d) / (d * d);
    std::printf("[measured] floor beyond the wall: %.1f, with -notrace %.1f (expected %.1f)\n", shadowed->x,
                open->x, expected);
    EXPECT_EQ(shadowed->x, 0.0f);
    EXPECT_NEAR(open->x, expected, 1.0);
}

// -extradist E: point lights fall off over √(d² + E²), as q3map2's (soft hot spots): stress_huge's light
// 128 over the floor's centre gives photons / (128² + 128²) there, half of what it gives without.
TEST(LightOptions, ExtraDistSoftensThePointLightFalloff) {
    const glm::vec3 floorCentre = glm::vec3(60000.0f) + glm::vec3(0, 0, -128.0f);
    const auto base =
        q3test::lightmapAt(q3test::compileTestMap("stress_huge", "-fast"), floorCentre, {0, 0, 1});
    const auto soft = q3test::lightmapAt(q3test::compileTestMap("stress_huge", "-fast -extradist 128"),
                                         floorCentre, {0, 0, 1});
    ASSERT_TRUE(base && soft);
    std::printf("[measured] stress_huge floor centre %.1f, with -extradist 128 %.1f\n", base->x, soft->x);
    EXPECT_GT(base->x, 60.0f);
    EXPECT_NEAR(soft->x, base->x / 2.0f, 1.0f);
}

// -border: q3map2's debugging border, each lightmap's outermost mapped luxels pure red; the rest as lit.
TEST(LightOptions, BorderPaintsEachLightmapsOutermostLuxelsRed) {
    const bsp::Bsp plain = q3test::compileTestMap("furnace", "-fast -nogrid -backsplash 0 0");
    const bsp::Bsp bordered = q3test::compileTestMap("furnace", "-fast -nogrid -backsplash 0 0 -border");
    auto redTexels = [](const bsp::Bsp& m) {
        int n = 0;
        for (size_t t = 0; t + 2 < m.lightmaps.size(); t += 3)
            n += m.lightmaps[t] == 255 && m.lightmaps[t + 1] == 0 && m.lightmaps[t + 2] == 0;
        return n;
    };
    EXPECT_EQ(redTexels(plain), 0);
    EXPECT_GT(redTexels(bordered), 100);
    // Inside a face, away from its lightmap's edge, nothing changes.
    const auto a = q3test::lightmapAt(plain, {0, 0, 0}, {0, 0, 1});
    const auto b = q3test::lightmapAt(bordered, {0, 0, 0}, {0, 0, 1});
    ASSERT_TRUE(a && b);
    EXPECT_EQ(*a, *b);
    // Every surface's lightmap rectangle has red texels on its edge.
    for (const bsp::Surface& s : bordered.surfaces) {
        if (s.lightmapNum < 0 || s.lightmapWidth < 3 || s.lightmapHeight < 3) continue;
        int red = 0;
        for (int x = s.lightmapX; x < s.lightmapX + s.lightmapWidth; ++x)
            for (const int y : {s.lightmapY, s.lightmapY + s.lightmapHeight - 1}) {
                const uint8_t* t = bordered.lightmaps.data() + size_t(s.lightmapNum) * bsp::kLightmapBytes +
                                   (size_t(y) * bsp::kLightmapSize + size_t(x)) * 3;
                red += t[0] == 255 && t[1] == 0 && t[2] == 0;
            }
        EXPECT_GT(red, 0);
    }
}

namespace {

// A 512 × 256 × 256 room with one light 127 units over the floor's sample plane (the floor at z 0, its
// samples 1 unit up), spawnflags as given; returns the lit BSP.
bsp::Bsp roomWithOneLight(const std::string& tag, float intensity, int spawnflags, const std::string& args) {
    q3rel::SceneBuilder s;
    s.room({-256, -128, 0}, {256, 128, 256});
    bsp::Entity e;
    e.set("classname", "light");
    e.set("origin", "0 0 128");
    e.set("light", std::to_string(int(intensity)));
    if (spawnflags != 0) e.set("spawnflags", std::to_string(spawnflags));
    s.entity(e);
    return q3rel::compile(s.write(q3test::tempDir(tag), tag), "-fast -nogrid " + args);
}

// The floor's light at (x, 0, 0), red channel.
float floorAt(const bsp::Bsp& m, float x) {
    const auto v = q3test::lightmapAt(m, {x, 0, 0}, {0, 0, 1});
    EXPECT_TRUE(v) << x;
    return v ? v->x : -1.0f;
}

} // namespace

// q3map2's Quake 3 light model: a linear light (spawnflags 1) has no angle term, E = photons / 8000 − d
// (lights.h); -wolf makes every light linear without one unless spawnflags 1 (1/d², angle) or 2 (angle), and
// -q3 wins over it. Floor points 96 units off the light's foot, d = √(96² + 127²).
TEST(LightOptions, LinearLightsHaveNoAngleTermAndWolfMakesThemTheDefault) {
    const double d = std::hypot(96.0, 127.0), c = 127.0 / d, photons = 300.0 * 7500.0;
    const double inverseSquare = photons * c / (d * d), linear = photons / 8000.0 - d,
                 linearAngled = photons / 8000.0 * c - d;
    const float q3 = floorAt(roomWithOneLight("q3default", 300, 0, ""), 96);
    const float q3Linear = floorAt(roomWithOneLight("q3linear", 300, 1, ""), 96);
    const float wolf = floorAt(roomWithOneLight("wolfdefault", 300, 0, "-wolf"), 96);
    const float wolfAngled = floorAt(roomWithOneLight("wolfangled", 300, 2, "-wolf"), 96);
    const float wolfSquare = floorAt(roomWithOneLight("wolfsquare", 300, 1, "-wolf"), 96);
    const float wolfQ3 = floorAt(roomWithOneLight("wolfq3", 300, 0, "-wolf -q3"), 96);
    std::printf("[measured] 96 off the light: q3 %.1f (%.1f), q3 linear %.1f (%.1f), wolf %.1f, wolf "
                "spawnflags 2 %.1f (%.1f), wolf spawnflags 1 %.1f, -wolf -q3 %.1f\n",
                q3, inverseSquare, q3Linear, linear, wolf, wolfAngled, linearAngled, wolfSquare, wolfQ3);
    EXPECT_NEAR(q3, inverseSquare, 1.5);
    EXPECT_NEAR(q3Linear, linear, 1.5);
    EXPECT_NEAR(wolf, linear, 1.5);
    EXPECT_NEAR(wolfAngled, linearAngled, 1.5);
    EXPECT_NEAR(wolfSquare, inverseSquare, 1.5);
    EXPECT_NEAR(wolfQ3, inverseSquare, 1.5);
}

// -lightanglehl 1: q3map2's half-Lambert angle term ((cosθ + 1) / 2)² instead of cosθ.
TEST(LightOptions, LightAngleHalfLambertWidensTheAngleTerm) {
    const bsp::Bsp lambert = roomWithOneLight("lambert", 1000, 0, "");
    const bsp::Bsp half = roomWithOneLight("halflambert", 1000, 0, "-lightanglehl 1");
    for (const double x : {160.0, 192.0}) {
        const double d = std::hypot(x, 127.0), c = 127.0 / d, falloff = 1000.0 * 7500.0 / (d * d);
        const float a = floorAt(lambert, float(x)), b = floorAt(half, float(x));
        std::printf("[measured] %g off the light: %.1f (%.1f), half-Lambert %.1f (%.1f)\n", x, a, falloff * c,
                    b, falloff * (c + 1) * (c + 1) / 4);
        EXPECT_NEAR(a, falloff * c, 1.5);
        EXPECT_NEAR(b, falloff * (c + 1) * (c + 1) / 4, 1.5);
    }
}

// -dark: q3map2's dark seams. A luxel whose sample lies in solid (the floor's luxels under a pillar's side)
// is not moved out; it is occluded and takes its lit neighbours' mean with two black ones counted, so
// the floor along the pillar's foot reads darker than without; away from it nothing changes.
TEST(LightOptions, DarkSeamsDarkenTheLuxelsAlongASolidsFoot) {
    q3rel::SceneBuilder s;
    s.room({-256, -128, 0}, {256, 128, 256});
    s.solidBox({-20, -20, 0}, {20, 20, 256}); // a pillar whose faces lie off the luxel lattice
    s.light({-128, 0, 128}, 300);
    s.light({128, 0, 128}, 300);
    const std::filesystem::path map = s.write(q3test::tempDir("dark"), "dark");
    const bsp::Bsp plain = q3rel::compile(map, "-fast -nogrid");
    const bsp::Bsp dark = q3rel::compile(map, "-fast -nogrid -dark");
    double plainFoot = 0, darkFoot = 0;
    int n = 0;
    for (float y = -16; y <= 16; y += 8)
        for (const float x : {-22.0f, 22.0f}) {
            const auto a = q3test::lightmapAt(plain, {x, y, 0}, {0, 0, 1});
            const auto b = q3test::lightmapAt(dark, {x, y, 0}, {0, 0, 1});
            ASSERT_TRUE(a && b) << x << " " << y;
            plainFoot += a->x;
            darkFoot += b->x;
            ++n;
        }
    std::printf("[measured] floor along the pillar's foot: %.1f, with -dark %.1f\n", plainFoot / n,
                darkFoot / n);
    EXPECT_LT(darkFoot, 0.95 * plainFoot);
    for (const float x : {-128.0f, 128.0f}) {
        const auto a = q3test::lightmapAt(plain, {x, 64, 0}, {0, 0, 1});
        const auto b = q3test::lightmapAt(dark, {x, 64, 0}, {0, 0, 1});
        ASSERT_TRUE(a && b);
        EXPECT_EQ(*a, *b);
    }
}

// -bouncecolorratio: q3map2 mixes each texture's colour with its grey, (r + g + b) / 3, before it reflects
// light: at 0 the Cornell box's red and green walls bounce grey light. The floor beside the red wall: its
// bounced light (bounce 2 − bounce 0) is red at ratio 1, neutral at 0.
TEST(LightOptions, BounceColorRatioZeroBouncesGreyLight) {
    q3l::SurfaceMaterial red;
    red.reflectance = glm::vec3(200, 30, 30) / 255.0f;
    const glm::vec3 grey = q3l::effectiveReflectance(red, 0.25f, 0.0f);
    EXPECT_NEAR(grey.x, grey.y, 1e-6f);
    EXPECT_NEAR(grey.x, 260.0f / 3.0f / 255.0f * 0.25f * 562.5f / 255.0f, 1e-5f);
    const glm::vec3 floor(40, 276, 0), up(0, 0, 1);
    const auto direct = q3test::lightmapAt(q3test::compileTestMap("cornell_bright", ""), floor, up);
    const auto coloured =
        q3test::lightmapAt(q3test::compileTestMap("cornell_bright", "-bounce 2"), floor, up);
    const auto greyed = q3test::lightmapAt(
        q3test::compileTestMap("cornell_bright", "-bounce 2 -bouncecolorratio 0"), floor, up);
    ASSERT_TRUE(direct && coloured && greyed);
    const glm::vec3 a = *coloured - *direct, b = *greyed - *direct;
    std::printf("[measured] bounced light beside the red wall: %.1f %.1f %.1f, ratio 0: %.1f %.1f %.1f\n",
                a.x, a.y, a.z, b.x, b.y, b.z);
    EXPECT_GT(a.x, 1.3f * a.y);
    EXPECT_GT(b.x, 2.0f);
    EXPECT_NEAR(b.x, b.y, 0.1f * b.x + 1.0f);
}

// -bounceonly: the lightmaps hold the bounced light alone, as q3map2 stores them. In the furnace (direct
// 37.5 everywhere, backsplash off) one bounce gives 37.5 · r, r = 0.5515 · 0.9 (q3map2: 18 on the floor,
// pair.sh furnace -backsplash 0 0 -bounce 1 -bounceonly), and the rest of the image equals the bounce
// 1 result minus the direct one.
TEST(LightOptions, BounceOnlyKeepsTheBouncedLightAlone) {
    const std::string base = "-backsplash 0 0 -nogrid ";
    const bsp::Bsp direct = q3test::compileTestMap("furnace", base);
    const bsp::Bsp bounced = q3test::compileTestMap("furnace", base + "-bounce 1");
    const bsp::Bsp only = q3test::compileTestMap("furnace", base + "-bounce 1 -bounceonly");
    const double expected = 37.5 * 0.5515 * 0.9;
    double sum = 0;
    int n = 0;
    for (float x = -192; x <= 192; x += 96)
        for (float y = -192; y <= 192; y += 96) {
            const glm::vec3 p(x, y, 0), up(0, 0, 1);
            const auto a = q3test::lightmapAt(direct, p, up), b = q3test::lightmapAt(bounced, p, up),
                       c = q3test::lightmapAt(only, p, up);
            ASSERT_TRUE(a && b && c) << x << " " << y;
            EXPECT_NEAR(c->x, b->x - a->x, 1.5f) << x << " " << y;
            sum += c->x;
            ++n;
        }
    std::printf("[measured] furnace floor, -bounce 1 -bounceonly: %.2f (37.5 r = %.2f)\n", sum / n, expected);
    EXPECT_NEAR(sum / n, expected, 0.1 * expected);
}

namespace {

// A room with a vertex-lit plate (surfaceparm nolightmap) on a block, beside a blue light of 1000 and,
// after it in the entity list, a white light of 2000: the box's vertices get more than 255 of white.
// q3map2 takes its lights in the reverse of their entity order: the white one first.
std::filesystem::path cheapScene() {
    q3rel::SceneBuilder s;
    s.room({-256, -256, 0}, {256, 256, 256});
    s.solidBox({-32, -32, 0}, {32, 32, 64});
    s.quad({-32, -32, 64}, {64, 0, 0}, {0, 64, 0}, {0, 0, 1}, "textures/q3light_test/white",
           q3l::flags::SurfNoLightmap);
    s.light({0, 96, 128}, 1000, "0 0 1");
    s.light({0, 0, 128}, 2000);
    return s.write(q3test::tempDir("cheap"), "cheap");
}

} // namespace

// -cheap: q3map2 stops summing a vertex's lights once every channel reaches 255, so the blue light that
// it takes after the white one no longer tints the plate's vertices (their bytes keep red = green = 255);
// without it the colour is scaled into bytes by its blue and red drops.
TEST(LightOptions, CheapStopsVertexLightAtWhite) {
    const std::filesystem::path map = cheapScene();
    const bsp::Bsp full = q3rel::compile(map, "-fast -nogrid");
    const bsp::Bsp cheap = q3rel::compile(map, "-fast -nogrid -cheap");
    int tinted = 0, white = 0, top = 0;
    for (size_t i = 0; i < full.surfaces.size(); ++i) {
        const bsp::Surface& s = full.surfaces[i];
        if (s.lightmapNum >= 0) continue; // the vertex-lit plate
        for (int k = 0; k < s.numVerts; ++k) {
            const bsp::DrawVert& a = full.drawVerts[size_t(s.firstVert + k)];
            const bsp::DrawVert& b = cheap.drawVerts[size_t(s.firstVert + k)];
            ++top;
            tinted += a.color[2] == 255 && a.color[0] < 250;
            white += b.color[0] == 255 && b.color[1] == 255 && b.color[2] == 255;
        }
    }
    std::printf("[measured] plate vertices: %d, tinted without -cheap %d, white with it %d\n", top, tinted,
                white);
    ASSERT_GT(top, 0);
    EXPECT_GT(tinted, 0);
    EXPECT_EQ(white, top);
}

// -cheapgrid: the same stop in each light grid cell: the cells near the white light lose the blue one, the
// others keep it.
TEST(LightOptions, CheapGridStopsGridLightAtWhite) {
    const std::filesystem::path map = cheapScene();
    const bsp::Bsp full = q3rel::compile(map, "-fast");
    const bsp::Bsp cheap = q3rel::compile(map, "-fast -cheapgrid");
    ASSERT_EQ(full.lightGrid.size(), cheap.lightGrid.size());
    // Bytes are scaled by their largest channel: a cell that drops the blue light reads whiter, its red
    // byte never lower than before.
    int changed = 0;
    for (size_t c = 0; c < full.lightGrid.size(); ++c) {
        const bsp::GridPoint &a = full.lightGrid[c], &b = cheap.lightGrid[c];
        bool differs = false;
        for (int k = 0; k < 3; ++k)
            differs = differs || a.ambient[k] != b.ambient[k] || a.directed[k] != b.directed[k];
        EXPECT_GE(int(b.directed[0]) + 1, int(a.directed[0])) << c;
        EXPECT_LE(int(b.directed[2]) - int(b.directed[0]), int(a.directed[2]) - int(a.directed[0]) + 1) << c;
        changed += differs;
    }
    std::printf("[measured] grid cells changed by -cheapgrid: %d of %zu\n", changed, full.lightGrid.size());
    EXPECT_GT(changed, 0);
    EXPECT_LT(changed, int(full.lightGrid.size()));
}

namespace {

// Texels of two compiles of the same map (the same packing) that differ by more than `by` units.
std::vector<size_t> differingTexels(const bsp::Bsp& a, const bsp::Bsp& b, int by = 1) {
    std::vector<size_t> out;
    EXPECT_EQ(a.lightmaps.size(), b.lightmaps.size());
    for (size_t t = 0; t < std::min(a.lightmaps.size(), b.lightmaps.size()); ++t)
        if (std::abs(int(a.lightmaps[t]) - int(b.lightmaps[t])) > by) out.push_back(t / 3);
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

} // namespace

// -samplessearchboxsize S and -randomsamples change only what -samples refines: the luxels on the pillar's
// shadow edges in the pointlights map (the stamps -samples picks, within two texels of what -samples 2
// changes at all). S = 1 is the default; random subsamples are the same on every run
// and for any thread count.
TEST(LightOptions, SearchBoxAndRandomSamplesRefineOnlyTheShadowEdges) {
    const std::string base = "-fast -nogrid ";
    const bsp::Bsp plain = q3test::compileTestMap("pointlights", base);
    const bsp::Bsp adaptive = q3test::compileTestMap("pointlights", base + "-samples 2");
    const std::vector<size_t> edges = differingTexels(plain, adaptive, 0);
    ASSERT_GT(edges.size(), 20u);
    // Within two texels of those -samples 2 changes (in the page).
    std::vector<uint8_t> near(plain.lightmaps.size() / 3, 0);
    for (size_t t : edges) {
        const size_t page = t / (bsp::kLightmapSize * bsp::kLightmapSize);
        const int x = int(t % bsp::kLightmapSize), y = int(t / bsp::kLightmapSize % bsp::kLightmapSize);
        for (int b = std::max(y - 2, 0); b <= std::min(y + 2, bsp::kLightmapSize - 1); ++b)
            for (int a = std::max(x - 2, 0); a <= std::min(x + 2, bsp::kLightmapSize - 1); ++a)
                near[page * bsp::kLightmapSize * bsp::kLightmapSize + size_t(b) * bsp::kLightmapSize +
                     size_t(a)] = 1;
    }
    auto onEdges = [&](const std::vector<size_t>& texels) {
        size_t inside = 0;
        for (size_t t : texels)
            inside += near[t];
        return inside;
    };
    EXPECT_EQ(q3test::compileTestMap("pointlights", base + "-samples 2 -samplessearchboxsize 1").lightmaps,
              adaptive.lightmaps);
    const bsp::Bsp wider = q3test::compileTestMap("pointlights", base + "-samples 2 -samplessearchboxsize 2");
    const std::vector<size_t> widened = differingTexels(plain, wider);
    const bsp::Bsp random = q3test::compileTestMap("pointlights", base + "-randomsamples -threads 1");
    const std::vector<size_t> randomised = differingTexels(plain, random);
    std::printf(
        "[measured] texels refined: -samples 2 %zu, with search box 2 %zu (%zu of them in the first), "
        "-randomsamples %zu (%zu)\n",
        edges.size(), widened.size(), onEdges(widened), randomised.size(), onEdges(randomised));
    EXPECT_GT(differingTexels(adaptive, wider).size(), 0u);
    EXPECT_GE(onEdges(widened), widened.size() * 95 / 100); // seams carry a few a texel further
    EXPECT_GT(randomised.size(), 20u);
    EXPECT_GE(onEdges(randomised), randomised.size() * 95 / 100);
    EXPECT_EQ(q3test::compileTestMap("pointlights", base + "-randomsamples -threads 2").lightmaps,
              random.lightmaps);
}

// The sRGB switches as q3map2 reads them: in a fixed order (each -sRGBx, its -nosRGBx, -sRGB, -nosRGB),
// whatever their order on the line; -sRGBlight encodes the bytes (a linear 55.4 is sRGB 128) and makes the
// falloff tolerance one sRGB step in linear units.
TEST(LightOptions, SrgbSwitchesResolveAsQ3map2s) {
    const auto none = q3l::srgbModes(parse({}));
    EXPECT_FALSE(none.lightmaps || none.textures || none.colours);
    const auto light = q3l::srgbModes(parse({"-sRGBlight"}));
    EXPECT_TRUE(light.lightmaps);
    EXPECT_FALSE(light.textures || light.colours);
    const auto all = q3l::srgbModes(parse({"-nosRGBtex", "-sRGB"}));
    EXPECT_TRUE(all.lightmaps && all.textures && all.colours);
    const auto off = q3l::srgbModes(parse({"-sRGB", "-nosRGB"}));
    EXPECT_FALSE(off.lightmaps || off.textures || off.colours);
    const auto mixed = q3l::srgbModes(parse({"-sRGBcolor", "-sRGBtex", "-nosRGBtex"}));
    EXPECT_TRUE(mixed.colours);
    EXPECT_FALSE(mixed.textures || mixed.lightmaps);
    EXPECT_NEAR(q3l::falloffTolerance(parse({"-sRGBlight"})), 255.0f / 255.0f / 12.92f, 1e-5f);
    EXPECT_EQ(q3l::falloffTolerance(parse({})), 1.0f);
    q3l::ColourPipeline encode;
    encode.srgb = true;
    EXPECT_EQ(encode.toBytes(glm::vec3(55.4f))[0], 128);
    EXPECT_EQ(encode.toBytes(glm::vec3(255.0f))[0], 255);
    EXPECT_EQ(q3l::ColourPipeline{}.toBytes(glm::vec3(55.4f))[0], 55);
}

// The binary: the furnace's 37.5 inside the faces is sRGB byte 107 with -sRGBlight (q3map2: 107, pair.sh
// furnace -backsplash 0 0 -sRGBlight); -sRGBcolor decodes a light's _color, so "1 0.5 0.25" lights with
// (1, 0.214, 0.0508).
TEST(LightOptions, SrgbLightEncodesTheBytesAndSrgbColorDecodesTheColours) {
    const auto furnace = q3test::lightmapAt(
        q3test::compileTestMap("furnace", "-backsplash 0 0 -nogrid -sRGBlight"), {100, 50, 0}, {0, 0, 1});
    ASSERT_TRUE(furnace);
    EXPECT_NEAR(furnace->x, 107.0f, 1.0f);
    q3rel::SceneBuilder s;
    s.room({-256, -128, 0}, {256, 128, 256});
    s.light({0, 0, 128}, 300, "1 0.5 0.25");
    const std::filesystem::path map = s.write(q3test::tempDir("srgbcolor"), "srgbcolor");
    const auto plain = q3test::lightmapAt(q3rel::compile(map, "-fast -nogrid"), {0, 0, 0}, {0, 0, 1});
    const auto decoded =
        q3test::lightmapAt(q3rel::compile(map, "-fast -nogrid -sRGBcolor"), {0, 0, 0}, {0, 0, 1});
    ASSERT_TRUE(plain && decoded);
    std::printf("[measured] under the light: %.1f %.1f %.1f, with -sRGBcolor %.1f %.1f %.1f\n", plain->x,
                plain->y, plain->z, decoded->x, decoded->y, decoded->z);
    EXPECT_NEAR(plain->y / plain->x, 0.5f, 0.02f);
    EXPECT_NEAR(decoded->x, plain->x, 1.0f);
    EXPECT_NEAR(decoded->y / decoded->x, q3l::linearFromSrgb(0.5f), 0.02f);
    EXPECT_NEAR(decoded->z / decoded->x, q3l::linearFromSrgb(0.25f), 0.02f);
}

// -novertex [V]: vertex-lit surfaces get the constant 127.5 · V instead of their light, as q3map2 writes
// them (pair.sh oacmpdm5 -fast -novertex and -novertex 0.5: vertex colours equal to q3map2's); lightmaps
// and lightmapped surfaces' vertex colours do not change.
TEST(LightOptions, NoVertexWritesQ3map2sConstant) {
    const std::filesystem::path map = cheapScene();
    const bsp::Bsp lit = q3rel::compile(map, "-fast -nogrid");
    const bsp::Bsp half = q3rel::compile(map, "-fast -nogrid -novertex 0.5");
    const bsp::Bsp none = q3rel::compile(map, "-fast -nogrid -novertex");
    EXPECT_EQ(half.lightmaps, lit.lightmaps);
    int plate = 0;
    for (size_t i = 0; i < lit.surfaces.size(); ++i) {
        const bsp::Surface& s = lit.surfaces[i];
        for (int k = 0; k < s.numVerts; ++k) {
            const size_t v = size_t(s.firstVert + k);
            if (s.lightmapNum >= 0) {
                EXPECT_EQ(std::memcmp(half.drawVerts[v].color, lit.drawVerts[v].color, 3), 0);
                continue;
            }
            ++plate;
            EXPECT_EQ(half.drawVerts[v].color[0], 63);
            EXPECT_EQ(half.drawVerts[v].color[2], 63);
            EXPECT_EQ(none.drawVerts[v].color[1], 127);
        }
    }
    EXPECT_EQ(plate, 4);
}

// -rawlightmapsizelimit N: q3map2 grows a raw lightmap's sample size until it spans at most N luxels
// (pair.sh oacmpdm5 -fast -rawlightmapsizelimit 32: 5 pages in q3map2, 4 in q3light, lightmaps 39.2 dB):
// the furnace's 512-unit faces, 33 luxels wide at 16 units, fit in 8 with the limit 8.
TEST(LightOptions, RawLightmapSizeLimitGrowsTheLuxels) {
    auto widest = [](const bsp::Bsp& m) {
        int w = 0;
        for (const bsp::Surface& s : m.surfaces)
            if (s.lightmapNum >= 0 && s.surfaceType == bsp::SurfacePlanar)
                w = std::max({w, s.lightmapWidth, s.lightmapHeight});
        return w;
    };
    const bsp::Bsp plain = q3test::compileTestMap("furnace", "-fast -nogrid -nocollapse");
    const bsp::Bsp limited =
        q3test::compileTestMap("furnace", "-fast -nogrid -nocollapse -rawlightmapsizelimit 8");
    std::printf("[measured] widest planar lightmap: %d, with the limit 8: %d\n", widest(plain),
                widest(limited));
    EXPECT_GT(widest(plain), 30);
    EXPECT_LE(widest(limited), 8);
    EXPECT_GE(widest(limited), 6);
}

// -subdivisions N: q3map2's patch tessellation for a patch's lightmap (IterationsForCurve): with N = 1 a
// hairpin curve (arc length 1190) is measured along a fine mesh, with N = 512 along the two chords through
// its middle (1145), so its lightmap is shorter. pair.sh oacmpdm8 -fast -subdivisions 4: 41.2 dB, 15
// pages (q3map2 16), as without it.
TEST(LightOptions, SubdivisionsSetThePatchTessellation) {
    q3rel::SceneBuilder s;
    s.room({-64, -64, -64}, {1088, 640, 320});
    std::array<glm::vec3, 9> controls{}, normals{};
    const glm::vec3 arc[3] = {{0, 0, 0}, {1024, 256, 0}, {0, 512, 0}};
    for (int row = 0; row < 3; ++row)
        for (int c = 0; c < 3; ++c) {
            controls[size_t(row * 3 + c)] = arc[c] + glm::vec3(0, 0, 128.0f * float(row));
            normals[size_t(row * 3 + c)] = glm::vec3(-1, 0, 0);
        }
    const int patch = s.patch(controls, normals);
    s.light({128, 128, 128}, 500);
    const std::filesystem::path map = s.write(q3test::tempDir("subdivisions"), "subdivisions");
    auto length = [&](const std::string& options) {
        const bsp::Bsp lit = q3rel::compile(map, "-fast -nogrid " + options);
        const bsp::Surface& p = lit.surfaces[size_t(patch)];
        return std::max(p.lightmapWidth, p.lightmapHeight);
    };
    const int fine = length("-subdivisions 1"), coarse = length("-subdivisions 512"), standard = length("");
    std::printf("[measured] patch lightmap: %d luxels with -subdivisions 1, %d by default, %d with 512\n",
                fine, standard, coarse);
    EXPECT_GE(fine, coarse + 2);
    EXPECT_GE(fine, standard);
    EXPECT_GE(standard, coarse);
}

// -cpma: q3map2 lights lightmapped surfaces' vertices as it lights vertex-lit ones, without shadows, instead
// of reading their luxels (pair.sh oacmpdm5 -fast -cpma: the option moves q3map2's lightmapped vertex
// colours by +7.04, q3light's are within 1.17 of q3map2's on the mean). A floor corner behind a wall from
// the light: dark from its luxel, lit through the wall with -cpma, E = photons · cosθ / d².
TEST(LightOptions, CpmaLightsLightmappedVerticesUnshadowed) {
    q3rel::SceneBuilder s;
    s.room({-256, -128, 0}, {256, 128, 256});
    s.solidBox({-8, -128, 0}, {8, 128, 256});
    s.light({-72, 0, 128}, 1000);
    const std::filesystem::path map = s.write(q3test::tempDir("cpma"), "cpma");
    const glm::vec3 corner(256, 128, 0);
    auto cornerColour = [&](const bsp::Bsp& m) {
        for (const bsp::Surface& surface : m.surfaces)
            for (int k = 0; k < surface.numVerts; ++k) {
                const bsp::DrawVert& v = m.drawVerts[size_t(surface.firstVert + k)];
                if (surface.lightmapNum >= 0 && v.normal[2] > 0.9f &&
                    glm::distance(bsp::toVec3(v.xyz), corner) < 0.01f)
                    return float(v.color[0]);
            }
        return -1.0f;
    };
    const float plain = cornerColour(q3rel::compile(map, "-fast -nogrid"));
    const float cpma = cornerColour(q3rel::compile(map, "-fast -nogrid -cpma"));
    const glm::vec3 toLight = glm::vec3(-72, 0, 128) - corner;
    const float d = glm::length(toLight), expected = 1000.0f * 7500.0f * (toLight.z / d) / (d * d);
    std::printf("[measured] floor corner behind the wall: %.0f, with -cpma %.0f (expected %.1f)\n", plain,
                cpma, expected);
    EXPECT_EQ(plain, 0.0f);
    EXPECT_NEAR(cpma, expected, 2.0f);
}

// -trisoup: q3map2 writes brush faces as triangle soups lit by their vertex colours (pair.sh oacmpdm5 -fast
// -trisoup: vertex colours +0.24 / 31.6 dB over 20169 samples); the colours are those the faces' vertices
// read from their luxels.
TEST(LightOptions, TriSoupWritesBrushFacesAsVertexLitSoups) {
    const bsp::Bsp plain = q3test::compileTestMap("furnace", "-fast -nogrid -backsplash 0 0");
    const bsp::Bsp soup = q3test::compileTestMap("furnace", "-fast -nogrid -backsplash 0 0 -trisoup");
    ASSERT_EQ(plain.surfaces.size(), soup.surfaces.size());
    int faces = 0;
    for (size_t i = 0; i < plain.surfaces.size(); ++i) {
        if (plain.surfaces[i].surfaceType != bsp::SurfacePlanar) continue;
        ++faces;
        EXPECT_EQ(soup.surfaces[i].surfaceType, bsp::SurfaceTriangles);
        EXPECT_EQ(soup.surfaces[i].lightmapNum, -1);
        for (int k = 0; k < plain.surfaces[i].numVerts; ++k) {
            const size_t v = size_t(plain.surfaces[i].firstVert + k);
            EXPECT_EQ(std::memcmp(plain.drawVerts[v].color, soup.drawVerts[v].color, 3), 0);
            EXPECT_GT(soup.drawVerts[v].color[0], 20);
        }
    }
    EXPECT_EQ(faces, 6);
}

// q3map_forceSunlight: q3map2's vertex light takes the suns without shadows on such a shader (OpenArena's
// sky shaders have it: their vertex colours, oacmpdm8 -fast 27.0 → 48.0 dB against q3map2). Two vertex-lit
// plates under a block that shades them from the sun (200 at 60° elevation): the plain one is dark, the
// forced one gets 200 · sin 60° = 173.2.
TEST(LightOptions, ForceSunlightLightsVerticesWithoutShadows) {
    q3rel::SceneBuilder s;
    s.room({-256, -256, 0}, {256, 256, 512});
    s.quad({-256, -256, 500}, {512, 0, 0}, {0, 512, 0}, {0, 0, -1}, "textures/q3light_test/sky",
           q3l::flags::SurfSky);
    s.solidBox({-200, -200, 200}, {200, 200, 216});
    s.quad({-100, -50, 0}, {64, 0, 0}, {0, 64, 0}, {0, 0, 1}, "textures/q3light_test/white",
           q3l::flags::SurfNoLightmap);
    s.quad({36, -50, 0}, {64, 0, 0}, {0, 64, 0}, {0, 0, 1}, "textures/q3light_test/white_forcesun",
           q3l::flags::SurfNoLightmap);
    const bsp::Bsp lit = q3rel::compile(s.write(q3test::tempDir("forcesun"), "forcesun"), "-fast -nogrid");
    float plain = -1, forced = -1;
    for (const bsp::Surface& surface : lit.surfaces) {
        if (surface.lightmapNum >= 0) continue;
        const std::string shader = lit.shaders[size_t(surface.shaderNum)].nameString();
        const float c = lit.drawVerts[size_t(surface.firstVert)].color[0];
        if (shader == "textures/q3light_test/white") plain = c;
        if (shader == "textures/q3light_test/white_forcesun") forced = c;
    }
    std::printf("[measured] shaded plates' vertices: %.0f, with q3map_forceSunlight %.0f (sun 173.2)\n",
                plain, forced);
    EXPECT_EQ(plain, 0.0f);
    EXPECT_NEAR(forced, 173.2f, 1.5f);
}
