// Lightmap allocation: each lightmapped surface gets a luxel grid, the grids are grouped into raw lightmaps
// (q3map2's model, docs/lightmaps.md), the raw lightmaps are packed into square pages, and the surfaces'
// lightmap fields and their vertices' lightmap coordinates are rewritten to match.
//
// Raw lightmaps: surfaces with the same entity, sample size, projection axis, plane and lighting attributes
// (of any shaders) whose bounding boxes touch (transitively, as the group's box grows) share one raw
// lightmap: one lattice, one sample size, one rectangle; each surface's grid is the part of that rectangle
// its own extent covers, at (rawX, rawY). A raw lightmap larger than the page in any of the three world axes
// grows its sample size in steps of one map unit until it fits. Non-planar surfaces and curved patches have a
// raw lightmap each.
//
// Texel convention (planar, soups and patches alike): a grid placed at (x, y) puts luxel (i, j) in texel
// (x + i, y + j) (transposed: (x + j, y + i)), whose centre is lightmap st ((x + i + 0.5) / pageSize,
// (y + j + 0.5) / pageSize). A vertex at grid position vertexLuxel (a, b) gets st = ((x, y) + (a, b) + 0.5)
// / pageSize (transposed: (b, a)), so a vertex at a luxel's sample point samples that texel's centre. Every
// vertex lies in [0, width - 1] × [0, height - 1] luxels, and only the luxels bilinear lookups on the
// surface give weight (LuxelGrid::read) are stored: other raw lightmaps may use the rest of the rectangle.
// A solid raw lightmap (one colour) is stored as the single texel (x, y); its vertices all get its centre.
//
// Projected grids (planar faces, triangle soups, and patches with a lightmap axis): an axis-aligned grid.
// With projection axis k (the request's axis, else the largest component of the mean vertex normal) and the
// other two axes (s, t) in increasing order (x: (y, z), y: (x, z), z: (x, y)), the raw lightmap's luxel
// (0, 0) is centred at originS = the low corner of its bounds (q3map2's; a raw lightmap without a plane:
// floor(lo / ss) * ss). A surface's luxel (i, j)'s centre is at s = gridS + i * ss with gridS = originS +
// rawX * ss, rawX = floor((min s - originS) / ss), and width = ceil((max s - gridS) / ss) + 1 (likewise t;
// for a patch over its control points), so the surfaces of a raw lightmap share luxel centres. Its
// sample point is that centre moved along axis k onto the triangle it falls in (a patch's tessellation),
// or, outside every triangle, the nearest point of the nearest triangle in the projection: no sample lies
// off the surface.
//
// Curved patches (no lightmap axis): W = clamp(ceil(L / ss) + 1, patchWidth, pageSize) columns, L the sum
// over the columns of q3map2's tessellation of each column's longest chord (rows likewise); luxel (i, j) is
// the Bezier surface at u = i / (W - 1) * (width - 1) / 2, v = j / (H - 1) * (height - 1) / 2; control
// (a, b) gets vertexLuxel (a / (width - 1) * (W - 1), b / (height - 1) * (H - 1)). Since the engine
// interpolates st with the same Bezier, and controls evenly spaced in st make that interpolation linear,
// luxel centres land on texel centres.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "bsp/bsp.h"
#include "q3light/lightmap_pack.h"

