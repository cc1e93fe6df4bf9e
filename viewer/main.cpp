// q3view: loads a BSP (or a synthetic scene) and shows it in a window, or renders one screenshot off screen.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <thread>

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
#include "live_preview.h"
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

// The BSP the viewer shows: the argument, or for --relight the .bsp beside the .map.
std::string shownBspPath(const ViewerOptions& options) {
    if (!options.relightOptions) return options.bspPath;
    return std::filesystem::path(options.bspPath).replace_extension(".bsp").string();
}

// Loads maps into scenes with one file system and one shader library (parsing the scripts is the slow part).
class MapLoader {
  public:
    explicit MapLoader(const ViewerOptions& options) : options_(options) {
        ViewerOptions located = options;
        located.bspPath = shownBspPath(options);
        inferGamePaths(located);
        if (located.basePaths.empty()) {
            located.basePaths.push_back(".");
            spdlog::warn("no -fs_basepath and the BSP is not in a GAME/maps folder: looking for data in .");
        }
        fileSystem_.emplace(bsp::FileSystemOptions{located.basePaths, located.baseGame, located.game});
        spdlog::info("file system: {} (base game {})", fmt::join(fileSystem_->searchFolders(), ", "),
                     located.baseGame);
        shaders_ = bsp::ShaderLibrary::loadAll(*fileSystem_);
    }

    Scene load(const std::string& path) const {
        const bsp::Bsp map = loadBsp(path, *fileSystem_);
        spdlog::info("{}: {} surfaces, {} lightmap pages, {} shaders in the scripts", path,
                     map.surfaces.size(), map.numLightmaps(), shaders_.size());
        BspSceneOptions sceneOptions;
        sceneOptions.overbrightShift = options_.overbrightShift.value_or(
            overbrightShift(options_.mapOverBrightBits, options_.overbrightBits));
        sceneOptions.patchSegments = options_.patchSegments;
        sceneOptions.picmip = options_.picmip;
        Scene scene = buildBspScene(map, &*fileSystem_, &shaders_, sceneOptions);
        if (!options_.diffPath.empty()) {
            const bsp::Bsp other = loadBsp(options_.diffPath, *fileSystem_);
            const std::vector<SurfaceDifference> differences = surfaceLightingDifference(map, other);
            applyHeatColors(scene, differences, options_.diffScale);
            float largest = 0.0f;
            for (const SurfaceDifference& difference : differences)
                largest = std::max(largest, difference.meanAbsolute);
            spdlog::info("diff against {}: largest per-surface mean |difference| {:.2f} (full red at {})",
                         options_.diffPath, largest, options_.diffScale);
        }
        return scene;
    }

  private:
    const ViewerOptions& options_;
    std::optional<bsp::FileSystem> fileSystem_;
    bsp::ShaderLibrary shaders_;
};

Camera mapCamera(const Scene& scene) {
    if (scene.spawn) return *scene.spawn;
    const auto [low, high] = scene.bounds();
    Camera overview;
    overview.position = (low + high) * 0.5f;
    spdlog::warn("no spawn point; starting at the centre of the map");
    return overview;
}

// Writes the image through a temporary file in the same folder, so a reader never sees half an image.
void writeScreenshot(const std::string& path, const RgbaImage& image) {
    const std::filesystem::path target(path);
    const std::filesystem::path partial =
        target.parent_path() / ("." + target.stem().string() + ".partial" + target.extension().string());
    writeRgbaImage(partial.string(), image);
    std::filesystem::rename(partial, target);
}

