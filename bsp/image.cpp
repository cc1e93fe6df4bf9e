#include "bsp/image.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <string_view>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "bsp/error.h"
#include "bsp/filesystem.h"

namespace bsp {

namespace {

// Guards the allocation against a corrupt header; Quake 3 textures are at most a few thousand texels
// wide (4096 × 4096 is 64 MiB decoded).
constexpr int64_t kMaxImageTexels = int64_t(1) << 24;

// The OpenImageIO reader for the bytes, by their signature: the formats the engine and q3map2 load
// (PNG, JPEG, BMP; anything else is tried as TGA, which has no signature). Deciding by content handles
// the mislabelled textures real packs have (a JPEG named .tga), and keeps every other OIIO reader —
// and the plugins that would try to open `name` from the disk — away from untrusted bytes.
const char* readerFor(std::span<const uint8_t> bytes) {
    static constexpr uint8_t kPng[] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
    if (bytes.size() >= sizeof kPng && std::equal(std::begin(kPng), std::end(kPng), bytes.begin())) return "png";
    if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) return "jpeg";
    if (bytes.size() >= 2 && bytes[0] == 'B' && bytes[1] == 'M') return "bmp";
    return "targa";
}

uint32_t be32(std::span<const uint8_t> b, size_t at) {
    return uint32_t(b[at]) << 24 | uint32_t(b[at + 1]) << 16 | uint32_t(b[at + 2]) << 8 | uint32_t(b[at + 3]);
}
uint32_t be16(std::span<const uint8_t> b, size_t at) { return uint32_t(b[at]) << 8 | b[at + 1]; }
uint32_t le16(std::span<const uint8_t> b, size_t at) { return uint32_t(b[at]) | uint32_t(b[at + 1]) << 8; }

// Whether a width × height image (each 0 .. 2^32) is over the limit, without overflowing.
bool overLimit(int64_t width, int64_t height) {
    return width > kMaxImageTexels || height > kMaxImageTexels || width * height > kMaxImageTexels;
}

std::string tooLarge(int64_t width, int64_t height) {
    return "too large: " + std::to_string(width) + "x" + std::to_string(height);
}

// What the decoders would allocate is decided by the header, before OpenImageIO reports the size: libpng
// allocates a chunk's declared length (up to 2 GiB) before reading it, libjpeg its coefficient buffers for
// the declared size. So the header is checked here first, on the bytes we hold. Returns the problem, or
// an empty string (the decoder then has the last word on everything else).
std::string checkHeader(std::span<const uint8_t> bytes, std::string_view format) {
    if (format == "png") {
        // Signature, then chunks: length (big-endian), type, data, CRC. No chunk can be longer than the file.
        size_t at = 8;
        bool first = true;
        while (at + 8 <= bytes.size()) {
            const uint32_t length = be32(bytes, at);
            if (length > bytes.size() - at - 8) return "PNG chunk longer than the file";
            if (first) {
                if (length < 8 || std::memcmp(&bytes[at + 4], "IHDR", 4) != 0) return "PNG without IHDR";
                const int64_t width = be32(bytes, at + 8), height = be32(bytes, at + 12);
                if (overLimit(width, height)) return tooLarge(width, height);
                first = false;
            }
            if (std::memcmp(&bytes[at + 4], "IEND", 4) == 0) break;
            at += size_t(length) + 12;
        }
        return {};
    }
    if (format == "jpeg") {
        // Markers up to the first scan: the frame header (SOFn) gives the size.
        size_t at = 2;
        while (at + 4 <= bytes.size() && bytes[at] == 0xFF) {
            const uint8_t marker = bytes[at + 1];
            if (marker == 0xFF) { // fill byte
                ++at;
                continue;
            }
            if (marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {
                at += 2;
                continue;
            }
            if (marker == 0xD9 || marker == 0xDA) break; // end of image, start of scan
            const size_t length = be16(bytes, at + 2);
            const bool frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
            if (frame && at + 9 <= bytes.size()) {
                const int64_t height = be16(bytes, at + 5), width = be16(bytes, at + 7);
                if (overLimit(width, height)) return tooLarge(width, height);
            }
            at += 2 + length;
        }
        return {};
    }
    if (format == "bmp") {
        if (bytes.size() < 26) return "truncated BMP header";
        int32_t width, height;
        std::memcpy(&width, &bytes[18], 4);
        std::memcpy(&height, &bytes[22], 4);
        const int64_t w = std::abs(int64_t(width)), h = std::abs(int64_t(height));
        if (overLimit(w, h)) return tooLarge(w, h);
        return {};
    }
    // TGA: an 18-byte header with the size at bytes 12 and 14 (little-endian).
    if (bytes.size() < 18) return "truncated TGA header";
    const int64_t width = le16(bytes, 12), height = le16(bytes, 14);
    if (overLimit(width, height)) return tooLarge(width, height);
    return {};
}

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
    const char* format = readerFor(bytes);
    if (const std::string problem = checkHeader(bytes, format); !problem.empty()) return fail(problem);
    std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::create(format);
    if (!in) return fail(std::string("no ") + format + " reader: " + oiioError(nullptr));
    if (!in->supports("ioproxy")) return fail(std::string("the ") + format + " reader cannot read from memory");
    if (!in->set_ioproxy(&reader)) return fail(oiioError(in.get()));
    OIIO::ImageSpec opened;
    if (!in->open(name, opened, config)) return fail(oiioError(in.get()));
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth != 1)
        return fail("bad dimensions");
    if (overLimit(spec.width, spec.height))
        return fail(tooLarge(spec.width, spec.height));
    const int channels = std::min(spec.nchannels, 4); // extra channels are not texture data
    std::vector<uint8_t> decoded(size_t(spec.width) * size_t(spec.height) * size_t(channels));
    // 8-bit files are read in their native format: asking OIIO for a conversion, even to the format the
    // file already has, makes it stage the pixels through a 64 MiB buffer, however small the image.
    const bool native8 = spec.format == OIIO::TypeDesc::UINT8 && spec.channelformats.empty();
    if (!in->read_image(0, 0, 0, channels, native8 ? OIIO::TypeDesc::UNKNOWN : OIIO::TypeDesc::UINT8,
                        decoded.data()))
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
