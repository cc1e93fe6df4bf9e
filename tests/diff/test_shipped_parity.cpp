// Parity with the lighting OpenArena shipped: oacmpdm5 (224 point lights) relit from its .map source and
// compared with the q3map2-lit BSP of z_oacmp-volume1-v3.pk3. The shipped lightmaps, vertex colours and
// grid never exceed 127 and follow ours through 127.5 · (x / 255)^(1 / 1.22): they were lit with a gamma of
// about 1.2 and a compensate of 2. With those settings our lightmaps match theirs on the mean; without
// them they are brighter.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "q3light/diff/lighting_diff.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

bsp::Bsp relight(const std::string& tag, const std::string& options, const std::string& map = "oacmpdm5") {
    const fs::path dir = q3test::tempDir(tag) / "maps";
    fs::create_directories(dir);
    bsp::Bsp unlit = bsp::parseBsp(q3test::readOpenArena("maps/" + map + ".bsp"), map);
    q3test::makeUnlit(unlit);
    bsp::writeBspAtomic(unlit, (dir / (map + ".bsp")).string());
    {
        const std::vector<uint8_t> source = q3test::readOpenArena("sources/maps/" + map + ".map");
        std::ofstream out(dir / (map + ".map"), std::ios::binary);
        out.write(reinterpret_cast<const char*>(source.data()), std::streamsize(source.size()));
    }
    std::string output;
    const std::string command = q3test::q3lightBinary() + " -light " + options + " -fs_basepath " +
                                q3test::openArenaBase() + " -fs_basegame baseoa " +
                                (dir / (map + ".map")).string();
    EXPECT_EQ(q3test::run(command, &output), 0) << command << "\n" << output;
    return bsp::readBsp((dir / (map + ".bsp")).string());
}

TEST(ShippedParity, Oacmpdm5MatchesQ3map2WithItsColourSettings) {
    const bsp::Bsp shipped = bsp::parseBsp(q3test::readOpenArena("maps/oacmpdm5.bsp"), "oacmpdm5 (shipped)");
    int brightest = 0;
    for (uint8_t b : shipped.lightmaps)
        brightest = std::max(brightest, int(b));
    EXPECT_EQ(brightest, 127); // clamped at 255, then halved: compensate 2

    const q3l::diff::DiffReport matched =
        q3l::diff::compareLighting(shipped, relight("parity_matched", "-fast -gamma 1.22 -compensate 2"));
    const q3l::diff::DiffReport plain = q3l::diff::compareLighting(shipped, relight("parity_plain", "-fast"));
    std::printf("oacmpdm5 against the shipped lightmaps: mean %+.2f RMSE %.2f (-gamma 1.22 -compensate 2), "
                "mean %+.2f RMSE %.2f (defaults)\n",
                matched.lightmap.mean, matched.lightmap.rmse, plain.lightmap.mean, plain.lightmap.rmse);
    // Measured: mean -0.03, RMSE 8.4 (what is left: sample placement, -fast's cut-off, shadows at edges).
    EXPECT_LT(std::abs(matched.lightmap.mean), 2.0);
    EXPECT_LT(matched.lightmap.rmse, 11.0);
    // The grid's directed part follows the same curve. Its ambient part does not: the shipped BSPs were
    // lit by an older q3map2 that added an eighth of a cell's directed light to its ambient, which
    // 2.5.17n, the reference now (issue 17), no longer does; tests/light/test_light_grid.cpp pins the
    // grid against 2.5.17n.
    EXPECT_LT(std::abs(matched.grid.directed.mean), 2.0);
    EXPECT_LT(matched.grid.directed.rmse, 9.0);
    // Without the settings the difference is there, and larger.
    EXPECT_GT(plain.lightmap.mean, 5.0);
    EXPECT_GT(plain.lightmap.rmse, matched.lightmap.rmse + 5.0);
}

// oacmpdm8's sky shader has `q3map_skyLight 220 8`: in q3map2's units (197 suns, an open floor gets
// 0.59 · 220) its grid matches the shipped one on the mean; a uniform sky of radiance V/π (an open floor
// getting 220) read +37.7 on the directed colour and -4.5 on the ambient.
TEST(ShippedParity, Oacmpdm8sSkyDomeIsInQ3map2sUnits) {
    const bsp::Bsp shipped = bsp::parseBsp(q3test::readOpenArena("maps/oacmpdm8.bsp"), "oacmpdm8 (shipped)");
    const q3l::diff::DiffReport matched = q3l::diff::compareLighting(
        shipped, relight("parity_dm8", "-fast -gamma 1.22 -compensate 2", "oacmpdm8"));
    std::printf(
        "oacmpdm8 against the shipped BSP: lightmaps mean %+.2f RMSE %.2f; grid ambient %+.2f, directed "
        "%+.2f\n",
        matched.lightmap.mean, matched.lightmap.rmse, matched.grid.ambient.mean, matched.grid.directed.mean);
    // Measured: grid directed +3.5; lightmaps +11.8 (its area lights read brighter still). The grid's
    // ambient is not compared: see Oacmpdm5MatchesQ3map2WithItsColourSettings.
    EXPECT_LT(std::abs(matched.grid.directed.mean), 8.0);
    EXPECT_LT(matched.lightmap.mean, 16.0);
}

} // namespace
