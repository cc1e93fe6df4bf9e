#include "q3light/grid_area_lights.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "q3light/sample_space.h"
#include "q3light/patch.h"
#include "q3light/trace_embree.h"

namespace q3l {

namespace {

constexpr float kTwoPi = 6.28318531f;
// q3map2's RADIOSITY_CLIP_EPSILON: vertices this near the splitting plane go to both halves.
constexpr float kClipEpsilon = 0.125f;
// Receivers this near a piece's plane are pushed to 8 units in front of it (q3map2: no black edges where
// a surface meets an emitter).
constexpr float kPushDistance = 8.0f;
// A piece's origin sits this far off its surface.
constexpr float kOriginOffset = 1.0f;
// q3map2's LIGHT_EPSILON: a light's origin counts as in solid up to this far outside a brush.
constexpr float kLightEpsilon = 0.125f;

// Splits a convex polygon by the plane x_axis = dist into the parts on each side (both keep the points
// within kClipEpsilon of it).
void clipAxial(const std::vector<glm::vec3>& in, int axis, float dist, std::vector<glm::vec3>& front,
               std::vector<glm::vec3>& back) {
    front.clear();
    back.clear();
    const size_t n = in.size();
    for (size_t i = 0; i < n; ++i) {
        const glm::vec3& a = in[i];
        const glm::vec3& b = in[(i + 1) % n];
        const float da = a[axis] - dist, db = b[axis] - dist;
        const int sa = da > kClipEpsilon ? 1 : da < -kClipEpsilon ? -1 : 0;
        const int sb = db > kClipEpsilon ? 1 : db < -kClipEpsilon ? -1 : 0;
        if (sa >= 0) front.push_back(a);
        if (sa <= 0) back.push_back(a);
        if (sa != 0 && sb != 0 && sa != sb) {
            const glm::vec3 mid = a + (b - a) * (da / (da - db));
            front.push_back(mid);
            back.push_back(mid);
        }
    }
}

float polygonArea(const std::vector<glm::vec3>& w) {
    float area = 0.0f;
    for (size_t i = 2; i < w.size(); ++i)
        area += 0.5f * glm::length(glm::cross(w[i - 1] - w[0], w[i] - w[0]));
    return area;
}

// q3map2's RadSubdivideDiffuseLight: halve at the box's middle across the first axis wider than
// `subdivide`, until none is; pieces under 1 square unit are dropped.
void subdivide(const std::vector<glm::vec3>& w, float size, int depth,
               std::vector<std::vector<glm::vec3>>& out) {
    if (w.size() < 3) return;
    glm::vec3 mins(1e30f), maxs(-1e30f);
    for (const glm::vec3& v : w) {
        mins = glm::min(mins, v);
        maxs = glm::max(maxs, v);
    }
    for (int axis = 0; axis < 3 && depth < 24; ++axis) {
        if (maxs[axis] - mins[axis] <= size) continue;
        std::vector<glm::vec3> front, back;
        clipAxial(w, axis, 0.5f * (mins[axis] + maxs[axis]), front, back);
        subdivide(front, size, depth + 1, out);
        subdivide(back, size, depth + 1, out);
        return;
    }
    if (polygonArea(w) >= 1.0f) out.push_back(w);
}

// The points of a slice in square tiles of the xy plane, each with its box.
struct PointTile {
    glm::vec3 mins{1e30f}, maxs{-1e30f};
    std::vector<size_t> points;
};
constexpr float kTileSize = 256.0f; // map units

std::vector<PointTile> pointTiles(std::span<const glm::vec3> points) {
    std::map<std::pair<int, int>, size_t> tileOf;
    std::vector<PointTile> tiles;
    for (size_t k = 0; k < points.size(); ++k) {
        const std::pair<int, int> key{int(std::floor(points[k].x / kTileSize)),
                                      int(std::floor(points[k].y / kTileSize))};
        const auto [it, added] = tileOf.try_emplace(key, tiles.size());
        if (added) tiles.emplace_back();
        PointTile& t = tiles[it->second];
        t.points.push_back(k);
        t.mins = glm::min(t.mins, points[k]);
        t.maxs = glm::max(t.maxs, points[k]);
    }
    return tiles;
}

} // namespace

float unclippedFormFactor(const glm::vec3& p, const glm::vec3& n, std::span<const glm::vec3> polygon) {
    const size_t count = polygon.size();
    if (count < 3) return 0.0f;
    double total = 0.0;
    glm::vec3 first = glm::normalize(polygon[0] - p);
    glm::vec3 previous = first;
    for (size_t i = 0; i < count; ++i) {
        const glm::vec3 next = i + 1 < count ? glm::normalize(polygon[i + 1] - p) : first;
        const glm::vec3 c = glm::cross(previous, next);
        const float length = glm::length(c);
        if (length >= 1e-4f) {
            // The angle between the unit vectors, atan2 of its sine and cosine (lights.h's fast one).
            const float angle = fastAtan2(length, glm::dot(previous, next));
            total += double(glm::dot(n, c) / length * angle);
            // As q3map2: a sum past a whole turn is a broken polygon, no light.
            if (total > 6.3 || total < -6.3) return 0.0f;
        }
        previous = next;
    }
    return float(total / double(kTwoPi));
}

namespace {

// q3map2's IterationsForCurve: the subdivisions of a patch of the given longest curve, 0 to 3 (with its
// default -patchmeta subdivisions of 8).
int iterationsForCurve(float length) {
    int iterations = 0;
    while (iterations < 3 && 8.0f * 16.0f * float(1 << iterations) < length)
        ++iterations;
    return iterations;
}

// The distance of `p` from the line through `a` and `b`.
float offLine(const glm::vec3& p, const glm::vec3& a, const glm::vec3& b) {
    const glm::vec3 ab = b - a;
    const float length = glm::length(ab);
    if (length <= 0.0f) return glm::length(p - a);
    const glm::vec3 unit = ab / length;
    return glm::length(p - (a + unit * glm::dot(p - a, unit)));
}

// q3map2's RemoveLinearMeshColumnsRows: a column (then a row) whose every point lies within 0.1 unit of the
// line through its neighbours goes, so flat stretches of a patch make long pieces.
PatchMesh withoutLinearColumnsAndRows(PatchMesh m) {
    auto at = [&](int c, int r) -> PatchPoint& { return m.vertices[size_t(r * m.columns + c)]; };
    for (int c = 1; c + 1 < m.columns; ++c) {
        float worst = 0.0f;
        for (int r = 0; r < m.rows; ++r)
            worst = std::max(worst, offLine(at(c, r).position, at(c - 1, r).position, at(c + 1, r).position));
        if (worst >= 0.1f) continue;
        std::vector<PatchPoint> kept;
        for (int r = 0; r < m.rows; ++r)
            for (int k = 0; k < m.columns; ++k)
                if (k != c) kept.push_back(at(k, r));
        m.vertices = std::move(kept);
        --m.columns;
        --c;
    }
    for (int r = 1; r + 1 < m.rows; ++r) {
        float worst = 0.0f;
        for (int c = 0; c < m.columns; ++c)
            worst = std::max(worst, offLine(at(c, r).position, at(c, r - 1).position, at(c, r + 1).position));
        if (worst >= 0.1f) continue;
        m.vertices.erase(m.vertices.begin() + ptrdiff_t(r) * m.columns,
                         m.vertices.begin() + ptrdiff_t(r + 1) * m.columns);
        --m.rows;
        --r;
    }
    m.indices.clear();
    return m;
}

// An emitting patch's windings as q3map2's RadLightForPatch makes them: its mesh tessellated as its shadow
// facets are, each quad one winding where it is planar (its fourth corner within 0.1 unit of the plane of
// the other three), else two triangles; wound as Quake 3 winds (clockwise seen from the front, the side
// the vertex normals face). `front` gets each winding's mean vertex normal.
void patchWindings(const bsp::Bsp& bsp, const bsp::Surface& s, float longestCurve,
                   std::vector<std::vector<glm::vec3>>& windings, std::vector<glm::vec3>& fronts) {
    std::span<const bsp::DrawVert> controls(bsp.drawVerts.data() + s.firstVert, size_t(s.numVerts));
    if (longestCurve <= 0.0f) {
        const glm::vec2 arcs = patchArcLengths(controls, s.patchWidth, s.patchHeight);
        longestCurve = std::max(arcs.x, arcs.y);
    }
    const PatchMesh mesh = withoutLinearColumnsAndRows(
        tessellatePatch(controls, s.patchWidth, s.patchHeight, 2 << iterationsForCurve(longestCurve)));
    auto add = [&](std::vector<glm::vec3> w, const glm::vec3& normalSum) {
        const float length = glm::length(normalSum);
        if (length <= 0.0f) return;
        const glm::vec3 front = normalSum / length;
        if (glm::dot(glm::cross(w[1] - w[0], w[2] - w[0]), front) > 0.0f) std::reverse(w.begin(), w.end());
        windings.push_back(std::move(w));
        fronts.push_back(front);
    };
    for (int r = 0; r + 1 < mesh.rows; ++r)
        for (int c = 0; c + 1 < mesh.columns; ++c) {
            const PatchPoint* q[4] = {&mesh.vertices[size_t(r * mesh.columns + c)],
                                      &mesh.vertices[size_t(r * mesh.columns + c + 1)],
                                      &mesh.vertices[size_t((r + 1) * mesh.columns + c + 1)],
                                      &mesh.vertices[size_t((r + 1) * mesh.columns + c)]};
            const glm::vec3 n = glm::cross(q[1]->position - q[0]->position, q[2]->position - q[0]->position);
            const bool planar = glm::length(n) > 0.0f &&
                                std::abs(glm::dot(glm::normalize(n), q[3]->position - q[0]->position)) < 0.1f;
            if (planar) {
                add({q[0]->position, q[1]->position, q[2]->position, q[3]->position},
                    q[0]->normal + q[1]->normal + q[2]->normal + q[3]->normal);
            } else {
                add({q[0]->position, q[1]->position, q[2]->position},
                    q[0]->normal + q[1]->normal + q[2]->normal);
                add({q[0]->position, q[2]->position, q[3]->position},
                    q[0]->normal + q[2]->normal + q[3]->normal);
            }
        }
}

} // namespace

GridAreaLights::GridAreaLights(const Scene& scene, const LightSet& lights, const SampleSpace& space)
    : scene_(scene), lights_(lights) {
    const bsp::Bsp& bsp = *scene.bsp;
    first_.reserve(lights.emitters.size() + 1);
    std::vector<std::vector<glm::vec3>> windings, pieces;
    std::vector<glm::vec3> fronts;
    for (const AreaEmitter& e : lights.emitters) {
        first_.push_back(uint32_t(pieces_.size()));
        const SurfaceMaterial& m = scene.materials[size_t(e.surface)];
        const bsp::Surface& surface = bsp.surfaces[size_t(e.surface)];
        const float size = m.shader && m.shader->lightSubdivide && *m.shader->lightSubdivide > 0.0f
                               ? *m.shader->lightSubdivide
                               : kDefaultGridLightSubdivide;
        windings.clear();
        fronts.clear();
        if (surface.surfaceType == bsp::SurfacePatch && surface.patchWidth >= 3 && surface.patchHeight >= 3) {
            patchWindings(bsp, surface, m.longestCurve, windings, fronts);
            // The backsplash copy: each winding moved out along its normal, facing back.
            if (e.backsplash)
                for (size_t w = 0; w < windings.size(); ++w) {
                    for (glm::vec3& v : windings[w])
                        v += fronts[w] * m.backsplashDistance;
                    std::reverse(windings[w].begin(), windings[w].end());
                    fronts[w] = -fronts[w];
                }
        } else {
            // The emitter's own triangles (the BSP surface's), wound so that (b − a) × (c − a) points to
            // the side it emits to (lights.cpp); reversed here to Quake 3's winding.
            for (uint32_t t = e.firstTriangle; t < e.firstTriangle + e.triangleCount; ++t) {
                const std::array<glm::vec3, 3>& tri = lights.emitterTriangles[t];
                const glm::vec3 cross = glm::cross(tri[1] - tri[0], tri[2] - tri[0]);
                if (glm::length(cross) <= 0.0f) continue;
                windings.push_back({tri[0], tri[2], tri[1]});
                fronts.push_back(glm::normalize(cross));
            }
        }
        for (size_t w = 0; w < windings.size(); ++w) {
            pieces.clear();
            subdivide(windings[w], size, 0, pieces);
            for (std::vector<glm::vec3>& piece : pieces) {
                glm::vec3 mins(1e30f), maxs(-1e30f);
                for (const glm::vec3& v : piece) {
                    mins = glm::min(mins, v);
                    maxs = glm::max(maxs, v);
                }
                GridAreaPiece g;
                g.origin = 0.5f * (mins + maxs) + fronts[w] * kOriginOffset;
                // q3map2 drops a light whose origin it cannot place in a PVS cluster.
                g.cluster = space.openCluster(g.origin, kLightEpsilon);
                if (g.cluster < 0) continue;
                g.area = polygonArea(piece);
                for (const glm::vec3& v : piece)
                    g.centroid += v / float(piece.size());
                for (const glm::vec3& v : piece)
                    g.radius = std::max(g.radius, glm::length(v - g.centroid));
                g.winding = std::move(piece);
                g.normal = fronts[w];
                g.planeDist = glm::dot(g.normal, g.origin);
                pieces_.push_back(std::move(g));
            }
        }
    }
    first_.push_back(uint32_t(pieces_.size()));
}

void GridAreaLights::arrivals(std::span<const glm::vec3> points, std::span<const int> clusters,
                              const std::vector<uint32_t>& emitters, const RayTracer& tracer,
                              const DirectLighting::ShadowStart* start, float dropAtOrBelow,
                              std::vector<DirectLighting::LightArrival>& out, DirectStats& stats) const {
    const bsp::Visibility& vis = scene_.bsp->visibility;
    ShadowRay rays[RayTracer::kPacketSize];
    DirectLighting::LightArrival pending[RayTracer::kPacketSize];
    int count = 0;
    auto flush = [&] {
        glm::vec3 t[RayTracer::kPacketSize];
        tracer.transmission(rays, count, t);
        for (int i = 0; i < count; ++i) {
            const glm::vec3 colour = pending[i].color * t[i];
            if (colour.x + colour.y + colour.z > 0.0f)
                out.push_back({pending[i].point, pending[i].direction, colour, pending[i].source});
        }
        count = 0;
    };
    // Contributions under this are dropped; a piece gives less than it wherever F ≤ A / (π (r − radius)²)
    // says so, beyond `reach` from its centroid (the push moves a point 8 units at most). The points go in
    // square tiles, so that a piece skips the tiles out of its reach at once.
    const float threshold = std::max(lights_.cutoff, dropAtOrBelow);
    const std::vector<PointTile> tiles = pointTiles(points);
    auto consider = [&](const AreaEmitter& e, const GridAreaPiece& piece, size_t k) {
        ++stats.lightTests;
        const glm::vec3& p = points[k];
        const float d = glm::dot(p, piece.normal) - piece.planeDist;
        if (d < -1.0f) {
            ++stats.culledByPlane;
            return;
        }
        if (piece.cluster >= 0 && clusters[k] >= 0 && !vis.visible(piece.cluster, clusters[k])) {
            ++stats.culledByPvs;
            return;
        }
        const glm::vec3 toOrigin = piece.origin - p;
        const float distance = glm::length(toOrigin);
        if (distance <= 0.0f) return;
        const glm::vec3 dir = toOrigin / distance;
        const glm::vec3 pushed =
            d > -kPushDistance && d < kPushDistance ? p + piece.normal * (kPushDistance - d) : p;
        float f = 0.0f;
        const glm::vec3 toCentroid = piece.centroid - pushed;
        const float far2 = glm::dot(toCentroid, toCentroid);
        if (far2 > 25.0f * piece.radius * piece.radius) {
            const float r = std::sqrt(far2);
            const glm::vec3 l = toCentroid / r;
            f = piece.area * std::max(glm::dot(dir, l), 0.0f) * std::max(-glm::dot(piece.normal, l), 0.0f) /
                (kTwoPi * 0.5f * far2);
        } else {
            f = unclippedFormFactor(pushed, dir, piece.winding);
        }
        const float value = e.value * f;
        if (value < lights_.cutoff || value <= dropAtOrBelow) {
            if (value > 0.0f) ++stats.culledByEnvelope;
            return;
        }
        glm::vec3 origin = p;
        float remaining = distance - 0.1f;
        if (!DirectLighting::applyShadowStart(start, origin, dir, remaining)) return;
        const DirectLighting::LightArrival arrival{k, dir, e.color * value, DirectLighting::Source::Area};
        if (remaining <= 0.0f) {
            out.push_back(arrival);
            return;
        }
        ++stats.shadowRays;
        rays[count] = {origin, dir, remaining};
        pending[count] = arrival;
        if (++count == RayTracer::kPacketSize) flush();
    };
    for (uint32_t index : emitters) {
        const AreaEmitter& e = lights_.emitters[index];
        for (const GridAreaPiece& piece : piecesOf(index)) {
            const float reach =
                piece.radius + kPushDistance + std::sqrt(e.value * piece.area / (0.5f * kTwoPi * threshold));
            for (const PointTile& tile : tiles) {
                const glm::vec3 gap = glm::max(
                    glm::max(tile.mins - piece.centroid, piece.centroid - tile.maxs), glm::vec3(0.0f));
                if (glm::dot(gap, gap) > reach * reach) {
                    stats.culledByEnvelope += tile.points.size();
                    continue;
                }
                for (size_t k : tile.points) {
                    const glm::vec3 fromCentroid = points[k] - piece.centroid;
                    if (glm::dot(fromCentroid, fromCentroid) > reach * reach) {
                        ++stats.culledByEnvelope;
                        continue;
                    }
                    consider(e, piece, k);
                }
            }
        }
    }
    if (count > 0) flush();
}

} // namespace q3l
