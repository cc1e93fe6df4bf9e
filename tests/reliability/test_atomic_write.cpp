// No lost maps: q3light is killed (SIGKILL) at many points of real compiles — at fractions of the run
// time, the moment its temporary file appears, and (with strace, when installed) exactly at each system
// call of the write: the link of the backup, the fchmod after the data, the fsync, the rename, the fsync of
// the folder. After every kill the BSP under its own name is byte-identical to the original or to the
// complete new one, never partial, and foo.bsp.bak, when present, is the original. A full disk (ulimit -f,
// and a small tmpfs when mounting works) gives a one-line error and leaves the original untouched.
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <sys/mount.h>

#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "reliability/process.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using q3rel::readBytes;

// A map lit in place in its own folder, with the original bytes to compare with.
struct Target {
    fs::path bsp;
    std::vector<std::string> args; // the q3light command line (argv, program first)
    std::vector<uint8_t> original;

    fs::path backup() const { return bsp.string() + ".bak"; }
    std::vector<fs::path> temporaries() const {
        return q3rel::filesStartingWith(bsp.parent_path(), bsp.filename().string() + ".tmp");
    }
    // Puts the original back, with no backup or temporary file beside it.
    void reset() const {
        for (const fs::path& t : temporaries())
            fs::remove(t);
        fs::remove(backup());
        q3rel::writeBytes(bsp, original);
    }
};

Target testMapTarget(const std::string& name, const std::string& extra = "-fast") {
    const fs::path root = q3test::tempDir("atomic_" + name);
    fs::copy(q3test::testMapsBase(), root, fs::copy_options::recursive);
    Target t;
    t.bsp = root / "baseq3" / "maps" / (name + ".bsp");
    t.original = readBytes(t.bsp);
    t.args = {q3test::q3lightBinary(), "-light",      extra,
              "-fs_basepath",          root.string(), (root / "baseq3" / "maps" / (name + ".map")).string()};
    return t;
}

Target openArenaTarget(const std::string& name) {
    const fs::path maps = q3test::tempDir("atomic_oa_" + name) / "baseoa" / "maps";
    Target t;
    t.bsp = maps / (name + ".bsp");
    t.original = q3test::readOpenArena("maps/" + name + ".bsp");
    q3rel::writeBytes(t.bsp, t.original);
    q3rel::writeBytes(maps / (name + ".map"), q3test::readOpenArena("sources/maps/" + name + ".map"));
    t.args = {q3test::q3lightBinary(), "-light",       "-faster", "-fs_basepath",
              q3test::openArenaBase(), "-fs_basegame", "baseoa",  (maps / (name + ".map")).string()};
    return t;
}

// What lies under the target's name after a run that was killed: the original, or the complete new file.
void expectIntact(const Target& t, const std::vector<uint8_t>& complete, const std::string& where) {
    ASSERT_TRUE(fs::exists(t.bsp)) << where << ": the BSP is gone";
    const std::vector<uint8_t> now = readBytes(t.bsp);
    const bool isOriginal = now == t.original, isComplete = now == complete;
    EXPECT_TRUE(isOriginal || isComplete)
        << where << ": " << now.size() << " bytes, neither the original (" << t.original.size()
        << ") nor the new file (" << complete.size() << ")";
    EXPECT_NO_THROW(bsp::parseBsp(now, t.bsp.string())) << where;
    if (fs::exists(t.backup())) {
        EXPECT_TRUE(readBytes(t.backup()) == t.original) << where << ": the backup is not the original";
    }
    // Temporary files may remain after a SIGKILL (nothing can remove them), but only under their own names.
    for (const fs::path& tmp : t.temporaries())
        EXPECT_NE(tmp.filename(), t.bsp.filename()) << where;
}

q3rel::ProcessResult runTarget(const Target& t, const std::function<bool()>& killWhen = {},
                               double killAfter = -1.0, const std::vector<std::string>& prefix = {}) {
    q3rel::ProcessOptions o;
    o.argv = prefix;
    o.argv.insert(o.argv.end(), t.args.begin(), t.args.end());
    o.killWhen = killWhen;
    o.killAfterSeconds = killAfter;
    o.timeoutSeconds = 600;
    return q3rel::runProcess(o);
}

