// Direct light: the light from every point, spot, sun and area light that reaches a point on a surface,
// with shadows traced through Embree, and the luxel loop over the lightmaps (supersampling, adaptive
// subsampling at shadow edges, filtering).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "bsp/bsp_tree.h"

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
    std::vector<uint32_t> areas; // area lights (LightSet::areas)
    std::vector<uint32_t> suns;
    // The receiving surface is lit from both sides (its shader has cull none): lights behind it count,
    // with |cosθ|, as q3map2 lights two-sided surfaces.
    bool twoSided = false;
    // The points are the back of a two-sided receiver, lit on their own (vertex light): q3map2 lights such a
    // receiver from its front only, and takes an area light behind it toward that light's origin moved 2
    // units back through the emitter (LightContributionToSample), which the emitter then shadows.
    bool backOfTwoSided = false;
};

// A point to light: on (just off) a surface, with its unit normal.
struct SamplePoint {
    glm::vec3 position{0.0f};
    glm::vec3 normal{0.0f, 0.0f, 1.0f}; // (0, 0, 0): no sample (an occluded luxel's); it gets no light
    int cluster = kClusterUnknown;      // its PVS cluster when the caller knows it
    static constexpr int kClusterUnknown = -2;
};

class DirectLighting {
  public:
    DirectLighting(const Scene& scene, const LightSet& lights, const RayTracer& tracer);

    // Lights that can reach anything inside the box [mins, maxs] whose PVS clusters are `clusters`
    // (empty: unknown, no PVS culling), optionally only from the front of `plane` (normal, dist).
    LightCandidates candidates(const glm::vec3& mins, const glm::vec3& maxs, const std::vector<int>& clusters,
                               const glm::vec3* planeNormal, float planeDist, DirectStats& stats) const;
    // The candidates of a luxel grid of `layout`: its luxels' bound (plus the sample offset and 8 units),
    // its raw lightmap's PVS clusters (rawLightmapClusters), and its plane where the surface is flat (all
    // luxel normals equal).
    LightCandidates candidatesForGrid(const LightmapLayout& layout, const LuxelGrid& grid,
                                      DirectStats& stats) const;
    // All lights (for the light grid and vertices without a useful bound).
    LightCandidates allLights() const;

    // Irradiance-like light arriving at `point` on a surface with unit `normal`, 0–255 linear units.
    // `cluster` is the point's PVS cluster (-1: unknown). `receiveShadows` false: no shadow rays.
    glm::vec3 lightAt(const glm::vec3& point, const glm::vec3& normal, const LightCandidates& candidates,
                      bool receiveShadows, DirectStats& stats) const;
    // The same for many points at once (out[k] for points[k]), light by light: the shadow rays of
    // neighbouring points toward one light are traced as packets. Same values as lightAt per point.
    // `skyParents` (optional, one entry per point): where a point's neighbours on a coarser lattice of the
    // same surface are (indices into `points`, −1 for none). A sun's ray is traced from every point
    // without parents; a point whose parents all see that sun alike takes their visibility without a ray
    // (a sun's shadow is one hard edge, so only the points near it need their own; SkyLattice).
    void lightPoints(std::span<const SamplePoint> points, const LightCandidates& candidates,
                     bool receiveShadows, std::span<glm::vec3> out, DirectStats& stats,
                     std::span<const std::array<int32_t, 4>> skyParents = {}) const;
    // lightPoints one light at a time: when a light of `candidates` has reached every point, calls
    // visit(one, values) with `one` that light alone (and candidates' twoSided) and values[k] its light at
    // points[k], which the visit may change (-samples refines them at that light's shadow edges); out[k]
    // gets the sum of what the visits leave. The same rays as lightPoints.
    using LightVisit = std::function<void(const LightCandidates& one, std::span<glm::vec3> values)>;
    void lightPointsByLight(std::span<const SamplePoint> points, const LightCandidates& candidates,
                            bool receiveShadows, std::span<glm::vec3> out, DirectStats& stats,
                            const LightVisit& visit,
                            std::span<const std::array<int32_t, 4>> skyParents = {}) const;

