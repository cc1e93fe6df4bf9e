#include "q3light/lightmap_alloc.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <tbb/parallel_for.h>

#include "bsp/vec_math.h"
#include "q3light/lightmap_pack.h"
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
// q3map2's EQUAL_EPSILON: lightmap axes and planes that agree this closely are the same.
constexpr double kSameEpsilon = 0.001;
// q3map2's tessellation never grows a patch mesh to this many columns or rows (MAX_EXPANDED_AXIS).
constexpr int kMaxTessellation = 128;
// Mesh columns (rows) that deviate less than this from a straight line through their neighbours, in map
// units, are dropped before a patch is measured (q3map2's RemoveLinearMeshColumnsRows).
constexpr float kLinearTolerance = 0.1f;

float cross2(glm::vec2 a, glm::vec2 b) {
    return a.x * b.y - a.y * b.x;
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

// Whether the closed square of side 2 · half (default: 1 + tolerance) centred on `centre` meets the triangle
// (separating axis test; zero-length edges give no axis, so slivers and points work too).
bool footprintMeetsTriangle(glm::vec2 centre, glm::vec2 a, glm::vec2 b, glm::vec2 c,
                            float half = 0.5f + kFootprintTolerance) {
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

    // Calls f(triangle index) once for each triangle whose box may reach the box [lo, hi].
    template <class F> void forEachNear(glm::vec2 lo, glm::vec2 hi, F&& f) {
        ++query_;
        for (int y = bucketOf(lo.y, rows_); y <= bucketOf(hi.y, rows_); ++y)
            for (int x = bucketOf(lo.x, columns_); x <= bucketOf(hi.x, columns_); ++x)
                for (uint32_t t : cells_[size_t(y) * columns_ + x]) {
                    if (visited_[t] == query_) continue;
                    visited_[t] = query_;
                    f(t);
                }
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

// The triangles a projected grid is sampled on, and the points whose grid positions become vertexLuxel.
struct SampleMesh {
    std::vector<glm::vec3> positions, normals; // per mesh vertex
    std::vector<Triangle> triangles;           // over the mesh vertices
    std::vector<glm::vec3> anchors;            // the surface's vertices (a patch: its controls), in order
    bool tessellated = false;                  // a patch's: the engine draws its own tessellation
};

SampleMesh faceMesh(const bsp::Bsp& bsp, const bsp::Surface& s) {
    SampleMesh mesh;
    for (int k = 0; k < s.numVerts; ++k) {
        const bsp::DrawVert& v = bsp.drawVerts[size_t(s.firstVert) + k];
        mesh.positions.push_back(bsp::toVec3(v.xyz));
        mesh.normals.push_back(bsp::toVec3(v.normal));
    }
    mesh.triangles = surfaceTriangles(bsp, s);
    mesh.anchors = mesh.positions;
    return mesh;
}

std::span<const bsp::DrawVert> surfaceVertices(const bsp::Bsp& bsp, const bsp::Surface& s) {
    return {&bsp.drawVerts[size_t(s.firstVert)], size_t(s.numVerts)};
}

// A patch's tessellation with chords of about a luxel (2 to 8 per subpatch edge).
SampleMesh patchMesh(const bsp::Bsp& bsp, const bsp::Surface& s, double sampleSize) {
    const auto controls = surfaceVertices(bsp, s);
    const glm::vec2 arc = patchArcLengths(controls, s.patchWidth, s.patchHeight);
    const float spanLength =
        std::max(arc.x / float((s.patchWidth - 1) / 2), arc.y / float((s.patchHeight - 1) / 2));
    const double segments = std::ceil(double(spanLength) / sampleSize);
    const int subdivisions = std::isfinite(segments) ? int(std::clamp(segments, 2.0, 8.0)) : 8;
    const PatchMesh tessellated = tessellatePatch(controls, s.patchWidth, s.patchHeight, subdivisions);
    SampleMesh mesh;
    for (const PatchPoint& p : tessellated.vertices) {
        mesh.positions.push_back(p.position);
        mesh.normals.push_back(p.normal);
    }
    for (size_t k = 0; k + 2 < tessellated.indices.size(); k += 3)
        mesh.triangles.push_back(
            {tessellated.indices[k], tessellated.indices[k + 1], tessellated.indices[k + 2]});
    for (const bsp::DrawVert& v : controls)
        mesh.anchors.push_back(bsp::toVec3(v.xyz));
    mesh.tessellated = true;
    return mesh;
}

// What grouping and gridding need to know of one request.
struct SurfaceShape {
    int surface = -1, shader = -1, model = 0;
    bool receiveShadows = true;
    glm::vec3 ambient{0.0f};
    float brightness = 1.0f;
    double sampleSize = 16.0;
    bool curved = false;        // a patch without a lightmap axis: a parameter-space grid of its own
    int axis = 2;               // projection axis (projected grids)
    glm::vec3 axisVector{0.0f}; // the signed unit axis surfaces must share (q3map2's lightmapAxis)
    bool hasPlane = false;      // the BSP gives a plane (lightmapVecs[2]): the surface may merge
    glm::vec3 plane{0.0f};      // that plane's normal and distance (through the first vertex)
    double planeDistance = 0.0;
    glm::dvec3 lo{0.0}, hi{0.0}; // bounds of its vertices (a patch: its controls)
    glm::vec3 gridNormal{0.0f};  // LuxelGrid::planeNormal
    glm::vec3 centroid{0.0f};    // of its vertices
};

} // namespace

bool LuxelGrid::ring(int i, int j) const {
    if (!onLattice() || mapped[index(i, j)]) return false;
    for (int b = std::max(j - 1, 0); b <= std::min(j + 1, height - 1); ++b)
        for (int a = std::max(i - 1, 0); a <= std::min(i + 1, width - 1); ++a)
            if (mapped[index(a, b)]) return true;
    return false;
}

glm::vec3 LuxelGrid::latticeCentre(int i, int j) const {
    if (!onLattice()) return position[index(i, j)];
    return latticePoint(float(i), float(j));
}

glm::vec3 LuxelGrid::latticePoint(float u, float v) const {
    const int k = projectionAxis;
    glm::vec3 c = worldOrigin + sVector * u + tVector * v;
    // worldOrigin lies on the plane; move the lattice point along axis k back onto it.
    c[k] -= glm::dot(planeNormal, c - worldOrigin) / planeNormal[k];
    return c;
}

namespace {

// The signed world axis nearest to v (q3map2's CalcLightmapAxis: z wins ties, then x).
glm::vec3 signedAxis(glm::vec3 v) {
    glm::vec3 axis(0.0f);
    if (v == glm::vec3(0.0f)) return axis;
    const int k = dominantAxis(v);
    axis[k] = v[k] > 0.0f ? 1.0f : -1.0f;
    return axis;
}

SurfaceShape surfaceShape(const bsp::Bsp& bsp, const LightmapRequest& request, int model) {
    const bsp::Surface& s = bsp.surfaces[size_t(request.surface)];
    SurfaceShape shape;
    shape.surface = request.surface;
    shape.shader = s.shaderNum;
    shape.model = request.entity >= 0 ? request.entity : model;
    shape.receiveShadows = request.receiveShadows;
    shape.ambient = request.ambient;
    shape.brightness = request.brightness;
    shape.sampleSize = request.sampleSize;
    const bool axisGiven =
        request.axis && std::isfinite(glm::length(*request.axis)) && glm::length(*request.axis) > 0.0f;
    shape.curved = s.surfaceType == bsp::SurfacePatch && !axisGiven;

    const auto vertices = surfaceVertices(bsp, s);
    glm::vec3 averageNormal(0.0f);
    shape.lo = glm::dvec3(INFINITY);
    shape.hi = glm::dvec3(-INFINITY);
    for (const bsp::DrawVert& v : vertices) {
        averageNormal += bsp::toVec3(v.normal);
        shape.centroid += bsp::toVec3(v.xyz);
        shape.lo = glm::min(shape.lo, glm::dvec3(bsp::toVec3(v.xyz)));
        shape.hi = glm::max(shape.hi, glm::dvec3(bsp::toVec3(v.xyz)));
    }
    averageNormal /= float(vertices.size());
    shape.centroid /= float(vertices.size());
    const glm::vec3 bspPlane = bsp::toVec3(s.lightmapVecs[2]);
    if (glm::length(bspPlane) > 0.0f && std::isfinite(glm::length(bspPlane))) {
        shape.hasPlane = true;
        shape.plane = bspPlane;
        shape.planeDistance = glm::dot(glm::dvec3(bsp::toVec3(vertices[0].xyz)), glm::dvec3(bspPlane));
    }

    glm::vec3 planeNormal(0.0f);
    if (s.surfaceType == bsp::SurfacePatch) {
        // A planar patch keeps the BSP stage's plane; a curved one has none.
        if (shape.hasPlane) planeNormal = bsp::safeNormalize(bspPlane);
    } else {
        glm::vec3 geometricNormal(0.0f);
        for (const Triangle& t : surfaceTriangles(bsp, s)) {
            const glm::vec3 a = bsp::toVec3(vertices[t[0]].xyz), b = bsp::toVec3(vertices[t[1]].xyz);
            const glm::vec3 c = bsp::toVec3(vertices[t[2]].xyz);
            geometricNormal -= glm::cross(b - a, c - a); // BSP front faces wind clockwise seen from the front
        }
        planeNormal = bsp::safeNormalize(geometricNormal);
    }
    if (glm::dot(planeNormal, averageNormal) < 0.0f) planeNormal = -planeNormal;
    // Mean of unit normals: short only where they disagree wildly; then the triangles decide.
    const glm::vec3 surfaceNormal =
        glm::length(averageNormal) > 0.1f ? glm::normalize(averageNormal) : planeNormal;
    if (s.surfaceType != bsp::SurfacePatch && planeNormal == glm::vec3(0.0f)) planeNormal = surfaceNormal;
    shape.axisVector = axisGiven ? *request.axis : signedAxis(surfaceNormal);
    shape.axis = dominantAxis(axisGiven ? *request.axis : surfaceNormal);
    if (s.surfaceType != bsp::SurfacePatch && planeNormal == glm::vec3(0.0f)) planeNormal[shape.axis] = 1.0f;
    shape.gridNormal = planeNormal;
    return shape;
}

bool nearlyEqual(glm::vec3 a, glm::vec3 b) {
    return std::abs(a.x - b.x) < kSameEpsilon && std::abs(a.y - b.y) < kSameEpsilon &&
           std::abs(a.z - b.z) < kSameEpsilon;
}

// The attributes that must agree before bounds and planes are looked at (not the shader: q3map2 merges
// coplanar surfaces of different shaders).
bool sameKind(const SurfaceShape& a, const SurfaceShape& b) {
    return a.model == b.model && a.sampleSize == b.sampleSize && !a.curved && !b.curved &&
           nearlyEqual(a.axisVector, b.axisVector) && a.receiveShadows == b.receiveShadows &&
           a.ambient == b.ambient && a.brightness == b.brightness;
}

bool samePlane(const SurfaceShape& a, const SurfaceShape& b) {
    return a.hasPlane && b.hasPlane && nearlyEqual(a.plane, b.plane) &&
           std::abs(a.planeDistance - b.planeDistance) < kSameEpsilon;
}

bool boxesTouch(glm::dvec3 aLo, glm::dvec3 aHi, glm::dvec3 bLo, glm::dvec3 bHi) {
    return bHi.x >= aLo.x && bHi.y >= aLo.y && bHi.z >= aLo.z && bLo.x <= aHi.x && bLo.y <= aHi.y &&
           bLo.z <= aHi.z;
}

// q3map2's order of surfaces for merging (CompareSurfaceInfo): shader (q3map2: by its shader records'
// addresses; here by the BSP's shader index), sample size and axis (descending), planar ones first, plane
// normal and distance, lowest corner (all descending).
bool mergeOrder(const SurfaceShape& a, const SurfaceShape& b) {
    if (a.shader != b.shader) return a.shader < b.shader;
    if (a.sampleSize != b.sampleSize) return a.sampleSize > b.sampleSize;
    for (int k = 0; k < 3; ++k)
        if (a.axisVector[k] != b.axisVector[k]) return a.axisVector[k] > b.axisVector[k];
    if (a.hasPlane != b.hasPlane) return a.hasPlane;
    if (a.hasPlane) {
        for (int k = 0; k < 3; ++k)
            if (a.plane[k] != b.plane[k]) return a.plane[k] > b.plane[k];
        if (a.planeDistance != b.planeDistance) return a.planeDistance > b.planeDistance;
    }
    for (int k = 0; k < 3; ++k)
        if (a.lo[k] != b.lo[k]) return a.lo[k] > b.lo[k];
    return a.surface < b.surface;
}

// Surfaces (indices into shapes) sharing one raw lightmap, and that raw lightmap's bounds.
struct RawGroup {
    std::vector<size_t> members;
    glm::dvec3 lo, hi;
};

// q3map2's exhaustive merge: in merge order, each surface not yet taken starts a raw lightmap, which then
// takes, pass after pass until none joins, every later surface of the same kind and plane whose bounds
// touch the raw lightmap's bounds so far.
std::vector<RawGroup> groupSurfaces(const std::vector<SurfaceShape>& shapes) {
    std::vector<size_t> order(shapes.size());
    std::iota(order.begin(), order.end(), size_t(0));
    std::sort(order.begin(), order.end(),
              [&](size_t a, size_t b) { return mergeOrder(shapes[a], shapes[b]); });
    // Candidates: later surfaces with a plane of the same model and axis (lightmap axes are world axes, so
    // rounding them to 1/1000 keeps equal ones together), each class in merge order.
    std::vector<size_t> position(shapes.size());
    for (size_t n = 0; n < order.size(); ++n)
        position[order[n]] = n;
    const auto classKey = [&](const SurfaceShape& s) {
        const auto round = [](float v) { return int64_t(std::lround(double(v) * 1000.0)); };
        return std::array<int64_t, 4>{int64_t(s.model), round(s.axisVector.x), round(s.axisVector.y),
                                      round(s.axisVector.z)};
    };
    std::map<std::array<int64_t, 4>, std::vector<size_t>> classes;
    for (size_t n = 0; n < order.size(); ++n)
        if (shapes[order[n]].hasPlane && !shapes[order[n]].curved)
            classes[classKey(shapes[order[n]])].push_back(order[n]);

    std::vector<uint8_t> taken(shapes.size(), 0);
    std::vector<RawGroup> groups;
    for (size_t n = 0; n < order.size(); ++n) {
        const size_t seed = order[n];
        if (taken[seed]) continue;
        taken[seed] = 1;
        RawGroup group{{seed}, shapes[seed].lo, shapes[seed].hi};
        const SurfaceShape& first = shapes[seed];
        std::vector<size_t> candidates;
        if (first.hasPlane && !first.curved)
            for (size_t j : classes[classKey(first)])
                if (position[j] > n && !taken[j] && sameKind(first, shapes[j]) && samePlane(first, shapes[j]))
                    candidates.push_back(j);
        for (bool added = true; added;) {
            added = false;
            for (size_t j : candidates) {
                const SurfaceShape& other = shapes[j];
                if (taken[j] || !boxesTouch(group.lo, group.hi, other.lo, other.hi)) continue;
                taken[j] = 1;
                group.members.push_back(j);
                group.lo = glm::min(group.lo, other.lo);
                group.hi = glm::max(group.hi, other.hi);
                added = true;
            }
        }
        std::sort(group.members.begin(), group.members.end());
        groups.push_back(std::move(group));
    }
    return groups;
}

// q3map2's sample size for a raw lightmap: the requested one, grown by whole map units until the bounds
// span at most pageSize luxels along each of the three world axes.
double rawSampleSize(double requested, glm::dvec3 lo, glm::dvec3 hi, int pageSize) {
    const auto fits = [&](double ss) {
        for (int k = 0; k < 3; ++k)
            if (luxelCount(lo[k], hi[k], ss) > pageSize) return false;
        return true;
    };
    if (fits(requested)) return requested;
    // Below extent / (pageSize - 1) nothing fits; start from the last whole step under it.
    const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
    double ss = requested + std::max(0.0, std::floor(extent / double(pageSize - 1) - requested));
    for (int step = 0; !fits(ss); ++step, ss += 1.0)
        if (step > 1000000 || !std::isfinite(ss))
            throw std::logic_error("lightmap bounds too large for any sample size");
    return ss;
}

// The lattice of a raw lightmap: its sample size and where its luxel (0, 0)'s centre lies along s and t
// (map units). As in q3map2, a raw lightmap with a plane starts at the low corner of its bounds (a surface's
// lowest vertex sits on a luxel centre), one without (a triangle soup) at the multiple of the sample size
// below it. The luxel counts are q3map2's either way (luxelCount).
struct Lattice {
    int axis = 2;
    double sampleSize = 16.0;
    double originS = 0.0, originT = 0.0;
};

// Rasterises the triangles (in luxel coordinates) over the luxels their boxes can reach: footprint
// coverage into grid.mapped, and the first triangle (in index order) containing a luxel centre owns it.
void rasteriseTriangles(LuxelGrid& grid, std::span<const std::array<glm::vec2, 3>> flat,
                        std::vector<int32_t>& owner, std::vector<glm::vec3>& ownerWeights) {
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
}

// The part of a luxel's footprint that a surface covers: its area (luxels²) and first moment.
struct Coverage {
    float area = 0.0f;
    glm::vec2 moment{0.0f};
};

// Adds the part of a triangle inside the unit square around `centre` (Sutherland-Hodgman clipping, then
// the polygon's area and centroid from the shoelace sums).
void addClippedTriangle(glm::vec2 centre, const std::array<glm::vec2, 3>& triangle, Coverage& out) {
    std::array<glm::vec2, 9> polygon{triangle[0], triangle[1], triangle[2]}, clipped{};
    int count = 3;
    for (int side = 0; side < 4 && count > 0; ++side) {
        const int axis = side / 2;
        const float sign = side % 2 == 0 ? 1.0f : -1.0f; // inside: sign * (p[axis] - bound) >= 0
        const float bound = centre[axis] - sign * 0.5f;
        int kept = 0;
        for (int k = 0; k < count; ++k) {
            const glm::vec2 p = polygon[size_t(k)], q = polygon[size_t((k + 1) % count)];
            const float dp = sign * (p[axis] - bound), dq = sign * (q[axis] - bound);
            if (dp >= 0.0f) clipped[size_t(kept++)] = p;
            if ((dp >= 0.0f) != (dq >= 0.0f) && kept < 9)
                clipped[size_t(kept++)] = p + (q - p) * (dp / (dp - dq));
        }
        polygon = clipped;
        count = kept;
    }
    float area2 = 0.0f;
    glm::vec2 moment6(0.0f);
    for (int k = 0; k < count; ++k) {
        const glm::vec2 p = polygon[size_t(k)], q = polygon[size_t((k + 1) % count)];
        const float c = cross2(p, q);
        area2 += c;
        moment6 += (p + q) * c;
    }
    if (area2 == 0.0f || !std::isfinite(area2)) return;
    const float sign = area2 > 0.0f ? 1.0f : -1.0f; // either winding
    out.area += 0.5f * area2 * sign;
    out.moment += moment6 / 6.0f * sign;
}

// Marks grid.read: the luxels that bilinear lookups at points of the triangles give weight, those whose
// texel centre lies less than one luxel from such a point along both axes (weights below the filtering
// precision of 1/256 left out).
void markRead(LuxelGrid& grid, std::span<const std::array<glm::vec2, 3>> flat) {
    constexpr float kReach = 1.0f - 1.0f / 256.0f;
    grid.read.assign(size_t(grid.width) * grid.height, 0);
    for (const auto& [a, b, c] : flat) {
        const glm::vec2 lo = glm::min(a, glm::min(b, c)), hi = glm::max(a, glm::max(b, c));
        const int i0 = std::max(0, int(std::ceil(lo.x - kReach))),
                  i1 = std::min(grid.width - 1, int(std::floor(hi.x + kReach)));
        const int j0 = std::max(0, int(std::ceil(lo.y - kReach))),
                  j1 = std::min(grid.height - 1, int(std::floor(hi.y + kReach)));
        for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i) {
                uint8_t& r = grid.read[grid.index(i, j)];
                if (!r && footprintMeetsTriangle(glm::vec2(float(i), float(j)), a, b, c, kReach)) r = 1;
            }
    }
}

// Marks grid.read as the mapped luxels and their 8 neighbours: where the engine's own tessellation of a
// patch may reach a little past ours.
void markReadAroundMapped(LuxelGrid& grid) {
    grid.read.assign(size_t(grid.width) * grid.height, 0);
    for (int j = 0; j < grid.height; ++j)
        for (int i = 0; i < grid.width; ++i) {
            bool near = false;
            for (int b = std::max(0, j - 1); b <= std::min(grid.height - 1, j + 1) && !near; ++b)
                for (int a = std::max(0, i - 1); a <= std::min(grid.width - 1, i + 1) && !near; ++a)
                    near = grid.mapped[grid.index(a, b)] != 0;
            grid.read[grid.index(i, j)] = near;
        }
}

// Luxels on the surface's boundary sample the centroid of the part of their footprint that lies on the
// surface (exactly, by clipping its triangles to the footprint). A centre exactly on an edge where walls
// meet sees the adjacent walls edge-on and gets a fraction of the light (q3map2's dark outer ring); the
// covered part's centroid does not, even on a strip thinner than a luxel.
void boundarySamples(LuxelGrid& grid, const SampleMesh& mesh, std::span<const std::array<glm::vec2, 3>> flat,
                     TriangleBuckets& buckets) {
    grid.samplePosition = grid.position;
    for (int j = 0; j < grid.height; ++j) {
        for (int i = 0; i < grid.width; ++i) {
            const size_t luxel = grid.index(i, j);
            if (!grid.mapped[luxel]) continue;
            const glm::vec2 centre{float(i), float(j)};
            bool interior = true; // the common case, quickly: all four corners on the surface
            for (glm::vec2 corner : {glm::vec2(-0.5f, -0.5f), glm::vec2(0.5f, -0.5f), glm::vec2(-0.5f, 0.5f),
                                     glm::vec2(0.5f, 0.5f)})
                interior = interior && buckets.contains(centre + corner);
            if (interior) continue;
            Coverage cover;
            buckets.forEachNear(centre - glm::vec2(0.5f), centre + glm::vec2(0.5f),
                                [&](uint32_t t) { addClippedTriangle(centre, flat[t], cover); });
            if (!(cover.area > 0.0f) || cover.area >= 1.0f - 1e-4f) continue;
            const auto [t, closest] = buckets.nearest(cover.moment / cover.area);
            const Triangle& tri = mesh.triangles[size_t(t)];
            glm::vec3 position(0.0f);
            for (int k = 0; k < 3; ++k)
                position += closest.weights[k] * mesh.positions[tri[k]];
            grid.samplePosition[luxel] = position;
        }
    }
}

// The grid of one surface on its raw lightmap's lattice, over the luxels its own vertices span.
LuxelGrid projectedGrid(const SurfaceShape& shape, const SampleMesh& mesh, const Lattice& lattice) {
    const int axis = lattice.axis;
    const auto [sAxis, tAxis] = projectedAxes(axis);
    const double ss = lattice.sampleSize;
    double loS = INFINITY, hiS = -INFINITY, loT = INFINITY, hiT = -INFINITY;
    for (const glm::vec3& p : mesh.anchors) {
        loS = std::min(loS, double(p[sAxis]));
        hiS = std::max(hiS, double(p[sAxis]));
        loT = std::min(loT, double(p[tAxis]));
        hiT = std::max(hiT, double(p[tAxis]));
    }
    // The grid starts at the lattice luxel at or below its lowest vertex and reaches the one at or above its
    // highest: the part of the raw lightmap its own vertices span.
    const double rawS = std::floor((loS - lattice.originS) / ss),
                 rawT = std::floor((loT - lattice.originT) / ss);
    const double originS = lattice.originS + rawS * ss, originT = lattice.originT + rawT * ss;

    LuxelGrid grid;
    grid.surface = shape.surface;
    grid.sampleSize = float(ss);
    grid.width = int(std::ceil((hiS - originS) / ss)) + 1;
    grid.height = int(std::ceil((hiT - originT) / ss)) + 1;
    grid.rawX = int(rawS);
    grid.rawY = int(rawT);
    grid.planeNormal = shape.gridNormal;
    grid.projectionAxis = axis;
    const auto luxelOf = [&](const glm::vec3& p) {
        return glm::vec2(float((double(p[sAxis]) - originS) / ss), float((double(p[tAxis]) - originT) / ss));
    };
    for (const glm::vec3& p : mesh.anchors)
        grid.vertexLuxel.push_back(luxelOf(p));

    // World origin: luxel (0, 0)'s centre moved along the projection axis onto the surface's plane.
    const glm::vec3 centroid = shape.centroid, planeNormal = shape.gridNormal;
    grid.worldOrigin[sAxis] = float(originS);
    grid.worldOrigin[tAxis] = float(originT);
    grid.worldOrigin[axis] = centroid[axis];
    if (std::abs(planeNormal[axis]) > 1e-6f)
        grid.worldOrigin[axis] -= (planeNormal[sAxis] * (grid.worldOrigin[sAxis] - centroid[sAxis]) +
                                   planeNormal[tAxis] * (grid.worldOrigin[tAxis] - centroid[tAxis])) /
                                  planeNormal[axis];
    grid.sVector[sAxis] = float(ss);
    grid.tVector[tAxis] = float(ss);

    // Triangles in luxel coordinates: luxel (i, j)'s centre is the point (i, j).
    std::vector<std::array<glm::vec2, 3>> flat;
    flat.reserve(mesh.triangles.size());
    for (const Triangle& t : mesh.triangles)
        flat.push_back(
            {luxelOf(mesh.positions[t[0]]), luxelOf(mesh.positions[t[1]]), luxelOf(mesh.positions[t[2]])});

    const size_t luxels = size_t(grid.width) * grid.height;
    grid.position.assign(luxels, glm::vec3(0.0f));
    grid.normal.assign(luxels, glm::vec3(0.0f));
    grid.mapped.assign(luxels, 0);
    std::vector<int32_t> owner(luxels, -1);
    std::vector<glm::vec3> ownerWeights(luxels);
    rasteriseTriangles(grid, flat, owner, ownerWeights);
    if (mesh.tessellated)
        markReadAroundMapped(grid);
    else
        markRead(grid, flat);

    // Centres outside every triangle sample the nearest point of the surface, never off it.
    TriangleBuckets buckets(grid.width, grid.height, flat);
    const glm::vec3 fallbackNormal =
        planeNormal != glm::vec3(0.0f) ? planeNormal : signedAxis(shape.axisVector);
    for (int j = 0; j < grid.height; ++j) {
        for (int i = 0; i < grid.width; ++i) {
            const size_t luxel = grid.index(i, j);
            if (owner[luxel] < 0) {
                const auto [t, closest] = buckets.nearest(glm::vec2(float(i), float(j)));
                owner[luxel] = int32_t(t);
                ownerWeights[luxel] = closest.weights;
            }
            const Triangle& tri = mesh.triangles[size_t(owner[luxel])];
            const glm::vec3 w = ownerWeights[luxel];
            glm::vec3 position(0.0f), normal(0.0f);
            for (int k = 0; k < 3; ++k) {
                position += w[k] * mesh.positions[tri[k]];
                normal += w[k] * mesh.normals[tri[k]];
            }
            normal = bsp::safeNormalize(normal);
            grid.position[luxel] = position;
            grid.normal[luxel] = normal == glm::vec3(0.0f) ? fallbackNormal : normal;
        }
    }
    boundarySamples(grid, mesh, flat, buckets);
    return grid;
}

// q3map2's estimate of a control curve's length (ExpandLongestCurve): 0 for short or straight ones, else
// eight chords between points a + (b - a)(1 - t) + (c - b) t, t = 0, 1/8, ..., 7/8, starting at a.
float controlCurveLength(glm::vec3 a, glm::vec3 b, glm::vec3 c) {
    const glm::vec3 ab = b - a, bc = c - b, ac = c - a;
    if (glm::length(ab) < 0.125f || glm::length(bc) < 0.125f || glm::length(ac) < 0.125f) return 0.0f;
    const glm::vec3 abUnit = glm::normalize(ab);
    if (glm::dot(abUnit, glm::normalize(bc)) > 0.99f && glm::dot(abUnit, glm::normalize(ac)) > 0.99f)
        return 0.0f;
    float length = 0.0f;
    glm::vec3 last = a;
    for (int i = 0; i < 8; ++i) {
        const float t = float(i) / 8.0f;
        const glm::vec3 p = a + ab * (1.0f - t) + bc * t;
        length += glm::length(p - last);
        last = p;
    }
    return length;
}

// q3map2's tessellation depth for measuring a patch (IterationsForCurve of its longest control curve, which
// the BSP stage takes over the control rows and columns that start a subpatch, the last ones excepted).
int patchIterations(std::span<const bsp::DrawVert> controls, int width, int height, int subdivisions) {
    float longest = 0.0f;
    const auto at = [&](int column, int row) {
        return bsp::toVec3(controls[size_t(row) * width + column].xyz);
    };
    for (int j = 0; j + 2 < width; j += 2)
        for (int i = 0; i + 2 < height; i += 2) {
            longest = std::max(longest, controlCurveLength(at(j, i), at(j + 1, i), at(j + 2, i)));
            longest = std::max(longest, controlCurveLength(at(j, i), at(j, i + 1), at(j, i + 2)));
        }
    int iterations = 0;
    while (iterations < 3 && float(subdivisions * 16 * (1 << iterations)) < longest)
        ++iterations;
    return iterations;
}

// Global patch parameters of q3map2's tessellation along one direction: `iterations` rounds of splitting
// each three-column span in two, while the mesh stays under kMaxTessellation columns. The odd columns of
// its result lie on the curve at these parameters, as do the even ones.
std::vector<float> tessellationParameters(int controls, int iterations) {
    std::vector<float> p(static_cast<size_t>(controls));
    for (int k = 0; k < controls; ++k)
        p[size_t(k)] = 0.5f * float(k);
    for (int it = 0; it < iterations; ++it)
        for (size_t j = 0; j + 2 < p.size(); j += 4) {
            if (p.size() + 2 >= size_t(kMaxTessellation)) break;
            p.insert(p.begin() + std::ptrdiff_t(j) + 1, 0.5f * (p[j] + p[j + 1]));
            p.insert(p.begin() + std::ptrdiff_t(j) + 3, 0.5f * (p[j + 2] + p[j + 3]));
        }
    return p;
}

float distanceToLine(glm::vec3 p, glm::vec3 a, glm::vec3 b) {
    const glm::vec3 d = bsp::safeNormalize(b - a);
    return glm::length(p - (a + d * glm::dot(p - a, d)));
}

// q3map2's patch lightmap lengths (AddPatchToRawLightmap): on its tessellation, less the columns and rows
// that are straight in every row (column), the sum over the columns of each one's longest chord, and over
// the rows likewise.
glm::vec2 patchLightmapLengths(std::span<const bsp::DrawVert> controls, int width, int height,
                               int subdivisions) {
    const int iterations = patchIterations(controls, width, height, subdivisions);
    const std::vector<float> us = tessellationParameters(width, iterations);
    const std::vector<float> vs = tessellationParameters(height, iterations);
    std::vector<std::vector<glm::vec3>> mesh(vs.size()); // [row][column]
    for (size_t r = 0; r < vs.size(); ++r)
        for (float u : us)
            mesh[r].push_back(evaluatePatch(controls, width, height, u, vs[r]).position);
    for (size_t c = 1; c + 1 < mesh[0].size();) {
        float deviation = 0.0f;
        for (const auto& row : mesh)
            deviation = std::max(deviation, distanceToLine(row[c], row[c - 1], row[c + 1]));
        if (deviation < kLinearTolerance) {
            for (auto& row : mesh)
                row.erase(row.begin() + std::ptrdiff_t(c));
        } else {
            ++c;
        }
    }
    for (size_t r = 1; r + 1 < mesh.size();) {
        float deviation = 0.0f;
        for (size_t c = 0; c < mesh[r].size(); ++c)
            deviation = std::max(deviation, distanceToLine(mesh[r][c], mesh[r - 1][c], mesh[r + 1][c]));
        if (deviation < kLinearTolerance)
            mesh.erase(mesh.begin() + std::ptrdiff_t(r));
        else
            ++r;
    }
    glm::vec2 length(0.0f);
    for (size_t c = 0; c + 1 < mesh[0].size(); ++c) {
        float longest = 0.0f;
        for (const auto& row : mesh)
            longest = std::max(longest, glm::distance(row[c], row[c + 1]));
        length.x += longest;
    }
    for (size_t r = 0; r + 1 < mesh.size(); ++r) {
        float longest = 0.0f;
        for (size_t c = 0; c < mesh[r].size(); ++c)
            longest = std::max(longest, glm::distance(mesh[r][c], mesh[r + 1][c]));
        length.y += longest;
    }
    return length;
}

LuxelGrid patchGrid(const bsp::Bsp& bsp, const LightmapRequest& request, int pageSize) {
    const bsp::Surface& surface = bsp.surfaces[request.surface];
    const auto controls = surfaceVertices(bsp, surface);
    const int controlWidth = surface.patchWidth, controlHeight = surface.patchHeight;
    const glm::vec2 length =
        patchLightmapLengths(controls, controlWidth, controlHeight, request.patchSubdivisions);
    const auto luxels = [&](float l, int controlCount) {
        const double count = std::ceil(double(l) / double(request.sampleSize)) + 1.0;
        const double atLeast =
            std::isfinite(count) ? std::max(count, double(controlCount)) : double(pageSize);
        return int(std::min(atLeast, double(pageSize)));
    };

    LuxelGrid grid;
    grid.surface = request.surface;
    grid.width = luxels(length.x, controlWidth);
    grid.height = luxels(length.y, controlHeight);
    // The spacing actually achieved along the measured lengths, where the page size capped the grid.
    grid.sampleSize =
        std::max({request.sampleSize, length.x / float(grid.width - 1), length.y / float(grid.height - 1)});
    const float spansU = float(controlWidth - 1) / 2.0f, spansV = float(controlHeight - 1) / 2.0f;
    const size_t count = size_t(grid.width) * grid.height;
    grid.position.resize(count);
    grid.normal.resize(count);
    grid.mapped.assign(count, 1);
    grid.read.assign(count, 1);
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

// Grids of one raw lightmap group, built on its lattice.
void buildGroup(const bsp::Bsp& bsp, std::span<const LightmapRequest> requests,
                const std::vector<SurfaceShape>& shapes, const RawGroup& group, int pageSize, int planarLimit,
                std::vector<LuxelGrid>& grids, RawLightmap& raw) {
    const SurfaceShape& first = shapes[group.members[0]];
    raw.grids.assign(group.members.begin(), group.members.end());
    if (first.curved) {
        LuxelGrid& grid = grids[group.members[0]];
        grid = patchGrid(bsp, requests[group.members[0]], pageSize);
        raw.width = grid.width;
        raw.height = grid.height;
        raw.sampleSize = grid.sampleSize;
    } else {
        const auto [sAxis, tAxis] = projectedAxes(first.axis);
        Lattice lattice;
        lattice.axis = first.axis;
        // Kept float-representable: grid.sampleSize is a float and must reproduce the lattice.
        lattice.sampleSize = double(float(rawSampleSize(first.sampleSize, group.lo, group.hi, planarLimit)));
        const double ss = lattice.sampleSize;
        lattice.originS = first.hasPlane ? group.lo[sAxis] : std::floor(group.lo[sAxis] / ss) * ss;
        lattice.originT = first.hasPlane ? group.lo[tAxis] : std::floor(group.lo[tAxis] / ss) * ss;
        raw.width = int(luxelCount(group.lo[sAxis], group.hi[sAxis], lattice.sampleSize));
        raw.height = int(luxelCount(group.lo[tAxis], group.hi[tAxis], lattice.sampleSize));
        raw.sampleSize = float(lattice.sampleSize);
        for (size_t m : group.members) {
            const bsp::Surface& s = bsp.surfaces[size_t(shapes[m].surface)];
            const SampleMesh mesh =
                s.surfaceType == bsp::SurfacePatch ? patchMesh(bsp, s, lattice.sampleSize) : faceMesh(bsp, s);
            grids[m] = projectedGrid(shapes[m], mesh, lattice);
            // q3map2's count covers every grid; this only guards against the last bit of rounding.
            raw.width = std::max(raw.width, grids[m].rawX + grids[m].width);
            raw.height = std::max(raw.height, grids[m].rawY + grids[m].height);
        }
    }
    for (size_t m : group.members)
        if (grids[m].rawX < 0 || grids[m].rawY < 0 || grids[m].rawX + grids[m].width > raw.width ||
            grids[m].rawY + grids[m].height > raw.height)
            throw std::logic_error(describe(bsp, grids[m].surface) + ": grid outside its raw lightmap");
    raw.used.assign(size_t(raw.width) * raw.height, 0);
    for (size_t m : group.members) {
        const LuxelGrid& grid = grids[m];
        for (int j = 0; j < grid.height; ++j)
            for (int i = 0; i < grid.width; ++i)
                if (grid.read[grid.index(i, j)]) raw.used[raw.index(grid.rawX + i, grid.rawY + j)] = 1;
    }
}

// Raw lightmaps in packing order: by shader name (a shader's surfaces share pages), then area (largest
// first), then index.
std::vector<size_t> packingOrder(const bsp::Bsp& bsp, const LightmapLayout& layout) {
    std::vector<size_t> order(layout.raws.size());
    std::iota(order.begin(), order.end(), size_t(0));
    std::vector<std::string> names(layout.raws.size());
    for (size_t r = 0; r < layout.raws.size(); ++r)
        names[r] = rawLightmapShader(bsp, layout, r);
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        if (const int c = names[a].compare(names[b]); c != 0) return c < 0;
        const int64_t areaA = int64_t(layout.raws[a].width) * layout.raws[a].height;
        const int64_t areaB = int64_t(layout.raws[b].width) * layout.raws[b].height;
        if (areaA != areaB) return areaA > areaB;
        return a < b;
    });
    return order;
}

} // namespace

