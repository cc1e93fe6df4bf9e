// The entity lump parser: syntax, errors with line numbers, typed accessors, and the real lumps of the
// OpenArena maps.
#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "bsp/entities.h"
#include "bsp/error.h"
#include "tests/support/test_support.h"

namespace {

std::string errorOf(std::string_view text) {
    try {
        bsp::parseEntities(text, "test.ent");
    } catch (const bsp::FormatError& e) {
        return e.what();
    }
    return "";
}

TEST(Entities, KeepsOrderAndDuplicates) {
    const auto entities = bsp::parseEntities("{\n\"classname\" \"worldspawn\"\n\"b\" \"1\"\n\"a\" \"2\"\n"
                                             "\"b\" \"3\"\n}\n{\n\"classname\" \"light\"\n}\n",
                                             "test.ent");
    ASSERT_EQ(entities.size(), 2u);
    const auto& pairs = entities[0].pairs;
    ASSERT_EQ(pairs.size(), 4u);
    EXPECT_EQ(pairs[1], (std::pair<std::string, std::string>{"b", "1"}));
    EXPECT_EQ(pairs[2], (std::pair<std::string, std::string>{"a", "2"}));
    EXPECT_EQ(pairs[3], (std::pair<std::string, std::string>{"b", "3"}));
    EXPECT_EQ(entities[0].get("b"), "1"); // the first of duplicates
    EXPECT_EQ(entities[1].classname(), "light");
}

TEST(Entities, CommentsNulAndEmptyValues) {
    const std::string text =
        std::string("// header comment\n{\n\"k\" \"\" // trailing\n\"url\" \"http://x\"\n}\n") + '\0' +
        "garbage after the NUL {";
    const auto entities = bsp::parseEntities(text, "test.ent");
    ASSERT_EQ(entities.size(), 1u);
    EXPECT_EQ(entities[0].get("k", "fallback"), "");
    EXPECT_TRUE(entities[0].has("k"));
    EXPECT_EQ(entities[0].get("url"), "http://x"); // "//" inside quotes is not a comment
    EXPECT_TRUE(bsp::parseEntities("", "empty").empty());
    EXPECT_TRUE(bsp::parseEntities(std::string("\n\0", 2), "nul").empty());
}

TEST(Entities, ErrorsNameFileAndLine) {
    EXPECT_EQ(errorOf("{\n\"a\" \"b\"\n\"c\" \"unterminated\n}\n"),
              "test.ent: line 3: unterminated quoted string");
    const std::string missingBrace = errorOf("{\n\"a\" \"b\"\n}\n{\n\"c\" \"d\"\n");
    EXPECT_NE(missingBrace.find("test.ent: line 4:"), std::string::npos) << missingBrace;
    EXPECT_NE(missingBrace.find("unterminated entity"), std::string::npos) << missingBrace;
    const std::string noValue = errorOf("{\n\"a\"\n}\n");
    EXPECT_NE(noValue.find("line 2: key \"a\" has no value"), std::string::npos) << noValue;
    const std::string stray = errorOf("\"a\" \"b\"\n");
    EXPECT_NE(stray.find("line 1: expected '{'"), std::string::npos) << stray;
    const std::string nested = errorOf("{\n{\n");
    EXPECT_NE(nested.find("line 2: unexpected '{'"), std::string::npos) << nested;
}

TEST(Entities, TypedAccessors) {
    bsp::Entity e;
    e.pairs = {{"Light", "300"},         {"origin", "1 -2.5 3e2"}, {"_color", "255 128 0"},
               {"_color2", "1 0.5 0.2"}, {"spawnflags", "1.7"},    {"bad", "abc"},
               {"short", "1 2"}};
    EXPECT_EQ(e.getFloat("light"), 300.0f); // keys are case-insensitive
    EXPECT_EQ(e.getInt("LIGHT"), 300);
    EXPECT_EQ(e.getInt("spawnflags"), 1); // atoi semantics
    EXPECT_FALSE(e.getFloat("bad").has_value());
    EXPECT_FALSE(e.getFloat("missing").has_value());
    EXPECT_FALSE(e.getVec3("short").has_value());
    const auto origin = e.getVec3("origin");
    ASSERT_TRUE(origin.has_value());
    EXPECT_EQ(*origin, glm::vec3(1.0f, -2.5f, 300.0f));
    const auto color = e.getColor("_color");
    ASSERT_TRUE(color.has_value());
    EXPECT_NEAR(color->r, 1.0f, 1e-6f);
    EXPECT_NEAR(color->g, 128.0f / 255.0f, 1e-6f);
    EXPECT_EQ(*e.getColor("_color2"), glm::vec3(1.0f, 0.5f, 0.2f));

    e.set("LIGHT", "500");
    EXPECT_EQ(e.pairs[0].second, "500");
    e.set("new", "x");
    EXPECT_EQ(e.pairs.back(), (std::pair<std::string, std::string>{"new", "x"}));
    e.erase("new");
    EXPECT_FALSE(e.has("new"));
}

TEST(Entities, SerializeRoundTrip) {
    const std::string text =
        "{\n\"classname\" \"worldspawn\"\n\"message\" \"a b\"\n}\n{\n\"classname\" \"light\"\n}\n";
    const auto entities = bsp::parseEntities(text, "test.ent");
    EXPECT_EQ(bsp::serializeEntities(entities), text);
    EXPECT_EQ(bsp::findEntity(entities, "light"), 1);
    EXPECT_EQ(bsp::findEntity(entities, "WorldSpawn"), 0);
    EXPECT_EQ(bsp::findEntity(entities, "info_null"), -1);
}

TEST(Entities, RealLumpsOfOpenArenaMaps) {
    // Counts taken with a short script over the lump bytes (header offset/length at byte 8 of the BSP,
    // counting lines that start with '{' and "classname" "light…" lines), independent of this code.
    struct Expected {
        const char* map;
        size_t entities;
        size_t lights;
    };
    for (const Expected& x : {Expected{"oacmpdm8", 92, 0}, Expected{"oacmpdm10", 529, 114},
                              Expected{"oacmpdm4", 196, 86}, Expected{"oacmpctf3", 343, 0}}) {
        const std::string path = std::string("maps/") + x.map + ".bsp";
        const bsp::Bsp b = bsp::parseBsp(q3test::readOpenArena(path), path);
        ASSERT_FALSE(b.entities.empty());
        EXPECT_EQ(b.entities.back(), '\0') << path;
        const auto entities = bsp::parseEntities(b.entities, path);
        EXPECT_EQ(entities.size(), x.entities) << path;
        size_t lights = 0;
        for (const auto& e : entities)
            lights += e.classname().rfind("light", 0) == 0;
        EXPECT_EQ(lights, x.lights) << path;
        EXPECT_EQ(entities[0].classname(), "worldspawn") << path;
        // Written back in q3map2's layout plus the NUL, the lump is unchanged.
        EXPECT_EQ(bsp::serializeEntities(entities) + '\0', b.entities) << path;
    }
    const bsp::Bsp dm8 = bsp::parseBsp(q3test::readOpenArena("maps/oacmpdm8.bsp"), "oacmpdm8.bsp");
    const auto entities = bsp::parseEntities(dm8.entities, "oacmpdm8.bsp");
    EXPECT_EQ(entities[0].get("message"), "Subdivision");
    EXPECT_EQ(entities[1].classname(), "info_player_start");
    EXPECT_EQ(*entities[1].getVec3("origin"), glm::vec3(5.25f, 419.0f, 92.0f));
}

TEST(Entities, EveryOpenArenaLumpParses) {
    const auto maps = q3test::allOpenArenaBsps();
    // 113 BSPs in the pk3s, 85 distinct names (`unzip -Z1` of each pk3, lower-cased, sort -u).
    ASSERT_EQ(maps.size(), 85u);
    for (const std::string& path : maps) {
        const bsp::Bsp b = bsp::parseBsp(q3test::readOpenArena(path), path);
        const auto entities = bsp::parseEntities(b.entities, path);
        ASSERT_FALSE(entities.empty()) << path;
        EXPECT_GE(bsp::findEntity(entities, "worldspawn"), 0) << path;
    }
}

TEST(Entities, TruncatedLumpsNeverCrash) {
    const bsp::Bsp b = bsp::parseBsp(q3test::readOpenArena("maps/oacmpdm8.bsp"), "oacmpdm8.bsp");
    int errors = 0;
    for (size_t length = 0; length < b.entities.size(); length += 13) {
        try {
            bsp::parseEntities(std::string_view(b.entities).substr(0, length), "cut.ent");
        } catch (const bsp::FormatError& e) {
            ++errors;
            EXPECT_EQ(std::string(e.what()).rfind("cut.ent: line ", 0), 0u) << e.what();
        }
    }
    EXPECT_GT(errors, int(b.entities.size() / 13 / 2));
}

// The lexer rules of the entity text (bsp/lexer.h): a quote ends an unquoted word, a NUL ends the text
// even inside a quoted string, and a token is read only when the parser asks for it, so the error
// reported is the one of the first bad token.
TEST(Entities, LexerRules) {
    using namespace std::string_literals;
    const std::vector<bsp::Entity> glued = bsp::parseEntities("{ a\"b\"c\"d\" }", "test.ent");
    ASSERT_EQ(glued.size(), 1u);
    EXPECT_EQ(glued[0].pairs, (std::vector<std::pair<std::string, std::string>>{{"a", "b"}, {"c", "d"}}));
    EXPECT_EQ(errorOf("{ \"a\" \"b\0c\" }"s), "test.ent: line 1: unterminated quoted string");
    EXPECT_EQ(errorOf("{\n\"k\"\n}\n\"open"), "test.ent: line 2: key \"k\" has no value");
}

} // namespace
