// The virtual file system (search order, case-insensitivity, pk3 errors) and image decoding through it.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <zip.h>

#include "bsp/error.h"
#include "bsp/filesystem.h"
#include "bsp/image.h"
#include "tests/support/test_support.h"

namespace {

namespace fs = std::filesystem;

void writeFile(const fs::path& path, const std::string& content) {
    fs::create_directories(path.parent_path());
    std::ofstream(path, std::ios::binary) << content;
}

// A pk3 with the given members, made with libzip.
void writeZip(const fs::path& path, const std::vector<std::pair<std::string, std::string>>& members) {
    fs::create_directories(path.parent_path());
    int error = 0;
    zip_t* archive = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &error);
    ASSERT_NE(archive, nullptr);
    for (const auto& [name, content] : members) {
        if (name.ends_with('/')) {
            ASSERT_GE(zip_dir_add(archive, name.c_str(), 0), 0);
            continue;
        }
        zip_source_t* source = zip_source_buffer(archive, content.data(), content.size(), 0);
        ASSERT_NE(source, nullptr);
        ASSERT_GE(zip_file_add(archive, name.c_str(), source, ZIP_FL_OVERWRITE), 0);
    }
    ASSERT_EQ(zip_close(archive), 0); // the buffers are read here, while `members` is alive
}

std::string readText(const bsp::FileSystem& files, const std::string& path) {
    const auto bytes = files.read(path);
    return bytes ? std::string(bytes->begin(), bytes->end()) : "<missing>";
}

uint16_t le16(const std::vector<uint8_t>& b, size_t at) {
    return uint16_t(b.at(at) | (b.at(at + 1) << 8));
}

// Width and height from a JPEG's start-of-frame marker, read independently of OpenImageIO.
std::pair<int, int> jpegSize(const std::vector<uint8_t>& b) {
    size_t at = 2;
    while (at + 9 < b.size()) {
        if (b[at] != 0xFF) return {0, 0};
        const uint8_t marker = b[at + 1];
        const size_t length = size_t(b[at + 2] << 8 | b[at + 3]);
        if (marker >= 0xC0 && marker <= 0xC3) return {b[at + 7] << 8 | b[at + 8], b[at + 5] << 8 | b[at + 6]};
        at += 2 + length;
    }
    return {0, 0};
}

TEST(FileSystem, OpenArenaIndex) {
    const bsp::FileSystem& oa = q3test::openArena();
    ASSERT_EQ(oa.searchFolders().size(), 1u);
    EXPECT_EQ(fs::path(oa.searchFolders()[0]), fs::absolute(fs::path(q3test::openArenaBase()) / "baseoa"));
    // unzip -Z1 of every pk3, lower-cased, sort -u: 120 distinct scripts/*.shader, 85 maps/*.bsp.
    EXPECT_EQ(oa.list("scripts", ".shader").size(), 120u);
    EXPECT_EQ(oa.list("maps/", ".BSP").size(), 85u);
    const auto maps = oa.list("maps", ".bsp");
    EXPECT_TRUE(std::is_sorted(maps.begin(), maps.end()));
    EXPECT_TRUE(std::binary_search(maps.begin(), maps.end(), "maps/oacmpdm8.bsp"));

    // unzip -l z_oacmp-volume1-v3.pk3 maps/oacmpdm8.bsp: 1571176 bytes; any case and separators work.
    const auto bsp = oa.read("MAPS\\OacmpDM8.bsp");
    ASSERT_TRUE(bsp.has_value());
    EXPECT_EQ(bsp->size(), 1571176u);
    EXPECT_EQ(std::string(bsp->begin(), bsp->begin() + 4), "IBSP");
    EXPECT_TRUE(oa.exists("/maps/oacmpdm8.bsp"));
    EXPECT_FALSE(oa.exists("maps/no_such_map.bsp"));
    EXPECT_FALSE(oa.read("maps/no_such_map.bsp").has_value());

    // scripts/cosmoflash.shader is in pak0 (19264 bytes), pak6-patch085 (34798) and pak6-patch088
    // (34605): the pk3 whose name sorts last wins.
    const auto shader = oa.read("scripts/cosmoflash.shader");
    ASSERT_TRUE(shader.has_value());
    EXPECT_EQ(shader->size(), 34605u);
    EXPECT_EQ(oa.describe("scripts/cosmoflash.shader"),
              q3test::openArenaBase() + "/baseoa/pak6-patch088.pk3:scripts/cosmoflash.shader");
}

