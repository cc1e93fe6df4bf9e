// Bezier patch meshes (MST_PATCH): the engine's biquadratic 3×3 subpatches, evaluated and tessellated.
//
// Controls are row-major: control (column a, row b) is controls[b * width + a]; u runs along a row
// (columns), v along a column (rows). Subpatch (k, l) uses columns 2k..2k+2 and rows 2l..2l+2. Position,
// st and lightmap coordinates are the tensor-product quadratic Bezier of the controls' values (what the
// engine's subdivision converges to), so corner controls are reproduced exactly.
//
// Normals: du × dv, flipped where it disagrees with the Bezier-interpolated control normals (OpenArena's
// q3map2 output has them agree). Where du × dv degenerates (a collapsed edge, straight rows) the
// interpolated control normals are used instead.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "bsp/bsp.h"

namespace q3l {

struct PatchPoint {
    glm::vec3 position; // map units
    glm::vec3 normal;   // unit
    glm::vec2 st;       // texture coordinates
    glm::vec2 lightmap; // lightmap coordinates
};

// Evaluates the patch at global parameters u in [0, (width-1)/2], v in [0, (height-1)/2]: the integer part
// picks the 3×3 subpatch, the fraction is the local parameter. `controls` has width × height vertices.
PatchPoint evaluatePatch(std::span<const bsp::DrawVert> controls, int width, int height, float u, float v);

struct PatchMesh {
    int columns = 0, rows = 0;        // vertices per row / per column
    std::vector<PatchPoint> vertices; // rows × columns, row-major
    std::vector<uint32_t> indices;    // triangles
};

// Tessellates with `subdivisions` segments per subpatch edge (>= 1): a shared-vertex grid of
// columns = (width - 1) / 2 * subdivisions + 1 by rows = (height - 1) / 2 * subdivisions + 1 vertices
// (vertex (c, r) at u = c / subdivisions, v = r / subdivisions) and 2 triangles per grid quad. The winding
// is the BSP's: a triangle (p0, p1, p2) faces the side where dot(cross(p1 - p0, p2 - p0), normal) < 0,
// chosen for the whole mesh by a vote against the vertex normals. Throws std::invalid_argument for a bad
// control grid or subdivisions < 1 (as do the other functions here).
PatchMesh tessellatePatch(std::span<const bsp::DrawVert> controls, int width, int height, int subdivisions);

// The segments per subpatch edge, from `base` doubling up to `most`, at which the flat tessellation lies
// within `deviation` map units of the curved surface (checked at every quad's centre): occluders tessellated
// that fine do not shadow the luxels sampled 1 unit off the curved surface. q3map2 has no such gap: its
// luxels lie on the same flat tessellation it traces against.
int subdivisionsWithin(std::span<const bsp::DrawVert> controls, int width, int height, float deviation,
                       int base = 8, int most = 64);

// Length in map units of the longest control row and column (u direction, v direction), measured along
// the curve; used to size patch lightmaps.
glm::vec2 patchArcLengths(std::span<const bsp::DrawVert> controls, int width, int height);

} // namespace q3l
