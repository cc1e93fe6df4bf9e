#include "bsp/image.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "bsp/error.h"
#include "bsp/filesystem.h"

namespace bsp {

namespace {

// Guards the allocation against a corrupt header; Quake 3 textures are at most a few thousand texels wide.
constexpr int64_t kMaxImageTexels = int64_t(1) << 28;

std::string stripExtension(const std::string& name) {
    const size_t slash = name.find_last_of("/\\");
    const size_t dot = name.rfind('.');
    if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) return name.substr(0, dot);
    return name;
}

std::string oiioError(const OIIO::ImageInput* in) {
    std::string message = in ? in->geterror() : OIIO::geterror();
    while (!message.empty() && (message.back() == '\n' || message.back() == ' '))
        message.pop_back();
    for (char& c : message) // keep the error on one line
        if (c == '\n') c = ' ';
    return message.empty() ? "unknown error" : message;
}

} // namespace

std::array<float, 4> Image::average() const {
    std::array<double, 4> sum{};
    const size_t texels = size_t(width) * size_t(height);
    for (size_t i = 0; i < texels && i * 4 + 3 < rgba.size(); ++i)
        for (int c = 0; c < 4; ++c)
            sum[size_t(c)] += rgba[i * 4 + size_t(c)];
    std::array<float, 4> mean{};
    if (texels == 0) return mean;
    for (int c = 0; c < 4; ++c)
        mean[size_t(c)] = float(sum[size_t(c)] / (255.0 * double(texels)));
    return mean;
}

Image decodeImage(std::span<const uint8_t> bytes, const std::string& name) {
    auto fail = [&](const std::string& why) -> Image {
        throw FormatError(name, "not a decodable image (" + why + ")");
    };
    if (bytes.empty()) return fail("empty file");
    OIIO::Filesystem::IOMemReader reader(bytes.data(), bytes.size());
    // Texture alpha is straight (unassociated); without this hint the PNG and TGA readers premultiply.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    // With a config, the readers take the proxy from it rather than from the argument.
    OIIO::Filesystem::IOProxy* proxy = &reader;
    config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
    std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(name, &config, &reader);
    if (!in) return fail(oiioError(nullptr));
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth != 1)
        return fail("bad dimensions");
    if (int64_t(spec.width) * spec.height > kMaxImageTexels) return fail("too large");
    const int channels = spec.nchannels;
    std::vector<uint8_t> decoded(size_t(spec.width) * size_t(spec.height) * size_t(channels));
    if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, decoded.data()))
        return fail(oiioError(in.get()));
    in->close();

    Image image;
    image.width = spec.width;
    image.height = spec.height;
    image.channels = 4;
    image.rgba.resize(size_t(image.width) * size_t(image.height) * 4);
    const size_t texels = size_t(image.width) * size_t(image.height);
    for (size_t i = 0; i < texels; ++i) {
        const uint8_t* src = &decoded[i * size_t(channels)];
        uint8_t* dst = &image.rgba[i * 4];
        if (channels >= 3) {
            dst[0] = src[0];
            dst[1] = src[1];
            dst[2] = src[2];
            dst[3] = channels >= 4 ? src[3] : 255;
        } else { // grey, or grey + alpha
            dst[0] = dst[1] = dst[2] = src[0];
            dst[3] = channels == 2 ? src[1] : 255;
        }
    }
    return image;
}

std::optional<Image> loadTexture(const FileSystem& fs, const std::string& name) {
    if (name.empty()) return std::nullopt;
    std::vector<std::string> candidates{name};
    const std::string stem = stripExtension(name);
    for (const char* extension : {".tga", ".jpg", ".png"})
        if (stem + extension != name) candidates.push_back(stem + extension);
    for (const std::string& candidate : candidates) {
        std::optional<std::vector<uint8_t>> bytes = fs.read(candidate);
        if (bytes) return decodeImage(*bytes, fs.describe(candidate));
    }
    return std::nullopt;
}

void writeImage(const std::string& path, int width, int height, int channels,
                std::span<const uint8_t> pixels) {
    if (width <= 0 || height <= 0 || channels <= 0 || channels > 4)
        throw FormatError(path, "cannot write an image of " + std::to_string(width) + "x" +
                                    std::to_string(height) + "x" + std::to_string(channels));
    if (pixels.size() < size_t(width) * size_t(height) * size_t(channels))
        throw FormatError(path, "pixel buffer is smaller than the image");
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(path);
    if (!out) throw FormatError(path, "no image writer for this file name (" + oiioError(nullptr) + ")");
    OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:UnassociatedAlpha", 1); // the pixels are straight alpha: store them as given
    if (!out->open(path, spec)) throw FormatError(path, "cannot write: " + out->geterror());
    if (!out->write_image(OIIO::TypeDesc::UINT8, pixels.data())) {
        const std::string error = out->geterror();
        out->close();
        throw FormatError(path, "cannot write: " + error);
    }
    if (!out->close()) throw FormatError(path, "cannot write: " + out->geterror());
}

} // namespace bsp
