#include "q3light/progress.h"

#include <cstdio>
#include <unistd.h>

namespace q3l {

ProgressBar::ProgressBar(std::string phase, size_t total)
    : phase_(std::move(phase)), total_(total), enabled_(isatty(fileno(stderr)) != 0 && total > 0) {
    if (enabled_) draw(0);
}

ProgressBar::~ProgressBar() {
    if (!enabled_) return;
    draw(100);
    std::fputc('\n', stderr);
}

void ProgressBar::advance(size_t steps) {
    if (!enabled_) return;
    const size_t done = done_.fetch_add(steps, std::memory_order_relaxed) + steps;
    const int percent = int(done * 100 / total_);
    int shown = shown_.load(std::memory_order_relaxed);
    // Only the thread that moves the shown percentage forward draws.
    while (percent > shown) {
        if (shown_.compare_exchange_weak(shown, percent)) {
            draw(percent);
            break;
        }
    }
}

void ProgressBar::draw(int percent) const {
    constexpr int kWidth = 40;
    const int filled = percent * kWidth / 100;
    char bar[kWidth + 1];
    for (int i = 0; i < kWidth; ++i)
        bar[i] = i < filled ? '#' : '.';
    bar[kWidth] = '\0';
    std::fprintf(stderr, "\r%-14s [%s] %3d%%", phase_.c_str(), bar, percent);
    std::fflush(stderr);
}

} // namespace q3l