namespace q3l {

struct LightmapRequest {
    int surface = -1;              // BSP surface index
    float sampleSize = 16.0f;      // map units per luxel (already clamped to >= minSampleSize)
    std::optional<glm::vec3> axis; // projection axis (the .srf lightmapAxis); else the dominant normal axis;
                                   // a patch without one is curved (a parameter-space grid)
    // Surfaces share a raw lightmap only where these agree too (q3map2's rule; shaders may differ):
    int entity = -1;            // the .srf entity number (-1: the surface's BSP model)
    bool receiveShadows = true; // _receiveShadows
    glm::vec3 ambient{0.0f};    // .srf ambientColor
    float brightness = 1.0f;    // q3map_lightmapBrightness
    int patchSubdivisions = 8;  // -subdivisions: a patch's tessellation (q3map2's IterationsForCurve)
};

struct LuxelGrid {
    int surface = -1;
    int width = 0, height = 0;   // luxels
    int page = -1, x = 0, y = 0; // placement: page index and the texel of luxel (0, 0)
    bool transposed = false;     // luxel (i, j) is texel (x + j, y + i); else (x + i, y + j)
    float sampleSize = 16.0f;    // the raw lightmap's (grown where it would not fit a page)
    int raw = -1;                // its raw lightmap (LightmapLayout::raws)
    int rawX = 0, rawY = 0;      // luxel (0, 0)'s position in the raw lightmap
    // Per luxel, row-major (index = j * width + i):
    std::vector<glm::vec3> position; // the luxel centre on the surface (nearest surface point), map units
    // Where a luxel is sampled: the position; for a luxel on the surface's boundary the centroid of the part
    // of its footprint on the surface, which sampleAtLatticeCentres (direct.h) moves to the lattice centre
    // where that lies in the open.
    std::vector<glm::vec3> samplePosition;
    std::vector<glm::vec3> normal; // unit surface normal there (interpolated vertex normals)
    std::vector<uint8_t> mapped;   // 1 where the luxel's footprint (side ss) touches the surface, else 0
    // 1 where the engine's bilinear lookups at points of the surface give the luxel weight (a face: its
    // texel centre lies within one luxel of the surface along both axes; a projected patch: mapped luxels
    // and their 8 neighbours; a curved patch: all), else 0. Only these texels are stored.
    std::vector<uint8_t> read;
    // Per surface vertex (in the surface's vertex order): its position in luxel units within the grid
    // (luxel centres at integers), so that the lightmap st = ((x, y) + vertexLuxel + 0.5) / pageSize.
    std::vector<glm::vec2> vertexLuxel;
    // Planar and soup surfaces: the world-space projection (for the surface's lightmapOrigin/Vecs).
    glm::vec3 worldOrigin{0.0f}; // world position of luxel (0, 0)'s centre, on the projection plane
    // sampleSize times the unit vectors of the projected axes s and t: luxel (i, j)'s centre is
    // worldOrigin + i * sVector + j * tVector moved along the projection axis onto the surface.
    glm::vec3 sVector{0.0f}, tVector{0.0f};
    // Planar/soup: unit geometric normal, facing like the vertex normals; a planar patch: its plane's normal;
    // a curved patch (projected or not): zero.
    glm::vec3 planeNormal{0.0f};
    int projectionAxis = -1; // projected grids: 0, 1, 2 for x, y, z; curved patches in parameter space: -1

    size_t index(int i, int j) const { return size_t(j) * width + i; }
    // Planar and soup grids: worldOrigin + i·sVector + j·tVector moved along the projection axis onto the
    // grid's plane, off the surface for a luxel past its edge; other grids: the luxel's position.
    glm::vec3 latticeCentre(int i, int j) const;
    // Whether the grid has a lattice on a plane (planar and soup grids): latticePoint's precondition.
    bool onLattice() const { return projectionAxis >= 0 && planeNormal[projectionAxis] != 0.0f; }
    // q3map2's second mapping pass of a planar raw lightmap (MapRawLightmap, "map occluded or unused
    // luxels"): an unmapped luxel of a lattice grid beside a mapped one (of its eight neighbours) is lit
    // as well, at its lattice centre, though no part of the surface lies in it. Its light fills its texel,
    // which the engine's bilinear filter reads at the surface's edge. The passes about the surface itself
    // (radiosity patches, seams, vertex colours, -approx) leave it out.
    bool ring(int i, int j) const;
    // Mapped or in the ring: the luxels the direct light, dirt, floodlight and bounce light.
    bool lit(int i, int j) const { return mapped[index(i, j)] || ring(i, j); }
    // The point at lattice coordinates (u, v) (luxel centres at integers) on the grid's plane.
    glm::vec3 latticePoint(float u, float v) const;
};

// Luxels sharing one lattice: the surfaces of one raw lightmap, and where its texels go.
struct RawLightmap {
    int width = 0, height = 0; // luxels
    float sampleSize = 16.0f;  // map units per luxel
    std::vector<int> grids;    // its members (indices into LightmapLayout::grids), in layout order
    std::vector<uint8_t> used; // width × height: 1 where a member reads the luxel (LuxelGrid::read)
    PagePlacement placement;   // where luxel (0, 0) goes (solid: its one texel)

