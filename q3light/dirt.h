// Dirt mapping (-dirty): ambient-occlusion-like darkening of the light in corners and crevices, as q3map2's
// dirtmapping does it. At each lit luxel, rays leave its sample point (luxelSample: where its direct light
// is gathered) in a cone of half-angle 88° about the luxel normal. A ray stops where it enters the BSP's
// solid space (sky brushes too), else at the first opaque surface that is not sky; stopped at distance
// t < depth it counts 1 − t/depth, so near occluders weigh most and anything beyond -dirtdepth nothing:
//
//   occlusion o = (1/N) Σ_rays [stopped at t < depth] · (1 − t / depth)        ∈ [0, 1]
//   dirt      a = clamp(scale · clamp(o, 0, 1)^gain, 0, 1)                       (-dirtscale, -dirtgain)
//   factor    f = 1 − a                                                          multiplies the light
//
// A luxel without a sample has f = 0. The factors of a grid are then filtered in place as q3map2 does:
// each lit luxel the mean of itself and its 3 × 3 neighbours that have a sample and f > 0, so the ray
// pattern does not show. Mode 0 (ordered) uses the same 49 directions everywhere: the normal plus 16
// azimuths × 3 elevation rings at 14.7°, 44° and 73.3° from the normal (uniform in the angle). Mode 1
// (random) uses 64 directions, 4 rings × 16 azimuths, each jittered within its cell by a hash of the
// surface and luxel: noise instead of banding, and the same result for any thread count. Shaders with
// q3map_noDirty get f = 1. Vertex-lit vertices take their dirt in the vertex light (vertexlight.h).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "q3light/direct.h"
#include "q3light/lightmap_alloc.h"
#include "q3light/options.h"
#include "q3light/sample_space.h"
#include "q3light/scene.h"
#include "q3light/trace_embree.h"

namespace q3l {

struct DirtSettings {
    int mode = 0;         // 0: ordered cone, 1: jittered (deterministic per luxel)
    float depth = 128.0f; // map units: occluders beyond this do not darken
    float scale = 1.0f;   // multiplies the dirt amount
    float gain = 1.0f;    // exponent of the occlusion (lower: stronger)
};

DirtSettings dirtSettings(const LightOptions& options);

// Unit ray directions in the cone about +z (the normal in tangent space) for one sample; `seed` picks the
// jitter of mode 1 and is ignored by mode 0.
std::vector<glm::vec3> dirtDirections(int mode, uint32_t seed);

// The occlusion o at `point` (already lifted off its surface) with unit `normal`, from `directions`
// (tangent space, as dirtDirections gives them).
// A ray that enters the BSP's solid space (`space`: structural brushes, sky brushes too) within `depth`
// stops there, whatever surface lies before it, as q3map2's trace does; one that does not stops at the
// first opaque surface that is not sky, past `inhibitRadius` (map units: q3map2's vertex traces see no
// surface nearer than 1.5 units, its luxels' dirt traces see all).
float dirtOcclusion(const RayTracer& tracer, const SampleSpace& space, const glm::vec3& point,
                    const glm::vec3& normal, const std::vector<glm::vec3>& directions, float depth,
                    float inhibitRadius = 0.0f);

// The light factor f = 1 − clamp(scale · o^gain, 0, 1) for occlusion o.
float dirtFactor(float occlusion, const DirtSettings& settings);

// Per luxel light factors of every grid of the layout (same order), 1 where nothing is near.
struct DirtMaps {
    std::vector<std::vector<float>> grids;
    uint64_t rays = 0;
};

DirtMaps computeLuxelDirt(const DirectLighting& lighting, const LightmapLayout& layout,
                          const DirtSettings& settings);

} // namespace q3l
