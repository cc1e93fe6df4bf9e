#include "q3light/write.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <spdlog/spdlog.h>

#include "bsp/entities.h"
#include "q3light/deluxe.h"
#include "q3light/external_lightmaps.h"
#include "q3light/lightmap_pack.h"
#include "q3light/style_shaders.h"
#include "q3light/vertexlight.h"

namespace q3l {

ColourPipeline colourPipeline(const LightOptions& options) {
    ColourPipeline c;
    c.gamma = options.gamma;
    c.exposure = options.exposure;
    c.compensate = options.compensate;
    c.contrastFactor = contrastFactor(options.contrast);
    c.saturation = options.saturation;
    c.lightmapBrightness = options.brightness;
    c.vertexScale = options.vertexScale;
    c.srgb = srgbModes(options).lightmaps;
    return c;
}

OutputSettings outputSettings(const LightOptions& options) {
    OutputSettings s;
    s.colour = colourPipeline(options);
    s.external = externalLightmaps(options);
    s.outputPath = options.outputPath;
    s.lightmapDir = options.lightmapDir;
    s.keepLights = options.keepLights;
    s.commandLine = options.commandLine;
    s.backup = !options.noBackup;
    s.collapse = !options.noCollapse;
    s.triangleSoup = options.triSoup;
    return s;
}

void dilateUnmapped(const LuxelGrid& g, std::vector<glm::vec3>& light, bool keepRing) {
    std::vector<uint8_t> known(g.mapped.begin(), g.mapped.end());
    if (keepRing)
        for (int j = 0; j < g.height; ++j)
            for (int i = 0; i < g.width; ++i)
                if (g.ring(i, j)) known[g.index(i, j)] = 1;
    for (int ring = 0; ring < 2; ++ring) {
        std::vector<uint8_t> next = known;
        std::vector<glm::vec3> out = light;
        for (int j = 0; j < g.height; ++j)
            for (int i = 0; i < g.width; ++i) {
                if (known[g.index(i, j)]) continue;
                glm::vec3 sum(0.0f);
                int n = 0;
                for (int b = -1; b <= 1; ++b)
                    for (int a = -1; a <= 1; ++a) {
                        const int x = i + a, y = j + b;
                        if (x < 0 || y < 0 || x >= g.width || y >= g.height || !known[g.index(x, y)])
                            continue;
                        sum += light[g.index(x, y)];
                        ++n;
                    }
                if (n > 0) {
                    out[g.index(i, j)] = sum / float(n);
                    next[g.index(i, j)] = 1;
                }
            }
        light = std::move(out);
        known = std::move(next);
    }
}

namespace {

// The final linear light of a luxel before the byte conversion: ambient added, minimum light applied.
glm::vec3 finalLuxelLight(const glm::vec3& light, const LightSet& lights, const SurfaceMaterial& m) {
    return glm::max(light + lights.ambient + m.ambient, lights.minLight);
}

float lightmapBrightness(const SurfaceMaterial& m) {
    return m.shader && m.shader->lightmapBrightness ? *m.shader->lightmapBrightness : 1.0f;
}

// Stored bytes at luxels two grids of one raw lightmap share, further apart than this in a channel, keep the
// grids in separate stamps (storedLightmaps): unstitched seams, light that must not cross.
constexpr float kSharedTexelTolerance = 2.0f;

// What is stored: the grids grouped as they share texels, and each group's bytes. A grid's bytes are its
// final light (filled past its mapped luxels for filtering) through the byte conversion with its lightmap
// brightness; a group's, per luxel of its raw lightmap, the mean of its grids' there. The style layers of
// each group follow (appendStyleLayers).
struct StoredLight {
    std::vector<StoredLightmap> stored;
    std::vector<LitRawLightmap> lit; // one per stored lightmap, then the style layers (follows ≥ 0)
    std::vector<int> storedOfGrid;   // per grid
    // Per style layer (lit[stored.size() + n]): its style.
    std::vector<int> layerStyle;
};

// A grid's bytes from its light: filled past its mapped luxels, then the byte conversion.
std::vector<glm::vec3> gridBytesOf(const LuxelGrid& g, std::vector<glm::vec3> light, float brightness,
                                   const ColourPipeline& colour) {
    dilateUnmapped(g, light, /*keepRing=*/true);
    std::vector<glm::vec3> bytes(light.size());
    for (size_t k = 0; k < light.size(); ++k) {
        const auto b = colour.toBytes(light[k], brightness);
        bytes[k] = glm::vec3(b[0], b[1], b[2]);
    }
    return bytes;
}

// The style layers of every stored lightmap whose raw lightmap has them, appended to light.lit: the
// style's light alone (no ambient or minimum light, as q3map2's), bytes as the steady light's.
void appendStyleLayers(const Scene& scene, const LightingResult& result, const ColourPipeline& colour,
                       StoredLight& light) {
    const LightmapLayout& layout = result.layout;
    const StyleLayers& styles = result.styles;
    std::vector<std::vector<std::vector<glm::vec3>>> bytesOfStyle(styles.styles.size());
    const auto gridBytes = [&](size_t k) -> const std::vector<std::vector<glm::vec3>>& {
        if (bytesOfStyle[k].empty()) {
            bytesOfStyle[k].resize(layout.grids.size());
            for (size_t gi = 0; gi < layout.grids.size(); ++gi) {
                const LuxelGrid& g = layout.grids[gi];
                const SurfaceMaterial& m = scene.materials[size_t(g.surface)];
                bytesOfStyle[k][gi] = gridBytesOf(g, styles.light[k].perGrid[gi],
                                                  colour.lightmapBrightness * lightmapBrightness(m), colour);
            }
        }
        return bytesOfStyle[k];
    };
    const size_t storedCount = light.stored.size();
    for (size_t u = 0; u < storedCount; ++u) {
        const StoredLightmap& stored = light.stored[u];
        if (!styles.styled(stored.raw)) continue;
        for (const int k : styles.layersOfRaw[size_t(stored.raw)]) {
            if (k < 0) break;
            const std::vector<glm::vec3> texels = composeStoredLightmap(layout, stored, gridBytes(size_t(k)));
            LitRawLightmap layer;
            layer.stamp = light.lit[u].stamp;
            layer.shaderName = light.lit[u].shaderName;
            layer.follows = int(u);
            layer.texels.resize(texels.size());
            for (size_t t = 0; t < texels.size(); ++t)
                for (int c = 0; c < 3; ++c)
                    layer.texels[t][size_t(c)] = uint8_t(std::clamp(std::lround(texels[t][c]), 0L, 255L));
            light.lit.push_back(std::move(layer));
            light.layerStyle.push_back(styles.styles[size_t(k)]);
        }
    }
}

StoredLight storedLight(const bsp::Bsp& bsp, const Scene& scene, const LightSet& lights,
                        const LightingResult& result, const ColourPipeline& colour) {
    const LightmapLayout& layout = result.layout;
    std::vector<std::vector<glm::vec3>> gridBytes(layout.grids.size());
    for (size_t gi = 0; gi < layout.grids.size(); ++gi) {
        const LuxelGrid& g = layout.grids[gi];
        const SurfaceMaterial& m = scene.materials[size_t(g.surface)];
        std::vector<glm::vec3> light = result.luxels.perGrid[gi];
        for (glm::vec3& c : light)
            c = finalLuxelLight(c, lights, m);
        dilateUnmapped(g, light, /*keepRing=*/true);
        const float brightness = colour.lightmapBrightness * lightmapBrightness(m);
        gridBytes[gi].resize(light.size());
        for (size_t k = 0; k < light.size(); ++k) {
            const auto bytes = colour.toBytes(light[k], brightness);
            gridBytes[gi][k] = glm::vec3(bytes[0], bytes[1], bytes[2]);
        }
    }
    StoredLight out;
    out.stored = storedLightmaps(layout, gridBytes, kSharedTexelTolerance);
    out.lit.resize(out.stored.size());
    out.storedOfGrid.assign(layout.grids.size(), -1);
    for (size_t u = 0; u < out.stored.size(); ++u) {
        const StoredLightmap& stored = out.stored[u];
        const RawLightmap& raw = layout.raws[size_t(stored.raw)];
        LitRawLightmap& lit = out.lit[u];
        lit.stamp = Stamp{raw.width, raw.height, stored.used};
        for (int g : stored.grids) {
            out.storedOfGrid[size_t(g)] = int(u);
            const std::string name = bsp.shaderName(layout.grids[size_t(g)].surface);
            if (lit.shaderName.empty() || name < lit.shaderName) lit.shaderName = name;
        }
        const std::vector<glm::vec3> texels = composeStoredLightmap(layout, stored, gridBytes);
        lit.texels.resize(texels.size());
        for (size_t k = 0; k < texels.size(); ++k)
            for (int c = 0; c < 3; ++c)
                lit.texels[k][size_t(c)] = uint8_t(std::clamp(std::lround(texels[k][c]), 0L, 255L));
    }
    appendStyleLayers(scene, result, colour, out);
    return out;
}

// The style layers' pages and shaders (style_shaders.h): the pages that hold a layer as images, and for
// each surface of a styled lightmap its generated shader.
void storeStyles(bsp::Bsp& bsp, const Scene& scene, const LightingResult& result, const StoredLight& light,
                 const LitPacking& packing, const std::vector<std::vector<uint8_t>>& pages,
                 const OutputSettings& settings, StoreSummary& summary) {
    const LightmapLayout& layout = result.layout;
    const size_t first = light.stored.size();
    const int pagesPerLightmap = result.deluxe.empty() ? 1 : 2;
    std::vector<std::vector<SurfaceStyleLayer>> layersOfStored(first);
    std::vector<uint8_t> holdsLayer(size_t(packing.numPages), 0);
    for (size_t n = first; n < light.lit.size(); ++n) {
        const size_t u = size_t(light.lit[n].follows);
        layersOfStored[u].push_back(
            {light.layerStyle[n - first], packing.placements[n], packing.placements[u]});
        holdsLayer[size_t(packing.placements[n].page)] = 1;
    }
    std::map<int, std::vector<SurfaceStyleLayer>> layersOfSurface;
    for (size_t g = 0; g < layout.grids.size(); ++g) {
        const int u = light.storedOfGrid[g];
        if (u >= 0 && !layersOfStored[size_t(u)].empty())
            layersOfSurface[layout.grids[g].surface] = layersOfStored[size_t(u)];
    }
    std::vector<std::vector<uint8_t>> lightPages;
    std::vector<int> stylePages;
    for (int p = 0; p < packing.numPages; ++p) {
        lightPages.push_back(pages[size_t(p * pagesPerLightmap)]);
        if (holdsLayer[size_t(p)]) stylePages.push_back(p);
    }
    const StyleStoreStats stats =
        storeStyleShaders(bsp, scene, layout.pageSize, lightPages, stylePages, layersOfSurface,
                          styleWaves(scene.entities), externalLightmapPaths(settings.outputPath, ""));
    summary.styleLayers = int(light.lit.size() - first);
    summary.styleImages = stats.images;
    summary.styleShaders = stats.shaders;
    spdlog::info("light styles: {} layers, {} pages written as images, {} shaders generated for {} surfaces",
                 summary.styleLayers, stats.images, stats.shaders, stats.surfaces);
}

// The lightmap pages (RGB, rows top to bottom) in lump order: with -deluxe each light page is followed by
// its direction page, whose texels no luxel fills hold +z. A solid stored lightmap's direction is the mean of
// its used luxels'.
std::vector<std::vector<uint8_t>> lightmapPages(const LightingResult& result, const StoredLight& light,
                                                const LitPacking& packing) {
    const LightmapLayout& layout = result.layout;
    const int side = layout.pageSize;
    const bool deluxe = !result.deluxe.empty();
    const int pagesPerLightmap = deluxe ? 2 : 1;
    const size_t pageBytes = size_t(side) * size_t(side) * 3;
    std::vector<std::vector<uint8_t>> pages(size_t(packing.numPages) * size_t(pagesPerLightmap));
    for (size_t n = 0; n < pages.size(); ++n) {
        pages[n].assign(pageBytes, 0);
        if (deluxe && n % 2 == 1) {
            const auto up = encodeDirection(glm::vec3(0.0f, 0.0f, 1.0f));
            for (size_t t = 0; t < pageBytes; t += 3)
                std::memcpy(&pages[n][t], up.data(), 3);
        }
    }
    const auto texelAt = [&](const PagePlacement& at, int page, int i, int j) {
        const int x = at.x + (at.transposed ? j : i), y = at.y + (at.transposed ? i : j);
        return pages[size_t(at.page) * size_t(pagesPerLightmap) + size_t(page)].data() +
               (size_t(y) * size_t(side) + size_t(x)) * 3;
    };
    for (size_t u = 0; u < light.lit.size(); ++u) {
        if (packing.sharesWith[u] >= 0) continue; // its texels are another's
        const PagePlacement& at = packing.placements[u];
        const Stamp& stamp = light.lit[u].stamp;
        for (int j = 0; j < stamp.height; ++j)
            for (int i = 0; i < stamp.width; ++i) {
                const size_t k = size_t(j) * size_t(stamp.width) + size_t(i);
                if (!stamp.used.empty() && !stamp.used[k]) continue;
                std::memcpy(texelAt(at, 0, i, j), light.lit[u].texels[k].data(), 3);
            }
    }
    if (!deluxe) return pages;
    std::vector<std::vector<glm::vec3>> gridDirections(layout.grids.size());
    for (size_t gi = 0; gi < layout.grids.size(); ++gi) {
        gridDirections[gi] = result.deluxe[gi];
        dilateUnmapped(layout.grids[gi], gridDirections[gi], /*keepRing=*/false);
    }
    const auto bytesOf = [](glm::vec3 d) {
        const float length = glm::length(d);
        return encodeDirection(length > 1e-6f ? d / length : glm::vec3(0.0f, 0.0f, 1.0f));
    };
    for (size_t u = 0; u < light.stored.size(); ++u) {
        const StoredLightmap& stored = light.stored[u];
        const RawLightmap& raw = layout.raws[size_t(stored.raw)];
        const std::vector<glm::vec3> directions = composeStoredLightmap(layout, stored, gridDirections);
        const PagePlacement& at = packing.placements[u];
        if (at.solid) {
            glm::vec3 sum(0.0f);
            for (size_t k = 0; k < stored.used.size(); ++k)
                if (stored.used[k]) sum += directions[k];
            std::memcpy(texelAt(at, 1, 0, 0), bytesOf(sum).data(), 3);
            continue;
        }
        for (int j = 0; j < raw.height; ++j)
            for (int i = 0; i < raw.width; ++i)
                if (stored.used[raw.index(i, j)])
                    std::memcpy(texelAt(at, 1, i, j), bytesOf(directions[raw.index(i, j)]).data(), 3);
    }
    return pages;
}

} // namespace

StoreSummary storeLighting(bsp::Bsp& bsp, const Scene& scene, const LightSet& lights,
                           const LightingResult& result, const OutputSettings& settings) {
    const ColourPipeline& colour = settings.colour;
    const LightmapLayout& layout = result.layout;
    const int side = layout.pageSize;
    const bool deluxe = !result.deluxe.empty();
    StoreSummary summary;
    summary.pageSize = side;
    summary.external = settings.external || side != bsp::kLightmapSize;

    // Surfaces not in the layout: vertex lit, or no light at all. Old lightmap references are dropped.
    for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
        bsp::Surface& s = bsp.surfaces[i];
        const bool approximated = i < result.vertexLitByApprox.size() && result.vertexLitByApprox[i];
        if (scene.materials[i].mode == LightingMode::Vertex || approximated) {
            s.lightmapNum = bsp::kLightmapByVertex;
        } else if (s.lightmapNum >= 0) {
            s.lightmapNum = bsp::kLightmapNone;
        }
        if (s.lightmapNum < 0) s.lightmapX = s.lightmapY = s.lightmapWidth = s.lightmapHeight = 0;
    }

