// Malformed and hostile input to the q3light binary, table-driven: each case must end with its expected
// exit status and message (a substring of the output), within a time bound, under a 4 GiB address-space
// limit (not in sanitizer builds, where ASan needs the address space: there peak memory is checked), with
// the input files untouched and no sanitizer report.
#include <cmath>
#include <cstring>
#include <functional>

#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "bsp/entities.h"
#include "reliability/process.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using q3rel::readBytes;
using q3rel::writeBytes;
using q3rel::writeText;

constexpr uint64_t kAddressSpace = uint64_t(4) << 30;
constexpr long kMaxRssKiB = 3L << 20; // 3 GiB

// The folder a case works in: a copy of maps/testmaps; `map` is baseq3/maps/stress_tiny.map in it.
struct Workspace {
    fs::path root;
    std::string name = "stress_tiny";
    fs::path maps() const { return root / "baseq3" / "maps"; }
    fs::path map() const { return maps() / (name + ".map"); }
    fs::path bsp() const { return maps() / (name + ".bsp"); }
    std::string arg(const fs::path& p) const { return p.string(); }

    bsp::Bsp readBsp() const { return bsp::readBsp(bsp().string()); }
    void writeBsp(const bsp::Bsp& b) const { writeBytes(bsp(), bsp::serializeBsp(b)); }
    // Edits the raw bytes of the BSP.
    void editBytes(const std::function<void(std::vector<uint8_t>&)>& edit) const {
        std::vector<uint8_t> bytes = readBytes(bsp());
        edit(bytes);
        writeBytes(bsp(), bytes);
    }
    void setLump(std::vector<uint8_t>& bytes, int lump, int32_t offset, int32_t length) const {
        std::memcpy(bytes.data() + 8 + lump * 8, &offset, 4);
        std::memcpy(bytes.data() + 8 + lump * 8 + 4, &length, 4);
    }
    std::pair<int32_t, int32_t> lump(const std::vector<uint8_t>& bytes, int lump) const {
        int32_t offset, length;
        std::memcpy(&offset, bytes.data() + 8 + lump * 8, 4);
        std::memcpy(&length, bytes.data() + 8 + lump * 8 + 4, 4);
        return {offset, length};
    }
    // Appends entities to the .map (lights) or replaces its text.
    void appendToMap(const std::string& text) const {
        const std::vector<uint8_t> old = readBytes(map());
        writeText(map(), std::string(old.begin(), old.end()) + text);
    }
    void editWorldspawn(const std::string& key, const std::string& value) const {
        bsp::Bsp b = readBsp();
        std::vector<bsp::Entity> entities = bsp::parseEntities(b.entities, "bsp");
        entities.at(0).set(key, value);
        b.entities = bsp::serializeEntities(entities) + '\0';
        writeBsp(b);
    }
};

struct Case {
    std::string name;
    // Prepares the workspace; returns the q3light arguments after the program name.
    std::function<std::vector<std::string>(const Workspace&)> setup;
    int exitCode;
    std::string message; // a substring of the output
    double seconds = 60.0;
    std::string map = "stress_tiny"; // the test map the workspace lights
};

void PrintTo(const Case& c, std::ostream* os) {
    *os << c.name;
}

std::vector<std::string> lightArgs(const Workspace& w, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"-light", "-fast", "-fs_basepath", w.root.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    args.push_back(w.map().string());
    return args;
}

