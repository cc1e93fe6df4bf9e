// Difference figures over a set of samples: signed mean, RMSE, PSNR, maximum, 99th percentile and the
// share beyond a threshold. Values are 0..255 units (lightmap and vertex colour channels, grid bytes).
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

namespace q3l::diff {

struct DiffFigures {
    uint64_t samples = 0; // values compared: one per colour channel per point
    double mean = 0;      // signed mean of new - old; positive: new is brighter
    double rmse = 0;      // root mean square of new - old
    double psnr = std::numeric_limits<double>::infinity(); // dB, peak 255; +infinity when identical
    double maxAbs = 0;                                     // largest |new - old|
    double p99 = 0;       // 99th percentile of |new - old|, to the nearest 1/64 unit
    double shareOver = 0; // fraction 0..1 of values with |new - old| > threshold
};

// Collects differences in the order they are added; merging in a fixed order keeps the sums deterministic.
class FigureAccumulator {
  public:
    explicit FigureAccumulator(double threshold) : threshold_(threshold) {}

    void add(double difference); // new - old
    void merge(const FigureAccumulator& other);
    uint64_t count() const { return count_; }
    // Sorts the kept magnitudes in place to find the percentile; adding afterwards is still fine.
    DiffFigures figures();

  private:
    double threshold_;
    uint64_t count_ = 0;
    uint64_t over_ = 0;
    double sum_ = 0;
    double sumSquares_ = 0;
    double maxAbs_ = 0;
    // |difference| rounded to 1/64 unit: 2 bytes a value keeps the percentile exact enough and cheap.
    std::vector<uint16_t> quantizedMagnitudes_;
};

// 10 log10(peak² / mse) in dB with peak 255; +infinity for mse 0.
double psnrFromMse(double mse);

// Nearest-rank percentile (0 < fraction <= 1) of `values`, reordering them; 0 when empty.
double percentile(std::vector<double>& values, double fraction);

} // namespace q3l::diff
