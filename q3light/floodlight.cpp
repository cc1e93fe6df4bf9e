#include "q3light/floodlight.h"

#include <algorithm>
#include <cmath>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "q3light/direct.h"
#include "q3light/sampling.h"

namespace q3l {

namespace {

constexpr int kStrata = 8; // 8 × 8 rays

glm::vec3 normalizedColor(glm::vec3 c) {
    const float largest = std::max({c.x, c.y, c.z});
    return largest > 0.0f ? c / largest : glm::vec3(1.0f);
}

} // namespace

std::optional<FloodlightSettings> floodlightSettings(const LightOptions& options) {
    const std::array<float, 5>& v = options.floodlightParameters.value();
    const bool fromWorldspawn = options.floodlightParameters.source() == settings::Source::Worldspawn;
    if (!options.floodlight && !fromWorldspawn) return std::nullopt;
    FloodlightSettings s;
    s.color = normalizedColor(glm::vec3(v[0], v[1], v[2]));
    s.distance = v[3];
    s.intensity = v[4];
    return s;
}

float floodlightVisibility(const RayTracer& tracer, const glm::vec3& point, const glm::vec3& normal,
                           float distance, uint32_t seed) {
    uint32_t state = sampling::mix32(seed ^ 0x85ebca6bu);
    float open = 0.0f;
    for (int row = 0; row < kStrata; ++row)
        for (int column = 0; column < kStrata; ++column) {
            state = sampling::mix32(state + 0x632be5abu);
            const float u1 = (float(row) + sampling::unitFloat(state)) / float(kStrata);
            state = sampling::mix32(state + 0x632be5abu);
            const float u2 = (float(column) + sampling::unitFloat(state)) / float(kStrata);
            const glm::vec3 d = sampling::cosineDirection(normal, {u1, u2});
            const RayHit hit = tracer.intersect(point, d, distance);
            if (!hit.hit || hit.sky || hit.t >= distance)
                open += 1.0f;
            else
                open += hit.t / distance;
        }
    return open / float(kStrata * kStrata);
}

void addLuxelFloodlight(const Scene& scene, const RayTracer& tracer, const LightmapLayout& layout,
                        const FloodlightSettings& settings, std::vector<std::vector<glm::vec3>>& luxels) {
    const glm::vec3 light = settings.color * settings.intensity;
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, layout.grids.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t gi = r.begin(); gi != r.end(); ++gi) {
                const LuxelGrid& g = layout.grids[gi];
                for (size_t k = 0; k < g.mapped.size(); ++k) {
                    const int i = int(k % size_t(g.width)), j = int(k / size_t(g.width));
                    const bool ring = g.ring(i, j);
                    if (!g.mapped[k] && !ring) continue;
                    const glm::vec3 p = liftSamplePoint(
                        scene, ring ? g.latticeCentre(i, j) : g.samplePosition[k], g.normal[k]);
                    const uint32_t seed = sampling::mix32(uint32_t(g.surface) * 0x27d4eb2du) ^ uint32_t(k);
                    luxels[gi][k] +=
                        light * floodlightVisibility(tracer, p, g.normal[k], settings.distance, seed);
                }
            }
        });
}

void addVertexFloodlight(const Scene& scene, const RayTracer& tracer, const FloodlightSettings& settings,
                         std::vector<glm::vec3>& vertexLight) {
    const glm::vec3 light = settings.color * settings.intensity;
    forEachVertexSample(
        scene, [&](size_t si) { return scene.materials[si].mode == LightingMode::Vertex; },
        [&](size_t v, const glm::vec3& p, const glm::vec3& n) {
            vertexLight[v] +=
                light * floodlightVisibility(tracer, p, n, settings.distance, sampling::mix32(uint32_t(v)));
        });
}

} // namespace q3l
