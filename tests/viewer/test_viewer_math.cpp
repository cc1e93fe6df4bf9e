// q3view without GL: lighting formulas, camera, meshes, patches, text options, scene files, BSP scene
// building and the per-surface diff.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include "bezier_patch.h"
#include "bsp/map_file.h"
#include "bsp/shader_script.h"
#include "bsp_scene.h"
#include "command_line.h"
#include "lighting.h"
#include "lighting_diff.h"
#include "mesh.h"
#include "scene_file.h"
#include "shader_sources.h"
#include "tests/support/test_support.h"

namespace {

using namespace q3view;

// One planar quad (x = 0 plane, 64 × 64, normal −x) on lightmap page 0 with every luxel = `luxel`, and a
// vertex-lit triangle; a deathmatch spawn.
bsp::Bsp twoSurfaceBsp(uint8_t luxel) {
    bsp::Bsp map;
    bsp::Shader shader{};
    std::strncpy(shader.name, "textures/test/none", sizeof shader.name - 1);
    map.shaders.push_back(shader);
    const float quad[4][3] = {{0, -32, -32}, {0, 32, -32}, {0, 32, 32}, {0, -32, 32}};
    for (int i = 0; i < 4; ++i) {
        bsp::DrawVert vertex{};
        std::memcpy(vertex.xyz, quad[i], sizeof vertex.xyz);
        vertex.normal[0] = -1.0f;
        vertex.lightmap[0] = (quad[i][1] + 32.0f) / 64.0f * 0.25f;
        vertex.lightmap[1] = (quad[i][2] + 32.0f) / 64.0f * 0.25f;
        map.drawVerts.push_back(vertex);
    }
    for (int i = 0; i < 3; ++i) {
        bsp::DrawVert vertex{};
        vertex.xyz[0] = 100.0f;
        vertex.xyz[1] = float(i) * 10.0f;
        vertex.xyz[2] = float(i % 2) * 10.0f;
        vertex.normal[2] = 1.0f;
        vertex.color[0] = 100;
        vertex.color[1] = 60;
        vertex.color[2] = 20;
        vertex.color[3] = 255;
        map.drawVerts.push_back(vertex);
    }
    map.drawIndexes = {0, 1, 2, 0, 2, 3, 0, 1, 2};
    bsp::Surface planar{};
    planar.surfaceType = bsp::SurfacePlanar;
    planar.numVerts = 4;
    planar.numIndexes = 6;
    planar.lightmapNum = 0;
    planar.fogNum = -1;
    bsp::Surface triangles{};
    triangles.surfaceType = bsp::SurfaceTriangles;
    triangles.firstVert = 4;
    triangles.numVerts = 3;
    triangles.firstIndex = 6;
    triangles.numIndexes = 3;
    triangles.lightmapNum = bsp::kLightmapByVertex;
    triangles.fogNum = -1;
    map.surfaces = {planar, triangles};
    map.lightmaps.assign(bsp::kLightmapBytes, luxel);
    map.entities = "{\n\"classname\" \"worldspawn\"\n}\n{\n\"classname\" \"info_player_deathmatch\"\n"
                   "\"origin\" \"-100 8 -16\"\n\"angle\" \"45\"\n}\n";
    return map;
}

TEST(ViewerLighting, AttenuationFollowsTheFormulaAndIsClampedToOne) {
    const glm::vec3 c{1.0f, 0.01f, 0.0001f};
    EXPECT_NEAR(attenuationFactor(c, 100.0f), 1.0f / 3.0f, 1e-6f);
    EXPECT_NEAR(attenuationFactor(c, 200.0f), 1.0f / 7.0f, 1e-6f);
    EXPECT_FLOAT_EQ(attenuationFactor({0.5f, 0.0f, 0.0f}, 10.0f), 1.0f); // 1/0.5 = 2, clamped
    EXPECT_FLOAT_EQ(attenuationFactor({0.0f, 0.0f, 0.0f}, 10.0f), 1.0f);
}

TEST(ViewerLighting, DepthCueIsPiecewiseLinearInDistance) {
    FogParams fog;
    fog.enabled = true;
    fog.nearScale = 1.0f;
    fog.farScale = 0.2f;
    fog.nearDistance = 100.0f;
    fog.farDistance = 400.0f;
    EXPECT_FLOAT_EQ(depthCueScale(fog, 50.0f), 1.0f);
    EXPECT_FLOAT_EQ(depthCueScale(fog, 1000.0f), 0.2f);
    EXPECT_NEAR(depthCueScale(fog, 250.0f), 0.6f, 1e-6f);
    const glm::vec3 mixed = applyDepthCue(fog, glm::vec3(1.0f, 0.0f, 0.0f), 250.0f);
    EXPECT_NEAR(mixed.r, 0.6f + 0.4f * fog.color.r, 1e-6f);
    EXPECT_NEAR(mixed.g, 0.4f * fog.color.g, 1e-6f);
    fog.enabled = false;
    EXPECT_FLOAT_EQ(depthCueScale(fog, 1000.0f), 1.0f);
}

TEST(ViewerLighting, PhongAtNormalIncidenceIsTheSumOfTheTerms) {
    // Light and eye on the normal: N·L = N·H = 1, so I = Ia·Ka·Od + fatt·Ip·(Kd·Od + Ks·Os).
    PointLight light;
    light.position = {0.0f, 0.0f, 100.0f};
    light.color = {1.0f, 1.0f, 1.0f};
    light.intensity = 0.5f;
    light.attenuation = {1.0f, 0.01f, 0.0f}; // fatt = 0.5 at 100
    Material material{0.2f, 0.6f, 0.3f, 20.0f, glm::vec3(1.0f)};
    const glm::vec3 od{0.5f, 0.25f, 1.0f};
    const glm::vec3 result = shadePoint({light}, material, glm::vec3(0.0f), {0.0f, 0.0f, 1.0f},
                                        {0.0f, 0.0f, 50.0f}, od, glm::vec3(1.0f));
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(result[c], 0.2f * od[c] + 0.25f * (0.6f * od[c] + 0.3f), 1e-5f);
    // A light behind the surface adds nothing.
    light.position.z = -100.0f;
    const DynamicLight behind =
        evaluateDynamicLight({light}, material, glm::vec3(0.0f), {0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, 50.0f});
    EXPECT_EQ(behind.diffuse, glm::vec3(0.0f));
    EXPECT_EQ(behind.specular, glm::vec3(0.0f));
}

TEST(ViewerLighting, ColourShiftDoublesAndKeepsTheHueWhenItClamps) {
    using Rgb = std::array<uint8_t, 3>;
    EXPECT_EQ(colorShiftLighting(Rgb{100, 50, 25}, 1), (Rgb{200, 100, 50}));
    // 400, 200, 100 → scaled by 255/400 (integer maths): 255, 127, 63.
    EXPECT_EQ(colorShiftLighting(Rgb{200, 100, 50}, 1), (Rgb{255, 127, 63}));
    EXPECT_EQ(colorShiftLighting(Rgb{128, 128, 128}, 1), (Rgb{255, 255, 255}));
    EXPECT_EQ(colorShiftLighting(Rgb{7, 8, 9}, 0), (Rgb{7, 8, 9}));
    std::vector<uint8_t> rgba = {200, 100, 50, 17};
    colorShiftLightingBytes(rgba.data(), 1, 4, 1);
    EXPECT_EQ(rgba, (std::vector<uint8_t>{255, 127, 63, 17}));
}

TEST(ViewerLighting, ModeNamesRoundTrip) {
    for (ViewMode mode : {ViewMode::Engine, ViewMode::Lightmap, ViewMode::Texture, ViewMode::Flat,
                          ViewMode::Gouraud, ViewMode::Phong, ViewMode::Diff})
        EXPECT_EQ(parseViewMode(viewModeName(mode)), mode);
    EXPECT_THROW(parseViewMode("sepia"), std::invalid_argument);
}

TEST(ViewerCamera, AxesFollowQuakeConventions) {
    Camera camera;
    camera.yaw = 90.0f;
    EXPECT_NEAR(glm::distance(camera.forward(), glm::vec3(0, 1, 0)), 0.0f, 1e-6f);
    camera.yaw = 0.0f;
    EXPECT_NEAR(glm::distance(camera.right(), glm::vec3(0, -1, 0)), 0.0f, 1e-6f);
    EXPECT_NEAR(glm::distance(camera.up(), glm::vec3(0, 0, 1)), 0.0f, 1e-6f);
    camera.pitch = 30.0f;
    EXPECT_GT(camera.forward().z, 0.49f); // positive pitch looks up
}

TEST(ViewerCamera, ProjectionAndRaysAreInverse) {
    Camera camera;
    camera.position = {10.0f, 20.0f, 30.0f};
    camera.yaw = 33.0f;
    camera.pitch = -12.0f;
    camera.fovX = 75.0f;
    const glm::vec3 ahead = camera.position + camera.forward() * 200.0f;
    const glm::vec3 centre = camera.project(ahead, 320, 240);
    EXPECT_NEAR(centre.x, 160.0f, 1e-3f);
    EXPECT_NEAR(centre.y, 120.0f, 1e-3f);
    EXPECT_NEAR(centre.z, 200.0f, 1e-3f);
    const glm::vec3 direction = camera.rayDirection(40.5f, 200.25f, 320, 240);
    const glm::vec3 back = camera.project(camera.position + direction * 500.0f, 320, 240);
    EXPECT_NEAR(back.x, 40.5f, 1e-2f);
    EXPECT_NEAR(back.y, 200.25f, 1e-2f);
    // The left image edge is fovX/2 off the view direction.
    const glm::vec3 edge = camera.rayDirection(0.0f, 120.0f, 320, 240);
    EXPECT_NEAR(glm::degrees(std::acos(glm::dot(edge, camera.forward()))), 37.5f, 1e-3f);
}

TEST(ViewerMesh, SphereVerticesLieOnTheSphereWithOutwardNormals) {
    const glm::vec3 centre{5.0f, -3.0f, 2.0f};
    const Mesh sphere = makeUvSphere(centre, 10.0f, 12, 6);
    EXPECT_EQ(sphere.vertices.size(), size_t(13 * 7));
    EXPECT_EQ(sphere.indices.size() / 3, size_t(12 * (2 * 6 - 2)));
    for (const Vertex& vertex : sphere.vertices) {
        EXPECT_NEAR(glm::distance(vertex.position, centre), 10.0f, 1e-4f);
        EXPECT_NEAR(glm::length(vertex.normal), 1.0f, 1e-5f);
        EXPECT_GT(glm::dot(vertex.normal, vertex.position - centre), 0.0f);
    }
    for (size_t t = 0; t < sphere.indices.size(); t += 3) {
        const glm::vec3 a = sphere.vertices[sphere.indices[t]].position;
        const glm::vec3 b = sphere.vertices[sphere.indices[t + 1]].position;
        const glm::vec3 c = sphere.vertices[sphere.indices[t + 2]].position;
        EXPECT_GT(glm::length(glm::cross(b - a, c - a)), 1e-3f) << "degenerate triangle " << t / 3;
    }
}

TEST(ViewerMesh, PlaneAndRayIntersection) {
    Scene scene;
    scene.addMesh(makePlane({100.0f, 0.0f, 0.0f}, {0, 0, 1}, {0, 1, 0}, 50.0f, 50.0f, 4));
    ASSERT_EQ(scene.batches.size(), size_t(1));
    EXPECT_EQ(scene.triangleCount(), size_t(32));
    EXPECT_NEAR(glm::distance(scene.vertices.front().normal, glm::vec3(-1, 0, 0)), 0.0f, 1e-6f);
    const auto hit = intersectRay(scene, {0.0f, 10.0f, 5.0f}, {1.0f, 0.0f, 0.0f});
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->distance, 100.0f, 1e-3f);
    EXPECT_NEAR(glm::distance(hit->normal, glm::vec3(-1, 0, 0)), 0.0f, 1e-5f);
    EXPECT_FALSE(intersectRay(scene, {0.0f, 80.0f, 0.0f}, {1.0f, 0.0f, 0.0f})); // beside the plane
    EXPECT_FALSE(intersectRay(scene, {0.0f, 0.0f, 0.0f}, {-1.0f, 0.0f, 0.0f})); // behind the origin
    const auto [low, high] = scene.bounds();
    EXPECT_EQ(low, glm::vec3(100.0f, -50.0f, -50.0f));
    EXPECT_EQ(high, glm::vec3(100.0f, 50.0f, 50.0f));
}