    // The stored light of every raw lightmap, then packed: one-colour raw lightmaps as one texel, identical
    // ones sharing texels (docs/lightmaps.md). Shared texels would need shared directions too: with -deluxe
    // only one-colour ones collapse (as in q3map2).
    StoredLight light = storedLight(bsp, scene, lights, result, colour);
    const bool collapse = settings.collapse && light.layerStyle.empty(); // styles: q3map2's -nocollapse
    const LitPackingOptions packingOptions{collapse, collapse && !deluxe};
    const LitPacking packing = packLitLightmaps(light.lit, side, packingOptions);
    summary.lightmapPages = packing.numPages;
    spdlog::info("lightmaps: {} raw lightmaps ({} luxels) for {} surfaces, stored as {} stamps: {} of one "
                 "texel, {} sharing another's texels; {} texels used in {} pages of {}²",
                 layout.raws.size(), rawLightmapLuxels(layout), layout.grids.size(), light.stored.size(),
                 packing.solid, packing.shared, packing.usedTexels, packing.numPages, side);
    std::vector<PagePlacement> gridPlacements(layout.grids.size());
    for (size_t g = 0; g < layout.grids.size(); ++g)
        gridPlacements[g] = packing.placements[size_t(light.storedOfGrid[g])];
    applyLightmapLayout(bsp, layout, gridPlacements);
    const int pagesPerLightmap = deluxe ? 2 : 1;
    const std::vector<std::vector<uint8_t>> pages = lightmapPages(result, light, packing);
    if (deluxe)
        for (size_t g = 0; g < layout.grids.size(); ++g)
            bsp.surfaces[size_t(layout.grids[g].surface)].lightmapNum = gridPlacements[g].page * 2;

