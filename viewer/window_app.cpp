#include "window_app.h"

// GLFW must not pull in the legacy GL/gl.h: gl_api.h uses glcorearb.h.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "command_line.h"
#include "gl_api.h"
#include "headless.h"
#include "live_preview.h"
#include "renderer.h"

namespace q3view {

namespace {

constexpr float kMouseDegreesPerPixel = 0.15f;
constexpr float kMoveSpeed = 320.0f;        // map units per second (the engine's run speed)
constexpr float kFastFactor = 3.0f;         // with Shift
constexpr float kPlacedLightOffset = 16.0f; // a placed light sits this far off the surface, map units

struct WindowState {
    const Scene* scene = nullptr;
    RenderSettings settings;
    Camera camera;
    WindowOptions options;
    Renderer* renderer = nullptr;
    const GlApi* gl = nullptr;
    bool mouseCaptured = false;
    bool haveCursor = false;
    double lastCursorX = 0.0, lastCursorY = 0.0;
    bool screenshotRequested = false;
};

WindowState& stateOf(GLFWwindow* window) {
    return *static_cast<WindowState*>(glfwGetWindowUserPointer(window));
}

void setMode(WindowState& state, ViewMode mode) {
    if (mode == ViewMode::Diff && !state.options.diffAvailable) {
        spdlog::info("the diff mode needs --diff OTHER.bsp");
        return;
    }
    state.settings.mode = mode;
    spdlog::info("mode {}", viewModeName(mode));
}

void placeLightAtView(WindowState& state) {
    if (state.settings.lights.size() >= size_t(kMaxLights)) {
        spdlog::info("already {} lights; remove one with Delete", kMaxLights);
        return;
    }
    PointLight light = cameraLight();
    light.followCamera = false;
    const glm::vec3 direction = state.camera.forward();
    if (const std::optional<RayHit> hit = intersectRay(*state.scene, state.camera.position, direction))
        light.position = hit->point + hit->normal * kPlacedLightOffset;
    else
        light.position = state.camera.position + direction * 256.0f;
    state.settings.lights.push_back(light);
    spdlog::info("light {} at ({:.0f} {:.0f} {:.0f})", state.settings.lights.size(), light.position.x,
                 light.position.y, light.position.z);
}

void toggleFollow(WindowState& state) {
    if (state.settings.lights.empty()) state.settings.lights.push_back(cameraLight());
    PointLight& light = state.settings.lights.front();
    // Leaving follow mode leaves the light where the camera is now.
    if (light.followCamera) light.position = state.camera.position;
    light.followCamera = !light.followCamera;
    spdlog::info("light 1 {}", light.followCamera ? "follows the camera" : "stays");
}

void onKey(GLFWwindow* window, int key, int /*scancode*/, int action, int /*mods*/) {
    if (action != GLFW_PRESS) return;
    WindowState& state = stateOf(window);
    RenderSettings& settings = state.settings;
    switch (key) {
    case GLFW_KEY_ESCAPE:
        if (state.mouseCaptured) {
            state.mouseCaptured = false;
            glfwSetInputMode(window, GLFW_CURSOR, GLFW_CURSOR_NORMAL);
        } else {
            glfwSetWindowShouldClose(window, GLFW_TRUE);
        }
        break;
    case GLFW_KEY_1:
        setMode(state, ViewMode::Engine);
        break;
    case GLFW_KEY_2:
        setMode(state, ViewMode::Lightmap);
        break;
    case GLFW_KEY_3:
        setMode(state, ViewMode::Texture);
        break;
    case GLFW_KEY_4:
        setMode(state, ViewMode::Flat);
        break;
    case GLFW_KEY_5:
        setMode(state, ViewMode::Gouraud);
        break;
    case GLFW_KEY_6:
        setMode(state, ViewMode::Phong);
        break;
    case GLFW_KEY_7:
        setMode(state, ViewMode::Diff);
        break;
    case GLFW_KEY_F:
        settings.fog.enabled = !settings.fog.enabled;
        spdlog::info("fog {}", settings.fog.enabled ? "on" : "off");
        break;
    case GLFW_KEY_X:
        settings.wireframe = !settings.wireframe;
        break;
    case GLFW_KEY_L:
        toggleFollow(state);
        break;
    case GLFW_KEY_P:
        placeLightAtView(state);
        break;
    case GLFW_KEY_DELETE:
        if (!settings.lights.empty()) settings.lights.pop_back();
        spdlog::info("{} lights", settings.lights.size());
        break;
    case GLFW_KEY_LEFT_BRACKET:
    case GLFW_KEY_RIGHT_BRACKET:
        settings.material.shininess *= key == GLFW_KEY_RIGHT_BRACKET ? 2.0f : 0.5f;
        settings.material.shininess = std::clamp(settings.material.shininess, 1.0f, 4096.0f);
        spdlog::info("n = {}", settings.material.shininess);
        break;
    case GLFW_KEY_F5:
        if (state.options.shaderDir.empty()) {
            spdlog::info("F5 reloads shaders only with --shader-dir");
            break;
        }
        try {
            state.renderer->setShaderSources(loadShaderSources(state.options.shaderDir));
            spdlog::info("shaders reloaded from {}", state.options.shaderDir);
        } catch (const std::exception& error) {
            spdlog::error("{}", error.what());
        }
        break;
    case GLFW_KEY_F12:
        state.screenshotRequested = true;
        break;
    case GLFW_KEY_H:
        std::fputs(windowKeyHelp(), stdout);
        break;
    default:
        break;
    }
}

void onMouseButton(GLFWwindow* window, int button, int action, int /*mods*/) {
    WindowState& state = stateOf(window);
    if (button == GLFW_MOUSE_BUTTON_LEFT && action == GLFW_PRESS && !state.mouseCaptured) {
        state.mouseCaptured = true;
        state.haveCursor = false;
        glfwSetInputMode(window, GLFW_CURSOR, GLFW_CURSOR_DISABLED);
    }
}

void onCursor(GLFWwindow* window, double x, double y) {
    WindowState& state = stateOf(window);
    if (state.mouseCaptured && state.haveCursor)
        state.camera.turn(-float(x - state.lastCursorX) * kMouseDegreesPerPixel,
                          -float(y - state.lastCursorY) * kMouseDegreesPerPixel);
    state.lastCursorX = x;
    state.lastCursorY = y;
    state.haveCursor = true;
}

void move(GLFWwindow* window, Camera& camera, float seconds) {
    glm::vec3 direction(0.0f);
    const auto held = [window](int key) { return glfwGetKey(window, key) == GLFW_PRESS; };
    if (held(GLFW_KEY_W)) direction += camera.forward();
    if (held(GLFW_KEY_S)) direction -= camera.forward();
    if (held(GLFW_KEY_D)) direction += camera.right();
    if (held(GLFW_KEY_A)) direction -= camera.right();
    if (held(GLFW_KEY_SPACE)) direction.z += 1.0f;
    if (held(GLFW_KEY_C) || held(GLFW_KEY_LEFT_CONTROL)) direction.z -= 1.0f;
    if (glm::dot(direction, direction) < 1e-6f) return;
    const float speed =
        kMoveSpeed * (held(GLFW_KEY_LEFT_SHIFT) || held(GLFW_KEY_RIGHT_SHIFT) ? kFastFactor : 1.0f);
    camera.position += glm::normalize(direction) * speed * seconds;
}

void saveScreenshot(const GlApi& gl, int width, int height) {
    std::string path;
    for (int number = 0; number < 10000; ++number) {
        char name[32];
        std::snprintf(name, sizeof name, "q3view-%04d.png", number);
        if (!std::filesystem::exists(name)) {
            path = name;
            break;
        }
    }
    if (path.empty()) {
        spdlog::error("no free q3view-NNNN.png name in this folder");
        return;
    }
    gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    RgbaImage image;
    image.width = width;
    image.height = height;
    image.pixels = readFramebufferPixels(gl, width, height);
    writeRgbaImage(path, image);
    spdlog::info("wrote {}", path);
}

struct GlfwSession {
    GlfwSession() {
        glfwSetErrorCallback(
            [](int code, const char* text) { spdlog::error("GLFW error {}: {}", code, text); });
        if (!glfwInit()) throw std::runtime_error("GLFW cannot start (no display? use --screenshot)");
    }
    ~GlfwSession() { glfwTerminate(); }
    GlfwSession(const GlfwSession&) = delete;
    GlfwSession& operator=(const GlfwSession&) = delete;
};

} // namespace

const char* windowKeyHelp() {
    return "\nKeys: click to look with the mouse (Esc releases, Esc again quits); W A S D move, Space up,\n"
           "C down, Shift faster; 1 engine, 2 lightmap, 3 texture, 4 flat, 5 Gouraud, 6 Phong, 7 diff;\n"
           "F fog, X wireframe, L light 1 follows the camera, P place a light where you look, Delete "
           "removes\n"
           "the last light, [ ] halve/double n, F5 reload shaders (--shader-dir), F12 screenshot, H keys.\n";
}

int runWindow(Scene scene, RenderSettings settings, Camera camera, const ShaderSources& sources,
              const WindowOptions& options, LivePreview* preview) {
    const GlfwSession session;
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    GLFWwindow* window = glfwCreateWindow(options.width, options.height, "q3view", nullptr, nullptr);
    if (window == nullptr) throw std::runtime_error("cannot open an OpenGL 3.3 core window");
    glfwMakeContextCurrent(window);
    glfwSwapInterval(1);

    const GlApi gl = GlApi::load(glfwGetProcAddress);
    spdlog::info("OpenGL {} on {}", reinterpret_cast<const char*>(gl.GetString(GL_VERSION)),
                 reinterpret_cast<const char*>(gl.GetString(GL_RENDERER)));
    int status = 0;
    {
        Renderer renderer(gl, sources);
        renderer.upload(scene);
        WindowState state;
        state.scene = &scene;
        state.settings = std::move(settings);
        state.camera = camera;
        state.options = options;
        state.renderer = &renderer;
        state.gl = &gl;
        glfwSetWindowUserPointer(window, &state);
        glfwSetKeyCallback(window, onKey);
        glfwSetMouseButtonCallback(window, onMouseButton);
        glfwSetCursorPosCallback(window, onCursor);
        std::fputs(windowKeyHelp(), stdout);

        const auto start = std::chrono::steady_clock::now();
        auto previous = start;
        double titleTimer = 0.0;
        int frames = 0;      // since the title was last updated
        int framesDrawn = 0; // in all
        while (!glfwWindowShouldClose(window)) {
            glfwPollEvents();
            const auto now = std::chrono::steady_clock::now();
            const float seconds = std::min(std::chrono::duration<float>(now - previous).count(), 0.1f);
            previous = now;
            move(window, state.camera, seconds);
            if (options.animate) state.settings.time = std::chrono::duration<double>(now - start).count();
            if (preview != nullptr) {
                if (std::optional<Scene> next = preview->poll(now)) {
                    scene = std::move(*next);
                    renderer.upload(scene);
                    titleTimer = 1.0; // show the new status now
                }
            }
            int width = 0, height = 0;
            glfwGetFramebufferSize(window, &width, &height);
            gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
            try {
                renderer.render(state.camera, state.settings, width, height);
                if (state.screenshotRequested) saveScreenshot(gl, width, height);
            } catch (const std::exception& error) {
                spdlog::error("{}", error.what());
                status = 1;
                break;
            }
            state.screenshotRequested = false;
            glfwSwapBuffers(window);
            ++frames;
            if (options.frames > 0 && ++framesDrawn >= options.frames)
                glfwSetWindowShouldClose(window, GLFW_TRUE);
            titleTimer += seconds;
            if (titleTimer >= 1.0) {
                // The camera as --camera takes it (the game's pitch sign), and what the preview is doing.
                char title[320];
                std::snprintf(title, sizeof title,
                              "q3view — %s — %.0f fps — --camera %.0f %.0f %.0f %.0f %.0f%s%s",
                              viewModeName(state.settings.mode), frames / std::max(titleTimer, 1e-3),
                              state.camera.position.x, state.camera.position.y, state.camera.position.z,
                              state.camera.yaw, -state.camera.pitch, preview ? " — " : "",
                              preview ? preview->status().c_str() : "");
                glfwSetWindowTitle(window, title);
                titleTimer = 0.0;
                frames = 0;
            }
        }
    }
    glfwDestroyWindow(window);
    return status;
}

} // namespace q3view
