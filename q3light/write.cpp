#include "q3light/write.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "bsp/entities.h"
#include "q3light/deluxe.h"
#include "q3light/external_lightmaps.h"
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
    return c;
}

OutputSettings outputSettings(const LightOptions& options) {
    OutputSettings s;
    s.colour = colourPipeline(options);
    s.external = externalLightmaps(options);
    s.outputPath = options.outputPath;
    s.lightmapDir = options.lightmapDir;
    s.vertexColours = !options.noVertex;
    s.keepLights = options.keepLights;
    s.commandLine = options.commandLine;
    s.backup = !options.noBackup;
    return s;
}

void dilateUnmapped(const LuxelGrid& g, std::vector<glm::vec3>& light) {
    std::vector<uint8_t> known(g.mapped.begin(), g.mapped.end());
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
                        if (x < 0 || y < 0 || x >= g.width || y >= g.height || !known[g.index(x, y)]) continue;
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

} // namespace

StoreSummary storeLighting(bsp::Bsp& bsp, const Scene& scene, const LightSet& lights,
                           const LightingResult& result, const OutputSettings& settings) {
    const ColourPipeline& colour = settings.colour;
    const LightmapLayout& layout = result.layout;
    const int side = layout.pageSize;
    const bool deluxe = !result.deluxe.empty();
    StoreSummary summary;
    summary.pageSize = side;
    summary.lightmapPages = layout.numPages;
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
    applyLightmapLayout(bsp, layout);

    // Lightmap pages (RGB, rows top to bottom), in lump order: with -deluxe each light page is followed by
    // its direction page. Direction texels no luxel fills hold +z.
    const int pagesPerLightmap = deluxe ? 2 : 1;
    const size_t pageBytes = size_t(side) * size_t(side) * 3;
    std::vector<std::vector<uint8_t>> pages(size_t(layout.numPages) * size_t(pagesPerLightmap));
    for (size_t n = 0; n < pages.size(); ++n) {
        pages[n].assign(pageBytes, 0);
        if (deluxe && n % 2 == 1) {
            const auto up = encodeDirection(glm::vec3(0.0f, 0.0f, 1.0f));
            for (size_t t = 0; t < pageBytes; t += 3)
                std::memcpy(&pages[n][t], up.data(), 3);
        }
    }
    for (size_t gi = 0; gi < layout.grids.size(); ++gi) {
        const LuxelGrid& g = layout.grids[gi];
        const SurfaceMaterial& m = scene.materials[size_t(g.surface)];
        std::vector<glm::vec3> light = result.luxels.grids[gi];
        for (glm::vec3& c : light)
            c = finalLuxelLight(c, lights, m);
        dilateUnmapped(g, light);
        const float brightness = colour.lightmapBrightness * lightmapBrightness(m);
        uint8_t* page = pages[size_t(g.page) * size_t(pagesPerLightmap)].data();
        for (int j = 0; j < g.height; ++j)
            for (int i = 0; i < g.width; ++i) {
                const auto bytes = colour.toBytes(light[g.index(i, j)], brightness);
                uint8_t* texel = page + (size_t(g.y + j) * size_t(side) + size_t(g.x + i)) * 3;
                std::memcpy(texel, bytes.data(), 3);
            }
        if (!deluxe) continue;
        std::vector<glm::vec3> directions = result.deluxe[gi];
        dilateUnmapped(g, directions);
        uint8_t* directionPage = pages[size_t(g.page) * 2 + 1].data();
        for (int j = 0; j < g.height; ++j)
            for (int i = 0; i < g.width; ++i) {
                glm::vec3 d = directions[g.index(i, j)];
                const float length = glm::length(d);
                d = length > 1e-6f ? d / length : glm::vec3(0.0f, 0.0f, 1.0f);
                const auto bytes = encodeDirection(d);
                uint8_t* texel = directionPage + (size_t(g.y + j) * size_t(side) + size_t(g.x + i)) * 3;
                std::memcpy(texel, bytes.data(), 3);
            }
    }
    if (deluxe)
        for (const LuxelGrid& g : layout.grids)
            bsp.surfaces[size_t(g.surface)].lightmapNum = g.page * 2;

    if (summary.external) {
        std::vector<int> lightPageOfSurface(bsp.surfaces.size(), -1);
        for (const LuxelGrid& g : layout.grids)
            lightPageOfSurface[size_t(g.surface)] = g.page * pagesPerLightmap;
        const ExternalLightmapStats external =
            storeExternalLightmaps(bsp, scene, side, pages, lightPageOfSurface,
                                   externalLightmapPaths(settings.outputPath, settings.lightmapDir));
        summary.externalImages = external.images;
        summary.externalShaders = external.shaders;
    } else {
        bsp.lightmaps.clear();
        bsp.lightmaps.reserve(pages.size() * pageBytes);
        for (const std::vector<uint8_t>& page : pages)
            bsp.lightmaps.insert(bsp.lightmaps.end(), page.begin(), page.end());
    }

    // Vertex colours, on every surface but flares and q3map_noVertexLight shaders, drawn or not (q3map2's
    // StoreSurfaceLightmaps): the surface's own ambient (its .srf ambientColor, which the BSP stage sets
    // from its entity's _ambient; worldspawn _ambient alone reaches only the grid), raised per channel to
    // _minvertexlight, scaled by q3map_vertexScale.
    if (settings.vertexColours) {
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
                    const glm::vec3 luxel = bytesOf(luxels.grids[gi][g.index(i, j)]);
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
    std::vector<LightmapRequest> kept;
    std::vector<size_t> oldGrid;
    for (size_t n = 0; n < requests.size(); ++n) {
        const int surface = requests[n].surface;
        if (size_t(surface) < approximated.size() && approximated[size_t(surface)]) continue;
        kept.push_back(requests[n]);
        oldGrid.push_back(n);
    }
    result.vertexLitByApprox = approximated;
    if (kept.size() == requests.size()) return;
    LightmapLayout layout = allocateLightmaps(bsp, kept, result.layout.pageSize);
    LuxelLight luxels;
    std::vector<std::vector<glm::vec3>> deluxe;
    for (size_t n = 0; n < kept.size(); ++n) {
        const LuxelGrid& before = result.layout.grids[oldGrid[n]];
        const LuxelGrid& after = layout.grids[n];
        if (before.width != after.width || before.height != after.height || before.surface != after.surface)
            throw std::logic_error("-approx: re-packing changed the grid of surface " +
                                   std::to_string(after.surface));
        luxels.grids.push_back(std::move(result.luxels.grids[oldGrid[n]]));
        if (!result.deluxe.empty()) deluxe.push_back(std::move(result.deluxe[oldGrid[n]]));
    }
    result.layout = std::move(layout);
    result.luxels = std::move(luxels);
    result.deluxe = std::move(deluxe);
}

} // namespace q3l
