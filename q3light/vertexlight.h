// Vertex light, as q3map2's IlluminateVertexes gives it. Every surface without a lightmap is lit at its
// vertices, drawn or not (vertex-lit shaders, sky, nodraw patches): q3map2 writes their colours too.
// Lightmapped surfaces' vertices take the luxel under them, the one whose centre is nearest, or where that
// luxel is off the surface the mean of the mapped luxels in the smallest square around it that has any.
#pragma once

#include <optional>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "q3light/direct.h"
#include "q3light/dirt.h"
#include "q3light/lightmap_alloc.h"

namespace q3l {

// True for the surfaces whose vertices get light of their own: not lightmapped, not a flare.
bool isVertexLit(const Scene& scene, size_t surface);

// True where the light stage writes the surface's vertex colours: every surface but flares and shaders
// with q3map_noVertexLight (their colours stay as the BSP stage wrote them).
bool writesVertexColours(const Scene& scene, size_t surface);

// Linear light per BSP draw vertex (0–255 units, without ambient); vertices of surfaces that get none
// stay 0. `luxels` is the final per-luxel light (direct + bounce) of `layout`.
//
// A vertex-lit surface's vertex is lit at its own position (lifted off the surface as luxels are), with
// its normal (and the reverse of it on two-sided shaders, cull none). Where that point is not in open
// space (SampleSpace, 0.125 units inside) in view of the surface's PVS clusters, or gets no light, q3map2's
// nudges are tried in order, offsets of 0, ±4, ±8 units on each axis, until one gets light; a vertex none
// of whose points is open gets the mean of the surface's lit vertices. With `dirt` (-dirty) each point's
// light is darkened by the dirt there before that test (q3map2: dirt rays from the unlifted point along the
// vertex normal, every vertex-lit shader, q3map_noDirty or not), so a vertex left black by its dirt moves.
// A shader with q3map_forceSunlight takes the suns there without shadows.
struct VertexLightSettings {
    const DirtSettings* dirt = nullptr; // -dirty: see above
    // -cheap: a point's lights are summed in q3map2's order of its lights (area lights, suns, point
    // lights, each from its last) only until every channel reaches 255, as its cheap mode stops (the rest
    // would change an overbright vertex's hue when its colour is scaled into bytes).
    bool cheap = false;
    // -cpma (q3map2's vertex light for Challenge ProMode): lightmapped surfaces' vertices are lit as
    // vertex-lit ones are, without shadows, instead of reading their luxels.
    bool cpma = false;
    // -novertex [V]: vertex-lit surfaces are not lit; their vertices get 127.5 · V, as q3map2 writes them.
    std::optional<float> constantLight;
};
std::vector<glm::vec3> computeVertexLight(const DirectLighting& lighting, const LightmapLayout& layout,
                                          const LuxelLight& luxels, DirectStats& stats,
                                          const VertexLightSettings& settings = {});

// The light a lightmapped vertex at grid position `vertexLuxel` (luxel centres at integers) takes from
// its grid: the nearest luxel's, or where that is unmapped the mean of the mapped ones in the smallest
// square ring of luxels around it that holds any (0 when the grid has none).
glm::vec3 luxelUnderVertex(const LuxelGrid& grid, const std::vector<glm::vec3>& light,
                           const glm::vec2& vertexLuxel);

// Bilinear sample of a grid's light at luxel coordinates (luxel i's centre at i).
glm::vec3 sampleLuxels(const LuxelGrid& grid, const std::vector<glm::vec3>& light, float u, float v);

} // namespace q3l
