#include "q3light/direct.h"

#include "q3light/progress.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <span>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace q3l {

void DirectStats::add(const DirectStats& o) {
    samples += o.samples;
    lightTests += o.lightTests;
    culledByPvs += o.culledByPvs;
    culledByPlane += o.culledByPlane;
    culledByEnvelope += o.culledByEnvelope;
    culledBySpot += o.culledBySpot;
    shadowRays += o.shadowRays;
    sunSkipped += o.sunSkipped;
}

DirectLighting::DirectLighting(const Scene& scene, const LightSet& lights, const RayTracer& tracer)
    : scene_(scene), lights_(lights), tracer_(tracer), surfaceClusters_(scene.bsp->surfaces.size()) {
    const bsp::Bsp& bsp = *scene.bsp;
    for (const bsp::Leaf& leaf : bsp.leafs) {
        if (leaf.cluster < 0) continue;
        for (int k = 0; k < leaf.numLeafSurfaces; ++k) {
            auto& list = surfaceClusters_[size_t(bsp.leafSurfaces[size_t(leaf.firstLeafSurface + k)])];
            if (std::find(list.begin(), list.end(), leaf.cluster) == list.end()) list.push_back(leaf.cluster);
        }
    }
    for (auto& list : surfaceClusters_)
        std::sort(list.begin(), list.end());
    for (const SurfaceMaterial& m : scene.materials)
        anySky_ = anySky_ || m.sky;
}

float DirectLighting::pointLightValue(const PointLight& light, const glm::vec3& point, float cosTheta,
                                      float distance, DirectStats* stats) {
    float spotFactor = 1.0f;
    if (light.spot) {
        const glm::vec3 fromLight = point - light.origin;
        const float along = glm::dot(fromLight, light.spotDirection);
        if (along <= 0.0f) {
            if (stats) ++stats->culledBySpot;
            return 0.0f;
        }
        const float coneRadius = light.spotRadiusByDistance * along;
        const float offAxis = glm::length(fromLight - light.spotDirection * along);
        if (offAxis >= coneRadius) {
            if (stats) ++stats->culledBySpot;
            return 0.0f;
        }
        // A soft edge over the outer 32 units of the cone.
        if (offAxis > coneRadius - 32.0f) spotFactor = (coneRadius - offAxis) / 32.0f;
    }
    const float angle = light.noAngle ? 1.0f : cosTheta;
    float value;
    if (light.linear) {
        value = light.photons / 8000.0f * angle - light.fade * distance;
    } else {
        const float d = std::max(distance, 16.0f);
        value = light.photons * angle / (d * d);
    }
    return std::max(value, 0.0f) * spotFactor;
}

LightCandidates DirectLighting::candidatesForGrid(const LuxelGrid& g, DirectStats& stats) const {
    glm::vec3 mins(1e30f), maxs(-1e30f);
    for (const glm::vec3& p : g.position) {
        mins = glm::min(mins, p);
        maxs = glm::max(maxs, p);
    }
    mins -= glm::vec3(kSampleOffset + 8.0f);
    maxs += glm::vec3(kSampleOffset + 8.0f);
    const bsp::Surface& surface = scene_.bsp->surfaces[size_t(g.surface)];
    glm::vec3 planeNormal(0.0f);
    float planeDist = 0.0f;
    bool planar = surface.surfaceType == bsp::SurfacePlanar && !g.normal.empty();
    if (planar) {
        // All luxel normals equal for a flat, unsmoothed face: then the plane can cull lights.
        planeNormal = g.normal[0];
        for (const glm::vec3& n : g.normal)
            planar = planar && glm::dot(n, planeNormal) > 0.9999f;
        planeDist = glm::dot(planeNormal, g.position[0]) - 1.0f;
    }
    return candidates(mins, maxs, surfaceClusters(g.surface), planar ? &planeNormal : nullptr, planeDist,
                      stats);
}

LightCandidates DirectLighting::allLights() const {
    LightCandidates c;
    for (uint32_t i = 0; i < lights_.points.size(); ++i)
        c.points.push_back(i);
    for (uint32_t i = 0; i < lights_.emitters.size(); ++i)
        c.areas.push_back(i);
    for (uint32_t i = 0; i < lights_.suns.size(); ++i)
        c.suns.push_back(i);
    return c;
}