const std::vector<Case>& cases() {
    static const std::vector<Case> kCases = {
        // --- the command line
        {"no_input", [](const Workspace&) { return std::vector<std::string>{"-light"}; }, 2,
         "input is required"},
        {"unknown_option", [](const Workspace& w) { return lightArgs(w, {"-nosuchoption"}); }, 2,
         "The following argument was not expected: --nosuchoption"},
        {"option_without_value",
         [](const Workspace& w) {
             return std::vector<std::string>{"-light", w.map().string(), "-threads"};
         },
         2, "--threads"},
        {"threads_out_of_range",
         [](const Workspace& w) {
             return lightArgs(w, {"-threads", "100000"});
         },
         2, "-threads: '100000' is outside 0 to 1024"},
        {"samplesize_zero",
         [](const Workspace& w) {
             return lightArgs(w, {"-samplesize", "0"});
         },
         2, "-samplesize: '0' is outside 1 to 1024"},
        {"samplesize_nan",
         [](const Workspace& w) {
             return lightArgs(w, {"-samplesize", "nan"});
         },
         2, "-samplesize: 'nan' is not a finite number"},
        {"negative_bounce",
         [](const Workspace& w) {
             return lightArgs(w, {"-bounce", "-1"});
         },
         2, "-bounce: '-1' is outside 0 to 1000"},
        {"missing_map",
         [](const Workspace& w) {
             return std::vector<std::string>{"-light", (w.maps() / "missing.map").string()};
         },
         2, "missing.bsp: cannot open: No such file or directory"},
        {"wrong_extension",
         [](const Workspace& w) {
             return std::vector<std::string>{"-light", (w.maps() / "stress_tiny.txt").string()};
         },
         2, "expected a .map or .bsp file"},
        {"output_folder_missing",
         [](const Workspace& w) {
             return lightArgs(w, {"--output", (w.root / "no" / "such" / "x.bsp").string()});
         },
         2, "x.bsp: cannot create a temporary file beside it: No such file or directory"},
        {"bsp_is_a_directory",
         [](const Workspace& w) {
             fs::remove(w.bsp());
             fs::create_directories(w.bsp());
             return lightArgs(w);
         },
         2, "stress_tiny.bsp: "},

        // --- truncated and corrupt BSPs
        {"empty_bsp",
         [](const Workspace& w) {
             writeBytes(w.bsp(), {});
             return lightArgs(w);
         },
         2, "stress_tiny.bsp: truncated: 0 bytes is smaller than the 144-byte header"},
        {"truncated_header",
         [](const Workspace& w) {
             w.editBytes([](auto& b) { b.resize(100); });
             return lightArgs(w);
         },
         2, "truncated: 100 bytes"},
        {"truncated_mid_lump",
         [](const Workspace& w) {
             w.editBytes([](auto& b) { b.resize(b.size() / 2); });
             return lightArgs(w);
         },
         2, "past the end of the file"},
        {"wrong_magic",
         [](const Workspace& w) {
             w.editBytes([](auto& b) { b[3] = 'Q'; });
             return lightArgs(w);
         },
         2, "not an IBSP file (magic \"IBSQ\")"},
        {"wrong_version",
         [](const Workspace& w) {
             w.editBytes([](auto& b) { b[4] = 47; });
             return lightArgs(w);
         },
         2, "unsupported BSP version 47 (expected 46)"},
        {"negative_lump_length",
         [](const Workspace& w) {
             w.editBytes(
                 [&](auto& b) { w.setLump(b, bsp::LumpPlanes, w.lump(b, bsp::LumpPlanes).first, -16); });
             return lightArgs(w);
         },
         2, "lump 2 (planes) has negative offset or length"},
        {"lump_overlaps_header",
         [](const Workspace& w) {
             w.editBytes([&](auto& b) { w.setLump(b, bsp::LumpShaders, 8, 72); });
             return lightArgs(w);
         },
         2, "lump 1 (shaders) overlaps the header"},
        {"overlapping_lumps",
         [](const Workspace& w) {
             w.editBytes([&](auto& b) {
                 const auto planes = w.lump(b, bsp::LumpPlanes);
                 w.setLump(b, bsp::LumpDrawIndexes, planes.first, 16);
             });
             return lightArgs(w);
         },
         2, "overlaps lump"},
        {"lump_not_whole_records",
         [](const Workspace& w) {
             w.editBytes([&](auto& b) {
                 const auto s = w.lump(b, bsp::LumpSurfaces);
                 w.setLump(b, bsp::LumpSurfaces, s.first, s.second - 4);
             });
             return lightArgs(w);
         },
         2, "lump 13 (surfaces) length"},
        {"absurd_lump_length",
         [](const Workspace& w) {
             w.editBytes([&](auto& b) {
                 w.setLump(b, bsp::LumpDrawVerts, w.lump(b, bsp::LumpDrawVerts).first, 0x7FFFFFD4);
             });
             return lightArgs(w);
         },
         2, "lump 10 (drawverts) ends at byte"},
        {"absurd_visibility_clusters",
         [](const Workspace& w) {
             w.editBytes([&](auto& b) {
                 const size_t at = b.size();
                 b.resize(at + 16, 0);
                 const int32_t header[2] = {0x7FFFFFFF, 0x10000000};
                 std::memcpy(b.data() + at, header, 8);
                 w.setLump(b, bsp::LumpVisibility, int32_t(at), 16);
             });
             return lightArgs(w);
         },
         2, "visibility lump: 2147483647 clusters"},
        {"index_out_of_range",
         [](const Workspace& w) {
             bsp::Bsp b = w.readBsp();
             b.drawIndexes.at(size_t(b.surfaces.at(0).firstIndex)) = 1000000;
             w.writeBsp(b);
             return lightArgs(w);
         },
         2, "surface 0 index 0 is vertex 1000000"},
        {"first_vertex_absurd",
         [](const Workspace& w) {
             bsp::Bsp b = w.readBsp();
             b.surfaces.at(1).firstVert = 0x7FFFFFFF;
             w.writeBsp(b);
             return lightArgs(w);
         },
         2, "surface 1 has firstVert 2147483647"},
        {"shader_index_out_of_range",
         [](const Workspace& w) {
             bsp::Bsp b = w.readBsp();
             b.surfaces.at(0).shaderNum = -5;
             w.writeBsp(b);
             return lightArgs(w);
         },
         2, "surface 0 has shaderNum -5"},
        {"nan_vertex",
         [](const Workspace& w) {
             bsp::Bsp b = w.readBsp();
             b.drawVerts.at(3).xyz[1] = std::nanf("");
             w.writeBsp(b);
             return lightArgs(w);
         },
         2, "vertex 3 has a non-finite position"},
        {"entity_lump_unterminated",
         [](const Workspace& w) {
             bsp::Bsp b = w.readBsp();
             b.entities = "{\n\"classname\" \"worldspawn\"\n";
             w.writeBsp(b);
             return lightArgs(w);
         },
         2, "unterminated entity"},

        // --- geometry and lights that are valid but hostile
        {"coordinates_1e30",
         [](const Workspace& w) {
             bsp::Bsp b = w.readBsp();
             const bsp::Surface& s = b.surfaces.at(0);
             for (int k = 0; k < s.numVerts; ++k)
                 b.drawVerts.at(size_t(s.firstVert + k)).xyz[0] *= 1e28f;
             w.writeBsp(b);
             return lightArgs(w);
         },
         0, "q3light: "},
        {"zero_area_triangles",
         [](const Workspace& w) {
             bsp::Bsp b = w.readBsp();
             const bsp::Surface& s = b.surfaces.at(0);
             for (int k = 1; k < s.numVerts; ++k)
                 std::memcpy(b.drawVerts.at(size_t(s.firstVert + k)).xyz,
                             b.drawVerts.at(size_t(s.firstVert)).xyz, 12);
             w.writeBsp(b);
             return lightArgs(w);
         },
         0, "q3light: "},
        {"collinear_triangles",
         [](const Workspace& w) {
             bsp::Bsp b = w.readBsp();
             const bsp::Surface& s = b.surfaces.at(2);
             const float* a = b.drawVerts.at(size_t(s.firstVert)).xyz;
             const float* c = b.drawVerts.at(size_t(s.firstVert + 1)).xyz;
             for (int k = 2; k < s.numVerts; ++k) {
                 float* p = b.drawVerts.at(size_t(s.firstVert + k)).xyz;
                 for (int i = 0; i < 3; ++i)
                     p[i] = a[i] + (c[i] - a[i]) * float(k);
             }
             w.writeBsp(b);
             return lightArgs(w);
         },
         0, "q3light: "},
        {"light_nan_colour",
         [](const Workspace& w) {
             w.appendToMap("{\n\"classname\" \"light\"\n\"origin\" \"0 0 64\"\n\"light\" \"300\"\n\"_color\" "
                           "\"nan nan nan\"\n}\n");
             return lightArgs(w);
         },
         0, "has a non-finite origin, value or colour; skipped"},
        {"light_nan_origin",
         [](const Workspace& w) {
             w.appendToMap("{\n\"classname\" \"light\"\n\"origin\" \"nan 0 inf\"\n\"light\" \"300\"\n}\n");
             return lightArgs(w);
         },
         0, "has a non-finite origin, value or colour; skipped"},
        {"light_origin_1e30",
         [](const Workspace& w) {
             w.appendToMap(
                 "{\n\"classname\" \"light\"\n\"origin\" \"1e30 -1e30 1e30\"\n\"light\" \"1e30\"\n}\n");
             return lightArgs(w);
         },
         0, "q3light: "},
        {"spotlight_negative_radius",
         [](const Workspace& w) {
             w.appendToMap(
                 "{\n\"classname\" \"light\"\n\"origin\" \"0 0 96\"\n\"light\" \"300\"\n\"target\" \"t\"\n"
                 "\"radius\" \"-64\"\n}\n{\n\"classname\" \"info_null\"\n\"origin\" \"0 0 0\"\n"
                 "\"targetname\" \"t\"\n}\n");
             return lightArgs(w);
         },
         0, "has a negative or non-finite radius; using 64"},
        {"light_negative_value",
         [](const Workspace& w) {
             w.appendToMap("{\n\"classname\" \"light\"\n\"origin\" \"0 0 64\"\n\"light\" \"-300\"\n}\n");
             return lightArgs(w);
         },
         0, "has a negative value; skipped"},
        {"sun_entity_billion_samples",
         [](const Workspace& w) {
             w.appendToMap(
                 "{\n\"classname\" \"light\"\n\"origin\" \"0 0 512\"\n\"light\" \"100\"\n\"_sun\" \"1\"\n"
                 "\"_deviance\" \"5\"\n\"_samples\" \"1000000000\"\n}\n");
             return lightArgs(w);
         },
         0, "_samples", 120.0},
        {"gridsize_tiny",
         [](const Workspace& w) {
             w.editWorldspawn("gridsize", "0.01 0.01 0.01");
             return lightArgs(w);
         },
         0, "q3light: ", 120.0},
        {"gridsize_infinite",
         [](const Workspace& w) {
             w.editWorldspawn("gridsize", "inf inf inf");
             return lightArgs(w);
         },
         0, "q3light: "},
        {"patch_even_size",
         [](const Workspace& w) {
             // A 4×3 patch: sizes must be odd.
             bsp::Bsp b = w.readBsp();
             bsp::Surface s = b.surfaces.at(0);
             s.surfaceType = bsp::SurfacePatch;
             s.firstVert = 0;
             s.numVerts = 12;
             s.numIndexes = 0;
             s.firstIndex = 0;
             s.patchWidth = 4;
             s.patchHeight = 3;
             b.surfaces.push_back(s);
             b.models.at(0).numSurfaces += 1;
             w.writeBsp(b);
             return lightArgs(w);
         },
         2, "patch"},

        // --- text inputs
        {"map_unterminated_brace",
         [](const Workspace& w) {
             w.appendToMap("{\n\"classname\" \"light\"\n\"origin\" \"0 0 64\"\n");
             return lightArgs(w);
         },
         2, "unterminated entity (no closing '}')"},
        {"map_ten_megabyte_token",
         [](const Workspace& w) {
             w.appendToMap(std::string(10 << 20, 'z'));
             return lightArgs(w);
         },
         2, "expected '{' to start an entity, found \"zzzz", 30.0},
        {"map_binary_garbage",
         [](const Workspace& w) {
             std::string garbage;
             for (int i = 0; i < 4096; ++i)
                 garbage.push_back(char((i * 7919 + 13) % 256));
             writeText(w.map(), garbage);
             return lightArgs(w);
         },
         2, "stress_tiny.map: line 1: "},
        {"srf_corrupt",
         [](const Workspace& w) {
             writeText(w.maps() / "stress_tiny.srf", "default\n{\n\tsampleSize sixteen\n}\n");
             return lightArgs(w);
         },
         2, "stress_tiny.srf: line 3: bad number for sampleSize: \"sixteen\""},
        {"pk3_not_a_zip",
         [](const Workspace& w) {
             writeText(w.root / "baseq3" / "zz_broken.pk3", "PK\x03\x04 but not really a zip archive\n");
             return lightArgs(w);
         },
         2, "zz_broken.pk3: cannot open as a pk3 (zip) archive"},
        {"texture_not_an_image",
         [](const Workspace& w) {
             writeText(w.root / "baseq3" / "textures" / "q3light_test" / "gray50.tga",
                       "not an image at all\n");
             return lightArgs(w);
         },
         0, "gray50.tga: not a decodable image"},
        {"shader_script_garbage",
         [](const Workspace& w) {
             writeText(w.root / "baseq3" / "scripts" / "garbage.shader",
                       "}}} {{ textures/x\n/* never closed");
             return lightArgs(w);
         },
         0, "garbage.shader:"},
        {"shader_sun_billion_samples",
         [](const Workspace& w) {
             // Sorts before q3light_test.shader, so this definition of the sky shader wins.
             writeText(w.root / "baseq3" / "scripts" / "aa_sky.shader",
                       "textures/q3light_test/sky\n{\n\tsurfaceparm sky\n\tsurfaceparm nolightmap\n"
                       "\tq3map_sunExt 1 1 1 200 45 60 5 1000000000\n}\n");
             return lightArgs(w);
         },
         0, "samples", 120.0, "sun"},
        {"bsp_without_map",
         [](const Workspace& w) {
             fs::remove(w.map());
             return std::vector<std::string>{"-light", "-fast", "-fs_basepath", w.root.string(),
                                             w.bsp().string()};
         },
         0, "no .map beside the BSP"},
    };
    return kCases;
}

