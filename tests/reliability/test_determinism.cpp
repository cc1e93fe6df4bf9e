// Deterministic output: a real map (an OACMP map relit from its shipped BSP and .map, with the OpenArena
// data) gives byte-identical BSPs for -threads 1, 2 and 8 and across repeated runs; direct light with
// -fast, and radiosity with -fast -bounce 2.
//
// The worldspawn key _q3light_cmdline records the command line, which names the thread count: it is
// blanked before the thread counts are compared (every other byte must match). Repeated runs with the same
// command line are compared whole.
#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "bsp/entities.h"
#include "reliability/process.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

constexpr const char* kMap = "oacmpdm8"; // the smallest OACMP BSP (1.5 MB)

struct Run {
    std::vector<uint8_t> bytes; // the lit BSP; empty when q3light failed
    int exitCode = -1;
    std::string output;
};

// Lights the map in a fresh folder, always by the same relative path, so that command lines are equal
// for equal options.
Run light(const std::string& tag, const std::vector<std::string>& options) {
    const fs::path root = q3test::tempDir("determinism_" + tag);
    q3rel::writeBytes(root / "baseoa" / "maps" / (std::string(kMap) + ".bsp"),
                      q3test::readOpenArena(std::string("maps/") + kMap + ".bsp"));
    q3rel::writeBytes(root / "baseoa" / "maps" / (std::string(kMap) + ".map"),
                      q3test::readOpenArena(std::string("sources/maps/") + kMap + ".map"));
    q3rel::ProcessOptions o;
    o.argv = {q3test::q3lightBinary(), "-light"};
    o.argv.insert(o.argv.end(), options.begin(), options.end());
    for (const char* a : {"-fs_basepath", Q3LIGHT_OPENARENA_BASE, "-fs_basegame", "baseoa", "--no-backup"})
        o.argv.push_back(a);
    o.argv.push_back(std::string("baseoa/maps/") + kMap + ".map");
    o.cwd = root;
    o.timeoutSeconds = 600;
    const q3rel::ProcessResult r = q3rel::runProcess(o);
    Run run{{}, r.exitCode, r.output};
    if (auto report = q3rel::sanitizerReport(r.output)) ADD_FAILURE() << tag << ": sanitizer: " << *report;
    if (r.exitCode == 0)
        run.bytes = q3rel::readBytes(root / "baseoa" / "maps" / (std::string(kMap) + ".bsp"));
    return run;
}

// The file with worldspawn's _q3light_cmdline blanked, re-serialized.
std::vector<uint8_t> withoutCommandLine(const std::vector<uint8_t>& bytes) {
    bsp::Bsp b = bsp::parseBsp(bytes, "lit");
    std::vector<bsp::Entity> entities = bsp::parseEntities(b.entities, "lit");
    for (bsp::Entity& e : entities)
        if (e.classname() == "worldspawn") e.set("_q3light_cmdline", "");
    b.entities = bsp::serializeEntities(entities) + '\0';
    return bsp::serializeBsp(b);
}

// Where two BSPs first differ, for the failure message.
std::string firstDifference(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
    if (a.size() != b.size()) return "sizes " + std::to_string(a.size()) + " and " + std::to_string(b.size());
    for (size_t i = 0; i < a.size(); ++i)
        if (a[i] != b[i]) return "first difference at byte " + std::to_string(i);
    return "identical";
}

// -threads 8 first: when `skipIfUnavailable` and q3light refuses the options as "not available", the
// test is skipped (radiosity while it is not built in).
void expectDeterministic(const std::vector<std::string>& options, bool repeat, bool skipIfUnavailable) {
    std::vector<uint8_t> reference, eight;
    for (int threads : {8, 1, 2}) {
        std::vector<std::string> withThreads = options;
        withThreads.insert(withThreads.end(), {"-threads", std::to_string(threads)});
        const Run run = light("t" + std::to_string(threads), withThreads);
        if (skipIfUnavailable && run.exitCode != 0 && run.output.find("not available") != std::string::npos)
            GTEST_SKIP() << "refused as not available in this build: " << run.output.substr(0, 300);
        ASSERT_EQ(run.exitCode, 0) << "-threads " << threads << "\n" << run.output;
        const std::vector<uint8_t> normalized = withoutCommandLine(run.bytes);
        if (threads == 8) {
            reference = normalized;
            eight = run.bytes;
            if (repeat) {
                const Run again = light("t8_again", withThreads);
                ASSERT_EQ(again.exitCode, 0) << again.output;
                EXPECT_TRUE(again.bytes == eight)
                    << "a second run with -threads 8 differs: " << firstDifference(again.bytes, eight);
            }
            continue;
        }
        EXPECT_TRUE(normalized == reference)
            << "-threads " << threads
            << " differs from -threads 8: " << firstDifference(normalized, reference);
    }
}

TEST(Determinism, DirectLightIsByteIdenticalForAnyThreadCount) {
    expectDeterministic({"-fast"}, true, false);
}

TEST(Determinism, RadiosityIsByteIdenticalForAnyThreadCount) {
    expectDeterministic({"-fast", "-bounce", "2"}, false, true);
}

} // namespace
