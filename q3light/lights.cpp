#include "q3light/lights.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <set>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include <array>
#include <optional>
#include <span>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>
#include <glm/trigonometric.hpp>
#include <spdlog/spdlog.h>

#include "q3light/patch.h"

namespace q3l {

namespace {

constexpr float kPi = glm::pi<float>();

bool finite(const glm::vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

glm::vec3 normalizeColor(glm::vec3 c) {
    const float m = std::max({c.x, c.y, c.z});
    return m > 0.0f ? c / m : glm::vec3(1.0f);
}

glm::vec3 sunDirection(float degrees, float elevation) {
    const float az = glm::radians(degrees), el = glm::radians(elevation);
    return glm::normalize(glm::vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)));
}

// `count` directions spread within `deviance` degrees of `axis`, deterministic (golden-angle spiral).
std::vector<glm::vec3> jitteredDirections(const glm::vec3& axis, float devianceDegrees, int count) {
    std::vector<glm::vec3> out;
    if (count <= 1 || devianceDegrees <= 0.0f) return {axis};
    const glm::vec3 up = std::abs(axis.z) < 0.9f ? glm::vec3(0, 0, 1) : glm::vec3(1, 0, 0);
    const glm::vec3 u = glm::normalize(glm::cross(up, axis));
    const glm::vec3 v = glm::cross(axis, u);
    const float maxAngle = glm::radians(devianceDegrees);
    for (int k = 0; k < count; ++k) {
        const float r = maxAngle * std::sqrt((float(k) + 0.5f) / float(count));
        const float phi = float(k) * 2.39996323f;
        out.push_back(
            glm::normalize(axis * std::cos(r) + (u * std::cos(phi) + v * std::sin(phi)) * std::sin(r)));
    }
    return out;
}

// More jittered copies than this add shadow rays without a visible change in the penumbra.
constexpr int kMaxSunSamples = 1024;

// q3map2 gives the backsplash copy of an emitter 7 × the backsplash fraction of its value (0.35 at the
// default 5 %).
constexpr float kBacksplashValueScale = 7.0f;

// `where` names the source in the warning when the sample count is clamped.
void addSun(LightSet& set, const glm::vec3& direction, const glm::vec3& color, float intensity,
            float deviance, int samples, const std::string& where) {
    if (samples > kMaxSunSamples) {
        spdlog::warn("{}: sun with {} samples; using {}", where, samples, kMaxSunSamples);
        samples = kMaxSunSamples;
    }
    const auto dirs = jitteredDirections(direction, deviance, std::max(samples, 1));
    for (const glm::vec3& d : dirs)
        set.suns.push_back({d, color, intensity / float(dirs.size())});
}

// Splits a triangle until its longest edge is at most `maxEdge`.
void subdivideTriangle(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c, float maxEdge, int depth,
                       std::vector<std::array<glm::vec3, 3>>& out) {
    const float longest = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
    if (longest <= maxEdge || depth >= 8) {
        out.push_back({a, b, c});
        return;
    }
    const glm::vec3 ab = (a + b) * 0.5f, bc = (b + c) * 0.5f, ca = (c + a) * 0.5f;
    subdivideTriangle(a, ab, ca, maxEdge, depth + 1, out);
    subdivideTriangle(ab, b, bc, maxEdge, depth + 1, out);
    subdivideTriangle(ca, bc, c, maxEdge, depth + 1, out);
    subdivideTriangle(ab, bc, ca, maxEdge, depth + 1, out);
}

void addPieceTrees(LightSet& set, uint32_t first, float finestEdge);

// An emitting surface's area light: its triangles subdivided to `lightSubdivide` (`triangles`, with their
// normals: the side they emit to), the unsubdivided ones (`coarse`, for the near-field hierarchy), and
// `value` (E = value · F at a receiver).
void addAreaEmitter(LightSet& set, const Scene& scene, int surface, const glm::vec3& color, float value,
                    float lightSubdivide, const std::vector<std::array<glm::vec3, 3>>& triangles,
                    const std::vector<glm::vec3>& triangleNormals,
                    const std::vector<std::array<glm::vec3, 3>>& coarse) {
    if (triangles.empty() || value <= 0.0f) return;
    AreaEmitter emitter;
    emitter.surface = surface;
    emitter.color = color;
    emitter.value = value;
    emitter.firstPiece = uint32_t(set.areas.size());
    emitter.mins = glm::vec3(1e30f);
    emitter.maxs = glm::vec3(-1e30f);
    glm::vec3 weightedNormal(0.0f), weightedCentroid(0.0f);
    for (size_t t = 0; t < triangles.size(); ++t) {
        const auto& tri = triangles[t];
        const float area = 0.5f * glm::length(glm::cross(tri[1] - tri[0], tri[2] - tri[0]));
        emitter.area += area;
        weightedNormal += triangleNormals[t] * area;
        weightedCentroid += (tri[0] + tri[1] + tri[2]) / 3.0f * area;
        for (const glm::vec3& v : tri) {
            emitter.mins = glm::min(emitter.mins, v);
            emitter.maxs = glm::max(emitter.maxs, v);
        }
    }
    if (emitter.area <= 0.0f) return;
    emitter.centroid = weightedCentroid / emitter.area;
    emitter.normal = glm::length(weightedNormal) > 0.0f ? glm::normalize(weightedNormal) : triangleNormals[0];
    for (const glm::vec3& n : triangleNormals)
        emitter.planar = emitter.planar && glm::dot(n, emitter.normal) > 0.9999f;
    for (const auto& tri : triangles)
        for (const glm::vec3& v : tri)
            emitter.radius = std::max(emitter.radius, glm::length(v - emitter.centroid));
    // F ≤ A / (π d²) at distance d: beyond the envelope the whole surface gives under the cut-off.
    emitter.envelope = std::sqrt(emitter.value * emitter.area / (kPi * set.cutoff));
    emitter.cluster = scene.clusterAt(emitter.centroid + emitter.normal * 1.0f);
    emitter.firstTriangle = uint32_t(set.emitterTriangles.size());
    set.emitterTriangles.insert(set.emitterTriangles.end(), coarse.begin(), coarse.end());
    emitter.triangleCount = uint32_t(coarse.size());
    emitter.finestEdge = std::max(lightSubdivide, 4.0f);
    addPieceTrees(set, emitter.firstTriangle, emitter.finestEdge);
    for (const auto& tri : coarse) {
        const glm::vec3 n = glm::normalize(glm::cross(tri[1] - tri[0], tri[2] - tri[0]));
        set.emitterTrianglePlanes.emplace_back(n, glm::dot(n, tri[0]));
    }
    // The outline: the edges no other triangle shares (reversed).
    emitter.firstEdge = uint32_t(set.emitterEdges.size());
    const std::vector<std::array<int32_t, 3>> neighbours = triangleNeighbours(coarse);
    for (size_t t = 0; t < coarse.size(); ++t) {
        std::array<int32_t, 3> global = neighbours[t];
        for (size_t k = 0; k < 3; ++k) {
            if (global[k] >= 0)
                global[k] += int32_t(emitter.firstTriangle);
            else
                set.emitterEdges.push_back({coarse[t][k], coarse[t][(k + 1) % 3]});
        }
        set.emitterTriangleNeighbours.push_back(global);
    }
    emitter.edgeCount = uint32_t(set.emitterEdges.size()) - emitter.firstEdge;

    for (size_t t = 0; t < triangles.size(); ++t) {
        AreaLight light;
        for (int v = 0; v < 3; ++v)
            light.vertices[v] = triangles[t][size_t(v)];
        light.normal = triangleNormals[t];
        light.centroid = (light.vertices[0] + light.vertices[1] + light.vertices[2]) / 3.0f;
        light.area = 0.5f * glm::length(glm::cross(light.vertices[1] - light.vertices[0],
                                                   light.vertices[2] - light.vertices[0]));
        for (const glm::vec3& v : light.vertices)
            light.radius = std::max(light.radius, glm::length(v - light.centroid));
        light.color = color;
        light.value = emitter.value;
        light.envelope = emitter.envelope + emitter.radius;
        light.cutoffShare = light.area / emitter.area;
        light.surface = surface;
        light.cluster = emitter.cluster;
        set.areas.push_back(light);
    }
    emitter.pieceCount = uint32_t(set.areas.size()) - emitter.firstPiece;
    set.emitters.push_back(emitter);
}

// The piece trees of the triangles [first, emitterTriangles.size()) of one emitter: each root, then,
// breadth first, the halves of every piece whose longest edge exceeds `finestEdge`, up to
// kPrecomputedPiecesPerTriangle pieces per triangle.
void addPieceTrees(LightSet& set, uint32_t first, float finestEdge) {
    for (uint32_t t = first; t < set.emitterTriangles.size(); ++t) {
        const auto& tri = set.emitterTriangles[t];
        const uint32_t root = uint32_t(set.emitterPieces.size());
        set.emitterPieceRoots.push_back(root);
        set.emitterPieces.push_back(makeEmitterPiece(tri[0], tri[1], tri[2]));
        std::vector<uint32_t> queue{root};
        int budget = kPrecomputedPiecesPerTriangle - 1;
        for (size_t q = 0; q < queue.size() && budget >= 2; ++q) {
            const EmitterPiece piece = set.emitterPieces[queue[q]];
            if (piece.longestEdge2 <= finestEdge * finestEdge) continue;
            const glm::vec3& a = piece.v[piece.longestEdge];
            const glm::vec3& b = piece.v[(piece.longestEdge + 1) % 3];
            const glm::vec3& c = piece.v[(piece.longestEdge + 2) % 3];
            const glm::vec3 mid = (a + b) * 0.5f;
            const int32_t child = int32_t(set.emitterPieces.size());
            set.emitterPieces[queue[q]].child = child;
            set.emitterPieces.push_back(makeEmitterPiece(a, mid, c));
            set.emitterPieces.push_back(makeEmitterPiece(mid, b, c));
            queue.push_back(uint32_t(child));
            queue.push_back(uint32_t(child + 1));
            budget -= 2;
        }
    }
}

} // namespace