LightCandidates DirectLighting::candidates(const glm::vec3& mins, const glm::vec3& maxs,
                                           const std::vector<int>& clusters, const glm::vec3* planeNormal,
                                           float planeDist, DirectStats& stats) const {
    const auto& vis = scene_.bsp->visibility;
    auto seenFrom = [&](int lightCluster) {
        if (lightCluster < 0 || clusters.empty() || vis.empty()) return true;
        for (int c : clusters)
            if (vis.visible(lightCluster, c)) return true;
        return false;
    };
    auto boxDistance = [&](const glm::vec3& p) {
        const glm::vec3 d = glm::max(glm::max(mins - p, p - maxs), glm::vec3(0.0f));
        return glm::length(d);
    };
    LightCandidates c;
    for (uint32_t i = 0; i < lights_.points.size(); ++i) {
        const PointLight& l = lights_.points[i];
        if (planeNormal && glm::dot(*planeNormal, l.origin) - planeDist <= 0.0f) {
            ++stats.culledByPlane;
            continue;
        }
        if (boxDistance(l.origin) > l.envelope) {
            ++stats.culledByEnvelope;
            continue;
        }
        if (!seenFrom(l.cluster)) {
            ++stats.culledByPvs;
            continue;
        }
        c.points.push_back(i);
    }
    for (uint32_t i = 0; i < lights_.emitters.size(); ++i) {
        const AreaEmitter& e = lights_.emitters[i];
        if (planeNormal) {
            // Culled when the emitter lies wholly behind the receiver's plane.
            bool anyFront = false;
            for (uint32_t t = e.firstTriangle; t < e.firstTriangle + e.triangleCount && !anyFront; ++t)
                for (const glm::vec3& v : lights_.emitterTriangles[t])
                    anyFront = anyFront || glm::dot(*planeNormal, v) - planeDist > 0.01f;
            if (!anyFront) {
                ++stats.culledByPlane;
                continue;
            }
        }
        // Box-to-box distance against the envelope.
        const glm::vec3 gap = glm::max(glm::max(mins - e.maxs, e.mins - maxs), glm::vec3(0.0f));
        if (glm::length(gap) > e.envelope) {
            ++stats.culledByEnvelope;
            continue;
        }
        if (!seenFrom(e.cluster)) {
            ++stats.culledByPvs;
            continue;
        }
        c.areas.push_back(i);
    }
    for (uint32_t i = 0; i < lights_.suns.size(); ++i) {
        if (planeNormal && glm::dot(*planeNormal, lights_.suns[i].direction) <= 0.0f) {
            ++stats.sunSkipped;
            continue;
        }
        c.suns.push_back(i);
    }
    return c;
}

namespace {

constexpr float kPi = 3.14159265f;

// Shadow rays waiting for a packet. When traced, each ray's transmission goes to sink(pending, t).
// Rays arrive light by light over neighbouring points, so a packet is coherent.
struct PendingShadow {
    size_t slot;                                                   // the point the ray starts from
    glm::vec3 weight;                                              // light carried when nothing blocks
    glm::vec3 direction;                                           // toward the light (for arrivals)
    DirectLighting::Source source = DirectLighting::Source::Point; // (for arrivals)
};

template <typename Sink> class ShadowBatch {
  public:
    ShadowBatch(const RayTracer& tracer, Sink sink) : tracer_(tracer), sink_(std::move(sink)) {}
    ShadowBatch(const ShadowBatch&) = delete;
    ShadowBatch& operator=(const ShadowBatch&) = delete;

    void add(const glm::vec3& origin, const glm::vec3& dir, float distance, const PendingShadow& pending) {
        rays_[count_] = {origin, dir, distance};
        pending_[count_] = pending;
        if (++count_ == RayTracer::kPacketSize) flush();
    }
    void flush() {
        if (count_ == 0) return;
        glm::vec3 transmission[RayTracer::kPacketSize];
        tracer_.transmission(rays_, count_, transmission);
        for (int i = 0; i < count_; ++i)
            sink_(pending_[i], transmission[i]);
        count_ = 0;
    }

  private:
    const RayTracer& tracer_;
    Sink sink_;
    ShadowRay rays_[RayTracer::kPacketSize];
    PendingShadow pending_[RayTracer::kPacketSize];
    int count_ = 0;
};

// True when the whole box lies in front of the plane through `point` with normal `n`.
bool boxInFront(const glm::vec3& mins, const glm::vec3& maxs, const glm::vec3& point, const glm::vec3& n) {
    const glm::vec3 nearest(n.x >= 0.0f ? mins.x : maxs.x, n.y >= 0.0f ? mins.y : maxs.y,
                            n.z >= 0.0f ? mins.z : maxs.z);
    return glm::dot(nearest - point, n) > 0.0f;
}

} // namespace

glm::vec3 DirectLighting::lightAt(const glm::vec3& point, const glm::vec3& normal,
                                  const LightCandidates& candidates, bool receiveShadows,
                                  DirectStats& stats) const {
    const SamplePoint sample{point, normal};
    glm::vec3 light(0.0f);
    lightPoints(std::span(&sample, 1), candidates, receiveShadows, std::span(&light, 1), stats);
    return light;
}

