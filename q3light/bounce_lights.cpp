#include "q3light/bounce_lights.h"

#include <atomic>
#include <cmath>
#include <optional>

#include <glm/geometric.hpp>
#include <tbb/parallel_for.h>

#include "bsp/vec_math.h"
#include "q3light/area_lights.h"
#include "q3light/sampling.h"

namespace q3l {

namespace {

// q3map2's RADIOSITY_MIN: a piece whose colour (ρ · L / 255) is shorter than this makes no light.
constexpr float kRadiosityMin = 0.0001f;
// How far q3map2's eight-unit viewpoint can move a point (areaLightViewpoint): from 8 units behind a light's
// plane to 8 in front.
constexpr float kViewpointReach = 16.0f;

// The plane of a light's polygon (unit normal by its winding, n · x = d); a zero normal for a degenerate
// or non-planar one (no bound from it).
struct LightPlane {
    glm::vec3 normal{0.0f};
    float d = 0.0f;
};
LightPlane planeOf(const AreaLight& l) {
    const glm::vec3 newell = bsp::newellSum(std::span(l.vertices.data(), size_t(l.vertexCount)));
    const float length = glm::length(newell);
    if (!(length > 0.0f)) return {};
    LightPlane plane{newell / length, glm::dot(newell / length, l.vertices[0])};
    for (int i = 1; i < l.vertexCount; ++i)
        if (std::abs(glm::dot(plane.normal, l.vertices[size_t(i)]) - plane.d) > 1e-3f) return {};
    return plane;
}

// |F| = |∫ cosθ_p cosθ_l / (π r²) dA| ≤ A h / (π d³) for a planar polygon at height h over its plane and at
// least d from `from`; from anywhere within kViewpointReach of `from`: h + reach and d − reach. True when
// that bound times the light's value is at or under `cutoff`.
bool planeBoundBelow(const AreaLight& l, const LightPlane& plane, const glm::vec3& from, float cutoff) {
    if (plane.normal == glm::vec3(0.0f)) return false;
    const float h = std::abs(glm::dot(plane.normal, from) - plane.d) + kViewpointReach;
    const float d = glm::length(l.centroid - from) - l.radius - kViewpointReach;
    if (!(d > 1.0f) || h > d) return false;
    return l.value * l.area * h / (bsp::kPi * d * d * d) <= cutoff;
}

} // namespace

LightSet bounceLightSet(const Scene& scene, const PatchSet& patches, const FastBounceCut& pieces,
                        std::span<const glm::vec3> radiosity, float areaCutoff, bool q3map2Envelope) {
    const LightmapLayout& layout = patches.layout();
    const size_t count = pieces.pieceCount();
    std::vector<glm::dvec3> sum(count, glm::dvec3(0.0));
    std::vector<uint32_t> samples(count, 0);
    // A piece of a projected grid takes q3map2's RadSample points over it, each the radiosity at the luxel
    // under it (mapped luxels only).
    tbb::parallel_for(size_t(0), count, [&](size_t k) {
        const AreaLight l = pieces.light(k);
        const int g = patches.gridOfSurface(l.surface);
        if (g < 0 || layout.grids[size_t(g)].projectionAxis < 0) return;
        const LuxelGrid& grid = layout.grids[size_t(g)];
        radSamplePoints(std::span(l.vertices.data(), size_t(l.vertexCount)), [&](const glm::vec3& point) {
            const std::optional<size_t> luxel = projectedLuxel(grid, point);
            if (!luxel || !grid.mapped[*luxel]) return false;
            const int i = int(*luxel % size_t(grid.width)), j = int(*luxel / size_t(grid.width));
            sum[k] += glm::dvec3(patches.interpolate(size_t(g), i, j, radiosity));
            ++samples[k];
            return true;
        });
    });
    // A curved grid has no projection to find a point's luxel: each of its mapped luxels adds to the piece
    // that holds it. A piece lies on one surface, so one grid's luxels add to its pieces alone: the grids
    // in parallel, each grid's luxels in order (the same sums for any thread count).
    tbb::parallel_for(size_t(0), layout.grids.size(), [&](size_t g) {
        const LuxelGrid& grid = layout.grids[g];
        if (grid.projectionAxis >= 0) return;
        for (int j = 0; j < grid.height; ++j)
            for (int i = 0; i < grid.width; ++i) {
                const size_t k = grid.index(i, j);
                if (!grid.mapped[k]) continue;
                const int patch = patches.patchAtLuxel(g, i, j);
                if (patch < 0) continue;
                const int piece = pieces.pieceAt(size_t(patch), grid.position[k]);
                if (piece < 0) continue;
                sum[size_t(piece)] += glm::dvec3(patches.interpolate(g, i, j, radiosity));
                ++samples[size_t(piece)];
            }
    });
    // The pieces' lights in parallel (q3map2's envelope search takes tens of form factors each), kept in
    // piece order.
    std::vector<AreaLight> lights(count);
    std::vector<uint8_t> kept(count, 0);
    tbb::parallel_for(size_t(0), count, [&](size_t k) {
        if (samples[k] == 0) return;
        AreaLight l = pieces.light(k);
        if (!(l.value > 0.0f)) return;
        // value · colour is the radiosity: q3map2's light.add times its colour ρ · L / 255.
        l.color = glm::vec3(sum[k] / double(samples[k])) / l.value;
        if (!std::isfinite(glm::length(l.color)) || glm::length(l.color) < kRadiosityMin) return;
        l.cluster = lightCluster(scene, l.origin);
        if (scene.hasClusters && l.cluster < 0) return; // q3map2 drops lights left in solid
        l.envelope = envelopeOf(l, areaCutoff, q3map2Envelope);
        l.style = 0;
        lights[k] = l;
        kept[k] = 1;
    });
    LightSet set;
    set.areaCutoff = areaCutoff;
    for (size_t k = 0; k < count; ++k)
        if (kept[k]) set.areas.push_back(lights[k]);
    return set;
}

std::vector<uint8_t> tracedSurfaces(const PatchSet& patches) {
    std::vector<uint8_t> traced(patches.scene().bsp->surfaces.size(), 0);
    for (size_t p = 0; p < patches.size(); ++p)
        if (patches[p].receives && patches[p].surface >= 0) traced[size_t(patches[p].surface)] = 1;
    return traced;
}

LightSet untracedBounceLights(const LightSet& lights, std::span<const uint8_t> traced) {
    LightSet set;
    set.areaCutoff = lights.areaCutoff;
    for (const AreaLight& l : lights.areas)
        if (l.surface >= 0 && size_t(l.surface) < traced.size() && !traced[size_t(l.surface)])
            set.areas.push_back(l);
    return set;
}

uint64_t addLightAtPatchCentres(const PatchSet& patches, const DirectLighting& lighting,
                                std::span<const uint32_t> receivers, uint64_t seed,
                                std::vector<glm::vec3>& indirect) {
    if (lighting.lights().areas.empty() || receivers.empty()) return 0;
    const LightmapLayout& layout = patches.layout();
    // The lights that can reach each receiving grid (bounds, PVS, plane), found once per grid.
    std::vector<std::optional<LightCandidates>> candidates(layout.grids.size());
    std::vector<uint32_t> grids;
    for (uint32_t p : receivers)
        grids.push_back(uint32_t(patches[p].grid));
    std::sort(grids.begin(), grids.end());
    grids.erase(std::unique(grids.begin(), grids.end()), grids.end());
    tbb::parallel_for(size_t(0), grids.size(), [&](size_t k) {
        DirectStats stats;
        candidates[grids[k]] = lighting.candidatesForGrid(layout, layout.grids[grids[k]], stats);
    });
    const std::vector<AreaLight>& lights = lighting.lights().areas;
    const float cutoff = lighting.lights().areaCutoff;
    std::vector<LightPlane> planes(lights.size());
    for (size_t k = 0; k < planes.size(); ++k)
        planes[k] = planeOf(lights[k]);
    std::atomic<uint64_t> rays{0};
    tbb::parallel_for(size_t(0), receivers.size(), [&](size_t k) {
        const uint32_t p = receivers[k];
        const LightCandidates& near = *candidates[size_t(patches[p].grid)];
        if (near.areas.empty()) return;
        const SurfaceSample sample =
            patches.samplePoint(p, glm::vec2(0.5f), sampling::hashCombine(seed, uint64_t(p) * 64u));
        const glm::vec3 origin = patches.rayOrigin(p, sample);
        // The grid's lights within reach of the point (a large grid has many): beyond its envelope, or
        // where even a bound of the form factor from anywhere within the 16 units the eight-unit viewpoint
        // may move the point is cut, a light adds nothing (areaLightTerms).
        LightCandidates within = near;
        within.areas.clear();
        for (uint32_t l : near.areas)
            if (glm::length(lights[l].origin - origin) < lights[l].envelope &&
                !formFactorBoundBelow(lights[l].centroid, lights[l].radius + kViewpointReach, lights[l].area,
                                      lights[l].value, origin, cutoff) &&
                !planeBoundBelow(lights[l], planes[l], origin, cutoff))
                within.areas.push_back(l);
        DirectStats stats;
        indirect[p] += lighting.lightAt(origin, sample.normal, within, true, stats);
        rays.fetch_add(stats.shadowRays, std::memory_order_relaxed);
    });
    return rays.load();
}

uint64_t addBounceLightsToGatherers(const Scene& scene, const RayTracer& tracer, const PatchSet& patches,
                                    const LightSet& lights, std::span<const uint8_t> traced,
                                    std::span<const uint32_t> rayGatherers,
                                    std::span<const uint32_t> lightGatherers, uint64_t seed,
                                    std::vector<glm::vec3>& indirect) {
    uint64_t rays = 0;
    const LightSet untraced = untracedBounceLights(lights, traced);
    if (!untraced.areas.empty() && !rayGatherers.empty()) {
        const DirectLighting lighting(scene, untraced, tracer);
        rays += addLightAtPatchCentres(patches, lighting, rayGatherers, seed, indirect);
    }
    if (!lightGatherers.empty()) {
        const DirectLighting lighting(scene, lights, tracer);
        rays += addLightAtPatchCentres(patches, lighting, lightGatherers, seed, indirect);
    }
    return rays;
}

} // namespace q3l
