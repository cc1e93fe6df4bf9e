// Shader scripts: the tokenizer and parser on small scripts, then every script in the OpenArena pk3s.
#include <gtest/gtest.h>

#include "bsp/filesystem.h"
#include "bsp/shader_script.h"
#include "tests/support/test_support.h"

namespace {

const bsp::ShaderLibrary& openArenaShaders() {
    static const bsp::ShaderLibrary library = bsp::ShaderLibrary::loadAll(q3test::openArena());
    return library;
}

TEST(ShaderScript, TokenizerAndStructure) {
    bsp::ShaderLibrary library;
    library.addScript(R"(// a comment
textures/Test/A
{
	qer_editorimage "textures/test/a editor.tga" // quoted, with a space
	/* a block comment
	   over lines */ surfaceparm NoLightmap
	Q3MAP_SURFACELIGHT 300
	{
		map $LIGHTMAP
		blendFunc GL_DST_COLOR GL_ZERO
	}
	{ map textures/test/a.tga rgbGen identity }
	{
		animMap 10 textures/test/f1.tga textures/test/f2.tga
	}
}
textures/test/b{
	q3map_lightimage textures/test/glow.jpg
}
)",
                      "scripts/test.shader");
    EXPECT_TRUE(library.errors().empty());
    ASSERT_EQ(library.size(), 2u);
    const bsp::ShaderDef* a = library.find("TEXTURES/test/a.tga"); // case- and extension-insensitive
    ASSERT_NE(a, nullptr);
    EXPECT_EQ(a->name, "textures/test/a");
    EXPECT_EQ(a->sourceFile, "scripts/test.shader");
    EXPECT_EQ(a->line, 2);
    EXPECT_EQ(a->editorImage, "textures/test/a editor.tga");
    EXPECT_TRUE(a->hasSurfaceParm("nolightmap"));
    EXPECT_EQ(a->surfaceParms, std::vector<std::string>{"nolightmap"});
    EXPECT_EQ(a->surfaceLight, 300.0f);
    ASSERT_EQ(a->directives.size(), 3u);
    EXPECT_EQ(a->directives[1].keyword, "surfaceparm");
    EXPECT_EQ(a->directives[1].line, 6);
    ASSERT_EQ(a->stages.size(), 3u);
    EXPECT_TRUE(a->stages[0].isLightmap());
    EXPECT_EQ(a->stages[0].blendFunc, "GL_DST_COLOR GL_ZERO");
    EXPECT_EQ(a->stages[1].map, "textures/test/a.tga");
    EXPECT_EQ(a->stages[2].map, "textures/test/f1.tga");
    EXPECT_TRUE(a->hasLightmapStage());
    EXPECT_EQ(a->colorImage(), "textures/test/a editor.tga");
    ASSERT_NE(a->find("Q3MAP_surfacelight"), nullptr);
    EXPECT_EQ(a->find("q3map_surfacelight")->args, std::vector<std::string>{"300"});

    const bsp::ShaderDef* b = library.find("textures/test/b");
    ASSERT_NE(b, nullptr);
    EXPECT_EQ(b->colorImage(), "textures/test/glow.jpg");
    EXPECT_FALSE(b->hasLightmapStage());
    EXPECT_EQ(library.find("textures/test/c"), nullptr);
}

