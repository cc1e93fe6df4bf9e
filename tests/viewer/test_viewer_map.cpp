// q3view on a real map: OpenArena's oacmpdm5 (read from the pk3s), rendered headless from its spawn point.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "bsp/bsp.h"
#include "bsp/shader_script.h"
#include "bsp_scene.h"
#include "headless.h"
#include "lighting_diff.h"
#include "tests/support/test_support.h"

namespace {

using namespace q3view;

constexpr int kWidth = 320;
constexpr int kHeight = 240;

struct LoadedMap {
    bsp::Bsp map;
    bsp::ShaderLibrary shaders;
    Scene scene;
};

// Loaded once per process: parsing every shader script is the slow part.
const LoadedMap& oacmpdm5() {
    static const LoadedMap loaded = [] {
        LoadedMap result;
        const std::vector<uint8_t> bytes = q3test::readOpenArena("maps/oacmpdm5.bsp");
        result.map = bsp::parseBsp(bytes, "maps/oacmpdm5.bsp");
        result.shaders = bsp::ShaderLibrary::loadAll(q3test::openArena());
        result.scene = buildBspScene(result.map, &q3test::openArena(), &result.shaders);
        return result;
    }();
    return loaded;
}

float luminance(const RgbaImage& image, int x, int y) {
    const uint8_t* p = image.at(x, y);
    return 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2];
}

float meanLuminance(const RgbaImage& image) {
    double sum = 0.0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            sum += luminance(image, x, y);
    return float(sum / (double(image.width) * image.height));
}

RgbaImage renderFromSpawn(const Scene& scene, const RenderSettings& settings) {
    HeadlessRenderer renderer(kWidth, kHeight);
    renderer.setScene(scene);
    return renderer.render(*oacmpdm5().scene.spawn, settings);
}

TEST(ViewerMap, SceneHasGeometryTexturesAndASpawnInsideTheMap) {
    const LoadedMap& loaded = oacmpdm5();
    EXPECT_GT(loaded.scene.triangleCount(), size_t(1000));
    EXPECT_GT(loaded.scene.textures.size(), size_t(5));
    EXPECT_EQ(loaded.scene.lightmapPageCount, loaded.map.numLightmaps());
    size_t checkers = 0;
    for (const TextureImage& texture : loaded.scene.textures)
        if (texture.width == 64 && texture.height == 64 && texture.rgba[1] == 0 && texture.rgba[0] == 255)
            ++checkers;
    EXPECT_LT(checkers * 4, loaded.scene.textures.size()) << "most textures should load from the pk3s";
    ASSERT_TRUE(loaded.scene.spawn);
    const auto [low, high] = loaded.scene.bounds();
    const glm::vec3 eye = loaded.scene.spawn->position;
    for (int axis = 0; axis < 3; ++axis) {
        EXPECT_GT(eye[axis], low[axis]);
        EXPECT_LT(eye[axis], high[axis]);
    }
}

TEST(ViewerMap, EngineViewIsCoveredAndTexturesVary) {
    RenderSettings settings;
    settings.clearColor = {1.0f, 0.0f, 1.0f}; // a colour the map does not have: uncovered pixels show it
    settings.mode = ViewMode::Engine;
    const RgbaImage engine = renderFromSpawn(oacmpdm5().scene, settings);
    int uncovered = 0;
    std::set<uint32_t> colours;
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x) {
            const uint8_t* p = engine.at(x, y);
            if (p[0] == 255 && p[1] == 0 && p[2] == 255) ++uncovered;
            colours.insert(uint32_t(p[0]) << 16 | uint32_t(p[1]) << 8 | p[2]);
        }
    EXPECT_LT(uncovered, kWidth * kHeight / 200); // a closed map: geometry (or sky) everywhere
    EXPECT_GT(colours.size(), size_t(500));
    EXPECT_GT(meanLuminance(engine), 5.0f);

    settings.mode = ViewMode::Texture;
    const RgbaImage texture = renderFromSpawn(oacmpdm5().scene, settings);
    const float mean = meanLuminance(texture);
    double variance = 0.0;
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x)
            variance += std::pow(luminance(texture, x, y) - mean, 2.0);
    EXPECT_GT(std::sqrt(variance / (kWidth * kHeight)), 10.0);
    // Textures alone are brighter than textures × baked light below 128 (most of a lit map).
    EXPECT_GT(mean, meanLuminance(engine));
}