std::vector<bsp::DrawVert> controlGrid(int width, int height, float bump) {
    std::vector<bsp::DrawVert> controls;
    for (int row = 0; row < height; ++row) {
        for (int column = 0; column < width; ++column) {
            bsp::DrawVert vertex{};
            vertex.xyz[0] = float(column) * 16.0f;
            vertex.xyz[1] = float(row) * 16.0f;
            vertex.xyz[2] = (column % 2 == 1 && row % 2 == 1) ? bump : 0.0f;
            vertex.normal[2] = 1.0f;
            vertex.st[0] = float(column);
            vertex.st[1] = float(row);
            vertex.color[0] = uint8_t(column * 40);
            controls.push_back(vertex);
        }
    }
    return controls;
}

TEST(ViewerPatch, BernsteinWeightsSumToOne) {
    for (float t : {0.0f, 0.25f, 0.5f, 0.9f, 1.0f}) {
        const glm::vec3 w = quadraticWeights(t);
        EXPECT_NEAR(w.x + w.y + w.z, 1.0f, 1e-6f);
    }
    EXPECT_EQ(quadraticWeights(0.0f), glm::vec3(1.0f, 0.0f, 0.0f));
    EXPECT_EQ(quadraticWeights(1.0f), glm::vec3(0.0f, 0.0f, 1.0f));
}

