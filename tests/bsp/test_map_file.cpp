// The .map parser: the 13 OACMP sources shipped in z_oacmp-volume1-v3.pk3, the analytic test maps, and
// each primitive syntax in small hand-written maps.
#include <chrono>
#include <cmath>
#include <set>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "bsp/error.h"
#include "bsp/map_file.h"
#include "tests/support/test_support.h"

namespace {

std::string errorOf(std::string_view text) {
    try {
        bsp::parseMap(text, "test.map");
    } catch (const bsp::FormatError& e) {
        return e.what();
    }
    return "";
}

// The outward normal the plane-triple convention gives: (p0 - p1) × (p2 - p1).
glm::dvec3 sideNormal(const bsp::MapBrushSide& side) {
    return glm::normalize(glm::cross(side.points[0] - side.points[1], side.points[2] - side.points[1]));
}

std::string text(const std::vector<uint8_t>& bytes) {
    return std::string(bytes.begin(), bytes.end());
}

TEST(MapFile, AllOacmpSources) {
    // Taken with unzip -p z_oacmp-volume1-v3.pk3 sources/maps/X.map and, per map:
    //   entities: grep -c '^"classname"' (equal to the count of top-level '{' lines found with awk)
    //   lights:   grep -ci '^"classname" "light'
    //   primitives: grep -c '^// brush' (equal to awk's count of '{' lines at depth 1), patches: grep -c
    //   patchDef2
    struct Expected {
        const char* map;
        size_t entities, lights, primitives, patches;
    };
    const Expected expected[] = {
        {"oacmpctf1", 208, 34, 447, 109},     {"oacmpctf2", 298, 45, 1957, 0},
        {"oacmpctf3", 2277, 1916, 2667, 300}, {"oacmpdm1", 382, 248, 2343, 731},
        {"oacmpdm2", 1369, 1237, 973, 189},   {"oacmpdm3", 1607, 1388, 1515, 207},
        {"oacmpdm4", 228, 86, 1035, 85},      {"oacmpdm5", 330, 224, 608, 25},
        {"oacmpdm6", 302, 161, 1544, 481},    {"oacmpdm7", 457, 56, 1366, 104},
        {"oacmpdm8", 182, 90, 532, 249},      {"oacmpdm9", 998, 891, 2307, 56},
        {"oacmpdm10", 555, 114, 1816, 124},
    };
    ASSERT_EQ(std::size(expected), q3test::oacmpMaps().size());
    for (const Expected& x : expected) {
        const std::string path = std::string("sources/maps/") + x.map + ".map";
        const std::string source = text(q3test::readOpenArena(path));
        ASSERT_FALSE(source.empty()) << path;
        const auto start = std::chrono::steady_clock::now();
        const bsp::MapFile map = bsp::parseMap(source, path);
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::printf("%-10s %8zu bytes parsed in %.3f s\n", x.map, source.size(), seconds);

        EXPECT_EQ(map.entities.size(), x.entities) << path;
        EXPECT_EQ(map.lights().size(), x.lights) << path;
        size_t brushes = 0, patches = 0;
        for (const auto& e : map.entities) {
            brushes += e.brushes.size();
            patches += e.patches.size();
            for (const auto& brush : e.brushes) {
                EXPECT_GE(brush.sides.size(), 4u) << path << " line " << brush.line;
                for (const auto& side : brush.sides) {
                    EXPECT_FALSE(side.texture.empty());
                    // Quake 3 format: shift s/t, rotation, scale s/t and the three flag numbers.
                    EXPECT_EQ(side.texParams.size(), 8u) << path << " line " << brush.line;
                }
            }
            for (const auto& patch : e.patches) {
                EXPECT_EQ(patch.xyz.size(), size_t(patch.width) * patch.height);
                EXPECT_EQ(patch.st.size(), patch.xyz.size() * 2);
            }
        }
        EXPECT_EQ(brushes + patches, x.primitives) << path;
        EXPECT_EQ(patches, x.patches) << path;
        ASSERT_NE(map.worldspawn(), nullptr) << path;
        EXPECT_EQ(map.worldspawn(), &map.entities[0]) << path;
    }
}

TEST(MapFile, Oacmpdm8Details) {
    const bsp::MapFile map =
        bsp::parseMap(text(q3test::readOpenArena("sources/maps/oacmpdm8.map")), "oacmpdm8.map");
    const bsp::MapEntity& world = *map.worldspawn();
    EXPECT_EQ(world.entity.get("message"), "Subdivision");
    EXPECT_EQ(world.entity.get("music"), "music/OA01.ogg");
    // The first side of brush 0, whose "{" is on line 8 of the file.
    const bsp::MapBrushSide& side = world.brushes.at(0).sides.at(0);
    EXPECT_EQ(world.brushes[0].line, 8);
    EXPECT_EQ(side.points[0], glm::dvec3(1289, 529.5, 17.25));
    EXPECT_EQ(side.points[2], glm::dvec3(-2022.75, 529.5, 17.25));
    EXPECT_EQ(side.texture, "stone/conc_strange_lighter");
    EXPECT_DOUBLE_EQ(side.texParams[0], 139.0769348145);
    EXPECT_DOUBLE_EQ(side.texParams[3], 0.4062499702);
    // Brush 3 is the first patch: 3×3, texture q3j/e8spacecrete; its third row starts at (-440 -809.5 -181).
    const bsp::MapPatch& patch = world.patches.at(0);
    EXPECT_EQ(patch.texture, "q3j/e8spacecrete");
    EXPECT_EQ(patch.width, 3);
    EXPECT_EQ(patch.height, 3);
    EXPECT_EQ(patch.xyz[patch.controlIndex(2, 0)], glm::vec3(-440.0f, -809.5f, -181.0f));
    EXPECT_EQ(patch.xyz[patch.controlIndex(2, 1)], glm::vec3(-440.0f, -393.5f, -181.0f));
    EXPECT_FLOAT_EQ(patch.st[patch.controlIndex(2, 1) * 2 + 1], 11.5f);
}

TEST(MapFile, AnalyticTestMaps) {
    // Entity counts: grep -c '^// entity' on each .map; lights: grep -c '"classname" "light'.
    struct Expected {
        const char* map;
        size_t entities, lights;
    };
    for (const Expected& x : {Expected{"pointlights", 7, 4}, Expected{"stress_huge", 3, 1},
                              Expected{"furnace", 2, 0}, Expected{"cornell", 2, 0}, Expected{"sun", 2, 0}}) {
        const std::string path = q3test::testMapsBase() + "/baseq3/maps/" + x.map + ".map";
        const bsp::MapFile map = bsp::readMap(path);
        EXPECT_EQ(map.entities.size(), x.entities) << path;
        EXPECT_EQ(map.lights().size(), x.lights) << path;
    }
    const bsp::MapFile map = bsp::readMap(q3test::testMapsBase() + "/baseq3/maps/pointlights.map");
    const auto lights = map.lights();
    ASSERT_EQ(lights.size(), 4u);
    EXPECT_EQ(*lights[1]->entity.getVec3("_color"), glm::vec3(1.0f, 0.5f, 0.2f));
    EXPECT_EQ(lights[2]->entity.getInt("spawnflags"), 1);
    EXPECT_EQ(lights[3]->entity.get("target"), "spot1");
}

TEST(MapFile, LightsAgreeWithTheBspEntityLump) {
    // oacmpdm4 and oacmpdm10 were compiled without stripping the light entities: the .map source and the
    // BSP's entity lump (parsed by the other parser) must hold the same lights.
    for (const std::string name : {"oacmpdm4", "oacmpdm10"}) {
        const bsp::MapFile map =
            bsp::parseMap(text(q3test::readOpenArena("sources/maps/" + name + ".map")), name + ".map");
        const bsp::Bsp b = bsp::parseBsp(q3test::readOpenArena("maps/" + name + ".bsp"), name + ".bsp");
        std::multiset<std::string> fromMap, fromBsp;
        for (const bsp::MapEntity* light : map.lights())
            fromMap.insert(light->entity.get("origin") + " " + light->entity.get("light"));
        for (const bsp::Entity& e : bsp::parseEntities(b.entities, name + ".bsp"))
            if (e.classname() == "light") fromBsp.insert(e.get("origin") + " " + e.get("light"));
        EXPECT_FALSE(fromMap.empty()) << name;
        EXPECT_EQ(fromMap, fromBsp) << name;
    }
}

TEST(MapFile, BrushDefAndBrushDef3) {
    const std::string source = R"(// entity 0
{
"classname" "worldspawn"
{
brushDef
{
( 0 0 64 ) ( 64 0 64 ) ( 0 64 64 ) ( ( 0.03125 0 0 ) ( 0 0.03125 0 ) ) common/caulk 134217728 0 0
( 0 0 0 ) ( 0 64 0 ) ( 64 0 0 ) ( ( 0.03125 0 0 ) ( 0 0.03125 0 ) ) base/floor
}
}
{
brushDef3
{
( 0 0 1 -604 ) ( ( 0.015625 0 255.9375 ) ( 0 0.015625 0 ) ) "textures/a/b" 0 0 0
( -1 0 0 128 ) ( ( 0.015625 0 0 ) ( 0 0.015625 1 ) ) "textures/a/c" 0 0 0
}
}
}
)";
    const bsp::MapFile map = bsp::parseMap(source, "test.map");
    ASSERT_EQ(map.entities.size(), 1u);
    const auto& brushes = map.entities[0].brushes;
    ASSERT_EQ(brushes.size(), 2u);
    EXPECT_EQ(brushes[0].kind, bsp::MapBrush::Kind::BrushDef);
    ASSERT_EQ(brushes[0].sides.size(), 2u);
    EXPECT_EQ(brushes[0].sides[0].texture, "common/caulk");
    EXPECT_EQ(brushes[0].sides[0].texParams,
              (std::vector<double>{0.03125, 0, 0, 0, 0.03125, 0, 134217728, 0, 0}));
    EXPECT_EQ(brushes[0].sides[1].texParams.size(), 6u); // flags are optional
    EXPECT_EQ(brushes[0].line, 4);

