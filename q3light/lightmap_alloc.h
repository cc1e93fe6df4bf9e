// Lightmap allocation: each lightmapped surface gets a luxel grid, the grids are packed into square pages,
// and the surfaces' lightmap fields and their vertices' lightmap coordinates are rewritten to match.
//
// Texel convention (planar, soups and patches alike): a grid placed at (x, y) puts luxel (i, j) in texel
// (x + i, y + j), whose centre is lightmap st ((x + i + 0.5) / pageSize, (y + j + 0.5) / pageSize). A vertex
// at grid position vertexLuxel gets st = ((x, y) + vertexLuxel + 0.5) / pageSize, so a vertex at a luxel's
// sample point samples that texel's centre. Every vertex lies in [0, width - 1] × [0, height - 1] luxels, so
// bilinear filtering never reads a neighbouring grid.
//
// Planar faces and triangle soups: a world-aligned grid. With projection axis k (the request's axis, else
// the largest component of the mean vertex normal) and the other two axes (s, t) in increasing order
// (x: (y, z), y: (x, z), z: (x, y)), luxel (i, j)'s centre is at s = (minS + i) * ss, t = (minT + j) * ss
// with minS = floor(min s / ss) and width = ceil(max s / ss) - minS + 1 (likewise t), so coplanar
// neighbours share luxel centres. Its sample point is that centre moved along axis k onto the triangle it
// falls in (barycentric interpolation of positions and normals), or, outside every triangle, the nearest
// point of the nearest triangle in the projection: no sample lies off the surface. A surface wider than a
// page gets a larger ss (grid.sampleSize) until it fits.
//
// Patches: W = clamp(ceil(longest row arc / ss) + 1, 2, pageSize) columns (rows likewise); luxel (i, j)
// is the Bezier surface at u = i / (W - 1) * (width - 1) / 2, v = j / (H - 1) * (height - 1) / 2; control
// (a, b) gets vertexLuxel (a / (width - 1) * (W - 1), b / (height - 1) * (H - 1)). Since the engine
// interpolates st with the same Bezier, and controls evenly spaced in st make that interpolation linear,
// luxel centres land on texel centres.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "bsp/bsp.h"

namespace q3l {

struct LightmapRequest {
    int surface = -1;              // BSP surface index
    float sampleSize = 16.0f;      // map units per luxel (already clamped to >= minSampleSize)
    std::optional<glm::vec3> axis; // projection axis (the .srf lightmapAxis); else the dominant normal axis
};

struct LuxelGrid {
    int surface = -1;
    int width = 0, height = 0;   // luxels
    int page = -1, x = 0, y = 0; // placement: page index and the grid's top-left texel in it
    float sampleSize = 16.0f;
    // Per luxel, row-major (index = j * width + i):
    std::vector<glm::vec3> position; // the luxel centre on the surface (nearest surface point), map units
    // Where light is gathered: the centre, except for luxels on the surface's boundary, which use the
    // centroid of the part of their footprint on the surface (so an edge luxel is not half in a wall).
    std::vector<glm::vec3> samplePosition;
    std::vector<glm::vec3> normal;   // unit surface normal there (interpolated vertex normals)
    std::vector<uint8_t> mapped;     // 1 where the luxel's footprint (side ss) touches the surface, else 0
    // Per surface vertex (in the surface's vertex order): its position in luxel units within the grid
    // (luxel centres at integers), so that the lightmap st = ((x, y) + vertexLuxel + 0.5) / pageSize.
    std::vector<glm::vec2> vertexLuxel;
    // Planar and soup surfaces: the world-space projection (for the surface's lightmapOrigin/Vecs).
    glm::vec3 worldOrigin{0.0f}; // world position of luxel (0, 0)'s centre, on the projection plane
    // sampleSize times the unit vectors of the projected axes s and t: luxel (i, j)'s centre is
    // worldOrigin + i * sVector + j * tVector moved along the projection axis onto the surface.
    glm::vec3 sVector{0.0f}, tVector{0.0f};
    glm::vec3 planeNormal{0.0f}; // planar/soup: unit geometric normal, facing like the vertex normals
    int projectionAxis = -1;     // planar/soup: 0, 1, 2 for x, y, z; patches: -1

    size_t index(int i, int j) const { return size_t(j) * width + i; }
};

struct LightmapLayout {
    int pageSize = bsp::kLightmapSize;
    int numPages = 0;
    std::vector<LuxelGrid> grids; // one per request, same order
};

// Builds the grids (sizes clamped to the page size by growing the sample size where a surface is too
// large) and packs them: sorted by height, then width (both descending), then surface index, each grid goes
// to the first page where a bottom-left skyline finds room. Deterministic: the same input gives the same
// layout. Throws std::invalid_argument for a request naming a missing surface, a surface type other than
// planar/patch/triangles, a non-positive sample size, a malformed surface, or pageSize < 4.
LightmapLayout allocateLightmaps(const bsp::Bsp& bsp, std::span<const LightmapRequest> requests,
                                 int pageSize = bsp::kLightmapSize);

// Luxels of all grids over the luxels of all pages used (0 when there are none).
double layoutFillRatio(const LightmapLayout& layout);

// Writes lightmapNum/X/Y/Width/Height, lightmapOrigin/Vecs and each vertex's lightmap st. Surfaces not in
// the layout are left as they are. Does not touch the lightmaps lump.
// Planar/soup: lightmapOrigin = worldOrigin, lightmapVecs[0/1] = sVector/tVector / ss², so that
// dot(p - origin, vecs[0/1]) is p's projected offset from luxel (0, 0) in luxels, and lightmapVecs[2] =
// planeNormal (the engine takes a planar surface's plane from it). Patches: origin and vecs hold the BSP
// stage's LOD group bounds and are kept; only where vecs[0] and vecs[1] are all zero the control points'
// bounds are written there. Throws std::invalid_argument where a grid does not match its surface.
void applyLightmapLayout(bsp::Bsp& bsp, const LightmapLayout& layout);

} // namespace q3l
