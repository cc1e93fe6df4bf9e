#include "q3light/lightmap_alloc.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>

#include <glm/geometric.hpp>
#include <tbb/parallel_for.h>

#include "q3light/patch.h"

namespace q3l {

namespace {

// Barycentric slack (fraction of the triangle) so that luxel centres on a shared edge find a triangle.
constexpr float kInsideTolerance = 1e-5f;
// Luxels: a footprint that only touches a triangle (a vertex on a luxel boundary) still counts as covering
// it, so both faces of a seam light the luxels along it.
constexpr float kFootprintTolerance = 1e-4f;
// Luxels per side of a bucket in the nearest-triangle search.
constexpr int kBucketSize = 8;
// Growth per step when a surface's sample size must grow to fit a page.
constexpr double kSampleSizeGrowth = 1.0 + 1.0 / 256.0;

glm::vec3 vec3Of(const float* v) {
    return {v[0], v[1], v[2]};
}

float cross2(glm::vec2 a, glm::vec2 b) {
    return a.x * b.y - a.y * b.x;
}

glm::vec3 safeNormalize(glm::vec3 v) {
    const float length = glm::length(v);
    return length > 1e-6f && std::isfinite(length) ? v / length : glm::vec3(0.0f);
}

std::string describe(const bsp::Bsp& bsp, int surface) {
    const int32_t shader = bsp.surfaces[size_t(surface)].shaderNum;
    const bool known = shader >= 0 && size_t(shader) < bsp.shaders.size();
    return "surface " + std::to_string(surface) + " (" + (known ? bsp.shaderName(surface) : "no shader") +
           ")";
}

// Index of the largest absolute component; ties go to z, then x (floors before walls).
int dominantAxis(glm::vec3 v) {
    const glm::vec3 a = glm::abs(v);
    if (a.z >= a.x && a.z >= a.y) return 2;
    return a.x >= a.y ? 0 : 1;
}

// The two world axes a projection along `axis` keeps, as (s, t).
std::array<int, 2> projectedAxes(int axis) {
    if (axis == 0) return {1, 2};
    if (axis == 1) return {0, 2};
    return {0, 1};
}

bool isLightmappable(int32_t surfaceType) {
    return surfaceType == bsp::SurfacePlanar || surfaceType == bsp::SurfacePatch ||
           surfaceType == bsp::SurfaceTriangles;
}

// Throws std::invalid_argument unless the request names a lightmappable surface with a sane shape.
void checkRequest(const bsp::Bsp& bsp, const LightmapRequest& request) {
    if (request.surface < 0 || size_t(request.surface) >= bsp.surfaces.size())
        throw std::invalid_argument("lightmap request for surface " + std::to_string(request.surface) +
                                    ": the BSP has " + std::to_string(bsp.surfaces.size()) + " surfaces");
    const bsp::Surface& s = bsp.surfaces[request.surface];
    if (!isLightmappable(s.surfaceType))
        throw std::invalid_argument(describe(bsp, request.surface) + ": surface type " +
                                    std::to_string(s.surfaceType) + " cannot have a lightmap");
    if (!(request.sampleSize > 0.0f) || !std::isfinite(request.sampleSize))
        throw std::invalid_argument(describe(bsp, request.surface) + ": sample size " +
                                    std::to_string(request.sampleSize) + " is not positive");
    if (s.numVerts <= 0 || s.firstVert < 0 || size_t(s.firstVert) + size_t(s.numVerts) > bsp.drawVerts.size())
        throw std::invalid_argument(describe(bsp, request.surface) + ": vertex range out of bounds");
    if (s.surfaceType == bsp::SurfacePatch) {
        if (s.patchWidth < 3 || s.patchHeight < 3 || s.patchWidth % 2 == 0 || s.patchHeight % 2 == 0 ||
            int64_t(s.patchWidth) * s.patchHeight != s.numVerts)
            throw std::invalid_argument(describe(bsp, request.surface) + ": bad patch control grid " +
                                        std::to_string(s.patchWidth) + "x" + std::to_string(s.patchHeight));
    } else {
        if (s.numIndexes < 0 || s.numIndexes % 3 != 0 || s.firstIndex < 0 ||
            size_t(s.firstIndex) + size_t(s.numIndexes) > bsp.drawIndexes.size())
            throw std::invalid_argument(describe(bsp, request.surface) + ": index range out of bounds");
        for (int k = 0; k < s.numIndexes; ++k) {
            const int32_t index = bsp.drawIndexes[size_t(s.firstIndex) + k];
            if (index < 0 || index >= s.numVerts)
                throw std::invalid_argument(describe(bsp, request.surface) + ": index " +
                                            std::to_string(index) + " outside its " +
                                            std::to_string(s.numVerts) + " vertices");
        }
    }
}

using Triangle = std::array<uint32_t, 3>;

// The surface's triangles as local vertex indices; a surface without indexes is taken as a fan.
std::vector<Triangle> surfaceTriangles(const bsp::Bsp& bsp, const bsp::Surface& s) {
    std::vector<Triangle> triangles;
    for (int k = 0; k + 2 < s.numIndexes; k += 3) {
        const int32_t* index = &bsp.drawIndexes[size_t(s.firstIndex) + k];
        triangles.push_back({uint32_t(index[0]), uint32_t(index[1]), uint32_t(index[2])});
    }
    if (triangles.empty()) {
        const uint32_t last = uint32_t(s.numVerts - 1);
        for (uint32_t k = 1; k + 1 <= last; ++k)
            triangles.push_back({0, k, k + 1});
        if (triangles.empty()) triangles.push_back({0, std::min(1u, last), last});
    }
    return triangles;
}

// Closest point of a 2D triangle to p, as barycentric weights of (a, b, c), and its squared distance.
struct ClosestPoint {
    float distanceSquared = 0.0f;
    glm::vec3 weights{1.0f, 0.0f, 0.0f};
};

ClosestPoint closestOnTriangle(glm::vec2 p, glm::vec2 a, glm::vec2 b, glm::vec2 c) {
    const float area2 = cross2(b - a, c - a);
    if (std::abs(area2) > 1e-12f) {
        const float wa = cross2(b - p, c - p) / area2;
        const float wb = cross2(c - p, a - p) / area2;
        const float wc = 1.0f - wa - wb;
        if (wa >= 0.0f && wb >= 0.0f && wc >= 0.0f) return {0.0f, {wa, wb, wc}};
    }
    ClosestPoint best{INFINITY, {}};
    const std::array<glm::vec2, 3> corner = {a, b, c};
    for (int edge = 0; edge < 3; ++edge) {
        const glm::vec2 q0 = corner[edge], q1 = corner[(edge + 1) % 3];
        const glm::vec2 d = q1 - q0;
        const float length2 = glm::dot(d, d);
        const float t = length2 > 0.0f ? std::clamp(glm::dot(p - q0, d) / length2, 0.0f, 1.0f) : 0.0f;
        const glm::vec2 q = q0 + t * d;
        const float distance2 = glm::dot(p - q, p - q);
        if (distance2 < best.distanceSquared) {
            best.distanceSquared = distance2;
            best.weights = glm::vec3(0.0f);
            best.weights[edge] = 1.0f - t;
            best.weights[(edge + 1) % 3] = t;
        }
    }
    return best;
}

// Whether the closed square of side 1 (+ tolerance) centred on `centre` meets the triangle (separating
// axis test; zero-length edges give no axis, so slivers and points work too).
bool footprintMeetsTriangle(glm::vec2 centre, glm::vec2 a, glm::vec2 b, glm::vec2 c) {
    const float half = 0.5f + kFootprintTolerance;
    for (int axis = 0; axis < 2; ++axis) {
        const float lo = std::min({a[axis], b[axis], c[axis]});
        const float hi = std::max({a[axis], b[axis], c[axis]});
        if (hi < centre[axis] - half || lo > centre[axis] + half) return false;
    }
    const std::array<glm::vec2, 3> corner = {a, b, c};
    for (int edge = 0; edge < 3; ++edge) {
        const glm::vec2 p = corner[edge], q = corner[(edge + 1) % 3], r = corner[(edge + 2) % 3];
        const glm::vec2 n(p.y - q.y, q.x - p.x);
        if (n == glm::vec2(0.0f)) continue;
        const float triangleLo = std::min(glm::dot(n, p), glm::dot(n, r));
        const float triangleHi = std::max(glm::dot(n, p), glm::dot(n, r));
        const float squareCentre = glm::dot(n, centre);
        const float squareHalf = half * (std::abs(n.x) + std::abs(n.y));
        if (triangleHi < squareCentre - squareHalf || triangleLo > squareCentre + squareHalf) return false;
    }
    return true;
}

// Triangles binned by their bounding boxes over square buckets of luxels, for nearest-triangle queries.
class TriangleBuckets {
  public:
    TriangleBuckets(int width, int height, std::span<const std::array<glm::vec2, 3>> triangles)
        : columns_((width + kBucketSize - 1) / kBucketSize), rows_((height + kBucketSize - 1) / kBucketSize),
          cells_(size_t(columns_) * rows_), triangles_(triangles), visited_(triangles.size(), UINT32_MAX) {
        for (size_t t = 0; t < triangles.size(); ++t) {
            const auto& tri = triangles[t];
            const glm::vec2 lo = glm::min(tri[0], glm::min(tri[1], tri[2]));
            const glm::vec2 hi = glm::max(tri[0], glm::max(tri[1], tri[2]));
            const int x0 = bucketOf(lo.x, columns_), x1 = bucketOf(hi.x, columns_);
            const int y0 = bucketOf(lo.y, rows_), y1 = bucketOf(hi.y, rows_);
            for (int y = y0; y <= y1; ++y)
                for (int x = x0; x <= x1; ++x)
                    cells_[size_t(y) * columns_ + x].push_back(uint32_t(t));
        }
    }