    // One light's arrival at a point: the unit direction toward the light and the colour a surface
    // facing it would get, 0–255 linear units.
    enum class Source : uint8_t { Point, Sun, Area }; // what kind of light an arrival comes from
    struct LightArrival {
        size_t point;        // index into the points given
        glm::vec3 direction; // unit, toward the light's origin
        glm::vec3 color;
        Source source = Source::Point;
        uint64_t q3map2Order = 0; // the light's place in q3map2's light list (q3map2LightOrder)
    };
    // q3map2's light list is the reverse of the order it creates its lights (entities, then surfaces):
    // area lights first, then suns, then point lights, each kind from its last. The key of light `index`
    // of that kind in the LightSet; smaller comes first (-cheap and -cheapgrid stop in this order).
    static uint64_t q3map2LightOrder(Source kind, uint32_t index) {
        const uint64_t rank = kind == Source::Area ? 0 : kind == Source::Sun ? 1 : 2;
        return (rank << 32) + (uint64_t(0xffffffffu) - index);
    }
    // Where shadow rays start (the light grid's, as q3map2's grid traces them with an inhibit radius of
    // half a cell): occluders nearer than `radius` to the point are not seen, but the first `radius` units
    // of the ray must not cross solid space, `open(point, from, to)` (q3map2 stops there in the BSP's solid
    // leaves; `point` is the index of the ray's point among those lit). Sky rays start the same way.
    struct ShadowStart {
        using OpenSegment = std::function<bool(size_t point, const glm::vec3& from, const glm::vec3& to)>;
        float radius = 0.0f; // map units
        OpenSegment open;    // segment from → to outside solid
    };
    // A shadow ray from `origin` (point `point`) moved to where `start` begins it: false when its first part
    // crosses solid space (blocked); else `origin` and `distance` become the rest of the ray (distance ≤ 0:
    // nothing left to trace, the light is in view).
    static bool applyShadowStart(const ShadowStart* start, size_t point, glm::vec3& origin,
                                 const glm::vec3& dir, float& distance);
    // For the light grid and deluxe directions: every candidate light that reaches each of `points` (no
    // surface: the receiver faces each light; an area light's form factor is taken facing its origin, as
    // q3map2's grid does), shadow rays in packets. `start`: see ShadowStart (nullptr: from the point).
    // Point lights that would bring `pointFloor` or less are skipped before their shadow ray (the grid's
    // q3map2 cut-off). Deterministic order. Every area light is one shadow ray, near or far.
    std::vector<LightArrival> lightArrivals(std::span<const glm::vec3> points,
                                            const LightCandidates& candidates, DirectStats& stats,
                                            const ShadowStart* start = nullptr,
                                            float pointFloor = 0.0f) const;
    // The same at one point: calls visit(directionToLight, color) per arrival.
    template <typename Visit>
    void forEachLight(const glm::vec3& point, const LightCandidates& candidates, DirectStats& stats,
                      Visit&& visit) const {
        for (const LightArrival& a : lightArrivals(std::span(&point, 1), candidates, stats))
            visit(a.direction, a.color);
    }

    const LightSet& lights() const { return lights_; }
    const Scene& scene() const { return scene_; }
    const RayTracer& tracer() const { return tracer_; }

    // Per surface: the PVS clusters of the leafs that hold it.
    const std::vector<int>& surfaceClusters(int surface) const { return surfaceClusters_[size_t(surface)]; }
    // The PVS clusters of a grid's raw lightmap, those of all its surfaces (q3map2's light clusters of a
    // raw lightmap): q3map2 culls a raw lightmap's lights and places its supersamples with them, so a
    // surface that no leaf's bounds meet (its own list empty) takes those of the surfaces beside it on
    // the lattice. Sorted, without repeats; a grid without a raw lightmap: its surface's.
    std::vector<int> rawLightmapClusters(const LightmapLayout& layout, const LuxelGrid& grid) const;

    // Point light, spot and linear falloff, without shadow: 0–255 units for a surface with cosθ = `cosTheta`.
    static float pointLightValue(const PointLight& light, const glm::vec3& point, float cosTheta,
                                 float distance, DirectStats* stats);

  private:
    // lightPoints and lightPointsByLight (visit nullptr: the sum only).
    void lightPointsWith(std::span<const SamplePoint> points, const LightCandidates& candidates,
                         bool receiveShadows, std::span<glm::vec3> out, DirectStats& stats,
                         std::span<const std::array<int32_t, 4>> skyParents, const LightVisit* visit) const;
    // The suns' part of lightPoints (see skyParents there); clusters[k]: points[k]'s PVS cluster.
    // afterSun(index), when given, runs once each sun's rays are all traced.
    void lightSuns(std::span<const SamplePoint> points, std::span<const int> clusters,
                   const LightCandidates& candidates, bool receiveShadows, std::span<glm::vec3> out,
                   DirectStats& stats, std::span<const std::array<int32_t, 4>> skyParents,
                   const std::function<void(uint32_t sun)>& afterSun) const;
    // The light of one point light / area light at a point, split in two: the return value needs no
    // shadow ray; each shadowed part is handed to shadow(weight, unitDirection, distance), to be
    // multiplied by the transmission along that ray (traced at once or in a packet). `normal` nullptr: a
    // grid cell, facing the light.
    template <typename Shadow>
    glm::vec3 pointLightTerms(const PointLight& light, const glm::vec3& point, const glm::vec3* normal,
                              int cluster, bool twoSided, bool receiveShadows, DirectStats& stats,
                              Shadow&& shadow) const;
    template <typename Shadow>
    glm::vec3 areaLightTerms(const AreaLight& light, const glm::vec3& point, const glm::vec3* normal,
                             int cluster, bool twoSided, bool backOfTwoSided, bool receiveShadows,
                             DirectStats& stats, Shadow&& shadow) const;

