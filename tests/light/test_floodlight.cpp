// Floodlight (-floodlight, worldspawn _floodlight) and the other options of the same group: -samplescale,
// -minsamplesize with it, -nocollapse, -approx.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "bsp/entities.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

const glm::vec3 kUp(0.0f, 0.0f, 1.0f);

float luminance(const glm::vec3& c) {
    return (c.x + c.y + c.z) / 3.0f;
}

glm::vec3 sample(const bsp::Bsp& b, const glm::vec3& p, const glm::vec3& n = kUp) {
    const std::optional<glm::vec3> v = q3test::lightmapAt(b, p, n);
    EXPECT_TRUE(v.has_value()) << "no lightmapped surface at " << p.x << " " << p.y << " " << p.z;
    return v.value_or(glm::vec3(0.0f));
}

// Lights test map NAME with the worldspawn key `key` set to `value` in its BSP (where the light stage reads
// worldspawn keys, as q3map2 does).
bsp::Bsp compileWithWorldspawn(const std::string& name, const std::string& key, const std::string& value,
                               const std::string& args) {
    const fs::path dir = q3test::tempDir("flood_" + name);
    fs::copy(q3test::testMapsBase(), dir, fs::copy_options::recursive);
    const fs::path maps = dir / "baseq3" / "maps";
    const std::string bspPath = (maps / (name + ".bsp")).string();
    bsp::Bsp input = bsp::readBsp(bspPath);
    std::vector<bsp::Entity> entities = bsp::parseEntities(input.entities, bspPath);
    const int world = bsp::findEntity(entities, "worldspawn");
    EXPECT_GE(world, 0);
    if (world >= 0) entities[size_t(world)].set(key, value);
    input.entities = bsp::serializeEntities(entities);
    input.entities.push_back('\0');
    bsp::writeBspAtomic(input, bspPath);
    std::string output;
    const std::string command = q3test::q3lightBinary() + " -light " + args + " -fs_basepath " +
                                dir.string() + " " + (maps / (name + ".map")).string();
    EXPECT_EQ(q3test::run(command, &output), 0) << command << "\n" << output;
    return bsp::readBsp(bspPath);
}

TEST(Floodlight, OpenCourtTakesQ3map2sShareOfItsIntensity) {
    // The sun map: a court under a sky brush. q3map2's lightmap floodlight traces stop where they enter the
    // sky brush's solid, so even the court's centre gets a share of the intensity by distance: with
    // `-floodlight` (intensity 128, blue channel 1) q3map2 2.5.17n adds 76 at the centre and 32.6 at
    // (-500, -500) (pair.sh sun -floodlight, 173 → 249 and 205.6): shares 0.594 and 0.255.
    const bsp::Bsp plain = q3test::compileTestMap("sun", "-nogrid");
    const bsp::Bsp flood = compileWithWorldspawn("sun", "_floodlight", "255 255 255 1024 40", "-nogrid");
    const glm::vec3 centre(0.0f, 0.0f, 0.0f), corner(-500.0f, -500.0f, 0.0f);
    const float addedCentre = luminance(sample(flood, centre)) - luminance(sample(plain, centre));
    const float addedCorner = luminance(sample(flood, corner)) - luminance(sample(plain, corner));
    std::printf("[measured] sun court, floodlight 40: +%.2f at the centre, +%.2f in a corner (q3map2 %.2f, "
                "%.2f)\n",
                addedCentre, addedCorner, 0.594 * 40, 0.255 * 40);
    EXPECT_NEAR(addedCentre, 0.594f * 40.0f, 1.0f);
    EXPECT_NEAR(addedCorner, 0.255f * 40.0f, 1.0f);
}

TEST(Floodlight, ClosedRoomAndColour) {
    const bsp::Bsp plain = q3test::compileTestMap("pointlights", "-nogrid");
    // Red only: green and blue do not change.
    const bsp::Bsp red = compileWithWorldspawn("pointlights", "_floodlight", "255 0 0 1024 32", "-nogrid");
    const glm::vec3 p(-256.0f, -256.0f, 0.0f);
    const glm::vec3 a = sample(plain, p), b = sample(red, p);
    std::printf(
        "[measured] pointlights floor, red floodlight 32 over 1024: %.2f %.2f %.2f → %.2f %.2f %.2f\n", a.x,
        a.y, a.z, b.x, b.y, b.z);
    EXPECT_NEAR(b.y, a.y, 0.5f);
    EXPECT_NEAR(b.z, a.z, 0.5f);
    // The ceiling 512 above blocks every ray at t ≥ 512 of 1024: F is between 0.5 and 1.
    EXPECT_GT(b.x - a.x, 0.5f * 32.0f - 1.0f);
    EXPECT_LT(b.x - a.x, 0.9f * 32.0f);
    // -floodlight alone: the default (240 240 255, 1024, 128) lights it too, bluish.
    const bsp::Bsp defaults = q3test::compileTestMap("pointlights", "-nogrid -floodlight");
    const glm::vec3 c = sample(defaults, p);
    EXPECT_GT(luminance(c), luminance(a) + 40.0f);
    EXPECT_GT(c.z - a.z, c.x - a.x);
}

