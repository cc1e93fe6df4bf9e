#include "q3light/direct.h"

#include "bsp/bsp_tree.h"
#include "bsp/vec_math.h"
#include "q3light/adaptive_samples.h"
#include "q3light/progress.h"
#include "q3light/sampling.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <optional>
#include <span>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vector_relational.hpp>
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
    // A leaf counts for a surface only where its bounds meet the surface's (q3map2's test): the BSP stage
    // lists a brush model's surfaces in a leaf without bounds, which would confine their samples to that
    // leaf's cluster.
    std::vector<glm::vec3> surfaceMins(bsp.surfaces.size(), glm::vec3(1e30f)),
        surfaceMaxs(bsp.surfaces.size(), glm::vec3(-1e30f));
    for (size_t si = 0; si < bsp.surfaces.size(); ++si) {
        const bsp::Surface& s = bsp.surfaces[si];
        for (int v = 0; v < s.numVerts; ++v) {
            const glm::vec3 p = bsp::toVec3(bsp.drawVerts[size_t(s.firstVert + v)].xyz);
            surfaceMins[si] = glm::min(surfaceMins[si], p);
            surfaceMaxs[si] = glm::max(surfaceMaxs[si], p);
        }
    }
    for (const bsp::Leaf& leaf : bsp.leafs) {
        if (leaf.cluster < 0) continue;
        const glm::vec3 leafMins(float(leaf.mins[0]), float(leaf.mins[1]), float(leaf.mins[2]));
        const glm::vec3 leafMaxs(float(leaf.maxs[0]), float(leaf.maxs[1]), float(leaf.maxs[2]));
        for (int k = 0; k < leaf.numLeafSurfaces; ++k) {
            const int32_t si = bsp.leafSurfaces[size_t(leaf.firstLeafSurface + k)];
            if (glm::any(glm::lessThan(surfaceMaxs[size_t(si)], leafMins)) ||
                glm::any(glm::greaterThan(surfaceMins[size_t(si)], leafMaxs)))
                continue;
            auto& list = surfaceClusters_[size_t(si)];
            if (std::find(list.begin(), list.end(), leaf.cluster) == list.end()) list.push_back(leaf.cluster);
        }
    }
    for (auto& list : surfaceClusters_)
        std::sort(list.begin(), list.end());
    // The clusters from which some sky surface is potentially visible: a sun ray that reaches the sky
    // passes through the portals between the point's cluster and the sky surface's, so elsewhere the
    // suns need no rays. Without vis data, or when no leaf lists a sky surface, every cluster counts.
    std::vector<int> skyClusters;
    for (size_t i = 0; i < scene.materials.size(); ++i)
        if (scene.materials[i].sky)
            skyClusters.insert(skyClusters.end(), surfaceClusters_[i].begin(), surfaceClusters_[i].end());
    std::sort(skyClusters.begin(), skyClusters.end());
    skyClusters.erase(std::unique(skyClusters.begin(), skyClusters.end()), skyClusters.end());
    const auto& vis = bsp.visibility;
    if (!vis.empty() && !skyClusters.empty()) {
        clusterSeesSky_.assign(size_t(vis.numClusters), 0);
        for (int c = 0; c < vis.numClusters; ++c)
            for (int sky : skyClusters)
                if (vis.visible(c, sky)) {
                    clusterSeesSky_[size_t(c)] = 1;
                    break;
                }
    }
}

bool DirectLighting::seesSky(int cluster) const {
    return cluster < 0 || clusterSeesSky_.empty() || size_t(cluster) >= clusterSeesSky_.size() ||
           clusterSeesSky_[size_t(cluster)] != 0;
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
    float angle = light.noAngle ? 1.0f : angleTerm(cosTheta, light.halfLambert);
    if (light.angleScale != 0.0f) angle = std::min(angle / light.angleScale, 1.0f);
    if (light.extraDistance > 0.0f)
        distance = std::sqrt(distance * distance + light.extraDistance * light.extraDistance);
    float value;
    if (light.linear) {
        value = light.photons / 8000.0f * angle - light.fade * distance;
    } else {
        const float d = std::max(distance, 16.0f);
        value = light.photons * angle / (d * d);
    }
    return std::max(value, 0.0f) * spotFactor;
}

std::vector<int> DirectLighting::rawLightmapClusters(const LightmapLayout& layout, const LuxelGrid& g) const {
    if (g.raw < 0) return surfaceClusters(g.surface);
    std::vector<int> clusters;
    for (int member : layout.raws[size_t(g.raw)].grids) {
        const std::vector<int>& own = surfaceClusters(layout.grids[size_t(member)].surface);
        clusters.insert(clusters.end(), own.begin(), own.end());
    }
    std::sort(clusters.begin(), clusters.end());
    clusters.erase(std::unique(clusters.begin(), clusters.end()), clusters.end());
    return clusters;
}

LightCandidates DirectLighting::candidatesForGrid(const LightmapLayout& layout, const LuxelGrid& g,
                                                  DirectStats& stats) const {
    glm::vec3 mins(1e30f), maxs(-1e30f);
    for (const glm::vec3& p : g.position) {
        mins = glm::min(mins, p);
        maxs = glm::max(maxs, p);
    }
    // The ring's lattice centres lie up to a luxel past the surface (LuxelGrid::ring).
    const float margin = kSampleOffset + 8.0f + (g.onLattice() ? g.sampleSize : 0.0f);
    mins -= glm::vec3(margin);
    maxs += glm::vec3(margin);
    const bsp::Surface& surface = scene_.bsp->surfaces[size_t(g.surface)];
    glm::vec3 planeNormal(0.0f);
    float planeDist = 0.0f;
    const bool twoSided = scene_.materials[size_t(g.surface)].twoSided;
    bool planar = surface.surfaceType == bsp::SurfacePlanar && !g.normal.empty() && !twoSided;
    if (planar) {
        // All luxel normals equal for a flat, unsmoothed face: then the plane can cull lights.
        planeNormal = g.normal[0];
        for (const glm::vec3& n : g.normal)
            planar = planar && glm::dot(n, planeNormal) > 0.9999f;
        planeDist = glm::dot(planeNormal, g.position[0]) - 1.0f;
    }
    LightCandidates c = candidates(mins, maxs, rawLightmapClusters(layout, g),
                                   planar ? &planeNormal : nullptr, planeDist, stats);
    c.twoSided = twoSided;
    return c;
}