EmitterPiece makeEmitterPiece(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
    EmitterPiece p;
    p.v[0] = a;
    p.v[1] = b;
    p.v[2] = c;
    p.centre = (a + b + c) / 3.0f;
    auto length2 = [](const glm::vec3& x) { return glm::dot(x, x); };
    p.radius2 = std::max({length2(a - p.centre), length2(b - p.centre), length2(c - p.centre)});
    const float edge2[3] = {length2(b - a), length2(c - b), length2(a - c)};
    p.longestEdge = edge2[0] >= edge2[1] ? (edge2[0] >= edge2[2] ? 0 : 2) : (edge2[1] >= edge2[2] ? 1 : 2);
    p.longestEdge2 = edge2[p.longestEdge];
    p.crossNormal = glm::cross(b - a, c - a);
    p.area = 0.5f * glm::length(p.crossNormal);
    return p;
}

float fastAtan2(float y, float x) {
    // Octant reduction and a minimax polynomial for atan on [0, 1]: |error| < 1e-5 rad; atan2(0, 0) = 0.
    // ContourSum uses its four-lane twin below (the same polynomial and selects) where SSE is there.
    const float ax = std::abs(x), ay = std::abs(y);
    const float lo = std::min(ax, ay), hi = std::max(ax, ay);
    const float t = lo / std::max(hi, 1e-30f);
    const float t2 = t * t;
    float a = t * (0.99997726f +
                   t2 * (-0.33262347f +
                         t2 * (0.19354346f + t2 * (-0.11643287f + t2 * (0.05265332f - t2 * 0.01172120f)))));
    a = ay > ax ? 1.57079637f - a : a;
    a = x < 0.0f ? 3.14159274f - a : a;
    return y < 0.0f ? -a : a;
}

