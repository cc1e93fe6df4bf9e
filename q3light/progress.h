// A progress bar for one phase, drawn on stderr when it is a terminal (a build log gets the plain
// per-phase lines of the summary instead). Safe to advance from any thread.
#pragma once

#include <atomic>
#include <cstddef>
#include <string>

namespace q3l {

class ProgressBar {
  public:
    ProgressBar(std::string phase, size_t total);
    ~ProgressBar(); // completes the bar and ends its line
    ProgressBar(const ProgressBar&) = delete;
    ProgressBar& operator=(const ProgressBar&) = delete;

    void advance(size_t steps = 1);

  private:
    void draw(int percent) const;
    std::string phase_;
    size_t total_;
    bool enabled_;
    std::atomic<size_t> done_{0};
    std::atomic<int> shown_{-1};
};

} // namespace q3l
