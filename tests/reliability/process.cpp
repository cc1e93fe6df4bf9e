#include "reliability/process.h"

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

namespace q3rel {

namespace fs = std::filesystem;

bool sanitizedBuild() {
#ifdef Q3LIGHT_SANITIZED
    return true;
#else
    return false;
#endif
}

std::optional<std::string> sanitizerReport(const std::string& output) {
    for (const char* marker : {"ERROR: AddressSanitizer", "ERROR: LeakSanitizer",
                               "runtime error:", "UndefinedBehaviorSanitizer", "AddressSanitizer:"}) {
        const size_t at = output.find(marker);
        if (at == std::string::npos) continue;
        const size_t begin = output.rfind('\n', at);
        const size_t from = begin == std::string::npos ? 0 : begin + 1;
        return output.substr(from, 400);
    }
    return std::nullopt;
}

std::string ProcessResult::describe() const {
    char text[160];
    if (timedOut)
        std::snprintf(text, sizeof text, "timed out after %.2f s", seconds);
    else if (signal)
        std::snprintf(text, sizeof text, "killed by signal %d (%s) after %.2f s", signal, strsignal(signal),
                      seconds);
    else
        std::snprintf(text, sizeof text, "exit %d after %.2f s", exitCode, seconds);
    return std::string(text) + ", peak " + std::to_string(maxRssKiB / 1024) + " MiB";
}

ProcessResult runProcess(const ProcessOptions& options) {
    using Clock = std::chrono::steady_clock;
    ProcessResult result;
    int pipeFds[2];
    if (::pipe2(pipeFds, O_CLOEXEC) != 0) {
        result.output = std::string("pipe failed: ") + std::strerror(errno);
        return result;
    }
    std::vector<std::string> args = options.argv;
    std::vector<char*> argv;
    for (std::string& a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string cwd = options.cwd.string();
    const bool limitAddressSpace = options.addressSpaceBytes > 0 && !sanitizedBuild();

    const auto start = Clock::now();
    const pid_t pid = ::fork();
    if (pid < 0) {
        result.output = std::string("fork failed: ") + std::strerror(errno);
        ::close(pipeFds[0]);
        ::close(pipeFds[1]);
        return result;
    }
    if (pid == 0) {
        // Child: only async-signal-safe calls from here to exec.
        ::dup2(pipeFds[1], 1);
        ::dup2(pipeFds[1], 2);
        const int devNull = ::open("/dev/null", O_RDONLY);
        if (devNull >= 0) ::dup2(devNull, 0);
        if (!cwd.empty() && ::chdir(cwd.c_str()) != 0) ::_exit(126);
        if (limitAddressSpace) {
            const rlimit limit{options.addressSpaceBytes, options.addressSpaceBytes};
            ::setrlimit(RLIMIT_AS, &limit);
        }
        if (options.fileSizeBytes > 0) {
            const rlimit limit{options.fileSizeBytes, options.fileSizeBytes};
            ::setrlimit(RLIMIT_FSIZE, &limit);
        }
        ::signal(SIGXFSZ, SIG_DFL);
        ::execv(argv[0], argv.data());
        ::_exit(127);
    }
    ::close(pipeFds[1]);
    const int readFd = pipeFds[0];
    ::fcntl(readFd, F_SETFL, O_NONBLOCK);

    auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
    bool open = true;
    bool exited = false;
    int status = 0;
    rusage usage{};
    char buffer[65536];
    for (;;) {
        if (open) {
            pollfd p{readFd, POLLIN, 0};
            const int timeoutMs = options.killWhen ? 0 : 5;
            if (::poll(&p, 1, timeoutMs) > 0) {
                const ssize_t n = ::read(readFd, buffer, sizeof buffer);
                if (n > 0) result.output.append(buffer, size_t(n)); // then the checks below, always
                if (n == 0) open = false;
            }
        }
        if (!exited) {
            const pid_t done = ::wait4(pid, &status, WNOHANG, &usage);
            if (done == pid) exited = true;
        }
        if (exited && !open) break;
        if (exited) {
            // Drain what is left; a grandchild could hold the pipe open, so do not wait for EOF forever.
            pollfd p{readFd, POLLIN, 0};
            if (::poll(&p, 1, 50) <= 0) break;
            continue;
        }
        bool kill = false;
        if (options.killWhen && options.killWhen()) kill = true;
        if (options.killAfterSeconds >= 0.0 && elapsed() >= options.killAfterSeconds) kill = true;
        if (kill) {
            ::kill(pid, SIGKILL);
            result.killedByUs = true;
            ::wait4(pid, &status, 0, &usage);
            exited = true;
            continue;
        }
        if (elapsed() > options.timeoutSeconds) {
            ::kill(pid, SIGKILL);
            result.timedOut = true;
            ::wait4(pid, &status, 0, &usage);
            exited = true;
            continue;
        }
        if (options.killWhen) {
            const timespec pause{0, 100 * 1000};
            ::nanosleep(&pause, nullptr);
        }
    }
    ::close(readFd);
    result.seconds = elapsed();
    result.maxRssKiB = usage.ru_maxrss;
    if (WIFEXITED(status)) result.exitCode = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
    return result;
}

std::vector<uint8_t> readBytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void writeBytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
    if (path.has_parent_path()) fs::create_directories(path.parent_path());
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

void writeText(const fs::path& path, const std::string& text) {
    writeBytes(path, std::vector<uint8_t>(text.begin(), text.end()));
}

std::vector<fs::path> filesStartingWith(const fs::path& folder, const std::string& prefix) {
    std::vector<fs::path> found;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(folder, ec))
        if (entry.path().filename().string().rfind(prefix, 0) == 0) found.push_back(entry.path());
    return found;
}

} // namespace q3rel