    // The nearest triangle to p (ties: the lowest index) and the closest point on it.
    std::pair<uint32_t, ClosestPoint> nearest(glm::vec2 p) {
        ++query_;
        const int bx = bucketOf(p.x, columns_), by = bucketOf(p.y, rows_);
        uint32_t bestTriangle = 0;
        ClosestPoint best{INFINITY, {}};
        for (int ring = 0; ring <= std::max(columns_, rows_); ++ring) {
            for (int y = by - ring; y <= by + ring; ++y) {
                for (int x = bx - ring; x <= bx + ring; ++x) {
                    const bool onRing = std::abs(y - by) == ring || std::abs(x - bx) == ring;
                    if (!onRing || x < 0 || y < 0 || x >= columns_ || y >= rows_) continue;
                    for (uint32_t t : cells_[size_t(y) * columns_ + x]) {
                        if (visited_[t] == query_) continue;
                        visited_[t] = query_;
                        const auto& tri = triangles_[t];
                        const ClosestPoint candidate = closestOnTriangle(p, tri[0], tri[1], tri[2]);
                        if (candidate.distanceSquared < best.distanceSquared ||
                            (candidate.distanceSquared == best.distanceSquared && t < bestTriangle)) {
                            best = candidate;
                            bestTriangle = t;
                        }
                    }
                }
            }
            // Triangles not seen yet lie wholly outside the searched box of buckets.
            const float boxLoX = float((bx - ring) * kBucketSize),
                        boxHiX = float((bx + ring + 1) * kBucketSize);
            const float boxLoY = float((by - ring) * kBucketSize),
                        boxHiY = float((by + ring + 1) * kBucketSize);
            const float margin = std::min({p.x - boxLoX, boxHiX - p.x, p.y - boxLoY, boxHiY - p.y});
            if (best.distanceSquared <= margin * margin) break;
        }
        return {bestTriangle, best};
    }