TEST(Floodlight, MalformedKeyIsIgnored) {
    const bsp::Bsp plain = q3test::compileTestMap("pointlights", "-nogrid");
    const bsp::Bsp bad = compileWithWorldspawn("pointlights", "_floodlight", "1 1", "-nogrid");
    EXPECT_EQ(plain.lightmaps, bad.lightmaps);
}

TEST(SampleScale, ScalesEverySurfacesLuxels) {
    const bsp::Bsp plain = q3test::compileTestMap("pointlights", "-nogrid");
    const bsp::Bsp coarse = q3test::compileTestMap("pointlights", "-nogrid -samplescale 2");
    const bsp::Bsp floored =
        q3test::compileTestMap("pointlights", "-nogrid -samplescale 0.5 -minsamplesize 16");
    ASSERT_EQ(plain.surfaces.size(), coarse.surfaces.size());
    int compared = 0;
    for (size_t i = 0; i < plain.surfaces.size(); ++i) {
        if (plain.surfaces[i].lightmapNum < 0) continue;
        // Luxels twice as large (where neither stores the surface as one texel), or as large again.
        const double a = q3test::surfaceLuxelSize(plain, plain.surfaces[i]);
        const double b = q3test::surfaceLuxelSize(coarse, coarse.surfaces[i]);
        const double c = q3test::surfaceLuxelSize(floored, floored.surfaces[i]);
        if (a == 0.0 || b == 0.0 || c == 0.0) continue;
        EXPECT_NEAR(b, 2.0 * a, 1e-3 * a) << i;
        EXPECT_NEAR(c, a, 1e-3 * a) << i;
        ++compared;
    }
    EXPECT_GT(compared, 5);
    EXPECT_LE(coarse.numLightmaps(), plain.numLightmaps());
}

TEST(NoCollapse, EveryRawLightmapKeepsItsOwnTexels) {
    // -nocollapse (q3map2's meaning): no lightmap stored as one texel or sharing another's; the light the
    // surfaces show is the same.
    std::string output;
    const bsp::Bsp plain = q3test::compileTestMap("plates", "-nogrid", &output);
    EXPECT_NE(output.find("lightmaps:"), std::string::npos) << output;
    const bsp::Bsp noCollapse = q3test::compileTestMap("plates", "-nogrid -nocollapse", &output);
    EXPECT_EQ(output.find("not implemented"), std::string::npos) << output;
    int oneTexel = 0;
    for (size_t i = 0; i < plain.surfaces.size(); ++i) {
        const bsp::Surface &a = plain.surfaces[i], &b = noCollapse.surfaces[i];
        if (a.lightmapNum < 0) continue;
        ASSERT_GE(b.lightmapNum, 0);
        oneTexel += q3test::surfaceLuxelSize(plain, a) == 0.0;
        EXPECT_GT(q3test::surfaceLuxelSize(noCollapse, b), 0.0) << i;
        const auto texels = [](const bsp::Bsp& m, int page) {
            return [&m, page](int x, int y) {
                return m.lightmaps.data() + size_t(page) * bsp::kLightmapBytes +
                       (size_t(y) * bsp::kLightmapSize + size_t(x)) * 3;
            };
        };
        const auto pa = q3test::surfaceLightmapSamples(plain, a, texels(plain, a.lightmapNum), 128);
        const auto pb = q3test::surfaceLightmapSamples(noCollapse, b, texels(noCollapse, b.lightmapNum), 128);
        ASSERT_EQ(pa.size(), pb.size());
        for (size_t k = 0; k < pa.size(); ++k)
            EXPECT_LT(glm::length(pa[k] - pb[k]), 0.02f) << i;
    }
    EXPECT_GT(oneTexel, 0); // plates' unlit walls
    EXPECT_GE(noCollapse.numLightmaps(), plain.numLightmaps());
}

TEST(Approx, UniformSurfacesBecomeVertexLit) {
    // The furnace without backsplash: 37.5 inside the faces and less at their edges (q3map2's pushed
    // origin near the walls; 27 at the corners, sampled on both walls' planes, as q3map2 reads them), so
    // every face is within 12 of its vertex light.
    const bsp::Bsp uniform = q3test::compileTestMap("furnace", "-nogrid -backsplash 0 0 -approx 12");
    int lit = 0;
    for (const bsp::Surface& s : uniform.surfaces) {
        if (s.surfaceType != bsp::SurfacePlanar) continue;
        EXPECT_EQ(s.lightmapNum, bsp::kLightmapByVertex);
        for (int k = 0; k < s.numVerts; ++k) {
            const bsp::DrawVert& v = uniform.drawVerts[size_t(s.firstVert + k)];
            EXPECT_GE(v.color[0], 26);
            EXPECT_LE(v.color[0], 38);
            ++lit;
        }
    }
    EXPECT_GT(lit, 0);
    EXPECT_EQ(uniform.numLightmaps(), 0);
    // Point-lit floors vary far more than 2 between vertices: they keep their lightmaps.
    const bsp::Bsp varied = q3test::compileTestMap("pointlights", "-nogrid -approx 2");
    const bsp::Bsp plain = q3test::compileTestMap("pointlights", "-nogrid");
    EXPECT_NEAR(luminance(sample(varied, glm::vec3(-256.0f, -256.0f, 0.0f))),
                luminance(sample(plain, glm::vec3(-256.0f, -256.0f, 0.0f))), 0.01f);
    EXPECT_GT(varied.numLightmaps(), 0);
}

} // namespace
