// Draws a Scene with the GLSL pipeline of shaders/*.glsl, into whatever framebuffer is bound. Works on any
// OpenGL 3.3 core context whose functions were loaded into a GlApi (GLFW window or OSMesa).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "camera.h"
#include "gl_api.h"
#include "lighting.h"
#include "mesh.h"
#include "shader_sources.h"

namespace q3view {

struct UniformWriter;

class Renderer {
  public:
    // Compiles the programs; throws std::runtime_error with the compiler's log on failure. `gl` must
    // outlive the renderer and its context must be current whenever the renderer is used.
    Renderer(const GlApi& gl, const ShaderSources& sources);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    // Recompiles from new sources; on failure throws and keeps the previous programs.
    void setShaderSources(const ShaderSources& sources);
    // Copies the scene's buffers, textures and lightmap pages to the GPU, replacing any previous scene.
    void upload(const Scene& scene);
    // Replaces only the vertex buffer (e.g. new diff colours); the vertex count must not change.
    void updateVertices(const Scene& scene);

    // Clears and draws the uploaded scene into the bound framebuffer's (0, 0, width, height) viewport.
    void render(const Camera& camera, const RenderSettings& settings, int width, int height) const;

    using ProgramSet = std::array<GLuint, 4>;

  private:
    struct Programs;
    struct GpuScene;
    void releaseScene();
    // Mode engine (renderer_engine.cpp): the materials' sort order and the sky box buffers; drawing.
    void uploadEngineData(const Scene& scene);
    void renderEngine(const Camera& camera, const RenderSettings& settings,
                      const glm::mat4& viewProjection) const;
    void drawSky(const SceneShader& sky, const RenderSettings& settings, const UniformWriter& uniforms) const;
    void drawEngineBatch(const Batch& batch, const RenderSettings& settings,
                         const UniformWriter& uniforms) const;
    // The display's gamma and overbright ramp over the finished frame (no-op for gamma 1, 0 bits).
    void applyDisplayRamp(const RenderSettings& settings, int width, int height) const;

    const GlApi& gl_;
    std::unique_ptr<Programs> programs_;
    std::unique_ptr<GpuScene> scene_;
    mutable GLuint rampTexture_ = 0, frameCopy_ = 0, emptyVertexArray_ = 0;
    mutable int frameCopyWidth_ = 0, frameCopyHeight_ = 0;
    mutable float rampGamma_ = 0.0f;
    mutable int rampBits_ = -1;
};

// An RGBA8 + 24-bit depth framebuffer object, for rendering off screen and reading the pixels back.
class Framebuffer {
  public:
    Framebuffer(const GlApi& gl, int width, int height); // throws when incomplete
    ~Framebuffer();
    Framebuffer(const Framebuffer&) = delete;
    Framebuffer& operator=(const Framebuffer&) = delete;

    void bind() const;
    int width() const { return width_; }
    int height() const { return height_; }
    // RGBA rows top to bottom (image order, not GL's bottom-up order).
    std::vector<uint8_t> readPixels() const;

  private:
    const GlApi& gl_;
    int width_, height_;
    GLuint framebuffer_ = 0, colorBuffer_ = 0, depthBuffer_ = 0;
};

// Reads the currently bound framebuffer's (0, 0, width, height) as RGBA rows top to bottom.
std::vector<uint8_t> readFramebufferPixels(const GlApi& gl, int width, int height);

} // namespace q3view
