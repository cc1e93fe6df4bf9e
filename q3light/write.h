// The last phase: the lit result back into the BSP — lightmap pages, surface lightmap fields, vertex
// colours, the light grid and the worldspawn keys — then written atomically.
#pragma once

#include <vector>

#include <glm/vec3.hpp>

#include "bsp/bsp.h"
#include "q3light/colour.h"
#include "q3light/direct.h"
#include "q3light/lightgrid.h"
#include "q3light/lightmap_alloc.h"
#include "q3light/lights.h"
#include "q3light/options.h"
#include "q3light/scene.h"

namespace q3l {

struct LightingResult {
    LightmapLayout layout;
    LuxelLight luxels;                  // final linear light per luxel (direct + bounce), no ambient
    std::vector<glm::vec3> vertexLight; // per draw vertex, linear
    bool hasGrid = false;
    GridDimensions gridDimensions;
    std::vector<GridCellLight> grid;
};

ColourPipeline colourPipeline(const LightOptions& options);

// Rewrites `bsp`'s lighting from `result` (the input geometry is not touched).
void storeLighting(bsp::Bsp& bsp, const Scene& scene, const LightSet& lights, const LightingResult& result,
                   const LightOptions& options);

// Fills unmapped luxels from their mapped neighbours (two rings), so bilinear filtering at surface edges
// does not pull in black.
void dilateUnmapped(const LuxelGrid& grid, std::vector<glm::vec3>& light);

} // namespace q3l
