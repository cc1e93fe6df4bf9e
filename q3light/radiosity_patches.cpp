#include "q3light/radiosity_patches.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <limits>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <tbb/parallel_for.h>

#include "q3light/radiosity_sampling.h"

namespace q3l {

namespace {

glm::vec3 vec3Of(const float* v) {
    return {v[0], v[1], v[2]};
}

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

// Clips a convex 2D polygon to lo <= p[axis] (sign +1) or p[axis] <= hi (sign −1).
using Polygon2 = std::vector<glm::vec2>;
Polygon2 clipPolygon(const Polygon2& polygon, int axis, float bound, float sign) {
    Polygon2 out;
    out.reserve(polygon.size() + 1);
    for (size_t k = 0; k < polygon.size(); ++k) {
        const glm::vec2 a = polygon[k], b = polygon[(k + 1) % polygon.size()];
        const float da = sign * (a[axis] - bound), db = sign * (b[axis] - bound);
        if (da >= 0.0f) out.push_back(a);
        if ((da > 0.0f && db < 0.0f) || (da < 0.0f && db > 0.0f)) out.push_back(a + (b - a) * (da / (da - db)));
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

// Cell coordinates of the locator's hash, clamped so that any coordinate packs into 21 bits.
int64_t cellCoordinate(float x, float cellSize) {
    const float c = std::floor(x / cellSize);
    constexpr float kLimit = float((1 << 20) - 1);
    if (!(c > -kLimit)) return -int64_t(kLimit);
    if (!(c < kLimit)) return int64_t(kLimit);
    return int64_t(c);
}

uint64_t cellKey(int64_t x, int64_t y, int64_t z) {
    constexpr int64_t kBias = 1 << 20;
    return (uint64_t(x + kBias) << 42) | (uint64_t(y + kBias) << 21) | uint64_t(z + kBias);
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

    blocks_.resize(layout.grids.size());
    luxelArea_.resize(layout.grids.size());
    for (size_t g = 0; g < layout.grids.size(); ++g) {
        const LuxelGrid& grid = layout.grids[g];
        if (grid.surface < 0 || size_t(grid.surface) >= bsp.surfaces.size()) continue;
        gridOfSurface_[size_t(grid.surface)] = int32_t(g);
        luxelArea_[g].assign(size_t(grid.width) * size_t(grid.height), 0.0f);
        const SurfaceMaterial& material = scene.materials[size_t(grid.surface)];
        float size = options.patchSize;
        if (material.shader && material.shader->lightSubdivide && *material.shader->lightSubdivide > 0.0f)
            size = std::min(size, *material.shader->lightSubdivide);
        const float luxels = std::isfinite(size) && grid.sampleSize > 0.0f ? size / grid.sampleSize : 1.0f;
        const int blockSize = int(std::clamp(std::lround(luxels), 1l, long(std::max({grid.width, grid.height, 1}))));
        const bool receives = occludes[size_t(grid.surface)] != 0;
        if (bsp.surfaces[size_t(grid.surface)].surfaceType == bsp::SurfacePatch)
            buildCurved(g, blockSize, receives);
        else
            buildProjected(g, blockSize, receives);
    }
    buildLocator();
}

int PatchSet::gridOfSurface(int surface) const {
    return surface >= 0 && size_t(surface) < gridOfSurface_.size() ? gridOfSurface_[size_t(surface)] : -1;
}

void PatchSet::buildProjected(size_t g, int blockSize, bool receives) {
    const LuxelGrid& grid = layout_->grids[g];
    const bsp::Bsp& bsp = *scene_->bsp;
    const bsp::Surface& surface = bsp.surfaces[size_t(grid.surface)];
    const bool planar = surface.surfaceType == bsp::SurfacePlanar;
    const int blocksX = (grid.width + blockSize - 1) / blockSize, blocksY = (grid.height + blockSize - 1) / blockSize;
    std::vector<std::vector<PatchPiece>> piecesOfBlock(size_t(blocksX) * size_t(blocksY));
    if (grid.vertexLuxel.size() != size_t(surface.numVerts)) {
        addPatches(g, blockSize, piecesOfBlock, receives);
        return;
    }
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
    for (const auto& t : triangles) {
        if (std::min({t[0], t[1], t[2]}) < 0 || std::max({t[0], t[1], t[2]}) >= surface.numVerts) continue;
        const glm::vec3 A = vec3Of(vertices[t[0]].xyz), B = vec3Of(vertices[t[1]].xyz), C = vec3Of(vertices[t[2]].xyz);
        const glm::vec2 a = grid.vertexLuxel[size_t(t[0])], b = grid.vertexLuxel[size_t(t[1])],
                        c = grid.vertexLuxel[size_t(t[2])];
        const float area2 = cross2(b - a, c - a);
        const glm::vec3 cross3 = glm::cross(B - A, C - A);
        const float length3 = glm::length(cross3);
        // Edge-on to the projection or degenerate: the grid cannot map it, so it holds no area.
        if (!(std::abs(area2) > 1e-9f) || !(length3 > 1e-9f) || !std::isfinite(length3)) continue;
        glm::vec3 normal = planar ? grid.planeNormal : -cross3 / length3; // BSP front faces wind clockwise
        if (!planar) {
            const glm::vec3 reference =
                vec3Of(vertices[t[0]].normal) + vec3Of(vertices[t[1]].normal) + vec3Of(vertices[t[2]].normal);
            if (glm::dot(normal, reference) < 0.0f) normal = -normal;
        }
        const glm::vec2 lo = glm::min(a, glm::min(b, c)), hi = glm::max(a, glm::max(b, c));
        const int bx0 = std::clamp(int(std::floor((lo.x + 0.5f) / float(blockSize))), 0, blocksX - 1);
        const int bx1 = std::clamp(int(std::floor((hi.x + 0.5f) / float(blockSize))), 0, blocksX - 1);
        const int by0 = std::clamp(int(std::floor((lo.y + 0.5f) / float(blockSize))), 0, blocksY - 1);
        const int by1 = std::clamp(int(std::floor((hi.y + 0.5f) / float(blockSize))), 0, blocksY - 1);
        for (int by = by0; by <= by1; ++by)
            for (int bx = bx0; bx <= bx1; ++bx) {
                const float x0 = bx == 0 ? -kUnbounded : float(bx * blockSize) - 0.5f;
                const float x1 = bx == blocksX - 1 ? kUnbounded : float(bx * blockSize + blockSize) - 0.5f;
                const float y0 = by == 0 ? -kUnbounded : float(by * blockSize) - 0.5f;
                const float y1 = by == blocksY - 1 ? kUnbounded : float(by * blockSize + blockSize) - 0.5f;
                const Polygon2 polygon = clipToRectangle({a, b, c}, x0, x1, y0, y1);
                if (polygon.size() < 3) continue;
                // Each luxel's share: the piece clipped to its footprint (the grid's edge luxels take
                // everything beyond the grid, like the edge blocks).
                const float toWorld = length3 / std::abs(area2); // 3D area per projected area
                const int lastI = std::min(grid.width, (bx + 1) * blockSize) - 1;
                const int lastJ = std::min(grid.height, (by + 1) * blockSize) - 1;
                const int i0 = std::clamp(int(std::floor(lo.x + 0.5f)), bx * blockSize, lastI);
                const int i1 = std::clamp(int(std::floor(hi.x + 0.5f)), bx * blockSize, lastI);
                const int j0 = std::clamp(int(std::floor(lo.y + 0.5f)), by * blockSize, lastJ);
                const int j1 = std::clamp(int(std::floor(hi.y + 0.5f)), by * blockSize, lastJ);
                for (int j = j0; j <= j1; ++j)
                    for (int i = i0; i <= i1; ++i) {
                        const Polygon2 part = clipToRectangle(polygon, i == 0 ? -kUnbounded : float(i) - 0.5f,
                                                              i == grid.width - 1 ? kUnbounded : float(i) + 0.5f,
                                                              j == 0 ? -kUnbounded : float(j) - 0.5f,
                                                              j == grid.height - 1 ? kUnbounded : float(j) + 0.5f);
                        if (part.size() >= 3) luxelArea_[g][grid.index(i, j)] += polygonArea(part) * toWorld;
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
                        piecesOfBlock[size_t(by) * size_t(blocksX) + size_t(bx)].push_back(piece);
                }
            }
    }
    addPatches(g, blockSize, piecesOfBlock, receives);
}

void PatchSet::buildCurved(size_t g, int blockSize, bool receives) {
    const LuxelGrid& grid = layout_->grids[g];
    const int blocksX = (grid.width + blockSize - 1) / blockSize, blocksY = (grid.height + blockSize - 1) / blockSize;
    std::vector<std::vector<PatchPiece>> piecesOfBlock(size_t(blocksX) * size_t(blocksY));
    auto at = [&](int i, int j) { return grid.position[grid.index(i, j)]; };
    for (int j0 = 0; j0 + 1 < grid.height; ++j0)
        for (int i0 = 0; i0 + 1 < grid.width; ++i0) {
            const glm::vec3 centre = (at(i0, j0) + at(i0 + 1, j0) + at(i0, j0 + 1) + at(i0 + 1, j0 + 1)) * 0.25f;
            // Each corner luxel owns the quarter of the quad next to it.
            for (int cj = j0; cj <= j0 + 1; ++cj)
                for (int ci = i0; ci <= i0 + 1; ++ci) {
                    const int oi = ci == i0 ? i0 + 1 : i0, oj = cj == j0 ? j0 + 1 : j0;
                    const glm::vec3 p = at(ci, cj);
                    const glm::vec3 alongI = (p + at(oi, cj)) * 0.5f, alongJ = (p + at(ci, oj)) * 0.5f;
                    const glm::vec3 luxelNormal = grid.normal[grid.index(ci, cj)];
                    for (const auto& [q, r] : {std::pair{alongI, centre}, std::pair{centre, alongJ}}) {
                        const glm::vec3 cross = glm::cross(q - p, r - p);
                        const float length = glm::length(cross);
                        if (!(length > 1e-9f) || !std::isfinite(length)) continue;
                        glm::vec3 normal = cross / length;
                        if (glm::dot(normal, luxelNormal) < 0.0f) normal = -normal;
                        const size_t block = size_t(cj / blockSize) * size_t(blocksX) + size_t(ci / blockSize);
                        luxelArea_[g][grid.index(ci, cj)] += 0.5f * length;
                        piecesOfBlock[block].push_back({p, q, r, normal, 0.5f * length});
                    }
                }
        }
    addPatches(g, blockSize, piecesOfBlock, receives);
}

void PatchSet::addPatches(size_t g, int blockSize, std::vector<std::vector<PatchPiece>>& piecesOfBlock,
                          bool receives) {
    const LuxelGrid& grid = layout_->grids[g];
    GridBlocks& blocks = blocks_[g];
    blocks.blockSize = blockSize;
    blocks.blocksX = (grid.width + blockSize - 1) / blockSize;
    blocks.blocksY = (grid.height + blockSize - 1) / blockSize;
    blocks.patchOfBlock.assign(size_t(blocks.blocksX) * size_t(blocks.blocksY), -1);
    for (int bx = 0; bx < blocks.blocksX; ++bx)
        blocks.centreX.push_back(float(bx * blockSize) + float(std::min(blockSize, grid.width - bx * blockSize) - 1) * 0.5f);
    for (int by = 0; by < blocks.blocksY; ++by)
        blocks.centreY.push_back(float(by * blockSize) +
                                 float(std::min(blockSize, grid.height - by * blockSize) - 1) * 0.5f);

    for (int by = 0; by < blocks.blocksY; ++by)
        for (int bx = 0; bx < blocks.blocksX; ++bx) {
            const std::vector<PatchPiece>& list = piecesOfBlock[blocks.index(bx, by)];
            double area = 0.0;
            glm::dvec3 centroid(0.0), normal(0.0);
            for (const PatchPiece& piece : list) {
                area += piece.area;
                centroid += glm::dvec3(piece.a + piece.b + piece.c) * (double(piece.area) / 3.0);
                normal += glm::dvec3(piece.normal) * double(piece.area);
            }
            if (!(area > 0.0) || !std::isfinite(area)) continue;
            RadiosityPatch patch;
            patch.grid = int(g);
            patch.surface = grid.surface;
            patch.blockX = bx;
            patch.blockY = by;
            patch.luxelX0 = bx * blockSize;
            patch.luxelY0 = by * blockSize;
            patch.luxelX1 = std::min(grid.width, patch.luxelX0 + blockSize);
            patch.luxelY1 = std::min(grid.height, patch.luxelY0 + blockSize);
            patch.firstPiece = uint32_t(pieces_.size());
            patch.pieceCount = uint32_t(list.size());
            patch.area = area;
            patch.centre = glm::vec3(centroid / area);
            const double normalLength = glm::length(normal);
            patch.normal = normalLength > 0.0 ? glm::vec3(normal / normalLength) : list.front().normal;
            patch.receives = receives;
            double cumulative = 0.0;
            for (const PatchPiece& piece : list) {
                cumulative += piece.area;
                pieces_.push_back(piece);
                pieceCdf_.push_back(float(cumulative / area));
            }
            pieceCdf_.back() = 1.0f;
            blocks.patchOfBlock[blocks.index(bx, by)] = int32_t(patches_.size());
            patches_.push_back(patch);
        }

    // Nearest patch of each block: breadth-first from the blocks with a patch, in index order.
    blocks.nearestPatch = blocks.patchOfBlock;
    std::deque<int> queue;
    for (size_t b = 0; b < blocks.nearestPatch.size(); ++b)
        if (blocks.nearestPatch[b] >= 0) queue.push_back(int(b));
    while (!queue.empty()) {
        const int b = queue.front();
        queue.pop_front();
        const int bx = b % blocks.blocksX, by = b / blocks.blocksX;
        for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
            const int x = bx + dx, y = by + dy;
            if (x < 0 || y < 0 || x >= blocks.blocksX || y >= blocks.blocksY) continue;
            int32_t& n = blocks.nearestPatch[blocks.index(x, y)];
            if (n >= 0) continue;
            n = blocks.nearestPatch[size_t(b)];
            queue.push_back(int(blocks.index(x, y)));
        }
    }
}

void PatchSet::buildLocator() {
    const bsp::Bsp& bsp = *scene_->bsp;
    // Ray origins that start inside a brush (a face running into a wall) must be lifted out of it.
    tbb::parallel_for(size_t(0), patches_.size(), [&](size_t p) {
        RadiosityPatch& patch = patches_[p];
        const bool curved = bsp.surfaces[size_t(patch.surface)].surfaceType == bsp::SurfacePatch;
        for (const PatchPiece& piece : pieces(p)) {
            const glm::vec3 centroid = (piece.a + piece.b + piece.c) / 3.0f;
            SurfaceSample sample{centroid, piece.normal};
            bool inside = scene_->insideSolid(rayOrigin(p, sample));
            if (!curved)
                for (const glm::vec3& v : {piece.a, piece.b, piece.c}) {
                    sample.position = glm::mix(v, centroid, 0.05f);
                    inside = inside || scene_->insideSolid(rayOrigin(p, sample));
                }
            if (inside) {
                patch.nearSolid = true;
                break;
            }
        }
    });

    float curvedSpacing = 8.0f;
    for (size_t g = 0; g < layout_->grids.size(); ++g) {
        const LuxelGrid& grid = layout_->grids[g];
        const GridBlocks& blocks = blocks_[g];
        if (grid.surface < 0 || blocks.nearestPatch.empty() || blocks.nearestPatch[0] < 0) continue;
        const bsp::Surface& surface = bsp.surfaces[size_t(grid.surface)];
        if (surface.surfaceType == bsp::SurfacePatch) {
            for (int j = 0; j < grid.height; ++j)
                for (int i = 0; i < grid.width; ++i) {
                    const glm::vec3 p = grid.position[grid.index(i, j)];
                    if (i + 1 < grid.width)
                        curvedSpacing = std::max(curvedSpacing, glm::length(grid.position[grid.index(i + 1, j)] - p));
                    if (j + 1 < grid.height)
                        curvedSpacing = std::max(curvedSpacing, glm::length(grid.position[grid.index(i, j + 1)] - p));
                }
        }
    }
    curvedCellSize_ = std::min(curvedSpacing, 1024.0f);

    for (size_t g = 0; g < layout_->grids.size(); ++g) {
        const LuxelGrid& grid = layout_->grids[g];
        const GridBlocks& blocks = blocks_[g];
        if (grid.surface < 0 || blocks.nearestPatch.empty() || blocks.nearestPatch[0] < 0) continue;
        const bsp::Surface& surface = bsp.surfaces[size_t(grid.surface)];
        if (surface.surfaceType == bsp::SurfacePatch) {
            for (int j = 0; j < grid.height; ++j)
                for (int i = 0; i < grid.width; ++i) {
                    const glm::vec3 p = grid.position[grid.index(i, j)];
                    curvedCells_[cellKey(cellCoordinate(p.x, curvedCellSize_), cellCoordinate(p.y, curvedCellSize_),
                                         cellCoordinate(p.z, curvedCellSize_))]
                        .push_back({uint32_t(g), uint32_t(grid.index(i, j))});
                }
        } else if (surface.surfaceType == bsp::SurfacePlanar) {
            glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
            for (int32_t p : blocks.patchOfBlock) {
                if (p < 0) continue;
                for (const PatchPiece& piece : pieces(size_t(p)))
                    for (const glm::vec3& v : {piece.a, piece.b, piece.c}) {
                        lo = glm::min(lo, v);
                        hi = glm::max(hi, v);
                    }
            }
            const glm::vec3 margin(planeTolerance(glm::max(glm::abs(lo), glm::abs(hi))) + 1.0f);
            lo -= margin;
            hi += margin;
            const int64_t x0 = cellCoordinate(lo.x, cellSize_), x1 = cellCoordinate(hi.x, cellSize_);
            const int64_t y0 = cellCoordinate(lo.y, cellSize_), y1 = cellCoordinate(hi.y, cellSize_);
            const int64_t z0 = cellCoordinate(lo.z, cellSize_), z1 = cellCoordinate(hi.z, cellSize_);
            for (int64_t z = z0; z <= z1; ++z)
                for (int64_t y = y0; y <= y1; ++y)
                    for (int64_t x = x0; x <= x1; ++x)
                        planarCells_[cellKey(x, y, z)].push_back(uint32_t(g));
        }
    }
}

SurfaceSample PatchSet::samplePoint(size_t patch, glm::vec2 u) const {
    const RadiosityPatch& p = patches_[patch];
    const float* cdf = pieceCdf_.data() + p.firstPiece;
    const uint32_t k = std::min(uint32_t(std::upper_bound(cdf, cdf + p.pieceCount, u.x) - cdf), p.pieceCount - 1);
    const float lo = k > 0 ? cdf[k - 1] : 0.0f, hi = cdf[k];
    const float x = hi > lo ? std::clamp((u.x - lo) / (hi - lo), 0.0f, 1.0f) : 0.5f;
    const PatchPiece& piece = pieces_[p.firstPiece + k];
    return {sampling::trianglePoint(piece.a, piece.b, piece.c, {x, u.y}), piece.normal};
}

SurfaceSample PatchSet::pulledInside(size_t patch, const SurfaceSample& sample) const {
    const glm::vec3 toCentre = patches_[patch].centre - sample.position;
    const float distance = glm::length(toCentre);
    const float pull = std::min(2.0f * RayTracer::startOffset(sample.position) + 0.02f, 0.5f * distance);
    if (!(distance > 0.0f)) return sample;
    return {sample.position + toCentre * (pull / distance), sample.normal};
}

glm::vec3 PatchSet::rayOrigin(size_t patch, const SurfaceSample& sample) const {
    // Off the surface by a quarter of the tracer's start offset: above the float rounding of the point, so
    // that grazing rays do not re-hit the surface, yet close enough not to skip the corners around.
    glm::vec3 origin = sample.position + sample.normal * (0.25f * RayTracer::startOffset(sample.position));
    if (patches_[patch].nearSolid)
        for (int step = 0; step < 4 && scene_->insideSolid(origin); ++step)
            origin += sample.normal * 2.0f;
    return origin;
}

int PatchSet::patchAtLuxel(size_t g, int i, int j) const {
    const GridBlocks& blocks = blocks_[g];
    if (blocks.nearestPatch.empty()) return -1;
    const int bx = std::clamp(i / blocks.blockSize, 0, blocks.blocksX - 1);
    const int by = std::clamp(j / blocks.blockSize, 0, blocks.blocksY - 1);
    return blocks.nearestPatch[blocks.index(bx, by)];
}

int PatchSet::locate(const glm::vec3& origin, const glm::vec3& dir, const RayHit& hit) const {
    if (!hit.hit || hit.sky || !std::isfinite(hit.t)) return -1;
    const glm::vec3 point = origin + dir * hit.t;
    const int g = gridOfSurface(hit.surface);
    if (g >= 0) {
        const int patch = locateOnGrid(size_t(g), point, dir);
        if (patch >= 0) return patch;
    }
    // A brush face (the solid side of a drawn face), or a surface without patches over a lightmapped one.
    const int patch = locateCoplanar(point, dir);
    return patch >= 0 ? patch : locateCurved(point, dir, -1);
}

int PatchSet::locateOnGrid(size_t g, const glm::vec3& point, const glm::vec3& dir) const {
    const LuxelGrid& grid = layout_->grids[g];
    if (grid.projectionAxis < 0) return locateCurved(point, dir, int(g));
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

int PatchSet::locateCoplanar(const glm::vec3& point, const glm::vec3& dir) const {
    const auto it = planarCells_.find(cellKey(cellCoordinate(point.x, cellSize_), cellCoordinate(point.y, cellSize_),
                                              cellCoordinate(point.z, cellSize_)));
    if (it == planarCells_.end()) return -1;
    const float tolerance = planeTolerance(point);
    int best = -1;
    bool bestMapped = false;
    float bestDistance = 0.0f;
    for (uint32_t g : it->second) {
        const LuxelGrid& grid = layout_->grids[g];
        if (glm::dot(grid.planeNormal, dir) >= 0.0f) continue;
        const float distance = std::abs(glm::dot(point - grid.worldOrigin, grid.planeNormal));
        if (!(distance <= tolerance)) continue;
        const auto [sAxis, tAxis] = projectedAxes(grid.projectionAxis);
        const float i = (point[sAxis] - grid.worldOrigin[sAxis]) / grid.sampleSize;
        const float j = (point[tAxis] - grid.worldOrigin[tAxis]) / grid.sampleSize;
        if (!(i > -1.0f && j > -1.0f && i < float(grid.width) && j < float(grid.height))) continue;
        const int li = std::clamp(int(std::lround(i)), 0, grid.width - 1);
        const int lj = std::clamp(int(std::lround(j)), 0, grid.height - 1);
        // Of coplanar neighbours, the one whose luxels cover the point; then the nearest plane.
        const bool mapped = grid.mapped[grid.index(li, lj)] != 0;
        if (best >= 0 && (bestMapped && !mapped)) continue;
        if (best >= 0 && bestMapped == mapped && distance >= bestDistance) continue;
        const int patch = patchAtLuxel(g, li, lj);
        if (patch < 0) continue;
        best = patch;
        bestMapped = mapped;
        bestDistance = distance;
    }
    return best;
}

int PatchSet::locateCurved(const glm::vec3& point, const glm::vec3& dir, int onlyGrid) const {
    if (curvedCells_.empty()) return -1;
    const int64_t cx = cellCoordinate(point.x, curvedCellSize_), cy = cellCoordinate(point.y, curvedCellSize_),
                  cz = cellCoordinate(point.z, curvedCellSize_);
    float bestDistance2 = curvedCellSize_ * curvedCellSize_;
    int bestGrid = -1, bestLuxel = -1;
    for (int64_t z = cz - 1; z <= cz + 1; ++z)
        for (int64_t y = cy - 1; y <= cy + 1; ++y)
            for (int64_t x = cx - 1; x <= cx + 1; ++x) {
                const auto it = curvedCells_.find(cellKey(x, y, z));
                if (it == curvedCells_.end()) continue;
                for (const auto& [g, luxel] : it->second) {
                    if (onlyGrid >= 0 && int(g) != onlyGrid) continue;
                    const LuxelGrid& grid = layout_->grids[g];
                    if (glm::dot(grid.normal[luxel], dir) >= 0.0f) continue;
                    const glm::vec3 d = grid.position[luxel] - point;
                    const float distance2 = glm::dot(d, d);
                    // Ties: the lower (grid, luxel), so the answer does not depend on the cells' order.
                    if (distance2 < bestDistance2 ||
                        (distance2 == bestDistance2 && std::pair(int(g), int(luxel)) < std::pair(bestGrid, bestLuxel))) {
                        bestDistance2 = distance2;
                        bestGrid = int(g);
                        bestLuxel = int(luxel);
                    }
                }
            }
    if (bestGrid < 0) return -1;
    const LuxelGrid& grid = layout_->grids[size_t(bestGrid)];
    return patchAtLuxel(size_t(bestGrid), bestLuxel % grid.width, bestLuxel / grid.width);
}

glm::vec3 PatchSet::interpolate(size_t g, int i, int j, std::span<const glm::vec3> perPatch) const {
    const GridBlocks& blocks = blocks_[g];
    if (blocks.nearestPatch.empty() || blocks.nearestPatch[0] < 0) return glm::vec3(0.0f);
    // Bracketing block centres along one axis, and the weight of the upper one.
    auto bracket = [](const std::vector<float>& centres, float x, int& b0, int& b1, float& t) {
        const int upper = int(std::upper_bound(centres.begin(), centres.end(), x) - centres.begin());
        b0 = std::max(upper - 1, 0);
        b1 = std::min(upper, int(centres.size()) - 1);
        if (upper == 0) b1 = 0;
        t = b1 > b0 ? std::clamp((x - centres[size_t(b0)]) / (centres[size_t(b1)] - centres[size_t(b0)]), 0.0f, 1.0f)
                    : 0.0f;
    };
    int x0, x1, y0, y1;
    float tx, ty;
    bracket(blocks.centreX, float(i), x0, x1, tx);
    bracket(blocks.centreY, float(j), y0, y1, ty);
    glm::vec3 sum(0.0f);
    float weight = 0.0f;
    const std::array<std::pair<size_t, float>, 4> corners = {
        std::pair{blocks.index(x0, y0), (1.0f - tx) * (1.0f - ty)}, std::pair{blocks.index(x1, y0), tx * (1.0f - ty)},
        std::pair{blocks.index(x0, y1), (1.0f - tx) * ty}, std::pair{blocks.index(x1, y1), tx * ty}};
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
