// The fixes the fuzzing led to, each pinned by its own test (docs/reliability.md, "Findings"), and the
// findings in files of other owners, as failing tests until they are fixed.
#include <cmath>
#include <sys/resource.h>

#include <gtest/gtest.h>
#include <zip.h>

#include "bsp/bsp.h"
#include "bsp/entities.h"
#include "bsp/error.h"
#include "bsp/filesystem.h"
#include "bsp/image.h"
#include "bsp/map_file.h"
#include "bsp/shader_script.h"
#include "bsp/srf.h"
#include "reliability/process.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

std::string errorOf(auto&& parse) {
    try {
        parse();
    } catch (const bsp::FormatError& e) {
        return e.what();
    }
    return "<no error>";
}

fs::path regression(const std::string& target, const std::string& name) {
    return q3test::sourceDir() / "tests" / "reliability" / "fuzz_regressions" / target / name;
}

long peakRssKiB() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return usage.ru_maxrss;
}

// --- entities.cpp -------------------------------------------------------------------------------------

// Found by fuzz_entities (a harness invariant, not a crash): "info_player_deathmatch" reads as infinity,
// as atof reads it. Kept: consumers check (lights.cpp skips a light whose values are not finite).
TEST(EntityNumbers, NumbersReadLikeAtof) {
    const auto entities = bsp::parseEntities("{\n\"classname\" \"info_player_deathmatch\"\n\"a\" "
                                             "\"nan\"\n\"d\" \"1e39\"\n\"e\" \"2.5 1e3 -4\"\n}\n",
                                             "test");
    ASSERT_EQ(entities.size(), 1u);
    const bsp::Entity& e = entities[0];
    ASSERT_TRUE(e.getFloat("classname"));
    EXPECT_TRUE(std::isinf(*e.getFloat("classname")));
    ASSERT_TRUE(e.getFloat("a"));
    EXPECT_TRUE(std::isnan(*e.getFloat("a")));
    EXPECT_FALSE(e.getFloat("d")); // beyond float: no number
    ASSERT_TRUE(e.getVec3("e"));
    EXPECT_EQ(*e.getVec3("e"), glm::vec3(2.5f, 1000.0f, -4.0f));
    EXPECT_EQ(e.getInt("e"), 2);
}

TEST(EntityErrors, LongTokensAreCutInMessages) {
    const std::string token(10 << 20, 'x');
    const std::string e = errorOf([&] { bsp::parseEntities(token, "big.ent"); });
    EXPECT_NE(e.find("big.ent: line 1: expected '{' to start an entity, found \"xxxx"), std::string::npos)
        << e.substr(0, 200);
    EXPECT_NE(e.find("(10485760 bytes)"), std::string::npos) << e.substr(0, 200);
    EXPECT_LT(e.size(), 200u);
    const std::string key = "{ " + token + " }";
    const std::string k = errorOf([&] { bsp::parseEntities(key, "big.ent"); });
    EXPECT_NE(k.find("has no value"), std::string::npos) << k.substr(0, 200);
    EXPECT_LT(k.size(), 200u);
}

// --- map_file.cpp -------------------------------------------------------------------------------------

TEST(MapNumbers, NanAndOverflowAreNotNumbers) {
    const auto nanMap = q3rel::readBytes(regression("map", "nan_plane_point.map"));
    const std::string nan =
        errorOf([&] { bsp::parseMap(std::string(nanMap.begin(), nanMap.end()), "nan.map"); });
    EXPECT_NE(nan.find("nan.map: line 4: expected a number (plane point), found \"nan\""), std::string::npos)
        << nan;
    const auto beyond = q3rel::readBytes(regression("map", "patch_point_beyond_float.map"));
    const std::string b = errorOf([&] { bsp::parseMap(std::string(beyond.begin(), beyond.end()), "p.map"); });
    EXPECT_NE(b.find("p.map: line 9: number out of range (patch control point): 1e+300"), std::string::npos)
        << b;
    const auto plane = q3rel::readBytes(regression("map", "brushdef3_plane_overflow.map"));
    const std::string p = errorOf([&] { bsp::parseMap(std::string(plane.begin(), plane.end()), "d3.map"); });
    EXPECT_NE(p.find("d3.map: line 6: brushDef3 plane is out of range"), std::string::npos) << p;
}

TEST(MapErrors, TenMegabyteTokenGivesAShortMessageQuickly) {
    std::string text = "{\n\"classname\" \"worldspawn\"\n}\n" + std::string(10 << 20, 'q');
    const std::string e = errorOf([&] { bsp::parseMap(text, "huge.map"); });
    EXPECT_NE(e.find("huge.map: line 4: expected '{' to start an entity, found \"qqqq"), std::string::npos)
        << e.substr(0, 200);
    EXPECT_LT(e.size(), 200u);
}