    // Whether p lies inside (or on) a triangle. A containing triangle's box holds p, so p's own bucket
    // lists it: no ring search.
    bool contains(glm::vec2 p) const {
        const int bx = bucketOf(p.x, columns_), by = bucketOf(p.y, rows_);
        for (uint32_t t : cells_[size_t(by) * columns_ + bx]) {
            const auto& tri = triangles_[t];
            const float area2 = cross2(tri[1] - tri[0], tri[2] - tri[0]);
            if (std::abs(area2) <= 1e-12f) continue;
            const float wa = cross2(tri[1] - p, tri[2] - p) / area2;
            const float wb = cross2(tri[2] - p, tri[0] - p) / area2;
            if (wa >= 0.0f && wb >= 0.0f && 1.0f - wa - wb >= 0.0f) return true;
        }
        return false;
    }

  private:
    static int bucketOf(float coordinate, int count) {
        return std::clamp(int(std::floor(coordinate / float(kBucketSize))), 0, count - 1);
    }

    int columns_, rows_;
    std::vector<std::vector<uint32_t>> cells_;
    std::span<const std::array<glm::vec2, 3>> triangles_;
    std::vector<uint32_t> visited_; // query stamp per triangle, so each is measured once per query
    uint32_t query_ = 0;
};

// Luxels along one projected axis for a coordinate range [lo, hi] at sample size ss: centres at integer
// multiples of ss from floor(lo / ss) to ceil(hi / ss).
int64_t luxelCount(double lo, double hi, double sampleSize) {
    return int64_t(std::ceil(hi / sampleSize)) - int64_t(std::floor(lo / sampleSize)) + 1;
}

LuxelGrid projectedGrid(const bsp::Bsp& bsp, const LightmapRequest& request, int pageSize) {
    const bsp::Surface& surface = bsp.surfaces[request.surface];
    const std::span<const bsp::DrawVert> vertices(&bsp.drawVerts[size_t(surface.firstVert)],
                                                  size_t(surface.numVerts));
    const std::vector<Triangle> triangles = surfaceTriangles(bsp, surface);

    glm::vec3 averageNormal(0.0f), centroid(0.0f), geometricNormal(0.0f);
    for (const bsp::DrawVert& v : vertices) {
        averageNormal += vec3Of(v.normal);
        centroid += vec3Of(v.xyz);
    }
    averageNormal /= float(vertices.size());
    centroid /= float(vertices.size());
    for (const Triangle& t : triangles) {
        const glm::vec3 a = vec3Of(vertices[t[0]].xyz), b = vec3Of(vertices[t[1]].xyz);
        const glm::vec3 c = vec3Of(vertices[t[2]].xyz);
        geometricNormal -= glm::cross(b - a, c - a); // BSP front faces wind clockwise seen from the front
    }
    glm::vec3 planeNormal = safeNormalize(geometricNormal);
    if (glm::dot(planeNormal, averageNormal) < 0.0f) planeNormal = -planeNormal;
    // Mean of unit normals: short only where they disagree wildly; then the triangles decide.
    const glm::vec3 surfaceNormal =
        glm::length(averageNormal) > 0.1f ? glm::normalize(averageNormal) : planeNormal;
    if (planeNormal == glm::vec3(0.0f)) planeNormal = surfaceNormal;

    const bool axisGiven =
        request.axis && std::isfinite(glm::length(*request.axis)) && glm::length(*request.axis) > 0.0f;
    const int axis = dominantAxis(axisGiven ? *request.axis : surfaceNormal);
    const auto [sAxis, tAxis] = projectedAxes(axis);
    if (planeNormal == glm::vec3(0.0f)) planeNormal[axis] = 1.0f;

    // Projected extents, in map units (double: the grid arithmetic must not round differently per face).
    double loS = INFINITY, hiS = -INFINITY, loT = INFINITY, hiT = -INFINITY;
    for (const bsp::DrawVert& v : vertices) {
        loS = std::min(loS, double(v.xyz[sAxis]));
        hiS = std::max(hiS, double(v.xyz[sAxis]));
        loT = std::min(loT, double(v.xyz[tAxis]));
        hiT = std::max(hiT, double(v.xyz[tAxis]));
    }
    double sampleSize = request.sampleSize;
    const auto fits = [&](double ss) {
        return luxelCount(loS, hiS, ss) <= pageSize && luxelCount(loT, hiT, ss) <= pageSize;
    };
    if (!fits(sampleSize)) {
        // (pageSize - 1) luxel steps must at least span the extent; grow from there until the rounding of
        // the grid ends also fits (pageSize - 3 steps always do, so this ends after a few steps).
        // Kept float-representable: grid.sampleSize is a float and must reproduce this grid.
        sampleSize = float(std::max(sampleSize, std::max(hiS - loS, hiT - loT) / double(pageSize - 1)));
        for (int step = 0; !fits(sampleSize); ++step) {
            if (step > 100000)
                throw std::logic_error(describe(bsp, request.surface) + ": cannot size lightmap");
            sampleSize = float(sampleSize * kSampleSizeGrowth);
        }
    }
    const double minS = std::floor(loS / sampleSize), minT = std::floor(loT / sampleSize);

    LuxelGrid grid;
    grid.surface = request.surface;
    grid.sampleSize = float(sampleSize);
    grid.width = int(luxelCount(loS, hiS, sampleSize));
    grid.height = int(luxelCount(loT, hiT, sampleSize));
    grid.planeNormal = planeNormal;
    grid.projectionAxis = axis;
    grid.vertexLuxel.reserve(vertices.size());
    for (const bsp::DrawVert& v : vertices)
        grid.vertexLuxel.emplace_back(float(double(v.xyz[sAxis]) / sampleSize - minS),
                                      float(double(v.xyz[tAxis]) / sampleSize - minT));

    // World origin: luxel (0, 0)'s centre moved along the projection axis onto the surface's plane.
    grid.worldOrigin[sAxis] = float(minS * sampleSize);
    grid.worldOrigin[tAxis] = float(minT * sampleSize);
    grid.worldOrigin[axis] = centroid[axis];
    if (std::abs(planeNormal[axis]) > 1e-6f)
        grid.worldOrigin[axis] -= (planeNormal[sAxis] * (grid.worldOrigin[sAxis] - centroid[sAxis]) +
                                   planeNormal[tAxis] * (grid.worldOrigin[tAxis] - centroid[tAxis])) /
                                  planeNormal[axis];
    grid.sVector[sAxis] = float(sampleSize);
    grid.tVector[tAxis] = float(sampleSize);

    // Triangles in luxel coordinates: luxel (i, j)'s centre is the point (i, j).
    std::vector<std::array<glm::vec2, 3>> flat;
    flat.reserve(triangles.size());
    for (const Triangle& t : triangles)
        flat.push_back({grid.vertexLuxel[t[0]], grid.vertexLuxel[t[1]], grid.vertexLuxel[t[2]]});

    const size_t luxels = size_t(grid.width) * grid.height;
    grid.position.assign(luxels, glm::vec3(0.0f));
    grid.normal.assign(luxels, glm::vec3(0.0f));
    grid.mapped.assign(luxels, 0);
    std::vector<int32_t> owner(luxels, -1);
    std::vector<glm::vec3> ownerWeights(luxels);

    // Rasterise each triangle over the luxels its box can reach: footprint coverage, and the first
    // triangle (in index order) that contains a luxel centre owns that luxel.
    for (size_t t = 0; t < flat.size(); ++t) {
        const auto& [a, b, c] = flat[t];
        const glm::vec2 lo = glm::min(a, glm::min(b, c)), hi = glm::max(a, glm::max(b, c));
        const int i0 = std::max(0, int(std::ceil(lo.x - 0.5f - kFootprintTolerance)));
        const int i1 = std::min(grid.width - 1, int(std::floor(hi.x + 0.5f + kFootprintTolerance)));
        const int j0 = std::max(0, int(std::ceil(lo.y - 0.5f - kFootprintTolerance)));
        const int j1 = std::min(grid.height - 1, int(std::floor(hi.y + 0.5f + kFootprintTolerance)));
        const float area2 = cross2(b - a, c - a);
        for (int j = j0; j <= j1; ++j) {
            for (int i = i0; i <= i1; ++i) {
                const glm::vec2 centre{float(i), float(j)};
                const size_t luxel = grid.index(i, j);
                if (!grid.mapped[luxel] && footprintMeetsTriangle(centre, a, b, c)) grid.mapped[luxel] = 1;
                if (owner[luxel] >= 0 || std::abs(area2) <= 1e-12f) continue;
                glm::vec3 w(cross2(b - centre, c - centre) / area2, cross2(c - centre, a - centre) / area2,
                            0.0f);
                w.z = 1.0f - w.x - w.y;
                if (w.x < -kInsideTolerance || w.y < -kInsideTolerance || w.z < -kInsideTolerance) continue;
                w = glm::max(w, glm::vec3(0.0f));
                owner[luxel] = int32_t(t);
                ownerWeights[luxel] = w / (w.x + w.y + w.z);
            }
        }
    }

    // Centres outside every triangle sample the nearest point of the surface, never off it.
    TriangleBuckets buckets(grid.width, grid.height, flat);
    for (int j = 0; j < grid.height; ++j) {
        for (int i = 0; i < grid.width; ++i) {
            const size_t luxel = grid.index(i, j);
            if (owner[luxel] < 0) {
                const auto [t, closest] = buckets.nearest(glm::vec2(float(i), float(j)));
                owner[luxel] = int32_t(t);
                ownerWeights[luxel] = closest.weights;
            }
            const Triangle& tri = triangles[size_t(owner[luxel])];
            const glm::vec3 w = ownerWeights[luxel];
            glm::vec3 position(0.0f), normal(0.0f);
            for (int k = 0; k < 3; ++k) {
                position += w[k] * vec3Of(vertices[tri[k]].xyz);
                normal += w[k] * vec3Of(vertices[tri[k]].normal);
            }
            normal = safeNormalize(normal);
            grid.position[luxel] = position;
            grid.normal[luxel] = normal == glm::vec3(0.0f) ? planeNormal : normal;
        }
    }

    // Luxels on the surface's boundary sample the centroid of the part of their footprint that lies on
    // the surface. A centre exactly on an edge where walls meet sees the adjacent walls edge-on and gets
    // a fraction of the light (q3map2's dark outer ring); the covered part's centroid does not.
    auto inside = [&](glm::vec2 p) { return buckets.contains(p); };
    grid.samplePosition = grid.position;
    for (int j = 0; j < grid.height; ++j) {
        for (int i = 0; i < grid.width; ++i) {
            const size_t luxel = grid.index(i, j);
            if (!grid.mapped[luxel]) continue;
            const glm::vec2 centre{float(i), float(j)};
            bool interior = true;
            for (glm::vec2 corner : {glm::vec2(-0.45f, -0.45f), glm::vec2(0.45f, -0.45f), glm::vec2(-0.45f, 0.45f),
                                     glm::vec2(0.45f, 0.45f)})
                interior = interior && inside(centre + corner);
            if (interior) continue;
            glm::vec2 sum(0.0f);
            int covered = 0;
            for (int b = 0; b < 4; ++b)
                for (int a = 0; a < 4; ++a) {
                    const glm::vec2 p = centre + glm::vec2(float(a) - 1.5f, float(b) - 1.5f) * 0.25f;
                    if (inside(p)) {
                        sum += p;
                        ++covered;
                    }
                }
            if (covered == 0 || covered == 16) continue;
            const auto [t, closest] = buckets.nearest(sum / float(covered));
            const Triangle& tri = triangles[size_t(t)];
            glm::vec3 position(0.0f);
            for (int k = 0; k < 3; ++k)
                position += closest.weights[k] * vec3Of(vertices[tri[k]].xyz);
            grid.samplePosition[luxel] = position;
        }
    }
    return grid;
}

LuxelGrid patchGrid(const bsp::Bsp& bsp, const LightmapRequest& request, int pageSize) {
    const bsp::Surface& surface = bsp.surfaces[request.surface];
    const std::span<const bsp::DrawVert> controls(&bsp.drawVerts[size_t(surface.firstVert)],
                                                  size_t(surface.numVerts));
    const int controlWidth = surface.patchWidth, controlHeight = surface.patchHeight;
    const glm::vec2 arc = patchArcLengths(controls, controlWidth, controlHeight);
    const auto luxels = [&](float length) {
        const double count = std::ceil(double(length) / double(request.sampleSize)) + 1.0;
        return std::isfinite(count) ? int(std::clamp(count, 2.0, double(pageSize))) : pageSize;
    };

    LuxelGrid grid;
    grid.surface = request.surface;
    grid.width = luxels(arc.x);
    grid.height = luxels(arc.y);
    // The spacing actually achieved along the longest curves, where the page size capped the grid.
    grid.sampleSize =
        std::max({request.sampleSize, arc.x / float(grid.width - 1), arc.y / float(grid.height - 1)});
    const float spansU = float(controlWidth - 1) / 2.0f, spansV = float(controlHeight - 1) / 2.0f;
    const size_t count = size_t(grid.width) * grid.height;
    grid.position.resize(count);
    grid.normal.resize(count);
    grid.mapped.assign(count, 1);
    for (int j = 0; j < grid.height; ++j) {
        for (int i = 0; i < grid.width; ++i) {
            const float u = float(i) / float(grid.width - 1) * spansU;
            const float v = float(j) / float(grid.height - 1) * spansV;
            const PatchPoint p = evaluatePatch(controls, controlWidth, controlHeight, u, v);
            grid.position[grid.index(i, j)] = p.position;
            grid.normal[grid.index(i, j)] = p.normal;
        }
    }
    // Control lightmap coordinates linear in the control index make the Bezier interpolation of st linear
    // in (u, v), so luxel i's parameter lands on texel centre i.
    grid.vertexLuxel.reserve(controls.size());
    for (int b = 0; b < controlHeight; ++b)
        for (int a = 0; a < controlWidth; ++a)
            grid.vertexLuxel.emplace_back(float(a) / float(controlWidth - 1) * float(grid.width - 1),
                                          float(b) / float(controlHeight - 1) * float(grid.height - 1));
    grid.samplePosition = grid.position;
    return grid;
}

// One page's skyline: the lowest free row over each run of columns, left to right, covering the page.
class SkylinePage {
  public:
    explicit SkylinePage(int size) : size_(size), skyline_{{0, 0, size}} {}

