// Floodlight (-floodlight, worldspawn _floodlight "r g b distance intensity"): a uniform light arriving from
// every direction of the hemisphere above a surface, blocked by geometry nearer than `distance`, as q3map2's
// floodlight fills dark corners of a map with soft light. At a sample point with unit normal n:
//
//   F = (1/N) Σ_rays v_i,   v_i = 1 when the cosine-distributed ray i reaches no opaque surface within
//                                  `distance` (or reaches the sky), else t_i / distance
//   E = colour · intensity · F                     0–255 units; an open floor gets `intensity`
//
// with N = 64 rays, 8 × 8 cosine-weighted strata jittered by a hash of the sample (deterministic). The light
// is added to the luxels after direct light (so -dirty darkens it, and bounce reflects it) and to the vertex
// colours of vertex-lit surfaces; the light grid does not get it.
#pragma once

#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "q3light/lightmap_alloc.h"
#include "q3light/options.h"
#include "q3light/scene.h"
#include "q3light/trace_embree.h"

namespace q3l {

struct FloodlightSettings {
    glm::vec3 color{1.0f};    // largest channel 1
    float distance = 1024.0f; // map units
    float intensity = 128.0f; // 0–255 units
};

// The floodlight in effect: worldspawn _floodlight (which enables it and sets its values) or -floodlight
// (the default values); nullopt when neither asks for it. (A _floodlight that does not parse, or of no
// colour, was warned about and dropped when worldspawn's keys were read.)
std::optional<FloodlightSettings> floodlightSettings(const LightOptions& options);

// F at a lifted sample point; `seed` picks the jitter.
float floodlightVisibility(const RayTracer& tracer, const glm::vec3& point, const glm::vec3& normal,
                           float distance, uint32_t seed);

// Adds the floodlight to every mapped luxel of every grid (`luxels` in layout order).
void addLuxelFloodlight(const Scene& scene, const RayTracer& tracer, const LightmapLayout& layout,
                        const FloodlightSettings& settings, std::vector<std::vector<glm::vec3>>& luxels);

// Adds the floodlight to the vertices of vertex-lit surfaces (`vertexLight` per draw vertex).
void addVertexFloodlight(const Scene& scene, const RayTracer& tracer, const FloodlightSettings& settings,
                         std::vector<glm::vec3>& vertexLight);

} // namespace q3l
