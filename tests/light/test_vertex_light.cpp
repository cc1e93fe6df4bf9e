// Vertex light against q3map2's model (IlluminateVertexes), on purpose-built rooms (SceneBuilder) with
// one point light, where each vertex's colour is the point-light formula at a known point: vertex-lit
// surfaces lit at each vertex, nudged out of shadow and out of solid space, two-sided shaders lit from
// behind, sky surfaces lit like any other surface without a lightmap; and lightmapped surfaces' vertices
// taking the luxel under them.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "q3light/vertexlight.h"
#include "reliability/scene_builder.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using q3rel::SceneBuilder;

constexpr float kIntensity = 300.0f;
constexpr int kSurfSky = 0x4, kSurfNoLightmap = 0x400;

// q3map2's point light at a receiver with unit normal n: light · 7500 · cosθ / max(d, 16)².
float pointLight(const glm::vec3& light, const glm::vec3& point, const glm::vec3& normal) {
    const glm::vec3 d = light - point;
    const float dist = glm::length(d);
    const float c = glm::dot(normal, d / dist);
    return c <= 0.0f ? 0.0f : kIntensity * 7500.0f * c / (std::max(dist, 16.0f) * std::max(dist, 16.0f));
}

// A vertex's colour (the three channels are equal: white light on grey).
float colourOf(const bsp::Bsp& b, int surface, int vertex) {
    const bsp::DrawVert& v = b.drawVerts[size_t(b.surfaces[size_t(surface)].firstVert + vertex)];
    EXPECT_EQ(v.color[0], v.color[1]);
    EXPECT_EQ(v.color[1], v.color[2]);
    return float(v.color[0]);
}

// The byte is the light truncated: within [value − 1, value].
void expectByte(float byte, float value, const char* what) {
    EXPECT_LE(byte, std::min(value, 255.0f) + 1e-3f) << what;
    EXPECT_GT(byte, std::min(value, 255.0f) - 1.0f) << what;
}

// Vertex-lit shaders the scenes name (q3light_vertex_test.shader where a script is needed; the others have
// none, an implicit shader whose grey image is missing: a warning, grey reflectance).
// The room of the scenes: inside [-256, 256]² × [0, 256], 16-unit solid walls.
SceneBuilder roomScene() {
    SceneBuilder s;
    s.room(glm::vec3(-256, -256, 0), glm::vec3(256, 256, 256));
    return s;
}

fs::path scenesRoot() {
    static const fs::path root = q3test::tempDir("vertex_light");
    return root;
}

// A vertex-lit decal 1 unit above the floor, its corners 0 (−64, −64), 1 (64, −64), 2 (64, 64), 3 (−64, 64):
// corner 0 and 3 are lit where they are; corner 1 lies under a 2-unit slab that shadows it, so q3map2's
// first nudge that gets light, 4 units up (its order: z first, +4 before −4), lights it; corner 2 lies
// inside a solid box deeper than every nudge, so it takes the mean of the other three.
TEST(VertexLight, VertexLitSurfacesAreLitAtTheirVerticesNudgedAsQ3map2Does) {
    SceneBuilder s = roomScene();
    const int decal = s.quad({-64, -64, 1}, {128, 0, 0}, {0, 128, 0}, {0, 0, 1},
                             "textures/q3light_test/vertex_decal", kSurfNoLightmap);
    s.solidBox({56, -72, 2}, {72, -56, 4});  // the slab over corner 1
    s.solidBox({48, 48, -15}, {80, 80, 17}); // the box around corner 2
    const glm::vec3 light(-32, 16, 200);
    s.light(light, kIntensity);
    const bsp::Bsp b = q3rel::compile(s.write(scenesRoot(), "nudges"), "");
    ASSERT_LT(b.surfaces[size_t(decal)].lightmapNum, 0);
    const glm::vec3 up(0, 0, 1);
    // Lit points are lifted 0.5 units off the surface, as luxels are.
    const float want0 = pointLight(light, {-64, -64, 1.5f}, up);
    const float want1 = pointLight(light, {64, -64, 5.5f}, up);
    const float want3 = pointLight(light, {-64, 64, 1.5f}, up);
    expectByte(colourOf(b, decal, 0), want0, "corner 0");
    expectByte(colourOf(b, decal, 1), want1, "corner 1, nudged up past the slab");
    expectByte(colourOf(b, decal, 3), want3, "corner 3");
    expectByte(colourOf(b, decal, 2), (want0 + want1 + want3) / 3.0f, "corner 2, in solid: the mean");
}

