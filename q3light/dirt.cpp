#include "q3light/dirt.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include <glm/geometric.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "bsp/vec_math.h"
#include "q3light/direct.h"
#include "q3light/sampling.h"

namespace q3l {

namespace {

constexpr float kConeHalfAngle = 88.0f * bsp::kPi / 180.0f; // radians
constexpr int kAzimuthSteps = 16;
constexpr int kOrderedRings = 3;
constexpr int kJitteredRings = 4;

bool skipsDirt(const SurfaceMaterial& m) {
    return m.shader && m.shader->noDirty;
}

glm::vec3 coneDirection(float elevation, float azimuth) {
    const float s = std::sin(elevation);
    return glm::vec3(s * std::cos(azimuth), s * std::sin(azimuth), std::cos(elevation));
}

// q3map2's filter of a raw lightmap's dirt, in place in scan order (so each luxel reads the filtered values
// of the luxels before it): a lit luxel becomes the mean of itself and those of its 8 neighbours that have
// a sample (`open`) and some light left (factor > 0).
void filterFactors(const LuxelGrid& g, const std::vector<uint8_t>& open, std::vector<float>& factors) {
    for (int j = 0; j < g.height; ++j)
        for (int i = 0; i < g.width; ++i) {
            if (!g.lit(i, j)) continue;
            float sum = factors[g.index(i, j)];
            int n = 1;
            for (int b = -1; b <= 1; ++b)
                for (int a = -1; a <= 1; ++a) {
                    const int x = i + a, y = j + b;
                    if ((a == 0 && b == 0) || x < 0 || y < 0 || x >= g.width || y >= g.height) continue;
                    const size_t k = g.index(x, y);
                    if (!open[k] || factors[k] <= 0.0f) continue;
                    sum += factors[k];
                    ++n;
                }
            factors[g.index(i, j)] = sum / float(n);
        }
}

} // namespace

DirtSettings dirtSettings(const LightOptions& options) {
    DirtSettings s;
    s.mode = options.dirtMode;
    s.depth = options.dirtDepth;
    s.scale = options.dirtScale;
    s.gain = options.dirtGain;
    return s;
}

std::vector<glm::vec3> dirtDirections(int mode, uint32_t seed) {
    std::vector<glm::vec3> out;
    if (mode == 0) {
        out.reserve(1 + kOrderedRings * kAzimuthSteps);
        out.push_back(glm::vec3(0.0f, 0.0f, 1.0f));
        for (int ring = 0; ring < kOrderedRings; ++ring)
            for (int step = 0; step < kAzimuthSteps; ++step)
                out.push_back(coneDirection(kConeHalfAngle * (float(ring) + 0.5f) / float(kOrderedRings),
                                            2.0f * bsp::kPi * float(step) / float(kAzimuthSteps)));
        return out;
    }
    out.reserve(kJitteredRings * kAzimuthSteps);
    uint32_t state = sampling::mix32(seed ^ 0x9e3779b9u);
    for (int ring = 0; ring < kJitteredRings; ++ring)
        for (int step = 0; step < kAzimuthSteps; ++step) {
            state = sampling::mix32(state + 0x632be5abu);
            const float u = sampling::unitFloat(state);
            state = sampling::mix32(state + 0x632be5abu);
            const float v = sampling::unitFloat(state);
            out.push_back(coneDirection(kConeHalfAngle * (float(ring) + u) / float(kJitteredRings),
                                        2.0f * bsp::kPi * (float(step) + v) / float(kAzimuthSteps)));
        }
    return out;
}

float dirtOcclusion(const RayTracer& tracer, const SampleSpace& space, const glm::vec3& point,
                    const glm::vec3& normal, const std::vector<glm::vec3>& directions, float depth,
                    float inhibitRadius) {
    if (directions.empty() || depth <= 0.0f) return 0.0f;
    glm::vec3 t, b;
    sampling::upVectorFrame(normal, t, b);
    float sum = 0.0f;
    for (const glm::vec3& d : directions) {
        const glm::vec3 world = t * d.x + b * d.y + normal * d.z;
        const float solid = space.solidEntry(point, point + world * depth);
        if (solid >= 0.0f) {
            sum += 1.0f - std::min(solid, depth) / depth;
            continue;
        }
        if (inhibitRadius >= depth) continue;
        const RayHit hit = tracer.intersect(point + world * inhibitRadius, world, depth - inhibitRadius);
        if (!hit.hit || hit.sky || inhibitRadius + hit.t >= depth) continue;
        sum += 1.0f - (inhibitRadius + hit.t) / depth;
    }
    return sum / float(directions.size());
}

float dirtFactor(float occlusion, const DirtSettings& settings) {
    const float o = std::clamp(occlusion, 0.0f, 1.0f);
    const float amount = std::clamp(settings.scale * std::pow(o, settings.gain), 0.0f, 1.0f);
    return 1.0f - amount;
}

DirtMaps computeLuxelDirt(const DirectLighting& lighting, const LightmapLayout& layout,
                          const DirtSettings& settings) {
    const Scene& scene = lighting.scene();
    DirtMaps out;
    out.grids.resize(layout.grids.size());
    std::atomic<uint64_t> rays{0};
    const std::vector<glm::vec3> ordered = dirtDirections(0, 0);
    const SampleSpace space(*scene.bsp);
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, layout.grids.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
            uint64_t traced = 0;
            std::vector<uint8_t> open;
            for (size_t gi = r.begin(); gi != r.end(); ++gi) {
                const LuxelGrid& g = layout.grids[gi];
                std::vector<float>& factors = out.grids[gi];
                factors.assign(size_t(g.width) * size_t(g.height), 1.0f);
                if (skipsDirt(scene.materials[size_t(g.surface)])) continue;
                open.assign(factors.size(), 0);
                const std::vector<int>& clusters = lighting.surfaceClusters(g.surface);
                for (int j = 0; j < g.height; ++j)
                    for (int i = 0; i < g.width; ++i) {
                        if (!g.lit(i, j)) continue;
                        const size_t k = g.index(i, j);
                        // At the luxel's sample, where its light is gathered; none (in solid): no light left.
                        const glm::vec3 n = g.normal[k];
                        const auto sample = luxelSample(scene, lighting.tracer(), g, clusters, i, j);
                        factors[k] = 0.0f;
                        if (!sample) continue;
                        open[k] = 1;
                        const uint32_t seed =
                            sampling::mix32(uint32_t(g.surface) * 0x01000193u) ^ uint32_t(k);
                        const std::vector<glm::vec3> jittered = settings.mode == 0
                                                                    ? std::vector<glm::vec3>()
                                                                    : dirtDirections(settings.mode, seed);
                        const std::vector<glm::vec3>& directions = settings.mode == 0 ? ordered : jittered;
                        traced += directions.size();
                        factors[k] = dirtFactor(dirtOcclusion(lighting.tracer(), space, sample->position, n,
                                                              directions, settings.depth),
                                                settings);
                    }
                filterFactors(g, open, factors);
            }
            rays += traced;
        });
    out.rays = rays.load();
    return out;
}

} // namespace q3l
