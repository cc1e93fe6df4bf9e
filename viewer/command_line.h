// q3view's command line. Long options take one or two dashes (-fs_basepath like q3light, --mode).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "camera.h"
#include "lighting.h"

namespace q3view {

enum class SyntheticScene { None, Sphere, Plane };

struct ViewerOptions {
    std::string bspPath; // a file, or a virtual path ("maps/x.bsp") found through the game file system
    SyntheticScene synthetic = SyntheticScene::None;
    int sphereSegments = 48; // slices around; stacks are half
    std::string diffPath;    // --diff OTHER.bsp
    float diffScale = 32.0f; // mean |difference| in lightmap bytes shown as full red
    std::string screenshotPath;
    int width = 1280, height = 720;
    std::optional<Camera> camera; // --camera X Y Z YAW PITCH (game pitch: positive down) or --viewpos
    std::optional<float> fovX;
    std::optional<ViewMode> mode;
    std::vector<std::string> lightSpecs; // --light, in order
    std::optional<std::string> materialSpec;
    std::optional<glm::vec3> ambient;
    std::optional<glm::vec3> objectColor;
    bool fog = false;
    std::optional<std::string> fogSpec;
    bool wireframe = false;
    std::string scenePath;
    std::string mapLightsPath;
    std::string shaderDir;
    std::vector<std::string> basePaths; // -fs_basepath, repeatable
    std::string baseGame = "baseq3";
    bool baseGameGiven = false; // -fs_basegame or -game was on the command line
    std::string game;
    int mapOverBrightBits = 2;          // r_mapOverBrightBits
    int overbrightBits = 0;             // the display's overbright bits (0: a window; 1: hardware gamma)
    std::optional<int> overbrightShift; // explicit load shift instead of mapOverBrightBits − overbrightBits
    float gamma = 1.0f;                 // r_gamma
    int picmip = 0;                     // r_picmip: the engine mode's images halved this many times
    double time = 0.0;                  // shader time of a screenshot, seconds
    std::string comparePath;            // --compare REF: print the mean absolute difference to it
    bool watch = false;                 // reload the BSP when it changes on disk
    std::optional<std::string> relightOptions; // --relight "OPTIONS": bspPath is a .map to relight on save
    std::string q3lightPath;                   // the light compiler --relight runs (default: beside q3view)
    int reloads = 0; // headless --watch/--relight: exit after this many reloads (0: run until interrupted)
    int patchSegments = 8;
    int frames = 0; // window: quit after this many frames (smoke tests); 0 runs until closed
    bool verbose = false;
};

// Thrown for --help (code 0, message = the help text) and for bad arguments (code ≠ 0).
struct CommandLineExit {
    int code = 0;
    std::string message;
};

// Parses argv (argv[0] is the program). Throws CommandLineExit.
ViewerOptions parseCommandLine(int argc, const char* const* argv);

// What the game's `viewpos` console command prints, "(X Y Z) : YAW", optionally followed by a pitch (the
// game's: positive looks down): the eye at X Y Z. Throws std::invalid_argument.
Camera parseViewpos(const std::string& text);
// The camera of --camera X Y Z YAW PITCH, pitch as the game signs it (positive looks down).
Camera gameCamera(float x, float y, float z, float yaw, float pitch);

// "1280x720" → {1280, 720}; throws std::invalid_argument.
std::pair<int, int> parseImageSize(const std::string& text);

// With no -fs_basepath, the folders around a BSP on disk, as q3light derives them: ".../G/maps/x.bsp" gives
// base path "..." and (unless -fs_basegame / -game said otherwise) base game G. Otherwise unchanged.
void inferGamePaths(ViewerOptions& options);

// The settings the options describe: defaults (Ka 1 for maps, whose Ia is the baked light; Ka 0.2 for
// synthetic scenes, whose Ia is white), then the --scene file, then the individual options, then
// --map-lights appended (beyond kMaxLights they are dropped with a warning). With no lights at all, dynamic
// modes get one white light following the camera.
// Throws std::runtime_error / std::invalid_argument for unreadable or bad values. `sceneCamera` receives the
// scene file's camera, if it has one.
RenderSettings resolveRenderSettings(const ViewerOptions& options,
                                     std::optional<Camera>* sceneCamera = nullptr);

// The default light of dynamic modes: white, at the camera, fatt = 1/(1 + d²/512²) (half at 512 units).
PointLight cameraLight();

} // namespace q3view
