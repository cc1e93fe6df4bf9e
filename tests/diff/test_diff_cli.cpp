// `q3light diff` through runDiff: exit codes, messages, the JSON file and the HTML report, on oacmpdm5 and
// copies of it written to a temporary folder.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bsp/image.h"
#include "q3light/diff/diff_cli.h"
#include "q3light/diff/diff_report.h"
#include "tests/support/test_support.h"

namespace {

namespace fs = std::filesystem;

const bsp::Bsp& oacmpdm5() {
    static const bsp::Bsp map = [] {
        const std::vector<uint8_t> bytes = q3test::readOpenArena("maps/oacmpdm5.bsp");
        return bsp::parseBsp(bytes, "oacmpdm5.bsp");
    }();
    return map;
}

struct CliResult {
    int status = -1;
    std::string out, err;
};

CliResult runDiff(std::vector<std::string> arguments) {
    arguments.insert(arguments.begin(), "diff");
    std::vector<char*> argv;
    for (std::string& argument : arguments)
        argv.push_back(argument.data());
    argv.push_back(nullptr);
    std::ostringstream out, err;
    std::streambuf* oldOut = std::cout.rdbuf(out.rdbuf());
    std::streambuf* oldErr = std::cerr.rdbuf(err.rdbuf());
    CliResult result;
    result.status = q3l::diff::runDiff(int(arguments.size()), argv.data());
    std::cout.rdbuf(oldOut);
    std::cerr.rdbuf(oldErr);
    result.out = out.str();
    result.err = err.str();
    return result;
}

std::string writeMap(const bsp::Bsp& map, const fs::path& folder, const std::string& name) {
    const std::string path = (folder / name).string();
    bsp::writeBspAtomic(map, path);
    return path;
}

uint8_t* luxel(bsp::Bsp& map, int page, int x, int y) {
    return &map.lightmaps[size_t(page) * bsp::kLightmapBytes +
                          (size_t(y) * bsp::kLightmapSize + size_t(x)) * 3];
}

// The texels a lightmapped surface owns: the box of texel centres its vertices' lightmap coordinates span
// (q3map2 puts the outer vertices on texel centres and leaves lightmapX/Y/Width/Height zero).
struct TexelBox {
    int page = -1, x0 = 0, y0 = 0, x1 = -1, y1 = -1; // inclusive
    bool overlaps(const TexelBox& o) const {
        return page == o.page && x0 <= o.x1 && o.x0 <= x1 && y0 <= o.y1 && o.y0 <= y1;
    }
};

TexelBox texelBox(const bsp::Bsp& map, size_t index) {
    const bsp::Surface& s = map.surfaces[index];
    if (s.lightmapNum < 0 || s.surfaceType == bsp::SurfaceFlare) return {};
    float lowX = 1e9f, lowY = 1e9f, highX = -1e9f, highY = -1e9f;
    for (int k = 0; k < s.numVerts; ++k) {
        const float* lightmap = map.drawVerts[size_t(s.firstVert + k)].lightmap;
        lowX = std::min(lowX, lightmap[0] * 128.0f - 0.5f);
        highX = std::max(highX, lightmap[0] * 128.0f - 0.5f);
        lowY = std::min(lowY, lightmap[1] * 128.0f - 0.5f);
        highY = std::max(highY, lightmap[1] * 128.0f - 0.5f);
    }
    return {s.lightmapNum, int(std::floor(lowX + 0.01f)), int(std::floor(lowY + 0.01f)),
            int(std::ceil(highX - 0.01f)), int(std::ceil(highY - 0.01f))};
}

// Planar lightmapped surfaces whose texels no other surface shares and whose luxels have room for +20,
// largest first.
std::vector<int> isolatedSurfaces(bsp::Bsp map) {
    std::vector<TexelBox> boxes;
    for (size_t i = 0; i < map.surfaces.size(); ++i)
        boxes.push_back(texelBox(map, i));
    std::vector<int> found;
    for (size_t i = 0; i < map.surfaces.size(); ++i) {
        const TexelBox& box = boxes[i];
        if (map.surfaces[i].surfaceType != bsp::SurfacePlanar || box.page < 0 || box.x1 - box.x0 < 2 ||
            box.y1 - box.y0 < 2)
            continue;
        bool usable = true;
        for (size_t j = 0; j < boxes.size() && usable; ++j)
            usable = j == i || !box.overlaps(boxes[j]);
        for (int y = box.y0; y <= box.y1 && usable; ++y)
            for (int x = box.x0; x <= box.x1 && usable; ++x)
                usable = *std::max_element(luxel(map, box.page, x, y), luxel(map, box.page, x, y) + 3) <= 235;
        if (usable) found.push_back(int(i));
    }
    const auto area = [&](int k) {
        const TexelBox& box = boxes[size_t(k)];
        return (box.x1 - box.x0 + 1) * (box.y1 - box.y0 + 1);
    };
    std::stable_sort(found.begin(), found.end(), [&](int a, int b) { return area(a) > area(b); });
    return found;
}

void brighten(bsp::Bsp& map, int surface, int amount) {
    const TexelBox box = texelBox(map, size_t(surface));
    for (int y = box.y0; y <= box.y1; ++y)
        for (int x = box.x0; x <= box.x1; ++x)
            for (int c = 0; c < 3; ++c)
                luxel(map, box.page, x, y)[c] += uint8_t(amount);
}

nlohmann::json readJson(const fs::path& path) {
    std::ifstream in(path);
    return nlohmann::json::parse(in);
}

size_t count(const std::string& text, const std::string& what) {
    size_t n = 0;
    for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size()))
        ++n;
    return n;
}