    size_t index(int i, int j) const { return size_t(j) * width + i; }
};

struct LightmapLayout {
    int pageSize = bsp::kLightmapSize;
    int sizeLimit = 0; // -rawlightmapsizelimit (allocateLightmaps)
    int numPages = 0;
    std::vector<LuxelGrid> grids;  // one per request, same order
    std::vector<RawLightmap> raws; // in q3map2's order of creation
};

// Builds the grids (see above) and packs the raw lightmaps' used texels with packStamps (lightmap_pack.h),
// ordered by shader name, then area (largest first); unused texels of one may hold another. Deterministic:
// the same input gives the same layout. Throws std::invalid_argument for a request naming a missing
// surface, a surface type other than planar/patch/triangles, a non-positive sample size, a malformed
// surface, or pageSize < 4.
// `sizeLimit` > 0 (-rawlightmapsizelimit N): a planar raw lightmap's sample size grows until it spans at
// most that many luxels along each axis too.
LightmapLayout allocateLightmaps(const bsp::Bsp& bsp, std::span<const LightmapRequest> requests,
                                 int pageSize = bsp::kLightmapSize, int sizeLimit = 0);

// The alphabetically first shader name of a raw lightmap's surfaces (its place in the packing order).
std::string rawLightmapShader(const bsp::Bsp& bsp, const LightmapLayout& layout, size_t raw);

// Used texels of all raw lightmaps over the texels of all pages (0 when there are none).
double layoutFillRatio(const LightmapLayout& layout);

// Luxels of all raw lightmaps, width × height each: q3map2's count of luxels ("N luxels" in its log, at
// -super 1), the density measure its allocation and ours share.
int64_t rawLightmapLuxels(const LightmapLayout& layout);

// Sets every grid's page and (x, y) from its raw lightmap's placement.
void placeGrids(LightmapLayout& layout);

// Grids stored together, on one raw lightmap's lattice and in one stamp: all of a raw lightmap's grids, or
// of those that disagree where they share a luxel, a part.
struct StoredLightmap {
    int raw = -1;
    std::vector<int> grids;    // its grids, in layout order
    std::vector<uint8_t> used; // raw width × height: 1 where one of its grids reads the luxel
};

// Splits every raw lightmap so that no two grids stored together map the same luxel with values there
// (`values`: per grid, per luxel) more than `tolerance` apart in a channel: light that must not cross
// (two coplanar floors under a wall thinner than a luxel; stitched seams agree). Each grid, in layout
// order, joins the first part of its raw lightmap it agrees with. Throws std::invalid_argument where the
// values do not match the grids.
std::vector<StoredLightmap> storedLightmaps(const LightmapLayout& layout,
                                            std::span<const std::vector<glm::vec3>> values, float tolerance);

// The stored values of one (per luxel of its raw lightmap, row-major): the mean over its grids that map the
// luxel, else over those that read it, else zero.
std::vector<glm::vec3> composeStoredLightmap(const LightmapLayout& layout, const StoredLightmap& stored,
                                             std::span<const std::vector<glm::vec3>> values);

// Writes lightmapNum/X/Y/Width/Height, lightmapOrigin/Vecs and each vertex's lightmap st. Surfaces not in
// the layout are left as they are. Does not touch the lightmaps lump. A grid of a solid raw lightmap gets
// a 1 × 1 rectangle at (x, y) and every vertex that texel's centre.
// Planar/soup: lightmapOrigin = worldOrigin, lightmapVecs[0/1] = sVector/tVector / ss², so that
// dot(p - origin, vecs[0/1]) is p's projected offset from luxel (0, 0) in luxels, and lightmapVecs[2] =
// planeNormal (the engine takes a planar surface's plane from it). Patches: origin and vecs hold the BSP
// stage's LOD group bounds and are kept; only where vecs[0] and vecs[1] are all zero the control points'
// bounds are written there. Throws std::invalid_argument where a grid does not match its surface.
void applyLightmapLayout(bsp::Bsp& bsp, const LightmapLayout& layout);
// The same with other placements: per grid, where its raw lightmap's luxel (0, 0) goes.
void applyLightmapLayout(bsp::Bsp& bsp, const LightmapLayout& layout,
                         std::span<const PagePlacement> gridPlacements);

} // namespace q3l
