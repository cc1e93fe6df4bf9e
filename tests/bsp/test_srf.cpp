// The surface extra file (.srf) the BSP stage writes beside each analytic test map.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "bsp/error.h"
#include "bsp/srf.h"
#include "tests/support/test_support.h"

namespace {

std::string mapsFolder() {
    return q3test::testMapsBase() + "/baseq3/maps/";
}

std::string errorOf(std::string_view text) {
    try {
        bsp::parseSrf(text, "test.srf");
    } catch (const bsp::FormatError& e) {
        return e.what();
    }
    return "";
}

TEST(Srf, EveryTestMapAgreesWithItsBsp) {
    int maps = 0;
    for (const auto& entry : std::filesystem::directory_iterator(mapsFolder())) {
        if (entry.path().extension() != ".srf") continue;
        ++maps;
        const std::string srfPath = entry.path().string();
        const std::optional<bsp::SrfFile> srf = bsp::readSrfIfPresent(srfPath);
        ASSERT_TRUE(srf.has_value()) << srfPath;
        std::filesystem::path bspPath = entry.path();
        bspPath.replace_extension(".bsp");
        const bsp::Bsp b = bsp::readBsp(bspPath.string());

        // One block per BSP surface, each naming that surface's shader.
        ASSERT_EQ(srf->surfaces.size(), b.surfaces.size()) << srfPath;
        for (size_t i = 0; i < b.surfaces.size(); ++i)
            EXPECT_EQ(srf->resolved(int(i)).shader, b.shaderName(int(i))) << srfPath << " surface " << i;

        // The default block of every file (read from the files): castShadows 1, receiveShadows 1,
        // sampleSize 16, ambientColor ( 0 0 0 ), longestCurve 0.
        EXPECT_EQ(srf->defaults.castShadows, true);
        EXPECT_EQ(srf->defaults.receiveShadows, true);
        EXPECT_EQ(srf->defaults.sampleSize, 16);
        EXPECT_EQ(srf->defaults.ambientColor, glm::vec3(0.0f));
        EXPECT_EQ(srf->defaults.longestCurve, 0.0f);
        EXPECT_TRUE(srf->defaults.shader.empty());
    }
    EXPECT_EQ(maps, 14); // with styles (light styles)
}

TEST(Srf, SunMapValues) {
    // From maps/sun.srf: surface 0 is gray50 with lightmapAxis ( 0 1 0 ); surface 5 is the sky with
    // sampleSize 0 and no lightmapAxis.
    const auto srf = bsp::readSrfIfPresent(mapsFolder() + "sun.srf");
    ASSERT_TRUE(srf.has_value());
    ASSERT_EQ(srf->surfaces.size(), 6u);
    const bsp::SurfaceExtra sky = srf->resolved(5);
    EXPECT_EQ(sky.shader, "textures/q3light_test/sky");
    EXPECT_EQ(sky.sampleSize, 0);
    EXPECT_FALSE(sky.lightmapAxis.has_value());
    EXPECT_EQ(sky.castShadows, true); // from the defaults
    const bsp::SurfaceExtra floor = srf->resolved(4);
    EXPECT_EQ(floor.sampleSize, 16);
    ASSERT_TRUE(floor.lightmapAxis.has_value());
    EXPECT_EQ(*floor.lightmapAxis, glm::vec3(-1.0f, 0.0f, 0.0f));
    // Beyond the listed surfaces: the defaults.
    EXPECT_EQ(srf->resolved(99).sampleSize, 16);
    EXPECT_EQ(srf->resolved(-1).sampleSize, 16);
}

TEST(Srf, GapsAndAllKeys) {
    const auto srf = bsp::parseSrf(R"(default
{
	castShadows 0
	sampleSize 8
}

3 // a comment
{
	shader textures/x/y
	parent 1
	entity 2
	receiveShadows 0
	recvShadows 5
	longestCurve 12.5
	ambientColor ( 0.1 0.2 0.3 )
	someFutureKey 1 2 3
}
)",
                                   "gaps.srf");
    ASSERT_EQ(srf.surfaces.size(), 4u);
    const auto missing = srf.resolved(1);
    EXPECT_EQ(missing.castShadows, false);
    EXPECT_EQ(missing.sampleSize, 8);
    EXPECT_TRUE(missing.shader.empty());
    const auto s = srf.resolved(3);
    EXPECT_EQ(s.shader, "textures/x/y");
    EXPECT_EQ(s.parentSurfaceNum, 1);
    EXPECT_EQ(s.entityNum, 2);
    EXPECT_EQ(s.receiveShadows, false);
    EXPECT_EQ(s.recvShadows, 5);
    EXPECT_EQ(s.longestCurve, 12.5f);
    EXPECT_EQ(s.ambientColor, glm::vec3(0.1f, 0.2f, 0.3f));
    EXPECT_EQ(s.castShadows, false);
}

TEST(Srf, ErrorsNameFileAndLine) {
    EXPECT_EQ(errorOf("default\n{\n\tsampleSize x\n}\n"),
              "test.srf: line 3: bad number for sampleSize: \"x\"");
    std::string e = errorOf("0\n{\n\tshader a\n");
    EXPECT_NE(e.find("test.srf: line 4: unexpected end of file"), std::string::npos) << e;
    e = errorOf("0\n{\n\tlightmapAxis ( 1 0 )\n}\n");
    EXPECT_NE(e.find("test.srf: line 3: bad number for lightmapAxis"), std::string::npos) << e;
    e = errorOf("-4\n{\n}\n");
    EXPECT_NE(e.find("test.srf: line 1: surface number -4 out of range"), std::string::npos) << e;
    e = errorOf("99999999999\n{\n}\n");
    EXPECT_NE(e.find("test.srf: line 1: expected a surface number"), std::string::npos) << e;
    e = errorOf("0\nshader x\n");
    EXPECT_NE(e.find("test.srf: line 2: expected '{'"), std::string::npos) << e;
    EXPECT_FALSE(bsp::readSrfIfPresent(mapsFolder() + "does_not_exist.srf").has_value());
}

TEST(Srf, TruncatedFilesNeverCrash) {
    std::ifstream in(mapsFolder() + "stress_tiny.srf", std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(text.size(), 1000u);
    int errors = 0;
    for (size_t length = 0; length < text.size(); length += 7) {
        try {
            bsp::parseSrf(std::string_view(text).substr(0, length), "cut.srf");
        } catch (const bsp::FormatError& e) {
            ++errors;
            EXPECT_EQ(std::string(e.what()).rfind("cut.srf: line ", 0), 0u) << e.what();
        }
    }
    EXPECT_GT(errors, int(text.size() / 7 / 2));
}

// The lexer rules of .srf files (bsp/lexer.h): no quotes, and a NUL ends the text except in a comment.
TEST(Srf, LexerRules) {
    using namespace std::string_literals;
    const bsp::SrfFile srf =
        bsp::parseSrf("// note \0 here\n0 { shader \"a\" }\0 1 { shader b }"s, "test.srf");
    ASSERT_EQ(srf.surfaces.size(), 1u);
    EXPECT_EQ(srf.surfaces[0].shader, "\"a\"");
}

} // namespace
