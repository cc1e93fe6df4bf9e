// Every input the fuzzers found (tests/reliability/fuzz_regressions/<target>/) and the hand-made seeds
// (fuzz/seeds/<target>/), replayed through the harness the fuzz targets run (fuzz/harness.cpp): each must
// be accepted or rejected with bsp::FormatError, with the harness's invariants holding, in bounded time.
// Built with -DQ3LIGHT_SANITIZE=ON (scripts/sanitize.sh) this also replays them under ASan and UBSan.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "fuzz/harness.h"
#include "reliability/process.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

std::vector<fs::path> inputsOf(const fs::path& folder) {
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(folder, ec))
        if (entry.is_regular_file()) files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    return files;
}

class FuzzRegressions : public testing::TestWithParam<q3fuzz::Target> {};

} // namespace

namespace q3fuzz {
// ctest names the case by this (GoogleTest would print the object's bytes, a function pointer included).
void PrintTo(const Target& target, std::ostream* os) {
    *os << target.name;
}
} // namespace q3fuzz

namespace {

TEST_P(FuzzRegressions, FoundInputsAndSeedsAreHandled) {
    const q3fuzz::Target& target = GetParam();
    const fs::path scratch = q3test::tempDir(std::string("fuzz_") + target.name);
    std::vector<fs::path> files =
        inputsOf(q3test::sourceDir() / "tests" / "reliability" / "fuzz_regressions" / target.name);
    const std::vector<fs::path> seeds = inputsOf(q3test::sourceDir() / "fuzz" / "seeds" / target.name);
    files.insert(files.end(), seeds.begin(), seeds.end());
    for (const fs::path& file : files) {
        SCOPED_TRACE(file.string());
        // Named before it runs: if the harness aborts, the log says which input did it.
        std::fprintf(stderr, "replaying %s\n", file.c_str());
        const std::vector<uint8_t> bytes = q3rel::readBytes(file);
        const auto start = std::chrono::steady_clock::now();
        target.run(bytes, scratch);
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        // A hostile input must not stall the parser: generous, since sanitizer builds are slow.
        EXPECT_LT(seconds, 10.0);
    }
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzRegressions, testing::ValuesIn(q3fuzz::targets()),
                         [](const testing::TestParamInfo<q3fuzz::Target>& info) {
                             return std::string(info.param.name);
                         });

// The regression folder of every target exists and the ones the fuzzers filled are not empty: a crash
// input that was fixed stays here for good.
TEST(FuzzRegressions, EveryTargetHasARegressionFolder) {
    for (const q3fuzz::Target& t : q3fuzz::targets())
        EXPECT_TRUE(
            fs::is_directory(q3test::sourceDir() / "tests" / "reliability" / "fuzz_regressions" / t.name))
            << t.name;
}

} // namespace