// The complete output of an uninterrupted run, and how long it took.
std::pair<std::vector<uint8_t>, double> completeRun(const Target& t) {
    t.reset();
    const q3rel::ProcessResult r = runTarget(t);
    EXPECT_EQ(r.exitCode, 0) << r.describe() << "\n" << r.output;
    std::vector<uint8_t> complete = readBytes(t.bsp);
    EXPECT_NE(complete, t.original);
    EXPECT_TRUE(readBytes(t.backup()) == t.original) << "the overwritten BSP is not kept as .bak";
    EXPECT_TRUE(t.temporaries().empty());
    return {std::move(complete), r.seconds};
}

std::string strace() {
    for (const char* path : {"/usr/bin/strace", "/bin/strace"})
        if (fs::exists(path)) return path;
    return {};
}

// Kills at each system call of the write sequence (q3light/compile.cpp, bsp::writeFileAtomic):
// unlink(.bak) link(.bak) openat(tmp) write fchmod fsync(tmp) rename fsync(folder).
void killAtEachWriteCall(const Target& t, const std::vector<uint8_t>& complete) {
    const std::string tracer = strace();
    if (tracer.empty()) {
        std::fprintf(stderr,
                     "note: strace is not installed: kills at the write's system calls are not run\n");
        return;
    }
    struct Point {
        const char* inject;
        bool newFileExpected;
    };
    const Point points[] = {{"unlink:when=1", false},
                            {"link:when=1", false},
                            {"fchmod:when=1", false},
                            {"fsync:when=1", false},
                            {"rename,renameat,renameat2:when=1", false},
                            {"fsync:when=2", true}};
    for (const Point& p : points) {
        t.reset();
        const std::string inject = std::string("inject=") + p.inject + ":signal=SIGKILL";
        const q3rel::ProcessResult r =
            runTarget(t, {}, -1.0, {tracer, "-f", "-qq", "-o", "/dev/null", "-e", inject});
        const std::string where = std::string("killed at ") + p.inject + " (" + r.describe() + ")";
        EXPECT_NE(r.exitCode, 0) << where << "\n" << r.output; // it must have been killed
        expectIntact(t, complete, where);
        if (p.newFileExpected) {
            EXPECT_TRUE(readBytes(t.bsp) == complete) << where << ": the rename had happened";
        } else {
            EXPECT_TRUE(readBytes(t.bsp) == t.original) << where;
        }
    }
}

// Kills as soon as the temporary file is seen (polled every ~100 µs: before or while the data goes in).
// The file exists for a millisecond or so; on a loaded machine the poll can miss it, so up to five runs
// are made. Every run, killed or not, must leave the target intact. Missing it every time fails the test
// only without strace, whose kills at the write's system calls cover the same moments exactly.
void killWhenTheTemporaryAppears(const Target& t, const std::vector<uint8_t>& complete) {
    bool killed = false;
    for (int attempt = 0; attempt < 5 && !killed; ++attempt) {
        t.reset();
        const q3rel::ProcessResult r = runTarget(t, [&] { return !t.temporaries().empty(); });
        killed = r.killedByUs;
        expectIntact(t, complete, "killed when the temporary file appeared (" + r.describe() + ")");
    }
    if (!killed && strace().empty())
        ADD_FAILURE() << "the temporary file was never seen: no kill during the write";
    if (!killed) std::fprintf(stderr, "note: the temporary file was never seen in 5 runs\n");
}

TEST(NoLostMaps, KilledAnywhereDuringATestMapCompile) {
    const Target t = testMapTarget("pointlights");
    const auto [complete, seconds] = completeRun(t);
    // Kill points spread over the whole run time.
    constexpr int kPoints = 12;
    for (int k = 1; k <= kPoints; ++k) {
        t.reset();
        const double at = seconds * k / (kPoints + 1);
        const q3rel::ProcessResult r = runTarget(t, {}, at);
        expectIntact(t, complete, "killed at " + std::to_string(at) + " s (" + r.describe() + ")");
    }
    killWhenTheTemporaryAppears(t, complete);
    killAtEachWriteCall(t, complete);
}