    EXPECT_EQ(brushes[1].kind, bsp::MapBrush::Kind::BrushDef3);
    ASSERT_EQ(brushes[1].sides.size(), 2u);
    EXPECT_EQ(brushes[1].sides[0].texture, "textures/a/b");
    // z = 604 with the normal +z; x = -128 with the normal -x.
    for (const auto& p : brushes[1].sides[0].points)
        EXPECT_NEAR(p.z, 604.0, 1e-9);
    EXPECT_NEAR(glm::distance(sideNormal(brushes[1].sides[0]), glm::dvec3(0, 0, 1)), 0.0, 1e-12);
    for (const auto& p : brushes[1].sides[1].points)
        EXPECT_NEAR(p.x, 128.0, 1e-9);
    EXPECT_NEAR(glm::distance(sideNormal(brushes[1].sides[1]), glm::dvec3(-1, 0, 0)), 0.0, 1e-12);
}

TEST(MapFile, PlaneTripleNormalsPointOutOfTheBrush) {
    // brush 0 of pointlights.map: the floor slab from z=-16 to z=0, x,y in [-528, 528].
    const bsp::MapFile map = bsp::readMap(q3test::testMapsBase() + "/baseq3/maps/pointlights.map");
    const auto& brush = map.worldspawn()->brushes.at(0);
    ASSERT_EQ(brush.sides.size(), 6u);
    const glm::dvec3 centre(0, 0, -8);
    for (const auto& side : brush.sides) {
        const glm::dvec3 n = sideNormal(side);
        EXPECT_GT(glm::dot(n, side.points[0] - centre), 0.0) << side.texture;
    }
    EXPECT_EQ(brush.sides[4].texture, "q3light_test/gray50"); // the top face
    EXPECT_NEAR(glm::distance(sideNormal(brush.sides[4]), glm::dvec3(0, 0, 1)), 0.0, 1e-12);
}

