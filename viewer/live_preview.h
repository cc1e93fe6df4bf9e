// The designer's live preview: --watch reloads a BSP when it changes on disk; --relight runs the light
// compiler whenever the .map is saved and reloads the BSP it writes. Polled once a frame by the window (or
// by the headless loop); nothing here blocks.
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <sys/types.h>
#include <vector>

#include "mesh.h"

namespace q3view {

using Clock = std::chrono::steady_clock;

// A file's modification time and size; `exists` false when it cannot be stat'ed.
struct FileStamp {
    std::filesystem::file_time_type time{};
    uintmax_t size = 0;
    bool exists = false;
    bool operator==(const FileStamp&) const = default;
};
FileStamp stampOf(const std::string& path);

// Reports a change of one file once it has stopped changing for `settle` (an editor or compiler may write it
// in several steps).
class FileWatcher {
  public:
    explicit FileWatcher(std::string path, std::chrono::milliseconds settle = std::chrono::milliseconds(250));
    bool changed(Clock::time_point now); // true once per settled change
    void acknowledge();                  // the file as it is now counts as seen (no change to report)
    const std::string& path() const { return path_; }

  private:
    std::string path_;
    std::chrono::milliseconds settle_;
    FileStamp reported_, seen_;
    Clock::time_point seenAt_{};
};

// A child process whose standard output and error are read without blocking.
class ChildProcess {
  public:
    // Starts argv[0] (looked up on PATH when it has no '/'); throws std::runtime_error when it cannot.
    explicit ChildProcess(const std::vector<std::string>& argv);
    ~ChildProcess(); // a process still running is terminated and reaped
    ChildProcess(const ChildProcess&) = delete;
    ChildProcess& operator=(const ChildProcess&) = delete;

    // Reads what output there is; true once the process has exited (then exitCode() is valid).
    bool poll();
    int exitCode() const { return exitCode_; }
    const std::string& lastLine() const { return lastLine_; } // the latest complete, non-empty output line

  private:
    pid_t pid_ = -1;
    int output_ = -1;
    int exitCode_ = -1;
    std::string partial_, lastLine_;
};

// The light compiler's command line for --relight: q3light -light OPTIONS... MAP (OPTIONS split on spaces).
std::vector<std::string> relightCommand(const std::string& q3light, const std::string& options,
                                        const std::string& mapPath);
// The q3light to run: `given` if not empty, else one beside q3view or in the build tree's q3light/ folder,
// else "q3light" (found on PATH).
std::string findQ3light(const std::string& given, const std::string& q3viewPath);

class LivePreview {
  public:
    struct Options {
        std::string bspPath;                       // reloaded when it changes
        std::optional<std::string> relightOptions; // set: watch mapPath and relight
        std::string mapPath;
        std::string q3light;
    };
    using SceneLoader = std::function<Scene(const std::string& bspPath)>;

    LivePreview(Options options, SceneLoader load);
    // A new scene once one is ready (the BSP reloaded), else nullopt. Load errors are reported in status().
    std::optional<Scene> poll(Clock::time_point now = Clock::now());
    // For the window title: what the preview is doing ("relighting: <q3light's last line>", "relit in 1.2
    // s").
    const std::string& status() const { return status_; }

  private:
    void startRelight(Clock::time_point now);
    std::optional<Scene> reload();

    Options options_;
    SceneLoader load_;
    FileWatcher bspWatcher_;
    std::optional<FileWatcher> mapWatcher_;
    std::unique_ptr<ChildProcess> compiler_;
    bool relightAgain_ = false; // the .map changed again while q3light ran
    Clock::time_point relightStart_{};
    std::string status_;
};

} // namespace q3view
