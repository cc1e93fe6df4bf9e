// Light styles (q3map2's light styles for IBSP): a light with a style 1..254 (an entity's _style / style
// key, also a _sun entity's; a sky or emitter shader's q3map_lightStyle) is not lit into the steady lightmap
// but into a layer of its own, which the game blends over it with a waveform (write: extra pages and a
// generated shader per surface, style_shaders.h). The rules, as q3map2's:
//
// - each raw lightmap has up to kStyleLayers layers besides the steady one; the styles take them in
//   ascending order (q3map2 sorts its lights by style), a style only where its light reaches a luxel of
//   the raw lightmap; a style beyond the last layer is dropped there (a warning);
// - a layer holds its style's light alone: no ambient, minimum light or floodlight (those are steady); the
//   style's light bounces into its own layers (pipeline.cpp); dirt darkens it like the steady light;
// - vertex colours and the light grid keep the steady light only (IBSP stores one of each); styled lights
//   turn the grid's direction, as q3map2's.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "q3light/direct.h"
#include "q3light/lightmap_alloc.h"
#include "q3light/lights.h"
#include "q3light/scene.h"
#include "q3light/trace_embree.h"

namespace q3l {

constexpr int kStyleLayers = 3; // q3map2's MAX_LIGHTMAPS (4) less the steady one

// The lights of one style.
struct StyleLights {
    int style = 0;
    LightSet lights; // its point, area and sun lights (no ambient or minimum light); the set's cut-offs
};

// Moves every styled point, area and sun light out of `lights` (the steady ones keep their order), grouped by
// style, ascending, each group in the order the lights had.
std::vector<StyleLights> takeStyledLights(LightSet& lights);

// All the styles' lights in one set (for the light grid's direction).
LightSet mergedStyleLights(std::span<const StyleLights> styles);

// The styles' light on the luxels.
struct StyleLayers {
    std::vector<int> styles;       // ascending: the styles that have lights
    std::vector<LuxelLight> light; // per style: every grid's light from that style's lights alone
    // Per raw lightmap (LightmapLayout::raws): its layers 1..kStyleLayers as indices into `styles`, in
    // order, -1 where unused.
    std::vector<std::array<int, kStyleLayers>> layersOfRaw;
    bool empty() const { return styles.empty(); }
    // Whether raw lightmap `raw` has a styled layer.
    bool styled(int raw) const {
        return raw >= 0 && size_t(raw) < layersOfRaw.size() && layersOfRaw[size_t(raw)][0] >= 0;
    }
};

// Lights each style's lights on every luxel with the direct pass's sampling, then gives each raw lightmap
// its layers (the rule above). `dropped` counts raw lightmaps that had more styles than layers.
StyleLayers lightStyleLayers(const Scene& scene, const RayTracer& tracer, std::span<const StyleLights> styles,
                             const LightmapLayout& layout, const LuxelSettings& settings,
                             LightmapDirectStats& stats, int& dropped);

// Zeroes style k's light on the grids whose raw lightmap has no layer for it.
void keepStyleLayer(const LightmapLayout& layout, StyleLayers& layers, size_t k);

} // namespace q3l