TEST(ViewerPatch, FlatPatchStaysFlatAndInterpolatesItsCorners) {
    const std::vector<bsp::DrawVert> controls = controlGrid(5, 3, 0.0f);
    const PatchGrid grid = tessellatePatch(controls, 5, 3, 4);
    EXPECT_EQ(grid.columns, 9);
    EXPECT_EQ(grid.rows, 5);
    EXPECT_EQ(grid.indices.size(), size_t(8 * 4 * 6));
    for (const PatchVertex& vertex : grid.vertices) {
        EXPECT_NEAR(vertex.position.z, 0.0f, 1e-5f);
        EXPECT_NEAR(vertex.normal.z, 1.0f, 1e-5f); // oriented like the control normals
    }
    // Corners and the shared subpatch edge pass through their controls.
    EXPECT_EQ(grid.vertices.front().position, glm::vec3(0.0f));
    EXPECT_NEAR(glm::distance(grid.vertices.back().position, glm::vec3(64.0f, 32.0f, 0.0f)), 0.0f, 1e-4f);
    EXPECT_NEAR(glm::distance(grid.vertices[4].position, glm::vec3(32.0f, 0.0f, 0.0f)), 0.0f, 1e-4f);
    // Evenly spaced controls on a line give evenly spaced points: s is linear in the grid column.
    EXPECT_NEAR(grid.vertices[1].st.x, 0.5f, 1e-5f);
    EXPECT_NEAR(grid.vertices[1].color.r, 20.0f, 1e-3f);
}