LightCandidates DirectLighting::allLights() const {
    LightCandidates c;
    for (uint32_t i = 0; i < lights_.points.size(); ++i)
        c.points.push_back(i);
    for (uint32_t i = 0; i < lights_.areas.size(); ++i)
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
    // A light whose envelope does not reach the box, or whose cluster sees none of the box's (counted).
    auto outOfReach = [&](const glm::vec3& origin, float envelope, int cluster) {
        if (boxDistance(origin) > envelope) {
            ++stats.culledByEnvelope;
            return true;
        }
        if (!seenFrom(cluster)) {
            ++stats.culledByPvs;
            return true;
        }
        return false;
    };
    LightCandidates c;
    // -sunonly: q3map2 lights surfaces and the grid with its suns alone.
    const size_t points = lights_.sunOnly ? 0 : lights_.points.size();
    const size_t areas = lights_.sunOnly ? 0 : lights_.areas.size();
    for (uint32_t i = 0; i < points; ++i) {
        const PointLight& l = lights_.points[i];
        if (planeNormal && glm::dot(*planeNormal, l.origin) - planeDist <= 0.0f) {
            ++stats.culledByPlane;
            continue;
        }
        if (!outOfReach(l.origin, l.envelope, l.cluster)) c.points.push_back(i);
    }
    for (uint32_t i = 0; i < areas; ++i) {
        const AreaLight& l = lights_.areas[i];
        // As q3map2 culls for a planar lightmap: an area light facing the same way as the surface does not
        // light it (even one at another height), nor one whose origin is over a unit behind its plane.
        if (planeNormal && ((!l.twoSided && glm::dot(l.normal, *planeNormal) > 0.999f) ||
                            glm::dot(*planeNormal, l.origin) - planeDist < 0.0f)) {
            ++stats.culledByPlane;
            continue;
        }
        if (!outOfReach(l.origin, l.envelope, l.cluster)) c.areas.push_back(i);
    }
    bool skyInView = clusters.empty();
    for (int cluster : clusters)
        skyInView = skyInView || seesSky(cluster);
    for (uint32_t i = 0; i < lights_.suns.size(); ++i) {
        if (!skyInView) {
            ++stats.sunSkipped;
            continue;
        }
        if (planeNormal && glm::dot(*planeNormal, lights_.suns[i].direction) <= 0.0f) {
            ++stats.sunSkipped;
            continue;
        }
        c.suns.push_back(i);
    }
    return c;
}

namespace {

// Shadow rays waiting for a packet. When traced, each ray's transmission goes to sink(pending, t).
// Rays arrive light by light over neighbouring points, so a packet is coherent.
struct PendingShadow {
    size_t slot;                                                   // the point the ray starts from
    glm::vec3 weight;                                              // light carried when nothing blocks
    glm::vec3 direction;                                           // toward the light (for arrivals)
    DirectLighting::Source source = DirectLighting::Source::Point; // (for arrivals)
    uint64_t light = 0;                                            // (for arrivals: its q3map2 order)
};

// q3map2 ignores what a luxel's or vertex's shadow ray meets within 1.5 units of its start (its inhibit
// radius; a solid brush there still blocks, through the brush's other faces): rays from lightPoints start
// that far out.
constexpr float kInhibitRadius = 1.5f;

// What a batch's rays look for: the light they go to (transmission along the segment), or the sky (the
// transmission toward the sky: 0 unless the nearest blocker along the ray is a sky surface).
enum class RayTarget { Light, Sky };

template <typename Sink> class ShadowBatch {
  public:
    // `inhibit`: how far out along its direction each ray starts.
    ShadowBatch(const RayTracer& tracer, Sink sink, float inhibit = 0.0f, RayTarget target = RayTarget::Light)
        : tracer_(tracer), sink_(std::move(sink)), inhibit_(inhibit), target_(target) {}
    ShadowBatch(const ShadowBatch&) = delete;
    ShadowBatch& operator=(const ShadowBatch&) = delete;

    // Toward a light `distance` away; a light within the inhibit radius is in view.
    void add(const glm::vec3& origin, const glm::vec3& dir, float distance, const PendingShadow& pending) {
        if (distance <= inhibit_) {
            sink_(pending, glm::vec3(1.0f));
            return;
        }
        push(origin + dir * inhibit_, dir, distance - inhibit_, pending);
    }
    // The sky shader the rays toward the sky must reach (SunLight::skyShader); the rays before go first.
    void setSkyShader(int32_t shader) {
        if (shader == skyShader_) return;
        flush();
        skyShader_ = shader;
    }
    // Sky rays whose start (the inhibit radius out) lies in one of these BSP's solid leaves are blocked:
    // q3map2 stops there, whatever sky surface lies beyond the solid (the far face of the brush a point on
    // a sky face looks into).
    void setSolidLeaves(const bsp::Bsp* bsp) { solidLeaves_ = bsp; }
    // Toward the sky (a batch made with RayTarget::Sky).
    void addToSky(const glm::vec3& origin, const glm::vec3& dir, const PendingShadow& pending) {
        push(origin + dir * inhibit_, dir, RayTracer::kBeyondMapDistance, pending);
    }
    void flush() {
        if (count_ == 0) return;
        glm::vec3 transmission[RayTracer::kPacketSize];
        if (target_ == RayTarget::Sky) {
            tracer_.skyTransmission(rays_, count_, transmission, skyShader_);
            // The solid-leaf test of the starts after the rays: most rays meet a wall before the sky, and a
            // walk of the tree costs more than a ray (on oacmpctf1's sky dome, four times the rays' time).
            if (solidLeaves_)
                for (int i = 0; i < count_; ++i)
                    if (transmission[i] != glm::vec3(0.0f) && inSolidLeaf(rays_[i].origin))
                        transmission[i] = glm::vec3(0.0f);
        } else {
            tracer_.transmission(rays_, count_, transmission);
        }
        for (int i = 0; i < count_; ++i)
            sink_(pending_[i], transmission[i]);
        count_ = 0;
    }

  private:
    bool inSolidLeaf(const glm::vec3& point) {
        if (!cursor_) cursor_.emplace(*solidLeaves_);
        const int leaf = cursor_->leaf(point);
        return leaf < 0 || solidLeaves_->leafs[size_t(leaf)].cluster < 0;
    }
    // Field by field: a whole-struct copy from a temporary on the stack stalled on its store forwarding
    // (a third of the sky rays' time on oacmpctf1).
    void push(const glm::vec3& origin, const glm::vec3& dir, float distance, const PendingShadow& pending) {
        ShadowRay& ray = rays_[count_];
        ray.origin = origin;
        ray.dir = dir;
        ray.distance = distance;
        PendingShadow& waiting = pending_[count_];
        waiting.slot = pending.slot;
        waiting.weight = pending.weight;
        waiting.direction = pending.direction;
        waiting.source = pending.source;
        waiting.light = pending.light;
        if (++count_ == RayTracer::kPacketSize) flush();
    }

    const RayTracer& tracer_;
    Sink sink_;
    float inhibit_;
    RayTarget target_;
    int32_t skyShader_ = -1;
    const bsp::Bsp* solidLeaves_ = nullptr;
    std::optional<bsp::LeafCursor> cursor_;
    ShadowRay rays_[RayTracer::kPacketSize];
    PendingShadow pending_[RayTracer::kPacketSize];
    int count_ = 0;
};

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
                                 bool receiveShadows, std::span<glm::vec3> out, DirectStats& stats,
                                 std::span<const std::array<int32_t, 4>> skyParents) const {
    lightPointsWith(points, candidates, receiveShadows, out, stats, skyParents, nullptr);
}

void DirectLighting::lightPointsByLight(std::span<const SamplePoint> points,
                                        const LightCandidates& candidates, bool receiveShadows,
                                        std::span<glm::vec3> out, DirectStats& stats, const LightVisit& visit,
                                        std::span<const std::array<int32_t, 4>> skyParents) const {
    lightPointsWith(points, candidates, receiveShadows, out, stats, skyParents, &visit);
}

