// Radiosity patches: every lightmapped surface cut into blocks of about k × k luxels of its LuxelGrid,
// each block with the exact piece of the surface it covers (triangles in world space), so that a patch's
// area is the area rays can land on and its sample points are uniform over that area.
//
// Blocks: a grid W luxels wide gets n = max(1, round(W / k)) block columns, column b holding luxels
// [⌊bW/n⌋, ⌊(b+1)W/n⌋) (so no block is a sliver); likewise rows. Planar and triangle-soup grids: a block
// is the rectangle of its luxels' footprints in the grid's projection (the outermost blocks extend to
// infinity so that no part of the surface is left out); each surface triangle is clipped to the
// rectangles it overlaps and lifted back onto itself. Patch (Bezier) grids: each luxel owns the quarter of
// each luxel quad around it (the quad mesh through the luxel centres), and a block owns its luxels' quarters.
//
// Buried parts: where a surface runs under a brush (a floor under a block), points that stay inside solid
// after the direct pass's lift are cut out of their patch: its area is the visible fraction (from probe
// points), its ray origins are drawn again where buried, landings there (rays from inside the brush) do not
// count, and its emission is the mean over its unburied luxels.
//
// A ray's hit maps back to a patch through the hit surface's grid (projection or nearest luxel); hits on
// brush faces (surface −1: the solid side that coincides with a drawn face) and on surfaces without patches
// look for a coplanar lightmapped face facing the ray at the hit point instead, among the few candidates
// precomputed for the hit triangle (no spatial search per ray).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <unordered_map>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "q3light/lightmap_alloc.h"
#include "q3light/scene.h"
#include "q3light/trace_embree.h"

namespace q3l {

struct PatchOptions {
    // Side of a patch, map units: a grid with sample size ss gets blocks of about max(1, round(size / ss))
    // luxels a side. A shader's q3map_lightSubdivide, where it sets one, caps the size.
    float patchSize = 16.0f;
};

// A triangle of a patch's surface, world space.
struct PatchPiece {
    glm::vec3 a{0.0f}, b{0.0f}, c{0.0f};
    glm::vec3 normal{0.0f}; // unit, the side the surface faces (lit side)
    float area = 0.0f;      // square map units
    uint32_t code = 0;      // a curved grid's piece: what rebuilds it from the grid (radiosity_patches.cpp)
};

struct RadiosityPatch {
    int grid = -1;                           // index into layout.grids
    int surface = -1;                        // BSP surface
    uint32_t firstPiece = 0, pieceCount = 0; // within its grid's pieces
    uint32_t firstBlock = 0, blockCount = 0; // its blocks (a block too small for a patch joins a neighbour's)
    double area = 0.0;                       // square map units, buried luxels excluded (> 0 for every patch)
    glm::vec3 centre{0.0f};                  // area centroid of its pieces
    glm::vec3 normal{0.0f};                  // unit, area-weighted mean of the pieces' normals
    bool receives = false;                   // its surface occludes rays, so rays can land on it
    bool nearSolid = false;                  // some of its ray origins must be lifted out of a brush
    bool partlyBuried = false;               // some of its luxels are buried (their points are rejected)
};

// A grid's block lattice.
struct GridBlocks {
    int blocksX = 0, blocksY = 0;
    std::vector<int32_t> startX, startY; // first luxel of each block column / row, then the grid size
    std::vector<int32_t> patchOfBlock;   // row-major; −1 where the block covers none of the surface
    std::vector<int32_t>
        nearestPatch; // the block's patch, else the nearest one of the grid (−1: none at all)
    std::vector<float> centreX, centreY; // block centres in luxel coordinates, ascending
    size_t index(int bx, int by) const { return size_t(by) * size_t(blocksX) + size_t(bx); }
    int blockOfX(int i) const { return blockOf(i, blocksX, startX.back()); }
    int blockOfY(int j) const { return blockOf(j, blocksY, startY.back()); }
    bool empty() const { return nearestPatch.empty() || nearestPatch[0] < 0; }

