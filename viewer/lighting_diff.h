// The diff view: how much the baked light of each surface differs between two lightings of the same map,
// shown as a heat colour over the geometry. Deliberately simple and independent of the q3light diff tool:
// both BSPs' lightmaps (or vertex colours) are sampled at the surface's own vertices.
#pragma once

#include <vector>

#include <glm/vec3.hpp>

#include "bsp/bsp.h"
#include "mesh.h"

namespace q3view {

struct SurfaceDifference {
    int surface = 0;
    bool comparable = false;   // same type and vertex count in both maps
    float meanAbsolute = 0.0f; // mean over vertices and R, G, B of |a − b|, lightmap bytes 0..255
};

// The baked light (0..255 per channel, before any overbright shift) of vertex `vertex` of `surface`: the
// lightmap page sampled bilinearly at its lightmap coordinates, or its vertex colour for surfaces without
// one.
glm::vec3 bakedLightAtVertex(const bsp::Bsp& map, int surface, int vertex);

// One entry per surface of `a`; surfaces beyond b's count, or of another type or size, are not comparable.
std::vector<SurfaceDifference> surfaceLightingDifference(const bsp::Bsp& a, const bsp::Bsp& b);

// Heat ramp for t in [0, 1] (clamped): blue, cyan, green, yellow, red.
glm::vec3 heatColor(float t);

// Paints every scene vertex of each surface with heatColor(meanAbsolute / fullScale) (fullScale in lightmap
// bytes); surfaces that are not comparable get grey.
void applyHeatColors(Scene& scene, const std::vector<SurfaceDifference>& differences, float fullScale);

} // namespace q3view