void DirectLighting::lightPoints(std::span<const SamplePoint> points, const LightCandidates& candidates,
                                 bool receiveShadows, std::span<glm::vec3> out, DirectStats& stats) const {
    std::vector<int> clusters(points.size());
    for (size_t k = 0; k < points.size(); ++k) {
        clusters[k] = scene_.clusterAt(points[k].position);
        out[k] = glm::vec3(0.0f);
    }
    stats.samples += points.size();
    ShadowBatch batch(tracer_,
                      [&](const PendingShadow& p, const glm::vec3& t) { out[p.slot] += p.weight * t; });
    // Light by light over all points: each light's data stays in cache and its rays go out in packets.
    for (uint32_t index : candidates.points) {
        const PointLight& light = lights_.points[index];
        for (size_t k = 0; k < points.size(); ++k) {
            const SamplePoint& s = points[k];
            ++stats.lightTests;
            out[k] += pointLightTerms(light, s.position, &s.normal, clusters[k], receiveShadows, stats,
                                      [&](const glm::vec3& weight, const glm::vec3& dir, float distance) {
                                          batch.add(s.position, dir, distance, {k, weight, dir});
                                      });
        }
    }
    for (uint32_t index : candidates.suns) {
        const SunLight& sun = lights_.suns[index];
        for (size_t k = 0; k < points.size(); ++k) {
            const float cosTheta = glm::dot(points[k].normal, sun.direction);
            if (cosTheta <= 0.0f) continue;
            const float value = sun.intensity * cosTheta;
            if (value < lights_.cutoff * 0.1f) continue;
            glm::vec3 t(1.0f);
            if (receiveShadows) {
                ++stats.shadowRays;
                t = tracer_.skyTransmission(points[k].position, sun.direction);
            }
            out[k] += sun.color * value * t;
        }
    }
    EmitterScratch scratch;
    for (uint32_t index : candidates.areas) {
        const AreaEmitter& emitter = lights_.emitters[index];
        for (size_t k = 0; k < points.size(); ++k) {
            const SamplePoint& s = points[k];
            ++stats.lightTests;
            out[k] +=
                emitterTerms(emitter, s.position, &s.normal, clusters[k], receiveShadows, stats, true,
                             scratch, [&](const glm::vec3& weight, const glm::vec3& dir, float distance) {
                                 batch.add(s.position, dir, distance, {k, weight, dir});
                             });
        }
    }
    if (!lights_.skies.empty()) {
        const std::vector<glm::vec3> sky = skyLight(points, receiveShadows, stats);
        for (size_t k = 0; k < points.size(); ++k)
            out[k] += sky[k];
    }
    batch.flush();
}

bool DirectLighting::applyShadowStart(const ShadowStart* start, glm::vec3& origin, const glm::vec3& dir,
                                      float& distance) {
    if (!start || start->radius <= 0.0f) return true;
    const float skipped = std::min(start->radius, distance);
    const glm::vec3 to = origin + dir * skipped;
    if (start->open && !start->open(origin, to)) return false;
    origin = to;
    distance -= skipped;
    return true;
}

std::vector<DirectLighting::LightArrival> DirectLighting::lightArrivals(std::span<const glm::vec3> points,
                                                                        const LightCandidates& candidates,
                                                                        DirectStats& stats, bool nearField,
                                                                        const ShadowStart* start,
                                                                        float pointFloor) const {
    std::vector<LightArrival> out;
    auto arrive = [&](size_t k, const glm::vec3& direction, const glm::vec3& color, Source source) {
        if (color.x + color.y + color.z > 0.0f) out.push_back({k, direction, color, source});
    };
    ShadowBatch shadowRays(tracer_, [&](const PendingShadow& p, const glm::vec3& t) {
        arrive(p.slot, p.direction, p.weight * t, p.source);
    });
    // Shadow rays through `start` (ShadowStart) first.
    struct StartedBatch {
        decltype(shadowRays)& rays;
        const ShadowStart* start;
        decltype(arrive)& unshadowed;
        void add(glm::vec3 origin, const glm::vec3& dir, float distance, const PendingShadow& pending) {
            if (!applyShadowStart(start, origin, dir, distance)) return;
            if (distance <= 0.0f)
                return unshadowed(pending.slot, pending.direction, pending.weight, pending.source);
            rays.add(origin, dir, distance, pending);
        }
        void flush() { rays.flush(); }
    } batch{shadowRays, start, arrive};
    std::vector<int> clusters(points.size());
    for (size_t k = 0; k < points.size(); ++k)
        clusters[k] = scene_.clusterAt(points[k]);
    for (uint32_t index : candidates.points) {
        const PointLight& light = lights_.points[index];
        for (size_t k = 0; k < points.size(); ++k) {
            ++stats.lightTests;
            const glm::vec3 toLight = glm::normalize(light.origin - points[k]);
            arrive(
                k, toLight,
                pointLightTerms(light, points[k], nullptr, clusters[k], true, stats,
                                [&](const glm::vec3& weight, const glm::vec3& dir, float distance) {
                                    if (std::max({weight.x, weight.y, weight.z}) <= pointFloor) return;
                                    batch.add(points[k], dir, distance, {k, weight, toLight, Source::Point});
                                }),
                Source::Point);
        }
    }
    for (uint32_t index : candidates.suns) {
        const SunLight& sun = lights_.suns[index];
        for (size_t k = 0; k < points.size(); ++k) {
            ++stats.shadowRays;
            glm::vec3 origin = points[k];
            float distance = RayTracer::kSkyDistance;
            if (!applyShadowStart(start, origin, sun.direction, distance)) continue;
            arrive(k, sun.direction,
                   sun.color * sun.intensity * tracer_.skyTransmission(origin, sun.direction), Source::Sun);
        }
    }
    EmitterScratch scratch;
    for (uint32_t index : candidates.areas) {
        const AreaEmitter& e = lights_.emitters[index];
        for (size_t k = 0; k < points.size(); ++k) {
            ++stats.lightTests;
            const glm::vec3 toEmitter = glm::normalize(e.centroid - points[k]);
            arrive(k, toEmitter,
                   emitterTerms(e, points[k], nullptr, clusters[k], true, stats, nearField, scratch,
                                [&](const glm::vec3& weight, const glm::vec3& dir, float distance) {
                                    batch.add(points[k], dir, distance, {k, weight, toEmitter, Source::Area});
                                }),
                   Source::Area);
        }
    }
    if (!lights_.skies.empty()) {
        // Each sky direction in view arrives whole, as q3map2's grid takes each of a dome's suns.
        std::vector<SamplePoint> cells(points.size());
        for (size_t k = 0; k < points.size(); ++k)
            cells[k] = {points[k], glm::vec3(0.0f, 0.0f, 1.0f)};
        traceSky(
            cells, true, SkyReceiver::GridCell, stats,
            [&](size_t k, const glm::vec3& dir, const glm::vec3& colour) {
                arrive(k, dir, colour, Source::Sky);
            },
            start);
    }
    batch.flush();
    return out;
}

