// External lightmaps (-external, -lightmapsize N, -lightmapdir): the pages as TGA files beside the map, the
// generated shader script that points the surfaces at them, and a BSP that still reads back.
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "bsp/image.h"
#include "bsp/shader_script.h"
#include "q3light/external_lightmaps.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

struct Compiled {
    fs::path game; // the game folder (holds maps/ and scripts/)
    bsp::Bsp bsp;
    std::string output;
};

std::string readText(const fs::path& path) {
    std::stringstream text;
    text << std::ifstream(path).rdbuf();
    return text.str();
}

// Lights test map NAME in a fresh copy of maps/testmaps.
Compiled compileTestMap(const std::string& name, const std::string& args) {
    Compiled c;
    const fs::path dir = q3test::tempDir("external_" + name);
    fs::copy(q3test::testMapsBase(), dir, fs::copy_options::recursive);
    c.game = dir / "baseq3";
    const fs::path map = c.game / "maps" / (name + ".map");
    const std::string command =
        q3test::q3lightBinary() + " -light " + args + " -fs_basepath " + dir.string() + " " + map.string();
    EXPECT_EQ(q3test::run(command, &c.output), 0) << command << "\n" << c.output;
    c.bsp = bsp::readBsp((c.game / "maps" / (name + ".bsp")).string());
    return c;
}