    // The position where a width × height rectangle resting on the skyline wastes the least area below
    // it (ties: lower, then further left). Candidates start at each segment's left end.
    std::optional<std::array<int, 2>> find(int width, int height) {
        if (width >= failedWidth_ && height >= failedHeight_) return std::nullopt;
        std::optional<std::array<int, 2>> best;
        int64_t bestWaste = 0;
        for (size_t s = 0; s < skyline_.size(); ++s) {
            const int x = skyline_[s].x;
            if (x + width > size_) break;
            int y = 0;
            size_t end = s;
            for (; end < skyline_.size() && skyline_[end].x < x + width; ++end) y = std::max(y, skyline_[end].y);
            if (y + height > size_) continue;
            int64_t waste = 0;
            for (size_t k = s; k < end; ++k) {
                const int overlap = std::min(skyline_[k].x + skyline_[k].width, x + width) - skyline_[k].x;
                waste += int64_t(overlap) * (y - skyline_[k].y);
            }
            if (!best || waste < bestWaste || (waste == bestWaste && y < (*best)[1])) {
                best = std::array<int, 2>{x, y};
                bestWaste = waste;
            }
        }
        if (!best) {
            // The page only fills up, so nothing at least this large will fit later either.
            failedWidth_ = width;
            failedHeight_ = height;
        }
        return best;
    }

