#include "q3light/radiosity_patches.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <initializer_list>
#include <limits>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <tbb/parallel_for.h>

#include "bsp/vec_math.h"
#include "q3light/direct.h"
#include "q3light/hash_grid.h"
#include "q3light/sampling.h"

namespace q3l {

namespace {

float cross2(glm::vec2 a, glm::vec2 b) {
    return a.x * b.y - a.y * b.x;
}

float maxAbs(const glm::vec3& p) {
    return std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)});
}

// Distance from a surface within which a hit still counts as on it: float rounding grows with the
// coordinates (an ulp is 1/128 unit at 65536).
float planeTolerance(const glm::vec3& p) {
    return 1.0f + 2e-5f * maxAbs(p);
}

// The two world axes a projection along `axis` keeps, as (s, t) (the allocator's convention).
std::array<int, 2> projectedAxes(int axis) {
    if (axis == 0) return {1, 2};
    if (axis == 1) return {0, 2};
    return {0, 1};
}

// A convex polygon on the stack (the clipping runs per luxel of every surface: no allocations). Each clip
// adds at most one corner: a triangle clipped to a block has at most 7, that clipped to a luxel 11.
class Polygon2 {
  public:
    static constexpr size_t kCapacity = 24;
    Polygon2() = default;
    Polygon2(std::initializer_list<glm::vec2> corners) {
        for (const glm::vec2& c : corners)
            push_back(c);
    }
    void push_back(const glm::vec2& corner) {
        if (count_ < kCapacity) corners_[count_++] = corner;
    }
    size_t size() const { return count_; }
    const glm::vec2& operator[](size_t k) const { return corners_[k]; }
    const glm::vec2* begin() const { return corners_.data(); }
    const glm::vec2* end() const { return corners_.data() + count_; }

  private:
    std::array<glm::vec2, kCapacity> corners_;
    size_t count_ = 0;
};

// Clips a convex 2D polygon to lo <= p[axis] (sign +1) or p[axis] <= hi (sign −1).
Polygon2 clipPolygon(const Polygon2& polygon, int axis, float bound, float sign) {
    Polygon2 out;
    for (size_t k = 0; k < polygon.size(); ++k) {
        const glm::vec2 a = polygon[k], b = polygon[(k + 1) % polygon.size()];
        const float da = sign * (a[axis] - bound), db = sign * (b[axis] - bound);
        if (da >= 0.0f) out.push_back(a);
        if ((da > 0.0f && db < 0.0f) || (da < 0.0f && db > 0.0f))
            out.push_back(a + (b - a) * (da / (da - db)));
    }
    return out;
}

float polygonArea(const Polygon2& polygon) {
    float twice = 0.0f;
    for (size_t k = 0; k < polygon.size(); ++k)
        twice += cross2(polygon[k], polygon[(k + 1) % polygon.size()]);
    return 0.5f * std::abs(twice);
}

Polygon2 clipToRectangle(Polygon2 polygon, float x0, float x1, float y0, float y1) {
    polygon = clipPolygon(polygon, 0, x0, 1.0f);
    polygon = clipPolygon(polygon, 0, x1, -1.0f);
    polygon = clipPolygon(polygon, 1, y0, 1.0f);
    return clipPolygon(polygon, 1, y1, -1.0f);
}

// Off the surface by a quarter of the tracer's start offset: above the float rounding of the point, so that
// grazing rays do not re-hit the surface, yet close enough not to skip the corners around.
glm::vec3 offSurface(const SurfaceSample& sample) {
    return sample.position + sample.normal * (0.25f * RayTracer::startOffset(sample.position));
}

// Luxel states for buried-luxel handling.
constexpr uint8_t kLuxelFree = 0, kLuxelLifted = 1, kLuxelBuried = 2;

// Points over a block's pieces: how many of a stratified set are buried decides its visible fraction.
constexpr int kVisibilityProbes = 32;

// One grid's patches, built independently of the others (ids local to the grid until merged).
struct GridBuild {
    GridBlocks blocks;
    std::vector<float> luxelArea;
    std::vector<uint8_t> state; // kLuxel*
    std::vector<RadiosityPatch> patches;
    std::vector<glm::vec3> corners, normals; // the pieces, compact (see PatchSet::gridPieceCorners_)
    std::vector<uint32_t> codes;             // a curved grid's pieces instead (curvedPiece)
    std::vector<float> cdf;
    std::vector<uint32_t> memberBlocks; // per patch (firstBlock, blockCount): the blocks it covers
    std::vector<std::vector<PatchPiece>> piecesOfBlock;
};

std::vector<int32_t> blockStarts(int luxels, int blockSize) {
    const int count = std::max(1, int(std::lround(double(luxels) / double(blockSize))));
    std::vector<int32_t> starts(size_t(count) + 1);
    for (int b = 0; b <= count; ++b)
        starts[size_t(b)] = int32_t(int64_t(b) * luxels / count);
    return starts;
}

void makeBlocks(GridBuild& build, const LuxelGrid& grid, int blockSize) {
    GridBlocks& blocks = build.blocks;
    blocks.startX = blockStarts(grid.width, blockSize);
    blocks.startY = blockStarts(grid.height, blockSize);
    blocks.blocksX = int(blocks.startX.size()) - 1;
    blocks.blocksY = int(blocks.startY.size()) - 1;
    for (int b = 0; b < blocks.blocksX; ++b)
        blocks.centreX.push_back(0.5f * float(blocks.startX[size_t(b)] + blocks.startX[size_t(b) + 1] - 1));
    for (int b = 0; b < blocks.blocksY; ++b)
        blocks.centreY.push_back(0.5f * float(blocks.startY[size_t(b)] + blocks.startY[size_t(b) + 1] - 1));
    build.piecesOfBlock.resize(size_t(blocks.blocksX) * size_t(blocks.blocksY));
}

