#include "lighting_diff.h"

#include <algorithm>
#include <cmath>

#include <glm/common.hpp>

namespace q3view {

namespace {

constexpr glm::vec3 kNotComparable{0.5f, 0.5f, 0.5f};

glm::vec3 lightmapTexel(const bsp::Bsp& map, int page, int x, int y) {
    x = std::clamp(x, 0, bsp::kLightmapSize - 1);
    y = std::clamp(y, 0, bsp::kLightmapSize - 1);
    const uint8_t* texel =
        &map.lightmaps[size_t(page) * bsp::kLightmapBytes + (size_t(y) * bsp::kLightmapSize + size_t(x)) * 3];
    return {texel[0], texel[1], texel[2]};
}

} // namespace

glm::vec3 bakedLightAtVertex(const bsp::Bsp& map, int surface, int vertex) {
    const bsp::Surface& record = map.surfaces[size_t(surface)];
    const bsp::DrawVert& drawVert = map.drawVerts[size_t(record.firstVert + vertex)];
    if (record.lightmapNum < 0 || record.lightmapNum >= map.numLightmaps())
        return {drawVert.color[0], drawVert.color[1], drawVert.color[2]};
    // Texel centres at (i + 0.5) / size, as GL's linear filter samples them.
    const float x = drawVert.lightmap[0] * bsp::kLightmapSize - 0.5f;
    const float y = drawVert.lightmap[1] * bsp::kLightmapSize - 0.5f;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const float fx = x - float(x0), fy = y - float(y0);
    const int page = record.lightmapNum;
    const glm::vec3 top =
        glm::mix(lightmapTexel(map, page, x0, y0), lightmapTexel(map, page, x0 + 1, y0), fx);
    const glm::vec3 bottom =
        glm::mix(lightmapTexel(map, page, x0, y0 + 1), lightmapTexel(map, page, x0 + 1, y0 + 1), fx);
    return glm::mix(top, bottom, fy);
}

std::vector<SurfaceDifference> surfaceLightingDifference(const bsp::Bsp& a, const bsp::Bsp& b) {
    std::vector<SurfaceDifference> differences(a.surfaces.size());
    for (size_t i = 0; i < a.surfaces.size(); ++i) {
        SurfaceDifference& difference = differences[i];
        difference.surface = int(i);
        if (i >= b.surfaces.size()) continue;
        const bsp::Surface& surfaceA = a.surfaces[i];
        const bsp::Surface& surfaceB = b.surfaces[i];
        if (surfaceA.surfaceType != surfaceB.surfaceType || surfaceA.numVerts != surfaceB.numVerts ||
            surfaceA.numVerts <= 0)
            continue;
        if (size_t(surfaceA.firstVert) + size_t(surfaceA.numVerts) > a.drawVerts.size() ||
            size_t(surfaceB.firstVert) + size_t(surfaceB.numVerts) > b.drawVerts.size())
            continue;
        double sum = 0.0;
        for (int vertex = 0; vertex < surfaceA.numVerts; ++vertex) {
            const glm::vec3 delta =
                glm::abs(bakedLightAtVertex(a, int(i), vertex) - bakedLightAtVertex(b, int(i), vertex));
            sum += double(delta.r + delta.g + delta.b) / 3.0;
        }
        difference.comparable = true;
        difference.meanAbsolute = float(sum / surfaceA.numVerts);
    }
    return differences;
}

glm::vec3 heatColor(float t) {
    constexpr glm::vec3 kStops[] = {
        {0.0f, 0.0f, 1.0f}, {0.0f, 1.0f, 1.0f}, {0.0f, 1.0f, 0.0f}, {1.0f, 1.0f, 0.0f}, {1.0f, 0.0f, 0.0f}};
    constexpr int kSegments = int(std::size(kStops)) - 1;
    const float scaled = std::clamp(t, 0.0f, 1.0f) * float(kSegments);
    const int segment = std::min(int(scaled), kSegments - 1);
    return glm::mix(kStops[segment], kStops[segment + 1], scaled - float(segment));
}

void applyHeatColors(Scene& scene, const std::vector<SurfaceDifference>& differences, float fullScale) {
    const float scale = fullScale > 0.0f ? fullScale : 1.0f;
    for (const SurfaceSpan& span : scene.surfaces) {
        glm::vec3 color = kNotComparable;
        if (span.surface >= 0 && size_t(span.surface) < differences.size() &&
            differences[size_t(span.surface)].comparable)
            color = heatColor(differences[size_t(span.surface)].meanAbsolute / scale);
        for (uint32_t v = span.firstVertex; v < span.firstVertex + span.vertexCount; ++v)
            scene.vertices[v].heat = color;
    }
}

} // namespace q3view