// The scenes' script with textures/q3light_test/vertex_twosided: vertex lit, cull none.
void writeTwoSidedShader(const fs::path& map) {
    std::ofstream script(map.parent_path().parent_path() / "scripts" / "q3light_vertex_test.shader");
    script << "textures/q3light_test/vertex_twosided\n{\n\tsurfaceparm nolightmap\n\tcull none\n"
              "\t{\n\t\tmap textures/q3light_test/gray50.tga\n\t}\n}\n";
}

// A shader with cull none is lit from both sides (q3map2's twoSided: |cos θ|): a vertex-lit quad facing
// down, under the light, gets the light on its back; the same quad one-sided gets nothing.
TEST(VertexLight, TwoSidedShadersAreLitFromBehind) {
    SceneBuilder s = roomScene();
    const int twoSided = s.quad({-96, -32, 100}, {64, 0, 0}, {0, 64, 0}, {0, 0, -1},
                                "textures/q3light_test/vertex_twosided", kSurfNoLightmap);
    const int oneSided = s.quad({32, -32, 100}, {64, 0, 0}, {0, 64, 0}, {0, 0, -1},
                                "textures/q3light_test/vertex_onesided", kSurfNoLightmap);
    const glm::vec3 light(0, 0, 200);
    s.light(light, kIntensity);
    const fs::path map = s.write(scenesRoot(), "twosided");
    writeTwoSidedShader(map);
    const bsp::Bsp b = q3rel::compile(map, "");
    ASSERT_LT(b.surfaces[size_t(twoSided)].lightmapNum, 0);
    ASSERT_LT(b.surfaces[size_t(oneSided)].lightmapNum, 0);
    const bsp::Surface& surface = b.surfaces[size_t(twoSided)];
    for (int k = 0; k < 4; ++k) {
        const bsp::DrawVert& v = b.drawVerts[size_t(surface.firstVert + k)];
        const glm::vec3 p(v.xyz[0], v.xyz[1], v.xyz[2]);
        expectByte(colourOf(b, twoSided, k), pointLight(light, p + glm::vec3(0, 0, 0.5f), {0, 0, 1}),
                   "back side");
        EXPECT_EQ(colourOf(b, oneSided, k), 0.0f);
    }
}

// An emitter behind a two-sided receiver: q3map2 lights a two-sided surface from its front, and takes an area
// light behind it toward that light's origin moved 2 units back through the emitter
// (LightContributionToSample), which the emitter's own surface then blocks. So a two-sided vertex-lit quad
// facing up, 8 units above a glowing floor panel, gets none of the panel's light (oacmpdm6's jump pads over
// their glowing bases: +73 before), while the same quad one-sided and facing down is lit by it.
TEST(VertexLight, TwoSidedShadersTakeNoAreaLightThroughTheirBack) {
    SceneBuilder s = roomScene();
    s.quad({-128, -64, 0.5f}, {256, 0, 0}, {0, 128, 0}, {0, 0, 1}, "textures/q3light_test/emit_white_1k");
    const int twoSided = s.quad({-96, -32, 8.5f}, {64, 0, 0}, {0, 64, 0}, {0, 0, 1},
                                "textures/q3light_test/vertex_twosided", kSurfNoLightmap);
    const int facingDown = s.quad({32, -32, 8.5f}, {64, 0, 0}, {0, 64, 0}, {0, 0, -1},
                                  "textures/q3light_test/vertex_onesided", kSurfNoLightmap);
    const fs::path map = s.write(scenesRoot(), "twosided_emitter");
    writeTwoSidedShader(map);
    // Without the panel's backsplash copy, which faces down from 23 units up and lights the quad's front.
    const bsp::Bsp b = q3rel::compile(map, "-backsplash 0 0");
    ASSERT_LT(b.surfaces[size_t(twoSided)].lightmapNum, 0);
    float lit = 0.0f;
    for (int k = 0; k < 4; ++k) {
        lit += colourOf(b, facingDown, k) / 4.0f;
        EXPECT_EQ(colourOf(b, twoSided, k), 0.0f) << "vertex " << k;
    }
    std::printf(
        "[measured] above the glowing panel: one-sided quad facing it %.1f, two-sided quad facing away "
        "%.1f\n",
        lit, colourOf(b, twoSided, 0));
    EXPECT_GT(lit, 50.0f) << "the panel lights what faces it";
}