TEST(ViewerPatch, RaisedMiddleControlGivesAQuarterHeightCentre) {
    // Centre weight at u = v = 1/2: (2·½·½)² = ¼.
    const std::vector<bsp::DrawVert> controls = controlGrid(3, 3, 40.0f);
    const PatchGrid grid = tessellatePatch(controls, 3, 3, 2);
    const PatchVertex& centre = grid.vertices[size_t(1 * grid.columns + 1)];
    EXPECT_NEAR(centre.position.z, 10.0f, 1e-4f);
    EXPECT_NEAR(glm::distance(centre.position, glm::vec3(16.0f, 16.0f, 10.0f)), 0.0f, 1e-4f);
    EXPECT_NEAR(centre.normal.z, 1.0f, 1e-5f); // the top of the bump
    const PatchVertex side = evaluateSubpatch(controls, 3, 0, 0, 0.0f, 0.5f);
    EXPECT_NEAR(side.position.z, 0.0f, 1e-5f);
    EXPECT_LT(side.normal.z, 0.99f); // tilted on the bump's flank
    EXPECT_GT(side.normal.z, 0.0f);
}

TEST(ViewerPatch, RejectsBadSizes) {
    const std::vector<bsp::DrawVert> controls = controlGrid(4, 3, 0.0f);
    EXPECT_THROW(tessellatePatch(controls, 4, 3, 4), std::invalid_argument);
    EXPECT_THROW(tessellatePatch(controls, 3, 3, 4), std::invalid_argument); // count mismatch
    const std::vector<bsp::DrawVert> square = controlGrid(3, 3, 0.0f);
    EXPECT_THROW(tessellatePatch(square, 3, 3, 0), std::invalid_argument);
}

TEST(ViewerShaders, IncludesAndDefinesAreExpanded) {
    const ShaderSources sources = {
        {"a.glsl", "#version 330 core\n#pragma include \"b.glsl\"\nvoid main() {}\n"},
        {"b.glsl", "float helper() { return 1.0; }\n"}};
    const std::string text = expandShader(sources, "a.glsl", "#define X 1\n");
    EXPECT_EQ(text, "#version 330 core\n#define X 1\nfloat helper() { return 1.0; }\nvoid main() {}\n");
    EXPECT_THROW(expandShader(sources, "missing.glsl", ""), std::runtime_error);
    const ShaderSources broken = {{"a.glsl", "#version 330 core\n#pragma include \"nope.glsl\"\n"}};
    EXPECT_THROW(expandShader(broken, "a.glsl", ""), std::runtime_error);
}

TEST(ViewerShaders, EmbeddedCopiesMatchTheSourceTree) {
    const ShaderSources embedded = embeddedShaderSources();
    const ShaderSources onDisk = loadShaderSources(Q3VIEW_SHADER_SOURCE_DIR);
    for (const char* name : kShaderFileNames) {
        ASSERT_TRUE(embedded.count(name)) << name;
        EXPECT_EQ(embedded.at(name), onDisk.at(name)) << name;
    }
    for (const char* stage : {"scene.vert.glsl", "scene.geom.glsl", "scene.frag.glsl"}) {
        const std::string text = expandShader(embedded, stage, "#define SHADED smooth\n");
        EXPECT_EQ(text.find("\n#pragma include"), std::string::npos);
        EXPECT_NE(text.find("float attenuation("), std::string::npos);
    }
}