TEST(ShaderScript, TypedLightFields) {
    bsp::ShaderLibrary library;
    library.addScript(R"(sky
{
	q3map_sun 0.5 1 0.25 200 45 60
	q3map_sunExt 2 2 1 100 90 30 3 8
	q3map_skylight 120 3
	q3map_lightRGB 1 0.5 0
	q3map_lightSubdivide 64
	q3map_backsplash 7 12
	q3map_bounceScale 1.5
	q3map_lightmapSampleSize 0.1
	q3map_shadeAngle 120
	q3map_vertexScale 0.5
	q3map_lightmapBrightness 2
	q3map_noVertexShadows
	q3map_noDirty
	q3map_noVertexLight
	cull disable
}
plain
{
	q3map_nonplanar	q3map_shadeangle 179
	q3map_lightmapSampleSize 8
	cull back
	{
		cull none
	}
}
)",
                      "scripts/sky.shader");
    EXPECT_TRUE(library.errors().empty());
    const bsp::ShaderDef* sky = library.find("sky");
    ASSERT_NE(sky, nullptr);
    ASSERT_EQ(sky->suns.size(), 2u);
    EXPECT_EQ(sky->suns[0].color, glm::vec3(0.5f, 1.0f, 0.25f));
    EXPECT_EQ(sky->suns[0].intensity, 200.0f);
    EXPECT_EQ(sky->suns[0].degrees, 45.0f);
    EXPECT_EQ(sky->suns[0].elevation, 60.0f);
    EXPECT_EQ(sky->suns[0].deviance, 0.0f);
    EXPECT_EQ(sky->suns[0].samples, 1);
    EXPECT_EQ(sky->suns[1].color, glm::vec3(1.0f, 1.0f, 0.5f)); // normalised to the largest channel
    EXPECT_EQ(sky->suns[1].deviance, 3.0f);
    EXPECT_EQ(sky->suns[1].samples, 8);
    ASSERT_TRUE(sky->skyLight.has_value());
    EXPECT_EQ(sky->skyLight->value, 120.0f);
    EXPECT_EQ(sky->skyLight->iterations, 3);
    EXPECT_EQ(sky->lightRGB, glm::vec3(1.0f, 0.5f, 0.0f));
    EXPECT_EQ(sky->lightSubdivide, 64.0f);
    EXPECT_FLOAT_EQ(*sky->backsplashFraction, 0.07f);
    EXPECT_EQ(sky->backsplashDistance, 12.0f);
    EXPECT_EQ(sky->bounceScale, 1.5f);
    EXPECT_EQ(sky->lightmapSampleSize, 0); // read with atoi, as q3map2 does
    EXPECT_EQ(sky->shadeAngle, 120.0f);
    EXPECT_EQ(sky->vertexScale, 0.5f);
    EXPECT_EQ(sky->lightmapBrightness, 2.0f);
    EXPECT_TRUE(sky->noVertexShadows);
    EXPECT_TRUE(sky->noDirty);
    EXPECT_TRUE(sky->noVertexLight);
    EXPECT_TRUE(sky->twoSided); // cull none / disable / twosided, as q3map2 reads them
    EXPECT_FALSE(sky->surfaceLight.has_value());

    // The rest of a directive's line belongs to it: q3map2 ignores a second keyword on the same line.
    const bsp::ShaderDef* plain = library.find("plain");
    ASSERT_NE(plain, nullptr);
    EXPECT_FALSE(plain->shadeAngle.has_value());
    EXPECT_EQ(plain->lightmapSampleSize, 8);
    EXPECT_FALSE(plain->noDirty);
    EXPECT_FALSE(plain->noVertexLight);
    EXPECT_FALSE(plain->twoSided); // cull back; a stage's cull is the renderer's, not q3map2's
    EXPECT_TRUE(plain->suns.empty());
}

TEST(ShaderScript, ErrorsAreRecordedAndParsingResumes) {
    bsp::ShaderLibrary library;
    library.addScript(
        "broken\n\tsurfaceparm nodraw\n}\ngood\n{\n\tq3map_surfacelight abc\n\tq3map_sun 1 1 1\n}\n"
        "{\n}\nlast\n{\n\tsurfaceparm sky\n",
        "scripts/broken.shader");
    const auto& errors = library.errors();
    ASSERT_EQ(errors.size(), 4u);
    for (const auto& e : errors)
        EXPECT_EQ(e.file, "scripts/broken.shader");
    EXPECT_EQ(errors[0].line, 1); // "broken" is not followed by '{'
    const bsp::ShaderDef* good = library.find("good");
    ASSERT_NE(good, nullptr);
    EXPECT_EQ(good->surfaceLight, 0.0f); // "abc" reads as 0, like atof
    bool tooFewSun = false, noName = false, unterminated = false;
    for (const auto& e : errors) {
        tooFewSun |= e.line == 7 && e.message.find("q3map_sun needs 6") != std::string::npos;
        noName |= e.line == 9 && e.message.find("without a shader name") != std::string::npos;
        unterminated |= e.line == 11 && e.message.find("unterminated shader last") != std::string::npos;
    }
    EXPECT_TRUE(tooFewSun);
    EXPECT_TRUE(noName);
    EXPECT_TRUE(unterminated);
    EXPECT_TRUE(good->suns.empty());
    ASSERT_NE(library.find("last"), nullptr);
    EXPECT_TRUE(library.find("last")->hasSurfaceParm("sky"));
}

