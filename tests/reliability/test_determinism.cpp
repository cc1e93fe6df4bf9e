// Deterministic output: -threads 1 and -threads 2 write byte-identical files — the BSP whole (the recorded
// command line leaves out -threads) and, with -external, every lightmap image and the generated shader
// script. A real map with bounces (oacmpdm5 made unlit as the BSP stage leaves it, its .map's lights,
// -fast -bounce 2), and every option that runs work in parallel at once on a test map.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "bsp/bsp.h"
#include "reliability/process.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

// Every file under `root`, by relative path.
std::map<std::string, std::vector<uint8_t>> filesUnder(const fs::path& root) {
    std::map<std::string, std::vector<uint8_t>> files;
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(root))
        if (e.is_regular_file()) files[fs::relative(e.path(), root).string()] = q3rel::readBytes(e.path());
    return files;
}

// Lights the map in a fresh folder (always by the same relative path) and returns every file there. An
// OACMP map is made unlit from its shipped BSP; a test map (maps/testmaps) is unlit already.
std::map<std::string, std::vector<uint8_t>> light(const std::string& map, const std::string& tag,
                                                  std::vector<std::string> options) {
    const fs::path root = q3test::tempDir("determinism_" + map + "_" + tag);
    const bool testMap = fs::exists(fs::path(q3test::testMapsBase()) / "baseq3" / "maps" / (map + ".map"));
    const std::string game = testMap ? "baseq3" : "baseoa";
    fs::create_directories(root / game / "maps");
    if (testMap) {
        fs::copy(q3test::testMapsBase(), root, fs::copy_options::recursive);
    } else {
        bsp::Bsp unlit = bsp::parseBsp(q3test::readOpenArena("maps/" + map + ".bsp"), map);
        bsp::makeUnlit(unlit);
        bsp::writeBspAtomic(unlit, (root / game / "maps" / (map + ".bsp")).string());
        q3rel::writeBytes(root / game / "maps" / (map + ".map"),
                          q3test::readOpenArena("sources/maps/" + map + ".map"));
    }
    q3rel::ProcessOptions o;
    o.argv = {q3test::q3lightBinary(), "-light"};
    o.argv.insert(o.argv.end(), options.begin(), options.end());
    for (const std::string& a :
         {std::string("-fs_basepath"), testMap ? std::string(".") : q3test::openArenaBase(),
          std::string("-fs_basegame"), game, std::string("--no-backup")})
        o.argv.push_back(a);
    o.argv.push_back(game + "/maps/" + map + ".map");
    o.cwd = root;
    o.timeoutSeconds = 600;
    const q3rel::ProcessResult r = q3rel::runProcess(o);
    EXPECT_EQ(r.exitCode, 0) << tag << "\n" << r.output;
    if (auto report = q3rel::sanitizerReport(r.output)) ADD_FAILURE() << tag << ": sanitizer: " << *report;
    return filesUnder(root);
}

// Where two byte strings first differ, for the failure message.
std::string firstDifference(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
    if (a.size() != b.size()) return "sizes " + std::to_string(a.size()) + " and " + std::to_string(b.size());
    const auto mismatch = std::mismatch(a.begin(), a.end(), b.begin());
    return "first difference at byte " + std::to_string(mismatch.first - a.begin());
}

void expectSameFilesForOneAndTwoThreads(const std::string& map, const std::vector<std::string>& options) {
    std::vector<std::string> one = options, two = options;
    one.insert(one.end(), {"-threads", "1"});
    two.insert(two.end(), {"-threads", "2"});
    const auto a = light(map, "t1", one);
    const auto b = light(map, "t2", two);
    ASSERT_FALSE(a.empty());
    EXPECT_EQ(a.size(), b.size());
    for (const auto& [path, bytes] : a) {
        const auto other = b.find(path);
        if (other == b.end()) {
            ADD_FAILURE() << path << " only with -threads 1";
            continue;
        }
        EXPECT_TRUE(bytes == other->second) << path << ": " << firstDifference(bytes, other->second);
    }
}

TEST(Determinism, RadiosityWritesTheSameBytesForOneAndTwoThreads) {
    expectSameFilesForOneAndTwoThreads("oacmpdm5", {"-fast", "-bounce", "2"});
}

// -super, -samples (adaptive), -filter, -deluxe, -dirty (jittered), -floodlight, -bounce with
// -bouncegrid, -approx and -external (images and shader script) in one run, on the Cornell box (area
// light, colour bleeding): small enough for every option at once.
TEST(Determinism, EveryParallelOptionWritesTheSameBytesForOneAndTwoThreads) {
    expectSameFilesForOneAndTwoThreads(
        "cornell_bright", {"-super", "2", "-samples", "2", "-filter", "-deluxe", "-dirty", "-dirtmode", "1",
                           "-floodlight", "-bounce", "2", "-bouncegrid", "-approx", "2", "-external"});
}

} // namespace