#if defined(__SSE2__)
namespace {

// fastAtan2 (lights.h) on four lanes: the same octant reduction and polynomial, selects as bit masks.
__m128 fastAtan2(__m128 y, __m128 x) {
    const __m128 signBit = _mm_set1_ps(-0.0f);
    const __m128 ax = _mm_andnot_ps(signBit, x), ay = _mm_andnot_ps(signBit, y);
    const __m128 lo = _mm_min_ps(ax, ay), hi = _mm_max_ps(ax, ay);
    const __m128 t = _mm_div_ps(lo, _mm_max_ps(hi, _mm_set1_ps(1e-30f)));
    const __m128 t2 = _mm_mul_ps(t, t);
    __m128 p = _mm_sub_ps(_mm_set1_ps(0.05265332f), _mm_mul_ps(t2, _mm_set1_ps(0.01172120f)));
    p = _mm_add_ps(_mm_set1_ps(-0.11643287f), _mm_mul_ps(t2, p));
    p = _mm_add_ps(_mm_set1_ps(0.19354346f), _mm_mul_ps(t2, p));
    p = _mm_add_ps(_mm_set1_ps(-0.33262347f), _mm_mul_ps(t2, p));
    p = _mm_add_ps(_mm_set1_ps(0.99997726f), _mm_mul_ps(t2, p));
    __m128 a = _mm_mul_ps(t, p);
    auto select = [](__m128 mask, __m128 yes, __m128 no) {
        return _mm_or_ps(_mm_and_ps(mask, yes), _mm_andnot_ps(mask, no));
    };
    a = select(_mm_cmpgt_ps(ay, ax), _mm_sub_ps(_mm_set1_ps(1.57079637f), a), a);
    a = select(_mm_cmplt_ps(x, _mm_setzero_ps()), _mm_sub_ps(_mm_set1_ps(3.14159274f), a), a);
    return _mm_xor_ps(a, _mm_and_ps(_mm_cmplt_ps(y, _mm_setzero_ps()), signBit));
}

} // namespace
#endif