TEST(MapMemory, PatchMemoryFollowsTheInputNotTheHeader) {
    // A 1023×1023 header (1M points) followed by nothing: an error, without reserving the million points.
    const long before = peakRssKiB();
    const std::string e = errorOf([] {
        bsp::parseMap("{\n\"classname\" \"worldspawn\"\n{\npatchDef2\n{\nbase/c\n( 1023 1023 0 0 0 )\n(\n",
                      "p.map");
    });
    EXPECT_NE(e.find("p.map: line 9: expected '(', found end of file"), std::string::npos) << e;
    EXPECT_LT(peakRssKiB() - before, 8 * 1024);
}

// --- srf.cpp ------------------------------------------------------------------------------------------

TEST(SrfNumbers, NonFiniteValuesAreErrors) {
    const std::string nan = errorOf([] { bsp::parseSrf("default\n{\n\tlongestCurve nan\n}\n", "a.srf"); });
    EXPECT_NE(nan.find("a.srf: line 3: bad number for longestCurve: \"nan\""), std::string::npos) << nan;
    const std::string inf =
        errorOf([] { bsp::parseSrf("default\n{\n\tambientColor ( inf 0 0 )\n}\n", "a.srf"); });
    EXPECT_NE(inf.find("bad number for ambientColor: \"inf\""), std::string::npos) << inf;
}

TEST(SrfMemory, SurfaceNumbersAreBounded) {
    // The last accepted number costs 2^18 records; one past the bound is an error, not 4M records.
    const bsp::SrfFile srf = bsp::parseSrf("262143\n{\n}\n", "a.srf");
    EXPECT_EQ(srf.surfaces.size(), 262144u);
    const std::string e = errorOf([] { bsp::parseSrf("262144\n{\n}\n", "a.srf"); });
    EXPECT_NE(e.find("a.srf: line 1: surface number 262144 out of range"), std::string::npos) << e;
}

// --- shader_script.cpp --------------------------------------------------------------------------------

TEST(ShaderNumbers, NonFiniteValuesReadAsZeroAndHugeCountsSaturate) {
    bsp::ShaderLibrary library;
    library.addScript(
        "textures/x/a\n{\n\tq3map_surfacelight nan\n\tq3map_sunExt inf 1 1 100 0 45 nan 1e30\n"
        "\tq3map_skylight 100 -1e30\n\tq3map_lightmapSampleSize 3e9\n\tq3map_backsplash inf 1e39\n}\n",
        "scripts/x.shader");
    const bsp::ShaderDef* a = library.find("textures/x/a");
    ASSERT_NE(a, nullptr);
    EXPECT_EQ(a->surfaceLight, 0.0f);
    ASSERT_EQ(a->suns.size(), 1u);
    EXPECT_EQ(a->suns[0].color, glm::vec3(0.0f, 1.0f, 1.0f)); // inf reads as 0, then normalised
    EXPECT_EQ(a->suns[0].deviance, 0.0f);                     // "nan" is not a number: default
    EXPECT_EQ(a->suns[0].samples, std::numeric_limits<int>::max());
    ASSERT_TRUE(a->skyLight);
    EXPECT_EQ(a->skyLight->iterations, std::numeric_limits<int>::min());
    EXPECT_EQ(a->lightmapSampleSize, std::numeric_limits<int>::max());
    EXPECT_EQ(a->backsplashFraction, 0.0f);
    EXPECT_EQ(a->backsplashDistance, 0.0f);
}

TEST(ShaderErrors, LongNamesAreCutInMessages) {
    bsp::ShaderLibrary library;
    library.addScript(std::string(1 << 20, 'n') + "\n{\n\tq3map_sun 1 1\n", "scripts/x.shader");
    ASSERT_FALSE(library.errors().empty());
    for (const bsp::ShaderParseError& e : library.errors()) {
        EXPECT_LT(e.message.size(), 300u) << e.message.substr(0, 300);
        EXPECT_NE(e.message.find("(1048576 bytes)"), std::string::npos) << e.message.substr(0, 300);
    }
}

// --- filesystem.cpp -----------------------------------------------------------------------------------

TEST(Pk3Memory, AMemberThatClaimsTooMuchIsReadByWhatIsThere) {
    const fs::path game = q3test::tempDir("pk3claims") / "baseq3";
    fs::create_directories(game);
    fs::copy_file(regression("pk3", "member_claims_200mb.pk3"), game / "claims.pk3");
    const bsp::FileSystem files(bsp::FileSystemOptions{{game.parent_path().string()}, "baseq3", ""});
    ASSERT_TRUE(files.exists("scripts/a.shader"));
    const long before = peakRssKiB();
    const std::string e = errorOf([&] { files.read("scripts/a.shader"); });
    EXPECT_NE(e.find("claims.pk3:scripts/a.shader: "), std::string::npos) << e;
    EXPECT_LT(peakRssKiB() - before, 64 * 1024) << "the claimed 200 MB were allocated";
}