template <typename Shadow>
glm::vec3 DirectLighting::pointLightTerms(const PointLight& light, const glm::vec3& point,
                                          const glm::vec3* normal, int cluster, bool receiveShadows,
                                          DirectStats& stats, Shadow&& shadow) const {
    const glm::vec3 d = light.origin - point;
    const float distance = glm::length(d);
    if (distance > light.envelope || distance <= 0.0f) {
        ++stats.culledByEnvelope;
        return glm::vec3(0.0f);
    }
    const glm::vec3 l = d / distance;
    const float cosTheta = normal ? glm::dot(*normal, l) : 1.0f;
    if (cosTheta <= 0.0f) {
        ++stats.culledByPlane;
        return glm::vec3(0.0f);
    }
    if (light.cluster >= 0 && cluster >= 0 && !scene_.bsp->visibility.visible(light.cluster, cluster)) {
        ++stats.culledByPvs;
        return glm::vec3(0.0f);
    }
    const float value = pointLightValue(light, point, cosTheta, distance, &stats);
    if (value < lights_.cutoff) {
        if (value > 0.0f) ++stats.culledByEnvelope;
        return glm::vec3(0.0f);
    }
    if (!receiveShadows) return light.color * value;
    ++stats.shadowRays;
    shadow(light.color * value, l, distance - 0.1f);
    return glm::vec3(0.0f);
}