    void place(std::array<int, 2> at, int width, int height) {
        const int x0 = at[0], x1 = at[0] + width;
        std::vector<Segment> next;
        next.reserve(skyline_.size() + 2);
        bool inserted = false;
        for (const Segment& s : skyline_) {
            const int end = s.x + s.width;
            if (end <= x0 || s.x >= x1) {
                if (s.x >= x1 && !inserted) {
                    next.push_back({x0, at[1] + height, width});
                    inserted = true;
                }
                next.push_back(s);
                continue;
            }
            if (s.x < x0) next.push_back({s.x, s.y, x0 - s.x});
            if (!inserted) {
                next.push_back({x0, at[1] + height, width});
                inserted = true;
            }
            if (end > x1) next.push_back({x1, s.y, end - x1});
        }
        skyline_.clear();
        for (const Segment& s : next) {
            if (!skyline_.empty() && skyline_.back().y == s.y)
                skyline_.back().width += s.width;
            else
                skyline_.push_back(s);
        }
    }

  private:
    struct Segment {
        int x, y, width;
    };
    int size_;
    std::vector<Segment> skyline_;
    int failedWidth_ = INT_MAX, failedHeight_ = INT_MAX;
};

int packGrids(std::vector<LuxelGrid>& grids, int pageSize) {
    std::vector<size_t> order(grids.size());
    std::iota(order.begin(), order.end(), size_t(0));
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        const LuxelGrid &ga = grids[a], &gb = grids[b];
        if (ga.height != gb.height) return ga.height > gb.height;
        if (ga.width != gb.width) return ga.width > gb.width;
        if (ga.surface != gb.surface) return ga.surface < gb.surface;
        return a < b;
    });
    std::vector<SkylinePage> pages;
    for (size_t index : order) {
        LuxelGrid& grid = grids[index];
        bool placed = false;
        for (size_t page = 0; page < pages.size() && !placed; ++page) {
            if (const auto at = pages[page].find(grid.width, grid.height)) {
                pages[page].place(*at, grid.width, grid.height);
                grid.page = int(page);
                grid.x = (*at)[0];
                grid.y = (*at)[1];
                placed = true;
            }
        }
        if (!placed) {
            pages.emplace_back(pageSize);
            pages.back().place({0, 0}, grid.width, grid.height);
            grid.page = int(pages.size() - 1);
            grid.x = grid.y = 0;
        }
    }
    return int(pages.size());
}

} // namespace

