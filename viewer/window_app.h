// The interactive viewer: a GLFW window with an OpenGL 3.3 core context, mouse look and WASD.
#pragma once

#include "camera.h"
#include "lighting.h"
#include "mesh.h"
#include "shader_sources.h"

namespace q3view {

struct WindowOptions {
    int width = 1280, height = 720;
    bool diffAvailable = false; // the diff mode key works only with --diff
    std::string shaderDir;      // non-empty: F5 reloads the GLSL from here
    int frames = 0;             // > 0: close after this many frames
    bool animate = true;        // shader time follows the clock (tcMod, animMap, rgbGen wave)
};

class LivePreview;

// Runs until the window closes; returns the process exit status. Throws std::runtime_error when no window
// or context can be created (for example without a display). With a preview, each scene it delivers
// replaces the shown one (camera, mode and dynamic lights kept) and its status is in the title.
int runWindow(Scene scene, RenderSettings settings, Camera camera, const ShaderSources& sources,
              const WindowOptions& options, LivePreview* preview = nullptr);

// One line per key, for --help and the H key.
const char* windowKeyHelp();

} // namespace q3view