void DirectLighting::lightPointsWith(std::span<const SamplePoint> points, const LightCandidates& candidates,
                                     bool receiveShadows, std::span<glm::vec3> out, DirectStats& stats,
                                     std::span<const std::array<int32_t, 4>> skyParents,
                                     const LightVisit* visit) const {
    receiveShadows = receiveShadows && !lights_.noShadows; // -notrace
    std::vector<int> clusters(points.size());
    for (size_t k = 0; k < points.size(); ++k) {
        clusters[k] = points[k].cluster != SamplePoint::kClusterUnknown
                          ? points[k].cluster
                          : scene_.clusterAt(points[k].position);
        out[k] = glm::vec3(0.0f);
    }
    stats.samples += points.size();
    // With a visit, the terms go to one light's values, handed to it once that light's rays are traced.
    std::vector<glm::vec3> oneLight(visit ? points.size() : 0, glm::vec3(0.0f));
    const std::span<glm::vec3> target = visit ? std::span<glm::vec3>(oneLight) : out;
    ShadowBatch batch(
        tracer_, [&](const PendingShadow& p, const glm::vec3& t) { target[p.slot] += p.weight * t; },
        kInhibitRadius);
    auto endLight = [&](std::vector<uint32_t> LightCandidates::*list, uint32_t index) {
        if (!visit) return;
        batch.flush();
        LightCandidates one;
        one.twoSided = candidates.twoSided;
        one.backOfTwoSided = candidates.backOfTwoSided;
        (one.*list).push_back(index);
        (*visit)(one, target);
        for (size_t k = 0; k < points.size(); ++k) {
            out[k] += target[k];
            target[k] = glm::vec3(0.0f);
        }
    };
    // Light by light over all points: each light's data stays in cache and its rays go out in packets.
    for (uint32_t index : candidates.points) {
        const PointLight& light = lights_.points[index];
        for (size_t k = 0; k < points.size(); ++k) {
            const SamplePoint& s = points[k];
            if (s.normal == glm::vec3(0.0f)) continue; // no sample (an occluded luxel's)
            ++stats.lightTests;
            target[k] += pointLightTerms(light, s.position, &s.normal, clusters[k], candidates.twoSided,
                                         receiveShadows, stats,
                                         [&](const glm::vec3& weight, const glm::vec3& dir, float distance) {
                                             batch.add(s.position, dir, distance, {k, weight, dir});
                                         });
        }
        endLight(&LightCandidates::points, index);
    }
    std::function<void(uint32_t)> afterSun;
    if (visit) afterSun = [&](uint32_t sun) { endLight(&LightCandidates::suns, sun); };
    lightSuns(points, clusters, candidates, receiveShadows, target, stats, skyParents, afterSun);
    for (uint32_t index : candidates.areas) {
        const AreaLight& light = lights_.areas[index];
        for (size_t k = 0; k < points.size(); ++k) {
            const SamplePoint& s = points[k];
            if (s.normal == glm::vec3(0.0f)) continue;
            ++stats.lightTests;
            target[k] += areaLightTerms(light, s.position, &s.normal, clusters[k], candidates.twoSided,
                                        candidates.backOfTwoSided, receiveShadows, stats,
                                        [&](const glm::vec3& weight, const glm::vec3& dir, float distance) {
                                            batch.add(s.position, dir, distance, {k, weight, dir});
                                        });
        }
        endLight(&LightCandidates::areas, index);
    }
    batch.flush();
}

void DirectLighting::lightSuns(std::span<const SamplePoint> points, std::span<const int> clusters,
                               const LightCandidates& candidates, bool receiveShadows,
                               std::span<glm::vec3> out, DirectStats& stats,
                               std::span<const std::array<int32_t, 4>> skyParents,
                               const std::function<void(uint32_t sun)>& afterSun) const {
    // Sun by sun over the points, 16 rays per packet: the rays of neighbouring points toward one sun are
    // parallel and traverse the BVH together. With parents, in two rounds per sun: the points without
    // parents, then the others, each from its parents' visibility where they agree. A point's visibility
    // of the current sun is known when its stamp is that sun's number (or it never sees a sun: no sample,
    // or no sky in view from its cluster).
    const bool lattice = receiveShadows && skyParents.size() == points.size();
    constexpr int kNeverLit = std::numeric_limits<int>::max();
    std::vector<glm::vec3> seen(lattice ? points.size() : 0, glm::vec3(0.0f));
    std::vector<int> stamp(lattice ? points.size() : 0, -1);
    std::vector<uint32_t> rounds[2]; // points without parents, points with
    for (size_t k = 0; k < points.size(); ++k) {
        // Without shadows a sun reaches every point, as in q3map2 (which tests no PVS for suns).
        if (points[k].normal == glm::vec3(0.0f) || (receiveShadows && !seesSky(clusters[k]))) {
            if (lattice) stamp[k] = kNeverLit;
            continue;
        }
        rounds[lattice && skyParents[k][0] >= 0 ? 1 : 0].push_back(uint32_t(k));
    }
    int sunNumber = 0;
    ShadowBatch sky(
        tracer_,
        [&](const PendingShadow& p, const glm::vec3& t) {
            out[p.slot] += p.weight * t;
            if (lattice) {
                seen[p.slot] = t;
                stamp[p.slot] = sunNumber;
            }
        },
        kInhibitRadius, RayTarget::Sky);
    if (scene_.hasClusters) sky.setSolidLeaves(scene_.bsp);
    auto known = [&](int32_t k) { return stamp[size_t(k)] == sunNumber || stamp[size_t(k)] == kNeverLit; };
    for (uint32_t index : candidates.suns) {
        const SunLight& sun = lights_.suns[index];
        sky.setSkyShader(sun.skyShader);
        ++sunNumber;
        for (int round = 0; round < 2; ++round) {
            for (uint32_t k : rounds[round]) {
                float cosTheta = glm::dot(points[k].normal, sun.direction);
                if (candidates.twoSided) cosTheta = std::abs(cosTheta);
                if (cosTheta <= 0.0f) {
                    if (lattice) { // nothing arrives: the same as in shadow, for the points below
                        seen[k] = glm::vec3(0.0f);
                        stamp[k] = sunNumber;
                    }
                    continue;
                }
                const glm::vec3 value =
                    sun.color * (sun.intensity * angleTerm(cosTheta, lights_.halfLambert));
                if (!receiveShadows) {
                    out[k] += value;
                    continue;
                }
                if (round == 1) {
                    const auto& parents = skyParents[k];
                    const glm::vec3 first = seen[size_t(parents[0])];
                    bool agree = known(parents[0]);
                    for (int q = 1; q < 4 && agree && parents[size_t(q)] >= 0; ++q)
                        agree = known(parents[size_t(q)]) && seen[size_t(parents[size_t(q)])] == first;
                    if (agree) {
                        out[k] += value * first;
                        continue;
                    }
                }
                ++stats.shadowRays;
                sky.addToSky(points[k].position, sun.direction, {k, value, sun.direction});
            }
            sky.flush();
        }
        if (afterSun) afterSun(index);
    }
}

bool DirectLighting::applyShadowStart(const ShadowStart* start, size_t point, glm::vec3& origin,
                                      const glm::vec3& dir, float& distance) {
    if (!start || start->radius <= 0.0f) return true;
    const float skipped = std::min(start->radius, distance);
    const glm::vec3 to = origin + dir * skipped;
    if (start->open && !start->open(point, origin, to)) return false;
    origin = to;
    distance -= skipped;
    return true;
}

