// The viewer's own biquadratic Bezier tessellation of BSP patch surfaces (MST_PATCH): a width × height
// control grid (both odd, ≥ 3) is a set of 3×3 subpatches sharing their edges.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "bsp/bsp.h"

namespace q3view {

struct PatchVertex {
    glm::vec3 position{0.0f}; // map units
    glm::vec3 normal{0.0f};   // unit
    glm::vec2 st{0.0f};
    glm::vec2 lightmapSt{0.0f};
    glm::vec4 color{0.0f}; // 0..255, interpolated like the other attributes
};

struct PatchGrid {
    int columns = 0, rows = 0;         // vertices per row, rows
    std::vector<PatchVertex> vertices; // rows × columns, row-major
    std::vector<uint32_t> indices;     // two triangles per grid cell
};

// Quadratic Bernstein weights (1−t)², 2t(1−t), t².
glm::vec3 quadraticWeights(float t);

// One point of the 3×3 subpatch whose top-left control is (column0, row0), at local (u, v) in [0, 1]².
PatchVertex evaluateSubpatch(std::span<const bsp::DrawVert> controls, int width, int column0, int row0,
                             float u, float v);

// Tessellates every subpatch into `segments` × `segments` cells (segments ≥ 1); shared edges share vertices.
// Throws std::invalid_argument for an even or too small size or a control count that is not width × height.
PatchGrid tessellatePatch(std::span<const bsp::DrawVert> controls, int width, int height, int segments);

} // namespace q3view