template <typename Shadow>
glm::vec3 DirectLighting::emitterTerms(const AreaEmitter& e, const glm::vec3& point, const glm::vec3* normal,
                                       int cluster, bool receiveShadows, DirectStats& stats, bool nearField,
                                       EmitterScratch& scratch, Shadow&& shadow) const {
    const auto& vis = scene_.bsp->visibility;
    const glm::vec3 gap = glm::max(glm::max(e.mins - point, point - e.maxs), glm::vec3(0.0f));
    const float boxDistance = glm::length(gap);
    if (boxDistance > e.envelope) {
        ++stats.culledByEnvelope;
        return glm::vec3(0.0f);
    }
    if (e.planar && glm::dot(point - e.centroid, e.normal) <= 0.0f) {
        ++stats.culledByPlane;
        return glm::vec3(0.0f);
    }
    if (e.cluster >= 0 && cluster >= 0 && !vis.visible(e.cluster, cluster)) {
        ++stats.culledByPvs;
        return glm::vec3(0.0f);
    }
    // Receivers without a surface (the grid) take the form factor of a surface facing the emitter.
    const glm::vec3 n = normal ? *normal : glm::normalize(e.centroid - point);
    const float distance = glm::length(point - e.centroid);

    // A cheap upper bound first: every emitter point q lies within `radius` of the centroid, so
    // |q − p| ≥ d − r, n·(q − p) ≤ n·(c − p) + r, and on a planar emitter cosθe = h / |q − p|. Emitters
    // that pass the box envelope but give under the cut-off here (grazing, or mostly behind the
    // receiver's plane) are spared the exact integral; no result changes.
    if (const float near = distance - e.radius; near > 1.0f) {
        const float cosReceiver = std::min(1.0f, (glm::dot(n, e.centroid - point) + e.radius) / near);
        const float cosEmitter =
            e.planar ? std::min(1.0f, glm::dot(point - e.centroid, e.normal) / near) : 1.0f;
        const float bound = e.value * e.area * std::max(cosReceiver, 0.0f) * cosEmitter / (kPi * near * near);
        if (bound * 1.001f < lights_.cutoff) {
            ++stats.culledByEnvelope;
            return glm::vec3(0.0f);
        }
    }

    // The exact form factor of the whole surface: its outline when nothing needs clipping, else its
    // triangles clipped to the receiver's hemisphere. Beyond 5 radii a planar emitter is a point source,
    // F = A cosθe cosθr / (π d²), within about (r/d)² ≈ 4 %.
    float f = 0.0f;
    if (e.planar && distance > 5.0f * e.radius) {
        const glm::vec3 l = (e.centroid - point) / distance;
        const float cosReceiver = glm::dot(n, l), cosEmitter = -glm::dot(e.normal, l);
        if (cosReceiver > 0.0f && cosEmitter > 0.0f)
            f = e.area * cosReceiver * cosEmitter / (kPi * distance * distance);
    } else if (e.planar && boxInFront(e.mins, e.maxs, point, n)) {
        f = pointToOutlineFormFactor(point, n, &lights_.emitterEdges[e.firstEdge], int(e.edgeCount));
    } else {
        f = pointToFacingTrianglesFormFactor(point, n, lights_, e, scratch.triangleClass);
    }
    const float value = e.value * f;
    if (value < lights_.cutoff) return glm::vec3(0.0f);
    if (!receiveShadows) return e.color * value;

    // A shadow ray toward `target` carrying `weight`; targets within 0.2 units count as visible.
    glm::vec3 unshadowed(0.0f);
    auto toward = [&](const glm::vec3& target, const glm::vec3& weight) {
        const glm::vec3 dt = target - point;
        const float dl = glm::length(dt);
        if (dl <= 0.2f) {
            unshadowed += weight;
            return;
        }
        ++stats.shadowRays;
        shadow(weight, dt / dl, dl - 0.1f);
    };
    const glm::vec3 offset = e.normal * 0.25f;
    if (!nearField || distance > 2.0f * e.radius) {
        toward(e.centroid + offset, e.color * value);
        return unshadowed;
    }

    // Near field: the visible fraction, from shadow rays to pieces made by bisecting the longest edge
    // while a piece is closer than `split` of its radii. Each ray is weighted by its piece's point-source
    // form factor, so a fully lit or fully shadowed point is exact and a penumbra is resolved by pieces.
    const float split2 = lights_.nearFieldSplit * lights_.nearFieldSplit;
    const float finest2 = e.finestEdge * e.finestEdge;
    std::vector<NearFieldPiece>& pieces = scratch.pieces;
    pieces.clear();
    float totalWeight = 0.0f;
    // A piece the split stops at: its shadow ray's weight, its point-source form factor.
    auto leaf = [&](const glm::vec3& centre, const glm::vec3& crossNormal, float area,
                    const glm::vec3& toPiece, float d2) {
        if (d2 <= 0.0f) return;
        const float d = std::sqrt(d2);
        const glm::vec3 l = toPiece / d;
        const float cosEmitter = area > 0.0f ? std::abs(glm::dot(crossNormal, l)) / (2.0f * area) : 0.0f;
        const float weight = area * std::max(glm::dot(n, l), 0.0f) * cosEmitter / (d * d);
        if (weight <= 0.0f) return;
        totalWeight += weight;
        pieces.push_back({centre, weight});
    };
    // Pieces past the precomputed trees (huge emitters with a fine q3map_lightSubdivide) split here.
    auto splitOnTheFly = [&](const EmitterPiece& from) {
        EmitterPiece stack[64];
        int top = 0;
        stack[top++] = from;
        while (top > 0) {
            const EmitterPiece piece = stack[--top];
            const glm::vec3 toPiece = piece.centre - point;
            const float d2 = glm::dot(toPiece, toPiece);
            if (d2 < split2 * piece.radius2 && piece.longestEdge2 > finest2 && top + 2 <= 64) {
                const glm::vec3& a = piece.v[piece.longestEdge];
                const glm::vec3& b = piece.v[(piece.longestEdge + 1) % 3];
                const glm::vec3& c = piece.v[(piece.longestEdge + 2) % 3];
                const glm::vec3 mid = (a + b) * 0.5f;
                stack[top++] = makeEmitterPiece(a, mid, c);
                stack[top++] = makeEmitterPiece(mid, b, c);
                continue;
            }
            leaf(piece.centre, piece.crossNormal, piece.area, toPiece, d2);
        }
    };
    // Bisect the longest edge while a piece is closer than `split` of its radii and longer than the
    // finest edge (long thin emitters, light strips, split along their length only), through the pieces
    // precomputed per triangle (LightSet::emitterPieces).
    for (uint32_t t = e.firstTriangle; t < e.firstTriangle + e.triangleCount; ++t) {
        uint32_t stack[64];
        int top = 0;
        stack[top++] = lights_.emitterPieceRoots[t];
        while (top > 0) {
            const EmitterPiece& piece = lights_.emitterPieces[stack[--top]];
            const glm::vec3 toPiece = piece.centre - point;
            const float d2 = glm::dot(toPiece, toPiece);
            if (d2 < split2 * piece.radius2 && piece.longestEdge2 > finest2 && top + 2 <= 64) {
                if (piece.child < 0) {
                    splitOnTheFly(piece);
                    continue;
                }
                stack[top++] = uint32_t(piece.child);
                stack[top++] = uint32_t(piece.child + 1);
                continue;
            }
            leaf(piece.centre, piece.crossNormal, piece.area, toPiece, d2);
        }
    }
    if (totalWeight <= 0.0f) {
        toward(e.centroid + offset, e.color * value);
        return unshadowed;
    }
    const glm::vec3 perWeight = e.color * (value / totalWeight);
    for (const NearFieldPiece& piece : pieces)
        toward(piece.centre + offset, perWeight * piece.weight);
    return unshadowed;
}