TEST(NoLostMaps, KilledDuringAnOpenArenaMapCompile) {
    const Target t = openArenaTarget("oacmpdm8");
    const auto [complete, seconds] = completeRun(t);
    for (double fraction : {0.3, 0.9}) {
        t.reset();
        const q3rel::ProcessResult r = runTarget(t, {}, seconds * fraction);
        expectIntact(t, complete,
                     "killed at " + std::to_string(fraction) + " of the run (" + r.describe() + ")");
    }
    killWhenTheTemporaryAppears(t, complete);
}

TEST(NoLostMaps, NoBackupOptionKeepsNoBak) {
    Target t = testMapTarget("furnace");
    t.args.insert(t.args.begin() + 2, "--no-backup");
    t.reset();
    const q3rel::ProcessResult r = runTarget(t);
    EXPECT_EQ(r.exitCode, 0) << r.describe() << "\n" << r.output;
    EXPECT_FALSE(fs::exists(t.backup()));
    EXPECT_NE(readBytes(t.bsp), t.original);
    EXPECT_TRUE(t.temporaries().empty());
}

void expectFullDiskFailure(const Target& t, const q3rel::ProcessResult& r, const std::string& reason) {
    EXPECT_EQ(r.signal, 0) << r.describe() << "\n" << r.output;
    EXPECT_EQ(r.exitCode, 2) << r.describe() << "\n" << r.output;
    // One line naming the file and the reason, as the last line of the output.
    std::string last = r.output;
    while (!last.empty() && last.back() == '\n')
        last.pop_back();
    last = last.substr(last.rfind('\n') == std::string::npos ? 0 : last.rfind('\n') + 1);
    EXPECT_NE(last.find(t.bsp.filename().string() + ": write failed: " + reason), std::string::npos)
        << "last line: " << last;
    EXPECT_TRUE(readBytes(t.bsp) == t.original) << "the original changed";
    EXPECT_TRUE(t.temporaries().empty()) << "a partial temporary file is left";
}

TEST(NoLostMaps, FileSizeLimitGivesAClearErrorAndKeepsTheOriginal) {
    const Target t = testMapTarget("pointlights");
    t.reset();
    // The lit file is several times the unlit one: a limit of twice the original stops the write.
    const size_t limitKiB = t.original.size() * 2 / 1024;
    std::string command = "ulimit -f " + std::to_string(limitKiB) + "; exec";
    for (const std::string& a : t.args)
        command += " '" + a + "'";
    q3rel::ProcessOptions o;
    o.argv = {"/bin/bash", "-c", command};
    o.timeoutSeconds = 120;
    const q3rel::ProcessResult r = q3rel::runProcess(o);
    expectFullDiskFailure(t, r, "File too large");
}

// A tmpfs just big enough for the inputs: the lit BSP does not fit. Needs mount(2) (root in a container
// that allows it); where it cannot mount, the ulimit test above covers the failure path.
TEST(NoLostMaps, FullFileSystemGivesAClearErrorAndKeepsTheOriginal) {
    const fs::path mountPoint = q3test::tempDir("tmpfs");
    if (::mount("tmpfs", mountPoint.c_str(), "tmpfs", 0, "size=1m") != 0)
        GTEST_SKIP() << "cannot mount a tmpfs here (" << std::strerror(errno)
                     << "); the ulimit -f test covers this";
    struct Unmount {
        fs::path path;
        ~Unmount() { ::umount2(path.c_str(), MNT_DETACH); }
    } unmount{mountPoint};
    fs::copy(q3test::testMapsBase(), mountPoint, fs::copy_options::recursive);
    Target t;
    t.bsp = mountPoint / "baseq3" / "maps" / "pointlights.bsp";
    t.original = readBytes(t.bsp);
    t.args = {q3test::q3lightBinary(),
              "-light",
              "-fast",
              "-fs_basepath",
              mountPoint.string(),
              (mountPoint / "baseq3" / "maps" / "pointlights.map").string()};
    // Fill the file system but for a little more than the original's size.
    const fs::space_info space = fs::space(mountPoint);
    const size_t fill =
        space.available > t.original.size() + 8192 ? space.available - t.original.size() - 8192 : 0;
    q3rel::writeBytes(mountPoint / "filler", std::vector<uint8_t>(fill, 0));
    const q3rel::ProcessResult r = runTarget(t);
    expectFullDiskFailure(t, r, "No space left on device");
}

} // namespace
