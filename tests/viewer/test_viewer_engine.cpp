// Mode engine: the shader interpretation against the engine's rules, stage blending, alpha test, tcMod,
// fog and the sky box rendered headless (64 × 64) against values worked out by hand, and oacmpdm5 against the
// game's own picture of one camera (tests/viewer/data/engine_reference.png, taken by
// scripts/engine-compare.sh --reference).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>

#include "bsp/bsp.h"
#include "bsp/filesystem.h"
#include "bsp/image.h"
#include "bsp/shader_script.h"
#include "bsp_scene.h"
#include "camera_map.h"
#include "command_line.h"
#include "engine_shader.h"
#include "headless.h"
#include "sky.h"
#include "tests/support/test_support.h"

namespace {

using namespace q3view;

constexpr int kSize = 64;
constexpr float kDistance = 128.0f; // the test quad's distance from the eye, map units

const bsp::ShaderDef& parsedShader(bsp::ShaderLibrary& library, const std::string& text,
                                   const std::string& name) {
    library.addScript(text, "scripts/test.shader");
    const bsp::ShaderDef* shader = library.find(name);
    EXPECT_NE(shader, nullptr);
    return *shader;
}

// One quad at x = kDistance filling a 90° view from the origin looking down +x, drawn with `shader`; st
// runs 0..1 left to right and top to bottom; lightmap page 0 all `luxel`.
bsp::Bsp quadBsp(const std::string& shader, uint8_t luxel, int fogNum = -1) {
    bsp::Bsp map;
    bsp::Shader entry{};
    std::strncpy(entry.name, shader.c_str(), sizeof entry.name - 1);
    map.shaders.push_back(entry);
    const float d = kDistance;
    const float corners[4][5] = {{d, d, d, 0, 0}, {d, -d, d, 1, 0}, {d, -d, -d, 1, 1}, {d, d, -d, 0, 1}};
    for (const auto& corner : corners) {
        bsp::DrawVert vertex{};
        std::memcpy(vertex.xyz, corner, sizeof vertex.xyz);
        vertex.st[0] = corner[3];
        vertex.st[1] = corner[4];
        vertex.lightmap[0] = 0.5f;
        vertex.lightmap[1] = 0.5f;
        vertex.normal[0] = -1.0f;
        vertex.color[3] = 255;
        map.drawVerts.push_back(vertex);
    }
    map.drawIndexes = {0, 1, 2, 0, 2, 3}; // clockwise on screen: the engine's front side
    bsp::Surface quad{};
    quad.surfaceType = bsp::SurfacePlanar;
    quad.numVerts = 4;
    quad.numIndexes = 6;
    quad.fogNum = fogNum;
    map.surfaces = {quad};
    map.lightmaps.assign(size_t(bsp::kLightmapBytes), luxel);
    return map;
}

glm::vec3 pixel(const RgbaImage& image, int x, int y) {
    const uint8_t* p = image.at(x, y);
    return {float(p[0]), float(p[1]), float(p[2])};
}

void expectColor(const glm::vec3& seen, const glm::vec3& expected, float tolerance, const std::string& what) {
    EXPECT_NEAR(seen.r, expected.r, tolerance) << what;
    EXPECT_NEAR(seen.g, expected.g, tolerance) << what;
    EXPECT_NEAR(seen.b, expected.b, tolerance) << what;
}

RgbaImage renderEngine(HeadlessRenderer& renderer, const Camera& camera, double time = 0.0) {
    RenderSettings settings;
    settings.mode = ViewMode::Engine;
    settings.time = time;
    return renderer.render(camera, settings);
}

RgbaImage renderEngine(const Scene& scene, const Camera& camera, double time = 0.0) {
    HeadlessRenderer renderer(kSize, kSize);
    renderer.setScene(scene);
    return renderEngine(renderer, camera, time);
}

// A game folder with generated images (TGA), for the texture and sky tests.
struct ImageFolder {
    std::filesystem::path base = q3test::tempDir("engine-images");
    void add(const std::string& name, int width, int height, const std::vector<uint8_t>& rgba) {
        const std::filesystem::path path = base / "baseq3" / (name + ".tga");
        std::filesystem::create_directories(path.parent_path());
        bsp::writeImage(path.string(), width, height, 4, rgba);
    }
    bsp::FileSystem fileSystem() const { return bsp::FileSystem({{base.string()}, "baseq3", ""}); }
};

TEST(EngineShader, StageDefaultsFollowTheEngine) {
    bsp::ShaderLibrary library;
    const bsp::ShaderDef& script = parsedShader(library, R"(textures/test/wall
{
    {
        map $lightmap
        rgbGen identity
    }
    {
        map textures/test/wall
        blendFunc filter
    }
    {
        map textures/test/glow
        blendFunc add
        tcMod scroll 0.5 0
    }
    {
        map textures/test/grate
        alphaFunc GE128
        depthWrite
        blendFunc GL_SRC_ALPHA GL_ONE_MINUS_SRC_ALPHA
    }
})",
                                                "textures/test/wall");
    const EngineShader shader = interpretShader(&script, "textures/test/wall", SurfaceLighting::Lightmap);
    ASSERT_EQ(shader.stages.size(), size_t(4));
    EXPECT_EQ(shader.stages[0].frames[0].kind, StageImage::Kind::Lightmap);
    EXPECT_EQ(shader.stages[0].tcGen, TexCoordGen::Lightmap);
    EXPECT_FALSE(shader.stages[0].blend);
    EXPECT_TRUE(shader.stages[0].depthWrite);
    // blendFunc filter: GL_DST_COLOR GL_ZERO, rgbGen identity (the source factor is not ONE or SRC_ALPHA),
    // no depth write.
    EXPECT_EQ(shader.stages[1].source, BlendFactor::DstColor);
    EXPECT_EQ(shader.stages[1].destination, BlendFactor::Zero);
    EXPECT_EQ(shader.stages[1].rgbGen, ColorGen::Identity);
    EXPECT_FALSE(shader.stages[1].depthWrite);
    // add: GL_ONE GL_ONE, rgbGen identityLighting.
    EXPECT_EQ(shader.stages[2].rgbGen, ColorGen::IdentityLighting);
    ASSERT_EQ(shader.stages[2].texMods.size(), size_t(1));
    EXPECT_TRUE(shader.stages[3].depthWrite);
    EXPECT_EQ(shader.stages[3].alphaTest, AlphaTest::Ge128);
    // The first stage does not blend: opaque.
    EXPECT_EQ(shader.sort, sort::kOpaque);

