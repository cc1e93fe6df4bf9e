// The live preview: file watching and the light compiler's command line, then q3view itself driven headless
// (its --screenshot rewritten after each reload): --relight on a test map whose light is moved in the .map,
// and --watch on a BSP replaced on disk.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "bsp/bsp.h"
#include "command_line.h"
#include "headless.h"
#include "live_preview.h"
#include "tests/support/test_support.h"

namespace {

using namespace q3view;
using namespace std::chrono_literals;

constexpr int kWidth = 160;
constexpr int kHeight = 120;

std::string readText(const std::filesystem::path& path) {
    std::ifstream file(path);
    std::stringstream text;
    text << file.rdbuf();
    return text.str();
}

void writeText(const std::filesystem::path& path, const std::string& text) {
    std::ofstream(path) << text;
}

// Mean luminance of the (2r+1)² pixels around (x, y).
float luminanceAround(const RgbaImage& image, glm::vec3 at, int r = 3) {
    double sum = 0.0;
    int count = 0;
    for (int y = int(at.y) - r; y <= int(at.y) + r; ++y)
        for (int x = int(at.x) - r; x <= int(at.x) + r; ++x) {
            if (x < 0 || y < 0 || x >= image.width || y >= image.height) continue;
            const uint8_t* p = image.at(x, y);
            sum += 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
            ++count;
        }
    return count > 0 ? float(sum / count) : 0.0f;
}

float meanLuminance(const RgbaImage& image) {
    return luminanceAround(image, {image.width / 2.0f, image.height / 2.0f, 0.0f}, image.width);
}

// Polls until `done` or the timeout; false on timeout.
template <typename Done>
bool waitFor(Done done, std::chrono::seconds timeout, ChildProcess* process = nullptr) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
        if (process != nullptr) process->poll();
        if (done()) return true;
        std::this_thread::sleep_for(50ms);
    }
    return false;
}

// A copy of the test maps with pointlights.bsp lit by q3light.
std::filesystem::path litTestMaps(const std::string& tag) {
    const std::filesystem::path dir = q3test::tempDir(tag);
    std::filesystem::copy(q3test::testMapsBase(), dir, std::filesystem::copy_options::recursive);
    const std::filesystem::path map = dir / "baseq3" / "maps" / "pointlights.map";
    EXPECT_EQ(q3test::run(q3test::q3lightBinary() + " -light -fast " + map.string()), 0);
    return dir / "baseq3" / "maps";
}

const Camera kCamera = gameCamera(0, -450, 300, 90, 30); // looking down at the floor of pointlights
const std::vector<std::string> kViewArguments = {"--camera", "0",  "-450",   "300",
                                                 "90",       "30", "--size", "160x120"};

TEST(LivePreview, FileWatcherReportsASettledChangeOnce) {
    const std::filesystem::path file = q3test::tempDir("watch") / "a.txt";
    writeText(file, "one");
    FileWatcher watcher(file.string(), 100ms);
    const auto start = Clock::now();
    EXPECT_FALSE(watcher.changed(start));
    writeText(file, "longer text");
    EXPECT_FALSE(watcher.changed(start + 10ms));  // just seen: not settled
    EXPECT_FALSE(watcher.changed(start + 50ms));  // still settling
    EXPECT_TRUE(watcher.changed(start + 200ms));  // unchanged for 100 ms
    EXPECT_FALSE(watcher.changed(start + 400ms)); // reported once
    std::filesystem::remove(file);
    EXPECT_FALSE(watcher.changed(start + 600ms)); // a vanished file is not a new version
}

TEST(LivePreview, RelightCommandIsQ3lightLightWithTheOptionsAndTheMap) {
    EXPECT_EQ(relightCommand("q3light", " -fast  -samples 2 ", "maps/x.map"),
              (std::vector<std::string>{"q3light", "-light", "-fast", "-samples", "2", "maps/x.map"}));
    EXPECT_EQ(relightCommand("/bin/q3light", "-light -fast", "x.map"),
              (std::vector<std::string>{"/bin/q3light", "-light", "-fast", "x.map"}));
    EXPECT_EQ(findQ3light("/given", "/any/q3view"), "/given");
    EXPECT_EQ(findQ3light("", Q3VIEW_EXECUTABLE), q3test::q3lightBinary()); // the build tree's q3light
}