std::string rawLightmapShader(const bsp::Bsp& bsp, const LightmapLayout& layout, size_t raw) {
    std::string first;
    for (int g : layout.raws[raw].grids) {
        std::string name = bsp.shaderName(layout.grids[size_t(g)].surface);
        if (first.empty() || name < first) first = std::move(name);
    }
    return first;
}

namespace {

// Where a grid's luxel (0, 0) lands, and whether its rows run down the page's columns.
struct GridPlacement {
    int page, x, y;
    bool transposed;
};

GridPlacement gridPlacement(const LuxelGrid& grid, const PagePlacement& at) {
    if (at.solid) return {at.page, at.x, at.y, false};
    return at.transposed ? GridPlacement{at.page, at.x + grid.rawY, at.y + grid.rawX, true}
                         : GridPlacement{at.page, at.x + grid.rawX, at.y + grid.rawY, false};
}

} // namespace

void placeGrids(LightmapLayout& layout) {
    for (const RawLightmap& raw : layout.raws)
        for (int g : raw.grids) {
            LuxelGrid& grid = layout.grids[size_t(g)];
            const GridPlacement at = gridPlacement(grid, raw.placement);
            grid.page = at.page;
            grid.x = at.x;
            grid.y = at.y;
            grid.transposed = at.transposed;
        }
}