void ContourSum::add(const glm::vec3& r0, const glm::vec3& edge) {
    x_[count_] = r0.x;
    y_[count_] = r0.y;
    z_[count_] = r0.z;
    ex_[count_] = edge.x;
    ey_[count_] = edge.y;
    ez_[count_] = edge.z;
    if (++count_ == kChunk) flush();
}

void ContourSum::flush() {
    // Each edge's term γ · n·c / |c| with c = r0 × edge, which is r0 × r1 without the cancellation of two
    // nearly parallel long vectors (a small or far edge), so no normalisation is needed:
    // γ = atan2(|r0 × r1|, r0·r1) for any lengths.
    // Padded with zero edges (c = 0: no term) to whole groups of kLanes.
    const int count = (count_ + kLanes - 1) / kLanes * kLanes;
    for (int k = count_; k < count; ++k)
        x_[k] = y_[k] = z_[k] = ex_[k] = ey_[k] = ez_[k] = 0.0f;
    float sum = 0.0f;
#if defined(__SSE2__)
    // Four edges at a time in SSE: written out, since GCC keeps the plain loop scalar for the 4–8 edges of
    // a typical outline.
    const __m128 nx = _mm_set1_ps(n_.x), ny = _mm_set1_ps(n_.y), nz = _mm_set1_ps(n_.z);
    __m128 lanes = _mm_setzero_ps();
    for (int k = 0; k < count; k += kLanes) {
        const __m128 x = _mm_load_ps(x_ + k), y = _mm_load_ps(y_ + k), z = _mm_load_ps(z_ + k);
        const __m128 ex = _mm_load_ps(ex_ + k), ey = _mm_load_ps(ey_ + k), ez = _mm_load_ps(ez_ + k);
        const __m128 cx = _mm_sub_ps(_mm_mul_ps(y, ez), _mm_mul_ps(z, ey));
        const __m128 cy = _mm_sub_ps(_mm_mul_ps(z, ex), _mm_mul_ps(x, ez));
        const __m128 cz = _mm_sub_ps(_mm_mul_ps(x, ey), _mm_mul_ps(y, ex));
        const __m128 s =
            _mm_sqrt_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(cx, cx), _mm_mul_ps(cy, cy)), _mm_mul_ps(cz, cz)));
        const __m128 d =
            _mm_add_ps(_mm_add_ps(_mm_mul_ps(x, _mm_add_ps(x, ex)), _mm_mul_ps(y, _mm_add_ps(y, ey))),
                       _mm_mul_ps(z, _mm_add_ps(z, ez)));
        const __m128 nc = _mm_add_ps(_mm_add_ps(_mm_mul_ps(nx, cx), _mm_mul_ps(ny, cy)), _mm_mul_ps(nz, cz));
        const __m128 term = _mm_div_ps(_mm_mul_ps(fastAtan2(s, d), nc), _mm_max_ps(s, _mm_set1_ps(1e-30f)));
        lanes = _mm_add_ps(lanes, _mm_and_ps(_mm_cmpgt_ps(s, _mm_setzero_ps()), term));
    }
    alignas(16) float lane[kLanes];
    _mm_store_ps(lane, lanes);
    sum = (lane[0] + lane[1]) + (lane[2] + lane[3]);
