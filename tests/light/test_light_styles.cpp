// Light styles: the styles test map (maps/testmaps/baseq3/maps/styles.map: a room with a steady light,
// point lights of styles 1, 2 and 5, an emitter of q3map_lightStyle 3; floor with the implicit shader of
// q3light_test/plain, walls and ceiling q3light_test/marked with q3map_styleMarker, a pillar of
// q3light_test/gray50 without one) lit by q3light, against q3map2's output recorded in
// tests/light/data/q3map2_styles.txt (scripts/q3map2-styles-reference.py).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <gtest/gtest.h>

#include "bsp/shader_script.h"
#include "q3light/lightgrid.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

struct Compiled {
    fs::path game; // holds maps/ and scripts/
    bsp::Bsp bsp;
    std::string output;
    int status = 0;
};

std::string readText(const fs::path& path) {
    std::stringstream text;
    text << std::ifstream(path).rdbuf();
    return text.str();
}

// Lights test map NAME (from `source`, a game folder with baseq3/, default maps/testmaps) in a fresh copy.
Compiled lightTestMap(const std::string& name, const std::string& args, const std::string& tag,
                      const fs::path& source = q3test::testMapsBase()) {
    Compiled c;
    const fs::path dir = q3test::tempDir("styles_" + tag);
    fs::copy(source, dir, fs::copy_options::recursive);
    c.game = dir / "baseq3";
    const fs::path map = c.game / "maps" / (name + ".map");
    const std::string command =
        q3test::q3lightBinary() + " -light " + args + " -fs_basepath " + dir.string() + " " + map.string();
    c.status = q3test::run(command, &c.output);
    if (c.status == 0) c.bsp = bsp::readBsp((c.game / "maps" / (name + ".bsp")).string());
    return c;
}

fs::path scriptOf(const Compiled& c) {
    return c.game / "scripts" / "q3map2_styles.shader";
}

// A generated shader's style stages: those blended GL_SRC_ALPHA GL_ONE.
struct StyleStage {
    std::string map;
    std::string rgbGen, alphaGen; // arguments joined
    glm::vec2 shift{0.0f};        // tcMod transform's translation
    bool tcGenLightmap = false;
};
std::string joined(const std::vector<std::string>& args) {
    std::string out;
    for (const std::string& a : args)
        out += (out.empty() ? "" : " ") + a;
    return out;
}
std::vector<StyleStage> styleStages(const bsp::ShaderDef& shader) {
    std::vector<StyleStage> out;
    for (const bsp::ShaderStage& stage : shader.stages) {
        StyleStage s;
        bool additive = false;
        for (const bsp::ShaderDirective& d : stage.directives) {
            if (d.keyword == "map" && !d.args.empty()) s.map = d.args[0];
            if (d.keyword == "blendfunc" && joined(d.args) == "GL_SRC_ALPHA GL_ONE") additive = true;
            if (d.keyword == "rgbgen") s.rgbGen = joined(d.args);
            if (d.keyword == "alphagen") s.alphaGen = joined(d.args);
            if (d.keyword == "tcgen" && joined(d.args) == "lightmap") s.tcGenLightmap = true;
            if (d.keyword == "tcmod" && d.args.size() == 7 && d.args[0] == "transform")
                s.shift = glm::vec2(std::stof(d.args[5]), std::stof(d.args[6]));
        }
        if (additive) out.push_back(s);
    }
    return out;
}

// Mean light of a surface's lightmap seen through its coordinates shifted by `shift` (page units).
glm::vec3 meanLight(const bsp::Bsp& b, const bsp::Surface& s, glm::vec2 shift) {
    bsp::Bsp shifted = b;
    for (int k = 0; k < s.numVerts; ++k) {
        bsp::DrawVert& v = shifted.drawVerts[size_t(s.firstVert + k)];
        v.lightmap[0] += shift.x;
        v.lightmap[1] += shift.y;
    }
    const uint8_t* page = b.lightmaps.data() + size_t(s.lightmapNum) * bsp::kLightmapBytes;
    const auto samples = q3test::surfaceLightmapSamples(
        shifted, s, [&](int x, int y) { return page + (size_t(y) * bsp::kLightmapSize + size_t(x)) * 3; },
        bsp::kLightmapSize);
    glm::vec3 sum(0.0f);
    for (const glm::vec3& v : samples)
        sum += v;
    return samples.empty() ? sum : sum / float(samples.size());
}

bool generated(const bsp::Bsp& b, const bsp::Surface& s) {
    return b.shaders[size_t(s.shaderNum)].nameString().rfind("styles/", 0) == 0;
}

