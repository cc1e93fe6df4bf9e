// `q3light info`: the report against values read from the files here, and the command line's errors.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bsp/bsp.h"
#include "bsp/entities.h"
#include "q3light/info.h"
#include "tests/support/test_support.h"

namespace {

namespace fs = std::filesystem;

std::string binary() {
    return (q3test::binaryDir() / "q3light" / "q3light").string();
}

int32_t readInt(const std::vector<uint8_t>& b, size_t at) {
    int32_t v;
    std::memcpy(&v, b.data() + at, 4);
    return v;
}

std::string extract(const std::string& virtualPath, const fs::path& folder) {
    const std::vector<uint8_t> bytes = q3test::readOpenArena(virtualPath);
    const fs::path path = folder / fs::path(virtualPath).filename();
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    return path.string();
}

// Checks an info report against the file's own header and records.
template <typename Json>
void checkReport(const Json& info, const std::vector<uint8_t>& bytes, const std::string& name) {
    SCOPED_TRACE(name);
    const bsp::Bsp b = bsp::parseBsp(bytes, name);
    EXPECT_EQ(info["magic"], "IBSP");
    EXPECT_EQ(info["version"], 46);
    EXPECT_EQ(info["fileSize"], bytes.size());
    ASSERT_EQ(info["lumps"].size(), size_t(bsp::kLumpCount));
    for (int i = 0; i < bsp::kLumpCount; ++i) {
        EXPECT_EQ(info["lumps"][i]["index"], i);
        EXPECT_EQ(info["lumps"][i]["offset"], readInt(bytes, 8 + size_t(i) * 8));
        EXPECT_EQ(info["lumps"][i]["length"], readInt(bytes, 12 + size_t(i) * 8));
    }
    EXPECT_EQ(info["lumps"][bsp::LumpSurfaces]["name"], "surfaces");
    EXPECT_EQ(info["lumps"][bsp::LumpSurfaces]["count"], readInt(bytes, 12 + 13 * 8) / 104);
    EXPECT_EQ(info["lumps"][bsp::LumpDrawVerts]["count"], readInt(bytes, 12 + 10 * 8) / 44);
    EXPECT_EQ(info["lumps"][bsp::LumpLightmaps]["count"], readInt(bytes, 12 + 14 * 8) / (128 * 128 * 3));

    int64_t planar = 0, patch = 0, triangles = 0, flare = 0;
    for (const bsp::Surface& s : b.surfaces) {
        planar += s.surfaceType == 1;
        patch += s.surfaceType == 2;
        triangles += s.surfaceType == 3;
        flare += s.surfaceType == 4;
    }
    EXPECT_EQ(info["surfaces"]["total"], b.surfaces.size());
    EXPECT_EQ(info["surfaces"]["byType"]["planar"], planar);
    EXPECT_EQ(info["surfaces"]["byType"]["patch"], patch);
    EXPECT_EQ(info["surfaces"]["byType"]["triangles"], triangles);
    EXPECT_EQ(info["surfaces"]["byType"]["flare"], flare);
    EXPECT_EQ(info["lightmaps"]["count"], b.lightmaps.size() / (128 * 128 * 3));

    const auto entities = bsp::parseEntities(b.entities, name);
    EXPECT_EQ(info["entities"]["count"], entities.size());
    int64_t sum = 0;
    for (const auto& [classname, count] : info["entities"]["byClassname"].items())
        sum += count.template get<int64_t>();
    EXPECT_EQ(sum, int64_t(entities.size()));
    EXPECT_EQ(info["entities"]["byClassname"]["worldspawn"], 1);
    EXPECT_EQ(info["lightGrid"]["points"], b.lightGrid.size());
}

TEST(Info, ReportMatchesTheFiles) {
    for (const std::string map : {"maps/oacmpdm8.bsp", "maps/oacmpctf3.bsp", "maps/oacmpdm10.bsp"}) {
        const std::vector<uint8_t> bytes = q3test::readOpenArena(map);
        checkReport(q3l::bspInfo(bytes, map), bytes, map);
    }
    // An unlit analytic map: no lightmaps, no grid points yet, but the grid it will get.
    const std::string path = q3test::testMapsBase() + "/baseq3/maps/pointlights.bsp";
    const std::vector<uint8_t> bytes = bsp::readWholeFile(path);
    const auto info = q3l::bspInfo(bytes, path);
    checkReport(info, bytes, path);
    EXPECT_EQ(info["lightmaps"]["count"], 0);
    EXPECT_EQ(info["lightGrid"]["points"], 0);
    EXPECT_GT(info["lightGrid"]["expectedPoints"].get<int64_t>(), 0);
    // The BSP stage leaves the lights in the .map only: the lump (dumped with a script) holds worldspawn,
    // info_player_deathmatch and info_null.
    EXPECT_EQ(info["entities"]["count"], 3);
    EXPECT_FALSE(info["entities"]["byClassname"].contains("light"));
    EXPECT_EQ(info["entities"]["byClassname"]["info_null"], 1);
}

TEST(Info, LightGridMatchesTheEnginesLayoutOnEveryShippedMap) {
    // q3map2 wrote each shipped grid with the layout the renderer computes from the world bounds and
    // "gridsize": the point count in the lump is an independent check of the computed bounds.
    int checked = 0;
    for (const std::string& map : q3test::allOpenArenaBsps()) {
        const std::vector<uint8_t> bytes = q3test::readOpenArena(map);
        nlohmann::ordered_json info;
        try {
            info = q3l::bspInfo(bytes, map);
        } catch (const std::exception& e) {
            ADD_FAILURE() << e.what();
            continue;
        }
        const auto& grid = info["lightGrid"];
        if (grid["points"] == 0) continue;
        ++checked;
        EXPECT_EQ(grid["points"], grid["expectedPoints"]) << map;
        const bsp::Bsp b = bsp::parseBsp(bytes, map);
        for (int i = 0; i < 3; ++i) {
            const float size = grid["size"][i].get<float>();
            EXPECT_EQ(grid["origin"][i].get<float>(), size * std::ceil(b.models[0].mins[i] / size)) << map;
        }
    }
    EXPECT_GT(checked, 80);
}

TEST(Info, GridSizeKey) {
    std::vector<uint8_t> bytes = q3test::readOpenArena("maps/oacmpdm8.bsp");
    bsp::Bsp b = bsp::parseBsp(bytes, "oacmpdm8.bsp");
    auto entities = bsp::parseEntities(b.entities, "oacmpdm8.bsp");
    entities[0].set("gridsize", "32 32 64");
    b.entities = bsp::serializeEntities(entities) + '\0';
    const std::vector<uint8_t> edited = bsp::serializeBsp(b);
    const auto info = q3l::bspInfo(edited, "edited.bsp");
    const auto& grid = info["lightGrid"];
    EXPECT_EQ(grid["sizeFromWorldspawn"], true);
    EXPECT_EQ(grid["size"][2], 64.0);
    int64_t product = 1;
    for (int i = 0; i < 3; ++i) {
        const double size = grid["size"][i].get<double>();
        const int64_t count =
            int64_t(std::floor(b.models[0].maxs[i] / size) - std::ceil(b.models[0].mins[i] / size)) + 1;
        EXPECT_EQ(grid["bounds"][i], count);
        product *= count;
    }
    EXPECT_EQ(grid["expectedPoints"], product);
}

TEST(Info, CommandLine) {
    ASSERT_TRUE(fs::exists(binary())) << binary();
    const fs::path folder = q3test::tempDir("info");
    const std::string path = extract("maps/oacmpdm8.bsp", folder);

    std::string out;
    ASSERT_EQ(q3test::run(binary() + " info " + path + " --json", &out), 0) << out;
    const auto info = nlohmann::json::parse(out);
    checkReport(info, bsp::readWholeFile(path), path);
    EXPECT_EQ(info["file"], path);

    ASSERT_EQ(q3test::run(binary() + " info " + path, &out), 0) << out;
    EXPECT_NE(out.find("IBSP version 46"), std::string::npos) << out;
    EXPECT_NE(out.find("surfaces"), std::string::npos) << out;
    EXPECT_NE(out.find("light grid"), std::string::npos) << out;
    EXPECT_NE(out.find("worldspawn"), std::string::npos) << out;

    // Errors: one line naming the file, exit status 2.
    const std::string missing = (folder / "missing.bsp").string();
    EXPECT_EQ(q3test::run(binary() + " info " + missing, &out), 2);
    EXPECT_EQ(out.rfind(missing + ": cannot open", 0), 0u) << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;

    const fs::path truncated = folder / "truncated.bsp";
    {
        const auto whole = bsp::readWholeFile(path);
        std::ofstream(truncated, std::ios::binary).write(reinterpret_cast<const char*>(whole.data()), 5000);
    }
    EXPECT_EQ(q3test::run(binary() + " info " + truncated.string() + " --json", &out), 2);
    EXPECT_EQ(out.rfind(truncated.string() + ": ", 0), 0u) << out;
    EXPECT_NE(out.find("past the end of the file"), std::string::npos) << out;

    EXPECT_EQ(q3test::run(binary() + " info", &out), 2) << out;
    EXPECT_EQ(q3test::run(binary() + " info " + path + " --no-such-option", &out), 2) << out;
}

} // namespace