void buildProjected(GridBuild& build, const bsp::Bsp& bsp, const LuxelGrid& grid) {
    const bsp::Surface& surface = bsp.surfaces[size_t(grid.surface)];
    const bool planar = surface.surfaceType == bsp::SurfacePlanar;
    const GridBlocks& blocks = build.blocks;
    if (grid.vertexLuxel.size() != size_t(surface.numVerts)) return;
    const bsp::DrawVert* vertices = &bsp.drawVerts[size_t(surface.firstVert)];

    std::vector<std::array<int32_t, 3>> triangles;
    for (int k = 0; k + 2 < surface.numIndexes; k += 3) {
        const int32_t* index = &bsp.drawIndexes[size_t(surface.firstIndex + k)];
        triangles.push_back({index[0], index[1], index[2]});
    }
    if (triangles.empty())
        for (int k = 1; k + 1 < surface.numVerts; ++k)
            triangles.push_back({0, k, k + 1});

    constexpr float kUnbounded = 1e30f;
    auto luxelEdge = [](int first, int count, int luxels, bool low) {
        // The footprint boundary before luxel `first` (low) or after luxel first + count − 1; the grid's
        // outer boundaries reach to infinity.
        if (low) return first == 0 ? -kUnbounded : float(first) - 0.5f;
        return first + count >= luxels ? kUnbounded : float(first + count) - 0.5f;
    };
    for (const auto& t : triangles) {
        if (std::min({t[0], t[1], t[2]}) < 0 || std::max({t[0], t[1], t[2]}) >= surface.numVerts) continue;
        const glm::vec3 A = bsp::toVec3(vertices[t[0]].xyz), B = bsp::toVec3(vertices[t[1]].xyz),
                        C = bsp::toVec3(vertices[t[2]].xyz);
        const glm::vec2 a = grid.vertexLuxel[size_t(t[0])], b = grid.vertexLuxel[size_t(t[1])],
                        c = grid.vertexLuxel[size_t(t[2])];
        const float area2 = cross2(b - a, c - a);
        const glm::vec3 cross3 = glm::cross(B - A, C - A);
        const float length3 = glm::length(cross3);
        // Edge-on to the projection or degenerate: the grid cannot map it, so it holds no area.
        if (!(std::abs(area2) > 1e-9f) || !(length3 > 1e-9f) || !std::isfinite(length3)) continue;
        glm::vec3 normal = planar ? grid.planeNormal : -cross3 / length3; // BSP front faces wind clockwise
        if (!planar) {
            const glm::vec3 reference = bsp::toVec3(vertices[t[0]].normal) +
                                        bsp::toVec3(vertices[t[1]].normal) +
                                        bsp::toVec3(vertices[t[2]].normal);
            if (glm::dot(normal, reference) < 0.0f) normal = -normal;
        }
        const float toWorld = length3 / std::abs(area2); // 3D area per projected area
        const glm::vec2 lo = glm::min(a, glm::min(b, c)), hi = glm::max(a, glm::max(b, c));
        auto luxelOf = [](float x, int luxels) {
            return std::clamp(int(std::floor(x + 0.5f)), 0, luxels - 1);
        };
        const int bx0 = blocks.blockOfX(luxelOf(lo.x, grid.width)),
                  bx1 = blocks.blockOfX(luxelOf(hi.x, grid.width));
        const int by0 = blocks.blockOfY(luxelOf(lo.y, grid.height)),
                  by1 = blocks.blockOfY(luxelOf(hi.y, grid.height));
        for (int by = by0; by <= by1; ++by)
            for (int bx = bx0; bx <= bx1; ++bx) {
                const int x0 = blocks.startX[size_t(bx)], x1 = blocks.startX[size_t(bx) + 1];
                const int y0 = blocks.startY[size_t(by)], y1 = blocks.startY[size_t(by) + 1];
                const Polygon2 polygon = clipToRectangle({a, b, c}, luxelEdge(x0, x1 - x0, grid.width, true),
                                                         luxelEdge(x0, x1 - x0, grid.width, false),
                                                         luxelEdge(y0, y1 - y0, grid.height, true),
                                                         luxelEdge(y0, y1 - y0, grid.height, false));
                if (polygon.size() < 3) continue;
                // Each luxel's share: the piece clipped to its footprint.
                for (int j = std::max(y0, luxelOf(lo.y, grid.height));
                     j <= std::min(y1 - 1, luxelOf(hi.y, grid.height)); ++j)
                    for (int i = std::max(x0, luxelOf(lo.x, grid.width));
                         i <= std::min(x1 - 1, luxelOf(hi.x, grid.width)); ++i) {
                        const Polygon2 part = clipToRectangle(
                            polygon, luxelEdge(i, 1, grid.width, true), luxelEdge(i, 1, grid.width, false),
                            luxelEdge(j, 1, grid.height, true), luxelEdge(j, 1, grid.height, false));
                        if (part.size() >= 3)
                            build.luxelArea[grid.index(i, j)] += polygonArea(part) * toWorld;
                    }
                // Back onto the triangle itself through the barycentric coordinates in the projection.
                std::vector<glm::vec3> world;
                world.reserve(polygon.size());
                for (const glm::vec2& q : polygon) {
                    const float wa = cross2(b - q, c - q) / area2, wb = cross2(c - q, a - q) / area2;
                    world.push_back(A * wa + B * wb + C * (1.0f - wa - wb));
                }
                for (size_t k = 1; k + 1 < world.size(); ++k) {
                    PatchPiece piece{world[0], world[k], world[k + 1], normal, 0.0f};
                    piece.area = 0.5f * glm::length(glm::cross(piece.b - piece.a, piece.c - piece.a));
                    if (piece.area > 0.0f && std::isfinite(piece.area))
                        build.piecesOfBlock[blocks.index(bx, by)].push_back(piece);
                }
            }
    }
}

// A curved grid's pieces: each luxel owns the quarter of each lattice quad next to it, two triangles from
// the luxel to the midpoints of the quad's edges and its centre. A piece's code packs the quad (i0, j0),
// the corner luxel (ci, cj) = (i0 + bit 1, j0 + bit 2), the triangle (bit 0) and whether its normal is
// the corners' cross product turned around (bit 3), so that the pieces need not be stored.
constexpr uint32_t kCurvedCodeShift = 4;
// The code of a piece whose normal is not turned (bit 3 clear).
uint32_t curvedCode(const LuxelGrid& grid, int i0, int j0, int ci, int cj, int triangle) {
    return uint32_t(grid.index(i0, j0)) << kCurvedCodeShift | uint32_t(cj - j0) << 2 |
           uint32_t(ci - i0) << 1 | uint32_t(triangle);
}

// The piece with `code`: its corners, its normal (the corners' cross product, unit, turned where the code
// says; zero for a degenerate piece) and its area.
PatchPiece curvedPiece(const LuxelGrid& grid, uint32_t code) {
    auto at = [&](int i, int j) { return grid.position[grid.index(i, j)]; };
    const size_t quad = code >> kCurvedCodeShift;
    const int i0 = int(quad % size_t(grid.width)), j0 = int(quad / size_t(grid.width));
    const int ci = i0 + int(code >> 1 & 1u), cj = j0 + int(code >> 2 & 1u);
    const glm::vec3 centre = (at(i0, j0) + at(i0 + 1, j0) + at(i0, j0 + 1) + at(i0 + 1, j0 + 1)) * 0.25f;
    const int oi = ci == i0 ? i0 + 1 : i0, oj = cj == j0 ? j0 + 1 : j0;
    PatchPiece piece;
    piece.a = at(ci, cj);
    if ((code & 1u) == 0) {
        piece.b = (piece.a + at(oi, cj)) * 0.5f;
        piece.c = centre;
    } else {
        piece.b = centre;
        piece.c = (piece.a + at(ci, oj)) * 0.5f;
    }
    const glm::vec3 cross = glm::cross(piece.b - piece.a, piece.c - piece.a);
    const float length = glm::length(cross);
    if (length > 0.0f) piece.normal = (code & 8u) ? -(cross / length) : cross / length;
    piece.area = 0.5f * length;
    piece.code = code;
    return piece;
}

