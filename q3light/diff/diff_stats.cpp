#include "q3light/diff/diff_stats.h"

#include <algorithm>
#include <cmath>

namespace q3l::diff {

namespace {

constexpr double kQuantizationSteps = 64.0; // per unit
constexpr double kPercentile = 0.99;

// 0-based index of the nearest-rank percentile among `count` sorted values (count > 0).
size_t percentileRank(size_t count, double fraction) {
    const double rank = std::ceil(fraction * double(count));
    return size_t(std::clamp(rank, 1.0, double(count))) - 1;
}

} // namespace

double psnrFromMse(double mse) {
    if (mse <= 0) return std::numeric_limits<double>::infinity();
    return 10.0 * std::log10(255.0 * 255.0 / mse);
}

double percentile(std::vector<double>& values, double fraction) {
    if (values.empty()) return 0;
    const auto nth = values.begin() + std::ptrdiff_t(percentileRank(values.size(), fraction));
    std::nth_element(values.begin(), nth, values.end());
    return *nth;
}

void FigureAccumulator::add(double difference) {
    const double magnitude = std::abs(difference);
    ++count_;
    sum_ += difference;
    sumSquares_ += difference * difference;
    maxAbs_ = std::max(maxAbs_, magnitude);
    if (magnitude > threshold_) ++over_;
    const double quantized = std::min(std::round(magnitude * kQuantizationSteps), 65535.0);
    quantizedMagnitudes_.push_back(uint16_t(quantized));
}

void FigureAccumulator::merge(const FigureAccumulator& other) {
    count_ += other.count_;
    over_ += other.over_;
    sum_ += other.sum_;
    sumSquares_ += other.sumSquares_;
    maxAbs_ = std::max(maxAbs_, other.maxAbs_);
    quantizedMagnitudes_.insert(quantizedMagnitudes_.end(), other.quantizedMagnitudes_.begin(),
                                other.quantizedMagnitudes_.end());
}

DiffFigures FigureAccumulator::figures() {
    DiffFigures result;
    result.samples = count_;
    if (count_ == 0) return result;
    const double n = double(count_);
    result.mean = sum_ / n;
    const double mse = sumSquares_ / n;
    result.rmse = std::sqrt(mse);
    result.psnr = psnrFromMse(mse);
    result.maxAbs = maxAbs_;
    result.shareOver = double(over_) / n;
    const auto nth = quantizedMagnitudes_.begin() +
                     std::ptrdiff_t(percentileRank(quantizedMagnitudes_.size(), kPercentile));
    std::nth_element(quantizedMagnitudes_.begin(), nth, quantizedMagnitudes_.end());
    // Rounding to the 1/64 grid must not lift the percentile above the exact maximum.
    result.p99 = std::min(double(*nth) / kQuantizationSteps, maxAbs_);
    return result;
}

} // namespace q3l::diff