class DiffCli : public ::testing::Test {
  protected:
    void SetUp() override {
        folder_ = q3test::tempDir("diff_cli");
        original_ = writeMap(oacmpdm5(), folder_, "original.bsp");
    }
    fs::path folder_;
    std::string original_;
};

TEST_F(DiffCli, IdenticalMapsPassAndTheJsonSaysSo) {
    const std::string copy = writeMap(oacmpdm5(), folder_, "copy.bsp");
    const fs::path json = folder_ / "same.json";
    const CliResult result = runDiff({original_, copy, "--json", json.string()});
    EXPECT_EQ(result.status, 0) << result.out << result.err;
    EXPECT_NE(result.out.find("PASS"), std::string::npos) << result.out;
    const nlohmann::json figures = readJson(json);
    EXPECT_EQ(figures["pass"], true);
    EXPECT_EQ(figures["old"], original_);
    EXPECT_GT(figures["lightmap"]["samples"].get<uint64_t>(), 0u);
    EXPECT_EQ(figures["lightmap"]["rmse"].get<double>(), 0.0);
    EXPECT_TRUE(figures["lightmap"]["psnr"].is_null());
    EXPECT_EQ(figures["vertex"]["maxAbs"].get<double>(), 0.0);
    EXPECT_EQ(figures["grid"]["ambient"]["mean"].get<double>(), 0.0);
    EXPECT_GT(figures["grid"]["cellsCompared"].get<uint64_t>(), 0u);
    EXPECT_TRUE(figures["worst"].empty());
    EXPECT_TRUE(figures["mismatches"].empty());
}