#else
    const float nx = n_.x, ny = n_.y, nz = n_.z;
    for (int k = 0; k < count; ++k) {
        const float x = x_[k], y = y_[k], z = z_[k], ex = ex_[k], ey = ey_[k], ez = ez_[k];
        const float cx = y * ez - z * ey, cy = z * ex - x * ez, cz = x * ey - y * ex;
        const float s = std::sqrt(cx * cx + cy * cy + cz * cz);
        const float d = x * (x + ex) + y * (y + ey) + z * (z + ez);
        const float term = fastAtan2(s, d) * (nx * cx + ny * cy + nz * cz) / std::max(s, 1e-30f);
        sum += s > 0.0f ? term : 0.0f;
    }
#endif
    sum_ += sum;
    count_ = 0;
}

float ContourSum::total() {
    if (count_ > 0) flush();
    return sum_;
}

float pointToOutlineFormFactor(const glm::vec3& p, const glm::vec3& n, const std::array<glm::vec3, 2>* edges,
                               int count) {
    ContourSum sum(n);
    for (int k = 0; k < count; ++k)
        sum.add(edges[k][0] - p, edges[k][1] - edges[k][0]);
    return std::abs(sum.total()) / (2.0f * kPi);
}

void addClippedPolygon(ContourSum& sum, const glm::vec3& p, const glm::vec3& n, const glm::vec3* polygon,
                       int count) {
    // Clip to the receiver's front half-space (a little above the tangent plane).
    glm::vec3 clipped[16];
    int m = 0;
    for (int k = 0; k < count && m < 14; ++k) {
        const glm::vec3& a = polygon[k];
        const glm::vec3& b = polygon[(k + 1) % count];
        const float da = glm::dot(a - p, n), db = glm::dot(b - p, n);
        if (da >= 0.0f) clipped[m++] = a;
        if ((da >= 0.0f) != (db >= 0.0f)) clipped[m++] = a + (b - a) * (da / (da - db));
    }
    if (m < 3) return;
    for (int k = 0; k < m; ++k) {
        const glm::vec3& a = clipped[k];
        const glm::vec3& b = clipped[(k + 1) % m];
        sum.add(a - p, b - a);
    }
}

float signedContourIntegral(const glm::vec3& p, const glm::vec3& n, const glm::vec3* polygon, int count) {
    ContourSum sum(n);
    addClippedPolygon(sum, p, n, polygon, count);
    return sum.total();
}

float pointToPolygonFormFactor(const glm::vec3& p, const glm::vec3& n, const glm::vec3* polygon, int count) {
    return std::abs(signedContourIntegral(p, n, polygon, count)) / (2.0f * kPi);
}

std::vector<std::array<int32_t, 3>> triangleNeighbours(std::span<const std::array<glm::vec3, 3>> triangles) {
    // Directed edges by their end points' bits: edge (a, b) pairs with the one edge (b, a) where each
    // occurs exactly once, which keeps the pairing symmetric on non-manifold meshes.
    using Key = std::array<uint32_t, 6>;
    auto key = [](const glm::vec3& a, const glm::vec3& b) {
        Key k;
        std::memcpy(k.data(), &a, 12);
        std::memcpy(k.data() + 3, &b, 12);
        return k;
    };
    std::map<Key, std::vector<int32_t>> directed; // edge → triangle indices
    for (size_t t = 0; t < triangles.size(); ++t)
        for (size_t k = 0; k < 3; ++k)
            directed[key(triangles[t][k], triangles[t][(k + 1) % 3])].push_back(int32_t(t));
    std::vector<std::array<int32_t, 3>> out(triangles.size(), {-1, -1, -1});
    for (size_t t = 0; t < triangles.size(); ++t)
        for (size_t k = 0; k < 3; ++k) {
            const glm::vec3& a = triangles[t][k];
            const glm::vec3& b = triangles[t][(k + 1) % 3];
            const auto reverse = directed.find(key(b, a));
            if (directed.at(key(a, b)).size() == 1 && reverse != directed.end() &&
                reverse->second.size() == 1)
                out[t][k] = reverse->second[0];
        }
    return out;
}