TEST(FileSystem, SearchOrderWithModsLooseFilesAndCase) {
    const fs::path root = q3test::tempDir("fs_order");
    const fs::path base = root / "base";
    writeZip(base / "baseq3" / "pak0.pk3", {{"scripts/a.shader", "pak0"},
                                            {"scripts/b.shader", "pak0"},
                                            {"Textures/Mixed/Case.TGA", "pak0 tga"},
                                            {"maps/", ""},
                                            {"maps/deep/x.bsp", "deep"}});
    writeZip(base / "baseq3" / "PAK1.pk3", {{"scripts/a.shader", "pak1"}, {"scripts/c.shader", "pak1"}});
    writeFile(base / "baseq3" / "scripts" / "C.Shader", "loose base");
    writeZip(base / "mod" / "zzz.pk3", {{"scripts/b.shader", "mod pk3"}});
    writeFile(base / "mod" / "Scripts" / "d.shader", "loose mod");
    writeFile(base / "mod" / "scripts" / "a.shader", "loose mod a");

    const bsp::FileSystem baseOnly(bsp::FileSystemOptions{{base.string()}, "baseq3", ""});
    EXPECT_EQ(readText(baseOnly, "scripts/a.shader"), "pak1"); // PAK1.pk3 sorts after pak0.pk3
    EXPECT_EQ(readText(baseOnly, "scripts/b.shader"), "pak0");
    EXPECT_EQ(readText(baseOnly, "scripts/c.shader"), "loose base"); // loose beats pk3
    EXPECT_EQ(readText(baseOnly, "textures/mixed/case.tga"), "pak0 tga");
    EXPECT_EQ(readText(baseOnly, "scripts/d.shader"), "<missing>");
    EXPECT_EQ(baseOnly.list("scripts", ".shader"),
              (std::vector<std::string>{"scripts/a.shader", "scripts/b.shader", "scripts/c.shader"}));
    EXPECT_EQ(baseOnly.list("maps", ""), std::vector<std::string>{}); // direct children only
    EXPECT_EQ(baseOnly.list("maps/deep", ".bsp"), std::vector<std::string>{"maps/deep/x.bsp"});
    EXPECT_EQ(baseOnly.describe("scripts/c.shader"), (base / "baseq3" / "scripts" / "C.Shader").string());

    // -fs_forbiddenpath: a pattern drops the pk3s (or game folders) it matches, case-insensitively.
    const bsp::FileSystem withoutPak1(bsp::FileSystemOptions{{base.string()}, "baseq3", ""}, {"pak1.pk?"});
    EXPECT_EQ(readText(withoutPak1, "scripts/a.shader"), "pak0");
    EXPECT_EQ(readText(withoutPak1, "scripts/c.shader"), "loose base");
    const bsp::FileSystem withoutMod(bsp::FileSystemOptions{{base.string()}, "baseq3", "mod"}, {"MOD"});
    EXPECT_EQ(withoutMod.searchFolders().size(), 1u);
    EXPECT_EQ(readText(withoutMod, "scripts/b.shader"), "pak0");

    const bsp::FileSystem withMod(bsp::FileSystemOptions{{base.string()}, "baseq3", "mod"});
    ASSERT_EQ(withMod.searchFolders().size(), 2u);
    EXPECT_EQ(fs::path(withMod.searchFolders()[0]).filename(), "mod");
    EXPECT_EQ(readText(withMod, "scripts/a.shader"), "loose mod a");
    EXPECT_EQ(readText(withMod, "scripts/b.shader"), "mod pk3");
    EXPECT_EQ(readText(withMod, "SCRIPTS/D.SHADER"), "loose mod");
    EXPECT_EQ(readText(withMod, "scripts/c.shader"), "loose base");
    EXPECT_EQ(withMod.list("scripts", ".shader").size(), 4u);

    // Several base paths: the first one's folders come first; missing folders are skipped.
    const fs::path second = root / "second";
    writeFile(second / "baseq3" / "scripts" / "a.shader", "second base");
    const bsp::FileSystem two(
        bsp::FileSystemOptions{{second.string(), base.string(), (root / "none").string()}, "baseq3", ""});
    EXPECT_EQ(two.searchFolders().size(), 2u);
    EXPECT_EQ(readText(two, "scripts/a.shader"), "second base");
    EXPECT_EQ(readText(two, "scripts/b.shader"), "pak0");
}

