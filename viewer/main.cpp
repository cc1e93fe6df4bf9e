// q3view: loads a BSP (or a synthetic scene) and shows it in a window, or renders one screenshot off screen.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include <spdlog/fmt/ranges.h>
#include <spdlog/spdlog.h>

#include "bsp/bsp.h"
#include "bsp/error.h"
#include "bsp/filesystem.h"
#include "bsp/shader_script.h"
#include "bsp_scene.h"
#include "command_line.h"
#include "headless.h"
#include "lighting_diff.h"
#include "mesh.h"
#include "shader_sources.h"
#include "window_app.h"

namespace {

using namespace q3view;

constexpr float kSyntheticRadius = 64.0f; // map units
constexpr glm::vec3 kDefaultObjectColor{0.8f, 0.5f, 0.3f};

Camera syntheticCamera() {
    Camera camera;
    camera.position = {-300.0f, 0.0f, 0.0f};
    camera.fovX = 40.0f;
    return camera;
}

Scene syntheticScene(const ViewerOptions& options) {
    Scene scene;
    const glm::vec3 color = options.objectColor.value_or(kDefaultObjectColor);
    if (options.synthetic == SyntheticScene::Sphere) {
        scene.addMesh(makeUvSphere(glm::vec3(0.0f), kSyntheticRadius, options.sphereSegments,
                                   std::max(2, options.sphereSegments / 2)),
                      -1, color);
    } else {
        // Facing the default camera (normal −x).
        scene.addMesh(makePlane(glm::vec3(0.0f), {0.0f, 0.0f, 1.0f}, {0.0f, 1.0f, 0.0f},
                                2.0f * kSyntheticRadius, 2.0f * kSyntheticRadius, 16),
                      -1, color);
    }
    return scene;
}

// A BSP from disk, or else through the game file system (a virtual path inside the pk3s).
bsp::Bsp loadBsp(const std::string& path, const bsp::FileSystem& fileSystem) {
    if (std::filesystem::exists(path)) return bsp::readBsp(path);
    if (std::optional<std::vector<uint8_t>> bytes = fileSystem.read(path))
        return bsp::parseBsp(*bytes, fileSystem.describe(path));
    throw bsp::FormatError(path, "no such file on disk or in the game file system");
}

int run(const ViewerOptions& options) {
    std::optional<Camera> sceneCamera;
    RenderSettings settings = resolveRenderSettings(options, &sceneCamera);
    settings.overbrightBits = options.overbrightBits;
    settings.gamma = options.gamma;
    settings.time = options.time;

    Scene scene;
    std::optional<Camera> defaultCamera;
    if (options.synthetic != SyntheticScene::None) {
        scene = syntheticScene(options);
        defaultCamera = syntheticCamera();
    } else {
        ViewerOptions located = options;
        inferGamePaths(located);
        if (located.basePaths.empty()) {
            located.basePaths.push_back(".");
            spdlog::warn("no -fs_basepath and the BSP is not in a GAME/maps folder: looking for data in .");
        }
        const bsp::FileSystem fileSystem(
            bsp::FileSystemOptions{located.basePaths, located.baseGame, located.game});
        spdlog::info("file system: {} (base game {})", fmt::join(fileSystem.searchFolders(), ", "),
                     located.baseGame);
        const bsp::Bsp map = loadBsp(options.bspPath, fileSystem);
        const bsp::ShaderLibrary shaders = bsp::ShaderLibrary::loadAll(fileSystem);
        spdlog::info("{}: {} surfaces, {} lightmap pages, {} shaders in the scripts", options.bspPath,
                     map.surfaces.size(), map.numLightmaps(), shaders.size());
        BspSceneOptions sceneOptions;
        sceneOptions.overbrightShift = options.overbrightShift.value_or(
            overbrightShift(options.mapOverBrightBits, options.overbrightBits));
        sceneOptions.patchSegments = options.patchSegments;
        scene = buildBspScene(map, &fileSystem, &shaders, sceneOptions);
        if (!options.diffPath.empty()) {
            const bsp::Bsp other = loadBsp(options.diffPath, fileSystem);
            const std::vector<SurfaceDifference> differences = surfaceLightingDifference(map, other);
            applyHeatColors(scene, differences, options.diffScale);
            float largest = 0.0f;
            for (const SurfaceDifference& difference : differences)
                largest = std::max(largest, difference.meanAbsolute);
            spdlog::info("diff against {}: largest per-surface mean |difference| {:.2f} (full red at {})",
                         options.diffPath, largest, options.diffScale);
        }
        defaultCamera = scene.spawn;
        if (!defaultCamera) {
            const auto [low, high] = scene.bounds();
            Camera overview;
            overview.position = (low + high) * 0.5f;
            defaultCamera = overview;
            spdlog::warn("no spawn point; starting at the centre of the map");
        }
    }
    spdlog::info("{} triangles, {} textures", scene.triangleCount(), scene.textures.size());

    Camera camera = options.camera ? *options.camera : sceneCamera ? *sceneCamera : *defaultCamera;
    if (options.fovX) camera.fovX = *options.fovX;
    const ShaderSources sources =
        options.shaderDir.empty() ? embeddedShaderSources() : loadShaderSources(options.shaderDir);

    if (!options.screenshotPath.empty()) {
        HeadlessRenderer renderer(options.width, options.height, sources);
        spdlog::debug("OSMesa renderer: {}", renderer.rendererName());
        renderer.setScene(scene);
        const RgbaImage image = renderer.render(camera, settings);
        writeRgbaImage(options.screenshotPath, image);
        spdlog::info("wrote {} ({}x{}, mode {})", options.screenshotPath, options.width, options.height,
                     viewModeName(settings.mode));
        if (!options.comparePath.empty()) {
            const ImageDifference difference =
                meanAbsoluteDifference(image, readRgbaImage(options.comparePath));
            // One line a script can read: the mean |difference| per channel, 0..255.
            std::printf("mean absolute difference R %.2f G %.2f B %.2f mean %.2f (against %s)\n",
                        difference.red, difference.green, difference.blue, difference.mean(),
                        options.comparePath.c_str());
        }
        return 0;
    }
    WindowOptions windowOptions;
    windowOptions.width = options.width;
    windowOptions.height = options.height;
    windowOptions.diffAvailable = !options.diffPath.empty();
    windowOptions.shaderDir = options.shaderDir;
    windowOptions.frames = options.frames;
    return runWindow(scene, settings, camera, sources, windowOptions);
}

} // namespace

int main(int argc, char** argv) {
    ViewerOptions options;
    try {
        options = parseCommandLine(argc, argv);
    } catch (const CommandLineExit& exit) {
        std::fputs(exit.message.c_str(), exit.code == 0 ? stdout : stderr);
        if (exit.code == 0) std::fputs(windowKeyHelp(), stdout);
        std::fputc('\n', exit.code == 0 ? stdout : stderr);
        return exit.code;
    }
    spdlog::set_level(options.verbose ? spdlog::level::debug : spdlog::level::info);
    try {
        return run(options);
    } catch (const std::exception& error) {
        spdlog::error("{}", error.what());
        return 1;
    }
}
