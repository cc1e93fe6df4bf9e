// parseBsp → serializeBsp reproduces every BSP shipped with OpenArena byte for byte, including the
// versions that later pk3s override; edited lumps survive a round trip and restoring them restores the file.
#include <cstring>
#include <filesystem>

#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "bsp/error.h"
#include "bsp/filesystem.h"
#include "tests/support/test_support.h"

namespace {

namespace fs = std::filesystem;

// One file system per pk3 (a folder holding a link to it), so that overridden copies are reached too.
std::vector<std::pair<std::string, bsp::FileSystem>> perPk3FileSystems() {
    std::vector<std::pair<std::string, bsp::FileSystem>> result;
    const fs::path root = q3test::tempDir("per_pk3");
    for (const auto& entry : fs::directory_iterator(fs::path(q3test::openArenaBase()) / "baseoa")) {
        if (entry.path().extension() != ".pk3") continue;
        const fs::path game = root / entry.path().stem() / "baseoa";
        fs::create_directories(game);
        fs::create_symlink(entry.path(), game / entry.path().filename());
        result.emplace_back(
            entry.path().filename().string(),
            bsp::FileSystem(bsp::FileSystemOptions{{(root / entry.path().stem()).string()}, "baseoa", ""}));
    }
    return result;
}

void expectSameLumps(const bsp::Bsp& a, const bsp::Bsp& b, const std::string& name) {
    auto same = [](const auto& x, const auto& y) {
        return x.size() == y.size() &&
               (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0);
    };
    EXPECT_EQ(a.entities, b.entities) << name;
    EXPECT_TRUE(same(a.shaders, b.shaders)) << name;
    EXPECT_TRUE(same(a.planes, b.planes)) << name;
    EXPECT_TRUE(same(a.nodes, b.nodes)) << name;
    EXPECT_TRUE(same(a.leafs, b.leafs)) << name;
    EXPECT_TRUE(same(a.leafSurfaces, b.leafSurfaces)) << name;
    EXPECT_TRUE(same(a.leafBrushes, b.leafBrushes)) << name;
    EXPECT_TRUE(same(a.models, b.models)) << name;
    EXPECT_TRUE(same(a.brushes, b.brushes)) << name;
    EXPECT_TRUE(same(a.brushSides, b.brushSides)) << name;
    EXPECT_TRUE(same(a.drawVerts, b.drawVerts)) << name;
    EXPECT_TRUE(same(a.drawIndexes, b.drawIndexes)) << name;
    EXPECT_TRUE(same(a.fogs, b.fogs)) << name;
    EXPECT_TRUE(same(a.surfaces, b.surfaces)) << name;
    EXPECT_TRUE(same(a.lightmaps, b.lightmaps)) << name;
    EXPECT_TRUE(same(a.lightGrid, b.lightGrid)) << name;
    EXPECT_EQ(a.visibility.numClusters, b.visibility.numClusters) << name;
    EXPECT_EQ(a.visibility.clusterBytes, b.visibility.clusterBytes) << name;
    EXPECT_EQ(a.visibility.bits, b.visibility.bits) << name;
}

TEST(BspRoundTrip, EveryShippedBspIsReproducedExactly) {
    size_t files = 0, withLightmaps = 0, editedMaps = 0;
    for (auto& [pk3, pk3Files] : perPk3FileSystems()) {
        bool editedInThisPk3 = false;
        for (const std::string& path : pk3Files.list("maps", ".bsp")) {
            const std::string name = pk3 + ":" + path;
            const std::vector<uint8_t> original = *pk3Files.read(path);
            ++files;
            int32_t lightmapsLength = 0; // from the header, before parsing
            if (original.size() >= 8 + 17 * 8)
                std::memcpy(&lightmapsLength, original.data() + 12 + 14 * 8, 4);
            withLightmaps += lightmapsLength > 0;
            bsp::Bsp b;
            try {
                b = bsp::parseBsp(original, name);
            } catch (const bsp::FormatError& e) {
                ADD_FAILURE() << "a shipped BSP is rejected: " << e.what();
                continue;
            }
            const std::vector<uint8_t> written = bsp::serializeBsp(b);
            ASSERT_EQ(written.size(), original.size()) << name;
            EXPECT_TRUE(written == original) << name;

            EXPECT_EQ(b.lightmaps.size(), size_t(lightmapsLength)) << name;
            // The edit round trip on the first lit map of each pk3 (the check above covers the rest).
            if (b.lightmaps.empty() || editedInThisPk3) continue;
            editedInThisPk3 = true;
            ++editedMaps;
            // Edit the lightmaps, write, read back: the edit is there and nothing else changed.
            const std::vector<uint8_t> savedLightmaps = b.lightmaps;
            for (uint8_t& value : b.lightmaps)
                value = uint8_t(255 - value);
            const std::vector<uint8_t> edited = bsp::serializeBsp(b);
            EXPECT_EQ(edited.size(), original.size()) << name;
            EXPECT_FALSE(edited == original) << name;
            const bsp::Bsp reread = bsp::parseBsp(edited, name + " (edited)");
            EXPECT_EQ(reread.lightmaps, b.lightmaps) << name;
            expectSameLumps(reread, b, name);
            // Restore: the original bytes again.
            b.lightmaps = savedLightmaps;
            EXPECT_TRUE(bsp::serializeBsp(b) == original) << name;
        }
    }
    // unzip -Z1 over the pk3s: 113 maps/*.bsp entries (50 + 12 + 38 + 13); reading the lump table with a
    // script, all but pak1-maps.pk3:maps/oa_ctf2.bsp have a lightmaps lump.
    EXPECT_EQ(files, 113u);
    EXPECT_EQ(withLightmaps, 112u);
    EXPECT_EQ(editedMaps, 4u); // pak1-maps, pak6-patch085, pak6-patch088, z_oacmp-volume1-v3
}

TEST(BspRoundTrip, ResizedLumpsAndFreshLayout) {
    const std::vector<uint8_t> original = q3test::readOpenArena("maps/oacmpdm8.bsp");
    const bsp::Bsp b = bsp::parseBsp(original, "oacmpdm8.bsp");
    ASSERT_GT(b.numLightmaps(), 1);

    // Dropping a lightmap page and the grid changes the lump sizes; everything else reads back the same.
    bsp::Bsp smaller = b;
    smaller.lightmaps.resize(smaller.lightmaps.size() - bsp::kLightmapBytes);
    for (bsp::Surface& s : smaller.surfaces)
        if (s.lightmapNum >= smaller.numLightmaps()) s.lightmapNum = bsp::kLightmapByVertex;
    smaller.lightGrid.clear();
    const bsp::Bsp reread = bsp::parseBsp(bsp::serializeBsp(smaller), "smaller.bsp");
    expectSameLumps(reread, smaller, "smaller");

    // Without the original layout, q3map2's lump order is used and the result still reads back.
    bsp::Bsp fresh = b;
    fresh.layout = bsp::FileLayout{};
    const std::vector<uint8_t> freshBytes = bsp::serializeBsp(fresh);
    EXPECT_EQ(freshBytes.size() % 4, 0u);
    expectSameLumps(bsp::parseBsp(freshBytes, "fresh.bsp"), b, "fresh");

    // Through the file system: atomic write, then read.
    const std::string path = (q3test::tempDir("roundtrip") / "oacmpdm8.bsp").string();
    bsp::writeBspAtomic(b, path);
    EXPECT_TRUE(bsp::readWholeFile(path) == original);
    expectSameLumps(bsp::readBsp(path), b, path);
}

TEST(BspRoundTrip, UnlitAnalyticMapsToo) {
    for (const std::string map : {"furnace", "pointlights", "stress_tiny", "sun"}) {
        const std::string path = q3test::testMapsBase() + "/baseq3/maps/" + map + ".bsp";
        const std::vector<uint8_t> original = bsp::readWholeFile(path);
        const bsp::Bsp b = bsp::parseBsp(original, path);
        EXPECT_TRUE(b.lightmaps.empty()) << path; // the BSP stage leaves them unlit
        EXPECT_TRUE(bsp::serializeBsp(b) == original) << path;
    }
}

} // namespace
