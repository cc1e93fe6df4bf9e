// The bounce's light on vertex-lit surfaces, as q3map2 gives it.
//
// q3map2 does not gather at vertices: each bounce it turns the light the surfaces re-emit into area lights
// (RadCreateDiffuseLights: the pieces of every reflecting surface, fast_bounce.h, each coloured by the mean
// of ρ · L / 255 over its sample points) and lights every vertex with them as it lights vertices with an
// emitter (the eight-unit viewpoint, the two-sided rules, one shadow ray to the piece's origin). The light
// is linear in the pieces' colours, so the sum over the bounces is one set of pieces coloured by what the
// solved radiosity re-emits over all of them, r (E + bounces 1..N−1): the radiosity a gathering point sees.
// A vertex 0.1 units under a thin jump pad's top, facing the floor, gets the floor's light from eight units
// out, as in q3map2, where rays from the vertex itself see the floor's radiosity 0.1 units away (and, with
// -fast, q3map2's rule of the light behind a one-sided receiver cuts it). See docs/radiosity.md.
#pragma once

#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "q3light/direct.h"
#include "q3light/fast_bounce.h"
#include "q3light/lights.h"
#include "q3light/radiosity_patches.h"
#include "q3light/scene.h"
#include "q3light/trace_embree.h"

namespace q3l {

// The lights of a solved radiosity: every piece of `pieces` (FastBounceCut::light) as an area light whose
// colour × value is the mean of `radiosity` (per patch, 0–255 units, interpolated at the luxels) at its
// RadSample points' luxels (a curved patch's piece: over the luxels it holds), with its PVS cluster and its
// envelope for `areaCutoff` (q3map2's search with `q3map2Envelope`). Pieces that hold no mapped luxel,
// whose light is under q3map2's RADIOSITY_MIN, or whose origin stays in solid are left out. The set has no
// other lights; its areaCutoff is `areaCutoff`.
LightSet bounceLightSet(const Scene& scene, const PatchSet& patches, const FastBounceCut& pieces,
                        std::span<const glm::vec3> radiosity, float areaCutoff, bool q3map2Envelope);

// Per BSP surface: 1 where rays can land on its patches (it occludes), else 0 (patch meshes without
// -patchshadows, brush models without _castShadows, translucent and unlightmapped surfaces).
std::vector<uint8_t> tracedSurfaces(const PatchSet& patches);

// The lights of `lights` on the surfaces that `traced` marks 0. Their patches shoot, but no ray sees them;
// q3map2's bounce lights of them reach everything that opaque geometry does not shadow, other patches and a
// patch's own other side included.
LightSet untracedBounceLights(const LightSet& lights, std::span<const uint8_t> traced);

// Adds to indirect[p] of every patch p in `receivers` the light of `lighting` (with shadows) at the patch's
// centre, lifted off it as the gathers' points are (a patch's light is interpolated between patch centres
// anyway). Deterministic for any thread count (a buried centre is drawn again from `seed` and the patch's
// index); returns the shadow rays traced.
uint64_t addLightAtPatchCentres(const PatchSet& patches, const DirectLighting& lighting,
                                std::span<const uint32_t> receivers, uint64_t seed,
                                std::vector<glm::vec3>& indirect);

// The gathering patches' light from bounce lights: those in `lightGatherers` (on surfaces out of the
// tracer) take all of `lights` at their centres, those in `rayGatherers` (whose rays see the rest) the
// lights of the surfaces `traced` marks 0 (untracedBounceLights). Returns the shadow rays traced.
uint64_t addBounceLightsToGatherers(const Scene& scene, const RayTracer& tracer, const PatchSet& patches,
                                    const LightSet& lights, std::span<const uint8_t> traced,
                                    std::span<const uint32_t> rayGatherers,
                                    std::span<const uint32_t> lightGatherers, uint64_t seed,
                                    std::vector<glm::vec3>& indirect);

} // namespace q3l