TEST(LivePreview, ChildProcessReportsItsLastLineAndExitCode) {
    ChildProcess process({"/bin/sh", "-c", "echo first; echo second; exit 3"});
    ASSERT_TRUE(waitFor([&] { return process.poll(); }, 10s));
    EXPECT_EQ(process.exitCode(), 3);
    EXPECT_EQ(process.lastLine(), "second");
}

TEST(LivePreview, RelightShowsTheLightWhereTheMapMovedIt) {
    const std::filesystem::path maps = litTestMaps("relight");
    const std::filesystem::path map = maps / "pointlights.map";
    const std::filesystem::path shot = maps / "shot.png";
    std::vector<std::string> command = {
        Q3VIEW_EXECUTABLE,       map.string(),   "--relight",   "-fast",     "--q3light",
        q3test::q3lightBinary(), "--screenshot", shot.string(), "--reloads", "1"};
    command.insert(command.end(), kViewArguments.begin(), kViewArguments.end());
    ChildProcess viewer(command);
    ASSERT_TRUE(waitFor([&] { return std::filesystem::exists(shot); }, 60s, &viewer)) << viewer.lastLine();
    const RgbaImage before = readRgbaImage(shot.string());

    // Move the white light at (−256 −256 256) down to (−256 256 64), as a designer would in the editor.
    const std::string text = readText(map);
    const std::string from = "\"origin\" \"-256 -256 256\"";
    ASSERT_NE(text.find(from), std::string::npos);
    std::string moved = text;
    moved.replace(moved.find(from), from.size(), "\"origin\" \"-256 256 64\"");
    writeText(map, moved);
    ASSERT_TRUE(waitFor([&] { return viewer.poll(); }, 120s, &viewer)) << viewer.lastLine();
    EXPECT_EQ(viewer.exitCode(), 0) << viewer.lastLine();
    const RgbaImage after = readRgbaImage(shot.string());

    // The floor under the light's old place darkens, under its new place it brightens.
    const glm::vec3 oldSpot = kCamera.project({-256.0f, -256.0f, 0.0f}, kWidth, kHeight);
    const glm::vec3 newSpot = kCamera.project({-256.0f, 256.0f, 0.0f}, kWidth, kHeight);
    ASSERT_GT(oldSpot.z, 0.0f);
    ASSERT_GT(newSpot.z, 0.0f);
    EXPECT_LT(luminanceAround(after, oldSpot), luminanceAround(before, oldSpot) - 10.0f);
    EXPECT_GT(luminanceAround(after, newSpot), luminanceAround(before, newSpot) + 10.0f);
}

TEST(LivePreview, WatchReloadsABspReplacedOnDisk) {
    const std::filesystem::path maps = litTestMaps("watch");
    const std::filesystem::path bspPath = maps / "pointlights.bsp";
    const std::filesystem::path shot = maps / "watched.png";
    std::vector<std::string> command = {Q3VIEW_EXECUTABLE, bspPath.string(), "--watch", "--screenshot",
                                        shot.string(),     "--reloads",      "1"};
    command.insert(command.end(), kViewArguments.begin(), kViewArguments.end());
    ChildProcess viewer(command);
    ASSERT_TRUE(waitFor([&] { return std::filesystem::exists(shot); }, 60s, &viewer)) << viewer.lastLine();
    const RgbaImage before = readRgbaImage(shot.string());

    // The same map with every luxel halved, written over it (as a compiler finishing would).
    bsp::Bsp dimmer = bsp::readBsp(bspPath.string());
    for (uint8_t& luxel : dimmer.lightmaps)
        luxel = uint8_t(luxel / 2);
    bsp::writeBspAtomic(dimmer, bspPath.string());
    ASSERT_TRUE(waitFor([&] { return viewer.poll(); }, 60s, &viewer)) << viewer.lastLine();
    EXPECT_EQ(viewer.exitCode(), 0) << viewer.lastLine();
    EXPECT_LT(meanLuminance(readRgbaImage(shot.string())), meanLuminance(before) * 0.8f);
}

} // namespace