    // The same script on a vertex-lit surface: the $lightmap stage reads white, as in the engine.
    const EngineShader vertexLit = interpretShader(&script, "textures/test/wall", SurfaceLighting::Vertex);
    EXPECT_EQ(vertexLit.stages[0].frames[0].kind, StageImage::Kind::White);
}

TEST(EngineShader, ImplicitShadersAndSortOfBlendedShaders) {
    const EngineShader lit = interpretShader(nullptr, "textures/test/plain", SurfaceLighting::Lightmap);
    ASSERT_EQ(lit.stages.size(), size_t(2));
    EXPECT_EQ(lit.stages[0].frames[0].kind, StageImage::Kind::Lightmap);
    EXPECT_EQ(lit.stages[1].source, BlendFactor::DstColor);
    const EngineShader vertex = interpretShader(nullptr, "textures/test/plain", SurfaceLighting::Vertex);
    ASSERT_EQ(vertex.stages.size(), size_t(1));
    EXPECT_EQ(vertex.stages[0].rgbGen, ColorGen::ExactVertex);

    bsp::ShaderLibrary library;
    library.addScript(R"(textures/test/glass
{
    {
        map textures/test/glass
        blendFunc blend
    }
}
textures/test/sky
{
    skyparms env/test 256 -
    surfaceparm sky
}
textures/test/fog
{
    fogparms ( 0.5 0.25 0 ) 300
    surfaceparm fog
}
textures/test/decal
{
    polygonOffset
    {
        map textures/test/decal
        blendFunc filter
    }
})",
                      "scripts/test.shader");
    EXPECT_EQ(interpretShader(library.find("textures/test/glass"), "g", SurfaceLighting::None).sort,
              sort::kBlend0);
    const EngineShader sky = interpretShader(library.find("textures/test/sky"), "s", SurfaceLighting::None);
    EXPECT_TRUE(sky.isSky);
    EXPECT_EQ(sky.sky.farBox, "env/test");
    EXPECT_FLOAT_EQ(sky.sky.cloudHeight, 256.0f);
    EXPECT_EQ(sky.sort, sort::kEnvironment);
    const EngineShader fog = interpretShader(library.find("textures/test/fog"), "f", SurfaceLighting::None);
    EXPECT_TRUE(fog.isFog);
    EXPECT_EQ(fog.fog.color, glm::vec3(0.5f, 0.25f, 0.0f));
    EXPECT_FLOAT_EQ(fog.fog.depthForOpaque, 300.0f);
    EXPECT_EQ(fog.sort, sort::kFog);
    EXPECT_EQ(interpretShader(library.find("textures/test/decal"), "d", SurfaceLighting::None).sort,
              sort::kDecal);
}