LightmapLayout allocateLightmaps(const bsp::Bsp& bsp, std::span<const LightmapRequest> requests, int pageSize,
                                 int sizeLimit) {
    if (pageSize < 4) throw std::invalid_argument("lightmap page size " + std::to_string(pageSize) + " < 4");
    for (const LightmapRequest& request : requests)
        checkRequest(bsp, request);
    std::vector<int> modelOf(bsp.surfaces.size(), 0);
    for (size_t m = 0; m < bsp.models.size(); ++m)
        for (int32_t s = bsp.models[m].firstSurface;
             s < bsp.models[m].firstSurface + bsp.models[m].numSurfaces && s >= 0 &&
             size_t(s) < modelOf.size();
             ++s)
            modelOf[size_t(s)] = int(m);

    std::vector<SurfaceShape> shapes(requests.size());
    tbb::parallel_for(size_t(0), requests.size(), [&](size_t k) {
        shapes[k] = surfaceShape(bsp, requests[k], modelOf[size_t(requests[k].surface)]);
    });
    const std::vector<RawGroup> groups = groupSurfaces(shapes);

    LightmapLayout layout;
    layout.pageSize = pageSize;
    layout.sizeLimit = sizeLimit;
    layout.grids.resize(requests.size());
    layout.raws.resize(groups.size());
    const int planarLimit = sizeLimit > 0 ? std::min(pageSize, std::max(sizeLimit, 2)) : pageSize;
    tbb::parallel_for(size_t(0), groups.size(), [&](size_t g) {
        buildGroup(bsp, requests, shapes, groups[g], pageSize, planarLimit, layout.grids, layout.raws[g]);
    });
    for (size_t r = 0; r < layout.raws.size(); ++r)
        for (int g : layout.raws[r].grids)
            layout.grids[size_t(g)].raw = int(r);

    std::vector<Stamp> stamps;
    const std::vector<size_t> order = packingOrder(bsp, layout);
    for (size_t r : order)
        stamps.push_back({layout.raws[r].width, layout.raws[r].height, layout.raws[r].used});
    const StampPacking packed = packStamps(stamps, pageSize);
    for (size_t n = 0; n < order.size(); ++n) {
        PagePlacement& p = layout.raws[order[n]].placement;
        p.page = packed.placements[n].page;
        p.x = packed.placements[n].x;
        p.y = packed.placements[n].y;
        p.transposed = packed.placements[n].transposed;
    }
    layout.numPages = packed.numPages;
    placeGrids(layout);
    return layout;
}