int surfaceWithShader(const bsp::Bsp& b, const std::string& name) {
    for (size_t i = 0; i < b.surfaces.size(); ++i)
        if (b.shaders[size_t(b.surfaces[i].shaderNum)].nameString() == name) return int(i);
    return -1;
}

TEST(LightStyles, StyledLightsGetLayersAndGeneratedShadersAsQ3map2s) {
    const Compiled c = lightTestMap("styles", "-fast", "default");
    ASSERT_EQ(c.status, 0) << c.output;
    ASSERT_TRUE(fs::exists(scriptOf(c)));
    bsp::ShaderLibrary library;
    library.addScript(readText(scriptOf(c)), "scripts/q3map2_styles.shader");
    EXPECT_TRUE(library.errors().empty());

    // Floor, walls and ceiling take generated shaders; the pillar and the emitter (scripted shaders without
    // a marker) keep their own: their layers are stored but not drawn, as q3map2 leaves them.
    int styledSurfaces = 0;
    for (const bsp::Surface& s : c.bsp.surfaces) {
        if (!generated(c.bsp, s)) continue;
        ++styledSurfaces;
        const bsp::ShaderDef* def = library.find(c.bsp.shaders[size_t(s.shaderNum)].nameString());
        ASSERT_NE(def, nullptr);
        ASSERT_NE(def->find("q3map_baseshader"), nullptr);
        const std::string base = def->find("q3map_baseshader")->args.at(0);
        EXPECT_TRUE(base == "textures/q3light_test/plain" || base == "textures/q3light_test/marked") << base;
        // Three layers on every room surface: styles 1, 2 and 3 (style 5 reaches the floor as a fourth
        // and is dropped there, as q3map2 drops it), in that order, each with its worldspawn waveform.
        const std::vector<StyleStage> stages = styleStages(*def);
        ASSERT_EQ(stages.size(), 3u) << base;
        EXPECT_EQ(stages[0].rgbGen, "wave sin 0.5 0.5 0 1");
        EXPECT_EQ(stages[1].rgbGen, "wave noise 0.5 1 0 5.37");
        EXPECT_EQ(stages[1].alphaGen, "wave square 0 1 0 2");
        EXPECT_EQ(stages[2].rgbGen, "wave noise 0.5 1 0 5.37");
        for (const StyleStage& st : stages) {
            EXPECT_EQ(st.map, "$lightmap"); // on the surface's own page, half a page away
            EXPECT_TRUE(st.tcGenLightmap);
            EXPECT_GT(glm::length(st.shift), 0.25f);
        }
        // The texture stage still comes after the style stages (they add light before it multiplies).
        EXPECT_EQ(def->stages.size(), 5u);
    }
    EXPECT_EQ(styledSurfaces, 6); // floor, four walls, ceiling
    EXPECT_GE(surfaceWithShader(c.bsp, "textures/q3light_test/gray50"), 0);
}

// The steady lightmap and the layers of every surface drawn by a generated shader against q3map2's recorded
// means (`reference`, in tests/light/data): each within `tolerance` of 255. Returns the largest difference.
double expectLayersMatchQ3map2(const std::string& args, const std::string& reference, double tolerance,
                               const std::string& tag) {
    const Compiled c = lightTestMap("styles", args, tag);
    EXPECT_EQ(c.status, 0) << c.output;
    if (c.status != 0) return 1e9;
    bsp::ShaderLibrary library;
    library.addScript(readText(scriptOf(c)), "scripts/q3map2_styles.shader");
    std::ifstream in(q3test::sourceDir() / "tests" / "light" / "data" / reference);
    EXPECT_TRUE(in) << reference;
    std::string line;
    int compared = 0;
    double worst = 0.0;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream row(line);
        int surface = 0, layer = 0, style = 0;
        glm::vec3 reference;
        row >> surface >> layer >> style >> reference.r >> reference.g >> reference.b;
        if (size_t(surface) >= c.bsp.surfaces.size()) return 1e9;
        const bsp::Surface& s = c.bsp.surfaces[size_t(surface)];
        EXPECT_TRUE(generated(c.bsp, s)) << "surface " << surface;
        if (!generated(c.bsp, s) || s.lightmapNum < 0) return 1e9;
        glm::vec2 shift(0.0f);
        if (layer > 0) {
            const auto stages = styleStages(*library.find(c.bsp.shaders[size_t(s.shaderNum)].nameString()));
            if (size_t(layer) > stages.size()) return 1e9;
            // The layer of the recorded style: its waveform (worldspawn's for style 1, else the default).
            EXPECT_EQ(stages[size_t(layer - 1)].rgbGen,
                      style == 1 ? "wave sin 0.5 0.5 0 1" : "wave noise 0.5 1 0 5.37");
            shift = stages[size_t(layer - 1)].shift;
        }
        const glm::vec3 mine = meanLight(c.bsp, s, shift);
        for (int ch = 0; ch < 3; ++ch) {
            worst = std::max(worst, double(std::abs(mine[ch] - reference[ch])));
            EXPECT_NEAR(mine[ch], reference[ch], tolerance) << "surface " << surface << " layer " << layer;
        }
        ++compared;
    }
    EXPECT_EQ(compared, 24);
    std::printf("styles %s: %d surface layers compared with q3map2's, worst mean difference %.2f\n",
                args.c_str(), compared, worst);
    return worst;
}