std::vector<DirectLighting::LightArrival>
DirectLighting::lightArrivals(std::span<const glm::vec3> points, const LightCandidates& candidates,
                              DirectStats& stats, const ShadowStart* start, float pointFloor) const {
    std::vector<LightArrival> out;
    uint64_t order = 0; // the current light's q3map2LightOrder
    auto arriveFrom = [&](size_t k, const glm::vec3& direction, const glm::vec3& color, Source source,
                          uint64_t light) {
        if (!(color.x + color.y + color.z > 0.0f)) return;
        // Field by field: a braced temporary's copy stalled on its store forwarding (2 % of oacmpdm8's CPU).
        LightArrival& arrival = out.emplace_back();
        arrival.point = k;
        arrival.direction = direction;
        arrival.color = color;
        arrival.source = source;
        arrival.q3map2Order = light;
    };
    auto arrive = [&](size_t k, const glm::vec3& direction, const glm::vec3& color, Source source) {
        arriveFrom(k, direction, color, source, order);
    };
    ShadowBatch shadowRays(tracer_, [&](const PendingShadow& p, const glm::vec3& t) {
        arriveFrom(p.slot, p.direction, p.weight * t, p.source, p.light);
    });
    // Shadow rays through `start` (ShadowStart) first.
    struct StartedBatch {
        decltype(shadowRays)& rays;
        const ShadowStart* start;
        decltype(arriveFrom)& unshadowed;
        void add(glm::vec3 origin, const glm::vec3& dir, float distance, const PendingShadow& pending) {
            if (!applyShadowStart(start, pending.slot, origin, dir, distance)) return;
            if (distance <= 0.0f)
                return unshadowed(pending.slot, pending.direction, pending.weight, pending.source,
                                  pending.light);
            rays.add(origin, dir, distance, pending);
        }
        void flush() { rays.flush(); }
    } batch{shadowRays, start, arriveFrom};
    std::vector<int> clusters(points.size());
    for (size_t k = 0; k < points.size(); ++k)
        clusters[k] = scene_.clusterAt(points[k]);
    const bool shadows = !lights_.noShadows; // -notrace
    for (uint32_t index : candidates.points) {
        const PointLight& light = lights_.points[index];
        order = q3map2LightOrder(Source::Point, index);
        for (size_t k = 0; k < points.size(); ++k) {
            ++stats.lightTests;
            const glm::vec3 toLight = glm::normalize(light.origin - points[k]);
            arrive(k, toLight,
                   pointLightTerms(
                       light, points[k], nullptr, clusters[k], false, shadows, stats,
                       [&](const glm::vec3& weight, const glm::vec3& dir, float distance) {
                           if (std::max({weight.x, weight.y, weight.z}) <= pointFloor) return;
                           batch.add(points[k], dir, distance, {k, weight, toLight, Source::Point, order});
                       }),
                   Source::Point);
        }
    }
    // A grid cell takes each sun whole, without a cosine, as q3map2's grid does (a sky dome's suns too).
    ShadowBatch sky(
        tracer_,
        [&](const PendingShadow& p, const glm::vec3& t) {
            arriveFrom(p.slot, p.direction, p.weight * t, p.source, p.light);
        },
        0.0f, RayTarget::Sky);
    for (uint32_t index : candidates.suns) {
        const SunLight& sun = lights_.suns[index];
        order = q3map2LightOrder(Source::Sun, index);
        sky.setSkyShader(sun.skyShader);
        for (size_t k = 0; k < points.size(); ++k) {
            if (!shadows) {
                arrive(k, sun.direction, sun.color * sun.intensity, Source::Sun);
                continue;
            }
            if (!seesSky(clusters[k])) continue;
            ++stats.shadowRays;
            glm::vec3 origin = points[k];
            float distance = RayTracer::kBeyondMapDistance;
            if (!applyShadowStart(start, k, origin, sun.direction, distance)) continue;
            sky.addToSky(origin, sun.direction,
                         {k, sun.color * sun.intensity, sun.direction, Source::Sun, order});
        }
    }
    sky.flush();
    for (uint32_t index : candidates.areas) {
        const AreaLight& light = lights_.areas[index];
        order = q3map2LightOrder(Source::Area, index);
        for (size_t k = 0; k < points.size(); ++k) {
            ++stats.lightTests;
            const glm::vec3 toLight = glm::normalize(light.origin - points[k]);
            arrive(
                k, toLight,
                areaLightTerms(light, points[k], nullptr, clusters[k], false, false, shadows, stats,
                               [&](const glm::vec3& weight, const glm::vec3& dir, float distance) {
                                   batch.add(points[k], dir, distance, {k, weight, dir, Source::Area, order});
                               }),
                Source::Area);
        }
    }
    batch.flush();
    return out;
}

template <typename Shadow>
glm::vec3 DirectLighting::pointLightTerms(const PointLight& light, const glm::vec3& point,
                                          const glm::vec3* normal, int cluster, bool twoSided,
                                          bool receiveShadows, DirectStats& stats, Shadow&& shadow) const {
    const glm::vec3 d = light.origin - point;
    const float distance = glm::length(d);
    if (distance > light.envelope || distance <= 0.0f) {
        ++stats.culledByEnvelope;
        return glm::vec3(0.0f);
    }
    const glm::vec3 l = d / distance;
    float cosTheta = normal ? glm::dot(*normal, l) : 1.0f;
    if (twoSided) cosTheta = std::abs(cosTheta);
    if (cosTheta <= 0.0f) {
        ++stats.culledByPlane;
        return glm::vec3(0.0f);
    }
    if (light.cluster >= 0 && cluster >= 0 && !scene_.bsp->visibility.visible(light.cluster, cluster)) {
        ++stats.culledByPvs;
        return glm::vec3(0.0f);
    }
    const float value = pointLightValue(light, point, cosTheta, distance, &stats);
    if (value <= lights_.pointCutoff) {
        if (value > 0.0f) ++stats.culledByEnvelope;
        return glm::vec3(0.0f);
    }
    if (!receiveShadows) return light.color * value;
    ++stats.shadowRays;
    shadow(light.color * value, l, distance - 0.1f);
    return glm::vec3(0.0f);
}

