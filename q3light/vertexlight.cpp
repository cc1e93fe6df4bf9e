#include "q3light/vertexlight.h"

#include <algorithm>
#include <cmath>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace q3l {

glm::vec3 sampleLuxels(const LuxelGrid& g, const std::vector<glm::vec3>& light, float u, float v) {
    u = std::clamp(u, 0.0f, float(g.width - 1));
    v = std::clamp(v, 0.0f, float(g.height - 1));
    const int i0 = std::min(int(u), g.width - 1), j0 = std::min(int(v), g.height - 1);
    const int i1 = std::min(i0 + 1, g.width - 1), j1 = std::min(j0 + 1, g.height - 1);
    const float fu = u - float(i0), fv = v - float(j0);
    return glm::mix(glm::mix(light[g.index(i0, j0)], light[g.index(i1, j0)], fu),
                    glm::mix(light[g.index(i0, j1)], light[g.index(i1, j1)], fu), fv);
}

std::vector<glm::vec3> computeVertexLight(const DirectLighting& lighting, const LightmapLayout& layout,
                                          const LuxelLight& luxels, DirectStats& stats) {
    const Scene& scene = lighting.scene();
    const bsp::Bsp& bsp = *scene.bsp;
    std::vector<glm::vec3> out(bsp.drawVerts.size(), glm::vec3(0.0f));
    for (size_t gi = 0; gi < layout.grids.size(); ++gi) {
        const LuxelGrid& g = layout.grids[gi];
        const bsp::Surface& s = bsp.surfaces[size_t(g.surface)];
        for (int k = 0; k < s.numVerts && size_t(k) < g.vertexLuxel.size(); ++k)
            out[size_t(s.firstVert + k)] = sampleLuxels(g, luxels.grids[gi], g.vertexLuxel[size_t(k)].x,
                                                        g.vertexLuxel[size_t(k)].y);
    }
    std::vector<size_t> vertexLit;
    for (size_t i = 0; i < bsp.surfaces.size(); ++i)
        if (scene.materials[i].mode == LightingMode::Vertex) vertexLit.push_back(i);
    std::vector<DirectStats> perSurface(vertexLit.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, vertexLit.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t n = r.begin(); n != r.end(); ++n) {
            const size_t i = vertexLit[n];
            const bsp::Surface& s = bsp.surfaces[i];
            glm::vec3 mins(1e30f), maxs(-1e30f);
            for (int k = 0; k < s.numVerts; ++k) {
                const float* p = bsp.drawVerts[size_t(s.firstVert + k)].xyz;
                mins = glm::min(mins, glm::vec3(p[0], p[1], p[2]));
                maxs = glm::max(maxs, glm::vec3(p[0], p[1], p[2]));
            }
            mins -= glm::vec3(8.0f);
            maxs += glm::vec3(8.0f);
            const LightCandidates candidates = lighting.candidates(mins, maxs, lighting.surfaceClusters(int(i)),
                                                                   nullptr, 0.0f, perSurface[n]);
            for (int k = 0; k < s.numVerts; ++k) {
                const bsp::DrawVert& v = bsp.drawVerts[size_t(s.firstVert + k)];
                glm::vec3 normal(v.normal[0], v.normal[1], v.normal[2]);
                const float len = glm::length(normal);
                normal = len > 0.0f ? normal / len : glm::vec3(0.0f, 0.0f, 1.0f);
                const glm::vec3 p = liftSamplePoint(scene, glm::vec3(v.xyz[0], v.xyz[1], v.xyz[2]), normal);
                out[size_t(s.firstVert + k)] = lighting.lightAt(p, normal, candidates,
                                                                scene.materials[i].receiveShadows, perSurface[n]);
            }
        }
    });
    for (const DirectStats& s : perSurface)
        stats.add(s);
    return out;
}

} // namespace q3l