TEST(EngineShader, WaveTablesAndTexModsMatchTheEnginesFormulas) {
    // The engine's tables: 1024 entries, sin over 1023 steps, looked up by truncation.
    EXPECT_FLOAT_EQ(waveTable(WaveFunc::Sin, 0.0), 0.0f);
    EXPECT_NEAR(waveTable(WaveFunc::Sin, 256.0 / 1024.0), std::sin(256.0 * 2.0 * std::numbers::pi / 1023.0),
                1e-6);
    EXPECT_FLOAT_EQ(waveTable(WaveFunc::Square, 0.25), 1.0f);
    EXPECT_FLOAT_EQ(waveTable(WaveFunc::Square, 0.75), -1.0f);
    EXPECT_FLOAT_EQ(waveTable(WaveFunc::Sawtooth, 0.5), 0.5f);
    EXPECT_FLOAT_EQ(waveTable(WaveFunc::InverseSawtooth, 0.25), 0.75f);
    EXPECT_FLOAT_EQ(waveTable(WaveFunc::Triangle, 0.25), 1.0f);
    EXPECT_FLOAT_EQ(waveTable(WaveFunc::Triangle, 0.125), 0.5f);
    EXPECT_FLOAT_EQ(waveTable(WaveFunc::Triangle, 0.75), -1.0f);
    EXPECT_FLOAT_EQ(waveTable(WaveFunc::Sin, 1.25), waveTable(WaveFunc::Sin, 0.25)); // periodic

    TexMod scroll;
    scroll.kind = TexModKind::Scroll;
    scroll.values = {0.3f, -0.2f};
    const TexModStep scrolled = texModSteps({scroll}, 5.5).front();
    EXPECT_NEAR(scrolled.row0.z, 0.65f, 1e-5f); // 1.65 keeps its fraction
    EXPECT_NEAR(scrolled.row1.z, 0.9f, 1e-5f);  // −1.1 too

    TexMod rotate;
    rotate.kind = TexModKind::Rotate;
    rotate.values = {90.0f};
    const TexModStep turned =
        texModSteps({rotate}, 1.0).front(); // −90°: (s, t) → (t, 1 − s) about the centre
    const glm::vec3 corner{1.0f, 0.0f, 1.0f};
    EXPECT_NEAR(glm::dot(turned.row0, corner), 0.0f, 0.01f);
    EXPECT_NEAR(glm::dot(turned.row1, corner), 0.0f, 0.01f);
    const glm::vec3 centre{0.5f, 0.5f, 1.0f};
    EXPECT_NEAR(glm::dot(turned.row0, centre), 0.5f, 1e-5f);

    TexMod stretch;
    stretch.kind = TexModKind::Stretch;
    stretch.wave = {WaveFunc::Sin, 2.0f, 0.0f, 0.0f, 1.0f}; // constant 2: half size about the centre
    const TexModStep stretched = texModSteps({stretch}, 0.3).front();
    EXPECT_FLOAT_EQ(stretched.row0.x, 0.5f);
    EXPECT_FLOAT_EQ(stretched.row0.z, 0.25f);
}