void buildCurved(GridBuild& build, const LuxelGrid& grid) {
    const GridBlocks& blocks = build.blocks;
    for (int j0 = 0; j0 + 1 < grid.height; ++j0)
        for (int i0 = 0; i0 + 1 < grid.width; ++i0)
            for (int cj = j0; cj <= j0 + 1; ++cj)
                for (int ci = i0; ci <= i0 + 1; ++ci)
                    for (int triangle = 0; triangle < 2; ++triangle) {
                        PatchPiece piece = curvedPiece(grid, curvedCode(grid, i0, j0, ci, cj, triangle));
                        // 0.5 × 1e-9: the same test of the cross product's length as before it was halved.
                        if (!(piece.area > 0.5e-9f) || !std::isfinite(piece.area)) continue;
                        const size_t luxel = grid.index(ci, cj);
                        if (glm::dot(piece.normal, grid.normal[luxel]) < 0.0f) {
                            piece.normal = -piece.normal;
                            piece.code |= 8u;
                        }
                        build.piecesOfBlock[blocks.index(blocks.blockOfX(ci), blocks.blockOfY(cj))].push_back(
                            piece);
                        build.luxelArea[luxel] += piece.area;
                    }
}

// Each block's visible area: all of it, or where some luxel is buried, the fraction of probe points
// that are not buried (a floor running under a block, a ceiling over a slot).
struct BlockVisibility {
    std::vector<double> visible;                  // map units²
    std::vector<uint8_t> partlyBuried, nearSolid; // per block
    double largest = 0.0;                         // the largest visible area
};

BlockVisibility blockVisibility(const GridBuild& build, const Scene& scene, const LuxelGrid& grid,
                                int gridIndex) {
    const GridBlocks& blocks = build.blocks;
    const size_t blockCount = size_t(blocks.blocksX) * size_t(blocks.blocksY);
    auto luxelRange = [&](size_t block) {
        const int bx = int(block % size_t(blocks.blocksX)), by = int(block / size_t(blocks.blocksX));
        return std::array<int, 4>{blocks.startX[size_t(bx)], blocks.startX[size_t(bx) + 1],
                                  blocks.startY[size_t(by)], blocks.startY[size_t(by) + 1]};
    };
    BlockVisibility out;
    out.visible.assign(blockCount, 0.0);
    out.partlyBuried.assign(blockCount, 0);
    out.nearSolid.assign(blockCount, 0);
    for (size_t b = 0; b < blockCount; ++b) {
        const std::vector<PatchPiece>& list = build.piecesOfBlock[b];
        double area = 0.0;
        for (const PatchPiece& piece : list)
            area += piece.area;
        if (!(area > 0.0) || !std::isfinite(area)) continue;
        const auto [x0, x1, y0, y1] = luxelRange(b);
        bool anyBuried = false;
        for (int j = y0; j < y1; ++j)
            for (int i = x0; i < x1; ++i) {
                const uint8_t state = build.state[grid.index(i, j)];
                out.nearSolid[b] = out.nearSolid[b] || state != kLuxelFree;
                anyBuried = anyBuried || state == kLuxelBuried;
            }
        double fraction = 1.0;
        if (anyBuried) {
            const sampling::RayStream stream(sampling::hashCombine(uint64_t(gridIndex), b));
            bsp::LeafCursor cursor(*scene.bsp);
            int free = 0;
            for (int m = 0; m < kVisibilityProbes; ++m) {
                const glm::vec2 u = stream.position(uint32_t(m));
                const double target = u.x * area;
                double cumulative = 0.0;
                size_t k = 0;
                while (k + 1 < list.size() && cumulative + list[k].area < target)
                    cumulative += list[k++].area;
                const float x = float(std::clamp((target - cumulative) / double(list[k].area), 0.0, 1.0));
                const glm::vec3 point = sampling::trianglePoint(list[k].a, list[k].b, list[k].c, {x, u.y});
                // Buried where the direct pass's lift leaves it in solid: nothing sees it, no ray leaves it.
                free += liftOutOfSolid(cursor, point, list[k].normal).buried ? 0 : 1;
            }
            fraction = double(free) / kVisibilityProbes;
            out.partlyBuried[b] = free < kVisibilityProbes;
        }
        out.visible[b] = area * fraction;
        out.largest = std::max(out.largest, out.visible[b]);
    }
    return out;
}

// A block holding under a quarter of the grid's largest (a sliver at the surface's edge, a corner
// under a brush) joins its largest neighbour: tiny patches would catch a few rays each, and speckle.
// The blocks of each patch, listed at the block that owns them (empty for the others).
std::vector<std::vector<uint32_t>> mergeSmallBlocks(const GridBlocks& blocks,
                                                    const std::vector<double>& visible, double largest) {
    const size_t blockCount = visible.size();
    std::vector<size_t> owner(blockCount);
    for (size_t b = 0; b < blockCount; ++b) {
        owner[b] = b;
        if (!(visible[b] > 0.0) || visible[b] >= 0.25 * largest) continue;
        const int bx = int(b % size_t(blocks.blocksX)), by = int(b / size_t(blocks.blocksX));
        double best = visible[b];
        for (const auto& [dx, dy] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
            const int x = bx + dx, y = by + dy;
            if (x < 0 || y < 0 || x >= blocks.blocksX || y >= blocks.blocksY) continue;
            const size_t n = blocks.index(x, y);
            if (visible[n] > best) { // strictly larger: the chains end
                best = visible[n];
                owner[b] = n;
            }
        }
    }
    auto root = [&](size_t b) {
        while (owner[b] != b)
            b = owner[b];
        return b;
    };
    std::vector<std::vector<uint32_t>> members(blockCount);
    for (size_t b = 0; b < blockCount; ++b)
        if (visible[b] > 0.0) members[root(b)].push_back(uint32_t(b));
    return members;
}

// The patches of one grid from its blocks' pieces, `members[b]` the blocks of the patch owned by b.
void appendPatches(GridBuild& build, const Scene& scene, const LuxelGrid& grid, int gridIndex, bool receives,
                   const BlockVisibility& visibility, const std::vector<std::vector<uint32_t>>& members) {
    GridBlocks& blocks = build.blocks;
    const size_t blockCount = members.size();
    size_t pieceCount = 0, patchCount = 0;
    for (size_t b = 0; b < blockCount; ++b) {
        patchCount += members[b].empty() ? 0 : 1;
        for (uint32_t m : members[b])
            pieceCount += build.piecesOfBlock[m].size();
    }
    // The pieces go compact straight away (a map's pieces are most of the patches' size): corners only, and
    // no normals for planar grids (the plane's).
    const int type = scene.bsp->surfaces[size_t(grid.surface)].surfaceType;
    const bool planar = type == bsp::SurfacePlanar, curved = type == bsp::SurfacePatch;
    if (curved)
        build.codes.reserve(pieceCount);
    else
        build.corners.reserve(3 * pieceCount);
    if (!planar && !curved) build.normals.reserve(pieceCount);
    build.cdf.reserve(pieceCount);
    build.patches.reserve(patchCount);
    for (size_t b = 0; b < blockCount; ++b) {
        if (members[b].empty()) continue;
        RadiosityPatch patch;
        patch.grid = gridIndex;
        patch.surface = grid.surface;
        double area = 0.0, pieces = 0.0;
        glm::dvec3 centroid(0.0), normal(0.0);
        patch.firstPiece = uint32_t(build.cdf.size());
        patch.firstBlock = uint32_t(build.memberBlocks.size());
        const size_t firstPiece = build.cdf.size();
        glm::vec3 firstNormal(0.0f);
        for (uint32_t m : members[b]) {
            patch.partlyBuried = patch.partlyBuried || visibility.partlyBuried[m];
            patch.nearSolid = patch.nearSolid || visibility.nearSolid[m];
            area += visibility.visible[m];
            const std::vector<PatchPiece>& list = build.piecesOfBlock[m];
            for (size_t k = 0; k < list.size(); ++k) {
                pieces += list[k].area;
                centroid += glm::dvec3(list[k].a + list[k].b + list[k].c) * (double(list[k].area) / 3.0);
                normal += glm::dvec3(list[k].normal) * double(list[k].area);
            }
            build.memberBlocks.push_back(m);
            blocks.patchOfBlock[m] = int32_t(build.patches.size());
        }
        double cumulative = 0.0;
        for (uint32_t m : members[b])
            for (const PatchPiece& piece : build.piecesOfBlock[m]) {
                if (build.cdf.size() == firstPiece) firstNormal = piece.normal;
                if (curved) {
                    build.codes.push_back(piece.code);
                } else {
                    build.corners.insert(build.corners.end(), {piece.a, piece.b, piece.c});
                    if (!planar) build.normals.push_back(piece.normal);
                }
                cumulative += piece.area;
                build.cdf.push_back(float(cumulative / pieces));
            }
        build.cdf.back() = 1.0f;
        patch.pieceCount = uint32_t(build.cdf.size() - firstPiece);
        patch.blockCount = uint32_t(members[b].size());
        patch.area = area;
        patch.centre = glm::vec3(centroid / pieces);
        const double normalLength = glm::length(normal);
        patch.normal = normalLength > 0.0 ? glm::vec3(normal / normalLength) : firstNormal;
        patch.receives = receives;
        build.patches.push_back(patch);
    }
}