TEST_F(DiffCli, BrightenedSurfacesFailTheDefaultCheckAndAreListedWorstFirst) {
    const std::vector<int> candidates = isolatedSurfaces(oacmpdm5());
    ASSERT_GE(candidates.size(), 2u);
    bsp::Bsp changed = oacmpdm5();
    brighten(changed, candidates[0], 10);
    brighten(changed, candidates[1], 20);
    const std::string changedPath = writeMap(changed, folder_, "brighter.bsp");
    const fs::path json = folder_ / "brighter.json";

    const CliResult strict = runDiff({original_, changedPath, "--json", json.string()});
    EXPECT_EQ(strict.status, 1) << strict.out << strict.err;
    EXPECT_NE(strict.out.find("FAIL"), std::string::npos) << strict.out;
    const nlohmann::json figures = readJson(json);
    EXPECT_EQ(figures["pass"], false);
    ASSERT_EQ(figures["worst"].size(), 2u);
    EXPECT_EQ(figures["worst"][0]["surface"], candidates[1]);
    EXPECT_EQ(figures["worst"][0]["shader"], oacmpdm5().shaderName(candidates[1]));
    EXPECT_NEAR(figures["worst"][0]["mean"].get<double>(), 20.0, 1e-3);
    EXPECT_EQ(figures["worst"][1]["surface"], candidates[0]);
    EXPECT_NEAR(figures["worst"][1]["rmse"].get<double>(), 10.0, 1e-3);
    EXPECT_EQ(figures["worst"][1]["lighting"], "lightmap");
    EXPECT_EQ(figures["worst"][1]["centroid"].size(), 3u);
    EXPECT_GT(figures["lightmap"]["mean"].get<double>(), 0.0);

    // The whole map's RMSE is far below 10, so a loose RMSE limit passes; a PSNR limit of 80 dB does not.
    EXPECT_EQ(runDiff({original_, changedPath, "--max-rmse", "5"}).status, 0);
    EXPECT_EQ(runDiff({original_, changedPath, "--min-psnr", "80"}).status, 1);
    // A threshold above both changes passes the default check.
    EXPECT_EQ(runDiff({original_, changedPath, "--threshold", "25"}).status, 0);
}

TEST_F(DiffCli, DifferentGeometryIsRefusedWithExitCode2) {
    const std::vector<int> candidates = isolatedSurfaces(oacmpdm5());
    ASSERT_FALSE(candidates.empty());
    const int surface = candidates[0];

    bsp::Bsp moved = oacmpdm5();
    moved.drawVerts[size_t(moved.surfaces[size_t(surface)].firstVert + 2)].xyz[0] -= 8.0f;
    const CliResult movedResult = runDiff({original_, writeMap(moved, folder_, "moved.bsp")});
    EXPECT_EQ(movedResult.status, 2);
    EXPECT_NE(movedResult.err.find("geometry differs"), std::string::npos) << movedResult.err;
    EXPECT_NE(movedResult.err.find("surface " + std::to_string(surface)), std::string::npos)
        << movedResult.err;
    EXPECT_NE(movedResult.err.find("vertex 2"), std::string::npos) << movedResult.err;
    EXPECT_EQ(std::count(movedResult.err.begin(), movedResult.err.end(), '\n'), 1) << movedResult.err;

    // Removed from the world model, with the models and leaves renumbered so the file stays valid.
    bsp::Bsp removed = oacmpdm5();
    ASSERT_LT(surface, removed.models[0].numSurfaces);
    removed.surfaces.erase(removed.surfaces.begin() + surface);
    for (bsp::Model& model : removed.models)
        if (model.firstSurface > surface) --model.firstSurface;
    removed.models[0].numSurfaces -= 1;
    removed.leafSurfaces.erase(
        std::remove(removed.leafSurfaces.begin(), removed.leafSurfaces.end(), int32_t(surface)),
        removed.leafSurfaces.end());
    for (int32_t& leafSurface : removed.leafSurfaces)
        if (leafSurface > surface) --leafSurface;
    for (bsp::Leaf& leaf : removed.leafs) {
        leaf.firstLeafSurface = 0;
        leaf.numLeafSurfaces = 0;
    }
    const CliResult removedResult = runDiff({original_, writeMap(removed, folder_, "removed.bsp")});
    EXPECT_EQ(removedResult.status, 2);
    EXPECT_NE(removedResult.err.find("surface count differs"), std::string::npos) << removedResult.err;
}