TEST(ShaderScript, FirstDefinitionWins) {
    bsp::ShaderLibrary library;
    library.addScript("dup\n{\n\tq3map_surfacelight 1\n}\n", "scripts/a.shader");
    library.addScript("DUP\n{\n\tq3map_surfacelight 2\n}\n", "scripts/b.shader");
    ASSERT_EQ(library.size(), 1u);
    EXPECT_EQ(library.find("dup")->surfaceLight, 1.0f);
    EXPECT_EQ(library.find("dup")->sourceFile, "scripts/a.shader");
}

TEST(ShaderScript, EveryOpenArenaScriptParses) {
    const bsp::ShaderLibrary& library = openArenaShaders();
    for (const auto& e : library.errors())
        ADD_FAILURE() << e.file << ":" << e.line << ": " << e.message;
    EXPECT_TRUE(library.errors().empty());
    // Lower bound: distinct "textures/x/y" names alone on a line in the effective scripts (grep -iE
    // '^textures/[^ /]+/[^ ]+\s*$' over the 120 scripts the search order selects, sort -u).
    EXPECT_GE(library.size(), 1416u);
}

TEST(ShaderScript, OpenArenaSpotChecks) {
    const bsp::ShaderLibrary& library = openArenaShaders();

    // z_oacmp-volume1-v3.pk3 scripts/akom_sky.shader, line 21.
    const bsp::ShaderDef* sky = library.find("textures/akom_sky/akomsky2");
    ASSERT_NE(sky, nullptr);
    EXPECT_EQ(sky->sourceFile, "scripts/akom_sky.shader");
    EXPECT_EQ(sky->line, 21);
    EXPECT_EQ(sky->editorImage, "textures/akom_sky/akomsky2.tga");
    EXPECT_TRUE(sky->hasSurfaceParm("sky"));
    EXPECT_TRUE(sky->hasSurfaceParm("nolightmap"));
    EXPECT_EQ(sky->surfaceLight, 25.0f);
    EXPECT_EQ(sky->lightSubdivide, 256.0f);
    ASSERT_EQ(sky->suns.size(), 1u); // q3map_sun .9 .9 1 70 65 78
    EXPECT_FLOAT_EQ(sky->suns[0].color.r, 0.9f);
    EXPECT_FLOAT_EQ(sky->suns[0].color.b, 1.0f);
    EXPECT_EQ(sky->suns[0].intensity, 70.0f);
    EXPECT_EQ(sky->suns[0].degrees, 65.0f);
    EXPECT_EQ(sky->suns[0].elevation, 78.0f);
    ASSERT_EQ(sky->stages.size(), 1u);
    EXPECT_EQ(sky->stages[0].map, "textures/pulchr/pul1duelsky-a.jpg");
    EXPECT_EQ(sky->stages[0].blendFunc, "filter");

    // pak0.pk3 scripts/nki.shader: q3map_skylight 70 4, q3map_lightRGB 0.4 0.75 1,
    // q3map_sunExt 1 0.84 0.51 140 200 40 4 4 (the commented-out lines must not count).
    const bsp::ShaderDef* tropical = library.find("textures/nki_shaders/tropicalsky");
    ASSERT_NE(tropical, nullptr);
    ASSERT_TRUE(tropical->skyLight.has_value());
    EXPECT_EQ(tropical->skyLight->value, 70.0f);
    EXPECT_EQ(tropical->skyLight->iterations, 4);
    EXPECT_EQ(tropical->lightRGB, glm::vec3(0.4f, 0.75f, 1.0f));
    EXPECT_FALSE(tropical->lightSubdivide.has_value());
    EXPECT_FALSE(tropical->lightmapBrightness.has_value());
    ASSERT_EQ(tropical->suns.size(), 1u);
    EXPECT_FLOAT_EQ(tropical->suns[0].color.g, 0.84f);
    EXPECT_EQ(tropical->suns[0].intensity, 140.0f);
    EXPECT_EQ(tropical->suns[0].degrees, 200.0f);
    EXPECT_EQ(tropical->suns[0].elevation, 40.0f);
    EXPECT_EQ(tropical->suns[0].deviance, 4.0f);
    EXPECT_EQ(tropical->suns[0].samples, 4);

    // pak0.pk3 scripts/suction.shader, the first shader.
    const bsp::ShaderDef* red = library.find("textures/suction/light_solid_red");
    ASSERT_NE(red, nullptr);
    EXPECT_EQ(red->lightImage, "textures/suction/solid_red.jpg");
    EXPECT_EQ(red->colorImage(), "textures/suction/solid_red.jpg");
    EXPECT_EQ(red->surfaceLight, 1000.0f);
    EXPECT_FLOAT_EQ(*red->backsplashFraction, 1.0f);
    EXPECT_EQ(red->backsplashDistance, 32.0f);
    EXPECT_EQ(red->lightSubdivide, 32.0f);
    ASSERT_EQ(red->stages.size(), 1u);
    EXPECT_EQ(red->stages[0].blendFunc, "GL_ONE GL_ZERO");

    // textures/cosmo_floor/sand01: pak0's cosmoflash.shader has q3map_lightmapsamplesize 0.1 and
    // q3map_shadeangle 80, but pak6-patch088's am_cosmoflash.shader (sorted first, newer pk3) wins. Its
    // "q3map_nonplanar\r q3map_shadeangle 179" is one line to q3map2 ('\r' is not a line break).
    const bsp::ShaderDef* sand = library.find("textures/cosmo_floor/sand01");
    ASSERT_NE(sand, nullptr);
    EXPECT_EQ(sand->sourceFile, "scripts/am_cosmoflash.shader");
    EXPECT_EQ(sand->lightmapBrightness, 0.25f);
    EXPECT_EQ(sand->bounceScale, 2.0f);
    EXPECT_FALSE(sand->shadeAngle.has_value());
    EXPECT_FALSE(sand->lightmapSampleSize.has_value());
    EXPECT_EQ(sand->surfaceParms, (std::vector<std::string>{"nodamage", "nosteps", "dust"}));
    ASSERT_EQ(sand->stages.size(), 5u);
    EXPECT_EQ(sand->stages[0].map, "textures/proto2/concrete01dark.jpg");
    EXPECT_EQ(sand->stages[1].map, "textures/cosmo_floor/sand01.jpg");
    EXPECT_EQ(sand->stages[1].blendFunc, "GL_SRC_ALPHA GL_ONE_MINUS_SRC_ALPHA");
    EXPECT_TRUE(sand->stages[2].isLightmap());
    EXPECT_EQ(sand->stages[4].map, "textures/detail/d_sandy.tga");

    // pak0.pk3 scripts/clown2.shader line 166: "q3map_surfacelight textures/…tga" (reads as 0, as
    // atof does) and then "q3map_surfacelight 20": the last one counts.
    const bsp::ShaderDef* button = library.find("textures/gothic_button/timbutton");
    ASSERT_NE(button, nullptr);
    EXPECT_EQ(button->surfaceLight, 20.0f);
    EXPECT_EQ(button->lightImage, "textures/gothic_button/timbutton2.jpg");
}