double layoutFillRatio(const LightmapLayout& layout) {
    if (layout.numPages <= 0) return 0.0;
    double used = 0.0;
    for (const RawLightmap& raw : layout.raws)
        used += double(std::count(raw.used.begin(), raw.used.end(), uint8_t(1)));
    return used / (double(layout.numPages) * layout.pageSize * layout.pageSize);
}

int64_t rawLightmapLuxels(const LightmapLayout& layout) {
    int64_t luxels = 0;
    for (const RawLightmap& raw : layout.raws)
        luxels += int64_t(raw.width) * raw.height;
    return luxels;
}

namespace {

void checkValues(const LightmapLayout& layout, std::span<const std::vector<glm::vec3>> values) {
    if (values.size() != layout.grids.size())
        throw std::invalid_argument("stored lightmaps: " + std::to_string(values.size()) +
                                    " value sets for " + std::to_string(layout.grids.size()) + " grids");
    for (size_t g = 0; g < values.size(); ++g)
        if (values[g].size() != size_t(layout.grids[g].width) * layout.grids[g].height)
            throw std::invalid_argument("stored lightmaps: values do not match grid " + std::to_string(g));
}

// Whether two grids of one raw lightmap map a shared luxel with values more than `tolerance` apart.
bool disagree(const LuxelGrid& a, const std::vector<glm::vec3>& va, const LuxelGrid& b,
              const std::vector<glm::vec3>& vb, float tolerance) {
    const int x0 = std::max(a.rawX, b.rawX), x1 = std::min(a.rawX + a.width, b.rawX + b.width);
    const int y0 = std::max(a.rawY, b.rawY), y1 = std::min(a.rawY + a.height, b.rawY + b.height);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const size_t ka = a.index(x - a.rawX, y - a.rawY), kb = b.index(x - b.rawX, y - b.rawY);
            if (!a.mapped[ka] || !b.mapped[kb]) continue;
            const glm::vec3 d = glm::abs(va[ka] - vb[kb]);
            if (d.x > tolerance || d.y > tolerance || d.z > tolerance) return true;
        }
    return false;
}