TEST_F(DiffCli, UnreadableInputIsExitCode2WithTheFileNamed) {
    const std::vector<uint8_t> bytes = bsp::readWholeFile(original_);
    const fs::path truncated = folder_ / "truncated.bsp";
    {
        std::ofstream out(truncated, std::ios::binary);
        out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size() / 3));
    }
    const CliResult corrupt = runDiff({original_, truncated.string()});
    EXPECT_EQ(corrupt.status, 2);
    EXPECT_NE(corrupt.err.find(truncated.string()), std::string::npos) << corrupt.err;

    const std::string missing = (folder_ / "missing.bsp").string();
    const CliResult absent = runDiff({missing, original_});
    EXPECT_EQ(absent.status, 2);
    EXPECT_NE(absent.err.find(missing), std::string::npos) << absent.err;

    EXPECT_EQ(runDiff({original_}).status, 2);
    EXPECT_EQ(runDiff({original_, original_, "--max-rmse", "lots"}).status, 2);
    EXPECT_EQ(runDiff({"--help"}).status, 0);
}

TEST_F(DiffCli, ReportImagesAllExistAndDecode) {
    const std::vector<int> candidates = isolatedSurfaces(oacmpdm5());
    ASSERT_FALSE(candidates.empty());
    bsp::Bsp changed = oacmpdm5();
    brighten(changed, candidates[0], 10);
    const fs::path report = folder_ / "report";
    const CliResult result =
        runDiff({original_, writeMap(changed, folder_, "report.bsp"), "--report", report.string()});
    EXPECT_EQ(result.status, 1) << result.err;

    std::ifstream in(report / "index.html");
    ASSERT_TRUE(in);
    const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
    EXPECT_NE(html.find("</html>"), std::string::npos);
    for (const char* tag : {"table", "figure", "h2", "h3", "p", "ul", "tr"})
        EXPECT_EQ(count(html, "<" + std::string(tag) + ">") + count(html, "<" + std::string(tag) + " "),
                  count(html, "</" + std::string(tag) + ">"))
            << tag;

    const std::regex image("<img src=\"([^\"]+)\"");
    std::vector<std::string> sources;
    for (auto it = std::sregex_iterator(html.begin(), html.end(), image); it != std::sregex_iterator(); ++it)
        sources.push_back((*it)[1]);
    const int pages = oacmpdm5().numLightmaps();
    // The map, three per page, three for the one surface that differs.
    EXPECT_EQ(sources.size(), size_t(1 + 3 * pages + 3));
    for (const std::string& source : sources) {
        const fs::path file = report / source;
        ASSERT_TRUE(fs::is_regular_file(file)) << source;
        const bsp::Image decoded = bsp::decodeImage(bsp::readWholeFile(file.string()), source);
        EXPECT_GT(decoded.width, 0) << source;
        EXPECT_GT(decoded.height, 0) << source;
    }

    // The changed surface's heat crop: every luxel on the surface has the colour of a difference of 10.
    ASSERT_NE(std::find(sources.begin(), sources.end(), "worst_00_heat.png"), sources.end());
    const bsp::Image heat =
        bsp::decodeImage(bsp::readWholeFile((report / "worst_00_heat.png").string()), "heat");
    const TexelBox box = texelBox(changed, size_t(candidates[0]));
    EXPECT_EQ(heat.width, (box.x1 - box.x0 + 1) * 4);
    EXPECT_EQ(heat.height, (box.y1 - box.y0 + 1) * 4);
    const auto expected = q3l::diff::heatColour(10.0f, 8.0);
    size_t matching = 0;
    for (int y = 0; y < heat.height; ++y)
        for (int x = 0; x < heat.width; ++x)
            matching += std::equal(expected.begin(), expected.end(), heat.texel(x, y)) ? 1 : 0;
    EXPECT_GT(matching, size_t(heat.width * heat.height) / 4);
}

} // namespace