// Direct light: within 1.5 of 255 per surface and layer (measured: 1.08 at worst, style 1 on the wall next
// to it, 40.0 against 38.9).
TEST(LightStyles, LayersMatchQ3map2sRecordedLight) {
    EXPECT_LT(expectLayersMatchQ3map2("-fast", "q3map2_styles.txt", 1.5, "parity"), 1.5);
}

// Each style's light bounces into its own layers, as in q3map2: within 2.5 (measured: 2.03 at worst, style
// 1 on the floor, 21.6 against 19.5; without the layers' bounce style 1 read 10.9 low on the mean).
TEST(LightStyles, StyledLightBouncesIntoItsLayersAsQ3map2s) {
    EXPECT_LT(expectLayersMatchQ3map2("-fast -bounce 2", "q3map2_styles_bounce2.txt", 2.5, "bounce"), 2.5);
}

// The light grid keeps the steady light, but styled lights turn its direction, and a cell's styles past
// the first three count as steady (q3map2's four style slots per grid point), as in q3map2's grid
// (tests/light/data/q3map2_styles_grid.txt). Measured: direction 0.06° on the mean over the cells lit in
// both (42° when styled light did not turn it), directed and ambient mean |Δ| 0.14 and 0.04 (6.2 low on
// the directed part without the fourth style).
TEST(LightStyles, GridTakesStyledDirectionsAsQ3map2s) {
    const Compiled c = lightTestMap("styles", "-fast", "grid");
    ASSERT_EQ(c.status, 0) << c.output;
    std::ifstream in(q3test::sourceDir() / "tests" / "light" / "data" / "q3map2_styles_grid.txt");
    ASSERT_TRUE(in);
    std::vector<uint8_t> reference;
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        for (size_t k = 0; k + 1 < line.size(); k += 2)
            reference.push_back(uint8_t(std::stoi(line.substr(k, 2), nullptr, 16)));
    }
    ASSERT_EQ(reference.size(), c.bsp.lightGrid.size() * sizeof(bsp::GridPoint));
    double angle = 0.0, directed = 0.0, ambient = 0.0;
    int lit = 0;
    for (size_t i = 0; i < c.bsp.lightGrid.size(); ++i) {
        bsp::GridPoint q3map2;
        std::memcpy(&q3map2, reference.data() + i * sizeof(bsp::GridPoint), sizeof q3map2);
        const bsp::GridPoint& mine = c.bsp.lightGrid[i];
        for (int ch = 0; ch < 3; ++ch) {
            directed += std::abs(int(mine.directed[ch]) - int(q3map2.directed[ch]));
            ambient += std::abs(int(mine.ambient[ch]) - int(q3map2.ambient[ch]));
        }
        if (mine.directed[0] + mine.directed[1] + mine.directed[2] == 0 ||
            q3map2.directed[0] + q3map2.directed[1] + q3map2.directed[2] == 0)
            continue;
        const float cosine =
            glm::dot(q3l::decodeGridDirection(mine.latLong), q3l::decodeGridDirection(q3map2.latLong));
        angle += std::acos(std::clamp(double(cosine), -1.0, 1.0)) * 180.0 / 3.14159265358979;
        ++lit;
    }
    const double cells = double(c.bsp.lightGrid.size()) * 3.0;
    ASSERT_GT(lit, 100);
    EXPECT_LT(angle / lit, 1.0);
    EXPECT_LT(directed / cells, 0.5);
    EXPECT_LT(ambient / cells, 0.5);
    std::printf("styles grid: direction %.2f deg over %d cells, |directed| %.2f, |ambient| %.2f\n",
                angle / lit, lit, directed / cells, ambient / cells);
}

