// Images through OpenImageIO, decoded from memory; the Quake 3 extension fallback.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace bsp {

class FileSystem;

// 8-bit RGBA, rows top to bottom as the file stores them after decoding (TGA origin handled).
struct Image {
    int width = 0;
    int height = 0;
    int channels = 4; // always 4 after decoding (RGB images get alpha 255)
    std::vector<uint8_t> rgba;
    const uint8_t* texel(int x, int y) const { return &rgba[(size_t(y) * width + x) * 4]; }
    // Mean colour in 0..1, sRGB-encoded values averaged as stored (as q3map2 does for lightimage).
    std::array<float, 4> average() const;
    // The same of the colour channels decoded from sRGB to linear (alpha as stored).
    std::array<float, 4> linearAverage() const;
};

// Decodes the bytes of an image file (PNG, JPEG, BMP or TGA, chosen by the bytes' signature; at most 2^24
// texels); `name` is used in errors. Throws FormatError("name: not a decodable image (…)").
Image decodeImage(std::span<const uint8_t> bytes, const std::string& name);

// Loads a texture the way the engine does: the exact name, then with ".tga", ".jpg", ".png" in turn
// (any given extension is stripped first). nullopt when none exists; throws when one exists but is corrupt.
std::optional<Image> loadTexture(const FileSystem& fs, const std::string& name);
// The file loadTexture would read for `name` (nullopt: none exists), without reading it.
std::optional<std::string> findTexture(const FileSystem& fs, const std::string& name);
// Whether loadTexture would find an image for `name`, reading only the file's first 64 KiB (its header),
// not its pixels; throws FormatError as decodeImage does when the header is not an image's.
bool probeTexture(const FileSystem& fs, const std::string& name);
// The header part of decodeImage: throws its FormatError when the bytes' header is not an image's.
void probeImage(std::span<const uint8_t> bytes, const std::string& name);

// Writes an 8-bit image (PNG, TGA or BMP by extension) through stb_image_write; throws FormatError.
void writeImage(const std::string& path, int width, int height, int channels,
                std::span<const uint8_t> pixels);

} // namespace bsp