    if (summary.external) {
        std::vector<int> lightPageOfSurface(bsp.surfaces.size(), -1);
        for (size_t g = 0; g < layout.grids.size(); ++g)
            lightPageOfSurface[size_t(layout.grids[g].surface)] = gridPlacements[g].page * pagesPerLightmap;
        const ExternalLightmapStats external =
            storeExternalLightmaps(bsp, scene, side, pages, lightPageOfSurface,
                                   externalLightmapPaths(settings.outputPath, settings.lightmapDir));
        summary.externalImages = external.images;
        summary.externalShaders = external.shaders;
    } else {
        bsp.lightmaps.clear();
        bsp.lightmaps.reserve(pages.size() * size_t(side) * size_t(side) * 3);
        for (const std::vector<uint8_t>& page : pages)
            bsp.lightmaps.insert(bsp.lightmaps.end(), page.begin(), page.end());
        if (!light.layerStyle.empty())
            storeStyles(bsp, scene, result, light, packing, pages, settings, summary);
    }

    // Vertex colours, on every surface but flares and q3map_noVertexLight shaders, drawn or not (q3map2's
    // StoreSurfaceLightmaps): the surface's own ambient (its .srf ambientColor, which the BSP stage sets
    // from its entity's _ambient; worldspawn _ambient alone reaches only the grid), raised per channel to
    // _minvertexlight, scaled by q3map_vertexScale.
    {
        for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
            if (!writesVertexColours(scene, i)) continue;
            const SurfaceMaterial& m = scene.materials[i];
            const bsp::Surface& s = bsp.surfaces[i];
            const float brightness =
                colour.vertexScale * (m.shader && m.shader->vertexScale ? *m.shader->vertexScale : 1.0f);
            for (int k = 0; k < s.numVerts; ++k) {
                const size_t v = size_t(s.firstVert + k);
                const glm::vec3 c = glm::max(result.vertexLight[v] + m.ambient, lights.minVertexLight);
                const auto bytes = colour.toBytes(c, brightness);
                bsp::DrawVert& dv = bsp.drawVerts[v];
                std::memcpy(dv.color, bytes.data(), 3);
                if (dv.color[3] == 0) dv.color[3] = 255;
            }
        }
    }

    // -trisoup: brush faces written as triangle soups lit by their vertex colours, as q3map2 writes them
    // (the lightmap pages stay).
    if (settings.triangleSoup)
        for (bsp::Surface& s : bsp.surfaces)
            if (s.surfaceType == bsp::SurfacePlanar) {
                s.surfaceType = bsp::SurfaceTriangles;
                s.lightmapNum = -1;
            }

    // Light grid.
    if (result.hasGrid)
        bsp.lightGrid = encodeLightGrid(result.grid, colour, lights.ambient, lights.minGridLight);

    // Entities: lights go unless _keepLights; record who lit the map and how.
    std::vector<bsp::Entity> entities = scene.entities;
    if (!settings.keepLights)
        std::erase_if(entities, [](const bsp::Entity& e) { return e.classname().rfind("light", 0) == 0; });
    for (bsp::Entity& e : entities) {
        if (e.classname() != "worldspawn") continue;
        e.set("_q3light_version", Q3LIGHT_VERSION);
        e.set("_q3light_cmdline", settings.commandLine);
        // Engines with deluxe mapping (ioquake3) look for this key to pair the pages.
        if (deluxe) e.set("deluxeMapping", "1");
        if (result.hasGrid && result.gridDimensions.grown) {
            const glm::vec3 s = result.gridDimensions.size;
            // Whole units, as q3map2 stores the size it used.
            char text[64];
            std::snprintf(text, sizeof text, "%.0f %.0f %.0f", double(s.x), double(s.y), double(s.z));
            e.set("gridsize", text);
        }
        break;
    }
    bsp.entities = bsp::serializeEntities(entities);
    bsp.entities.push_back('\0');
    return summary;
}