TEST(ViewerOptions, LightMaterialAndFogStrings) {
    const PointLight light = parseLightSpec("1 -2 3.5 1 0.5 0 2 1 0.01 0.0001");
    EXPECT_EQ(light.position, glm::vec3(1.0f, -2.0f, 3.5f));
    EXPECT_EQ(light.color, glm::vec3(1.0f, 0.5f, 0.0f));
    EXPECT_FLOAT_EQ(light.intensity, 2.0f);
    EXPECT_EQ(light.attenuation, glm::vec3(1.0f, 0.01f, 0.0001f));
    const PointLight plain = parseLightSpec("0 0 64");
    EXPECT_EQ(plain.color, glm::vec3(1.0f));
    EXPECT_EQ(plain.attenuation, glm::vec3(1.0f, 0.0f, 0.0f));
    EXPECT_THROW(parseLightSpec("1 2"), std::invalid_argument);
    EXPECT_THROW(parseLightSpec("1 2 x"), std::invalid_argument);
    const Material material = parseMaterialSpec("0.25 0.4 1 100");
    EXPECT_FLOAT_EQ(material.ka, 0.25f);
    EXPECT_FLOAT_EQ(material.kd, 0.4f);
    EXPECT_FLOAT_EQ(material.ks, 1.0f);
    EXPECT_FLOAT_EQ(material.shininess, 100.0f);
    EXPECT_THROW(parseMaterialSpec("1 1 1 0"), std::invalid_argument);
    const FogParams fog = parseFogSpec("1 0 64 512 0.1 0.2 0.3");
    EXPECT_TRUE(fog.enabled);
    EXPECT_FLOAT_EQ(fog.farDistance, 512.0f);
    EXPECT_EQ(fog.color, glm::vec3(0.1f, 0.2f, 0.3f));
    EXPECT_THROW(parseFogSpec("1 0 512 64"), std::invalid_argument);
}

TEST(ViewerOptions, SceneFileOverridesOnlyWhatItNames) {
    RenderSettings defaults;
    defaults.material.kd = 0.7f;
    const SceneDescription scene = parseSceneFile(R"({
        "mode": "gouraud",
        "camera": {"origin": [1, 2, 3], "yaw": 90, "pitch": -10},
        "material": {"ka": 0.1, "n": 64},
        "lights": [{"origin": [0, 0, 100], "color": [1, 0, 0], "intensity": 2, "attenuation": [1, 0, 0.001]},
                   {"origin": [5, 5, 5], "followCamera": true}],
        "fog": {"near": 10, "far": 20, "color": [0, 0, 1]}
    })",
                                                  "scene.json", defaults);
    EXPECT_EQ(scene.settings.mode, ViewMode::Gouraud);
    ASSERT_TRUE(scene.camera);
    EXPECT_EQ(scene.camera->position, glm::vec3(1, 2, 3));
    EXPECT_FLOAT_EQ(scene.camera->pitch, -10.0f);
    EXPECT_FLOAT_EQ(scene.settings.material.ka, 0.1f);
    EXPECT_FLOAT_EQ(scene.settings.material.kd, 0.7f); // kept
    EXPECT_FLOAT_EQ(scene.settings.material.shininess, 64.0f);
    ASSERT_EQ(scene.settings.lights.size(), size_t(2));
    EXPECT_EQ(scene.settings.lights[0].color, glm::vec3(1, 0, 0));
    EXPECT_FLOAT_EQ(scene.settings.lights[0].attenuation.z, 0.001f);
    EXPECT_TRUE(scene.settings.lights[1].followCamera);
    EXPECT_TRUE(scene.settings.fog.enabled);
    EXPECT_FLOAT_EQ(scene.settings.fog.farDistance, 20.0f);

    try {
        parseSceneFile(R"({"lights": [{"color": [1, 1, 1]}]})", "bad.json", defaults);
        FAIL() << "a light without origin was accepted";
    } catch (const std::runtime_error& error) {
        EXPECT_NE(std::string(error.what()).find("bad.json"), std::string::npos);
    }
    EXPECT_THROW(parseSceneFile("{", "broken.json", defaults), std::runtime_error);
    EXPECT_THROW(parseSceneFile(R"({"material": {"ka": "high"}})", "x.json", defaults), std::runtime_error);
}