TEST(EngineSky, FaceDirectionsAndCloudCoordinatesFollowTheEngine) {
    // rt looks down +x, lf −x, bk +y, ft −y, up +z, dn −z; each face's middle is its image's middle.
    const glm::vec3 expected[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int face = 0; face < 6; ++face)
        EXPECT_EQ(skyFaceDirection(face, 0.0f, 0.0f), expected[face]) << kSkyFaceSuffixes[face];
    EXPECT_EQ(skyBoxSt(0.0f, 0.0f), glm::vec2(0.5f, 0.5f));
    EXPECT_EQ(skyBoxSt(-1.0f, 1.0f), glm::vec2(0.0f, 0.0f)); // s −1, t +1: the image's top left
    // rt: s grows towards −y (to the right of a view down +x), t towards +z.
    EXPECT_EQ(skyFaceDirection(0, 1.0f, 1.0f), glm::vec3(1.0f, -1.0f, 1.0f));
    // Straight up the dome is at (0, 0, r + h): both angles 90°.
    const glm::vec2 zenith = cloudSt({0, 0, 1}, 512.0f);
    EXPECT_NEAR(zenith.x, std::numbers::pi / 2, 1e-5);
    EXPECT_NEAR(zenith.y, std::numbers::pi / 2, 1e-5);
    // At the horizon along +x the ray meets the dome at x = sqrt((r+h)² − r²).
    const float r = 4096.0f, h = 512.0f;
    const glm::vec2 horizon = cloudSt({1, 0, 0}, h);
    EXPECT_NEAR(horizon.x, std::acos(std::sqrt((r + h) * (r + h) - r * r) / (r + h)), 1e-4);
    const SkyGeometry sky = makeSkyGeometry(h);
    EXPECT_EQ(sky.boxFaces[0].second, 8u * 8u * 6u); // 8 × 8 cells, two triangles each
    EXPECT_EQ(sky.clouds.second, 5u * 8u * 8u * 6u); // every face but the bottom
}

TEST(EngineRender, StagesBlendAsTheirBlendFuncsSay) {
    bsp::ShaderLibrary library;
    library.addScript(R"(textures/test/layers
{
    {
        map $whiteimage
        rgbGen const ( 0.2 0.3 0.4 )
    }
    {
        map $whiteimage
        blendFunc add
        rgbGen const ( 0.1 0.2 0.3 )
    }
    {
        map $lightmap
        blendFunc filter
    }
})",
                      "scripts/test.shader");
    // Luxel 32, shifted by the default 2 bits: 128. (0.2 + 0.1, 0.3 + 0.2, 0.4 + 0.3) × 128/255.
    const Scene scene = buildBspScene(quadBsp("textures/test/layers", 32), nullptr, &library);
    const RgbaImage image = renderEngine(scene, Camera{});
    expectColor(pixel(image, kSize / 2, kSize / 2), glm::vec3(0.3f, 0.5f, 0.7f) * 128.0f, 1.5f,
                "add then filter");
}

TEST(EngineRender, AlphaFuncAndTcModScrollOnATexture) {
    // A 2 × 1 texture: left texel red and transparent, right texel green and opaque. The sampled pixels lie
    // 1/64 of a texel off the texel centres, so bilinear filtering mixes in 4 units of the neighbour.
    constexpr float kMix = 5.0f;
    ImageFolder folder;
    folder.add("textures/test/half", 2, 1, {255, 0, 0, 0, 0, 255, 0, 255});
    const bsp::FileSystem fileSystem = folder.fileSystem();
    bsp::ShaderLibrary library;
    library.addScript(R"(textures/test/grate
{
    {
        map textures/test/half
        alphaFunc GE128
    }
}
textures/test/scroll
{
    {
        map textures/test/half
        tcMod scroll 0.5 0
    }
})",
                      "scripts/test.shader");
    const Scene grate = buildBspScene(quadBsp("textures/test/grate", 0), &fileSystem, &library);
    const RgbaImage cut = renderEngine(grate, Camera{});
    expectColor(pixel(cut, kSize / 4, kSize / 2), glm::vec3(0.0f), 1.0f, "transparent half discarded");
    expectColor(pixel(cut, 3 * kSize / 4, kSize / 2), {0.0f, 255.0f, 0.0f}, kMix, "opaque half drawn");

    HeadlessRenderer renderer(kSize, kSize);
    renderer.setScene(buildBspScene(quadBsp("textures/test/scroll", 0), &fileSystem, &library));
    expectColor(pixel(renderEngine(renderer, Camera{}, 0.0), kSize / 4, kSize / 2), {255.0f, 0.0f, 0.0f},
                kMix, "time 0");
    // After 1 s the texture has moved by half its width: the halves swap.
    expectColor(pixel(renderEngine(renderer, Camera{}, 1.0), kSize / 4, kSize / 2), {0.0f, 255.0f, 0.0f},
                kMix, "time 1 s");
}