namespace {

// Stratified cosine-weighted directions about +z, `count` of them, offset by a per-point rotation.
uint32_t hashPoint(const glm::vec3& p) {
    uint32_t h = 2166136261u;
    for (int k = 0; k < 3; ++k) {
        uint32_t bits;
        std::memcpy(&bits, &p[k], 4);
        h = (h ^ bits) * 16777619u;
    }
    h ^= h >> 15;
    h *= 0x2c1b3c6du;
    h ^= h >> 12;
    return h;
}

} // namespace

template <typename Sink>
void DirectLighting::traceSky(std::span<const SamplePoint> points, bool receiveShadows, SkyReceiver receiver,
                              DirectStats& stats, Sink&& sink, const ShadowStart* start) const {
    // q3map2's N suns of a dome, in their continuous form: E(n) = V · [(N − 1)/N · mean over elevation
    // e ∈ [0, e_top] and azimuth φ ∈ [0, 2π) of max(0, n·ω) · visible(ω) + 1/N · max(0, n_z) · visible(+z)]
    // on a surface; in the grid, which takes each sun whole, without the cosines. The mean is sampled on
    // rows × columns strata of (e, φ) that tile the rectangle exactly (16 = 4 × 4, 32 = 8 × 4), over the
    // highest e_top of the domes (a lower dome counts the samples below its own): on a surface jittered
    // per point and stratum; in the grid at the strata's centres, a fixed rule like q3map2's own suns, so
    // that the dominant direction of neighbouring cells does not jitter (against the shipped oacmpdm8
    // grid, 7.7° mean direction error; jittered, 12.7°). Directions with n·ω ≤ 0 carry nothing and are
    // not traced. The rays go out stratum by stratum over the points, so that a packet holds neighbouring
    // points' rays within one stratum; the zenith's rays go last.
    const bool surface = receiver == SkyReceiver::Surface;
    const int n = std::max(lights_.skySamples, 1);
    int columns = std::max(1, int(std::sqrt(float(n))));
    while (n % columns != 0)
        --columns;
    const int rows = n / columns;
    float top = 0.0f;
    for (const SkyDome& sky : lights_.skies)
        top = std::max(top, sky.topElevation());
    // What a ring sample of weight 1 carries of each dome below that dome's top (the samples below it stand
    // for its rings: n · e_top / top of them on average), and what the zenith's carries of all domes.
    std::vector<glm::vec3> ringSample(lights_.skies.size());
    glm::vec3 zenithColour(0.0f);
    for (size_t d = 0; d < lights_.skies.size(); ++d) {
        const SkyDome& sky = lights_.skies[d];
        const float suns = float(sky.sunCount());
        ringSample[d] =
            sky.color * sky.value * ((suns - 1.0f) / suns * top / (sky.topElevation() * float(n)));
        zenithColour += sky.color * sky.value / suns;
    }
    auto ringColour = [&](float elevation) {
        glm::vec3 sum(0.0f);
        for (size_t d = 0; d < lights_.skies.size(); ++d)
            if (elevation < lights_.skies[d].topElevation()) sum += ringSample[d];
        return sum;
    };
    struct Pending {
        size_t point;
        glm::vec3 dir;
        glm::vec3 colour; // what the sample carries when the sky is in view
    };
    ShadowRay rays[RayTracer::kPacketSize];
    Pending pending[RayTracer::kPacketSize];
    int count = 0;
    auto flush = [&] {
        glm::vec3 t[RayTracer::kPacketSize];
        tracer_.skyTransmission(rays, count, t);
        for (int i = 0; i < count; ++i) {
            const float visible = (t[i].x + t[i].y + t[i].z) / 3.0f;
            if (visible > 0.0f) sink(pending[i].point, pending[i].dir, pending[i].colour * visible);
        }
        count = 0;
    };
    auto trace = [&](const glm::vec3& origin, const Pending& p) {
        if (!receiveShadows) {
            sink(p.point, p.dir, p.colour);
            return;
        }
        ++stats.shadowRays;
        glm::vec3 from = origin;
        float distance = RayTracer::kSkyDistance;
        if (!applyShadowStart(start, from, p.dir, distance)) return;
        rays[count] = {from, p.dir, RayTracer::kSkyDistance};
        pending[count] = p;
        if (++count == RayTracer::kPacketSize) flush();
    };
    std::vector<uint32_t> hashes(points.size());
    for (size_t k = 0; k < points.size(); ++k)
        hashes[k] = hashPoint(points[k].position);
    for (int stratum = 0; stratum < n; ++stratum) {
        const int r = stratum / columns, c = stratum % columns;
        for (size_t k = 0; k < points.size(); ++k) {
            uint32_t h = hashes[k] ^ (uint32_t(stratum + 1) * 0x9E3779B9u);
            h ^= h >> 16;
            h *= 0x7feb352du;
            h ^= h >> 15;
            const float ju = surface ? float(h & 0xFFFFu) / 65536.0f : 0.5f;
            const float jv = surface ? float(h >> 16) / 65536.0f : 0.5f;
            const float elevation = top * (float(r) + ju) / float(rows);
            const float azimuth = 6.2831853f * (float(c) + jv) / float(columns);
            const float cosE = std::cos(elevation);
            const glm::vec3 d(cosE * std::cos(azimuth), cosE * std::sin(azimuth), std::sin(elevation));
            const float weight = surface ? glm::dot(points[k].normal, d) : 1.0f;
            if (weight <= 0.0f) continue;
            trace(points[k].position, {k, d, weight * ringColour(elevation)});
        }
    }
    // The zenith's ray leans by 0.1°: a ray exactly along an axis can slip through the cracks between BSP
    // faces one way in a packet and the other alone (trace_embree.cpp).
    const glm::vec3 zenith = glm::normalize(glm::vec3(0.0012f, 0.0021f, 1.0f));
    for (size_t k = 0; k < points.size(); ++k) {
        const float weight = surface ? glm::dot(points[k].normal, zenith) : 1.0f;
        if (weight > 0.0f) trace(points[k].position, {k, zenith, weight * zenithColour});
    }
    if (count > 0) flush();
}

