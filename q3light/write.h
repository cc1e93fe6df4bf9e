// The last phase: the lit result back into the BSP — lightmap pages, surface lightmap fields, vertex
// colours, the light grid and the worldspawn keys — then written atomically.
#pragma once

#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "bsp/bsp.h"
#include "q3light/colour.h"
#include "q3light/direct.h"
#include "q3light/light_styles.h"
#include "q3light/lightgrid.h"
#include "q3light/lightmap_alloc.h"
#include "q3light/lights.h"
#include "q3light/options.h"
#include "q3light/scene.h"

namespace q3l {

struct LightingResult {
    LightmapLayout layout;
    LuxelLight luxels;  // final linear light per luxel (direct + bounce), no ambient
    StyleLayers styles; // the light styles' layers (light_styles.h); empty without styled lights
    // -deluxe: per luxel unit light direction of every grid (layout order), world or tangent space; empty
    // without -deluxe.
    std::vector<std::vector<glm::vec3>> deluxe;
    std::vector<glm::vec3> vertexLight; // per draw vertex, linear
    std::vector<uint8_t>
        vertexLitByApprox; // per surface: 1 where -approx made a lightmapped surface vertex lit
    bool hasGrid = false;
    GridDimensions gridDimensions;
    std::vector<GridCellLight> grid;
};

// What storeLighting wrote, for the summary.
struct StoreSummary {
    int lightmapPages = 0; // pages of light (deluxe pages not counted)
    int pageSize = bsp::kLightmapSize;
    bool external = false;
    int externalImages = 0;  // lm_NNNN.tga files written
    int externalShaders = 0; // shaders generated
    int styleLayers = 0;     // light style layers stored
    int styleImages = 0;     // pages holding them, written as maps/<map>/lm_NNNN.tga
    int styleShaders = 0;    // shaders generated to draw them
};

ColourPipeline colourPipeline(const LightOptions& options);

// What the write stage takes from the options.
struct OutputSettings {
    ColourPipeline colour;     // -gamma, -exposure, -compensate
    bool external = false;     // -external, or -lightmapsize above 128
    std::string outputPath;    // where the BSP goes
    std::string lightmapDir;   // -lightmapdir (empty: maps/<map>)
    bool keepLights = false;   // -keeplights / worldspawn _keepLights
    std::string commandLine;   // recorded in worldspawn
    bool backup = true;        // keep the overwritten BSP as .bak
    bool collapse = true;      // not -nocollapse: one-colour and identical lightmaps share texels
    bool triangleSoup = false; // -trisoup: planar surfaces written as vertex-lit triangle soups
};
OutputSettings outputSettings(const LightOptions& options);

// Rewrites `bsp`'s lighting from `result` (the input geometry is not touched, except that external
// lightmaps point surfaces at generated shaders: external_lightmaps.h). Pages of lightmaps (and with
// -deluxe their direction pages, interleaved: page 2k light, 2k + 1 directions, lightmapNum doubled) go to
// the lightmaps lump when they are 128 × 128 and not -external, else to external images.
StoreSummary storeLighting(bsp::Bsp& bsp, const Scene& scene, const LightSet& lights,
                           const LightingResult& result, const OutputSettings& settings);

// -approx N: marks the planar and soup surfaces whose every mapped luxel, after the byte conversion, is
// within N (per channel) of the light interpolated from their vertices over their triangles; they become
// vertex lit. Returns per surface 1 for those. `vertexLight` per draw vertex, as computeVertexLight gives it.
std::vector<uint8_t> approximableSurfaces(const bsp::Bsp& bsp, const Scene& scene, const LightSet& lights,
                                          const LightmapLayout& layout, const LuxelLight& luxels,
                                          const std::vector<glm::vec3>& vertexLight, int approx,
                                          const ColourPipeline& colour);

// Removes the grids of the raw lightmaps whose surfaces are all marked from the layout and the per-grid data,
// re-packing the rest (which keep their luxels): allocateLightmaps runs again on the remaining `requests`
// (those the layout was made from, in its order), which rebuilds the same grids. Sets
// result.vertexLitByApprox to the surfaces so removed.
void dropApproximatedGrids(const bsp::Bsp& bsp, std::span<const LightmapRequest> requests,
                           const std::vector<uint8_t>& approximated, LightingResult& result);

// Fills unmapped luxels from their mapped neighbours (two rings), so bilinear filtering at surface edges
// does not pull in black. `keepRing`: the ring's luxels (LuxelGrid::ring) hold their own light already.
void dilateUnmapped(const LuxelGrid& grid, std::vector<glm::vec3>& light, bool keepRing);

} // namespace q3l