// A stage's directives are read token by token, as the engine and q3map2 read them: several on one line
// are several directives. OpenArena's models.shader (pak6-patch088.pk3) writes its torch's lightmap stage so
// ("{\t\tmap $lightmap \t\tblendfunc filter\t\trgbGen identity\t}"); read as one "map" directive, the stage
// had no blend, and q3view drew the torch white over its texture.
TEST(ShaderScript, AStageLineMayHoldSeveralDirectives) {
    bsp::ShaderLibrary library;
    library.addScript("models/torch{\n{\n map models/torch.tga\n rgbGen identity\n}\n"
                      "{\t\tmap $lightmap \t\tblendfunc filter\t\trgbGen identity\t}\n}\n"
                      "textures/next\n{\n q3map_nonplanar q3map_shadeangle 179\n surfaceparm trans\n}\n",
                      "scripts/inline.shader");
    EXPECT_TRUE(library.errors().empty());
    const bsp::ShaderDef* torch = library.find("models/torch");
    ASSERT_NE(torch, nullptr);
    ASSERT_EQ(torch->stages.size(), 2u);
    const bsp::ShaderStage& lightmap = torch->stages[1];
    EXPECT_EQ(lightmap.map, "$lightmap");
    EXPECT_EQ(lightmap.blendFunc, "filter");
    ASSERT_EQ(lightmap.directives.size(), 3u);
    EXPECT_EQ(lightmap.directives[0].keyword, "map");
    EXPECT_EQ(lightmap.directives[0].args, std::vector<std::string>{"$lightmap"});
    EXPECT_EQ(lightmap.directives[2].keyword, "rgbgen");
    // Outside stages a directive still ends its line, as q3map2 reads a shader's body.
    const bsp::ShaderDef* next = library.find("textures/next");
    ASSERT_NE(next, nullptr);
    EXPECT_FALSE(next->shadeAngle.has_value());
    EXPECT_TRUE(next->hasSurfaceParm("trans"));
    // The OpenArena torch as shipped.
    const bsp::ShaderDef* shipped = openArenaShaders().find("models/mapobjects/cosmoflash/torch1");
    ASSERT_NE(shipped, nullptr);
    ASSERT_EQ(shipped->stages.size(), 2u);
    EXPECT_EQ(shipped->stages[1].blendFunc, "filter");
}