TEST(ViewerOptions, MapLightEntitiesBecomeInverseSquareLights) {
    const bsp::MapFile map =
        bsp::parseMap("{\n\"classname\" \"worldspawn\"\n}\n"
                      "{\n\"classname\" \"light\"\n\"origin\" \"10 20 30\"\n\"light\" \"300\"\n"
                      "\"_color\" \"1 0.5 0\"\n}\n"
                      "{\n\"classname\" \"light\"\n\"origin\" \"0 0 0\"\n}\n",
                      "lights.map");
    const std::vector<PointLight> lights = lightsFromMap(map);
    ASSERT_EQ(lights.size(), size_t(2));
    EXPECT_EQ(lights[0].position, glm::vec3(10, 20, 30));
    EXPECT_EQ(lights[0].color, glm::vec3(1.0f, 0.5f, 0.0f));
    // 7500·300/255 light units at 1 unit: fatt·Ip at d = 100 is 7500·300 / (255·100²).
    const float expected = 7500.0f * 300.0f / (255.0f * 100.0f * 100.0f);
    EXPECT_NEAR(attenuationFactor(lights[0].attenuation, 100.0f) * lights[0].intensity,
                std::min(1.0f, expected), 1e-5f);
    EXPECT_NEAR(attenuationFactor(lights[0].attenuation, 1000.0f), 7500.0f * 300.0f / (255.0f * 1e6f), 1e-6f);
    EXPECT_EQ(lights[1].color, glm::vec3(1.0f));
}

ViewerOptions parse(std::vector<const char*> arguments) {
    arguments.insert(arguments.begin(), "q3view");
    return parseCommandLine(int(arguments.size()), arguments.data());
}

TEST(ViewerOptions, CommandLineAcceptsSingleAndDoubleDashes) {
    const ViewerOptions options =
        parse({"-fs_basepath",  "/a",       "--fs_basepath", "/b",     "-fs_basegame", "baseoa",
               "--fs_game",     "mod",      "--light",       "0 0 64", "--light",      "1 2 3 1 1 1 0.5",
               "maps/x.bsp",    "--camera", "-100",          "-2.5",   "64",           "-90",
               "-10",           "--size",   "320x240",       "--mode", "phong",        "--material",
               "0.2 0.5 0.5 8", "--fog"});
    EXPECT_EQ(options.bspPath, "maps/x.bsp");
    EXPECT_EQ(options.basePaths, (std::vector<std::string>{"/a", "/b"}));
    EXPECT_EQ(options.baseGame, "baseoa");
    EXPECT_EQ(options.game, "mod");
    EXPECT_EQ(options.lightSpecs.size(), size_t(2));
    ASSERT_TRUE(options.camera);
    EXPECT_EQ(options.camera->position, glm::vec3(-100.0f, -2.5f, 64.0f));
    EXPECT_FLOAT_EQ(options.camera->yaw, -90.0f);
    EXPECT_FLOAT_EQ(options.camera->pitch, 10.0f); // the game's pitch −10 looks up
    EXPECT_EQ(options.width, 320);
    EXPECT_EQ(options.height, 240);
    EXPECT_EQ(options.mode, ViewMode::Phong);
    EXPECT_TRUE(options.fog);
}

TEST(ViewerOptions, CommandLineErrorsAndHelp) {
    const auto exitCode = [](std::vector<const char*> arguments) {
        try {
            parse(std::move(arguments));
        } catch (const CommandLineExit& exit) {
            return exit.code;
        }
        return -1;
    };
    EXPECT_EQ(exitCode({"--help"}), 0);
    EXPECT_NE(exitCode({"x.bsp", "--mode", "sepia"}), 0);
    EXPECT_NE(exitCode({"x.bsp", "--size", "320"}), 0);
    EXPECT_NE(exitCode({"x.bsp", "--light", "1 2"}), 0);
    EXPECT_NE(exitCode({"x.bsp", "--camera", "1", "2", "3"}), 0);
    EXPECT_NE(exitCode({}), 0); // neither a BSP nor a synthetic scene
    EXPECT_NE(exitCode({"--synthetic", "cube"}), 0);
    EXPECT_EQ(parseImageSize("1280x720"), std::make_pair(1280, 720));
    EXPECT_THROW(parseImageSize("0x10"), std::invalid_argument);
}

