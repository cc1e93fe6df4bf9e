// Floodlight (-floodlight, worldspawn _floodlight "r g b distance intensity"): a uniform light arriving from
// every direction of the hemisphere above a surface, blocked by geometry nearer than `distance`, as q3map2's
// floodlight fills dark corners of a map with soft light. At a sample point with unit normal n:
//
//   F = (1/N) Σ_rays v_i,   v_i = 1 when ray i reaches no opaque surface within `distance` (or reaches the
//                                  sky), else t_i / distance, t_i where it hits a surface or enters the
//                                  BSP's solid space (the void outside the map, a brush's inside)
//   E = colour · intensity · F                     0–255 units; an open floor gets `intensity`
//
// with q3map2's N = 64 fixed rays (FloodLightForSample): 16 azimuths × 4 elevations from the normal, 11°,
// 33°, 55° and 77° (an 88° cone in 22° steps), equally weighted, in q3map2's frame about n. -lowquality
// takes 16 of them (q3map2 2.5.17n's low-quality loop traces none, so its floodlight vanishes). The light
// is added to the luxels after direct light (so -dirty darkens it, and bounce reflects it), to the vertex
// colours of vertex-lit surfaces, and to the light grid as q3map2's grid takes it: F upward and F downward
// each give 0.75 · colour · intensity · F directed along +z and 0.25 · colour · intensity · F ambient.
#pragma once

#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "q3light/direct.h"
#include "q3light/lightmap_alloc.h"
#include "q3light/options.h"
#include "q3light/sample_space.h"
#include "q3light/scene.h"
#include "q3light/trace_embree.h"

namespace q3l {

struct FloodlightSettings {
    glm::vec3 color{1.0f};    // largest channel 1
    float distance = 1024.0f; // map units
    float intensity = 128.0f; // 0–255 units
    bool lowQuality = false;  // -lowquality: 16 of the 64 rays
};

// The floodlight in effect: worldspawn _floodlight (which enables it and sets its values) or -floodlight
// (the default values); nullopt when neither asks for it. (A _floodlight that does not parse, or of no
// colour, was warned about and dropped when worldspawn's keys were read.)
std::optional<FloodlightSettings> floodlightSettings(const LightOptions& options);

// F at a lifted sample point; `space`: the BSP's solid space, where rays stop.
// `throughSolid`: a ray that enters solid space goes on unless a surface before it stops it (q3map2's grid
// traces, which test all), else it stops there (its lightmap traces).
float floodlightVisibility(const RayTracer& tracer, const SampleSpace& space, const glm::vec3& point,
                           const glm::vec3& normal, const FloodlightSettings& settings,
                           bool throughSolid = false);

// A light grid cell's floodlight at its sample point: the directed part (along +z) and the ambient part.
struct GridFloodlight {
    glm::vec3 directed{0.0f};
    glm::vec3 ambient{0.0f};
};
GridFloodlight gridFloodlight(const RayTracer& tracer, const SampleSpace& space, const glm::vec3& point,
                              const FloodlightSettings& settings);

// Adds the floodlight to every lit luxel of every grid (`luxels` in layout order), from its sample point
// (luxelSample); one without a sample takes its sampled neighbours' mean.
void addLuxelFloodlight(const DirectLighting& lighting, const LightmapLayout& layout,
                        const FloodlightSettings& settings, std::vector<std::vector<glm::vec3>>& luxels);

// Adds the floodlight to the vertices of vertex-lit surfaces (`vertexLight` per draw vertex).
void addVertexFloodlight(const Scene& scene, const RayTracer& tracer, const FloodlightSettings& settings,
                         std::vector<glm::vec3>& vertexLight);

} // namespace q3l