// Sky surfaces have no lightmap: q3map2 lights their vertices like any vertex-lit surface's (so do nodraw
// patches), where they were left as the BSP stage wrote them (here 0; in real BSPs 255).
TEST(VertexLight, SkySurfacesGetVertexLight) {
    SceneBuilder s = roomScene();
    const int sky = s.quad({-64, -64, 250}, {128, 0, 0}, {0, 128, 0}, {0, 0, -1}, "textures/q3light_test/sky",
                           kSurfSky | kSurfNoLightmap);
    const glm::vec3 light(0, 0, 128);
    s.light(light, kIntensity);
    const bsp::Bsp b = q3rel::compile(s.write(scenesRoot(), "sky"), "");
    const bsp::Surface& surface = b.surfaces[size_t(sky)];
    for (int k = 0; k < 4; ++k) {
        const bsp::DrawVert& v = b.drawVerts[size_t(surface.firstVert + k)];
        const glm::vec3 p(v.xyz[0], v.xyz[1], v.xyz[2]);
        const float want = pointLight(light, p - glm::vec3(0, 0, 0.5f), {0, 0, -1});
        ASSERT_GT(want, 20.0f);
        expectByte(colourOf(b, sky, k), want, "sky vertex");
    }
}

// A lightmapped vertex takes the luxel whose centre is nearest (q3map2 reads the luxel under the vertex),
// not a blend of its neighbours; where that luxel is off the surface, the mean of the mapped luxels in the
// smallest square ring around it that has any.
TEST(VertexLight, LightmappedVerticesTakeTheLuxelUnderThem) {
    q3l::LuxelGrid g;
    g.width = 4;
    g.height = 3;
    g.mapped.assign(12, 1);
    std::vector<glm::vec3> light(12);
    for (int i = 0; i < 12; ++i)
        light[size_t(i)] = glm::vec3(float(i * 10));
    EXPECT_EQ(q3l::luxelUnderVertex(g, light, {1.4f, 0.6f}).x, 50.0f);  // luxel (1, 1)
    EXPECT_EQ(q3l::luxelUnderVertex(g, light, {1.5f, 0.0f}).x, 20.0f);  // a half rounds up: (2, 0)
    EXPECT_EQ(q3l::luxelUnderVertex(g, light, {-0.4f, 2.2f}).x, 80.0f); // (0, 2)
    EXPECT_EQ(q3l::luxelUnderVertex(g, light, {9.0f, 9.0f}).x, 110.0f); // clamped to (3, 2)
    // (0, 0) off the surface: the mapped ones of its 3 × 3 square, (1, 0), (0, 1), (1, 1).
    g.mapped[0] = 0;
    EXPECT_NEAR(q3l::luxelUnderVertex(g, light, {0.0f, 0.0f}).x, (10.0f + 40.0f + 50.0f) / 3.0f, 1e-4f);
}

} // namespace