class BadInput : public testing::TestWithParam<Case> {};

TEST_P(BadInput, ClearErrorBoundedAndInputUntouched) {
    const Case& c = GetParam();
    Workspace w{q3test::tempDir("bad_" + c.name), c.map};
    fs::copy(q3test::testMapsBase(), w.root, fs::copy_options::recursive);
    q3rel::ProcessOptions options;
    options.argv = {q3test::q3lightBinary()};
    const std::vector<std::string> args = c.setup(w);
    options.argv.insert(options.argv.end(), args.begin(), args.end());
    options.timeoutSeconds = c.seconds;
    options.addressSpaceBytes = kAddressSpace;
    // What the case left as input, to compare with after the run.
    std::vector<std::pair<fs::path, std::vector<uint8_t>>> inputs;
    for (const fs::path& p : {w.bsp(), w.map()})
        if (fs::is_regular_file(p)) inputs.emplace_back(p, readBytes(p));

    const q3rel::ProcessResult r = q3rel::runProcess(options);
    const std::string tail =
        r.output.size() > 3000 ? "…" + r.output.substr(r.output.size() - 3000) : r.output;
    EXPECT_FALSE(r.timedOut) << r.describe() << "\n" << tail;
    EXPECT_EQ(r.signal, 0) << r.describe() << "\n" << tail;
    EXPECT_EQ(r.exitCode, c.exitCode) << r.describe() << "\n" << tail;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << "expected \"" << c.message << "\"\n" << tail;
    EXPECT_LT(r.maxRssKiB, kMaxRssKiB) << r.describe();
    if (auto report = q3rel::sanitizerReport(r.output)) ADD_FAILURE() << "sanitizer: " << *report;
    // Messages are lines a person reads: none is longer than 1000 characters.
    size_t longest = 0, start = 0;
    while (start < r.output.size()) {
        const size_t end = std::min(r.output.find('\n', start), r.output.size());
        longest = std::max(longest, end - start);
        start = end + 1;
    }
    EXPECT_LT(longest, 1000u) << "a line of " << longest << " characters";
    if (r.exitCode != 0) {
        // A failed run changes nothing: the inputs are as they were and nothing new sits beside them.
        for (const auto& [path, bytes] : inputs)
            EXPECT_TRUE(readBytes(path) == bytes) << path << " changed";
        EXPECT_TRUE(q3rel::filesStartingWith(w.maps(), w.name + ".bsp.tmp").empty());
    }
}

INSTANTIATE_TEST_SUITE_P(Table, BadInput, testing::ValuesIn(cases()),
                         [](const testing::TestParamInfo<Case>& info) { return info.param.name; });

TEST(BadInputTable, HasAtLeastThirtyCases) {
    EXPECT_GE(cases().size(), 30u);
}

} // namespace