float pointToFacingTrianglesFormFactor(const glm::vec3& p, const glm::vec3& n, const LightSet& set,
                                       const AreaEmitter& e, std::vector<uint8_t>& triangleClass) {
    // Triangles facing away give nothing; those wholly in front of the receiver's plane ("whole") are
    // integrated over the boundary of their union, since an edge two of them share is traversed once each
    // way and its terms cancel exactly; those the plane cuts are clipped and integrated one by one. All the
    // facing triangles are wound the same way as seen from the point, so their terms share one sign.
    enum : uint8_t { kNone, kWhole, kClipped };
    triangleClass.resize(e.triangleCount);
    const auto* triangles = &set.emitterTriangles[e.firstTriangle];
    const auto* planes = &set.emitterTrianglePlanes[e.firstTriangle];
    const float pn = glm::dot(p, n);
    ContourSum sum(n);
    for (uint32_t t = 0; t < e.triangleCount; ++t) {
        const glm::vec4& plane = planes[t];
        uint8_t cls = kNone;
        if (glm::dot(glm::vec3(plane), p) - plane.w > 0.0f) {
            int inFront = 0;
            for (const glm::vec3& v : triangles[t])
                inFront += glm::dot(v, n) - pn >= 0.0f;
            cls = inFront == 3 ? kWhole : inFront > 0 ? kClipped : kNone;
        }
        triangleClass[t] = cls;
        if (cls == kClipped) addClippedPolygon(sum, p, n, triangles[t].data(), 3);
    }
    for (uint32_t t = 0; t < e.triangleCount; ++t) {
        if (triangleClass[t] != kWhole) continue;
        const auto& neighbours = set.emitterTriangleNeighbours[e.firstTriangle + t];
        for (size_t k = 0; k < 3; ++k) {
            const int32_t other = neighbours[k];
            if (other >= 0 && triangleClass[uint32_t(other) - e.firstTriangle] == kWhole) continue;
            const glm::vec3& a = triangles[t][k];
            const glm::vec3& b = triangles[t][(k + 1) % 3];
            sum.add(a - p, b - a);
        }
    }
    return std::abs(sum.total()) / (2.0f * kPi);
}

