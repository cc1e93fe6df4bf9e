#include "q3light/floodlight.h"
#include "q3light/colour.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>
#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "q3light/direct.h"
#include "q3light/vertexlight.h"

namespace q3l {

namespace {

constexpr int kAzimuths = 16, kElevations = 4;
constexpr float kConeDegrees = 88.0f;
// q3map2's floodlight traces ignore surfaces this near their start, map units (DEFAULT_INHIBIT_RADIUS).
constexpr float kInhibitRadius = 1.5f;

// q3map2's floodlight directions in the frame (right, up, normal): azimuth outermost.
std::array<glm::vec3, kAzimuths * kElevations> floodDirections() {
    std::array<glm::vec3, kAzimuths * kElevations> out{};
    const float azimuthStep = glm::radians(360.0f / kAzimuths);
    const float elevationStep = glm::radians(kConeDegrees / kElevations);
    for (int i = 0; i < kAzimuths; ++i)
        for (int j = 0; j < kElevations; ++j) {
            const float azimuth = azimuthStep * float(i), elevation = elevationStep * (float(j) + 0.5f);
            out[size_t(i * kElevations + j)] =
                glm::vec3(std::sin(elevation) * std::cos(azimuth), std::sin(elevation) * std::sin(azimuth),
                          std::cos(elevation));
        }
    return out;
}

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
    glm::vec3 color(v[0], v[1], v[2]);
    // -sRGBcolor: decoded as q3map2 decodes it, the key's values as written, the default as 0..1.
    if (srgbModes(options).colours) color = linearFromSrgb(fromWorldspawn ? color : color / 255.0f);
    s.color = normalizedColor(color);
    s.distance = v[3];
    s.intensity = v[4];
    s.lowQuality = options.lowQuality;
    return s;
}

float floodlightVisibility(const RayTracer& tracer, const SampleSpace& space, const glm::vec3& point,
                           const glm::vec3& normal, const FloodlightSettings& settings, bool throughSolid) {
    static const auto directions = floodDirections();
    // q3map2's frame: about the z axis for a floor or ceiling, else right = n × z, up = right × n.
    glm::vec3 right, up;
    if (normal.x == 0.0f && normal.y == 0.0f && std::abs(normal.z) == 1.0f) {
        right = glm::vec3(normal.z > 0.0f ? 1.0f : -1.0f, 0.0f, 0.0f);
        up = glm::vec3(0.0f, 1.0f, 0.0f);
    } else {
        right = glm::normalize(glm::cross(normal, glm::vec3(0.0f, 0.0f, 1.0f)));
        up = glm::normalize(glm::cross(right, normal));
    }
    const float distance = settings.distance;
    float open = 0.0f;
    int rays = 0;
    for (size_t k = 0; k < directions.size(); ++k) {
        // -lowquality: one elevation per azimuth, cycling through the four.
        if (settings.lowQuality && int(k) % kElevations != int(k) / kElevations % kElevations) continue;
        const glm::vec3& v = directions[k];
        const glm::vec3 d = right * v.x + up * v.y + normal * v.z;
        ++rays;
        // As q3map2's traces (TraceLine): one that enters solid space stops there, before any surface is
        // tested; else the first opaque surface past the inhibit radius stops it, and a sky one lets it go.
        // A grid trace that enters solid space tests only the surfaces before it, and is open if none stops
        // it.
        const float solid = space.solidEntry(point, point + d * distance);
        if (solid >= 0.0f && !throughSolid) {
            open += std::min(1.0f, solid / distance);
            continue;
        }
        const float reach = solid >= 0.0f ? solid : distance;
        const RayHit hit = tracer.intersect(point + d * kInhibitRadius, d, distance - kInhibitRadius);
        const float t =
            hit.hit && !hit.sky && kInhibitRadius + hit.t <= reach ? kInhibitRadius + hit.t : distance;
        open += std::min(1.0f, t / distance);
    }
    return open / float(rays);
}

GridFloodlight gridFloodlight(const RayTracer& tracer, const SampleSpace& space, const glm::vec3& point,
                              const FloodlightSettings& settings) {
    constexpr float kAmbientShare = 0.25f;
    const float f = floodlightVisibility(tracer, space, point, glm::vec3(0.0f, 0.0f, 1.0f), settings, true) +
                    floodlightVisibility(tracer, space, point, glm::vec3(0.0f, 0.0f, -1.0f), settings, true);
    const glm::vec3 light = settings.color * settings.intensity * f;
    return {light * (1.0f - kAmbientShare), light * kAmbientShare};
}

void addLuxelFloodlight(const DirectLighting& lighting, const LightmapLayout& layout,
                        const FloodlightSettings& settings, std::vector<std::vector<glm::vec3>>& luxels) {
    const Scene& scene = lighting.scene();
    const glm::vec3 light = settings.color * settings.intensity;
    const SampleSpace space(*scene.bsp);
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, layout.grids.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
            std::vector<float> f;
            std::vector<uint8_t> sampled, unsampled;
            for (size_t gi = r.begin(); gi != r.end(); ++gi) {
                const LuxelGrid& g = layout.grids[gi];
                const std::vector<int>& clusters = lighting.surfaceClusters(g.surface);
                f.assign(g.mapped.size(), 0.0f);
                sampled.assign(g.mapped.size(), 0);
                // At each luxel's sample, where its direct light is gathered (q3map2's luxel origin).
                for (int j = 0; j < g.height; ++j)
                    for (int i = 0; i < g.width; ++i) {
                        if (!g.lit(i, j)) continue;
                        const size_t k = g.index(i, j);
                        const auto sample = luxelSample(scene, lighting.tracer(), g, clusters, i, j);
                        if (!sample) continue;
                        f[k] = floodlightVisibility(lighting.tracer(), space, sample->position, g.normal[k],
                                                    settings);
                        sampled[k] = 1;
                    }
                // A luxel without a sample (in solid) takes its sampled neighbours' mean, as q3map2 fills it
                // after its floodlight pass.
                unsampled.assign(g.mapped.size(), 0);
                for (int j = 0; j < g.height; ++j)
                    for (int i = 0; i < g.width; ++i)
                        unsampled[g.index(i, j)] = g.lit(i, j) && !sampled[g.index(i, j)];
                fillOccluded(g, unsampled, sampled, false, f);
                for (size_t k = 0; k < f.size(); ++k)
                    luxels[gi][k] += light * f[k];
            }
        });
}

void addVertexFloodlight(const Scene& scene, const RayTracer& tracer, const FloodlightSettings& settings,
                         std::vector<glm::vec3>& vertexLight) {
    const glm::vec3 light = settings.color * settings.intensity;
    const SampleSpace space(*scene.bsp);
    forEachVertexSample(
        scene, [&](size_t si) { return isVertexLit(scene, si); },
        [&](size_t v, const glm::vec3& p, const glm::vec3& n) {
            vertexLight[v] += light * floodlightVisibility(tracer, space, p, n, settings);
        });
}

} // namespace q3l