template <typename Shadow>
glm::vec3 DirectLighting::areaLightTerms(const AreaLight& light, const glm::vec3& point,
                                         const glm::vec3* normal, int cluster, bool twoSided,
                                         bool backOfTwoSided, bool receiveShadows, DirectStats& stats,
                                         Shadow&& shadow) const {
    // q3map2's LightContributionToSample for an area light (LightContributionToPoint for a grid cell).
    if (normal && !twoSided && glm::dot(light.origin - point, *normal) < 0.0f) { // origin behind the surface
        ++stats.culledByPlane;
        return glm::vec3(0.0f);
    }
    if (light.cluster >= 0 && cluster >= 0 && !scene_.bsp->visibility.visible(light.cluster, cluster)) {
        ++stats.culledByPvs;
        return glm::vec3(0.0f);
    }
    const std::optional<glm::vec3> viewpoint =
        areaLightViewpoint(light.normal, light.dist, light.twoSided, point, normal);
    if (!viewpoint) {
        ++stats.culledByPlane;
        return glm::vec3(0.0f);
    }
    const glm::vec3 pushed = *viewpoint;
    glm::vec3 target = light.origin;
    float distance = glm::length(target - point);
    if (distance >= light.envelope || distance <= 0.0f) {
        ++stats.culledByEnvelope;
        return glm::vec3(0.0f);
    }
    // A grid cell faces the light's origin.
    const glm::vec3 n = normal ? *normal : (target - point) / distance;
    if (formFactorBoundBelow(light.centroid, light.radius, light.area, light.value, pushed,
                             lights_.areaCutoff)) {
        ++stats.culledByEnvelope;
        return glm::vec3(0.0f);
    }
    float factor = polygonFormFactor(pushed, n, light.vertices.data(), light.vertexCount);
    // The back of the polygon (only a two-sided light or receiver sees it), and a light behind a two-sided
    // receiver's front (see LightCandidates::backOfTwoSided): toward an origin moved to the light's other
    // side.
    if (factor < 0.0f || backOfTwoSided) {
        if (factor < 0.0f) {
            if (!(light.twoSided || (normal && twoSided))) return glm::vec3(0.0f);
            factor = -factor;
        }
        target = light.origin - light.normal * 2.0f;
        distance = glm::length(target - point);
        if (distance >= light.envelope || distance <= 0.0f) return glm::vec3(0.0f);
    }
    const float value = factor * light.value;
    if (value <= lights_.areaCutoff) return glm::vec3(0.0f);
    if (!receiveShadows) return light.color * value;
    ++stats.shadowRays;
    shadow(light.color * value, (target - point) / distance, distance - 0.1f);
    return glm::vec3(0.0f);
}

// How deep inside the last step's brush a lift's next step must be to count as in solid without a walk:
// the leaves of oacmpdm5 leave out a brush that reaches into them by under 0.1 units.
constexpr float kInsideMargin = 1.0f;

SolidLift liftOutOfSolid(bsp::LeafCursor& cursor, const glm::vec3& position, const glm::vec3& normal) {
    SolidLift lift{position + normal * kSampleOffset};
    int brush = cursor.solidBrushAt(lift.point);
    lift.buried = lift.moved = brush >= 0;
    for (int step = 0; step < 4 && lift.buried; ++step) {
        lift.point += normal * 2.0f;
        // A step still inside the brush that held the last point is in solid without a walk of the tree:
        // the leaf that holds it lists that brush (a leaf lists every brush reaching into it).
        if (bsp::insideBrush(cursor.bsp(), brush, lift.point, -kInsideMargin)) continue;
        brush = cursor.solidBrushAt(lift.point);
        lift.buried = brush >= 0;
    }
    return lift;
}

SolidLift liftOutOfSolid(const Scene& scene, const glm::vec3& position, const glm::vec3& normal) {
    bsp::LeafCursor cursor(*scene.bsp);
    return liftOutOfSolid(cursor, position, normal);
}

glm::vec3 liftSamplePoint(const Scene& scene, const glm::vec3& position, const glm::vec3& normal) {
    return liftOutOfSolid(scene, position, normal).point;
}

namespace {

// A luxel's lattice centre is its sample point only this far from every solid brush, map units (q3map2's
// LUXEL_EPSILON).
constexpr float kCentreClearance = 0.125f;

// q3map2's moves of a luxel's sample that is in solid, in (super)luxels along the grid's s and t, tried in
// this order (MapSingleLuxel).
constexpr float kLuxelNudges[8][2] = {{-0.5f, 0.0f}, {0.5f, 0.0f},  {0.0f, 0.5f}, {0.0f, -0.5f},
                                      {-0.5f, 0.5f}, {0.5f, -0.5f}, {0.5f, 0.5f}, {-0.5f, -0.5f}};

// The material's sample offset (q3map_lightmapSampleOffset), map units.
float sampleOffset(const Scene& scene, const LuxelGrid& g) {
    return g.surface >= 0 ? scene.materials[size_t(g.surface)].sampleOffset : 1.0f;
}

// A planar grid's samples lie this far off their plane: the sample offset along the projection axis,
// toward the side the plane faces.
glm::vec3 planarSampleLift(const Scene& scene, const LuxelGrid& g) {
    glm::vec3 out(0.0f);
    out[g.projectionAxis] =
        g.planeNormal[g.projectionAxis] < 0.0f ? -sampleOffset(scene, g) : sampleOffset(scene, g);
    return out;
}

} // namespace

std::optional<SamplePoint> placeLuxelSample(const Scene& scene, const LuxelGrid& g,
                                            const std::vector<int>& clusters, const glm::vec3& onSurface,
                                            const glm::vec3& normal, float luxelScale, bool nudges) {
    glm::vec3 p = onSurface;
    glm::vec3 s(0.0f), t(0.0f);
    if (g.projectionAxis >= 0) {
        // A planar grid: out along its projection axis, the moves along its luxel axes.
        p += planarSampleLift(scene, g);
        s = g.sVector * luxelScale;
        t = g.tVector * luxelScale;
    } else {
        // A patch: out along the normal, the moves half a unit along two perpendiculars (the frame's
        // axes reversed, the order of the moves as it was).
        p += normal * sampleOffset(scene, g);
        sampling::upVectorFrame(normal, s, t);
        s = -s;
        t = -t;
    }
    if (auto sample = openSamplePoint(scene, clusters, p, normal, kLuxelEpsilon)) return sample;
    if (!nudges) return std::nullopt;
    for (const auto& nudge : kLuxelNudges)
        if (auto sample =
                openSamplePoint(scene, clusters, p + s * nudge[0] + t * nudge[1], normal, kLuxelEpsilon))
            return sample;
    return std::nullopt;
}

namespace {

// Whether a point of a planar grid's plane lies on its surface, seen along the projection axis (edges
// included): on one of the surface's index triangles.
bool overSurface(const Scene& scene, const LuxelGrid& g, const glm::vec3& point) {
    const bsp::Bsp& bsp = *scene.bsp;
    const bsp::Surface& s = bsp.surfaces[size_t(g.surface)];
    const int a = (g.projectionAxis + 1) % 3, b = (g.projectionAxis + 2) % 3;
    const glm::dvec2 q(point[a], point[b]);
    for (int t = 0; t + 2 < s.numIndexes; t += 3) {
        glm::dvec2 v[3];
        for (int c = 0; c < 3; ++c) {
            const int32_t index = bsp.drawIndexes[size_t(s.firstIndex + t + c)];
            const float* x = bsp.drawVerts[size_t(s.firstVert + index)].xyz;
            v[c] = glm::dvec2(x[a], x[b]);
        }
        const glm::dvec2 e0 = v[1] - v[0], e1 = v[2] - v[0], d = q - v[0];
        const double area = e0.x * e1.y - e0.y * e1.x;
        if (std::abs(area) < 1e-9) continue;
        const double u = (d.x * e1.y - d.y * e1.x) / area, w = (e0.x * d.y - e0.y * d.x) / area;
        constexpr double kEdge = 1e-6;
        if (u >= -kEdge && w >= -kEdge && u + w <= 1.0 + kEdge) return true;
    }
    return false;
}

} // namespace