// readPrefix: the first bytes and the whole size, from a pk3 member (compressed) and from a loose file.
TEST(FileSystem, ReadPrefixGivesTheFirstBytesAndTheWholeSize) {
    const fs::path base = q3test::tempDir("fs_prefix") / "base";
    const std::string long1(100000, 'a'), long2 = std::string(70000, 'b') + "tail";
    writeZip(base / "baseq3" / "pak0.pk3", {{"textures/packed.tga", long1}, {"short.txt", "tiny"}});
    writeFile(base / "baseq3" / "textures" / "loose.tga", long2);
    const bsp::FileSystem files(bsp::FileSystemOptions{{base.string()}, "baseq3", ""});
    for (const auto& [path, content] :
         {std::pair{"textures/packed.tga", long1}, {"textures/loose.tga", long2}}) {
        const auto prefix = files.readPrefix(path, 1024);
        ASSERT_TRUE(prefix) << path;
        EXPECT_EQ(prefix->size, content.size()) << path;
        EXPECT_EQ(std::string(prefix->bytes.begin(), prefix->bytes.end()), content.substr(0, 1024)) << path;
    }
    // A limit past the end: the whole file.
    const auto whole = files.readPrefix("short.txt", 1024);
    ASSERT_TRUE(whole);
    EXPECT_EQ(whole->size, 4u);
    EXPECT_EQ(std::string(whole->bytes.begin(), whole->bytes.end()), "tiny");
    EXPECT_FALSE(files.readPrefix("missing.txt", 16));
}

TEST(FileSystem, BadPk3IsAnErrorNamingIt) {
    const fs::path root = q3test::tempDir("fs_bad");
    const fs::path pk3 = root / "baseq3" / "broken.pk3";
    writeFile(pk3, "this is not a zip archive at all");
    try {
        bsp::FileSystem files(bsp::FileSystemOptions{{root.string()}, "baseq3", ""});
        FAIL() << "no error";
    } catch (const bsp::FormatError& e) {
        EXPECT_EQ(e.file(), pk3.string());
        EXPECT_NE(std::string(e.what()).find("broken.pk3: cannot open as a pk3"), std::string::npos)
            << e.what();
    }

    // A real pk3 cut in half has lost its central directory.
    const auto whole = q3test::readOpenArena("maps/oacmpdm8.bsp");
    const fs::path cut = q3test::tempDir("fs_cut") / "baseq3" / "half.pk3";
    {
        writeZip(cut, {{"maps/x.bsp", std::string(whole.begin(), whole.end())}});
        const auto size = fs::file_size(cut);
        fs::resize_file(cut, size / 2);
    }
    EXPECT_THROW(
        bsp::FileSystem(bsp::FileSystemOptions{{cut.parent_path().parent_path().string()}, "baseq3", ""}),
        bsp::FormatError);
}

TEST(FileSystem, NormalizeVirtualPath) {
    EXPECT_EQ(bsp::normalizeVirtualPath("./Maps\\Foo.BSP"), "maps/foo.bsp");
    EXPECT_EQ(bsp::normalizeVirtualPath("/textures/x.tga"), "textures/x.tga");
    EXPECT_EQ(bsp::normalizeVirtualPath(""), "");
}

TEST(Image, DecodesPk3TexturesAtTheirHeaderSize) {
    const bsp::FileSystem& oa = q3test::openArena();
    for (const std::string path : {"textures/acc_dm3/brwnwater.tga", "levelshots/oacmpdm8.tga"}) {
        const auto bytes = q3test::readOpenArena(path);
        ASSERT_GE(bytes.size(), 18u);
        const int width = le16(bytes, 12), height = le16(bytes, 14); // TGA header fields
        const bsp::Image image = bsp::decodeImage(bytes, path);
        EXPECT_EQ(image.width, width) << path;
        EXPECT_EQ(image.height, height) << path;
        EXPECT_EQ(image.channels, 4);
        EXPECT_EQ(image.rgba.size(), size_t(width) * height * 4);
    }
    const auto jpeg = q3test::readOpenArena("textures/suction/solid_red.jpg");
    const auto [jpegWidth, jpegHeight] = jpegSize(jpeg);
    ASSERT_GT(jpegWidth, 0);
    // The shader's lightimage through the engine's extension fallback (no .tga exists, the .jpg does).
    const auto image = bsp::loadTexture(oa, "textures/suction/solid_red.tga");
    ASSERT_TRUE(image.has_value());
    EXPECT_EQ(image->width, jpegWidth);
    EXPECT_EQ(image->height, jpegHeight);
    const auto mean = image->average();
    EXPECT_GT(mean[0], 0.5f); // "solid red"
    EXPECT_LT(mean[1], 0.3f);
    EXPECT_EQ(mean[3], 1.0f);
    EXPECT_FALSE(bsp::loadTexture(oa, "textures/suction/no_such_texture").has_value());
}