TEST(MapFile, ErrorsNameFileAndLine) {
    EXPECT_EQ(errorOf("{\n\"classname\" \"worldspawn\n}\n"), "test.map: line 2: unterminated quoted string");
    std::string e =
        errorOf("{\n\"classname\" \"worldspawn\"\n{\n( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) tex 0 0 0 0.5\n}\n}\n");
    EXPECT_NE(e.find("test.map: line 5: expected a number"), std::string::npos) << e;
    e = errorOf("{\n\"classname\" \"worldspawn\"\n{\n( 0 0 0 ) ( 1 0 ) ( 0 1 0 ) tex 0 0 0 0.5 0.5\n}\n}\n");
    EXPECT_NE(e.find("test.map: line 4: expected a number"), std::string::npos) << e;
    e = errorOf("{\n\"classname\" \"worldspawn\"\n{\n( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) tex 0 0 0 0.5 0.5\n");
    EXPECT_NE(e.find("test.map: line 3: unterminated brush"), std::string::npos) << e;
    e = errorOf("{\n\"classname\" \"worldspawn\"\n");
    EXPECT_NE(e.find("test.map: line 1: unterminated entity"), std::string::npos) << e;
    e = errorOf("{\n{\npatchDef2\n{\ntex\n( 4 3 0 0 0 )\n(\n)\n}\n}\n}\n");
    EXPECT_NE(e.find("test.map: line 6: bad patch size 4 x 3"), std::string::npos) << e;
    e = errorOf("{\n{\npatchDef2\n{\ntex\n( 3 3 0 0 0 )\n(\n( ( 0 0 0 0 0 ) ( 0 0 0 0 0 ) )\n)\n}\n}\n}\n");
    EXPECT_NE(e.find("test.map: line 8: expected '('"), std::string::npos) << e;
    e = errorOf("\"key\" \"value\"\n");
    EXPECT_NE(e.find("test.map: line 1: expected '{'"), std::string::npos) << e;
    EXPECT_THROW(bsp::readMap("/nonexistent/x.map"), bsp::FormatError);
}