// The grid's patches: its blocks' visible areas, the small ones merged into neighbours, then the patches.
void addPatches(GridBuild& build, const Scene& scene, const LuxelGrid& grid, int gridIndex, bool receives) {
    GridBlocks& blocks = build.blocks;
    blocks.patchOfBlock.assign(size_t(blocks.blocksX) * size_t(blocks.blocksY), -1);
    const BlockVisibility visibility = blockVisibility(build, scene, grid, gridIndex);
    const std::vector<std::vector<uint32_t>> members =
        mergeSmallBlocks(blocks, visibility.visible, visibility.largest);
    appendPatches(build, scene, grid, gridIndex, receives, visibility, members);
    build.piecesOfBlock = {};
}

} // namespace

PatchSet::PatchSet(const Scene& scene, const LightmapLayout& layout, const PatchOptions& options)
    : scene_(&scene), layout_(&layout) {
    const bsp::Bsp& bsp = *scene.bsp;
    gridOfSurface_.assign(bsp.surfaces.size(), -1);
    // Rays land only on what the tracer can hit: the opaque occluders' surfaces.
    std::vector<uint8_t> occludes(bsp.surfaces.size(), 0);
    for (int32_t s : scene.opaque.triangleSurface)
        if (s >= 0 && size_t(s) < occludes.size()) occludes[size_t(s)] = 1;

    // Each grid on its own (in parallel), then merged in grid order: the same ids for any thread count.
    std::vector<GridBuild> builds(layout.grids.size());
    tbb::parallel_for(size_t(0), layout.grids.size(), [&](size_t g) {
        const LuxelGrid& grid = layout.grids[g];
        if (grid.surface < 0 || size_t(grid.surface) >= bsp.surfaces.size()) return;
        GridBuild& build = builds[g];
        const size_t luxels = size_t(grid.width) * size_t(grid.height);
        build.luxelArea.assign(luxels, 0.0f);
        build.state.assign(luxels, kLuxelFree);
        bsp::LeafCursor cursor(bsp);
        for (size_t k = 0; k < luxels && k < grid.position.size(); ++k) {
            // As the direct pass lifts its sample points: buried where even lifting leaves it in solid.
            const SolidLift lift = liftOutOfSolid(cursor, grid.position[k], grid.normal[k]);
            if (lift.buried)
                build.state[k] = kLuxelBuried;
            else if (lift.moved)
                build.state[k] = kLuxelLifted;
        }
        const SurfaceMaterial& material = scene.materials[size_t(grid.surface)];
        float size = options.patchSize;
        if (material.shader && material.shader->lightSubdivide && *material.shader->lightSubdivide > 0.0f)
            size = std::min(size, *material.shader->lightSubdivide);
        const double luxelsPerPatch =
            std::isfinite(size) && grid.sampleSize > 0.0f ? size / grid.sampleSize : 1.0;
        const int blockSize =
            int(std::clamp(std::round(luxelsPerPatch), 1.0, double(std::max({grid.width, grid.height, 1}))));
        makeBlocks(build, grid, blockSize);
        const bool curved = bsp.surfaces[size_t(grid.surface)].surfaceType == bsp::SurfacePatch;
        if (curved)
            buildCurved(build, grid);
        else
            buildProjected(build, bsp, grid);
        addPatches(build, scene, grid, int(g), occludes[size_t(grid.surface)] != 0);
    });

    blocks_.resize(layout.grids.size());
    luxelArea_.resize(layout.grids.size());
    buried_.resize(layout.grids.size());
    // Exact sizes, and each grid's build released once merged: the merged arrays never coexist with all
    // the builds, nor grow by doubling (the peak memory of a map's bounce was twice the patches' size).
    size_t patchTotal = 0, memberTotal = 0;
    for (const GridBuild& build : builds) {
        patchTotal += build.patches.size();
        memberTotal += build.memberBlocks.size();
    }
    patches_.reserve(patchTotal);
    memberBlocks_.reserve(memberTotal);
    gridPieceCorners_.resize(layout.grids.size());
    gridPieceNormals_.resize(layout.grids.size());
    gridPieceCodes_.resize(layout.grids.size());
    gridPieceCdf_.resize(layout.grids.size());
    for (size_t g = 0; g < layout.grids.size(); ++g) {
        GridBuild& build = builds[g];
        const int32_t firstPatch = int32_t(patches_.size());
        if (layout.grids[g].surface >= 0 && size_t(layout.grids[g].surface) < bsp.surfaces.size())
            gridOfSurface_[size_t(layout.grids[g].surface)] = int32_t(g);
        const uint32_t firstMember = uint32_t(memberBlocks_.size());
        for (RadiosityPatch& patch : build.patches) {
            patch.firstBlock += firstMember;
            patches_.push_back(patch);
        }
        memberBlocks_.insert(memberBlocks_.end(), build.memberBlocks.begin(), build.memberBlocks.end());
        gridPieceCorners_[g] = std::move(build.corners);
        gridPieceNormals_[g] = std::move(build.normals);
        gridPieceCodes_[g] = std::move(build.codes);
        gridPieceCdf_[g] = std::move(build.cdf);
        GridBlocks& blocks = build.blocks;
        for (int32_t& p : blocks.patchOfBlock)
            if (p >= 0) p += firstPatch;
        // Nearest patch of each block: breadth-first from the blocks with a patch, in index order.
        blocks.nearestPatch = blocks.patchOfBlock;
        std::deque<int> queue;
        for (size_t b = 0; b < blocks.nearestPatch.size(); ++b)
            if (blocks.nearestPatch[b] >= 0) queue.push_back(int(b));
        while (!queue.empty()) {
            const int b = queue.front();
            queue.pop_front();
            const int bx = b % blocks.blocksX, by = b / blocks.blocksX;
            for (const auto& [dx, dy] :
                 {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
                const int x = bx + dx, y = by + dy;
                if (x < 0 || y < 0 || x >= blocks.blocksX || y >= blocks.blocksY) continue;
                int32_t& n = blocks.nearestPatch[blocks.index(x, y)];
                if (n >= 0) continue;
                n = blocks.nearestPatch[size_t(b)];
                queue.push_back(int(blocks.index(x, y)));
            }
        }
        blocks_[g] = std::move(blocks);
        luxelArea_[g] = std::move(build.luxelArea);
        buried_[g] = std::move(build.state);
        build = GridBuild{};
    }
    buildLocator();
}

namespace {

template <typename T> size_t vectorBytes(const std::vector<T>& v) {
    return v.capacity() * sizeof(T);
}

// An unordered_map of vectors: its buckets, its nodes (key, value, next pointer) and the vectors' arrays.
template <typename Map> size_t cellMapBytes(const Map& map) {
    size_t bytes = map.bucket_count() * sizeof(void*) + map.size() * (sizeof(typename Map::value_type) + 8);
    for (const auto& [key, list] : map)
        bytes += vectorBytes(list);
    return bytes;
}

} // namespace

PatchMemory PatchSet::memory() const {
    PatchMemory m;
    m.patchBytes = vectorBytes(patches_) + vectorBytes(gridPieceCorners_) + vectorBytes(gridPieceNormals_) +
                   vectorBytes(gridPieceCodes_) + vectorBytes(gridPieceCdf_) + vectorBytes(memberBlocks_) +
                   vectorBytes(gridOfSurface_) + vectorBytes(planarRecords_) +
                   vectorBytes(triangleRecordStart_) + vectorBytes(triangleRecords_) +
                   cellMapBytes(curvedGridsByCell_) + cellMapBytes(curvedGridCells_) +
                   vectorBytes(curvedGridCellSize_) + vectorBytes(blocks_) + vectorBytes(luxelArea_) +
                   vectorBytes(buried_);
    for (size_t g = 0; g < gridPieceCorners_.size(); ++g)
        m.patchBytes += vectorBytes(gridPieceCorners_[g]) + vectorBytes(gridPieceNormals_[g]) +
                        vectorBytes(gridPieceCodes_[g]) + vectorBytes(gridPieceCdf_[g]);
    for (const GridBlocks& b : blocks_)
        m.patchBytes += vectorBytes(b.startX) + vectorBytes(b.startY) + vectorBytes(b.patchOfBlock) +
                        vectorBytes(b.nearestPatch) + vectorBytes(b.centreX) + vectorBytes(b.centreY);
    for (size_t g = 0; g < luxelArea_.size(); ++g)
        m.luxelBytes += vectorBytes(luxelArea_[g]) + vectorBytes(buried_[g]);
    return m;
}

PatchPiece PatchSet::piece(size_t patch, uint32_t k) const {
    const RadiosityPatch& p = patches_[patch];
    const size_t i = size_t(p.firstPiece) + k;
    const LuxelGrid& grid = layout_->grids[size_t(p.grid)];
    const std::vector<uint32_t>& codes = gridPieceCodes_[size_t(p.grid)];
    if (!codes.empty()) {
        PatchPiece piece = curvedPiece(grid, codes[i]);
        piece.area = 0.0f;
        return piece;
    }
    const std::vector<glm::vec3>& corners = gridPieceCorners_[size_t(p.grid)];
    const std::vector<glm::vec3>& normals = gridPieceNormals_[size_t(p.grid)];
    return {corners[3 * i], corners[3 * i + 1], corners[3 * i + 2],
            normals.empty() ? grid.planeNormal : normals[i], 0.0f};
}

bool PatchSet::luxelBuried(size_t grid, size_t luxel) const {
    return luxel < buried_[grid].size() && buried_[grid][luxel] == kLuxelBuried;
}

int PatchSet::gridOfSurface(int surface) const {
    return surface >= 0 && size_t(surface) < gridOfSurface_.size() ? gridOfSurface_[size_t(surface)] : -1;
}

void PatchSet::buildLocator() {
    const bsp::Bsp& bsp = *scene_->bsp;
    // Ray origins that start inside a brush (a face running into a wall) must be lifted out of it: the
    // luxels said so for most; the pieces' centroids catch footprints that reach under a brush.
    tbb::parallel_for(size_t(0), patches_.size(), [&](size_t p) {
        RadiosityPatch& patch = patches_[p];
        bsp::LeafCursor cursor(bsp);
        for (uint32_t k = 0; k < patch.pieceCount; ++k) {
            if (patch.nearSolid) break;
            const PatchPiece piece = this->piece(p, k);
            const glm::vec3 centroid = (piece.a + piece.b + piece.c) / 3.0f;
            patch.nearSolid = cursor.insideSolidBrush(centroid + piece.normal * kSampleOffset);
        }
    });

    // The surface type of a grid the locator covers (one with patches), -1 for the others.
    auto locatedType = [&](size_t g) {
        const LuxelGrid& grid = layout_->grids[g];
        if (grid.surface < 0 || blocks_[g].empty()) return -1;
        return int(bsp.surfaces[size_t(grid.surface)].surfaceType);
    };
    curvedGridCellSize_.assign(layout_->grids.size(), 0.0f);
    for (size_t g = 0; g < layout_->grids.size(); ++g) {
        if (locatedType(g) != bsp::SurfacePatch) continue;
        const LuxelGrid& grid = layout_->grids[g];
        float spacing = 1.0f;
        for (int j = 0; j < grid.height; ++j)
            for (int i = 0; i < grid.width; ++i) {
                const glm::vec3 p = grid.position[grid.index(i, j)];
                if (i + 1 < grid.width)
                    spacing = std::max(spacing, glm::length(grid.position[grid.index(i + 1, j)] - p));
                if (j + 1 < grid.height)
                    spacing = std::max(spacing, glm::length(grid.position[grid.index(i, j + 1)] - p));
            }
        const float cell = std::min(spacing, 1024.0f);
        curvedGridCellSize_[g] = cell;
        glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
        for (int j = 0; j < grid.height; ++j)
            for (int i = 0; i < grid.width; ++i) {
                const glm::vec3 p = grid.position[grid.index(i, j)];
                lo = glm::min(lo, p);
                hi = glm::max(hi, p);
                curvedGridCells_[curvedGridCellKey(g, gridCell(p.x, cell), gridCell(p.y, cell),
                                                   gridCell(p.z, cell))]
                    .push_back(uint32_t(grid.index(i, j)));
            }
        // The grid in every coarse cell its luxels reach (their search radius, a cell, around its bounds).
        lo -= glm::vec3(cell);
        hi += glm::vec3(cell);
        for (int64_t z = gridCell(lo.z, kCurvedGridCell); z <= gridCell(hi.z, kCurvedGridCell); ++z)
            for (int64_t y = gridCell(lo.y, kCurvedGridCell); y <= gridCell(hi.y, kCurvedGridCell); ++y)
                for (int64_t x = gridCell(lo.x, kCurvedGridCell); x <= gridCell(hi.x, kCurvedGridCell); ++x)
                    curvedGridsByCell_[gridCellKey(x, y, z)].push_back(uint32_t(g));
    }

    for (size_t g = 0; g < layout_->grids.size(); ++g) {
        const LuxelGrid& grid = layout_->grids[g];
        const GridBlocks& blocks = blocks_[g];
        const int type = locatedType(g);
        if (type == bsp::SurfacePatch) {
            // Rays land on patch meshes only where they occlude (-patchshadows).
            curvedReceivers_ = curvedReceivers_ || patches_[size_t(blocks.nearestPatch[0])].receives;
        } else if (type == bsp::SurfacePlanar) {
            glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
            for (int32_t p : blocks.patchOfBlock) {
                if (p < 0) continue;
                for (uint32_t k = 0; k < patches_[size_t(p)].pieceCount; ++k) {
                    const PatchPiece piece = this->piece(size_t(p), k);
                    for (const glm::vec3& v : {piece.a, piece.b, piece.c}) {
                        lo = glm::min(lo, v);
                        hi = glm::max(hi, v);
                    }
                }
            }
            PlanarRecord record;
            record.normal = grid.planeNormal;
            record.dist = glm::dot(grid.planeNormal, grid.worldOrigin);
            const auto [sAxis, tAxis] = projectedAxes(grid.projectionAxis);
            record.sAxis = uint8_t(sAxis);
            record.tAxis = uint8_t(tAxis);
            record.origin = glm::vec2(grid.worldOrigin[sAxis], grid.worldOrigin[tAxis]);
            record.inverseSampleSize = 1.0f / grid.sampleSize;
            record.width = grid.width;
            record.height = grid.height;
            record.grid = uint32_t(g);
            const uint32_t recordIndex = uint32_t(planarRecords_.size());
            planarRecords_.push_back(record);
            const glm::vec3 margin(planeTolerance(glm::max(glm::abs(lo), glm::abs(hi))) + 1.0f);
            lo -= margin;
            hi += margin;
            const int64_t x0 = gridCell(lo.x, cellSize_), x1 = gridCell(hi.x, cellSize_);
            const int64_t y0 = gridCell(lo.y, cellSize_), y1 = gridCell(hi.y, cellSize_);
            const int64_t z0 = gridCell(lo.z, cellSize_), z1 = gridCell(hi.z, cellSize_);
            planarRecords_.back().cellLo[0] = int32_t(x0);
            planarRecords_.back().cellLo[1] = int32_t(y0);
            planarRecords_.back().cellLo[2] = int32_t(z0);
            planarRecords_.back().cellHi[0] = int32_t(x1);
            planarRecords_.back().cellHi[1] = int32_t(y1);
            planarRecords_.back().cellHi[2] = int32_t(z1);
            for (int64_t z = z0; z <= z1; ++z)
                for (int64_t y = y0; y <= y1; ++y)
                    for (int64_t x = x0; x <= x1; ++x)
                        planarCells_[gridCellKey(x, y, z)].push_back(recordIndex);
        }
    }
    buildTriangleRecords();
    planarCells_ = {};
}

void PatchSet::buildTriangleRecords() {
    const OccluderMesh& mesh = scene_->opaque;
    const size_t triangles = mesh.triangleCount();
    std::vector<std::vector<uint32_t>> candidates(triangles);
    tbb::parallel_for(size_t(0), triangles, [&](size_t t) {
        const glm::vec3 a = mesh.positions[mesh.indices[3 * t]], b = mesh.positions[mesh.indices[3 * t + 1]],
                        c = mesh.positions[mesh.indices[3 * t + 2]];
        // A hit point lies on the triangle up to float rounding: its bounds and a unit more.
        const glm::vec3 lo = glm::min(a, glm::min(b, c)) - 1.0f, hi = glm::max(a, glm::max(b, c)) + 1.0f;
        const int64_t x0 = gridCell(lo.x, cellSize_), x1 = gridCell(hi.x, cellSize_);
        const int64_t y0 = gridCell(lo.y, cellSize_), y1 = gridCell(hi.y, cellSize_);
        const int64_t z0 = gridCell(lo.z, cellSize_), z1 = gridCell(hi.z, cellSize_);
        const glm::vec3 cross = glm::cross(b - a, c - a);
        const float length = glm::length(cross);
        const glm::vec3 normal = length > 0.0f ? cross / length : glm::vec3(0.0f);
        const float reach = planeTolerance(glm::max(glm::abs(lo), glm::abs(hi))) + 1.0f;
        std::vector<uint32_t>& list = candidates[t];
        for (int64_t z = z0; z <= z1; ++z)
            for (int64_t y = y0; y <= y1; ++y)
                for (int64_t x = x0; x <= x1; ++x) {
                    const auto it = planarCells_.find(gridCellKey(x, y, z));
                    if (it == planarCells_.end()) continue;
                    for (uint32_t r : it->second) {
                        const PlanarRecord& record = planarRecords_[r];
                        // The query wants |n·face normal| >= 0.999 and the point within the plane's
                        // tolerance: keep every record that could pass (a looser bound on both).
                        if (length > 0.0f && std::abs(glm::dot(record.normal, normal)) < 0.998f) continue;
                        const float da = glm::dot(a, record.normal) - record.dist,
                                    db = glm::dot(b, record.normal) - record.dist,
                                    dc = glm::dot(c, record.normal) - record.dist;
                        if (std::min({da, db, dc}) > reach || std::max({da, db, dc}) < -reach) continue;
                        list.push_back(r);
                    }
                }
        std::sort(list.begin(), list.end());
        list.erase(std::unique(list.begin(), list.end()), list.end());
    });
    triangleRecordStart_.assign(triangles + 1, 0);
    size_t total = 0;
    for (size_t t = 0; t < triangles; ++t) {
        triangleRecordStart_[t] = uint32_t(total);
        total += candidates[t].size();
    }
    triangleRecordStart_[triangles] = uint32_t(total);
    triangleRecords_.reserve(total);
    for (std::vector<uint32_t>& list : candidates) {
        triangleRecords_.insert(triangleRecords_.end(), list.begin(), list.end());
        list = {};
    }
}

SurfaceSample PatchSet::samplePoint(size_t patch, glm::vec2 u, uint64_t retrySeed) const {
    const RadiosityPatch& p = patches_[patch];
    const float* cdf = gridPieceCdf_[size_t(p.grid)].data() + p.firstPiece;
    SurfaceSample sample;
    bsp::LeafCursor cursor(*scene_->bsp);
    for (uint64_t attempt = 0; attempt <= 16; ++attempt) {
        if (attempt >
            0) // a buried point: draw another, uniform over the whole patch, and keep the first unburied
            u = glm::vec2(float(sampling::unitFromHash(sampling::hashCombine(retrySeed, 2 * attempt))),
                          float(sampling::unitFromHash(sampling::hashCombine(retrySeed, 2 * attempt + 1))));
        const uint32_t k =
            std::min(uint32_t(std::upper_bound(cdf, cdf + p.pieceCount, u.x) - cdf), p.pieceCount - 1);
        const float lo = k > 0 ? cdf[k - 1] : 0.0f, hi = cdf[k];
        const float x = hi > lo ? std::clamp((u.x - lo) / (hi - lo), 0.0f, 1.0f) : 0.5f;
        const PatchPiece piece = this->piece(patch, k);
        sample = {sampling::trianglePoint(piece.a, piece.b, piece.c, {x, u.y}), piece.normal, std::nullopt};
        if (!p.partlyBuried) break;
        const SolidLift lift = liftOutOfSolid(cursor, sample.position, sample.normal);
        sample.rayOrigin = lift.moved ? lift.point : offSurface(sample);
        if (!lift.buried) break;
    }
    return sample;
}

SurfaceSample PatchSet::pulledInside(size_t patch, const SurfaceSample& sample) const {
    const glm::vec3 toCentre = patches_[patch].centre - sample.position;
    const float distance = glm::length(toCentre);
    const float pull = std::min(2.0f * RayTracer::startOffset(sample.position) + 0.02f, 0.5f * distance);
    if (!(distance > 0.0f)) return sample;
    return {sample.position + toCentre * (pull / distance), sample.normal, std::nullopt};
}

glm::vec3 PatchSet::rayOrigin(size_t patch, const SurfaceSample& sample) const {
    const glm::vec3 origin = offSurface(sample);
    if (!patches_[patch].nearSolid) return origin;
    // Out of a brush the way the direct pass lifts its sample points (the solid test needs some depth);
    // samplePoint lifted the points of a partly buried patch already.
    if (sample.rayOrigin) return *sample.rayOrigin;
    const SolidLift lift = liftOutOfSolid(*scene_, sample.position, sample.normal);
    return lift.moved ? lift.point : origin;
}

int PatchSet::patchAtLuxel(size_t g, int i, int j) const {
    const GridBlocks& blocks = blocks_[g];
    if (blocks.nearestPatch.empty()) return -1;
    return blocks.nearestPatch[blocks.index(blocks.blockOfX(i), blocks.blockOfY(j))];
}

int PatchSet::locate(const glm::vec3& origin, const glm::vec3& dir, const RayHit& hit) const {
    if (!hit.hit || hit.sky || !std::isfinite(hit.t)) return -1;
    const glm::vec3 point = origin + dir * hit.t;
    const int g = gridOfSurface(hit.surface);
    int patch = g >= 0 ? locateOnGrid(size_t(g), point, dir) : -1;
    // Else a brush face (the solid side of a drawn face), or a surface without patches over a lightmapped
    // one; patch meshes only where they occlude. A hit on a patch mesh's back lands nowhere.
    const bool curvedHit =
        g >= 0 &&
        scene_->bsp->surfaces[size_t(layout_->grids[size_t(g)].surface)].surfaceType == bsp::SurfacePatch;
    if (patch < 0 && !curvedHit) patch = locateCoplanar(point, dir, hit.normal, hit.primitive);
    if (patch < 0 && !curvedHit && curvedReceivers_) patch = locateCurved(point, dir);
    // A landing on a buried part came from inside the brush: it lands nowhere (the visible area is all the
    // patch counts).
    if (patch >= 0 && patches_[size_t(patch)].partlyBuried &&
        liftOutOfSolid(*scene_, point, hit.normal).buried)
        return -1;
    return patch;
}

std::pair<uint32_t, uint64_t> PatchSet::curvedGridCellKey(size_t grid, int64_t x, int64_t y, int64_t z) {
    return {uint32_t(grid), gridCellKey(x, y, z)};
}

size_t PatchSet::GridCellHash::operator()(const std::pair<uint32_t, uint64_t>& key) const {
    return size_t(sampling::hashCombine(key.first, key.second));
}

int PatchSet::locateOnGrid(size_t g, const glm::vec3& point, const glm::vec3& dir) const {
    const LuxelGrid& grid = layout_->grids[g];
    if (grid.projectionAxis < 0) return locateOnCurvedGrid(g, point, dir);
    const auto [sAxis, tAxis] = projectedAxes(grid.projectionAxis);
    const float i = (point[sAxis] - grid.worldOrigin[sAxis]) / grid.sampleSize;
    const float j = (point[tAxis] - grid.worldOrigin[tAxis]) / grid.sampleSize;
    if (!(i > -1.0f && j > -1.0f && i < float(grid.width) && j < float(grid.height))) return -1;
    const int li = std::clamp(int(std::lround(i)), 0, grid.width - 1);
    const int lj = std::clamp(int(std::lround(j)), 0, grid.height - 1);
    const bool planar = scene_->bsp->surfaces[size_t(grid.surface)].surfaceType == bsp::SurfacePlanar;
    const glm::vec3 normal = planar ? grid.planeNormal : grid.normal[grid.index(li, lj)];
    if (glm::dot(normal, dir) >= 0.0f) return -1; // its back
    return patchAtLuxel(g, li, lj);
}

int PatchSet::locateCoplanar(const glm::vec3& point, const glm::vec3& dir, const glm::vec3& faceNormal,
                             uint32_t triangle) const {
    if (size_t(triangle) + 1 >= triangleRecordStart_.size()) return -1;
    // The records registered in the point's cell, of those the triangle can match.
    const int64_t cell[3] = {gridCell(point.x, cellSize_), gridCell(point.y, cellSize_),
                             gridCell(point.z, cellSize_)};
    const float tolerance = planeTolerance(point);
    int best = -1;
    bool bestMapped = false;
    float bestDistance = 0.0f;
    for (uint32_t k = triangleRecordStart_[triangle]; k < triangleRecordStart_[size_t(triangle) + 1]; ++k) {
        const PlanarRecord& record = planarRecords_[triangleRecords_[k]];
        if (cell[0] < record.cellLo[0] || cell[0] > record.cellHi[0] || cell[1] < record.cellLo[1] ||
            cell[1] > record.cellHi[1] || cell[2] < record.cellLo[2] || cell[2] > record.cellHi[2])
            continue;
        // Facing the ray, and parallel to the face that was hit (within 2.5°: a drawn face and its brush
        // side share a plane; a neighbouring face at an angle does not).
        if (glm::dot(record.normal, dir) >= 0.0f || std::abs(glm::dot(record.normal, faceNormal)) < 0.999f)
            continue;
        const float distance = std::abs(glm::dot(point, record.normal) - record.dist);
        if (!(distance <= tolerance)) continue;
        const float i = (point[record.sAxis] - record.origin.x) * record.inverseSampleSize;
        const float j = (point[record.tAxis] - record.origin.y) * record.inverseSampleSize;
        // Within the grid's luxel footprints (and a little: float rounding at the outermost edges).
        constexpr float kEdge = 0.5f + 1.0f / 64.0f;
        if (!(i > -kEdge && j > -kEdge && i < float(record.width - 1) + kEdge &&
              j < float(record.height - 1) + kEdge))
            continue;
        const int li = std::clamp(int(std::lround(i)), 0, record.width - 1);
        const int lj = std::clamp(int(std::lround(j)), 0, record.height - 1);
        // Of coplanar neighbours, the one whose luxels cover the point; then the nearest plane.
        const LuxelGrid& grid = layout_->grids[record.grid];
        const bool mapped = grid.mapped[grid.index(li, lj)] != 0;
        if (best >= 0 && (bestMapped && !mapped)) continue;
        if (best >= 0 && bestMapped == mapped && distance >= bestDistance) continue;
        const int patch = patchAtLuxel(record.grid, li, lj);
        if (patch < 0) continue;
        best = patch;
        bestMapped = mapped;
        bestDistance = distance;
    }
    return best;
}

int PatchSet::locateCurved(const glm::vec3& point, const glm::vec3& dir) const {
    // The grids whose luxels reach the point's coarse cell, ascending: the nearest luxel of all of them.
    const auto it = curvedGridsByCell_.find(gridCellKey(gridCell(point.x, kCurvedGridCell),
                                                        gridCell(point.y, kCurvedGridCell),
                                                        gridCell(point.z, kCurvedGridCell)));
    if (it == curvedGridsByCell_.end()) return -1;
    float bestDistance2 = std::numeric_limits<float>::infinity();
    int bestGrid = -1, bestLuxel = -1;
    for (const uint32_t g : it->second) {
        float distance2 = 0.0f;
        const int luxel = nearestCurvedLuxel(g, point, dir, distance2);
        // Ties: the lower grid (the list is ascending, the luxel is the grid's lowest at that distance).
        if (luxel >= 0 && distance2 < bestDistance2) {
            bestDistance2 = distance2;
            bestGrid = int(g);
            bestLuxel = luxel;
        }
    }
    if (bestGrid < 0) return -1;
    const LuxelGrid& grid = layout_->grids[size_t(bestGrid)];
    return patchAtLuxel(size_t(bestGrid), bestLuxel % grid.width, bestLuxel / grid.width);
}

int PatchSet::locateOnCurvedGrid(size_t g, const glm::vec3& point, const glm::vec3& dir) const {
    float distance2 = 0.0f;
    const int luxel = nearestCurvedLuxel(g, point, dir, distance2);
    if (luxel < 0) return -1;
    const LuxelGrid& grid = layout_->grids[g];
    return patchAtLuxel(g, luxel % grid.width, luxel / grid.width);
}

int PatchSet::nearestCurvedLuxel(size_t g, const glm::vec3& point, const glm::vec3& dir,
                                 float& distance2) const {
    const float cell = g < curvedGridCellSize_.size() ? curvedGridCellSize_[g] : 0.0f;
    if (!(cell > 0.0f)) return -1;
    const LuxelGrid& grid = layout_->grids[g];
    const int64_t cx = gridCell(point.x, cell), cy = gridCell(point.y, cell), cz = gridCell(point.z, cell);
    float bestDistance2 = cell * cell;
    int bestLuxel = -1;
    for (int64_t z = cz - 1; z <= cz + 1; ++z)
        for (int64_t y = cy - 1; y <= cy + 1; ++y)
            for (int64_t x = cx - 1; x <= cx + 1; ++x) {
                const auto it = curvedGridCells_.find(curvedGridCellKey(g, x, y, z));
                if (it == curvedGridCells_.end()) continue;
                for (const uint32_t luxel : it->second) {
                    if (glm::dot(grid.normal[luxel], dir) >= 0.0f) continue;
                    const glm::vec3 d = grid.position[luxel] - point;
                    const float d2 = glm::dot(d, d);
                    // Ties: the lower luxel, so that the answer does not depend on the cells' order.
                    if (d2 < bestDistance2 || (d2 == bestDistance2 && int(luxel) < bestLuxel)) {
                        bestDistance2 = d2;
                        bestLuxel = int(luxel);
                    }
                }
            }
    distance2 = bestDistance2;
    return bestLuxel;
}

glm::vec3 PatchSet::meanOverPatch(size_t patch, const std::vector<glm::vec3>& luxelValues) const {
    const RadiosityPatch& p = patches_[patch];
    const LuxelGrid& grid = layout_->grids[size_t(p.grid)];
    const GridBlocks& blocks = blocks_[size_t(p.grid)];
    const std::vector<float>& area = luxelArea_[size_t(p.grid)];
    glm::dvec3 weighted(0.0), plain(0.0);
    double weight = 0.0;
    int mapped = 0;
    for (uint32_t m = p.firstBlock; m < p.firstBlock + p.blockCount; ++m) {
        const uint32_t block = memberBlocks_[m];
        const int bx = int(block % uint32_t(blocks.blocksX)), by = int(block / uint32_t(blocks.blocksX));
        for (int j = blocks.startY[size_t(by)]; j < blocks.startY[size_t(by) + 1]; ++j)
            for (int i = blocks.startX[size_t(bx)]; i < blocks.startX[size_t(bx) + 1]; ++i) {
                const size_t k = grid.index(i, j);
                if (k >= luxelValues.size()) continue;
                const glm::vec3 v = luxelValues[k];
                const bool valid = std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) &&
                                   v.x >= 0.0f && v.y >= 0.0f && v.z >= 0.0f;
                const glm::dvec3 value(valid ? v : glm::vec3(0.0f));
                const bool buried = buried_[size_t(p.grid)][k] == kLuxelBuried;
                if (!buried) {
                    weighted += value * double(area[k]);
                    weight += double(area[k]);
                }
                if (grid.mapped[k]) {
                    plain += value;
                    ++mapped;
                }
            }
    }
    if (weight > 0.0) return glm::vec3(weighted / weight);
    return mapped > 0 ? glm::vec3(plain / double(mapped)) : glm::vec3(0.0f);
}