TEST(EngineRender, PicmipHalvesTheImagesAsTheEngine) {
    // 4 × 2 texels: the left 2 × 2 block (10, 20, 30, 40 in red), the right one all 200. r_picmip 1 averages
    // each 2 × 2 block, truncating: (25, 200); a nopicmip shader keeps its image whole.
    ImageFolder folder;
    std::vector<uint8_t> rgba;
    for (int value : {10, 20, 200, 200, 30, 40, 200, 200})
        rgba.insert(rgba.end(), {uint8_t(value), 0, 0, 255});
    folder.add("textures/test/blocks", 4, 2, rgba);
    const bsp::FileSystem fileSystem = folder.fileSystem();
    bsp::ShaderLibrary library;
    library.addScript(R"(textures/test/sharp
{
    nopicmip
    {
        map textures/test/blocks
    }
})",
                      "scripts/test.shader");
    BspSceneOptions options;
    options.picmip = 1;
    const auto stageImage = [&](const std::string& shader) {
        const Scene scene = buildBspScene(quadBsp(shader, 0), &fileSystem, &library, options);
        const SceneShader& material = scene.materials.back();
        return scene.textures[size_t(material.stageTextures.back().front())];
    };
    const TextureImage halved = stageImage("textures/test/blocks"); // no script: lightmap, then the image
    ASSERT_EQ(halved.width, 2);
    ASSERT_EQ(halved.height, 1);
    EXPECT_EQ(halved.rgba[0], 25);
    EXPECT_EQ(halved.rgba[4], 200);
    EXPECT_EQ(stageImage("textures/test/sharp").width, 4);
}

TEST(EngineRender, FogVolumeThickensWithDistanceAsTheEnginesFogTable) {
    bsp::ShaderLibrary library;
    library.addScript(R"(textures/test/black
{
    {
        map $whiteimage
        rgbGen const ( 0 0 0 )
    }
}
textures/test/fog
{
    fogparms ( 1 0.5 0 ) 512
    surfaceparm fog
})",
                      "scripts/test.shader");
    bsp::Bsp map = quadBsp("textures/test/black", 0, 0);
    bsp::Fog fog{};
    std::strncpy(fog.shader, "textures/test/fog", sizeof fog.shader - 1);
    fog.brushNum = 0;
    fog.visibleSide = -1; // no surface: the eye is inside, density by distance alone
    map.fogs = {fog};
    map.brushes = {bsp::Brush{0, 0, 0}};
    const Scene scene = buildBspScene(map, nullptr, &library);
    const RgbaImage image = renderEngine(scene, Camera{});
    // s = 8 · d / (8 · 512) = 0.25 at the middle; density = sqrt(floor(0.25 · 255) / 255).
    const float density = std::sqrt(std::floor(0.25f * 255.0f) / 255.0f);
    expectColor(pixel(image, kSize / 2, kSize / 2), glm::vec3(1.0f, 0.5f, 0.0f) * density * 255.0f, 2.0f,
                "fog over black at 128 units");
}