std::vector<uint8_t> readLuxels(const RawLightmap& raw, const std::vector<LuxelGrid>& grids,
                                std::span<const int> members) {
    std::vector<uint8_t> used(size_t(raw.width) * raw.height, 0);
    for (int g : members) {
        const LuxelGrid& grid = grids[size_t(g)];
        for (int j = 0; j < grid.height; ++j)
            for (int i = 0; i < grid.width; ++i)
                if (grid.read[grid.index(i, j)]) used[raw.index(grid.rawX + i, grid.rawY + j)] = 1;
    }
    return used;
}

} // namespace

std::vector<StoredLightmap> storedLightmaps(const LightmapLayout& layout,
                                            std::span<const std::vector<glm::vec3>> values, float tolerance) {
    checkValues(layout, values);
    std::vector<std::vector<StoredLightmap>> parts(layout.raws.size());
    tbb::parallel_for(size_t(0), layout.raws.size(), [&](size_t r) {
        const RawLightmap& raw = layout.raws[r];
        for (int g : raw.grids) {
            const LuxelGrid& grid = layout.grids[size_t(g)];
            auto fits = [&](const StoredLightmap& part) {
                return std::none_of(part.grids.begin(), part.grids.end(), [&](int other) {
                    return disagree(grid, values[size_t(g)], layout.grids[size_t(other)],
                                    values[size_t(other)], tolerance);
                });
            };
            const auto part = std::find_if(parts[r].begin(), parts[r].end(), fits);
            if (part != parts[r].end())
                part->grids.push_back(g);
            else
                parts[r].push_back({int(r), {g}, {}});
        }
        for (StoredLightmap& part : parts[r])
            part.used =
                part.grids.size() == raw.grids.size() ? raw.used : readLuxels(raw, layout.grids, part.grids);
    });
    std::vector<StoredLightmap> out;
    for (std::vector<StoredLightmap>& list : parts)
        for (StoredLightmap& part : list)
            out.push_back(std::move(part));
    return out;
}

