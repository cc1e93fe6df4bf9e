// Direct light: the light from every point, spot, sun and area light that reaches a point on a surface,
// with shadows traced through Embree, and the luxel loop over the lightmaps (supersampling, adaptive
// subsampling at shadow edges, filtering).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "q3light/lightmap_alloc.h"
#include "q3light/lights.h"
#include "q3light/options.h"
#include "q3light/scene.h"
#include "q3light/trace_embree.h"

namespace q3l {

// Counts of the work done and skipped (what `-v` reports).
struct DirectStats {
    uint64_t samples = 0;         // points at which light was gathered
    uint64_t lightTests = 0;      // (sample, light) pairs considered
    uint64_t culledByPvs = 0;     // lights skipped per surface because no cluster of it is visible
    uint64_t culledByPlane = 0;   // lights behind the surface's plane
    uint64_t culledByEnvelope = 0; // too far: contribution under the cut-off
    uint64_t culledBySpot = 0;    // outside a spotlight's cone
    uint64_t shadowRays = 0;
    uint64_t sunSkipped = 0;      // suns skipped per surface (no sky reachable / facing away)
    void add(const DirectStats& o);
};

// The lights that can reach one surface (or a point set): lists of indices into a LightSet.
struct LightCandidates {
    std::vector<uint32_t> points;
    std::vector<uint32_t> areas; // emitters (LightSet::emitters)
    std::vector<uint32_t> suns;
};

class DirectLighting {
  public:
    DirectLighting(const Scene& scene, const LightSet& lights, const RayTracer& tracer);

    // Lights that can reach anything inside the box [mins, maxs] whose PVS clusters are `clusters`
    // (empty: unknown, no PVS culling), optionally only from the front of `plane` (normal, dist).
    LightCandidates candidates(const glm::vec3& mins, const glm::vec3& maxs, const std::vector<int>& clusters,
                               const glm::vec3* planeNormal, float planeDist, DirectStats& stats) const;
    // The candidates of a luxel grid: its luxels' bound (plus the sample offset and 8 units), its
    // surface's PVS clusters, and its plane where the surface is flat (all luxel normals equal).
    LightCandidates candidatesForGrid(const LuxelGrid& grid, DirectStats& stats) const;
    // All lights (for the light grid and vertices without a useful bound).
    LightCandidates allLights() const;

    // Irradiance-like light arriving at `point` on a surface with unit `normal`, 0–255 linear units.
    // `cluster` is the point's PVS cluster (-1: unknown). `receiveShadows` false: no shadow rays.
    glm::vec3 lightAt(const glm::vec3& point, const glm::vec3& normal, const LightCandidates& candidates,
                      bool receiveShadows, DirectStats& stats) const;

    // For the light grid: calls `visit(directionToLight, color)` for each light reaching `point` (no
    // surface: the colour is what a surface facing the light would get). `nearField` false: an emitter's
    // visibility is one shadow ray to its centre at any distance (the grid's 64-unit cells cannot show a
    // penumbra; q3map2's grid traces one ray per light too).
    template <typename Visit>
    void forEachLight(const glm::vec3& point, const LightCandidates& candidates, DirectStats& stats,
                      Visit&& visit, bool nearField = true) const;

    const LightSet& lights() const { return lights_; }
    const Scene& scene() const { return scene_; }
    const RayTracer& tracer() const { return tracer_; }

    // Per surface: the PVS clusters of the leafs that hold it.
    const std::vector<int>& surfaceClusters(int surface) const { return surfaceClusters_[size_t(surface)]; }

    // One point light at a point (`normal` nullptr: a receiver facing the light, the grid).
    glm::vec3 pointLightAt(const PointLight& light, const glm::vec3& point, const glm::vec3* normal, int cluster,
                           bool receiveShadows, DirectStats& stats) const;
    // One emitting surface's light at a point (near: its pieces; far: the whole surface). `normal`
    // nullptr: a receiver facing the emitter (the grid).
    glm::vec3 emitterAt(const AreaEmitter& emitter, const glm::vec3& point, const glm::vec3* normal, int cluster,
                        bool receiveShadows, DirectStats& stats, bool nearField = true) const;
    // Sky domes at a surface point: stratified cosine-weighted rays that must reach the sky.
    glm::vec3 skyAt(const glm::vec3& point, const glm::vec3& normal, bool receiveShadows, DirectStats& stats) const;