std::vector<glm::vec3> DirectLighting::skyLight(std::span<const SamplePoint> points, bool receiveShadows,
                                                DirectStats& stats) const {
    std::vector<glm::vec3> out(points.size(), glm::vec3(0.0f));
    traceSky(points, receiveShadows, SkyReceiver::Surface, stats,
             [&](size_t k, const glm::vec3&, const glm::vec3& colour) { out[k] += colour; });
    return out;
}

glm::vec3 liftSamplePoint(const Scene& scene, const glm::vec3& position, const glm::vec3& normal) {
    glm::vec3 p = position + normal * kSampleOffset;
    for (int step = 0; step < 4 && scene.insideSolid(p); ++step)
        p += normal * 2.0f;
    return p;
}

namespace {

// A sample point inside luxel (i, j) at fractional offset (du, dv) in [-0.5, 0.5]: bilinear between the
// centres of the luxel and its neighbours (extrapolated at the border), which keeps it on the surface.
glm::vec3 subLuxelPosition(const LuxelGrid& g, int i, int j, float du, float dv) {
    auto at = [&](int a, int b) {
        return g.position[g.index(std::clamp(a, 0, g.width - 1), std::clamp(b, 0, g.height - 1))];
    };
    const glm::vec3 c = at(i, j);
    glm::vec3 stepU(0.0f), stepV(0.0f);
    if (g.width > 1) stepU = (i + 1 < g.width) ? at(i + 1, j) - c : c - at(i - 1, j);
    if (g.height > 1) stepV = (j + 1 < g.height) ? at(i, j + 1) - c : c - at(i, j - 1);
    if (du < 0.0f && i > 0) stepU = c - at(i - 1, j);
    if (dv < 0.0f && j > 0) stepV = c - at(i, j - 1);
    return c + stepU * du + stepV * dv;
}

// The sample points of luxel (i, j), appended to `out`: its centre, or n×n ordered subsamples.
void appendLuxelSamples(const Scene& scene, const LuxelGrid& g, int i, int j, int n,
                        std::vector<SamplePoint>& out) {
    const glm::vec3 normal = g.normal[g.index(i, j)];
    if (n <= 1) {
        out.push_back({liftSamplePoint(scene, g.samplePosition[g.index(i, j)], normal), normal});
        return;
    }
    for (int b = 0; b < n; ++b)
        for (int a = 0; a < n; ++a) {
            const float du = (float(a) + 0.5f) / float(n) - 0.5f;
            const float dv = (float(b) + 0.5f) / float(n) - 0.5f;
            out.push_back({liftSamplePoint(scene, subLuxelPosition(g, i, j, du, dv), normal), normal});
        }
}

// Lights the luxels `luxels` (indices into the grid) with n×n samples each, all of them in one pass so
// that their shadow rays travel in packets; each luxel gets the mean of its samples.
void lightLuxelSet(const DirectLighting& lighting, const LuxelGrid& g, const std::vector<size_t>& luxels,
                   int n, const LightCandidates& candidates, bool receiveShadows,
                   std::vector<glm::vec3>& light, DirectStats& stats) {
    const size_t perLuxel = n <= 1 ? 1 : size_t(n) * size_t(n);
    std::vector<SamplePoint> samples;
    samples.reserve(luxels.size() * perLuxel);
    for (size_t index : luxels)
        appendLuxelSamples(lighting.scene(), g, int(index % size_t(g.width)), int(index / size_t(g.width)), n,
                           samples);
    std::vector<glm::vec3> values(samples.size());
    lighting.lightPoints(samples, candidates, receiveShadows, values, stats);
    for (size_t k = 0; k < luxels.size(); ++k) {
        glm::vec3 sum(0.0f);
        for (size_t s = 0; s < perLuxel; ++s)
            sum += values[k * perLuxel + s];
        light[luxels[k]] = perLuxel == 1 ? sum : sum / float(perLuxel);
    }
}

void gaussianFilter(const LuxelGrid& g, std::vector<glm::vec3>& light) {
    std::vector<glm::vec3> out(light.size());
    for (int j = 0; j < g.height; ++j)
        for (int i = 0; i < g.width; ++i) {
            if (!g.mapped[g.index(i, j)]) {
                out[g.index(i, j)] = light[g.index(i, j)];
                continue;
            }
            glm::vec3 sum(0.0f);
            float weight = 0.0f;
            for (int b = -1; b <= 1; ++b)
                for (int a = -1; a <= 1; ++a) {
                    const int x = i + a, y = j + b;
                    if (x < 0 || y < 0 || x >= g.width || y >= g.height || !g.mapped[g.index(x, y)]) continue;
                    const float w = float((2 - std::abs(a)) * (2 - std::abs(b)));
                    sum += light[g.index(x, y)] * w;
                    weight += w;
                }
            out[g.index(i, j)] = sum / weight;
        }
    light = std::move(out);
}

} // namespace

