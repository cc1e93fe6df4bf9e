// Off-screen rendering through OSMesa (Mesa's software OpenGL 3.3 core context: no window, no X display),
// with the same Renderer as the window.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "camera.h"
#include "lighting.h"
#include "mesh.h"
#include "shader_sources.h"

namespace q3view {

// 8-bit RGBA pixels, rows top to bottom.
struct RgbaImage {
    int width = 0, height = 0;
    std::vector<uint8_t> pixels;
    const uint8_t* at(int x, int y) const { return &pixels[(size_t(y) * size_t(width) + size_t(x)) * 4]; }
};

class HeadlessRenderer {
  public:
    // Creates the OSMesa context and an off-screen framebuffer of width × height; throws std::runtime_error
    // when OSMesa cannot make an OpenGL 3.3 core context or the shaders fail to build.
    HeadlessRenderer(int width, int height, const ShaderSources& sources = embeddedShaderSources());
    ~HeadlessRenderer();
    HeadlessRenderer(const HeadlessRenderer&) = delete;
    HeadlessRenderer& operator=(const HeadlessRenderer&) = delete;

    void setScene(const Scene& scene);
    void updateVertices(const Scene& scene);
    RgbaImage render(const Camera& camera, const RenderSettings& settings);
    std::string rendererName() const; // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
    int width() const;
    int height() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Writes an RGBA image as PNG (or any format OpenImageIO knows by the extension), dropping alpha;
// throws std::runtime_error.
void writeRgbaImage(const std::string& path, const RgbaImage& image);
// The mean absolute difference per channel of two images of the same size, in 0..255 units; throws
// std::invalid_argument when the sizes differ.
struct ImageDifference {
    double red = 0.0, green = 0.0, blue = 0.0;
    double mean() const { return (red + green + blue) / 3.0; }
};
ImageDifference meanAbsoluteDifference(const RgbaImage& a, const RgbaImage& b);

// Reads an image file back as RGBA (for tests and tools); throws std::runtime_error.
RgbaImage readRgbaImage(const std::string& path);

} // namespace q3view
