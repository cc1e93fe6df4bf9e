#include "live_preview.h"

#include <csignal>
#include <cstdio>
#include <fcntl.h>
#include <spawn.h>
#include <sstream>
#include <stdexcept>
#include <sys/wait.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

extern char** environ;

namespace q3view {

FileStamp stampOf(const std::string& path) {
    std::error_code error;
    FileStamp stamp;
    stamp.time = std::filesystem::last_write_time(path, error);
    if (error) return {};
    stamp.size = std::filesystem::file_size(path, error);
    if (error) return {};
    stamp.exists = true;
    return stamp;
}

FileWatcher::FileWatcher(std::string path, std::chrono::milliseconds settle)
    : path_(std::move(path)), settle_(settle), reported_(stampOf(path_)), seen_(reported_) {}

bool FileWatcher::changed(Clock::time_point now) {
    const FileStamp current = stampOf(path_);
    if (!(current == seen_)) {
        seen_ = current;
        seenAt_ = now;
        return false;
    }
    if (current == reported_ || !current.exists || now - seenAt_ < settle_) return false;
    reported_ = current;
    return true;
}

void FileWatcher::acknowledge() {
    reported_ = seen_ = stampOf(path_);
}

ChildProcess::ChildProcess(const std::vector<std::string>& argv) {
    if (argv.empty()) throw std::runtime_error("no command to run");
    int pipeEnds[2];
    if (pipe(pipeEnds) != 0) throw std::runtime_error("cannot create a pipe for " + argv[0]);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, pipeEnds[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, pipeEnds[1], STDERR_FILENO);
    posix_spawn_file_actions_addclose(&actions, pipeEnds[0]);
    posix_spawn_file_actions_addclose(&actions, pipeEnds[1]);
    std::vector<char*> arguments;
    for (const std::string& argument : argv)
        arguments.push_back(const_cast<char*>(argument.c_str()));
    arguments.push_back(nullptr);
    const int result = posix_spawnp(&pid_, argv[0].c_str(), &actions, nullptr, arguments.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(pipeEnds[1]);
    if (result != 0) {
        close(pipeEnds[0]);
        throw std::runtime_error("cannot start " + argv[0]);
    }
    output_ = pipeEnds[0];
    fcntl(output_, F_SETFL, fcntl(output_, F_GETFL) | O_NONBLOCK);
}

ChildProcess::~ChildProcess() {
    if (pid_ > 0 && exitCode_ < 0) {
        kill(pid_, SIGTERM);
        int status = 0;
        waitpid(pid_, &status, 0);
    }
    if (output_ >= 0) close(output_);
}

bool ChildProcess::poll() {
    char buffer[4096];
    ssize_t count = 0;
    while (output_ >= 0 && (count = read(output_, buffer, sizeof buffer)) > 0) {
        partial_.append(buffer, size_t(count));
        size_t end = 0;
        while ((end = partial_.find_first_of("\r\n")) != std::string::npos) {
            if (end > 0) lastLine_ = partial_.substr(0, end);
            partial_.erase(0, end + 1);
        }
    }
    if (exitCode_ >= 0) return true;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) != pid_) return false;
    exitCode_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    return true;
}

std::vector<std::string> relightCommand(const std::string& q3light, const std::string& options,
                                        const std::string& mapPath) {
    std::vector<std::string> command{q3light, "-light"};
    std::istringstream words(options);
    for (std::string word; words >> word;)
        if (word != "-light") command.push_back(word);
    command.push_back(mapPath);
    return command;
}

std::string findQ3light(const std::string& given, const std::string& q3viewPath) {
    if (!given.empty()) return given;
    const std::filesystem::path folder = std::filesystem::absolute(q3viewPath).parent_path();
    for (const std::filesystem::path& candidate :
         {folder / "q3light", folder.parent_path() / "q3light" / "q3light"})
        if (std::filesystem::is_regular_file(candidate) && access(candidate.c_str(), X_OK) == 0)
            return candidate.string();
    return "q3light";
}

LivePreview::LivePreview(Options options, SceneLoader load)
    : options_(std::move(options)), load_(std::move(load)), bspWatcher_(options_.bspPath) {
    if (options_.relightOptions) mapWatcher_.emplace(options_.mapPath);
    status_ = options_.relightOptions ? "watching " + options_.mapPath : "watching " + options_.bspPath;
}

void LivePreview::startRelight(Clock::time_point now) {
    const std::vector<std::string> command =
        relightCommand(options_.q3light, *options_.relightOptions, options_.mapPath);
    try {
        compiler_ = std::make_unique<ChildProcess>(command);
        relightStart_ = now;
        status_ = "relighting";
        spdlog::info("{} changed: running {} -light {} {}", options_.mapPath, options_.q3light,
                     *options_.relightOptions, options_.mapPath);
    } catch (const std::exception& error) {
        status_ = error.what();
        spdlog::error("{}", error.what());
    }
}

std::optional<Scene> LivePreview::reload() {
    try {
        Scene scene = load_(options_.bspPath);
        spdlog::info("reloaded {}", options_.bspPath);
        return scene;
    } catch (const std::exception& error) {
        status_ = std::string("reload failed: ") + error.what();
        spdlog::error("{}", status_);
        return std::nullopt;
    }
}

std::optional<Scene> LivePreview::poll(Clock::time_point now) {
    if (mapWatcher_ && mapWatcher_->changed(now)) {
        if (compiler_)
            relightAgain_ = true; // relight once more when this run ends
        else
            startRelight(now);
    }
    if (compiler_) {
        if (!compiler_->poll()) {
            if (!compiler_->lastLine().empty()) status_ = "relighting: " + compiler_->lastLine();
            return std::nullopt;
        }
        const int code = compiler_->exitCode();
        const std::string lastLine = compiler_->lastLine();
        compiler_.reset();
        const double seconds = std::chrono::duration<double>(now - relightStart_).count();
        if (relightAgain_) {
            relightAgain_ = false;
            startRelight(now);
            return std::nullopt;
        }
        if (code != 0) {
            status_ = "q3light failed (exit " + std::to_string(code) + "): " + lastLine;
            spdlog::error("{}", status_);
            return std::nullopt;
        }
        bspWatcher_.acknowledge();
        char text[64];
        std::snprintf(text, sizeof text, "relit in %.1f s", seconds);
        status_ = text;
        return reload();
    }
    if (bspWatcher_.changed(now)) {
        status_ = "reloaded " + options_.bspPath;
        return reload();
    }
    return std::nullopt;
}

} // namespace q3view