TEST(ViewerMap, RealLightmapsAreDarkerThanAUniformFullLightmap) {
    // Every luxel 128: shifted by the overbright bit to 256, clamped to 255, i.e. white. A real lightmap can
    // only be darker or equal (its shifted values are ≤ 255), so engine = texture × lightmap can only drop.
    bsp::Bsp uniform = oacmpdm5().map;
    std::fill(uniform.lightmaps.begin(), uniform.lightmaps.end(), uint8_t(128));
    const Scene uniformScene = buildBspScene(uniform, &q3test::openArena(), &oacmpdm5().shaders);
    RenderSettings settings;
    settings.mode = ViewMode::Engine;
    const RgbaImage real = renderFromSpawn(oacmpdm5().scene, settings);
    const RgbaImage full = renderFromSpawn(uniformScene, settings);
    int brighter = 0, differing = 0;
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x)
            for (int c = 0; c < 3; ++c) {
                const int delta = int(real.at(x, y)[c]) - int(full.at(x, y)[c]);
                if (delta > 1) ++brighter;
                if (delta != 0) ++differing;
            }
    EXPECT_EQ(brighter, 0);
    EXPECT_GT(differing, kWidth * kHeight); // over a third of the channel values changed
    EXPECT_LT(meanLuminance(real), meanLuminance(full) - 10.0f);

    settings.mode = ViewMode::Lightmap;
    const RgbaImage uniformBaked = renderFromSpawn(uniformScene, settings);
    int white = 0;
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x)
            if (uniformBaked.at(x, y)[0] == 255 && uniformBaked.at(x, y)[1] == 255 &&
                uniformBaked.at(x, y)[2] == 255)
                ++white;
    EXPECT_GT(white, kWidth * kHeight / 2);
}

TEST(ViewerMap, DynamicModesAddToTheBakedLight) {
    // Ka = 1 and no light give the baked term Ia·Od alone; the camera light's terms are ≥ 0.
    RenderSettings settings;
    settings.material = {1.0f, 0.6f, 0.3f, 32.0f, glm::vec3(1.0f)};
    settings.mode = ViewMode::Phong;
    const RgbaImage engine = renderFromSpawn(oacmpdm5().scene, settings);
    PointLight light;
    light.followCamera = true;
    light.attenuation = {1.0f, 0.0f, 1.0f / (512.0f * 512.0f)};
    settings.lights = {light};
    for (ViewMode mode : {ViewMode::Flat, ViewMode::Gouraud, ViewMode::Phong}) {
        settings.mode = mode;
        const RgbaImage lit = renderFromSpawn(oacmpdm5().scene, settings);
        int darker = 0;
        for (int y = 0; y < kHeight; ++y)
            for (int x = 0; x < kWidth; ++x)
                for (int c = 0; c < 3; ++c)
                    if (int(lit.at(x, y)[c]) < int(engine.at(x, y)[c]) - 1) ++darker;
        EXPECT_EQ(darker, 0) << viewModeName(mode);
        EXPECT_GT(meanLuminance(lit), meanLuminance(engine) + 5.0f) << viewModeName(mode);
    }
}

TEST(ViewerMap, DiffViewColoursChangedSurfacesHot) {
    const LoadedMap& loaded = oacmpdm5();
    bsp::Bsp brighter = loaded.map;
    // Page 0 gets +60 on every byte (clamped); the other pages stay.
    for (size_t i = 0; i < size_t(bsp::kLightmapBytes); ++i)
        brighter.lightmaps[i] = uint8_t(std::min(255, brighter.lightmaps[i] + 60));
    const std::vector<SurfaceDifference> differences = surfaceLightingDifference(loaded.map, brighter);
    int changed = 0, unchanged = 0;
    for (const SurfaceDifference& difference : differences) {
        const bsp::Surface& surface = loaded.map.surfaces[size_t(difference.surface)];
        ASSERT_EQ(difference.comparable, surface.numVerts > 0) << "surface " << difference.surface;
        if (!difference.comparable) continue;
        if (surface.lightmapNum == 0) {
            EXPECT_GT(difference.meanAbsolute, 20.0f) << "surface " << difference.surface;
            EXPECT_LE(difference.meanAbsolute, 60.0f + 1e-3f);
            ++changed;
        } else {
            EXPECT_EQ(difference.meanAbsolute, 0.0f) << "surface " << difference.surface;
            ++unchanged;
        }
    }
    EXPECT_GT(changed, 0);
    EXPECT_GT(unchanged, 0);

    Scene scene = loaded.scene;
    applyHeatColors(scene, differences, 60.0f);
    RenderSettings settings;
    settings.mode = ViewMode::Diff;
    const RgbaImage image = renderFromSpawn(scene, settings);
    int blue = 0;
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x) {
            const uint8_t* p = image.at(x, y);
            if (p[2] > 60 && p[0] < 10 && p[1] < 10) ++blue;
        }
    EXPECT_GT(blue, 0); // unchanged surfaces: the cold end of the ramp
}

} // namespace