LightmapLayout allocateLightmaps(const bsp::Bsp& bsp, std::span<const LightmapRequest> requests,
                                 int pageSize) {
    if (pageSize < 4) throw std::invalid_argument("lightmap page size " + std::to_string(pageSize) + " < 4");
    for (const LightmapRequest& request : requests)
        checkRequest(bsp, request);

    LightmapLayout layout;
    layout.pageSize = pageSize;
    layout.grids.resize(requests.size());
    tbb::parallel_for(size_t(0), requests.size(), [&](size_t k) {
        const LightmapRequest& request = requests[k];
        layout.grids[k] = bsp.surfaces[request.surface].surfaceType == bsp::SurfacePatch
                              ? patchGrid(bsp, request, pageSize)
                              : projectedGrid(bsp, request, pageSize);
    });
    layout.numPages = packGrids(layout.grids, pageSize);
    return layout;
}

double layoutFillRatio(const LightmapLayout& layout) {
    if (layout.numPages <= 0) return 0.0;
    double used = 0.0;
    for (const LuxelGrid& grid : layout.grids)
        used += double(grid.width) * grid.height;
    return used / (double(layout.numPages) * layout.pageSize * layout.pageSize);
}

void applyLightmapLayout(bsp::Bsp& bsp, const LightmapLayout& layout) {
    const float page = float(layout.pageSize);
    for (const LuxelGrid& grid : layout.grids) {
        if (grid.surface < 0 || size_t(grid.surface) >= bsp.surfaces.size())
            throw std::invalid_argument("lightmap layout names surface " + std::to_string(grid.surface) +
                                        " of " + std::to_string(bsp.surfaces.size()));
        bsp::Surface& s = bsp.surfaces[grid.surface];
        if (grid.page < 0 || grid.vertexLuxel.size() != size_t(s.numVerts) || s.firstVert < 0 ||
            size_t(s.firstVert) + size_t(s.numVerts) > bsp.drawVerts.size())
            throw std::invalid_argument(describe(bsp, grid.surface) + ": lightmap layout does not match it");
        s.lightmapNum = grid.page;
        s.lightmapX = grid.x;
        s.lightmapY = grid.y;
        s.lightmapWidth = grid.width;
        s.lightmapHeight = grid.height;
        if (s.surfaceType == bsp::SurfacePatch) {
            // The BSP stage stores the patch's LOD group bounds here (shared by neighbouring patches so they
            // tessellate alike); keep them, and only fill in the patch's own bounds where there are none.
            const bool unset = std::all_of(&s.lightmapVecs[0][0], &s.lightmapVecs[0][0] + 6,
                                           [](float f) { return f == 0.0f; });
            if (unset) {
                for (int axis = 0; axis < 3; ++axis) {
                    s.lightmapVecs[0][axis] = INFINITY;
                    s.lightmapVecs[1][axis] = -INFINITY;
                }
                for (int k = 0; k < s.numVerts; ++k) {
                    const bsp::DrawVert& v = bsp.drawVerts[size_t(s.firstVert) + k];
                    for (int axis = 0; axis < 3; ++axis) {
                        s.lightmapVecs[0][axis] = std::min(s.lightmapVecs[0][axis], v.xyz[axis]);
                        s.lightmapVecs[1][axis] = std::max(s.lightmapVecs[1][axis], v.xyz[axis]);
                    }
                }
            }
        } else {
            const float inverseArea = 1.0f / (grid.sampleSize * grid.sampleSize);
            for (int axis = 0; axis < 3; ++axis) {
                s.lightmapOrigin[axis] = grid.worldOrigin[axis];
                s.lightmapVecs[0][axis] = grid.sVector[axis] * inverseArea;
                s.lightmapVecs[1][axis] = grid.tVector[axis] * inverseArea;
                s.lightmapVecs[2][axis] = grid.planeNormal[axis];
            }
        }
        for (int k = 0; k < s.numVerts; ++k) {
            bsp::DrawVert& v = bsp.drawVerts[size_t(s.firstVert) + k];
            v.lightmap[0] = (float(grid.x) + grid.vertexLuxel[size_t(k)].x + 0.5f) / page;
            v.lightmap[1] = (float(grid.y) + grid.vertexLuxel[size_t(k)].y + 0.5f) / page;
        }
    }
}

} // namespace q3l