    const Scene& scene_;
    const LightSet& lights_;
    const RayTracer& tracer_;
    std::vector<std::vector<int>> surfaceClusters_;
    // Per PVS cluster: 1 when a sky surface is potentially visible from it (empty: no culling).
    std::vector<uint8_t> clusterSeesSky_;
    bool seesSky(int cluster) const;
};

// The sun rays' lattice over a grid's luxels, the `skyParents` of DirectLighting::lightPoints for
// `samples`, perLuxel of them per luxel of `luxels` (indices into the grid), in that order. The luxels at
// even (i, j) trace every sun; the others take the visibility of the two (one odd coordinate) or four
// (both odd) lattice luxels around them where those agree, and trace where they differ: a sun's shadow
// is a hard edge, so only the luxels along it need their own rays. An occluder whose shadow falls wholly
// between lattice luxels (under two luxels wide) is missed for that sun, one of q3map2's 197 at
// iterations 8, ≈ 0.5 % of the sky each. A parent must be a luxel of the list with its sample within
// 1.5 × the expected distance and its normal within 8° (luxels pushed out of a wall sample elsewhere);
// subsample s of a luxel pairs with subsample s of its parents.
std::vector<std::array<int32_t, 4>> skyLattice(const LuxelGrid& g, const std::vector<size_t>& luxels,
                                               size_t perLuxel, std::span<const SamplePoint> samples);

// Light per luxel, 0–255 linear units: perGrid[gi] holds the light of the luxels of layout.grids[gi]
// (which holds their geometry). The direct pass fills it; bounce, dirt and seams change it in place.
struct LuxelLight {
    std::vector<std::vector<glm::vec3>> perGrid;
};

struct LightmapDirectStats {
    DirectStats direct;
    uint64_t luxels = 0;
    uint64_t adaptiveSamples = 0; // subsamples lit by -samples (AdaptiveSampler)
};

// How luxels are sampled.
struct LuxelSettings {
    int super = 1;       // -super N: N×N ordered supersamples per luxel
    int samples = 1;     // -samples N: N − 1 levels of subsamples at each light's edges (AdaptiveSampler)
    bool filter = false; // -filter: 3×3 Gaussian blur of each lightmap
    // -dark: a luxel whose sample is in solid is not moved out (it is occluded), and an occluded luxel's
    // fill counts two black neighbours more: q3map2's dark seams.
    bool dark = false;
    float samplesSearchBox = 1.0f; // -samplessearchboxsize S: -samples' offsets × S
    // -randomsamples: random subsamples at the shadow edges, as many as q3map2 takes for -samples N
    // (16 for N ≤ 2, 64 for 3, 256 for 4, else N); 0: off.
    int randomSamples = 0;
};
LuxelSettings luxelSettings(const LightOptions& options);

// Lights every luxel of every grid. Deterministic for any thread count.
LuxelLight lightLuxels(const DirectLighting& lighting, const LightmapLayout& layout,
                       const LuxelSettings& settings, LightmapDirectStats& stats);

// The offset of sample points from their surface along the normal, map units.
constexpr float kSampleOffset = 0.5f;

// A surface point pushed off along its normal (kSampleOffset), then out of solid in up to four 2-unit
// steps: where it ended, whether it had to move, and whether it is still inside a brush (buried).
struct SolidLift {
    glm::vec3 point;
    bool moved = false;  // the first point was inside a brush
    bool buried = false; // the last one still is
};
SolidLift liftOutOfSolid(const Scene& scene, const glm::vec3& position, const glm::vec3& normal);
// The same with a cursor over the scene's BSP, for runs of nearby points (fewer walks of the tree).
SolidLift liftOutOfSolid(bsp::LeafCursor& cursor, const glm::vec3& position, const glm::vec3& normal);

// Sample point for a surface point: liftOutOfSolid's point.
glm::vec3 liftSamplePoint(const Scene& scene, const glm::vec3& position, const glm::vec3& normal);