TEST(ViewerOptions, GameFoldersAreInferredLikeQ3Light) {
    ViewerOptions options = parse({"/games/oa/baseoa/maps/x.bsp"});
    inferGamePaths(options);
    EXPECT_EQ(options.basePaths, (std::vector<std::string>{"/games/oa"}));
    EXPECT_EQ(options.baseGame, "baseoa");
    options = parse({"/games/oa/mymod/maps/x.bsp", "-game", "openarena"});
    inferGamePaths(options);
    EXPECT_EQ(options.baseGame, "baseoa"); // -game wins over the folder name
    options = parse({"/somewhere/x.bsp"});
    inferGamePaths(options);
    EXPECT_TRUE(options.basePaths.empty());
    options = parse({"/games/oa/baseoa/maps/x.bsp", "-fs_basepath", "/other"});
    inferGamePaths(options);
    EXPECT_EQ(options.basePaths, (std::vector<std::string>{"/other"}));
    EXPECT_EQ(options.baseGame, "baseq3");
}

TEST(ViewerOptions, ResolvedSettingsLayerDefaultsSceneAndOptions) {
    ViewerOptions map;
    map.bspPath = "x.bsp";
    const RenderSettings mapSettings = resolveRenderSettings(map);
    EXPECT_FLOAT_EQ(mapSettings.material.ka, 1.0f);  // Ia is the baked light
    ASSERT_EQ(mapSettings.lights.size(), size_t(1)); // the camera light
    EXPECT_TRUE(mapSettings.lights[0].followCamera);

    const auto folder = q3test::tempDir("viewer_scene");
    const std::string scenePath = (folder / "scene.json").string();
    {
        std::FILE* file = std::fopen(scenePath.c_str(), "w");
        ASSERT_NE(file, nullptr);
        std::fputs(R"({"mode": "flat", "material": {"kd": 0.9}, "lights": [{"origin": [1, 2, 3]}]})", file);
        std::fclose(file);
    }
    ViewerOptions synthetic;
    synthetic.synthetic = SyntheticScene::Sphere;
    synthetic.scenePath = scenePath;
    synthetic.mode = ViewMode::Phong;          // the option beats the file
    synthetic.lightSpecs = {"9 9 9", "8 8 8"}; // and replaces its lights
    const RenderSettings settings = resolveRenderSettings(synthetic);
    EXPECT_EQ(settings.mode, ViewMode::Phong);
    EXPECT_FLOAT_EQ(settings.material.ka, 0.2f);
    EXPECT_FLOAT_EQ(settings.material.kd, 0.9f);
    ASSERT_EQ(settings.lights.size(), size_t(2));
    EXPECT_EQ(settings.lights[1].position, glm::vec3(8.0f));

    ViewerOptions many = map;
    for (int i = 0; i < kMaxLights + 3; ++i)
        many.lightSpecs.push_back("0 0 " + std::to_string(i));
    EXPECT_EQ(resolveRenderSettings(many).lights.size(), size_t(kMaxLights));
}

TEST(ViewerBspScene, SpawnCameraUsesTheFirstDeathmatchSpawn) {
    const auto entities =
        bsp::parseEntities("{\n\"classname\" \"info_player_start\"\n\"origin\" \"1 1 1\"\n}\n"
                           "{\n\"classname\" \"info_player_deathmatch\"\n\"origin\" \"10 20 30\"\n"
                           "\"angle\" \"180\"\n}\n",
                           "e");
    const std::optional<Camera> camera = spawnCamera(entities);
    ASSERT_TRUE(camera);
    EXPECT_EQ(camera->position, glm::vec3(10.0f, 20.0f, 30.0f + 35.0f));
    EXPECT_FLOAT_EQ(camera->yaw, 180.0f);
    EXPECT_FALSE(spawnCamera(bsp::parseEntities("{\n\"classname\" \"worldspawn\"\n}\n", "e")));
}

TEST(ViewerBspScene, SurfacesBecomeBatchesWithShiftedBakedLight) {
    const bsp::Bsp map = twoSurfaceBsp(100);
    BspSceneOptions options;
    options.overbrightShift = 1;
    const Scene scene = buildBspScene(map, nullptr, nullptr, options);
    EXPECT_EQ(scene.vertices.size(), size_t(7));
    EXPECT_EQ(scene.triangleCount(), size_t(3));
    ASSERT_EQ(scene.surfaces.size(), size_t(2));
    EXPECT_EQ(scene.surfaces[1].firstVertex, 4u);
    EXPECT_EQ(scene.lightmapPageCount, 1);
    EXPECT_EQ(scene.lightmapPages[0], 200); // 100 shifted left by 1
    EXPECT_FLOAT_EQ(scene.vertices[0].lightmapLayer, 0.0f);
    EXPECT_FLOAT_EQ(scene.vertices[4].lightmapLayer, kBakedFromVertexColor);
    EXPECT_EQ(scene.vertices[4].color, (std::array<uint8_t, 4>{200, 120, 40, 255}));
    // No file system: one checker texture shared by both surfaces.
    ASSERT_GE(scene.textures.size(), size_t(1));
    EXPECT_EQ(scene.textures[0].width, 64);
    ASSERT_TRUE(scene.spawn);
    EXPECT_FLOAT_EQ(scene.spawn->yaw, 45.0f);
}