TEST(EngineRender, SkyBoxFacesShowTheirImagesAndMissingOnesTheFlatColour) {
    ImageFolder folder;
    const glm::vec3 colors[6] = {{200, 0, 0},   {0, 200, 0},   {0, 0, 200},
                                 {200, 200, 0}, {0, 200, 200}, {200, 0, 200}};
    for (int face = 0; face < 6; ++face) {
        std::vector<uint8_t> rgba;
        for (int i = 0; i < 4; ++i)
            rgba.insert(rgba.end(),
                        {uint8_t(colors[face].r), uint8_t(colors[face].g), uint8_t(colors[face].b), 255});
        folder.add(std::string("env/test_") + kSkyFaceSuffixes[face], 2, 2, rgba);
    }
    folder.add("textures/test/skyeditor", 1, 1, {40, 80, 120, 255});
    const bsp::FileSystem fileSystem = folder.fileSystem();
    bsp::ShaderLibrary library;
    library.addScript(R"(textures/test/sky
{
    skyparms env/test 512 -
    surfaceparm sky
}
textures/test/nosky
{
    qer_editorimage textures/test/skyeditor
    skyparms env/none 512 -
    surfaceparm sky
})",
                      "scripts/test.shader");
    // A small sky quad behind the eye: the box is drawn wherever nothing else is.
    const Scene scene = buildBspScene(quadBsp("textures/test/sky", 0), &fileSystem, &library);
    ASSERT_GE(scene.skyMaterial, 0);
    HeadlessRenderer renderer(kSize, kSize);
    renderer.setScene(scene);
    const std::pair<float, float> views[6] = {{0, 0}, {180, 0}, {90, 0}, {270, 0}, {0, 89.9f}, {0, -89.9f}};
    for (int face = 0; face < 6; ++face) {
        Camera camera;
        camera.yaw = views[face].first;
        camera.pitch = views[face].second;
        expectColor(pixel(renderEngine(renderer, camera), kSize / 2, kSize / 2), colors[face], 1.0f,
                    kSkyFaceSuffixes[face]);
    }
    renderer.setScene(buildBspScene(quadBsp("textures/test/nosky", 0), &fileSystem, &library));
    Camera up;
    up.pitch = 89.9f;
    expectColor(pixel(renderEngine(renderer, up), kSize / 2, kSize / 2), {40, 80, 120}, 1.0f, "flat colour");
}

TEST(EngineRender, SkyInAFogVolumeTakesTheFogColour) {
    // The eye inside a fog volume (its visible side, the plane z = 1000, above everything) whose fog is
    // opaque after 16 units: the sky box, 126 units away, shows the fog colour where the sky surfaces are
    // fogged, and its own image where they are not.
    ImageFolder folder;
    for (const char* suffix : kSkyFaceSuffixes)
        folder.add(std::string("env/fogged_") + suffix, 1, 1, {0, 0, 200, 255});
    const bsp::FileSystem fileSystem = folder.fileSystem();
    bsp::ShaderLibrary library;
    library.addScript(R"(textures/test/fogsky
{
    skyparms env/fogged 512 -
    surfaceparm sky
    {
        map $whiteimage
        blendFunc filter
    }
}
textures/test/thickfog
{
    fogparms ( 1 0.5 0 ) 16
    surfaceparm fog
})",
                      "scripts/test.shader");
    const auto render = [&](int fogNum) {
        bsp::Bsp map = quadBsp("textures/test/fogsky", 0, fogNum);
        bsp::Fog fog{};
        std::strncpy(fog.shader, "textures/test/thickfog", sizeof fog.shader - 1);
        fog.brushNum = 0;
        fog.visibleSide = 0;
        map.fogs = {fog};
        map.brushes = {bsp::Brush{0, 1, 0}};
        map.brushSides = {bsp::BrushSide{0, 0}};
        map.planes = {bsp::Plane{{0.0f, 0.0f, 1.0f}, 1000.0f}};
        return pixel(renderEngine(buildBspScene(map, &fileSystem, &library), Camera{}), kSize / 2, kSize / 2);
    };
    expectColor(render(0), {255.0f, 127.5f, 0.0f}, 2.0f, "fogged sky");
    expectColor(render(-1), {0.0f, 0.0f, 200.0f}, 1.0f, "sky outside the fog");
}

