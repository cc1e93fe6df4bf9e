// The key of a uniform spatial hash grid: a point's integer cell per axis, three packed into 64 bits.
// Used by the vertex welding of phong shading, the radiosity patch locator and the seam stitcher.
#pragma once

#include <cmath>
#include <cstdint>

namespace q3l {

// The cell of coordinate `x` in a grid of cells `cellSize` wide, clamped to ±(2^20 - 1) so that it packs
// into 21 bits; a non-finite or far away coordinate lands in an outermost cell.
inline int64_t gridCell(float x, float cellSize) {
    constexpr float kLimit = float((1 << 20) - 1);
    const float c = std::floor(x / cellSize);
    if (!(c > -kLimit)) return -int64_t(kLimit);
    if (!(c < kLimit)) return int64_t(kLimit);
    return int64_t(c);
}

// The three cells of a point as one key (each biased to be non-negative, 21 bits).
inline uint64_t gridCellKey(int64_t x, int64_t y, int64_t z) {
    constexpr int64_t kBias = 1 << 20;
    return (uint64_t(x + kBias) << 42) | (uint64_t(y + kBias) << 21) | uint64_t(z + kBias);
}

} // namespace q3l