// Headless: one screenshot, or with --watch/--relight one after every reload (until --reloads of them).
int renderHeadless(const ViewerOptions& options, Scene scene, const Camera& camera,
                   const RenderSettings& settings, const ShaderSources& sources, LivePreview* preview) {
    HeadlessRenderer renderer(options.width, options.height, sources);
    spdlog::debug("OSMesa renderer: {}", renderer.rendererName());
    renderer.setScene(scene);
    RgbaImage image = renderer.render(camera, settings);
    writeScreenshot(options.screenshotPath, image);
    spdlog::info("wrote {} ({}x{}, mode {})", options.screenshotPath, options.width, options.height,
                 viewModeName(settings.mode));
    if (!options.comparePath.empty()) {
        const RgbaImage reference = readRgbaImage(options.comparePath);
        if (reference.width != image.width || reference.height != image.height)
            throw std::runtime_error(options.comparePath + ": " + std::to_string(reference.width) + "x" +
                                     std::to_string(reference.height) + ", not the screenshot's size");
        const ImageDifference difference = meanAbsoluteDifference(image, reference);
        // One line a script can read: the mean |difference| per channel, 0..255.
        std::printf("mean absolute difference R %.2f G %.2f B %.2f mean %.2f (against %s)\n", difference.red,
                    difference.green, difference.blue, difference.mean(), options.comparePath.c_str());
    }
    for (int reloads = 0; preview != nullptr && (options.reloads == 0 || reloads < options.reloads);) {
        std::optional<Scene> next = preview->poll();
        if (!next) {
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
            continue;
        }
        renderer.setScene(*next);
        writeScreenshot(options.screenshotPath, renderer.render(camera, settings));
        ++reloads;
        spdlog::info("wrote {} after reload {} ({})", options.screenshotPath, reloads, preview->status());
    }
    return 0;
}

int run(const ViewerOptions& options, const char* executable) {
    std::optional<Camera> sceneCamera;
    RenderSettings settings = resolveRenderSettings(options, &sceneCamera);
    settings.overbrightBits = options.overbrightBits;
    settings.gamma = options.gamma;
    settings.time = options.time;

    Scene scene;
    std::optional<Camera> defaultCamera;
    std::unique_ptr<MapLoader> loader;
    std::unique_ptr<LivePreview> preview;
    if (options.synthetic != SyntheticScene::None) {
        scene = syntheticScene(options);
        defaultCamera = syntheticCamera();
    } else {
        loader = std::make_unique<MapLoader>(options);
        const std::string bspPath = shownBspPath(options);
        if (options.relightOptions && !std::filesystem::is_regular_file(options.bspPath))
            throw bsp::FormatError(options.bspPath, "no such .map to relight");
        if (options.relightOptions && !std::filesystem::exists(bspPath))
            throw bsp::FormatError(bspPath,
                                   "no BSP beside the .map (compile it first; --relight runs -light only)");
        scene = loader->load(bspPath);
        defaultCamera = mapCamera(scene);
        if (options.watch || options.relightOptions) {
            LivePreview::Options live;
            live.bspPath = bspPath;
            live.relightOptions = options.relightOptions;
            live.mapPath = options.bspPath;
            live.q3light = findQ3light(options.q3lightPath, executable);
            preview = std::make_unique<LivePreview>(
                live, [&loader](const std::string& path) { return loader->load(path); });
        }
    }
    spdlog::info("{} triangles, {} textures", scene.triangleCount(), scene.textures.size());

    Camera camera = options.camera ? *options.camera : sceneCamera ? *sceneCamera : *defaultCamera;
    if (options.fovX) camera.fovX = *options.fovX;
    const ShaderSources sources =
        options.shaderDir.empty() ? embeddedShaderSources() : loadShaderSources(options.shaderDir);

    if (!options.screenshotPath.empty())
        return renderHeadless(options, std::move(scene), camera, settings, sources, preview.get());
    WindowOptions windowOptions;
    windowOptions.width = options.width;
    windowOptions.height = options.height;
    windowOptions.diffAvailable = !options.diffPath.empty();
    windowOptions.shaderDir = options.shaderDir;
    windowOptions.frames = options.frames;
    windowOptions.animate = options.time == 0.0;
    return runWindow(std::move(scene), settings, camera, sources, windowOptions, preview.get());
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
        return run(options, argv[0]);
    } catch (const std::exception& error) {
        spdlog::error("{}", error.what());
        return 1;
    }
}