namespace {

// q3map2 2.5.17n `-light -fast` on oacmpdm1 (its BSP stage's output of the OACMP source, pair.sh), recorded
// 2026-12-18: the colours of torch vertices (misc_models of models/mapobjects/cosmoflash/torch1), warm from
// the flame in each torch's bowl.
struct RecordedVertex {
    glm::vec3 position, normal; // to 0.1 unit and 0.01: a torch has several vertices at one point
    glm::ivec3 colour;
};
const RecordedVertex kTorchVertices[] = {
    {{511.2f, 1569.8f, 146.3f}, {-0.53f, -0.75f, -0.41f}, {63, 40, 24}},
    {{512.8f, -1569.8f, 146.3f}, {0.53f, 0.75f, -0.41f}, {51, 31, 18}},
    {{704.8f, -1569.8f, 146.3f}, {0.53f, 0.75f, -0.41f}, {51, 31, 18}},
    {{2497.8f, 416.8f, -173.7f}, {-0.75f, 0.53f, -0.41f}, {62, 29, 18}},
    {{1792.8f, -1569.8f, 146.3f}, {0.53f, 0.75f, -0.41f}, {51, 31, 18}},
    {{1984.8f, -1569.8f, 146.3f}, {0.53f, 0.75f, -0.41f}, {51, 31, 18}},
    {{2176.8f, -1569.8f, 146.3f}, {0.53f, 0.75f, -0.41f}, {49, 29, 15}},
    {{2175.2f, 1569.8f, 146.3f}, {-0.53f, -0.75f, -0.41f}, {64, 41, 26}},
    {{1983.2f, 1569.8f, 146.3f}, {-0.53f, -0.75f, -0.41f}, {64, 41, 26}},
    {{383.2f, 1377.8f, 146.3f}, {-0.53f, -0.75f, -0.41f}, {63, 40, 24}},
    {{895.2f, 1569.8f, 146.3f}, {-0.53f, -0.75f, -0.41f}, {64, 41, 26}},
    {{703.2f, 1569.8f, 146.3f}, {-0.53f, -0.75f, -0.41f}, {65, 42, 27}},
};

} // namespace

// q3map2 lightmaps faces and patches only: every triangle soup (a misc_model's surfaces) is vertex lit
// (IlluminateVertexes), whatever its shader says. OpenArena's 85 lit BSPs hold 6041 triangle soups, none
// with a lightmap. q3light had lightmapped them: oacmpdm1's torches read (35 17 17) from luxels the torch's
// own triangles shadow, where q3map2's vertices read (90 42 26) (pair.sh: vertex colours -13.6 / 20.2 dB).
TEST(VertexLight, TriangleSoupsAreVertexLitAsQ3map2LightsThem) {
    const fs::path dir = q3test::tempDir("vertex_light_soups");
    for (const std::string& file :
         {std::string("maps/oacmpdm1.bsp"), std::string("sources/maps/oacmpdm1.map")}) {
        const std::vector<uint8_t> bytes = q3test::readOpenArena(file);
        std::ofstream((dir / fs::path(file).filename()).string(), std::ios::binary)
            .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    }
    const std::string bspPath = (dir / "oacmpdm1.bsp").string();
    const std::string command = q3test::q3lightBinary() + " -light -fast -threads 2 -fs_basepath " +
                                q3test::openArenaBase() + " -fs_basegame baseoa " + bspPath + " > " +
                                (dir / "light.log").string() + " 2>&1";
    ASSERT_EQ(q3test::run(command), 0) << command;
    const bsp::Bsp lit = bsp::readBsp(bspPath);
    int soups = 0;
    for (const bsp::Surface& s : lit.surfaces)
        if (s.surfaceType == bsp::SurfaceTriangles) {
            ++soups;
            EXPECT_EQ(s.lightmapNum, bsp::kLightmapByVertex);
        }
    EXPECT_GT(soups, 20); // 26 torches and statues
    int found = 0;
    double sum = 0.0, worst = 0.0;
    // The torches' vertices (other surfaces share some of their positions).
    std::vector<const bsp::DrawVert*> torch;
    for (const bsp::Surface& s : lit.surfaces)
        if (std::string(lit.shaders[size_t(s.shaderNum)].name) == "models/mapobjects/cosmoflash/torch1")
            for (int k = 0; k < s.numVerts; ++k)
                torch.push_back(&lit.drawVerts[size_t(s.firstVert + k)]);
    for (const RecordedVertex& r : kTorchVertices)
        for (const bsp::DrawVert* v : torch)
            if (glm::distance(glm::vec3(v->xyz[0], v->xyz[1], v->xyz[2]), r.position) < 0.1f &&
                glm::dot(glm::normalize(glm::vec3(v->normal[0], v->normal[1], v->normal[2])),
                         glm::normalize(r.normal)) > 0.999f) {
                ++found;
                for (int c = 0; c < 3; ++c) {
                    const double d = double(v->color[c]) - double(r.colour[c]);
                    sum += d;
                    worst = std::max(worst, std::abs(d));
                }
                break;
            }
    ASSERT_EQ(found, int(std::size(kTorchVertices)));
    const double mean = sum / (3.0 * found);
    std::printf("[measured] oacmpdm1 torch vertices against q3map2's: mean %+.2f, largest %.0f\n", mean,
                worst);
    EXPECT_LE(std::abs(mean), 2.0);
    EXPECT_LE(worst, 6.0);
}

