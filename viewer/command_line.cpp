#include "command_line.h"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "bsp/map_file.h"
#include "scene_file.h"

namespace q3view {

namespace {

// "-fs_basepath" → "--fs_basepath": single-dash long options as q3map2 spells them. Short flags ("-h") and
// negative numbers ("-64", "-.5") are left alone.
std::string normaliseDashes(const std::string& argument) {
    if (argument.size() > 2 && argument[0] == '-' && std::isalpha(static_cast<unsigned char>(argument[1])))
        return "-" + argument;
    return argument;
}

glm::vec3 parseColorTriple(const std::string& text, const char* what) {
    const std::vector<float> n = parseNumbers(text, what);
    if (n.size() != 3) throw std::invalid_argument(std::string(what) + " takes \"r g b\"");
    return {n[0], n[1], n[2]};
}

void validateDisplayOptions(const ViewerOptions& options) {
    if (options.overbrightShift && (*options.overbrightShift < 0 || *options.overbrightShift > 4))
        throw std::invalid_argument("--overbright-shift takes 0..4");
    if (options.mapOverBrightBits < 0 || options.mapOverBrightBits > 4)
        throw std::invalid_argument("--map-overbright-bits takes 0..4");
    if (options.overbrightBits < 0 || options.overbrightBits > 2)
        throw std::invalid_argument("--overbright-bits takes 0..2");
    if (!(options.gamma >= 0.5f && options.gamma <= 3.0f))
        throw std::invalid_argument("--gamma takes 0.5..3");
    if (!std::isfinite(options.time)) throw std::invalid_argument("--time takes seconds");
    if (!options.comparePath.empty() && options.screenshotPath.empty())
        throw std::invalid_argument("--compare needs --screenshot");
    if (options.reloads < 0) throw std::invalid_argument("--reloads takes a count >= 0");
    if (options.relightOptions && options.synthetic != SyntheticScene::None)
        throw std::invalid_argument("--relight needs a .map, not a synthetic scene");
    if (options.relightOptions && options.watch)
        throw std::invalid_argument("--relight watches the .map already; --watch is for a .bsp");
}

// The options of the game's look (camera convention, overbright, gamma, picmip, time, comparison) and of
// the live preview, and the text of those that need converting after parsing.
struct EngineOptionText {
    std::string viewpos;
    int overbrightShift = -1;
    std::string relight;
};

void addEngineOptions(CLI::App& app, ViewerOptions& options, EngineOptionText& text) {
    app.add_option("--viewpos", text.viewpos,
                   "camera as the game's viewpos prints it: \"(X Y Z) : YAW [PITCH]\"");
    app.add_option("--map-overbright-bits", options.mapOverBrightBits, "r_mapOverBrightBits (default 2)");
    app.add_option("--overbright-bits", options.overbrightBits,
                   "the display's overbright bits: 0 a window (default), 1 hardware gamma");
    app.add_option("--overbright-shift", text.overbrightShift, "explicit load shift of the baked light");
    app.add_option("--gamma", options.gamma, "the display's gamma, r_gamma (default 1)");
    app.add_option("--picmip", options.picmip,
                   "halve the engine mode's textures N times, as r_picmip (default 0)");
    app.add_option("--time", options.time, "shader time of a screenshot, seconds (default 0)");
    app.add_option("--compare", options.comparePath, "with --screenshot: print the mean |difference| to REF");
    app.add_flag("--watch", options.watch, "reload the BSP when it changes on disk");
    app.add_option("--relight", text.relight,
                   "\"OPTIONS\": the argument is a .map; run q3light -light OPTIONS on save");
    app.add_option("--q3light", options.q3lightPath, "the q3light executable --relight runs");
    app.add_option("--reloads", options.reloads,
                   "with --screenshot and --watch/--relight: exit after this many reloads (0: never)");
}

void applyEngineOptions(const CLI::App& app, const EngineOptionText& text, ViewerOptions& options) {
    if (!text.viewpos.empty()) options.camera = parseViewpos(text.viewpos);
    if (app.count("--overbright-shift") > 0) options.overbrightShift = text.overbrightShift;
    if (app.count("--relight") > 0) options.relightOptions = text.relight;
    validateDisplayOptions(options);
}

} // namespace

Camera gameCamera(float x, float y, float z, float yaw, float pitch) {
    Camera camera;
    camera.position = {x, y, z};
    camera.yaw = yaw;
    camera.pitch = -pitch; // q3view's pitch is positive up
    return camera;
}

Camera parseViewpos(const std::string& text) {
    std::string numbersOnly;
    for (char c : text)
        numbersOnly += c == '(' || c == ')' || c == ':' || c == ',' ? ' ' : c;
    const std::vector<float> n = parseNumbers(numbersOnly, "--viewpos");
    if (n.size() != 4 && n.size() != 5)
        throw std::invalid_argument("--viewpos takes what viewpos prints: \"(X Y Z) : YAW\" [PITCH], got '" +
                                    text + "'");
    return gameCamera(n[0], n[1], n[2], n[3], n.size() == 5 ? n[4] : 0.0f);
}

std::pair<int, int> parseImageSize(const std::string& text) {
    const size_t x = text.find_first_of("xX");
    if (x == std::string::npos) throw std::invalid_argument("--size takes WIDTHxHEIGHT, got '" + text + "'");
    const std::vector<float> width = parseNumbers(text.substr(0, x), "--size");
    const std::vector<float> height = parseNumbers(text.substr(x + 1), "--size");
    if (width.size() != 1 || height.size() != 1 || width[0] < 1 || height[0] < 1 || width[0] > 16384 ||
        height[0] > 16384 || width[0] != float(int(width[0])) || height[0] != float(int(height[0])))
        throw std::invalid_argument("--size takes WIDTHxHEIGHT (1..16384), got '" + text + "'");
    return {int(width[0]), int(height[0])};
}

ViewerOptions parseCommandLine(int argc, const char* const* argv) {
    std::vector<std::string> arguments;
    for (int i = 1; i < argc; ++i) {
        // The value of --relight is q3light's own command line: passed on as written.
        const bool relightValue = !arguments.empty() && arguments.back() == "--relight";
        arguments.push_back(relightValue ? std::string(argv[i]) : normaliseDashes(argv[i]));
    }

    ViewerOptions options;
    CLI::App app{"q3view: Quake 3 BSP viewer with baked and dynamic (Phong) lighting", "q3view"};
    std::string mode, size, synthetic, ambient, objectColor, material, fogSpec, gameName;
    std::vector<float> camera;
    EngineOptionText engineText;
    float fov = 0.0f;
    // A repeated option replaces the earlier value (scripts append overrides); --light and -fs_basepath
    // collect every occurrence instead.
    app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
    app.add_option("bsp", options.bspPath,
                   "BSP file (or virtual path such as maps/x.bsp in the game's pk3s)");
    app.add_option("--mode", mode, "engine|lightmap|texture|flat|gouraud|phong|diff");
    app.add_option("--screenshot", options.screenshotPath, "render off screen (OSMesa) to this PNG and exit");
    app.add_option("--size", size, "image or window size WIDTHxHEIGHT (default 1280x720)");
    app.add_option("--camera", camera, "camera X Y Z YAW PITCH (degrees; pitch as the game: positive down)")
        ->expected(5);
    app.add_option("--fov", fov, "horizontal field of view, degrees (default 90)");
    app.add_option("--light", options.lightSpecs, "dynamic light \"x y z [r g b [intensity [c1 c2 c3]]]\"")
        ->allow_extra_args(false)
        ->take_all();
    app.add_option("--material", material, "\"Ka Kd Ks n\"");
    app.add_option("--ambient", ambient, "\"r g b\" factor on the baked light Ia");
    app.add_option("--object-color", objectColor, "\"r g b\" diffuse colour Od of synthetic scenes");
    app.add_flag("--fog", options.fog, "enable the depth cue");
    app.add_option("--fog-params", fogSpec, "depth cue \"SA SB dA dB [r g b]\" (enables it)");
    app.add_flag("--wireframe", options.wireframe, "overlay triangle edges");
    app.add_option("--scene", options.scenePath, "JSON scene file (lights, material, fog, camera, mode)");
    app.add_option("--map-lights", options.mapLightsPath, ".map whose light entities become dynamic lights");
    app.add_option("--diff", options.diffPath, "second BSP: per-surface lighting difference heat map");
    app.add_option("--diff-scale", options.diffScale, "mean |difference| shown as full red, lightmap bytes");
    app.add_option("--synthetic", synthetic, "sphere|plane: a generated scene instead of a BSP");
    app.add_option("--sphere-segments", options.sphereSegments, "synthetic sphere slices (stacks: half)");
    app.add_option("--fs_basepath", options.basePaths, "game base path (repeatable)")
        ->allow_extra_args(false)
        ->take_all();
    app.add_option("--fs_basegame", options.baseGame, "base game folder (default baseq3; OpenArena: baseoa)");
    app.add_option("--fs_game", options.game, "mod folder searched before the base game");
    app.add_option("--game", gameName, "quake3 (baseq3) or openarena (baseoa), as q3light");
    addEngineOptions(app, options, engineText);
    app.add_option("--patch-segments", options.patchSegments, "tessellation segments per subpatch edge");
    app.add_option("--shader-dir", options.shaderDir,
                   "load the GLSL from this folder instead of the built-in");
    app.add_option("--frames", options.frames, "window: quit after this many frames (0: when closed)");
    app.add_flag("-v,--verbose", options.verbose, "debug logging");

    try {
        std::vector<std::string> reversed(arguments.rbegin(),
                                          arguments.rend()); // CLI11 consumes from the back
        app.parse(reversed);
        if (!mode.empty()) options.mode = parseViewMode(mode);
        if (!gameName.empty()) {
            if (gameName == "quake3")
                options.baseGame = "baseq3";
            else if (gameName == "openarena" || gameName == "oa")
                options.baseGame = "baseoa";
            else
                throw std::invalid_argument("unknown -game '" + gameName + "' (quake3 or openarena)");
        }
        options.baseGameGiven = app.count("--fs_basegame") > 0 || !gameName.empty();
        if (!size.empty()) std::tie(options.width, options.height) = parseImageSize(size);
        if (!camera.empty())
            options.camera = gameCamera(camera[0], camera[1], camera[2], camera[3], camera[4]);
        applyEngineOptions(app, engineText, options);
        if (app.count("--fov") > 0) {
            if (!(fov > 1.0f && fov < 179.0f)) throw std::invalid_argument("--fov must be between 1 and 179");
            options.fovX = fov;
        }
        if (!synthetic.empty()) {
            if (synthetic == "sphere")
                options.synthetic = SyntheticScene::Sphere;
            else if (synthetic == "plane")
                options.synthetic = SyntheticScene::Plane;
            else
                throw std::invalid_argument("--synthetic takes sphere or plane");
        }
        for (const std::string& spec : options.lightSpecs)
            parseLightSpec(spec); // validate now
        if (!material.empty()) {
            parseMaterialSpec(material);
            options.materialSpec = material;
        }
        if (!ambient.empty()) options.ambient = parseColorTriple(ambient, "--ambient");
        if (!objectColor.empty()) options.objectColor = parseColorTriple(objectColor, "--object-color");
        if (!fogSpec.empty()) {
            parseFogSpec(fogSpec);
            options.fogSpec = fogSpec;
        }
        if (options.patchSegments < 1 || options.patchSegments > 64)
            throw std::invalid_argument("--patch-segments takes 1..64");
        if (options.sphereSegments < 3 || options.sphereSegments > 1024)
            throw std::invalid_argument("--sphere-segments takes 3..1024");
        if (options.frames < 0) throw std::invalid_argument("--frames takes a count >= 0");
        if (options.bspPath.empty() && options.synthetic == SyntheticScene::None)
            throw std::invalid_argument("give a BSP file or --synthetic sphere|plane");
        if (!options.diffPath.empty() && options.synthetic != SyntheticScene::None)
            throw std::invalid_argument("--diff needs a BSP, not a synthetic scene");
    } catch (const CLI::CallForHelp&) {
        throw CommandLineExit{0, app.help()};
    } catch (const CLI::ParseError& error) {
        throw CommandLineExit{error.get_exit_code() == 0 ? 2 : error.get_exit_code(),
                              std::string("q3view: ") + error.what() + "\nRun with --help for usage."};
    } catch (const std::invalid_argument& error) {
        throw CommandLineExit{2, std::string("q3view: ") + error.what()};
    }
    return options;
}

void inferGamePaths(ViewerOptions& options) {
    if (!options.basePaths.empty() || options.bspPath.empty()) return;
    const std::filesystem::path mapsFolder = std::filesystem::absolute(options.bspPath).parent_path();
    if (mapsFolder.filename() != "maps") return;
    const std::filesystem::path gameFolder = mapsFolder.parent_path();
    options.basePaths.push_back(gameFolder.parent_path().string());
    if (!options.baseGameGiven) options.baseGame = gameFolder.filename().string();
}

PointLight cameraLight() {
    PointLight light;
    light.followCamera = true;
    light.attenuation = {1.0f, 0.0f, 1.0f / (512.0f * 512.0f)};
    return light;
}

RenderSettings resolveRenderSettings(const ViewerOptions& options, std::optional<Camera>* sceneCamera) {
    RenderSettings settings;
    if (options.synthetic != SyntheticScene::None) settings.material.ka = 0.2f;
    if (!options.diffPath.empty()) settings.mode = ViewMode::Diff;
    if (!options.scenePath.empty()) {
        SceneDescription scene = readSceneFile(options.scenePath, settings);
        settings = scene.settings;
        if (sceneCamera != nullptr) *sceneCamera = scene.camera;
    }
    if (options.mode) settings.mode = *options.mode;
    if (options.materialSpec) settings.material = parseMaterialSpec(*options.materialSpec, settings.material);
    if (options.ambient) settings.ambient = *options.ambient;
    if (!options.lightSpecs.empty()) {
        settings.lights.clear();
        for (const std::string& spec : options.lightSpecs)
            settings.lights.push_back(parseLightSpec(spec));
    }
    if (!options.mapLightsPath.empty()) {
        const std::vector<PointLight> mapLights = lightsFromMap(bsp::readMap(options.mapLightsPath));
        settings.lights.insert(settings.lights.end(), mapLights.begin(), mapLights.end());
    }
    if (settings.lights.size() > size_t(kMaxLights)) {
        spdlog::warn("{} dynamic lights; only the first {} are used", settings.lights.size(), kMaxLights);
        settings.lights.resize(size_t(kMaxLights));
    }
    if (options.fogSpec) settings.fog = parseFogSpec(*options.fogSpec, settings.fog);
    if (options.fog) settings.fog.enabled = true;
    if (options.wireframe) settings.wireframe = true;
    if (settings.lights.empty()) settings.lights.push_back(cameraLight());
    return settings;
}

} // namespace q3view