TEST(ViewerBspScene, DefaultOverbrightIsTheGamesInAWindow) {
    // mapOverBrightBits 2 with no display overbright bits: the light is shifted by 2 at load, so a luxel
    // of 50 shows as 200 and one of 100 saturates.
    EXPECT_EQ(overbrightShift(2, 0), 2);
    EXPECT_EQ(overbrightShift(2, 1), 1);
    EXPECT_EQ(overbrightShift(1, 2), 0);
    const Scene dim = buildBspScene(twoSurfaceBsp(50), nullptr, nullptr);
    EXPECT_EQ(dim.lightmapPages[0], 200);
    const Scene bright = buildBspScene(twoSurfaceBsp(100), nullptr, nullptr);
    EXPECT_EQ(bright.lightmapPages[0], 255);
}

TEST(ViewerBspScene, TextureNameComesFromTheFirstNonLightmapStage) {
    bsp::ShaderLibrary shaders;
    shaders.addScript("textures/a/wall\n{\n{\nmap $lightmap\n}\n{\nmap textures/a/wall_d.tga\n"
                      "blendFunc filter\n}\n}\ntextures/a/bare\n{\nsurfaceparm nomarks\n}\n",
                      "scripts/a.shader");
    EXPECT_EQ(surfaceTextureName(&shaders, "textures/a/wall"), "textures/a/wall_d.tga");
    EXPECT_EQ(surfaceTextureName(&shaders, "textures/a/bare"), "textures/a/bare");
    EXPECT_EQ(surfaceTextureName(&shaders, "textures/a/none"), "textures/a/none");
    EXPECT_EQ(surfaceTextureName(nullptr, "textures/a/wall"), "textures/a/wall");
}

TEST(ViewerDiff, PerSurfaceMeanAbsoluteDifference) {
    const bsp::Bsp a = twoSurfaceBsp(100);
    bsp::Bsp b = twoSurfaceBsp(130);
    b.drawVerts[5].color[0] = 130; // one of three vertices of the vertex-lit triangle: +30 on red
    const std::vector<SurfaceDifference> differences = surfaceLightingDifference(a, b);
    ASSERT_EQ(differences.size(), size_t(2));
    EXPECT_TRUE(differences[0].comparable);
    EXPECT_NEAR(differences[0].meanAbsolute, 30.0f, 1e-4f);
    EXPECT_NEAR(differences[1].meanAbsolute, 30.0f / 3.0f / 3.0f, 1e-4f);
    EXPECT_NEAR(surfaceLightingDifference(a, a)[0].meanAbsolute, 0.0f, 1e-6f);
    bsp::Bsp fewer = a;
    fewer.surfaces.pop_back();
    EXPECT_FALSE(surfaceLightingDifference(a, fewer)[1].comparable);

    Scene scene = buildBspScene(a, nullptr, nullptr);
    applyHeatColors(scene, differences, 30.0f);
    EXPECT_EQ(scene.vertices[0].heat, heatColor(1.0f));
    EXPECT_EQ(scene.vertices[6].heat, heatColor(30.0f / 9.0f / 30.0f));
}

TEST(ViewerDiff, HeatRampRunsFromBlueToRed) {
    EXPECT_EQ(heatColor(0.0f), glm::vec3(0, 0, 1));
    EXPECT_EQ(heatColor(0.5f), glm::vec3(0, 1, 0));
    EXPECT_EQ(heatColor(1.0f), glm::vec3(1, 0, 0));
    EXPECT_EQ(heatColor(7.0f), glm::vec3(1, 0, 0));
    EXPECT_EQ(heatColor(-1.0f), glm::vec3(0, 0, 1));
}

TEST(ViewerDiff, LightmapSamplingIsBilinearAtTexelCentres) {
    bsp::Bsp map = twoSurfaceBsp(0);
    // Luxel (0, 0) = 0 and (1, 0) = 200 (red); vertex 0 halfway between their centres.
    map.lightmaps[3] = 200;
    map.drawVerts[0].lightmap[0] = 1.0f / bsp::kLightmapSize;
    map.drawVerts[0].lightmap[1] = 0.5f / bsp::kLightmapSize;
    EXPECT_NEAR(bakedLightAtVertex(map, 0, 0).r, 100.0f, 1e-3f);
    EXPECT_NEAR(bakedLightAtVertex(map, 1, 0).g, 60.0f, 1e-6f); // vertex colour
}

} // namespace