// Lights an OpenArena map (its BSP from the pk3s, written to a temporary baseoa/maps folder).
Compiled compileOpenArenaMap(const std::string& name, const std::string& args) {
    Compiled c;
    const fs::path dir = q3test::tempDir("external_oa_" + name);
    c.game = dir / "baseoa";
    fs::create_directories(c.game / "maps");
    const std::vector<uint8_t> bytes = q3test::readOpenArena("maps/" + name + ".bsp");
    const fs::path bspPath = c.game / "maps" / (name + ".bsp");
    std::ofstream(bspPath, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    const std::string command = q3test::q3lightBinary() + " -light " + args + " -fs_basepath " +
                                q3test::openArenaBase() + " -fs_basegame baseoa " + bspPath.string();
    EXPECT_EQ(q3test::run(command, &c.output), 0) << command << "\n" << c.output;
    c.bsp = bsp::readBsp(bspPath.string());
    return c;
}

std::vector<fs::path> lightmapImages(const fs::path& folder) {
    std::vector<fs::path> out;
    if (!fs::exists(folder)) return out;
    for (const auto& entry : fs::directory_iterator(folder))
        if (entry.path().extension() == ".tga" && entry.path().filename().string().rfind("lm_", 0) == 0)
            out.push_back(entry.path());
    std::sort(out.begin(), out.end());
    return out;
}

bsp::Image decode(const fs::path& path) {
    const std::vector<uint8_t> bytes = bsp::readWholeFile(path.string());
    return bsp::decodeImage(bytes, path.string());
}

// The first stage map of a generated shader that is not a texture: its lightmap image.
std::string lightmapImageOf(const bsp::ShaderDef& shader, bool& tcGenLightmap) {
    for (const bsp::ShaderStage& stage : shader.stages) {
        if (stage.map.rfind("maps/", 0) != 0) continue;
        tcGenLightmap = false;
        for (const bsp::ShaderDirective& d : stage.directives)
            if (d.keyword == "tcgen" && !d.args.empty() && d.args[0] == "lightmap") tcGenLightmap = true;
        return stage.map;
    }
    return "";
}

// Every lightmapped surface references a generated shader whose lightmap stage names an image that exists.
void expectSurfacesUseGeneratedShaders(const Compiled& c, const std::string& mapName,
                                       const std::string& folder) {
    const fs::path script = c.game / "scripts" / ("q3map2_" + mapName + ".shader");
    ASSERT_TRUE(fs::exists(script)) << script;
    bsp::ShaderLibrary library;
    library.addScript(readText(script), "scripts/q3map2_" + mapName + ".shader");
    EXPECT_TRUE(library.errors().empty());
    int surfaces = 0;
    for (const bsp::Surface& s : c.bsp.surfaces) {
        const std::string name = c.bsp.shaders[size_t(s.shaderNum)].nameString();
        if (name.rfind(mapName + "/", 0) != 0) continue;
        ++surfaces;
        EXPECT_EQ(s.lightmapNum, bsp::kLightmapByVertex);
        const bsp::ShaderDef* def = library.find(name);
        ASSERT_NE(def, nullptr) << name;
        EXPECT_NE(def->find("q3map_baseshader"), nullptr);
        bool tcGen = false;
        const std::string image = lightmapImageOf(*def, tcGen);
        EXPECT_EQ(image.rfind(folder + "/lm_", 0), 0u) << image;
        EXPECT_TRUE(tcGen) << name;
        EXPECT_TRUE(fs::exists(c.game / image)) << image;
    }
    EXPECT_GT(surfaces, 0);
    for (const bsp::Surface& s : c.bsp.surfaces)
        EXPECT_LT(s.lightmapNum, 0) << "external lightmaps leave no internal page to reference";
}

TEST(External, LargerPagesOnARealMapAreFewerAndLoad) {
    const Compiled internal = compileOpenArenaMap("oa_ctf2", "-fast -nogrid");
    const Compiled large = compileOpenArenaMap("oa_ctf2", "-fast -nogrid -lightmapsize 512");
    const int internalPages = internal.bsp.numLightmaps();
    const std::vector<fs::path> images = lightmapImages(large.game / "maps" / "oa_ctf2");
    std::printf("[measured] oa_ctf2: %d internal 128² pages, %zu external 512² pages\n", internalPages,
                images.size());
    ASSERT_GT(internalPages, 1);
    ASSERT_FALSE(images.empty());
    EXPECT_LT(int(images.size()), internalPages);
    EXPECT_LE(int(images.size()), (internalPages + 15) / 16 + 1);
    for (const fs::path& image : images) {
        const bsp::Image decoded = decode(image);
        EXPECT_EQ(decoded.width, 512);
        EXPECT_EQ(decoded.height, 512);
    }
    EXPECT_TRUE(large.bsp.lightmaps.empty());
    expectSurfacesUseGeneratedShaders(large, "oa_ctf2", "maps/oa_ctf2");

    // The same luxels: every surface whose grid has the same size in both reads the same light at its points
    // (its texels' places differ: each packing fills its pages its own way).
    std::vector<bsp::Image> pages;
    for (const fs::path& image : images)
        pages.push_back(decode(image));
    std::map<std::string, int> pageOfImage;
    for (size_t n = 0; n < images.size(); ++n)
        pageOfImage["maps/oa_ctf2/" + images[n].filename().string()] = int(n);
    bsp::ShaderLibrary library;
    library.addScript(readText(large.game / "scripts" / "q3map2_oa_ctf2.shader"),
                      "scripts/q3map2_oa_ctf2.shader");
    int compared = 0, equal = 0;
    for (size_t i = 0; i < internal.bsp.surfaces.size(); ++i) {
        const bsp::Surface& a = internal.bsp.surfaces[i];
        const bsp::Surface& b = large.bsp.surfaces[i];
        // The same grid, possibly transposed by one packing and not the other.
        const bool sameSize = (a.lightmapWidth == b.lightmapWidth && a.lightmapHeight == b.lightmapHeight) ||
                              (a.lightmapWidth == b.lightmapHeight && a.lightmapHeight == b.lightmapWidth);
        if (a.lightmapNum < 0 || !sameSize) continue;
        const bsp::ShaderDef* def = library.find(large.bsp.shaders[size_t(b.shaderNum)].nameString());
        if (!def) continue;
        bool tcGen = false;
        const auto page = pageOfImage.find(lightmapImageOf(*def, tcGen));
        ASSERT_NE(page, pageOfImage.end());
        const bsp::Image& image = pages[size_t(page->second)];
        const uint8_t* lump = internal.bsp.lightmaps.data() + size_t(a.lightmapNum) * bsp::kLightmapBytes;
        const auto internalTexel = [&](int x, int y) {
            return lump + (size_t(y) * bsp::kLightmapSize + size_t(x)) * 3;
        };
        const auto externalTexel = [&](int x, int y) { return image.texel(x, y); };
        const std::vector<glm::vec3> inside =
            q3test::surfaceLightmapSamples(internal.bsp, a, internalTexel, 128);
        const std::vector<glm::vec3> outside =
            q3test::surfaceLightmapSamples(large.bsp, b, externalTexel, 512);
        bool same = inside.size() == outside.size();
        for (size_t k = 0; k < inside.size() && same; ++k)
            same = glm::length(inside[k] - outside[k]) < 0.02f;
        ++compared;
        equal += same;
    }
    EXPECT_GT(compared, 100);
    EXPECT_EQ(equal, compared);
}

TEST(External, SmallPagesMatchTheInternalLump) {
    const Compiled internal = compileTestMap("pointlights", "");
    const Compiled external = compileTestMap("pointlights", "-external");
    const std::vector<fs::path> images = lightmapImages(external.game / "maps" / "pointlights");
    ASSERT_EQ(int(images.size()), internal.bsp.numLightmaps());
    for (size_t n = 0; n < images.size(); ++n) {
        const bsp::Image decoded = decode(images[n]);
        ASSERT_EQ(decoded.width, bsp::kLightmapSize);
        ASSERT_EQ(decoded.height, bsp::kLightmapSize);
        int different = 0;
        for (int y = 0; y < bsp::kLightmapSize; ++y)
            for (int x = 0; x < bsp::kLightmapSize; ++x) {
                const uint8_t* t = internal.bsp.lightmaps.data() + n * bsp::kLightmapBytes +
                                   (size_t(y) * bsp::kLightmapSize + x) * 3;
                different += std::memcmp(t, decoded.texel(x, y), 3) != 0;
            }
        EXPECT_EQ(different, 0) << images[n];
    }
    expectSurfacesUseGeneratedShaders(external, "pointlights", "maps/pointlights");
    // Vertex colours are the same light.
    ASSERT_EQ(internal.bsp.drawVerts.size(), external.bsp.drawVerts.size());
    for (size_t v = 0; v < internal.bsp.drawVerts.size(); ++v)
        EXPECT_EQ(std::memcmp(internal.bsp.drawVerts[v].color, external.bsp.drawVerts[v].color, 4), 0);
}

TEST(External, RelightingInternallyRestoresTheShaders) {
    Compiled c = compileTestMap("pointlights", "-external");
    const fs::path map = c.game / "maps" / "pointlights.map";
    std::string output;
    const std::string command = q3test::q3lightBinary() + " -light -fs_basepath " +
                                c.game.parent_path().string() + " " + map.string();
    ASSERT_EQ(q3test::run(command, &output), 0) << output;
    const bsp::Bsp relit = bsp::readBsp((c.game / "maps" / "pointlights.bsp").string());
    const Compiled plain = compileTestMap("pointlights", "");
    ASSERT_EQ(relit.shaders.size(), plain.bsp.shaders.size());
    for (size_t n = 0; n < relit.shaders.size(); ++n)
        EXPECT_EQ(relit.shaders[n].nameString(), plain.bsp.shaders[n].nameString());
    EXPECT_EQ(relit.lightmaps, plain.bsp.lightmaps);
}

TEST(External, LightmapDirAndDeluxePages) {
    const Compiled c = compileTestMap("pointlights", "-external -deluxe -lightmapdir maps/lm_custom");
    const Compiled internal = compileTestMap("pointlights", "");
    const std::vector<fs::path> images = lightmapImages(c.game / "maps" / "lm_custom");
    EXPECT_EQ(int(images.size()), 2 * internal.bsp.numLightmaps())
        << "a direction page after each light page";
    EXPECT_FALSE(fs::exists(c.game / "maps" / "pointlights"));
    expectSurfacesUseGeneratedShaders(c, "pointlights", "maps/lm_custom");
    // Generated shaders only ever name light pages: even numbers.
    const std::string script = readText(c.game / "scripts" / "q3map2_pointlights.shader");
    for (size_t at = script.find("lm_custom/lm_"); at != std::string::npos;
         at = script.find("lm_custom/lm_", at + 1))
        EXPECT_EQ(std::stoi(script.substr(at + 13, 4)) % 2, 0);
}

TEST(External, RejectsPageSizesThatAreNotPowersOfTwo) {
    const fs::path dir = q3test::tempDir("external_bad");
    fs::copy(q3test::testMapsBase(), dir, fs::copy_options::recursive);
    const std::string map = (dir / "baseq3" / "maps" / "pointlights.map").string();
    for (const char* size : {"200", "64", "96"}) {
        std::string output;
        EXPECT_EQ(
            q3test::run(q3test::q3lightBinary() + " -light -lightmapsize " + std::string(size) + " " + map,
                        &output),
            2)
            << size << ": " << output;
    }
}

TEST(External, ShaderTextReplacesTheLightmapStage) {
    bsp::ShaderLibrary library;
    library.addScript(
        "textures/x/y\n{\n\tsurfaceparm nomarks\n\t{\n\t\tmap $lightmap\n\t\trgbGen identity\n\t}\n"
        "\t{\n\t\tmap textures/x/y.tga\n\t\tblendFunc GL_DST_COLOR GL_ZERO\n\t}\n}\n",
        "scripts/x.shader");
    bool uses = false;
    const std::string text = q3l::externalShaderText(library.find("textures/x/y"), "textures/x/y", "m/ABC",
                                                     "maps/m/lm_0003.tga", uses);
    EXPECT_TRUE(uses);
    bsp::ShaderLibrary parsed;
    parsed.addScript(text, "scripts/q3map2_m.shader");
    const bsp::ShaderDef* def = parsed.find("m/ABC");
    ASSERT_NE(def, nullptr) << text;
    ASSERT_EQ(def->stages.size(), 2u);
    EXPECT_EQ(def->stages[0].map, "maps/m/lm_0003.tga");
    EXPECT_EQ(def->stages[1].map, "textures/x/y.tga");
    EXPECT_TRUE(def->hasSurfaceParm("nomarks"));
    // An implicit shader: lightmap stage, then the texture multiplied.
    const std::string implicit =
        q3l::externalShaderText(nullptr, "textures/x/z", "m/DEF", "maps/m/lm_0000.tga", uses);
    EXPECT_TRUE(uses);
    parsed.addScript(implicit, "scripts/q3map2_m.shader");
    ASSERT_NE(parsed.find("m/DEF"), nullptr);
    EXPECT_EQ(parsed.find("m/DEF")->stages.at(1).map, "textures/x/z.tga");
    // No $lightmap stage: nothing to replace.
    library.addScript("textures/x/add\n{\n\t{\n\t\tmap textures/x/add.tga\n\t\tblendFunc add\n\t}\n}\n",
                      "scripts/x.shader");
    q3l::externalShaderText(library.find("textures/x/add"), "textures/x/add", "m/GHI", "maps/m/lm_0000.tga",
                            uses);
    EXPECT_FALSE(uses);
    // Names: 32 hex digits, different for different text.
    EXPECT_EQ(q3l::shaderTextHash("a").size(), 32u);
    EXPECT_NE(q3l::shaderTextHash("a"), q3l::shaderTextHash("b"));
}

} // namespace