std::optional<SamplePoint> luxelSample(const Scene& scene, const RayTracer& tracer, const LuxelGrid& g,
                                       const std::vector<int>& clusters, int i, int j, bool nudges) {
    const size_t k = g.index(i, j);
    if (g.onLattice()) {
        const glm::vec3 centre = g.latticeCentre(i, j);
        const bool ring = g.ring(i, j);
        const bool atCentre = glm::distance(centre, g.samplePosition[k]) <= 1e-3f;
        auto sample = placeLuxelSample(scene, g, clusters, centre, g.normal[k], 1.0f, nudges);
        if (ring || atCentre) return sample;
        // The lattice centre itself, open and over the surface (a luxel whose part of the surface a hole or
        // a post splits): q3map2's sample, which no nudge moved past an edge.
        if (sample && sample->position == centre + planarSampleLift(scene, g) &&
            overSurface(scene, g, centre))
            return sample;
        if (sample && tracer.clearBetween(g.samplePosition[k] + planarSampleLift(scene, g), sample->position))
            return sample;
    }
    return placeLuxelSample(scene, g, clusters, g.samplePosition[k], g.normal[k], 1.0f, nudges);
}

std::optional<SamplePoint> openSamplePoint(const Scene& scene, const std::vector<int>& clusters,
                                           const glm::vec3& point, const glm::vec3& normal, float epsilon) {
    if (!scene.hasClusters) {
        if (bsp::insideSolidBrush(*scene.bsp, point, bsp::BrushKind::OpaqueSolid, epsilon))
            return std::nullopt;
        return SamplePoint{point, normal};
    }
    const int c = scene.openCluster(point, epsilon);
    if (c < 0) return std::nullopt;
    const auto& vis = scene.bsp->visibility;
    bool seen = clusters.empty() || vis.empty();
    for (size_t k = 0; k < clusters.size() && !seen; ++k)
        seen = clusters[k] == c || vis.visible(c, clusters[k]);
    if (!seen) return std::nullopt;
    return SamplePoint{point, normal, c};
}

namespace {

// True when p and every point kCentreClearance from it along an axis lie outside solid brushes.
bool clearOfSolid(const Scene& scene, const glm::vec3& p) {
    bsp::LeafCursor cursor(*scene.bsp);
    if (cursor.insideSolidBrush(p)) return false;
    for (int axis = 0; axis < 3; ++axis)
        for (const float side : {-kCentreClearance, kCentreClearance}) {
            glm::vec3 q = p;
            q[axis] += side;
            if (cursor.insideSolidBrush(q)) return false;
        }
    return true;
}

// Whether a luxel of grid g may be sampled at `latticePoint` (on its plane, maybe past the surface's edge)
// instead of at `onSurface`: both lifted by the material's sample offset along the projection axis, the
// first clear of solid, the second out of it, and in sight of each other.
bool openLatticePoint(const Scene& scene, const RayTracer& tracer, const LuxelGrid& g,
                      const glm::vec3& onSurface, const glm::vec3& latticePoint) {
    const glm::vec3 out = planarSampleLift(scene, g);
    return clearOfSolid(scene, latticePoint + out) && !scene.insideSolid(onSurface + out) &&
           tracer.clearBetween(onSurface + out, latticePoint + out);
}

} // namespace

void sampleAtLatticeCentres(LightmapLayout& layout, const Scene& scene, const RayTracer& tracer) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, layout.grids.size(), 4),
                      [&](const tbb::blocked_range<size_t>& r) {
                          for (size_t gi = r.begin(); gi != r.end(); ++gi) {
                              LuxelGrid& g = layout.grids[gi];
                              if (!g.onLattice()) continue;
                              for (int j = 0; j < g.height; ++j)
                                  for (int i = 0; i < g.width; ++i) {
                                      const size_t k = g.index(i, j);
                                      const glm::vec3 centre = g.latticeCentre(i, j);
                                      if (g.mapped[k] && glm::distance(centre, g.samplePosition[k]) > 1e-3f &&
                                          openLatticePoint(scene, tracer, g, g.samplePosition[k], centre))
                                          g.samplePosition[k] = centre;
                                  }
                          }
                      });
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

// The sample points of luxel (i, j), appended to `out`: its samplePosition, or n×n ordered subsamples, each
// placed by placeLuxelSample; one that finds no open space gets a zero normal (no sample).
void appendLuxelSamples(const Scene& scene, const RayTracer& tracer, const LuxelGrid& g,
                        const std::vector<int>& clusters, int i, int j, int n, bool nudges,
                        std::vector<SamplePoint>& out) {
    const glm::vec3 normal = g.normal[g.index(i, j)];
    auto add = [&](const glm::vec3& onSurface) {
        const auto p =
            placeLuxelSample(scene, g, clusters, onSurface, normal, n <= 1 ? 1.0f : 1.0f / float(n), nudges);
        out.push_back(p ? *p : SamplePoint{onSurface, glm::vec3(0.0f), -1});
    };
    const bool ring = g.ring(i, j);
    if (n <= 1) {
        const auto sample = luxelSample(scene, tracer, g, clusters, i, j, nudges);
        out.push_back(sample ? *sample : SamplePoint{g.samplePosition[g.index(i, j)], glm::vec3(0.0f), -1});
        return;
    }
    // A boundary luxel's subsamples, like its one sample (sampleAtLatticeCentres), where they are open on the
    // lattice: q3map2's supersample points. A ring luxel's on the lattice.
    const size_t k = g.index(i, j);
    const bool boundary = g.onLattice() && (glm::distance(g.position[k], g.latticeCentre(i, j)) > 1e-3f ||
                                            glm::distance(g.samplePosition[k], g.position[k]) > 1e-3f);
    for (int b = 0; b < n; ++b)
        for (int a = 0; a < n; ++a) {
            const float du = (float(a) + 0.5f) / float(n) - 0.5f;
            const float dv = (float(b) + 0.5f) / float(n) - 0.5f;
            if (ring) {
                add(g.latticePoint(float(i) + du, float(j) + dv));
                continue;
            }
            glm::vec3 q = subLuxelPosition(g, i, j, du, dv);
            if (boundary) {
                const glm::vec3 onLattice = g.latticePoint(float(i) + du, float(j) + dv);
                if (glm::distance(q, onLattice) > 1e-3f && openLatticePoint(scene, tracer, g, q, onLattice))
                    q = onLattice;
            }
            add(q);
        }
}

} // namespace