// q3map2 lights vertex-lit surfaces' bounce with its bounce lights (bounce_lights.h), not by gathering at
// the vertex. Recorded with q3map2 2.5.17n, `-fast -bounce 2` on its own BSP-stage output: on oacmpdm8 the
// sky wall at x = −1597 (surface 399) takes up to +13 of bounced light at its lowest vertices, seen from
// eight units out; on oacmpdm5 the underside of the jump pad at (0 1336 0) (surface 255, cull none, 0.1
// units over its base, facing the floor) takes +45 to +66. Gathering at the vertices gave neither any.
TEST(VertexLight, VertexLitSurfacesTakeTheBounceFromQ3map2sBounceLights) {
    const auto vertexColours = [](const bsp::Bsp& lit, int surface) {
        const bsp::Surface& s = lit.surfaces[size_t(surface)];
        std::vector<std::array<int, 3>> out;
        for (int k = 0; k < s.numVerts; ++k) {
            const uint8_t* c = lit.drawVerts[size_t(s.firstVert + k)].color;
            out.push_back({c[0], c[1], c[2]});
        }
        return out;
    };
    const std::vector<std::array<int, 3>> skyQ3map2 = {{34, 51, 62}, {28, 42, 51}, {31, 43, 51}, {27, 40, 49},
                                                       {27, 41, 49}, {27, 40, 49}, {33, 49, 59}};
    const auto sky =
        vertexColours(q3test::lightParityMap("oacmpdm8", "-fast -bounce 2", "vertex_bounce_dm8"), 399);
    ASSERT_EQ(sky.size(), skyQ3map2.size());
    int skyWorst = 0;
    for (size_t k = 0; k < sky.size(); ++k)
        for (int c = 0; c < 3; ++c)
            skyWorst = std::max(skyWorst, std::abs(sky[k][size_t(c)] - skyQ3map2[k][size_t(c)]));
    std::printf("[measured] oacmpdm8 sky wall's vertex colours: largest difference from q3map2 %d\n",
                skyWorst);
    EXPECT_LE(skyWorst, 2);

    const std::vector<std::array<int, 3>> padQ3map2 = {
        {123, 126, 126}, {201, 203, 204}, {146, 149, 149}, {176, 179, 182}, {200, 203, 206}, {190, 192, 192},
        {136, 137, 138}, {200, 202, 203}, {166, 168, 171}, {201, 204, 207}, {129, 132, 135}, {110, 112, 115},
        {191, 192, 193}, {112, 112, 113}, {167, 170, 173}, {84, 86, 89}};
    const auto pad =
        vertexColours(q3test::lightParityMap("oacmpdm5", "-fast -bounce 2", "vertex_bounce_dm5"), 255);
    ASSERT_EQ(pad.size(), padQ3map2.size());
    double padMean = 0.0;
    int padWorst = 0;
    for (size_t k = 0; k < pad.size(); ++k)
        for (int c = 0; c < 3; ++c) {
            const int d = pad[k][size_t(c)] - padQ3map2[k][size_t(c)];
            padMean += double(d) / double(3 * pad.size());
            padWorst = std::max(padWorst, std::abs(d));
        }
    std::printf("[measured] oacmpdm5 jump pad's underside: mean difference from q3map2 %+.1f, largest %d\n",
                padMean, padWorst);
    EXPECT_LE(std::abs(padMean), 6.0);
    EXPECT_LE(padWorst, 30);
}