LuxelLight lightLuxels(const DirectLighting& lighting, const LightmapLayout& layout,
                       const LightOptions& options, LightmapDirectStats& stats) {
    const Scene& scene = lighting.scene();
    LuxelLight out;
    out.grids.resize(layout.grids.size());
    std::vector<LightmapDirectStats> perGrid(layout.grids.size());
    ProgressBar progress("direct light", layout.grids.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, layout.grids.size(), 1),
                      [&](const tbb::blocked_range<size_t>& r) {
                          for (size_t gi = r.begin(); gi != r.end(); ++gi) {
                              const LuxelGrid& g = layout.grids[gi];
                              LightmapDirectStats& st = perGrid[gi];
                              const SurfaceMaterial& material = scene.materials[size_t(g.surface)];
                              std::vector<glm::vec3>& light = out.grids[gi];
                              light.assign(size_t(g.width) * size_t(g.height), glm::vec3(0.0f));

                              const LightCandidates candidates = lighting.candidatesForGrid(g, st.direct);

                              const int super = std::max(options.super, 1);
                              std::vector<size_t> mapped;
                              for (size_t index = 0; index < light.size(); ++index)
                                  if (g.mapped[index]) mapped.push_back(index);
                              st.luxels += mapped.size();
                              lightLuxelSet(lighting, g, mapped, super, candidates, material.receiveShadows,
                                            light, st.direct);

                              // Adaptive subsampling where a luxel differs from a neighbour by more than 2
                              // units (shadow edges).
                              if (options.samples > 1) {
                                  std::vector<uint8_t> refine(light.size(), 0);
                                  for (int j = 0; j < g.height; ++j)
                                      for (int i = 0; i < g.width; ++i) {
                                          if (!g.mapped[g.index(i, j)]) continue;
                                          const glm::vec3 c = light[g.index(i, j)];
                                          for (auto [a, b] : {std::pair{1, 0}, std::pair{0, 1}}) {
                                              const int x = i + a, y = j + b;
                                              if (x >= g.width || y >= g.height || !g.mapped[g.index(x, y)])
                                                  continue;
                                              const glm::vec3 d = glm::abs(light[g.index(x, y)] - c);
                                              if (std::max({d.x, d.y, d.z}) > 2.0f)
                                                  refine[g.index(i, j)] = refine[g.index(x, y)] = 1;
                                          }
                                      }
                                  const int n = std::max(options.samples, super);
                                  std::vector<size_t> refined;
                                  for (size_t index = 0; index < refine.size(); ++index)
                                      if (refine[index]) refined.push_back(index);
                                  st.adaptiveLuxels += refined.size();
                                  lightLuxelSet(lighting, g, refined, n == super ? n + 1 : n, candidates,
                                                material.receiveShadows, light, st.direct);
                              }
                              if (options.filter) gaussianFilter(g, light);
                              progress.advance();
                          }
                      });
    for (const LightmapDirectStats& s : perGrid) {
        stats.direct.add(s.direct);
        stats.luxels += s.luxels;
        stats.adaptiveLuxels += s.adaptiveLuxels;
    }
    return out;
}

} // namespace q3l