TEST(Image, AnalyticTexturesHaveTheirDocumentedColours) {
    const bsp::FileSystem files(bsp::FileSystemOptions{{q3test::testMapsBase()}, "baseq3", ""});
    // README: gray50 is 128, red is (200, 30, 30); all are uniform 16×16.
    const auto gray = bsp::loadTexture(files, "textures/q3light_test/gray50"); // no extension given
    ASSERT_TRUE(gray.has_value());
    EXPECT_EQ(gray->width, 16);
    EXPECT_EQ(gray->height, 16);
    for (float channel : {gray->average()[0], gray->average()[1], gray->average()[2]})
        EXPECT_FLOAT_EQ(channel, 128.0f / 255.0f);
    const auto red = bsp::loadTexture(files, "TEXTURES/q3light_test/red.jpg"); // wrong extension, any case
    ASSERT_TRUE(red.has_value());
    const uint8_t* texel = red->texel(7, 9);
    EXPECT_EQ(texel[0], 200);
    EXPECT_EQ(texel[1], 30);
    EXPECT_EQ(texel[2], 30);
    EXPECT_EQ(texel[3], 255);
}

TEST(Image, TgaOriginCorruptFilesAndWriting) {
    // A 1×2 bottom-up (descriptor 0) 24-bit TGA: the first stored row is the bottom one.
    std::string tga(18, '\0');
    tga[2] = 2;                            // uncompressed true colour
    tga[12] = 1;                           // width 1
    tga[14] = 2;                           // height 2
    tga[16] = 24;                          // bits per pixel
    tga += std::string("\x00\x00\xff", 3); // bottom row: red (stored BGR)
    tga += std::string("\xff\x00\x00", 3); // top row: blue
    const std::vector<uint8_t> tgaBytes(tga.begin(), tga.end());
    const bsp::Image image = bsp::decodeImage(tgaBytes, "tiny.tga");
    ASSERT_EQ(image.width, 1);
    ASSERT_EQ(image.height, 2);
    EXPECT_EQ(image.texel(0, 0)[2], 255); // top: blue
    EXPECT_EQ(image.texel(0, 1)[0], 255); // bottom: red
    EXPECT_EQ(image.texel(0, 1)[3], 255);

    // 32-bit TGA alpha is straight: colour under alpha 0 survives (no premultiplication).
    std::string tga32(18, '\0');
    tga32[2] = 2;
    tga32[12] = 1;
    tga32[14] = 1;
    tga32[16] = 32;
    tga32[17] = 0x28; // top-left origin, 8 alpha bits
    tga32 += std::string("\x0a\x14\x1e\x00", 4);
    const bsp::Image straight =
        bsp::decodeImage(std::vector<uint8_t>(tga32.begin(), tga32.end()), "alpha.tga");
    EXPECT_EQ(std::vector<uint8_t>(straight.rgba.begin(), straight.rgba.end()),
              (std::vector<uint8_t>{30, 20, 10, 0}));

    const fs::path root = q3test::tempDir("image");
    writeFile(root / "baseq3" / "textures" / "bad.tga", "garbage, not an image");
    const bsp::FileSystem files(bsp::FileSystemOptions{{root.string()}, "baseq3", ""});
    try {
        bsp::loadTexture(files, "textures/bad");
        FAIL() << "no error";
    } catch (const bsp::FormatError& e) {
        EXPECT_NE(std::string(e.what()).find("bad.tga: not a decodable image"), std::string::npos)
            << e.what();
    }
    EXPECT_THROW(bsp::decodeImage({}, "empty.png"), bsp::FormatError);

    // Written as PNG, read back unchanged.
    std::vector<uint8_t> pixels(3 * 2 * 4);
    for (size_t i = 0; i < pixels.size(); ++i)
        pixels[i] = uint8_t(i * 11);
    const fs::path png = root / "out.png";
    bsp::writeImage(png.string(), 3, 2, 4, pixels);
    std::ifstream in(png, std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const bsp::Image back = bsp::decodeImage(bytes, png.string());
    EXPECT_EQ(back.width, 3);
    EXPECT_EQ(back.height, 2);
    EXPECT_EQ(back.rgba, pixels);
    EXPECT_THROW(bsp::writeImage((root / "no_folder" / "x.png").string(), 3, 2, 4, pixels), bsp::FormatError);
    EXPECT_THROW(bsp::writeImage((root / "x.png").string(), 3, 2, 4, std::span(pixels).first(5)),
                 bsp::FormatError);
}

} // namespace