LightSet createLights(const Scene& scene, const LightOptions& options) {
    LightSet set;
    set.cutoff = options.faster ? 0.5f : options.fast ? 0.25f : 0.05f;
    const bsp::Bsp& bsp = *scene.bsp;

    // Worldspawn ambient and minimum light.
    const bsp::Entity* world = nullptr;
    for (const bsp::Entity& e : scene.entities)
        if (e.classname() == "worldspawn") world = &e;
    if (world) {
        // As q3map2's LightWorld: _color as written (not normalised; none or black: white), and
        // _minvertexlight / _mingridlight default to _minlight.
        glm::vec3 color = world->getColor("_color").value_or(glm::vec3(0.0f));
        if (color == glm::vec3(0.0f)) color = glm::vec3(1.0f);
        const float ambient = world->getFloat("_ambient").value_or(world->getFloat("ambient").value_or(0.0f));
        const float minLight = world->getFloat("_minlight").value_or(0.0f);
        set.ambient = color * ambient;
        set.minLight = color * minLight;
        set.minVertexLight = color * world->getFloat("_minvertexlight").value_or(minLight);
        set.minGridLight = color * world->getFloat("_mingridlight").value_or(minLight);
    }

    // Target lookup for spotlights and suns: entities of the BSP and of the .map.
    auto findTarget = [&](const std::string& name) -> std::optional<glm::vec3> {
        for (const auto* list : {&scene.entities, &scene.lightEntities})
            for (const bsp::Entity& e : *list)
                if (e.get("targetname") == name)
                    if (auto o = e.getVec3("origin")) return o;
        return std::nullopt;
    };

    for (const bsp::Entity& e : scene.lightEntities) {
        const std::string classname = e.classname();
        if (classname.rfind("light", 0) != 0) continue;
        const glm::vec3 origin = e.getVec3("origin").value_or(glm::vec3(0.0f));
        float intensity = e.getFloat("_light").value_or(e.getFloat("light").value_or(300.0f));
        const glm::vec3 rawColor = e.getColor("_color").value_or(glm::vec3(1.0f));
        const float entityScale = e.getFloat("scale").value_or(1.0f);
        if (!finite(origin) || !std::isfinite(intensity) || !finite(rawColor) ||
            !std::isfinite(entityScale)) {
            spdlog::warn("{}: light at ({}) has a non-finite origin, value or colour; skipped",
                         options.mapPath, e.get("origin"));
            continue;
        }
        if (rawColor.x < 0 || rawColor.y < 0 || rawColor.z < 0) {
            spdlog::warn("{}: light at ({}) has a negative colour; skipped", options.mapPath,
                         e.get("origin"));
            continue;
        }
        const glm::vec3 color = normalizeColor(rawColor);
        intensity *= entityScale;
        if (intensity == 0.0f) continue;
        const int spawnflags = e.getInt("spawnflags").value_or(0);
        const std::string target = e.get("target");

        // Sun entity: a light with _sun 1 shines along light → target, from infinitely far.
        if (e.getInt("_sun").value_or(0) != 0) {
            glm::vec3 dir(0.0f, 0.0f, 1.0f);
            if (auto t = findTarget(target); t && glm::length(origin - *t) > 0.0f)
                dir = glm::normalize(origin - *t);
            addSun(set, dir, color, intensity * options.skyScale * options.scale,
                   e.getFloat("_deviance").value_or(0.0f), e.getInt("_samples").value_or(1),
                   options.mapPath + ": _sun light at (" + e.get("origin") + ") _samples");
            continue;
        }

        PointLight light;
        light.origin = origin;
        light.color = color;
        light.photons = intensity * options.pointScale * options.scale;
        light.linear = spawnflags & 1;
        light.noAngle = spawnflags & 2;
        light.fade = std::max(e.getFloat("fade").value_or(1.0f), 0.001f);
        if (!target.empty()) {
            if (auto t = findTarget(target)) {
                const glm::vec3 axis = *t - origin;
                const float distance = glm::length(axis);
                float radius = e.getFloat("radius").value_or(64.0f);
                if (!std::isfinite(radius) || radius < 0.0f) {
                    spdlog::warn("{}: spotlight at ({}) has a negative or non-finite radius; using 64",
                                 options.mapPath, e.get("origin"));
                    radius = 64.0f;
                }
                if (distance > 0.0f) {
                    light.spot = true;
                    light.spotDirection = axis / distance;
                    light.spotRadiusByDistance = (radius + 16.0f) / distance;
                }
            }
        }
        if (light.photons < 0.0f) {
            spdlog::warn("{}: light at ({}) has a negative value; skipped", options.mapPath, e.get("origin"));
            continue;
        }
        light.envelope =
            light.linear ? light.photons / 8000.0f / light.fade : std::sqrt(light.photons / set.cutoff);
        light.cluster = scene.clusterAt(origin);
        set.points.push_back(light);
    }

    // Sky shaders used by the map give suns and sky light, once per shader. A sky dome takes the shader's
    // colour, as a surface light does: q3map_lightRGB, else the average of its image.
    std::map<const bsp::ShaderDef*, glm::vec3> skyShaders;
    for (const SurfaceMaterial& m : scene.materials)
        if (m.sky && m.shader) skyShaders.emplace(m.shader, m.reflectance);
    for (const auto& [shader, average] : skyShaders) {
        for (const bsp::SunParams& sun : shader->suns)
            addSun(set, sunDirection(sun.degrees, sun.elevation), normalizeColor(sun.color),
                   sun.intensity * options.skyScale * options.scale, sun.deviance, sun.samples,
                   "shader " + shader->name + ": q3map_sun(Ext) samples");
        if (shader->skyLight && shader->skyLight->value > 0.0f)
            set.skies.push_back({shader->skyLight->value * options.skyScale * options.scale,
                                 normalizeColor(shader->lightRGB ? *shader->lightRGB : average),
                                 std::max(shader->skyLight->iterations, 2)});
    }
    set.skySamples = options.faster ? 8 : options.fast ? 16 : 32;
    set.nearFieldSplit = options.faster ? 1.0f : options.fast ? 1.0f : 2.0f;

    // Emitting surfaces become area lights: their triangles, subdivided.
    const float areaFactor = 3.0f * options.areaScale * options.scale;
    for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
        const SurfaceMaterial& m = scene.materials[i];
        if (m.surfaceLight <= 0.0f) continue;
        const bsp::Surface& s = bsp.surfaces[i];
        std::span<const bsp::DrawVert> verts(bsp.drawVerts.data() + s.firstVert, size_t(s.numVerts));
        std::vector<std::array<glm::vec3, 3>> triangles;
        std::vector<glm::vec3> triangleNormals;
        std::vector<std::array<glm::vec3, 3>> coarse;
        auto addTriangle = [&](glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 shadingNormal) {
            glm::vec3 n = glm::cross(b - a, c - a);
            if (glm::length(n) <= 1e-8f) return;
            n = glm::normalize(n);
            // Emit to the side the surface faces, and wind the triangle so cross(b − a, c − a) points there.
            if (glm::dot(n, shadingNormal) < 0.0f) {
                n = -n;
                std::swap(b, c);
            }
            coarse.push_back({a, b, c});
            subdivideTriangle(a, b, c, std::max(m.lightSubdivide, 4.0f), 0, triangles);
            triangleNormals.resize(triangles.size(), n);
        };
        if (s.surfaceType == bsp::SurfacePatch && s.patchWidth >= 3 && s.patchHeight >= 3) {
            const PatchMesh mesh = tessellatePatch(verts, s.patchWidth, s.patchHeight, 2);
            for (size_t k = 0; k + 2 < mesh.indices.size(); k += 3) {
                const PatchPoint &a = mesh.vertices[mesh.indices[k]], &b = mesh.vertices[mesh.indices[k + 1]],
                                 &c = mesh.vertices[mesh.indices[k + 2]];
                addTriangle(a.position, b.position, c.position, a.normal + b.normal + c.normal);
            }
        } else if (s.surfaceType == bsp::SurfacePlanar || s.surfaceType == bsp::SurfaceTriangles) {
            for (int k = 0; k + 2 < s.numIndexes; k += 3) {
                const int* idx = &bsp.drawIndexes[size_t(s.firstIndex + k)];
                const bsp::DrawVert &a = verts[size_t(idx[0])], &b = verts[size_t(idx[1])],
                                    &c = verts[size_t(idx[2])];
                const glm::vec3 shading = glm::vec3(a.normal[0] + b.normal[0] + c.normal[0],
                                                    a.normal[1] + b.normal[1] + c.normal[1],
                                                    a.normal[2] + b.normal[2] + c.normal[2]);
                addTriangle(glm::vec3(a.xyz[0], a.xyz[1], a.xyz[2]), glm::vec3(b.xyz[0], b.xyz[1], b.xyz[2]),
                            glm::vec3(c.xyz[0], c.xyz[1], c.xyz[2]), shading);
            }
        }
        if (triangles.empty()) continue;
        addAreaEmitter(set, scene, int(i), m.emitColor, areaFactor * m.surfaceLight, m.lightSubdivide,
                       triangles, triangleNormals, coarse);

        // Backsplash (as q3map2 does it): a copy of the emitter `distance` in front of it, facing back at it,
        // emitting 7 × fraction of its value. It lights the emitting surface and what stands around it.
        if (m.backsplashFraction > 0.0f && m.backsplashDistance > 0.0f && !m.sky) {
            auto splashTriangle = [&](const std::array<glm::vec3, 3>& t, const glm::vec3& n) {
                const glm::vec3 offset = n * m.backsplashDistance;
                return std::array<glm::vec3, 3>{t[0] + offset, t[2] + offset, t[1] + offset};
            };
            std::vector<std::array<glm::vec3, 3>> splashTriangles, splashCoarse;
            std::vector<glm::vec3> splashNormals;
            for (size_t t = 0; t < triangles.size(); ++t) {
                splashTriangles.push_back(splashTriangle(triangles[t], triangleNormals[t]));
                splashNormals.push_back(-triangleNormals[t]);
            }
            for (const auto& t : coarse) {
                const glm::vec3 n = glm::normalize(glm::cross(t[1] - t[0], t[2] - t[0]));
                splashCoarse.push_back(splashTriangle(t, n));
            }
            const size_t before = set.emitters.size();
            addAreaEmitter(set, scene, int(i), m.emitColor,
                           kBacksplashValueScale * m.backsplashFraction * areaFactor * m.surfaceLight,
                           m.lightSubdivide, splashTriangles, splashNormals, splashCoarse);
            if (set.emitters.size() > before) set.emitters.back().backsplash = true;
        }
    }
    return set;
}

} // namespace q3l
