// Runs the q3light binary as a child process with resource limits, a time limit, output capture and
// kill points; and the small file helpers the reliability tests share.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace q3rel {

struct ProcessOptions {
    std::vector<std::string> argv;  // argv[0] is the program path
    std::filesystem::path cwd;      // empty: the test's
    double timeoutSeconds = 120.0;  // then SIGKILL, and `timedOut`
    uint64_t addressSpaceBytes = 0; // RLIMIT_AS (0: unlimited; ignored in sanitizer builds)
    uint64_t fileSizeBytes = 0;     // RLIMIT_FSIZE (0: unlimited); SIGXFSZ keeps its default action
    // Polled about every 100 µs while the child runs; returning true kills it with SIGKILL.
    std::function<bool()> killWhen;
    double killAfterSeconds = -1.0; // ≥ 0: SIGKILL this long after the start
};

struct ProcessResult {
    int exitCode = -1; // when it exited
    int signal = 0;    // when a signal ended it
    bool timedOut = false;
    bool killedByUs = false; // killWhen / killAfterSeconds fired
    std::string output;      // stdout and stderr, interleaved
    double seconds = 0.0;
    long maxRssKiB = 0;           // peak resident memory of the child
    std::string describe() const; // "exit 2 after 0.12 s, 14 MiB" etc.
};

ProcessResult runProcess(const ProcessOptions& options);

// True in a build with -DQ3LIGHT_SANITIZE=ON (address-space limits do not work under ASan, and sanitizer
// reports are looked for in the output).
bool sanitizedBuild();
// The sanitizer report in the output, if any ("ERROR: AddressSanitizer", "runtime error:", …).
std::optional<std::string> sanitizerReport(const std::string& output);

std::vector<uint8_t> readBytes(const std::filesystem::path& path);
void writeBytes(const std::filesystem::path& path, const std::vector<uint8_t>& bytes);
void writeText(const std::filesystem::path& path, const std::string& text);

// Files in `folder` whose name starts with `prefix`.
std::vector<std::filesystem::path> filesStartingWith(const std::filesystem::path& folder,
                                                     const std::string& prefix);

} // namespace q3rel