std::vector<glm::vec3> composeStoredLightmap(const LightmapLayout& layout, const StoredLightmap& stored,
                                             std::span<const std::vector<glm::vec3>> values) {
    checkValues(layout, values);
    const RawLightmap& raw = layout.raws[size_t(stored.raw)];
    const size_t count = size_t(raw.width) * raw.height;
    std::vector<glm::vec3> mappedSum(count, glm::vec3(0.0f)), readSum(count, glm::vec3(0.0f));
    std::vector<int> mapped(count, 0), read(count, 0);
    for (int g : stored.grids) {
        const LuxelGrid& grid = layout.grids[size_t(g)];
        for (int j = 0; j < grid.height; ++j)
            for (int i = 0; i < grid.width; ++i) {
                const size_t k = raw.index(grid.rawX + i, grid.rawY + j), l = grid.index(i, j);
                if (grid.mapped[l]) {
                    mappedSum[k] += values[size_t(g)][l];
                    ++mapped[k];
                } else if (grid.read[l]) {
                    readSum[k] += values[size_t(g)][l];
                    ++read[k];
                }
            }
    }
    std::vector<glm::vec3> out(count, glm::vec3(0.0f));
    for (size_t k = 0; k < count; ++k)
        if (mapped[k] > 0)
            out[k] = mappedSum[k] / float(mapped[k]);
        else if (read[k] > 0)
            out[k] = readSum[k] / float(read[k]);
    return out;
}

