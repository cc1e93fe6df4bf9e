#include "q3light/light_styles.h"

#include <algorithm>
#include <map>

#include <spdlog/spdlog.h>

namespace q3l {

namespace {

// A set with the cut-offs and switches of `from` and no lights.
LightSet emptyLike(const LightSet& from) {
    LightSet s;
    s.pointCutoff = from.pointCutoff;
    s.areaCutoff = from.areaCutoff;
    s.sunOnly = from.sunOnly;
    s.noShadows = from.noShadows;
    s.halfLambert = from.halfLambert;
    return s;
}

// Whether any luxel of the grids of `raw` gets light from `light` (q3map2 takes a style's layer only where
// its light lit something).
bool reachesRaw(const RawLightmap& raw, const LuxelLight& light) {
    for (int g : raw.grids)
        for (const glm::vec3& c : light.perGrid[size_t(g)])
            if (c.x != 0.0f || c.y != 0.0f || c.z != 0.0f) return true;
    return false;
}

} // namespace

std::vector<StyleLights> takeStyledLights(LightSet& lights) {
    std::map<int, StyleLights> byStyle;
    const auto groupOf = [&](int style) -> LightSet& {
        auto [it, fresh] = byStyle.try_emplace(style);
        if (fresh) {
            it->second.style = style;
            it->second.lights = emptyLike(lights);
        }
        return it->second.lights;
    };
    for (const PointLight& p : lights.points)
        if (p.style != 0) groupOf(p.style).points.push_back(p);
    for (const AreaLight& a : lights.areas)
        if (a.style != 0) groupOf(a.style).areas.push_back(a);
    for (const SunLight& sun : lights.suns)
        if (sun.style != 0) groupOf(sun.style).suns.push_back(sun);
    std::erase_if(lights.points, [](const PointLight& p) { return p.style != 0; });
    std::erase_if(lights.areas, [](const AreaLight& a) { return a.style != 0; });
    std::erase_if(lights.suns, [](const SunLight& sun) { return sun.style != 0; });
    std::vector<StyleLights> out;
    for (auto& [style, group] : byStyle)
        out.push_back(std::move(group));
    return out;
}

LightSet mergedStyleLights(std::span<const StyleLights> styles) {
    LightSet all = styles.empty() ? LightSet{} : emptyLike(styles.front().lights);
    for (const StyleLights& s : styles) {
        all.points.insert(all.points.end(), s.lights.points.begin(), s.lights.points.end());
        all.areas.insert(all.areas.end(), s.lights.areas.begin(), s.lights.areas.end());
        all.suns.insert(all.suns.end(), s.lights.suns.begin(), s.lights.suns.end());
    }
    return all;
}

StyleLayers lightStyleLayers(const Scene& scene, const RayTracer& tracer, std::span<const StyleLights> styles,
                             const LightmapLayout& layout, const LuxelSettings& settings,
                             LightmapDirectStats& stats, int& dropped) {
    StyleLayers out;
    dropped = 0;
    out.layersOfRaw.assign(layout.raws.size(), {-1, -1, -1});
    for (const StyleLights& s : styles) {
        const DirectLighting direct(scene, s.lights, tracer);
        out.styles.push_back(s.style);
        out.light.push_back(lightLuxels(direct, layout, settings, stats));
    }
    for (size_t r = 0; r < layout.raws.size(); ++r) {
        std::array<int, kStyleLayers>& layers = out.layersOfRaw[r];
        size_t taken = 0;
        for (size_t k = 0; k < out.styles.size(); ++k) {
            if (!reachesRaw(layout.raws[r], out.light[k])) continue;
            if (taken == layers.size()) {
                ++dropped;
                break;
            }
            layers[taken++] = int(k);
        }
    }
    for (size_t k = 0; k < out.styles.size(); ++k)
        keepStyleLayer(layout, out, k);
    if (dropped > 0)
        spdlog::warn(
            "{} raw lightmaps are reached by more than {} light styles: the styles after the first {} "
            "are dropped there (q3map2's per-surface style limit)",
            dropped, kStyleLayers, kStyleLayers);
    return out;
}

void keepStyleLayer(const LightmapLayout& layout, StyleLayers& layers, size_t k) {
    for (size_t g = 0; g < layout.grids.size(); ++g) {
        const int raw = layout.grids[g].raw;
        const bool kept = raw >= 0 && std::ranges::find(layers.layersOfRaw[size_t(raw)], int(k)) !=
                                          layers.layersOfRaw[size_t(raw)].end();
        if (!kept)
            std::fill(layers.light[k].perGrid[g].begin(), layers.light[k].perGrid[g].end(), glm::vec3(0.0f));
    }
}

} // namespace q3l