    // Point light, spot and linear falloff, without shadow: 0–255 units for a surface with cosθ = `cosTheta`.
    static float pointLightValue(const PointLight& light, const glm::vec3& point, float cosTheta, float distance,
                                 DirectStats* stats);

  private:
    const Scene& scene_;
    const LightSet& lights_;
    const RayTracer& tracer_;
    std::vector<std::vector<int>> surfaceClusters_;
    bool anySky_ = false;
};

// Per luxel light of every grid (same order as layout.grids), 0–255 linear units, direct light only.
struct LuxelLight {
    std::vector<std::vector<glm::vec3>> grids;
};

struct LightmapDirectStats {
    DirectStats direct;
    uint64_t luxels = 0;
    uint64_t adaptiveLuxels = 0; // luxels resampled by -samples
};

// Lights every luxel of every grid. Deterministic for any thread count.
LuxelLight lightLuxels(const DirectLighting& lighting, const LightmapLayout& layout, const LightOptions& options,
                       LightmapDirectStats& stats);

// The offset of sample points from their surface along the normal, map units.
constexpr float kSampleOffset = 0.5f;

// Sample point for a surface point: pushed off along the normal, and further out of solid when it falls
// inside a brush (up to 8 units).
glm::vec3 liftSamplePoint(const Scene& scene, const glm::vec3& position, const glm::vec3& normal);

// The vertex passes (vertex-lit surfaces' dirt, floodlight, bounce): calls visit(vertex, point, normal)
// for every vertex of each surface `include(surfaceIndex)` accepts, with its unit normal (+z where the
// normal is zero) and its sample point lifted as luxels' are. Parallel over surfaces: `visit` may write
// per-vertex slots.
template <typename Include, typename Visit>
void forEachVertexSample(const Scene& scene, Include&& include, Visit&& visit) {
    const bsp::Bsp& bsp = *scene.bsp;
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, bsp.surfaces.size(), 16), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t si = r.begin(); si != r.end(); ++si) {
                if (!include(si)) continue;
                const bsp::Surface& s = bsp.surfaces[si];
                for (int k = 0; k < s.numVerts; ++k) {
                    const size_t v = size_t(s.firstVert + k);
                    const bsp::DrawVert& dv = bsp.drawVerts[v];
                    glm::vec3 n(dv.normal[0], dv.normal[1], dv.normal[2]);
                    const float len = glm::length(n);
                    n = len > 0.0f ? n / len : glm::vec3(0.0f, 0.0f, 1.0f);
                    visit(v, liftSamplePoint(scene, glm::vec3(dv.xyz[0], dv.xyz[1], dv.xyz[2]), n), n);
                }
            }
        });
}

// ---- template implementation ----

template <typename Visit>
void DirectLighting::forEachLight(const glm::vec3& point, const LightCandidates& candidates, DirectStats& stats,
                                  Visit&& visit, bool nearField) const {
    const int cluster = scene_.clusterAt(point);
    for (uint32_t index : candidates.points) {
        const PointLight& light = lights_.points[index];
        ++stats.lightTests;
        const glm::vec3 c = pointLightAt(light, point, nullptr, cluster, true, stats);
        if (c.x + c.y + c.z > 0.0f) visit(glm::normalize(light.origin - point), c);
    }
    for (uint32_t index : candidates.suns) {
        const SunLight& sun = lights_.suns[index];
        ++stats.shadowRays;
        const glm::vec3 t = tracer_.skyTransmission(point, sun.direction);
        if (t.x + t.y + t.z <= 0.0f) continue;
        visit(sun.direction, sun.color * sun.intensity * t);
    }
    for (uint32_t index : candidates.areas) {
        const AreaEmitter& e = lights_.emitters[index];
        ++stats.lightTests;
        const glm::vec3 c = emitterAt(e, point, nullptr, cluster, true, stats, nearField);
        if (c.x + c.y + c.z > 0.0f) visit(glm::normalize(e.centroid - point), c);
    }
    if (!lights_.skies.empty()) {
        const glm::vec3 c = skyAt(point, glm::vec3(0.0f, 0.0f, 1.0f), true, stats);
        if (c.x + c.y + c.z > 0.0f) visit(glm::vec3(0.0f, 0.0f, 1.0f), c);
    }
}

} // namespace q3l