std::vector<uint8_t> approximableSurfaces(const bsp::Bsp& bsp, const Scene& scene, const LightSet& lights,
                                          const LightmapLayout& layout, const LuxelLight& luxels,
                                          const std::vector<glm::vec3>& vertexLight, int approx,
                                          const ColourPipeline& colour) {
    std::vector<uint8_t> out(bsp.surfaces.size(), 0);
    if (approx <= 0) return out;
    const float tolerance = float(approx);
    for (size_t gi = 0; gi < layout.grids.size(); ++gi) {
        const LuxelGrid& g = layout.grids[gi];
        const bsp::Surface& s = bsp.surfaces[size_t(g.surface)];
        if (s.surfaceType != bsp::SurfacePlanar && s.surfaceType != bsp::SurfaceTriangles) continue;
        if (g.vertexLuxel.size() != size_t(s.numVerts) || s.numIndexes < 3) continue;
        const SurfaceMaterial& m = scene.materials[size_t(g.surface)];
        const float brightness = colour.lightmapBrightness * lightmapBrightness(m);
        auto bytesOf = [&](const glm::vec3& light) {
            const auto b = colour.toBytes(finalLuxelLight(light, lights, m), brightness);
            return glm::vec3(b[0], b[1], b[2]);
        };
        std::vector<glm::vec3> vertexBytes(size_t(s.numVerts));
        for (int k = 0; k < s.numVerts; ++k)
            vertexBytes[size_t(k)] = bytesOf(vertexLight[size_t(s.firstVert + k)]);
        bool matches = true;
        int covered = 0;
        for (int j = 0; j < g.height && matches; ++j)
            for (int i = 0; i < g.width && matches; ++i) {
                if (!g.mapped[g.index(i, j)]) continue;
                const glm::vec2 p{float(i), float(j)};
                // The triangle whose luxel-space projection holds the luxel centre (luxels off the surface,
                // only reached by filtering at its edge, are not compared).
                for (int t = 0; t + 2 < s.numIndexes; t += 3) {
                    const int* index = &bsp.drawIndexes[size_t(s.firstIndex + t)];
                    const glm::vec2 a = g.vertexLuxel[size_t(index[0])], b = g.vertexLuxel[size_t(index[1])],
                                    c = g.vertexLuxel[size_t(index[2])];
                    const float area = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
                    if (std::abs(area) < 1e-9f) continue;
                    const float wb = ((p.x - a.x) * (c.y - a.y) - (c.x - a.x) * (p.y - a.y)) / area;
                    const float wc = ((b.x - a.x) * (p.y - a.y) - (p.x - a.x) * (b.y - a.y)) / area;
                    const float wa = 1.0f - wb - wc;
                    constexpr float kInside = -1e-3f;
                    if (wa < kInside || wb < kInside || wc < kInside) continue;
                    const glm::vec3 interpolated = vertexBytes[size_t(index[0])] * wa +
                                                   vertexBytes[size_t(index[1])] * wb +
                                                   vertexBytes[size_t(index[2])] * wc;
                    const glm::vec3 luxel = bytesOf(luxels.perGrid[gi][g.index(i, j)]);
                    const glm::vec3 d = glm::abs(luxel - interpolated);
                    if (std::max({d.x, d.y, d.z}) > tolerance) matches = false;
                    ++covered;
                    break;
                }
            }
        if (matches && covered > 0) out[size_t(g.surface)] = 1;
    }
    return out;
}

