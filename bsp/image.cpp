#include "bsp/image.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <string_view>

#include <climits>

#include <stb_image.h>
#include <stb_image_write.h>

#include "bsp/error.h"
#include "bsp/filesystem.h"
#include "bsp/text.h"

namespace bsp {

namespace {

// Guards the allocation against a corrupt header; Quake 3 textures are at most a few thousand texels
// wide (4096 × 4096 is 64 MiB decoded).
constexpr int64_t kMaxImageTexels = int64_t(1) << 24;

// The format of the bytes, by their signature: the formats the engine and q3map2 load (PNG, JPEG, BMP;
// anything else is taken as TGA, which has no signature). Deciding by content handles the mislabelled
// textures real packs have (a JPEG named .tga); the header checks below follow it.
const char* readerFor(std::span<const uint8_t> bytes) {
    static constexpr uint8_t kPng[] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
    if (bytes.size() >= sizeof kPng && std::equal(std::begin(kPng), std::end(kPng), bytes.begin()))
        return "png";
    if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) return "jpeg";
    if (bytes.size() >= 2 && bytes[0] == 'B' && bytes[1] == 'M') return "bmp";
    return "targa";
}

uint32_t be32(std::span<const uint8_t> b, size_t at) {
    return uint32_t(b[at]) << 24 | uint32_t(b[at + 1]) << 16 | uint32_t(b[at + 2]) << 8 | uint32_t(b[at + 3]);
}
uint32_t be16(std::span<const uint8_t> b, size_t at) {
    return uint32_t(b[at]) << 8 | b[at + 1];
}
uint32_t le16(std::span<const uint8_t> b, size_t at) {
    return uint32_t(b[at]) | uint32_t(b[at + 1]) << 8;
}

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
std::string checkHeader(std::span<const uint8_t> bytes, uint64_t fileSize, std::string_view format) {
    if (format == "png") {
        // Signature, then chunks: length (big-endian), type, data, CRC. No chunk can be longer than the file.
        size_t at = 8;
        bool first = true;
        while (at + 8 <= bytes.size()) {
            const uint32_t length = be32(bytes, at);
            if (length > fileSize - at - 8) return "PNG chunk longer than the file";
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
            const bool frame =
                marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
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

// stb_image's reason for the last failure on this thread, on one line.
std::string stbError() {
    const char* reason = stbi_failure_reason();
    return reason && *reason ? std::string(reason) : "unknown error";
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

std::array<float, 4> Image::linearAverage() const {
    static const std::array<double, 256> decoded = [] {
        std::array<double, 256> t{};
        for (int b = 0; b < 256; ++b) {
            const double c = b / 255.0;
            t[size_t(b)] = c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
        }
        return t;
    }();
    std::array<double, 4> sum{};
    const size_t texels = size_t(width) * size_t(height);
    for (size_t i = 0; i < texels && i * 4 + 3 < rgba.size(); ++i) {
        for (int c = 0; c < 3; ++c)
            sum[size_t(c)] += decoded[rgba[i * 4 + size_t(c)]];
        sum[3] += rgba[i * 4 + 3] / 255.0;
    }
    std::array<float, 4> mean{};
    if (texels == 0) return mean;
    for (int c = 0; c < 4; ++c)
        mean[size_t(c)] = float(sum[size_t(c)] / double(texels));
    return mean;
}

namespace {

// The checks before decoding: not empty, addressable by stb_image, a header our limits accept, and one
// stb_image recognises (its size read without decoding). Throws FormatError("name: not a decodable
// image (…)").
// `bytes` may be the file's first part only (fileSize: the whole file's).
void checkDecodable(std::span<const uint8_t> bytes, uint64_t fileSize, const std::string& name) {
    auto fail = [&](const std::string& why) {
        throw FormatError(name, "not a decodable image (" + why + ")");
    };
    if (bytes.empty()) fail("empty file");
    if (fileSize > uint64_t(INT_MAX)) fail("larger than 2 GiB");
    const char* format = readerFor(bytes);
    // stb_image reads more formats than the engine: keep the others out (their decoders see no bytes).
    for (std::string_view other : {"GIF8", "8BPS", "#?RADIANCE", "#?RGBE", "\x53\x80\xF6\x34", "P5", "P6"})
        if (bytes.size() >= other.size() && std::equal(other.begin(), other.end(), bytes.begin(),
                                                       [](char a, uint8_t b) { return uint8_t(a) == b; }))
            fail("not a PNG, JPEG, BMP or TGA file");
    if (const std::string problem = checkHeader(bytes, fileSize, format); !problem.empty()) fail(problem);
    int width = 0, height = 0, channels = 0;
    if (!stbi_info_from_memory(bytes.data(), int(bytes.size()), &width, &height, &channels))
        fail(std::string(format) + ": " + stbError());
    if (width <= 0 || height <= 0 || channels <= 0) fail("bad dimensions");
    if (overLimit(width, height)) fail(tooLarge(width, height));
}

} // namespace

void probeImage(std::span<const uint8_t> bytes, const std::string& name) {
    checkDecodable(bytes, bytes.size(), name);
}

Image decodeImage(std::span<const uint8_t> bytes, const std::string& name) {
    checkDecodable(bytes, bytes.size(), name);
    // Straight (unassociated) alpha, 8 bits per channel, expanded to RGBA: grey becomes R = G = B, a
    // missing alpha 255, 16-bit PNGs are reduced to 8 bits.
    int width = 0, height = 0, channels = 0;
    stbi_uc* pixels = stbi_load_from_memory(bytes.data(), int(bytes.size()), &width, &height, &channels, 4);
    if (!pixels) throw FormatError(name, "not a decodable image (" + stbError() + ")");
    Image image;
    image.width = width;
    image.height = height;
    image.channels = 4;
    image.rgba.assign(pixels, pixels + size_t(width) * size_t(height) * 4);
    stbi_image_free(pixels);
    return image;
}

std::optional<std::string> findTexture(const FileSystem& fs, const std::string& name) {
    if (name.empty()) return std::nullopt;
    std::vector<std::string> candidates{name};
    const std::string stem = stripExtension(name);
    for (const char* extension : {".tga", ".jpg", ".png"})
        if (stem + extension != name) candidates.push_back(stem + extension);
    for (const std::string& candidate : candidates)
        if (fs.exists(candidate)) return candidate;
    return std::nullopt;
}

bool probeTexture(const FileSystem& fs, const std::string& name) {
    const std::optional<std::string> file = findTexture(fs, name);
    if (!file) return false;
    // The first 64 KiB hold the header of any image the engine loads (a JPEG's frame header may come
    // after large metadata: then, and wherever the prefix does not pass, the whole file decides).
    constexpr size_t kHeaderBytes = size_t(64) << 10;
    const std::optional<FilePrefix> prefix = fs.readPrefix(*file, kHeaderBytes);
    if (!prefix) return false;
    try {
        checkDecodable(prefix->bytes, prefix->size, fs.describe(*file));
        return true;
    } catch (const FormatError&) {
        if (prefix->bytes.size() >= prefix->size) throw;
    }
    const std::optional<std::vector<uint8_t>> bytes = fs.read(*file);
    if (!bytes) return false;
    probeImage(*bytes, fs.describe(*file));
    return true;
}

std::optional<Image> loadTexture(const FileSystem& fs, const std::string& name) {
    const std::optional<std::string> file = findTexture(fs, name);
    if (!file) return std::nullopt;
    std::optional<std::vector<uint8_t>> bytes = fs.read(*file);
    if (!bytes) return std::nullopt;
    return decodeImage(*bytes, fs.describe(*file));
}

void writeImage(const std::string& path, int width, int height, int channels,
                std::span<const uint8_t> pixels) {
    if (width <= 0 || height <= 0 || channels <= 0 || channels > 4)
        throw FormatError(path, "cannot write an image of " + std::to_string(width) + "x" +
                                    std::to_string(height) + "x" + std::to_string(channels));
    if (pixels.size() < size_t(width) * size_t(height) * size_t(channels))
        throw FormatError(path, "pixel buffer is smaller than the image");
    // Straight alpha stored as given; the format by the name's extension.
    const std::string extension = toLower(std::filesystem::path(path).extension().string());
    int written = 0;
    if (extension == ".png")
        written = stbi_write_png(path.c_str(), width, height, channels, pixels.data(), width * channels);
    else if (extension == ".tga")
        written = stbi_write_tga(path.c_str(), width, height, channels, pixels.data());
    else if (extension == ".bmp")
        written = stbi_write_bmp(path.c_str(), width, height, channels, pixels.data());
    else
        throw FormatError(path, "no image writer for this file name (PNG, TGA or BMP)");
    if (!written) throw FormatError(path, "cannot write: " + std::string(std::strerror(errno)));
}

} // namespace bsp
