// The light grid: ambient + directed colour + the direction of the dominant light, per cell, which the
// engine uses to light models. Cells are `gridSize` apart over the world model's bounds, x fastest:
//   origin_a = size_a · ceil(min_a / size_a),  count_a = floor(max_a / size_a) − ceil(min_a / size_a) + 1
// The size is first floored to whole units (at least 8); while the count exceeds kMaxGridPoints one axis
// after the other (x, y, z, x, …) grows by 16 units, as q3map2's SetupGrid does.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "bsp/bsp.h"
#include "q3light/colour.h"
#include "q3light/direct.h"
#include "q3light/floodlight.h"
#include "q3light/sample_space.h"

namespace q3l {

constexpr size_t kMaxGridPoints = 0x100000;

struct GridDimensions {
    glm::vec3 size{64.0f, 64.0f, 128.0f}; // map units
    glm::vec3 origin{0.0f};
    int counts[3] = {0, 0, 0};
    size_t total() const { return size_t(counts[0]) * size_t(counts[1]) * size_t(counts[2]); }
    bool grown = false; // the size differs from the one asked for (rounded or grown to fit kMaxGridPoints)
};

GridDimensions gridDimensions(const glm::vec3& worldMins, const glm::vec3& worldMaxs, glm::vec3 gridSize);

// How a cell's light is split and turned into bytes: q3map2's -gridscale, -gridambientscale,
// -griddirectionality and -gridambientdirectionality (the defaults are q3map2's for Quake III).
// A contribution c_i from direction d_i, with d the cell's dominant direction (the sum of the d_i weighted
// by |c_i|), counts as directed with the weight
//   w_i = max(0, ambientDirectionality + (d_i·d) · (directionality − ambientDirectionality))
//   directed = Σ c_i w_i,   ambient = Σ c_i (1 − w_i) · kGridAmbientShare
// so a cell lit by one light has all of it directed and no ambient (q3map2's former "an eighth of the
// directed colour as ambient" is compiled out in 2.5.17n).
//
// Which contributions count, as in q3map2's LightContributionToPoint: every light entity carries q3map2's
// "fast" flag, so a point or spot light that gives a cell `falloffTolerance` (1.0) or less is dropped,
// with or without -fast; an area light's pieces are dropped the same way only with `fast` (-fast, -faster,
// -fastgrid); suns and sky domes never are.
struct GridSettings {
    float scale = 1.0f;        // both parts, at the byte conversion
    float ambientScale = 1.0f; // the ambient part, on top of `scale`
    float directionality = 1.0f;
    float ambientDirectionality = 0.0f;
    bool fast = false;             // area lights' contributions ≤ falloffTolerance dropped too
    float falloffTolerance = 1.0f; // 0–255 units
    std::optional<FloodlightSettings> floodlight; // -floodlight: q3map2's grid takes it (floodlight.h)
    // -cheapgrid (and -cheap): a cell takes its lights in order only until every channel reaches 255.
    bool cheap = false;
};
constexpr float kGridAmbientShare = 0.25f;

struct GridCellLight {
    bool open = false; // a point where a model could stand was found in the cell; else the cell stays black
    glm::vec3 ambient{0.0f};
    glm::vec3 directed{0.0f};
    glm::vec3 direction{0.0f}; // unit, toward the light; zero where no light arrived
};

// Direct light per grid cell. Shadow rays see no occluder within half the largest cell side of the
// cell's point, only solid space (q3map2's grid traces with that inhibit radius, so a model's light is not
// cut by the detail, decals and models right beside it); sky surfaces that close count as not reached.
// Deterministic.
// `styled`: the light styles' lights (light_styles.h), which turn a cell's direction only: q3map2 sums every
// light's direction before it keeps the steady light alone (IBSP's grid has one style).
std::vector<GridCellLight> computeLightGrid(const DirectLighting& lighting, const GridDimensions& dims,
                                            DirectStats& stats, const GridSettings& settings = {},
                                            const DirectLighting* styled = nullptr);

// The engine decodes a direction from its byte pair as x = cos(lat)·sin(lng), y = sin(lat)·sin(lng),
// z = cos(lng), each byte · 2π/256. q3map2 encodes with its own scale, byte = trunc(degrees · 255/360)
// (so bytes run a little short of the decode's), +z as (0, 0) and any other direction with no x or y
// (also the zero vector of a cell no light reaches) as (128, 0); so does q3light.
std::array<uint8_t, 2>
encodeGridDirection(const glm::vec3& direction); // {lng byte, lat byte} = latLong[0..1]
glm::vec3 decodeGridDirection(const uint8_t latLong[2]);

// The bytes of the grid lump. An open cell's ambient starts from the worldspawn `ambient`, is raised per
// channel to `minGridLight`, and, where it ends as zero bytes beside a non-zero directed part, is written
// as 1 (the engine skips cells whose ambient is black). Closed cells are all zero.
std::vector<bsp::GridPoint> encodeLightGrid(const std::vector<GridCellLight>& cells,
                                            const ColourPipeline& colour, const glm::vec3& ambient,
                                            const glm::vec3& minGridLight, const GridSettings& settings = {});

} // namespace q3l