std::vector<std::array<int32_t, 4>> skyLattice(const LuxelGrid& g, const std::vector<size_t>& luxels,
                                               size_t perLuxel, std::span<const SamplePoint> samples) {
    std::vector<int32_t> slot(size_t(g.width) * size_t(g.height), -1);
    for (size_t k = 0; k < luxels.size(); ++k)
        slot[luxels[k]] = int32_t(k);
    std::vector<std::array<int32_t, 4>> parents(samples.size(), {-1, -1, -1, -1});
    for (size_t k = 0; k < luxels.size(); ++k) {
        const int i = int(luxels[k] % size_t(g.width)), j = int(luxels[k] / size_t(g.width));
        if (i % 2 == 0 && j % 2 == 0) continue;
        std::array<std::pair<int, int>, 4> around{};
        int count = 0;
        if (j % 2 == 0) {
            around = {{{i - 1, j}, {i + 1, j}}};
            count = 2;
        } else if (i % 2 == 0) {
            around = {{{i, j - 1}, {i, j + 1}}};
            count = 2;
        } else {
            around = {{{i - 1, j - 1}, {i + 1, j - 1}, {i - 1, j + 1}, {i + 1, j + 1}}};
            count = 4;
        }
        std::array<int32_t, 4> found{-1, -1, -1, -1};
        bool complete = true;
        for (int q = 0; q < count && complete; ++q) {
            const auto [a, b] = around[size_t(q)];
            complete = a >= 0 && b >= 0 && a < g.width && b < g.height && slot[g.index(a, b)] >= 0;
            if (complete) found[size_t(q)] = slot[g.index(a, b)];
        }
        if (!complete) continue;
        const float expected = g.sampleSize * (count == 4 ? 1.4142f : 1.0f) * 1.5f;
        for (size_t s = 0; s < perLuxel && complete; ++s) {
            std::array<int32_t, 4> p{-1, -1, -1, -1};
            for (int q = 0; q < count; ++q) {
                p[size_t(q)] = int32_t(size_t(found[size_t(q)]) * perLuxel + s);
                const SamplePoint &child = samples[k * perLuxel + s], &parent = samples[size_t(p[size_t(q)])];
                complete = complete && glm::length(parent.position - child.position) <= expected &&
                           glm::dot(parent.normal, child.normal) > 0.99f;
            }
            if (complete) parents[k * perLuxel + s] = p;
        }
    }
    return parents;
}

namespace {

// The n×n samples of a luxel of a lattice grid's ring at (i, j), which may lie past the grid's rectangle: the
// lattice points of its subluxels placed by placeLuxelSample, as appendLuxelSamples places a ring luxel's.
void appendRingSamples(const Scene& scene, const LuxelGrid& g, const std::vector<int>& clusters, int i, int j,
                       int n, bool nudges, std::vector<SamplePoint>& out) {
    const int count = std::max(n, 1);
    for (int b = 0; b < count; ++b)
        for (int a = 0; a < count; ++a) {
            const float du = count <= 1 ? 0.0f : (float(a) + 0.5f) / float(count) - 0.5f;
            const float dv = count <= 1 ? 0.0f : (float(b) + 0.5f) / float(count) - 0.5f;
            const glm::vec3 onPlane = g.latticePoint(float(i) + du, float(j) + dv);
            const auto p = placeLuxelSample(scene, g, clusters, onPlane, g.planeNormal,
                                            count <= 1 ? 1.0f : 1.0f / float(count), nudges);
            out.push_back(p ? *p : SamplePoint{onPlane, glm::vec3(0.0f), -1});
        }
}

// Luxels of other grids beside a grid, in its lattice (i from -1 to width, j from -1 to height), with their
// samples, n×n per luxel in the order of `luxels`.
struct RawNeighbours {
    std::vector<std::pair<int, int>> luxels;
    std::vector<SamplePoint> samples;
};

// The raw lightmap's luxels beside grid g (among the eight neighbours of g's lit ones) that g does not
// light: those another grid of the raw lightmap lights, with that grid's n×n samples, and those of the raw
// lightmap's ring past g's rectangle (beside a mapped luxel of g), sampled at their lattice points. q3map2
// judges -samples' stamps over the raw lightmap, across its surfaces, so a light that reaches a luxel of the
// surface next door refines the luxels beside it (a strip's end beside the wall it runs into).
RawNeighbours rawNeighbours(const DirectLighting& lighting, const LightmapLayout& layout, const LuxelGrid& g,
                            int n, bool nudges) {
    RawNeighbours out;
    if (g.raw < 0 || size_t(g.raw) >= layout.raws.size()) return out;
    const RawLightmap& raw = layout.raws[size_t(g.raw)];
    // The grid whose sample a raw luxel takes: the first that maps it, else the first whose ring holds it
    // (q3map2 maps its surfaces' luxels first, then the ring around all of them).
    auto owner = [&](int x, int y) -> std::pair<const LuxelGrid*, std::pair<int, int>> {
        const LuxelGrid* ring = nullptr;
        std::pair<int, int> ringAt{0, 0};
        for (int gi : raw.grids) {
            const LuxelGrid& o = layout.grids[size_t(gi)];
            const int i = x - o.rawX, j = y - o.rawY;
            if (&o == &g || i < 0 || j < 0 || i >= o.width || j >= o.height) continue;
            if (o.mapped[o.index(i, j)]) return {&o, {i, j}};
            if (!ring && o.ring(i, j)) ring = &o, ringAt = {i, j};
        }
        return {ring, ringAt};
    };
    auto besideMapped = [&](int i, int j) {
        for (int b = -1; b <= 1; ++b)
            for (int a = -1; a <= 1; ++a) {
                const int x = i + a, y = j + b;
                if (x >= 0 && y >= 0 && x < g.width && y < g.height && g.mapped[g.index(x, y)]) return true;
            }
        return false;
    };
    for (int j = -1; j <= g.height; ++j)
        for (int i = -1; i <= g.width; ++i) {
            const bool inside = i >= 0 && j >= 0 && i < g.width && j < g.height;
            if (inside && g.lit(i, j)) continue;
            bool beside = false;
            for (int b = -1; b <= 1 && !beside; ++b)
                for (int a = -1; a <= 1 && !beside; ++a) {
                    const int x = i + a, y = j + b;
                    beside = x >= 0 && y >= 0 && x < g.width && y < g.height && g.lit(x, y);
                }
            if (!beside) continue;
            const int x = g.rawX + i, y = g.rawY + j;
            if (x < 0 || y < 0 || x >= raw.width || y >= raw.height) continue;
            const auto [o, at] = owner(x, y);
            if (o) {
                out.luxels.emplace_back(i, j);
                appendLuxelSamples(lighting.scene(), lighting.tracer(), *o,
                                   lighting.surfaceClusters(o->surface), at.first, at.second, n, nudges,
                                   out.samples);
            } else if (!inside && g.onLattice() && besideMapped(i, j)) {
                // q3map2's ring of the raw lightmap reaches past the grid's rectangle.
                out.luxels.emplace_back(i, j);
                appendRingSamples(lighting.scene(), g, lighting.surfaceClusters(g.surface), i, j, n, nudges,
                                  out.samples);
            }
        }
    return out;
}

// Lights the luxels `luxels` (indices into the grid) with n×n samples each, all of them in one pass so
// that their shadow rays travel in packets; each luxel gets the mean of its samples in open space, and
// is marked occluded where none is. The sun rays go over skyLattice. With `adaptive` active (-samples N > 1,
// -randomsamples) each light's values are refined at its edges before they are summed (AdaptiveSampler,
// its subsamples in sight of `lightClusters`, the raw lightmap's), the edges judged with the raw lightmap's
// luxels beside the grid (rawNeighbours, from `layout`) lit too.
void lightLuxelSet(const DirectLighting& lighting, const LightmapLayout& layout, const LuxelGrid& g,
                   const std::vector<size_t>& luxels, int n, bool nudges, const LightCandidates& candidates,
                   const std::vector<int>& lightClusters, bool receiveShadows,
                   const AdaptiveSettings& adaptive, std::vector<glm::vec3>& light,
                   std::vector<uint8_t>& occluded, LightmapDirectStats& st) {
    DirectStats& stats = st.direct;
    const size_t perLuxel = n <= 1 ? 1 : size_t(n) * size_t(n);
    std::vector<SamplePoint> samples;
    samples.reserve(luxels.size() * perLuxel);
    const std::vector<int>& clusters = lighting.surfaceClusters(g.surface);
    for (size_t index : luxels)
        appendLuxelSamples(lighting.scene(), lighting.tracer(), g, clusters, int(index % size_t(g.width)),
                           int(index / size_t(g.width)), n, nudges, samples);
    std::vector<std::array<int32_t, 4>> parents;
    if (!candidates.suns.empty()) parents = skyLattice(g, luxels, perLuxel, samples);
    std::vector<glm::vec3> values;
    if (adaptive.active()) {
        // The neighbours' samples go after the grid's own; their light only judges the stamps.
        const RawNeighbours neighbours = rawNeighbours(lighting, layout, g, n, nudges);
        samples.insert(samples.end(), neighbours.samples.begin(), neighbours.samples.end());
        if (!parents.empty()) parents.resize(samples.size(), {-1, -1, -1, -1});
        values.assign(samples.size(), glm::vec3(0.0f));
        const RawLightmap* raw =
            g.raw >= 0 && size_t(g.raw) < layout.raws.size() ? &layout.raws[size_t(g.raw)] : nullptr;
        AdaptiveSampler sampler(lighting, g, samples, luxels, neighbours.luxels, n, adaptive, receiveShadows,
                                lightClusters, raw);
        lighting.lightPointsByLight(
            samples, candidates, receiveShadows, values, stats,
            [&](const LightCandidates& one, std::span<glm::vec3> v) { sampler.refine(one, v, stats); },
            parents);
        st.adaptiveSamples += sampler.subsamples();
    } else {
        values.assign(samples.size(), glm::vec3(0.0f));
        lighting.lightPoints(samples, candidates, receiveShadows, values, stats, parents);
    }
    // A luxel takes the mean of its samples in open space; with none it is occluded.
    for (size_t k = 0; k < luxels.size(); ++k) {
        glm::vec3 sum(0.0f);
        int valid = 0;
        for (size_t s = 0; s < perLuxel; ++s)
            if (samples[k * perLuxel + s].normal != glm::vec3(0.0f)) {
                sum += values[k * perLuxel + s];
                ++valid;
            }
        light[luxels[k]] = valid > 0 ? sum / float(valid) : glm::vec3(0.0f);
        occluded[luxels[k]] = valid == 0;
    }
}

// -filter: q3map2's 3×3 filter (weights 1, ½ and ¼ at the centre, edges and corners) over the `usable`
// luxels of the grid.
void gaussianFilter(const LuxelGrid& g, const std::vector<uint8_t>& usable, std::vector<glm::vec3>& light) {
    std::vector<glm::vec3> out(light.size());
    for (int j = 0; j < g.height; ++j)
        for (int i = 0; i < g.width; ++i) {
            if (!usable[g.index(i, j)]) {
                out[g.index(i, j)] = light[g.index(i, j)];
                continue;
            }
            glm::vec3 sum(0.0f);
            float weight = 0.0f;
            for (int b = -1; b <= 1; ++b)
                for (int a = -1; a <= 1; ++a) {
                    const int x = i + a, y = j + b;
                    if (x < 0 || y < 0 || x >= g.width || y >= g.height || !usable[g.index(x, y)]) continue;
                    const float w = float((2 - std::abs(a)) * (2 - std::abs(b)));
                    sum += light[g.index(x, y)] * w;
                    weight += w;
                }
            out[g.index(i, j)] = sum / weight;
        }
    light = std::move(out);
}

} // namespace

