// Acceptance on real data: the 13 OACMP maps (lights from their .map sources) and 10 other OpenArena
// maps, each made unlit the way the BSP stage leaves it, light without error through the q3light binary;
// every surface that should have a lightmap gets one inside its page, and the grid has the engine's size.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "bsp/entities.h"
#include "q3light/lightgrid.h"
#include "q3light/scene.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

struct RealMap {
    std::string name;
    bool hasSource; // the .map ships with it (OACMP)
};

// ctest names the case by this (GoogleTest would print the bytes of the object, pointers included).
void PrintTo(const RealMap& map, std::ostream* os) {
    *os << map.name;
}

std::vector<RealMap> realMaps() {
    std::vector<RealMap> maps;
    for (const std::string& m : q3test::oacmpMaps())
        maps.push_back({m, true});
    // The ten smallest other maps of the installed packages (by BSP size, when this test was written).
    for (const char* m : {"aggressor", "q3dm6ish", "am_lavactf", "oa_bases5", "oa_bases3cl", "ps37ctf2", "ps37ctf",
                          "am_galmevish", "oa_bases3", "am_underworks"})
        maps.push_back({m, false});
    return maps;
}

void writeFile(const fs::path& path, const std::vector<uint8_t>& bytes) {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

class RealMapLighting : public ::testing::TestWithParam<RealMap> {};

TEST_P(RealMapLighting, LightsCompletely) {
    const RealMap& map = GetParam();
    const fs::path dir = q3test::tempDir("real_" + map.name) / "maps";
    fs::create_directories(dir);
    bsp::Bsp original = bsp::parseBsp(q3test::readOpenArena("maps/" + map.name + ".bsp"), map.name);
    q3test::makeUnlit(original);
    const fs::path bspPath = dir / (map.name + ".bsp");
    bsp::writeBspAtomic(original, bspPath.string());
    if (map.hasSource) writeFile(dir / (map.name + ".map"), q3test::readOpenArena("sources/maps/" + map.name + ".map"));

    std::string output;
    const std::string command = q3test::q3lightBinary() + " -light -faster -fs_basepath " + q3test::openArenaBase() +
                                " -fs_basegame baseoa " + (dir / (map.name + ".map")).string();
    ASSERT_EQ(q3test::run(command, &output), 0) << command << "\n" << output;
    const bsp::Bsp lit = bsp::readBsp(bspPath.string());

    ASSERT_EQ(lit.surfaces.size(), original.surfaces.size());
    ASSERT_GT(lit.numLightmaps(), 0);
    int lightmapped = 0;
    for (size_t i = 0; i < lit.surfaces.size(); ++i) {
        const bsp::Surface& s = lit.surfaces[i];
        const bsp::Shader& shader = lit.shaders[size_t(s.shaderNum)];
        // q3map2 lightmaps faces and patches; every triangle soup (misc_models) is vertex lit.
        if (s.surfaceType == bsp::SurfaceTriangles) {
            EXPECT_LT(s.lightmapNum, 0) << map.name << " surface " << i << " (" << shader.nameString() << ")";
            continue;
        }
        const bool drawable = s.surfaceType == bsp::SurfacePlanar || s.surfaceType == bsp::SurfacePatch;
        const bool wantsLightmap =
            drawable && !(shader.surfaceFlags & (q3l::flags::SurfSky | q3l::flags::SurfNoDraw |
                                                 q3l::flags::SurfNoLightmap | q3l::flags::SurfPointLight));
        if (!wantsLightmap) continue;
        ASSERT_GE(s.lightmapNum, 0) << map.name << " surface " << i << " (" << shader.nameString() << ")";
        ASSERT_LT(s.lightmapNum, lit.numLightmaps());
        ++lightmapped;
        // Vertex lightmap coordinates lie inside the surface's own rectangle of its page.
        const float x0 = float(s.lightmapX) / bsp::kLightmapSize, x1 = float(s.lightmapX + s.lightmapWidth) / bsp::kLightmapSize;
        const float y0 = float(s.lightmapY) / bsp::kLightmapSize, y1 = float(s.lightmapY + s.lightmapHeight) / bsp::kLightmapSize;
        for (int k = 0; k < s.numVerts; ++k) {
            const bsp::DrawVert& v = lit.drawVerts[size_t(s.firstVert + k)];
            ASSERT_TRUE(std::isfinite(v.lightmap[0]) && std::isfinite(v.lightmap[1]));
            EXPECT_GE(v.lightmap[0], x0 - 1e-5f) << map.name << " surface " << i;
            EXPECT_LE(v.lightmap[0], x1 + 1e-5f) << map.name << " surface " << i;
            EXPECT_GE(v.lightmap[1], y0 - 1e-5f) << map.name << " surface " << i;
            EXPECT_LE(v.lightmap[1], y1 + 1e-5f) << map.name << " surface " << i;
        }
    }
    EXPECT_GT(lightmapped, 50);

    // The grid: the engine's dimensions for the world bounds and the worldspawn gridsize.
    glm::vec3 gridSize(64, 64, 128);
    for (const bsp::Entity& e : bsp::parseEntities(lit.entities, map.name))
        if (e.classname() == "worldspawn")
            if (auto g = e.getVec3("gridsize")) gridSize = *g;
    const bsp::Model& world = lit.models[0];
    size_t expected = 1;
    for (int a = 0; a < 3; ++a)
        expected *= size_t(std::floor(world.maxs[a] / gridSize[a]) - std::ceil(world.mins[a] / gridSize[a]) + 1);
    EXPECT_EQ(lit.lightGrid.size(), expected) << map.name;

    // Something is lit: the map is not black.
    size_t bright = 0;
    for (uint8_t b : lit.lightmaps)
        bright += b > 16;
    EXPECT_GT(bright, lit.lightmaps.size() / 20) << map.name;
}

INSTANTIATE_TEST_SUITE_P(OpenArena, RealMapLighting, ::testing::ValuesIn(realMaps()),
                         [](const ::testing::TestParamInfo<RealMap>& info) { return info.param.name; });

} // namespace
