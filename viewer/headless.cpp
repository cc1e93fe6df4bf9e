#include "headless.h"

#include <OpenImageIO/imageio.h>

#include <array>
#include <cstdlib>
#include <stdexcept>

#include "gl_api.h"
#include "osmesa_context.h"
#include "renderer.h"

namespace q3view {

struct HeadlessRenderer::Impl {
    Impl(int width, int height) : context(width, height), width(width), height(height) {}
    void makeCurrent() { context.makeCurrent(); }

    OsMesaContext context;
    int width, height;
    GlApi gl;
    // Declared after the context so they are destroyed before it.
    std::unique_ptr<Renderer> renderer;
    std::unique_ptr<Framebuffer> framebuffer;
};

HeadlessRenderer::HeadlessRenderer(int width, int height, const ShaderSources& sources) {
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
        throw std::invalid_argument("image size " + std::to_string(width) + "x" + std::to_string(height) +
                                    " is out of range");
    impl_ = std::make_unique<Impl>(width, height);
    impl_->makeCurrent();
    impl_->gl = GlApi::load(OsMesaContext::procAddress);
    impl_->renderer = std::make_unique<Renderer>(impl_->gl, sources);
    impl_->framebuffer = std::make_unique<Framebuffer>(impl_->gl, width, height);
}

HeadlessRenderer::~HeadlessRenderer() {
    // The GL objects go while their context is current, before it is destroyed.
    impl_->makeCurrent();
    impl_->framebuffer.reset();
    impl_->renderer.reset();
}

void HeadlessRenderer::setScene(const Scene& scene) {
    impl_->makeCurrent();
    impl_->renderer->upload(scene);
}

void HeadlessRenderer::updateVertices(const Scene& scene) {
    impl_->makeCurrent();
    impl_->renderer->updateVertices(scene);
}

RgbaImage HeadlessRenderer::render(const Camera& camera, const RenderSettings& settings) {
    impl_->makeCurrent();
    impl_->framebuffer->bind();
    impl_->renderer->render(camera, settings, impl_->width, impl_->height);
    impl_->gl.Finish();
    RgbaImage image;
    image.width = impl_->width;
    image.height = impl_->height;
    image.pixels = impl_->framebuffer->readPixels();
    return image;
}

std::string HeadlessRenderer::rendererName() const {
    const GLubyte* name = impl_->gl.GetString(GL_RENDERER);
    return name ? reinterpret_cast<const char*>(name) : "";
}

int HeadlessRenderer::width() const {
    return impl_->width;
}
int HeadlessRenderer::height() const {
    return impl_->height;
}

void writeRgbaImage(const std::string& path, const RgbaImage& image) {
    std::vector<uint8_t> rgb(size_t(image.width) * size_t(image.height) * 3);
    for (size_t i = 0; i < size_t(image.width) * size_t(image.height); ++i)
        for (size_t c = 0; c < 3; ++c)
            rgb[i * 3 + c] = image.pixels[i * 4 + c];
    auto output = OIIO::ImageOutput::create(path);
    if (!output) throw std::runtime_error(path + ": no image writer for this extension");
    const OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::UINT8);
    if (!output->open(path, spec) || !output->write_image(OIIO::TypeDesc::UINT8, rgb.data()) ||
        !output->close())
        throw std::runtime_error(path + ": cannot write image (" + output->geterror() + ")");
}

ImageDifference meanAbsoluteDifference(const RgbaImage& a, const RgbaImage& b) {
    if (a.width != b.width || a.height != b.height)
        throw std::invalid_argument("images of different sizes: " + std::to_string(a.width) + "x" +
                                    std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                                    std::to_string(b.height));
    std::array<double, 3> sums{};
    const size_t pixels = size_t(a.width) * size_t(a.height);
    for (size_t i = 0; i < pixels; ++i)
        for (size_t c = 0; c < 3; ++c)
            sums[c] += std::abs(int(a.pixels[i * 4 + c]) - int(b.pixels[i * 4 + c]));
    const double count = double(std::max<size_t>(pixels, 1));
    return {sums[0] / count, sums[1] / count, sums[2] / count};
}

RgbaImage readRgbaImage(const std::string& path) {
    auto input = OIIO::ImageInput::open(path);
    if (!input) throw std::runtime_error(path + ": cannot read image (" + OIIO::geterror() + ")");
    const OIIO::ImageSpec& spec = input->spec();
    RgbaImage image;
    image.width = spec.width;
    image.height = spec.height;
    std::vector<uint8_t> stored(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
    if (!input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, stored.data()))
        throw std::runtime_error(path + ": cannot decode image (" + input->geterror() + ")");
    image.pixels.assign(size_t(spec.width) * size_t(spec.height) * 4, 255);
    for (size_t i = 0; i < size_t(spec.width) * size_t(spec.height); ++i)
        for (int c = 0; c < 4; ++c) {
            if (c < spec.nchannels)
                image.pixels[i * 4 + size_t(c)] = stored[i * size_t(spec.nchannels) + size_t(c)];
            else if (c < 3)
                image.pixels[i * 4 + size_t(c)] = stored[i * size_t(spec.nchannels)]; // grey
        }
    return image;
}

} // namespace q3view