TEST(LightStyles, StyledLightStaysOutOfTheSteadyLightmapAndNoStyleLightsItSteady) {
    const Compiled styled = lightTestMap("styles", "-fast", "styled");
    const Compiled steady = lightTestMap("styles", "-fast -nostyle", "nostyle");
    ASSERT_EQ(styled.status, 0) << styled.output;
    ASSERT_EQ(steady.status, 0) << steady.output;
    EXPECT_FALSE(fs::exists(scriptOf(steady)));
    EXPECT_FALSE(fs::exists(steady.game / "maps" / "styles"));
    for (const bsp::Surface& s : steady.bsp.surfaces)
        EXPECT_FALSE(generated(steady.bsp, s));
    // Under the style 1 light (160 96 128) on the floor: the steady lightmap has only the steady light and
    // the other styles' nothing; -nostyle adds the style 1 light (and the others) into it.
    const glm::vec3 point(160.0f, 96.0f, 0.0f), up(0.0f, 0.0f, 1.0f);
    const auto withStyles = q3test::lightmapAt(styled.bsp, point, up);
    const auto without = q3test::lightmapAt(steady.bsp, point, up);
    ASSERT_TRUE(withStyles && without);
    EXPECT_GT(without->r, withStyles->r + 30.0f) << withStyles->r << " " << without->r;
    // -style wins over -nostyle (q3map2 reads it last).
    const Compiled both = lightTestMap("styles", "-fast -nostyle -style", "both");
    ASSERT_EQ(both.status, 0) << both.output;
    EXPECT_TRUE(fs::exists(scriptOf(both)));
}

// q3map_lightStyle: an emitter's area lights and a sky's dome take the shader's style; a q3map_sun takes
// the style read before its line, as q3map2 reads it (measured on the sun map: q3map_lightStyle 4 before
// q3map_sun leaves q3map2's and q3light's steady lightmaps black; after it the sun stays steady in both).
TEST(LightStyles, ShaderLightStyleAndTheSunsBeforeAndAfterIt) {
    bsp::ShaderLibrary library;
    library.addScript("textures/a\n{\n\tq3map_lightStyle 4\n\tq3map_sun 1 1 1 200 45 60\n}\n"
                      "textures/b\n{\n\tq3map_sun 1 1 1 200 45 60\n\tq3map_lightStyle 4\n}\n"
                      "textures/c\n{\n\tq3map_lightStyle 255\n\tq3map_styleMarker2\n}\n"
                      "textures/d\n{\n\tq3map_lightStyle 300\n\tq3map_styleMarker\n}\n",
                      "scripts/test.shader");
    ASSERT_TRUE(library.errors().empty());
    const bsp::ShaderDef* a = library.find("textures/a");
    const bsp::ShaderDef* b = library.find("textures/b");
    ASSERT_TRUE(a && b && a->suns.size() == 1 && b->suns.size() == 1);
    EXPECT_EQ(a->lightStyle, 4);
    EXPECT_EQ(a->suns[0].style, 4);
    EXPECT_EQ(b->lightStyle, 4);
    EXPECT_EQ(b->suns[0].style, 0);
    // 255 is q3map2's "no style": steady; above it clamps to 255, steady too.
    EXPECT_EQ(library.find("textures/c")->lightStyle, 0);
    EXPECT_EQ(library.find("textures/c")->styleMarker, 2);
    EXPECT_EQ(library.find("textures/d")->lightStyle, 0);
    EXPECT_EQ(library.find("textures/d")->styleMarker, 1);
}

TEST(LightStyles, AStyleOutOfRangeIsAnErrorNamingTheEntity) {
    const fs::path source = q3test::tempDir("styles_bad_source");
    fs::copy(q3test::testMapsBase(), source, fs::copy_options::recursive);
    const fs::path map = source / "baseq3" / "maps" / "styles.map";
    std::string text = readText(map);
    const std::string key = "\"style\" \"1\"";
    ASSERT_NE(text.find(key), std::string::npos);
    text.replace(text.find(key), key.size(), "\"style\" \"300\"");
    std::ofstream(map) << text;
    const Compiled c = lightTestMap("styles", "-fast", "bad", source);
    EXPECT_NE(c.status, 0);
    EXPECT_NE(c.output.find("styles.map"), std::string::npos) << c.output;
    EXPECT_NE(c.output.find("entity 3"), std::string::npos) << c.output;
    EXPECT_NE(c.output.find("\"300\" is not a light style 0..254"), std::string::npos) << c.output;
}

TEST(LightStyles, ThreadCountsGiveTheSameBytes) {
    const Compiled one = lightTestMap("styles", "-fast -threads 1", "threads1");
    const Compiled two = lightTestMap("styles", "-fast -threads 2", "threads2");
    ASSERT_EQ(one.status, 0);
    ASSERT_EQ(two.status, 0);
    EXPECT_EQ(one.bsp.lightmaps, two.bsp.lightmaps);
    EXPECT_EQ(readText(scriptOf(one)), readText(scriptOf(two)));
}

} // namespace