TEST(ShaderScript, AnalyticTestShaders) {
    const bsp::FileSystem fs(bsp::FileSystemOptions{{q3test::testMapsBase()}, "baseq3", ""});
    const bsp::ShaderLibrary library = bsp::ShaderLibrary::loadAll(fs);
    EXPECT_TRUE(library.errors().empty());
    // From /work/shared/README.md: emit_white is q3map_surfacelight 100, sky is q3map_sun 1 1 1 200 45 60.
    const bsp::ShaderDef* emit = library.find("textures/q3light_test/emit_white");
    ASSERT_NE(emit, nullptr);
    EXPECT_EQ(emit->surfaceLight, 100.0f);
    const bsp::ShaderDef* sky = library.find("textures/q3light_test/sky");
    ASSERT_NE(sky, nullptr);
    ASSERT_EQ(sky->suns.size(), 1u);
    EXPECT_EQ(sky->suns[0].intensity, 200.0f);
    EXPECT_EQ(sky->suns[0].degrees, 45.0f);
    EXPECT_EQ(sky->suns[0].elevation, 60.0f);
    EXPECT_TRUE(sky->hasSurfaceParm("sky"));
}

TEST(ShaderScript, TruncatedScriptsNeverCrash) {
    const std::vector<uint8_t> bytes = q3test::readOpenArena("scripts/akom_sky.shader");
    const std::string script(bytes.begin(), bytes.end());
    size_t withErrors = 0;
    for (size_t length = 0; length < script.size(); length += 37) {
        bsp::ShaderLibrary library;
        library.addScript(std::string_view(script).substr(0, length), "scripts/cut.shader");
        for (const auto& e : library.errors())
            EXPECT_EQ(e.file, "scripts/cut.shader");
        withErrors += !library.errors().empty();
    }
    EXPECT_GT(withErrors, script.size() / 37 / 2); // most cuts fall inside a shader
}

// The lexer rules of shader scripts (bsp/lexer.h): a NUL is whitespace, and a quoted string ends at the
// end of its line when its closing quote is missing.
TEST(ShaderScript, LexerRules) {
    using namespace std::string_literals;
    bsp::ShaderLibrary library;
    library.addScript("textures/a\0{\0surfaceparm\0nolightmap\nqer_editorimage \"open\n}"s,
                      "scripts/test.shader");
    EXPECT_TRUE(library.errors().empty());
    const bsp::ShaderDef* a = library.find("textures/a");
    ASSERT_NE(a, nullptr);
    EXPECT_TRUE(a->hasSurfaceParm("nolightmap"));
    EXPECT_EQ(a->editorImage, "open");
    ASSERT_EQ(a->directives.size(), 2u);
    EXPECT_EQ(a->directives[1].line, 2);
}

} // namespace