TEST(MapFile, TruncatedSourcesNeverCrash) {
    // Every prefix of a real map either parses or throws FormatError; nothing reads past the text.
    const std::string source = text(q3test::readOpenArena("sources/maps/oacmpdm8.map")).substr(0, 60000);
    int errors = 0;
    for (size_t length = 0; length < source.size(); length += 397) {
        try {
            bsp::parseMap(std::string_view(source).substr(0, length), "prefix.map");
        } catch (const bsp::FormatError& e) {
            ++errors;
            EXPECT_EQ(std::string(e.what()).rfind("prefix.map: line ", 0), 0u) << e.what();
        }
    }
    EXPECT_GT(errors, 100);
}

// The lexer rules of .map sources (bsp/lexer.h): braces and quotes inside a word are text, a NUL is an
// ordinary character, and the next token is read as soon as one is taken, so an unterminated quote is
// reported even after a token that is wrong itself.
TEST(MapFile, LexerRules) {
    using namespace std::string_literals;
    const bsp::MapFile map = bsp::parseMap("{\nclass{name} a\"b\0c\n}\n"s, "test.map");
    ASSERT_EQ(map.entities.size(), 1u);
    EXPECT_EQ(map.entities[0].entity.pairs,
              (std::vector<std::pair<std::string, std::string>>{{"class{name}", "a\"b\0c"s}}));
    EXPECT_EQ(errorOf("{\n\"classname\" \"worldspawn\"\n}\njunk \"open\n"),
              "test.map: line 4: unterminated quoted string");
}

} // namespace