  private:
    // The block b with ⌊bW/n⌋ <= i < ⌊(b+1)W/n⌋.
    static int blockOf(int i, int n, int w) {
        if (i <= 0) return 0;
        if (i >= w) return n - 1;
        return int((int64_t(i + 1) * n - 1) / w);
    }
};

// Bytes a PatchSet holds (capacities): what grows with the patches (patches, pieces, blocks, the
// locator's tables) and what grows with the luxels (per-luxel area and buried state).
struct PatchMemory {
    size_t patchBytes = 0, luxelBytes = 0;
};

// A point on a surface for a ray to start from.
struct SurfaceSample {
    glm::vec3 position{0.0f};
    glm::vec3 normal{0.0f}; // unit geometric normal of the piece it lies on
    // Where its ray starts, when samplePoint found that already (lifting a partly buried patch's points
    // out of solid): rayOrigin's answer.
    std::optional<glm::vec3> rayOrigin;
};

class PatchSet {
  public:
    // `scene` and `layout` must outlive the PatchSet.
    PatchSet(const Scene& scene, const LightmapLayout& layout, const PatchOptions& options = {});

    size_t size() const { return patches_.size(); }
    const RadiosityPatch& operator[](size_t patch) const { return patches_[patch]; }
    const std::vector<RadiosityPatch>& patches() const { return patches_; }
    // Piece k (< pieceCount) of a patch (its area is not kept: 0).
    PatchPiece piece(size_t patch, uint32_t k) const;
    const GridBlocks& blocks(size_t grid) const { return blocks_[grid]; }
    // Per luxel of a grid (row-major): the area of the surface its footprint covers, square map units (the
    // weight of the luxel's light in its patch's mean).
    const std::vector<float>& luxelArea(size_t grid) const { return luxelArea_[grid]; }
    // Whether a luxel's sample point stays inside a brush after the direct pass's lift (nothing sees it).
    bool luxelBuried(size_t grid, size_t luxel) const;
    const LightmapLayout& layout() const { return *layout_; }
    const Scene& scene() const { return *scene_; }
    PatchMemory memory() const;
    // Grid of a surface (−1: not lightmapped).
    int gridOfSurface(int surface) const;
    // The mean of per-luxel values (one per luxel of the patch's grid) over the patch's unburied luxels,
    // each weighted by the area it covers (non-finite or negative values count as 0): a patch's direct
    // light E, so that E · area (its visible area) is the power it received.
    glm::vec3 meanOverPatch(size_t patch, const std::vector<glm::vec3>& luxelValues) const;

    // A point uniformly distributed over the patch's unburied area, for u uniform in the unit square (a
    // point that falls on a buried luxel is drawn again from the hash stream `retrySeed`).
    SurfaceSample samplePoint(size_t patch, glm::vec2 u, uint64_t retrySeed = 0) const;
    // The sample moved toward the patch's centre by a little more than the tracer's start offset: for a
    // second try when a ray from a point on the surface's very edge (in the plane of the face beyond,
    // closer to it than the start offset) slipped through that face.
    SurfaceSample pulledInside(size_t patch, const SurfaceSample& sample) const;
    // Where a ray from that sample starts: a little off the surface, and out of any brush it is in.
    glm::vec3 rayOrigin(size_t patch, const SurfaceSample& sample) const;

    // The patch that a ray from `origin` along unit `dir` landed on, given the tracer's hit; −1 for none
    // (a miss, the sky, the back of a face, a surface without patches).
    int locate(const glm::vec3& origin, const glm::vec3& dir, const RayHit& hit) const;

    // The value at luxel (i, j) of `grid` from per-patch values: bilinear between the centres of the
    // grid's blocks; blocks without a patch drop out (the others' weights renormalised), and where all
    // four are missing the block's nearest patch gives it. Zero for a grid without patches.
    glm::vec3 interpolate(size_t grid, int i, int j, std::span<const glm::vec3> perPatch) const;
    // The patch of the block that holds luxel (i, j) of `grid`, or the block's nearest one (−1: the grid
    // has no patches).
    int patchAtLuxel(size_t grid, int i, int j) const;