void dropApproximatedGrids(const bsp::Bsp& bsp, std::span<const LightmapRequest> requests,
                           const std::vector<uint8_t>& approximated, LightingResult& result) {
    // A raw lightmap goes only when all its surfaces can go (q3map2 approximates whole raw lightmaps).
    std::vector<uint8_t> dropped(approximated.size(), 0);
    for (const RawLightmap& raw : result.layout.raws) {
        const bool all = std::all_of(raw.grids.begin(), raw.grids.end(), [&](int g) {
            const int surface = result.layout.grids[size_t(g)].surface;
            return size_t(surface) < approximated.size() && approximated[size_t(surface)];
        });
        if (all)
            for (int g : raw.grids)
                dropped[size_t(result.layout.grids[size_t(g)].surface)] = 1;
    }
    std::vector<LightmapRequest> kept;
    std::vector<size_t> oldGrid;
    for (size_t n = 0; n < requests.size(); ++n) {
        const int surface = requests[n].surface;
        if (size_t(surface) < dropped.size() && dropped[size_t(surface)]) continue;
        kept.push_back(requests[n]);
        oldGrid.push_back(n);
    }
    result.vertexLitByApprox = dropped;
    if (kept.size() == requests.size()) return;
    LightmapLayout layout = allocateLightmaps(bsp, kept, result.layout.pageSize, result.layout.sizeLimit);
    LuxelLight luxels;
    std::vector<std::vector<glm::vec3>> deluxe;
    for (size_t n = 0; n < kept.size(); ++n) {
        const LuxelGrid& before = result.layout.grids[oldGrid[n]];
        const LuxelGrid& after = layout.grids[n];
        if (before.width != after.width || before.height != after.height || before.surface != after.surface)
            throw std::logic_error("-approx: re-packing changed the grid of surface " +
                                   std::to_string(after.surface));
        luxels.perGrid.push_back(std::move(result.luxels.perGrid[oldGrid[n]]));
        if (!result.deluxe.empty()) deluxe.push_back(std::move(result.deluxe[oldGrid[n]]));
    }
    result.layout = std::move(layout);
    result.luxels = std::move(luxels);
    result.deluxe = std::move(deluxe);
}

} // namespace q3l
