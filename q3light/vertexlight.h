// Vertex light: vertex-lit surfaces are lit at each vertex; lightmapped surfaces take their vertices'
// colours from the luxels under them (bilinear), so r_vertexLight shows the same light.
#pragma once

#include <vector>

#include <glm/vec3.hpp>

#include "q3light/direct.h"
#include "q3light/lightmap_alloc.h"

namespace q3l {

// Linear light per BSP draw vertex (0–255 units); vertices of unlit surfaces stay 0.
// `luxels` is the final per-luxel light (direct + bounce) of `layout`.
std::vector<glm::vec3> computeVertexLight(const DirectLighting& lighting, const LightmapLayout& layout,
                                          const LuxelLight& luxels, DirectStats& stats);

// Bilinear sample of a grid's light at luxel coordinates (luxel i's centre at i).
glm::vec3 sampleLuxels(const LuxelGrid& grid, const std::vector<glm::vec3>& light, float u, float v);

} // namespace q3l