TEST(Pk3Errors, APk3ThatIsNotAZipNamesTheFile) {
    const fs::path game = q3test::tempDir("pk3notzip") / "baseq3";
    q3rel::writeText(game / "zzz.pk3", "this is not a zip archive\n");
    const std::string e = errorOf([&] {
        bsp::FileSystem(bsp::FileSystemOptions{{game.parent_path().string()}, "baseq3", ""});
    });
    EXPECT_NE(e.find("zzz.pk3: cannot open as a pk3 (zip) archive: "), std::string::npos) << e;
}

// --- image.cpp ----------------------------------------------------------------------------------------

std::vector<uint8_t> tgaHeader(int width, int height) {
    std::vector<uint8_t> b(18, 0);
    b[2] = 2; // uncompressed true colour
    b[12] = uint8_t(width & 0xFF);
    b[13] = uint8_t(width >> 8);
    b[14] = uint8_t(height & 0xFF);
    b[15] = uint8_t(height >> 8);
    b[16] = 24;
    return b;
}

TEST(ImageLimits, HugeDeclaredSizesAreRefusedBeforeDecoding) {
    const long before = peakRssKiB();
    const std::string tga = errorOf([] { bsp::decodeImage(tgaHeader(65535, 65535), "big.tga"); });
    EXPECT_NE(tga.find("big.tga: not a decodable image (too large: 65535x65535)"), std::string::npos) << tga;
    const auto png = q3rel::readBytes(regression("image", "png_chunk_length_2gib.bin"));
    const std::string p = errorOf([&] { bsp::decodeImage(std::span(png).subspan(1), "chunk.png"); });
    EXPECT_NE(p.find("chunk.png: not a decodable image ("), std::string::npos) << p;
    const auto overflow = q3rel::readBytes(regression("image", "png_size_product_overflow.bin"));
    const std::string o = errorOf([&] { bsp::decodeImage(std::span(overflow).subspan(1), "wide.png"); });
    EXPECT_NE(o.find("wide.png: not a decodable image ("), std::string::npos) << o;
    EXPECT_LT(peakRssKiB() - before, 64 * 1024);
}

TEST(ImageFormats, TheReaderFollowsTheContentNotTheName) {
    // Real packs have JPEGs named .tga: the bytes decide.
    const std::vector<uint8_t> jpeg = q3test::readOpenArena("gfx/2d/backtile.jpg");
    ASSERT_FALSE(jpeg.empty());
    const bsp::Image asTga = bsp::decodeImage(jpeg, "textures/x/backtile.tga");
    const bsp::Image asJpg = bsp::decodeImage(jpeg, "textures/x/backtile.jpg");
    EXPECT_GT(asTga.width, 0);
    EXPECT_EQ(asTga.width, asJpg.width);
    EXPECT_EQ(asTga.rgba, asJpg.rgba);
    // Formats q3light does not read are not handed to other OpenImageIO readers.
    const std::string e = errorOf([] {
        const std::vector<uint8_t> tiff = {'I', 'I', '*', 0, 8, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
        bsp::decodeImage(tiff, "x.tif");
    });
    EXPECT_NE(e.find("x.tif: not a decodable image ("), std::string::npos) << e;
}

// --- bsp.cpp (not owned here; see docs/reliability.md, Findings) -----------------------------------------

// Found by fuzz_bsp: (numClusters + 7) / 8 overflows int when numClusters is near INT_MAX. The error is
// right in an ordinary build (the overflow happens to wrap); under UBSan (scripts/sanitize.sh) it aborts.
TEST(ReliabilityBspFindings, VisibilityClusterCountNearIntMax) {
    const auto bytes = q3rel::readBytes(regression("bsp", "visibility_cluster_count_overflow.bin"));
    const std::string e = errorOf([&] { bsp::parseBsp(bytes, "vis.bsp"); });
    EXPECT_NE(e.find("vis.bsp: visibility lump: "), std::string::npos) << e;
}

// Found by fuzz_bsp: a visibility lump holding 0 clusters with clusterBytes 144 was not written back by
// serializeBsp (it wrote the lump only when numClusters > 0 or bits existed). Fixed (Visibility::present).
TEST(ReliabilityBspFindings, EmptyVisibilityHeaderIsWrittenBack) {
    const auto bytes = q3rel::readBytes(regression("bsp", "empty_visibility_header_dropped.bin"));
    const bsp::Bsp parsed = bsp::parseBsp(bytes, "vis.bsp");
    const bsp::Bsp again = bsp::parseBsp(bsp::serializeBsp(parsed), "vis.bsp (rewritten)");
    EXPECT_EQ(again.visibility.numClusters, parsed.visibility.numClusters);
    EXPECT_EQ(again.visibility.clusterBytes, parsed.visibility.clusterBytes);
}

} // namespace