// Where a luxel's light is gathered, as q3map2 places it (MapSingleLuxel): the material's sample offset
// (q3map_lightmapSampleOffset, 1 unit) out from `onSurface`, along the grid's projection axis for a planar
// grid and along `normal` for a patch. Where that is in solid (inside a world brush, in no PVS cluster,
// or in a cluster that none of `clusters`, the surface's, sees), the first of q3map2's eight moves of half
// a luxel (× luxelScale for supersamples; half a unit on patches) in the plane that lands in open space;
// nullopt when none does: q3map2's occluded luxel, which takes its lit neighbours' mean afterwards. The
// sample comes with its PVS cluster. Without `nudges` (-dark) a sample in solid is occluded at once.
std::optional<SamplePoint> placeLuxelSample(const Scene& scene, const LuxelGrid& g,
                                            const std::vector<int>& clusters, const glm::vec3& onSurface,
                                            const glm::vec3& normal, float luxelScale, bool nudges = true);
// q3map2's fill of occluded luxels: each takes the mean of the `usable` luxels (lit, LuxelGrid::lit, and
// not occluded) among its eight neighbours, or stays 0. `dark` (-dark) counts two black ones more where
// there is any. `Value`: a luxel's light (glm::vec3) or a factor of it (float, the floodlight's).
template <typename Value>
void fillOccluded(const LuxelGrid& g, const std::vector<uint8_t>& occluded,
                  const std::vector<uint8_t>& usable, bool dark, std::vector<Value>& values) {
    const std::vector<Value> lit = values;
    for (int j = 0; j < g.height; ++j)
        for (int i = 0; i < g.width; ++i) {
            if (!occluded[g.index(i, j)]) continue;
            Value sum(0);
            int count = 0;
            for (int b = -1; b <= 1; ++b)
                for (int a = -1; a <= 1; ++a) {
                    const int x = i + a, y = j + b;
                    if (x < 0 || y < 0 || x >= g.width || y >= g.height || !usable[g.index(x, y)]) continue;
                    sum += lit[g.index(x, y)];
                    ++count;
                }
            if (dark && count > 0) count += 2;
            values[g.index(i, j)] = count > 0 ? sum / float(count) : Value(0);
        }
}

// The one sample of luxel (i, j) (no supersampling), where its light and dirt are gathered: placeLuxelSample
// from its lattice centre, as q3map2 places it, for a ring luxel, for a luxel whose open lattice centre lies
// over its surface (a luxel that a post or a hole cuts), and for a boundary luxel whose lattice centre or
// one of its nudges is open and in sight of its samplePosition (lifted as placeLuxelSample lifts
// it: q3map2 does not look, and lights a floor's edge through a thin wall); else (every nudge in solid or
// behind a wall, and every grid off a lattice) from its samplePosition. q3map2 has no sample where all
// nudges are in solid (its luxel is occluded, its texels those of other surfaces); the point on the surface
// gives such a luxel the light there.
std::optional<SamplePoint> luxelSample(const Scene& scene, const RayTracer& tracer, const LuxelGrid& g,
                                       const std::vector<int>& clusters, int i, int j, bool nudges = true);
// `point` as a sample: with its PVS cluster where it is in open space (not in a world brush nor within
// `epsilon` in front of all its sides, in a cluster, and in one that sees one of `clusters`, the surface's:
// empty for any), else nullopt.
std::optional<SamplePoint> openSamplePoint(const Scene& scene, const std::vector<int>& clusters,
                                           const glm::vec3& point, const glm::vec3& normal, float epsilon);
// q3map2's margin of a luxel's sample from solid brushes (LUXEL_EPSILON), map units; a subsample's is twice
// it.
constexpr float kLuxelEpsilon = 0.125f;

// Moves the samplePosition of boundary luxels (those sampled on their part of the surface) of planar and
// soup grids to their lattice centre (LuxelGrid::latticeCentre: q3map2's point, on the plane, past the
// surface's edge for a luxel that overhangs it) where that point, lifted by the material's sample offset,
// lies at least 0.125 units (q3map2's LUXEL_EPSILON) from every solid brush and in sight of the point on
// the surface. A luxel then holds the light at its own centre, which bilinear filtering expects: a strip's
// end luxel, the luxels past a cut between two coplanar surfaces (which then agree without stitching,
// seams.h). A centre on the edge where a floor meets a wall lies on the wall's face and keeps the point on
// the surface: q3map2 samples there and sees the wall edge-on and the emitters and sky beside it at grazing
// angles (its outermost ring ~27 % low; a wall's top row against a sky brush black). The luxel passes that
// read samplePosition (direct light, dirt, floodlight, deluxe) all take the moved point.
void sampleAtLatticeCentres(LightmapLayout& layout, const Scene& scene, const RayTracer& tracer);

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