  private:
    void buildLocator();
    bool buriedAt(const RadiosityPatch& patch, const glm::vec3& point, uint32_t piece) const;
    int locateOnGrid(size_t grid, const glm::vec3& point, const glm::vec3& dir) const;
    int locateCoplanar(const glm::vec3& point, const glm::vec3& dir, const glm::vec3& faceNormal,
                       uint32_t triangle) const;
    void buildTriangleRecords();
    // The nearest facing luxel of any patch grid near `point` (a hit that names no grid).
    int locateCurved(const glm::vec3& point, const glm::vec3& dir) const;
    int locateOnCurvedGrid(size_t grid, const glm::vec3& point, const glm::vec3& dir) const;
    // The nearest luxel of curved grid `grid` facing `dir` within a cell of its spacing (−1: none), and its
    // squared distance.
    int nearestCurvedLuxel(size_t grid, const glm::vec3& point, const glm::vec3& dir, float& distance2) const;
    static std::pair<uint32_t, uint64_t> curvedGridCellKey(size_t grid, int64_t x, int64_t y, int64_t z);

    const Scene* scene_;
    const LightmapLayout* layout_;
    std::vector<RadiosityPatch> patches_;
    // Per grid (a map's pieces are most of the patches' size): the pieces' corners (3 per piece), their
    // normals (none for planar grids: the plane's), and per piece the patch's area up to and including it,
    // over its area.
    std::vector<std::vector<glm::vec3>> gridPieceCorners_, gridPieceNormals_;
    // Curved grids keep no corners: a piece is a quarter-quad triangle of the luxel lattice, rebuilt
    // from the grid's positions by its code (curvedPiece, radiosity_patches.cpp).
    std::vector<std::vector<uint32_t>> gridPieceCodes_;
    std::vector<std::vector<float>> gridPieceCdf_;
    std::vector<uint32_t> memberBlocks_; // per patch: its blocks (indices within its grid)
    std::vector<GridBlocks> blocks_;
    std::vector<std::vector<float>> luxelArea_;
    std::vector<std::vector<uint8_t>> buried_; // per grid, per luxel: free, lifted or buried
    std::vector<int32_t> gridOfSurface_;

    // Locator: planar grids by the hit triangle (through the cells, side cellSize_, their bounds overlap);
    // luxels of patch grids by grid and by a cell of that grid's luxel spacing (curvedGridCells_), and the
    // patch grids by the coarse cells (side kCurvedGridCell) their luxels reach, for a hit that names no
    // grid.
    float cellSize_ = 64.0f;
    static constexpr float kCurvedGridCell = 256.0f;
    bool curvedReceivers_ = false; // some patch grid occludes, so rays can land on it
    // What the coplanar search reads of a planar grid, packed (the hot path of brush-face hits).
    struct PlanarRecord {
        glm::vec3 normal{0.0f}; // the grid's plane normal
        float dist = 0.0f;      // plane: dot(normal, p) = dist
        glm::vec2 origin{0.0f}; // luxel (0, 0)'s centre in the projected axes
        float inverseSampleSize = 1.0f;
        uint8_t sAxis = 0, tAxis = 1;
        int32_t width = 0, height = 0;
        uint32_t grid = 0;
        int32_t cellLo[3] = {0, 0, 0}, cellHi[3] = {0, 0, 0}; // the locator cells it was registered in
    };
    std::vector<PlanarRecord> planarRecords_;
    // Built from the cells: per occluder triangle (scene.opaque), the planar records that a hit on it can
    // match (registered in a cell the triangle reaches, parallel to it, its plane within reach), ascending:
    // a hit goes straight from its triangle to its few candidates (triangleRecords_[start[t], start[t + 1])).
    std::vector<uint32_t> triangleRecordStart_, triangleRecords_;
    // Only while building: records by the cells (side cellSize_) their bounds overlap.
    std::unordered_map<uint64_t, std::vector<uint32_t>> planarCells_; // indices into planarRecords_
    // One set of cells for all patch grids would take the coarsest grid's spacing (up to 1024 units) and, on
    // maps with many patches, hold thousands of luxels each.
    std::vector<float> curvedGridCellSize_; // per grid: its largest luxel spacing; 0 for grids not curved
    struct GridCellHash {
        size_t operator()(const std::pair<uint32_t, uint64_t>& key) const;
    };
    std::unordered_map<std::pair<uint32_t, uint64_t>, std::vector<uint32_t>, GridCellHash>
        curvedGridCells_;                                                   // (grid, cell) → luxels
    std::unordered_map<uint64_t, std::vector<uint32_t>> curvedGridsByCell_; // coarse cell → grids, ascending
};

} // namespace q3l