void applyLightmapLayout(bsp::Bsp& bsp, const LightmapLayout& layout) {
    std::vector<PagePlacement> placements;
    for (const LuxelGrid& grid : layout.grids)
        placements.push_back(grid.raw >= 0 && size_t(grid.raw) < layout.raws.size()
                                 ? layout.raws[size_t(grid.raw)].placement
                                 : PagePlacement{});
    applyLightmapLayout(bsp, layout, placements);
}

void applyLightmapLayout(bsp::Bsp& bsp, const LightmapLayout& layout,
                         std::span<const PagePlacement> gridPlacements) {
    if (gridPlacements.size() != layout.grids.size())
        throw std::invalid_argument("lightmap layout: " + std::to_string(gridPlacements.size()) +
                                    " placements for " + std::to_string(layout.grids.size()) + " grids");
    const float page = float(layout.pageSize);
    for (size_t gi = 0; gi < layout.grids.size(); ++gi) {
        const LuxelGrid& grid = layout.grids[gi];
        if (grid.surface < 0 || size_t(grid.surface) >= bsp.surfaces.size())
            throw std::invalid_argument("lightmap layout names surface " + std::to_string(grid.surface) +
                                        " of " + std::to_string(bsp.surfaces.size()));
        bsp::Surface& s = bsp.surfaces[grid.surface];
        const PagePlacement& raw = gridPlacements[gi];
        if (raw.page < 0 || grid.vertexLuxel.size() != size_t(s.numVerts) || s.firstVert < 0 ||
            size_t(s.firstVert) + size_t(s.numVerts) > bsp.drawVerts.size())
            throw std::invalid_argument(describe(bsp, grid.surface) + ": lightmap layout does not match it");
        const GridPlacement at = gridPlacement(grid, raw);
        s.lightmapNum = at.page;
        s.lightmapX = at.x;
        s.lightmapY = at.y;
        s.lightmapWidth = raw.solid ? 1 : at.transposed ? grid.height : grid.width;
        s.lightmapHeight = raw.solid ? 1 : at.transposed ? grid.width : grid.height;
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
            // vecs[0] and vecs[1] follow the page's x and y.
            const float inverseArea = 1.0f / (grid.sampleSize * grid.sampleSize);
            const glm::vec3 alongX = at.transposed ? grid.tVector : grid.sVector;
            const glm::vec3 alongY = at.transposed ? grid.sVector : grid.tVector;
            for (int axis = 0; axis < 3; ++axis) {
                s.lightmapOrigin[axis] = grid.worldOrigin[axis];
                s.lightmapVecs[0][axis] = alongX[axis] * inverseArea;
                s.lightmapVecs[1][axis] = alongY[axis] * inverseArea;
                s.lightmapVecs[2][axis] = grid.planeNormal[axis];
            }
        }
        for (int k = 0; k < s.numVerts; ++k) {
            bsp::DrawVert& v = bsp.drawVerts[size_t(s.firstVert) + k];
            glm::vec2 luxel = raw.solid ? glm::vec2(0.0f) : grid.vertexLuxel[size_t(k)];
            if (at.transposed) luxel = glm::vec2(luxel.y, luxel.x);
            v.lightmap[0] = (float(at.x) + luxel.x + 0.5f) / page;
            v.lightmap[1] = (float(at.y) + luxel.y + 0.5f) / page;
        }
    }
}

} // namespace q3l
