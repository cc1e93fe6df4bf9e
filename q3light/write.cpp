#include "q3light/write.h"

#include <algorithm>
#include <cstring>

#include <glm/common.hpp>

#include "bsp/entities.h"

namespace q3l {

ColourPipeline colourPipeline(const LightOptions& options) {
    return ColourPipeline{options.gamma, options.exposure, options.compensate};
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

void storeLighting(bsp::Bsp& bsp, const Scene& scene, const LightSet& lights, const LightingResult& result,
                   const LightOptions& options) {
    const ColourPipeline colour = colourPipeline(options);
    const LightmapLayout& layout = result.layout;

    // Surfaces not in the layout: vertex lit, or no light at all. Old lightmap references are dropped.
    for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
        bsp::Surface& s = bsp.surfaces[i];
        if (scene.materials[i].mode == LightingMode::Vertex) {
            s.lightmapNum = bsp::kLightmapByVertex;
        } else if (s.lightmapNum >= 0) {
            s.lightmapNum = bsp::kLightmapNone;
        }
        if (s.lightmapNum < 0) s.lightmapX = s.lightmapY = s.lightmapWidth = s.lightmapHeight = 0;
    }
    applyLightmapLayout(bsp, layout);

    // Lightmap pages.
    bsp.lightmaps.assign(size_t(layout.numPages) * bsp::kLightmapBytes, 0);
    for (size_t gi = 0; gi < layout.grids.size(); ++gi) {
        const LuxelGrid& g = layout.grids[gi];
        const SurfaceMaterial& m = scene.materials[size_t(g.surface)];
        std::vector<glm::vec3> light = result.luxels.grids[gi];
        for (glm::vec3& c : light)
            c = glm::max(c + lights.ambient + m.ambient, lights.minLight);
        dilateUnmapped(g, light);
        const float brightness = m.shader && m.shader->lightmapBrightness ? *m.shader->lightmapBrightness : 1.0f;
        uint8_t* page = bsp.lightmaps.data() + size_t(g.page) * bsp::kLightmapBytes;
        for (int j = 0; j < g.height; ++j)
            for (int i = 0; i < g.width; ++i) {
                const auto bytes = colour.toBytes(light[g.index(i, j)], brightness);
                uint8_t* texel = page + (size_t(g.y + j) * bsp::kLightmapSize + size_t(g.x + i)) * 3;
                std::memcpy(texel, bytes.data(), 3);
            }
    }

    // Vertex colours.
    if (!options.noVertex) {
        for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
            const SurfaceMaterial& m = scene.materials[i];
            if (m.mode == LightingMode::None) continue;
            const bsp::Surface& s = bsp.surfaces[i];
            const float brightness = m.shader && m.shader->vertexScale ? *m.shader->vertexScale : 1.0f;
            for (int k = 0; k < s.numVerts; ++k) {
                const size_t v = size_t(s.firstVert + k);
                const glm::vec3 c = glm::max(result.vertexLight[v] + lights.ambient + m.ambient,
                                             glm::max(lights.minVertexLight, lights.minLight));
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
    bool keepLights = options.keepLights;
    for (const bsp::Entity& e : entities)
        if (e.classname() == "worldspawn" && e.getInt("_keepLights").value_or(0) != 0) keepLights = true;
    if (!keepLights)
        std::erase_if(entities, [](const bsp::Entity& e) { return e.classname().rfind("light", 0) == 0; });
    for (bsp::Entity& e : entities) {
        if (e.classname() != "worldspawn") continue;
        e.set("_q3light_version", Q3LIGHT_VERSION);
        e.set("_q3light_cmdline", options.commandLine);
        if (result.hasGrid && result.gridDimensions.grown) {
            const glm::vec3 s = result.gridDimensions.size;
            e.set("gridsize", std::to_string(s.x) + " " + std::to_string(s.y) + " " + std::to_string(s.z));
        }
        break;
    }
    bsp.entities = bsp::serializeEntities(entities);
    bsp.entities.push_back('\0');
}

} // namespace q3l
