// Direct light: the light from every point, spot, sun and area light that reaches a point on a surface,
// with shadows traced through Embree, and the luxel loop over the lightmaps (supersampling, adaptive
// subsampling at shadow edges, filtering).
#pragma once

#include <cstdint>
#include <functional>
#include <span>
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
    uint64_t samples = 0;          // points at which light was gathered
    uint64_t lightTests = 0;       // (sample, light) pairs considered
    uint64_t culledByPvs = 0;      // lights skipped per surface because no cluster of it is visible
    uint64_t culledByPlane = 0;    // lights behind the surface's plane
    uint64_t culledByEnvelope = 0; // too far: contribution under the cut-off
    uint64_t culledBySpot = 0;     // outside a spotlight's cone
    uint64_t shadowRays = 0;
    uint64_t sunSkipped = 0; // suns skipped per surface (no sky reachable / facing away)
    void add(const DirectStats& o);
};

// The lights that can reach one surface (or a point set): lists of indices into a LightSet.
struct LightCandidates {
    std::vector<uint32_t> points;
    std::vector<uint32_t> areas; // emitters (LightSet::emitters)
    std::vector<uint32_t> suns;
};

// A point to light: on (just off) a surface, with its unit normal.
struct SamplePoint {
    glm::vec3 position{0.0f};
    glm::vec3 normal{0.0f, 0.0f, 1.0f};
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
    // The same for many points at once (out[k] for points[k]), light by light: the shadow rays of
    // neighbouring points toward one light are traced as packets. Same values as lightAt per point.
    void lightPoints(std::span<const SamplePoint> points, const LightCandidates& candidates,
                     bool receiveShadows, std::span<glm::vec3> out, DirectStats& stats) const;

    // One light's arrival at a point: the unit direction toward the light and the colour a surface
    // facing it would get, 0–255 linear units. One light may arrive in several parts (the near-field
    // pieces of an emitter, each with its own shadow ray), all along the same direction.
    enum class Source : uint8_t { Point, Sun, Area, Sky }; // what kind of light an arrival comes from
    struct LightArrival {
        size_t point;        // index into the points given
        glm::vec3 direction; // unit, toward the light's origin or the emitter's centroid
        glm::vec3 color;
        Source source = Source::Point;
    };
    // Where shadow rays start (the light grid's, as q3map2's grid traces them with an inhibit radius of
    // half a cell): occluders nearer than `radius` to the point are not seen, but the first `radius` units
    // of the ray must not cross solid space, `open(from, to)` (q3map2 stops there in the BSP's solid
    // leaves). Sky rays start the same way.
    struct ShadowStart {
        float radius = 0.0f;                                          // map units
        std::function<bool(const glm::vec3&, const glm::vec3&)> open; // segment from → to outside solid
    };
    // A shadow ray from `origin` moved to where `start` begins it: false when its first part crosses solid
    // space (blocked); else `origin` and `distance` become the rest of the ray (distance ≤ 0: nothing left
    // to trace, the light is in view).
    static bool applyShadowStart(const ShadowStart* start, glm::vec3& origin, const glm::vec3& dir,
                                 float& distance);
    // For the light grid and deluxe directions: every candidate light that reaches each of `points` (no
    // surface: the receiver faces each light), shadow rays in packets. `nearField` false: an emitter's
    // visibility is one shadow ray to its centre at any distance (the grid's 64-unit cells cannot show a
    // penumbra; q3map2's grid traces one ray per light too). `start`: see ShadowStart (nullptr: from the
    // point). Point lights that would bring `pointFloor` or less are skipped before their shadow ray (the
    // grid's q3map2 cut-off). Deterministic order.
    std::vector<LightArrival> lightArrivals(std::span<const glm::vec3> points,
                                            const LightCandidates& candidates, DirectStats& stats,
                                            bool nearField = true, const ShadowStart* start = nullptr,
                                            float pointFloor = 0.0f) const;
    // The same at one point: calls visit(directionToLight, color) per arrival.
    template <typename Visit>
    void forEachLight(const glm::vec3& point, const LightCandidates& candidates, DirectStats& stats,
                      Visit&& visit, bool nearField = true) const {
        for (const LightArrival& a : lightArrivals(std::span(&point, 1), candidates, stats, nearField))
            visit(a.direction, a.color);
    }

    const LightSet& lights() const { return lights_; }
    const Scene& scene() const { return scene_; }
    const RayTracer& tracer() const { return tracer_; }

    // Per surface: the PVS clusters of the leafs that hold it.
    const std::vector<int>& surfaceClusters(int surface) const { return surfaceClusters_[size_t(surface)]; }

    // The sky domes' light at each point, 0–255 units: stratified rays over q3map2's sky directions that
    // must reach a sky surface, traced in packets (see SkyDome).
    std::vector<glm::vec3> skyLight(std::span<const SamplePoint> points, bool receiveShadows,
                                    DirectStats& stats) const;

    // Point light, spot and linear falloff, without shadow: 0–255 units for a surface with cosθ = `cosTheta`.
    static float pointLightValue(const PointLight& light, const glm::vec3& point, float cosTheta,
                                 float distance, DirectStats* stats);

  private:
    // The sky's samples at each point: sink(point index, direction, colour) for each one in view. A surface
    // takes them with its normal's cosine; a grid cell takes each direction whole.
    enum class SkyReceiver { Surface, GridCell };
    template <typename Sink>
    void traceSky(std::span<const SamplePoint> points, bool receiveShadows, SkyReceiver receiver,
                  DirectStats& stats, Sink&& sink, const ShadowStart* start = nullptr) const;
    // A near-field piece of an emitter: where its shadow ray goes and its share of the form factor.
    struct NearFieldPiece {
        glm::vec3 centre;
        float weight;
    };
    // Per-thread scratch space of emitterTerms.
    struct EmitterScratch {
        std::vector<NearFieldPiece> pieces;
        std::vector<uint8_t> triangleClass; // see pointToFacingTrianglesFormFactor
    };
    // The light of one point light / emitter at a point, split in two: the return value needs no shadow
    // ray; each shadowed part is handed to shadow(weight, unitDirection, distance), to be multiplied by
    // the transmission along that ray (traced at once or in a packet).
    template <typename Shadow>
    glm::vec3 pointLightTerms(const PointLight& light, const glm::vec3& point, const glm::vec3* normal,
                              int cluster, bool receiveShadows, DirectStats& stats, Shadow&& shadow) const;
    template <typename Shadow>
    glm::vec3 emitterTerms(const AreaEmitter& emitter, const glm::vec3& point, const glm::vec3* normal,
                           int cluster, bool receiveShadows, DirectStats& stats, bool nearField,
                           EmitterScratch& scratch, Shadow&& shadow) const;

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
LuxelLight lightLuxels(const DirectLighting& lighting, const LightmapLayout& layout,
                       const LightOptions& options, LightmapDirectStats& stats);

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

} // namespace q3l