LuxelSettings luxelSettings(const LightOptions& options) {
    LuxelSettings s{options.super, options.samples, options.filter, options.dark};
    s.samplesSearchBox = options.samplesSearchBoxSize.isSet()
                             ? float(std::clamp(options.samplesSearchBoxSize.value(), 1, 4))
                             : 1.0f;
    if (options.randomSamples) {
        const int n = options.samples;
        s.randomSamples = n <= 2 ? 16 : n == 3 ? 64 : n == 4 ? 256 : n;
    }
    return s;
}

namespace {

// One grid's direct light: its lit luxels (mapped and the ring, refined by -samples), -filter, and the fill
// of the occluded luxels from their neighbours.
std::vector<glm::vec3> lightGrid(const DirectLighting& lighting, const LightmapLayout& layout,
                                 const LuxelGrid& g, const LuxelSettings& settings, LightmapDirectStats& st) {
    const SurfaceMaterial& material = lighting.scene().materials[size_t(g.surface)];
    std::vector<glm::vec3> light(size_t(g.width) * size_t(g.height), glm::vec3(0.0f));
    std::vector<uint8_t> occluded(light.size(), 0);
    const LightCandidates candidates = lighting.candidatesForGrid(layout, g, st.direct);
    const int super = std::max(settings.super, 1);
    std::vector<size_t> lit;
    std::vector<uint8_t> usable(light.size(), 0); // lit and, after the pass, not occluded
    for (int j = 0; j < g.height; ++j)
        for (int i = 0; i < g.width; ++i)
            if (g.lit(i, j)) {
                lit.push_back(g.index(i, j));
                usable[g.index(i, j)] = 1;
            }
    st.luxels += lit.size();
    lightLuxelSet(lighting, layout, g, lit, super, !settings.dark, candidates,
                  lighting.rawLightmapClusters(layout, g), material.receiveShadows,
                  AdaptiveSettings{std::max(settings.samples, 1) - 1, settings.samplesSearchBox,
                                   settings.randomSamples},
                  light, occluded, st);
    for (size_t k = 0; k < usable.size(); ++k)
        usable[k] = usable[k] && !occluded[k];
    if (settings.filter) gaussianFilter(g, usable, light);
    fillOccluded(g, occluded, usable, settings.dark, light);
    return light;
}

} // namespace

LuxelLight lightLuxels(const DirectLighting& lighting, const LightmapLayout& layout,
                       const LuxelSettings& settings, LightmapDirectStats& stats) {
    LuxelLight out;
    out.perGrid.resize(layout.grids.size());
    std::vector<LightmapDirectStats> statsOfGrid(layout.grids.size());
    ProgressBar progress("direct light", layout.grids.size());
    // The largest grids first, so that the last to finish are small ones: each grid is lit on its own, in
    // any order, with the same result.
    std::vector<size_t> order(layout.grids.size());
    std::iota(order.begin(), order.end(), size_t(0));
    auto luxels = [&](size_t gi) { return size_t(layout.grids[gi].width) * size_t(layout.grids[gi].height); };
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return luxels(a) > luxels(b); });
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, order.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t k = r.begin(); k != r.end(); ++k) {
                const size_t gi = order[k];
                out.perGrid[gi] = lightGrid(lighting, layout, layout.grids[gi], settings, statsOfGrid[gi]);
                progress.advance();
            }
        });
    for (const LightmapDirectStats& s : statsOfGrid) {
        stats.direct.add(s.direct);
        stats.luxels += s.luxels;
        stats.adaptiveSamples += s.adaptiveSamples;
    }
    return out;
}

} // namespace q3l
