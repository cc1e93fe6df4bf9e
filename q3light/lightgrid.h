// The light grid: ambient + directed colour + the direction of the dominant light, per cell, which the
// engine uses to light models. Cells are `gridSize` apart over the world model's bounds, x fastest:
//   origin_a = size_a · ceil(min_a / size_a),  count_a = floor(max_a / size_a) − ceil(min_a / size_a) + 1
// The size grows by 10 % steps until the count fits kMaxGridPoints.
#pragma once

#include <vector>

#include <glm/vec3.hpp>

#include "bsp/bsp.h"
#include "q3light/colour.h"
#include "q3light/direct.h"

namespace q3l {

constexpr size_t kMaxGridPoints = 0x100000;

struct GridDimensions {
    glm::vec3 size{64.0f, 64.0f, 128.0f}; // map units
    glm::vec3 origin{0.0f};
    int counts[3] = {0, 0, 0};
    size_t total() const { return size_t(counts[0]) * size_t(counts[1]) * size_t(counts[2]); }
    bool grown = false; // size had to grow to fit kMaxGridPoints
};

GridDimensions gridDimensions(const glm::vec3& worldMins, const glm::vec3& worldMaxs, glm::vec3 gridSize);

// Linear light per cell before the byte conversion, 0–255 units.
// How a cell's contributions c_i (direction d_i) split, with d the dominant direction (q3map2's model):
//   directed = Σ c_i max(0, d_i·d),  ambient = Σ c_i (1 − max(0, d_i·d)) · kGridAmbientShare
//                                             + directed · kGridAmbientFromDirected
constexpr float kGridAmbientShare = 0.25f;
constexpr float kGridAmbientFromDirected = 0.125f;

struct GridCellLight {
    glm::vec3 ambient{0.0f};
    glm::vec3 directed{0.0f};
    glm::vec3 direction{0.0f, 0.0f, 1.0f}; // unit, toward the light
};

// Direct light per grid point. Deterministic.
std::vector<GridCellLight> computeLightGrid(const DirectLighting& lighting, const GridDimensions& dims,
                                            DirectStats& stats);

// The engine's lat/long byte pair for a unit direction (decoded as x = cos(lat)·sin(lng),
// y = sin(lat)·sin(lng), z = cos(lng), each byte · 2π/256), and back.
std::array<uint8_t, 2> encodeGridDirection(const glm::vec3& direction); // {lng byte, lat byte} = latLong[0..1]
glm::vec3 decodeGridDirection(const uint8_t latLong[2]);

// The bytes of the grid lump.
std::vector<bsp::GridPoint> encodeLightGrid(const std::vector<GridCellLight>& cells, const ColourPipeline& colour,
                                            const glm::vec3& ambient, const glm::vec3& minGridLight);

} // namespace q3l