TEST(EngineCamera, ViewposAndCameraTakeTheGamesPitch) {
    const Camera fromViewpos = parseViewpos("(-130 -620 436) : 79");
    EXPECT_EQ(fromViewpos.position, glm::vec3(-130.0f, -620.0f, 436.0f));
    EXPECT_FLOAT_EQ(fromViewpos.yaw, 79.0f);
    EXPECT_FLOAT_EQ(fromViewpos.pitch, 0.0f);
    // The game's positive pitch looks down.
    const Camera down = parseViewpos("(0 0 0) : 90 20");
    EXPECT_LT(down.forward().z, -0.3f);
    EXPECT_LT(gameCamera(0, 0, 0, 0, 10).forward().z, 0.0f);
    EXPECT_THROW(parseViewpos("(1 2) : 3"), std::invalid_argument);
}

TEST(EngineCamera, LivePreviewOptionsParse) {
    const char* argv[] = {"q3view",           "maps/x.map", "--relight",
                          "-fast -samples 2", "-q3light",   "/bin/q3light"};
    const ViewerOptions options = parseCommandLine(6, argv);
    ASSERT_TRUE(options.relightOptions);
    EXPECT_EQ(*options.relightOptions, "-fast -samples 2"); // q3light's options as written
    EXPECT_EQ(options.q3lightPath, "/bin/q3light");
    const char* both[] = {"q3view", "maps/x.map", "--relight", "-fast", "--watch"};
    EXPECT_THROW(parseCommandLine(5, both), CommandLineExit);
}

TEST(EngineCamera, CameraMapHasOneIntermissionAtTheViewAndNoPickups) {
    const std::vector<bsp::Entity> entities = bsp::parseEntities(
        "{\n\"classname\" \"worldspawn\"\n}\n{\n\"classname\" \"weapon_rocketlauncher\"\n}\n"
        "{\n\"classname\" \"info_player_intermission\"\n\"origin\" \"1 2 3\"\n}\n"
        "{\n\"classname\" \"team_CTF_redflag\"\n}\n{\n\"classname\" \"light\"\n}\n",
        "e");
    const std::vector<bsp::Entity> kept = withIntermissionView(entities, {10, 20, 30, 90, -15});
    ASSERT_EQ(kept.size(), size_t(3)); // worldspawn, light, the new intermission
    EXPECT_EQ(kept[1].classname(), "light");
    EXPECT_EQ(kept[2].classname(), "info_player_intermission");
    EXPECT_EQ(kept[2].getVec3("origin"), glm::vec3(10, 20, 30));
    EXPECT_EQ(kept[2].getVec3("angles"), glm::vec3(-15, 90, 0));
}

TEST(EngineReference, Oacmpdm5MatchesTheGamesPicture) {
    // The game's picture of --camera 700 -700 120 180 10 on the shipped oacmpdm5 (ioquake3, OpenArena
    // data, Mesa software GL, 320x240; scripts/engine-compare.sh --reference).
    const RgbaImage game =
        readRgbaImage((q3test::sourceDir() / "tests/viewer/data/engine_reference.png").string());
    ASSERT_EQ(game.width, 320);
    const std::vector<uint8_t> bytes = q3test::readOpenArena("maps/oacmpdm5.bsp");
    const bsp::Bsp map = bsp::parseBsp(bytes, "maps/oacmpdm5.bsp");
    const bsp::ShaderLibrary shaders = bsp::ShaderLibrary::loadAll(q3test::openArena());
    const Camera camera = gameCamera(700, -700, 120, 180, 10);
    HeadlessRenderer renderer(game.width, game.height);
    RenderSettings settings;
    settings.mode = ViewMode::Engine;

    renderer.setScene(buildBspScene(map, &q3test::openArena(), &shaders));
    const ImageDifference now = meanAbsoluteDifference(renderer.render(camera, settings), game);
    EXPECT_LE(now.red, 6.0);
    EXPECT_LE(now.green, 6.0);
    EXPECT_LE(now.blue, 6.0);

    // The old look (one overbright bit) is far off: the comparison can tell.
    BspSceneOptions halfBright;
    halfBright.overbrightShift = 1;
    renderer.setScene(buildBspScene(map, &q3test::openArena(), &shaders, halfBright));
    EXPECT_GT(meanAbsoluteDifference(renderer.render(camera, settings), game).mean(), 12.0);
}

} // namespace