glm::vec3 PatchSet::interpolate(size_t g, int i, int j, std::span<const glm::vec3> perPatch) const {
    const GridBlocks& blocks = blocks_[g];
    if (blocks.empty()) return glm::vec3(0.0f);
    // Bracketing block centres along one axis, and the weight of the upper one.
    auto bracket = [](const std::vector<float>& centres, float x, int& b0, int& b1, float& t) {
        const int upper = int(std::upper_bound(centres.begin(), centres.end(), x) - centres.begin());
        b0 = std::max(upper - 1, 0);
        b1 = std::min(upper, int(centres.size()) - 1);
        if (upper == 0) b1 = 0;
        t = b1 > b0 ? std::clamp((x - centres[size_t(b0)]) / (centres[size_t(b1)] - centres[size_t(b0)]),
                                 0.0f, 1.0f)
                    : 0.0f;
    };
    int x0, x1, y0, y1;
    float tx, ty;
    bracket(blocks.centreX, float(i), x0, x1, tx);
    bracket(blocks.centreY, float(j), y0, y1, ty);
    glm::vec3 sum(0.0f);
    float weight = 0.0f;
    const std::array<std::pair<size_t, float>, 4> corners = {
        std::pair{blocks.index(x0, y0), (1.0f - tx) * (1.0f - ty)},
        std::pair{blocks.index(x1, y0), tx * (1.0f - ty)}, std::pair{blocks.index(x0, y1), (1.0f - tx) * ty},
        std::pair{blocks.index(x1, y1), tx * ty}};
    for (const auto& [block, w] : corners) {
        const int32_t patch = blocks.patchOfBlock[block];
        if (patch < 0 || w <= 0.0f) continue;
        sum += perPatch[size_t(patch)] * w;
        weight += w;
    }
    if (weight > 0.0f) return sum / weight;
    const int own = patchAtLuxel(g, i, j);
    return own >= 0 ? perPatch[size_t(own)] : glm::vec3(0.0f);
}

} // namespace q3l
