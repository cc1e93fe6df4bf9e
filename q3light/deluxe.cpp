#include "q3light/deluxe.h"

#include <algorithm>
#include <cmath>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "q3light/sampling.h"

namespace q3l {

namespace {

glm::vec3 position(const bsp::DrawVert& v) {
    return glm::vec3(v.xyz[0], v.xyz[1], v.xyz[2]);
}

void addTriangleAxes(const bsp::DrawVert& a, const bsp::DrawVert& b, const bsp::DrawVert& c, glm::vec3& sAxis,
                     glm::vec3& tAxis) {
    const glm::vec3 e1 = position(b) - position(a), e2 = position(c) - position(a);
    const float s1 = b.st[0] - a.st[0], t1 = b.st[1] - a.st[1];
    const float s2 = c.st[0] - a.st[0], t2 = c.st[1] - a.st[1];
    const float det = s1 * t2 - s2 * t1;
    if (std::abs(det) < 1e-12f) return;
    // dP/ds and dP/dt, weighted by the triangle's area (|e1 × e2| / 2) so large triangles dominate.
    const float area = 0.5f * glm::length(glm::cross(e1, e2));
    const glm::vec3 dPds = (e1 * t2 - e2 * t1) / det;
    const glm::vec3 dPdt = (e2 * s1 - e1 * s2) / det;
    const float ls = glm::length(dPds), lt = glm::length(dPdt);
    if (ls > 0.0f) sAxis += dPds / ls * area;
    if (lt > 0.0f) tAxis += dPdt / lt * area;
}

} // namespace

void surfaceTextureAxes(const bsp::Bsp& bsp, int surface, glm::vec3& sAxis, glm::vec3& tAxis) {
    sAxis = tAxis = glm::vec3(0.0f);
    const bsp::Surface& s = bsp.surfaces[size_t(surface)];
    auto vert = [&](int k) -> const bsp::DrawVert& { return bsp.drawVerts[size_t(s.firstVert + k)]; };
    if (s.surfaceType == bsp::SurfacePatch && s.patchWidth >= 2 && s.patchHeight >= 2) {
        for (int row = 0; row + 1 < s.patchHeight; ++row)
            for (int column = 0; column + 1 < s.patchWidth; ++column) {
                const int k = row * s.patchWidth + column;
                addTriangleAxes(vert(k), vert(k + 1), vert(k + s.patchWidth), sAxis, tAxis);
                addTriangleAxes(vert(k + 1), vert(k + s.patchWidth + 1), vert(k + s.patchWidth), sAxis,
                                tAxis);
            }
        return;
    }
    for (int k = 0; k + 2 < s.numIndexes; k += 3) {
        const int* index = &bsp.drawIndexes[size_t(s.firstIndex + k)];
        addTriangleAxes(vert(index[0]), vert(index[1]), vert(index[2]), sAxis, tAxis);
    }
}

std::array<uint8_t, 3> encodeDirection(const glm::vec3& direction) {
    std::array<uint8_t, 3> out{};
    for (int c = 0; c < 3; ++c) {
        const float v = std::clamp(direction[c], -1.0f, 1.0f) * 0.5f + 0.5f;
        out[size_t(c)] = uint8_t(std::lround(v * 255.0f));
    }
    return out;
}

glm::vec3 decodeDirection(const uint8_t* bytes) {
    return glm::vec3(bytes[0], bytes[1], bytes[2]) / 255.0f * 2.0f - 1.0f;
}

// Luxels lit together (their shadow rays batched into packets).
constexpr size_t kLuxelsPerRun = 64;

std::vector<std::vector<glm::vec3>> computeDeluxeDirections(const DirectLighting& lighting,
                                                            const LightmapLayout& layout, bool tangentSpace) {
    const Scene& scene = lighting.scene();
    std::vector<std::vector<glm::vec3>> out(layout.grids.size());
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, layout.grids.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t gi = r.begin(); gi != r.end(); ++gi) {
                const LuxelGrid& g = layout.grids[gi];
                std::vector<glm::vec3>& directions = out[gi];
                directions.assign(g.normal.begin(), g.normal.end());
                DirectStats stats;
                const LightCandidates candidates = lighting.candidatesForGrid(layout, g, stats);
                // The mapped luxels a run at a time, so that their shadow rays go in packets.
                std::vector<size_t> luxels;
                std::vector<glm::vec3> points;
                std::vector<glm::vec3> sums;
                auto flush = [&] {
                    sums.assign(points.size(), glm::vec3(0.0f));
                    for (const DirectLighting::LightArrival& a :
                         lighting.lightArrivals(points, candidates, stats)) {
                        const glm::vec3 n = g.normal[luxels[a.point]];
                        const float weight = (a.color.x + a.color.y + a.color.z) / 3.0f *
                                             std::max(glm::dot(n, a.direction), 0.0f);
                        sums[a.point] += a.direction * weight;
                    }
                    for (size_t i = 0; i < points.size(); ++i) {
                        const float length = glm::length(sums[i]);
                        if (length > 1e-6f) directions[luxels[i]] = sums[i] / length;
                    }
                    luxels.clear();
                    points.clear();
                };
                for (size_t k = 0; k < g.mapped.size(); ++k) {
                    if (!g.mapped[k]) continue;
                    luxels.push_back(k);
                    points.push_back(liftSamplePoint(scene, g.samplePosition[k], g.normal[k]));
                    if (points.size() == kLuxelsPerRun) flush();
                }
                if (!points.empty()) flush();
                if (!tangentSpace) continue;
                glm::vec3 sAxis, tAxis;
                surfaceTextureAxes(*scene.bsp, g.surface, sAxis, tAxis);
                for (size_t k = 0; k < directions.size(); ++k) {
                    const glm::vec3 n = g.normal[k];
                    glm::vec3 tangent = sAxis - n * glm::dot(n, sAxis), bitangent;
                    if (glm::length(tangent) < 1e-6f) {
                        // No usable texture axes: any frame about the normal.
                        sampling::upVectorFrame(n, tangent, bitangent);
                    } else {
                        tangent = glm::normalize(tangent);
                        bitangent = glm::cross(n, tangent);
                    }
                    if (glm::dot(bitangent, tAxis) < 0.0f) bitangent = -bitangent;
                    const glm::vec3 d = directions[k];
                    directions[k] = glm::vec3(glm::dot(d, tangent), glm::dot(d, bitangent), glm::dot(d, n));
                }
            }
        });
    return out;
}

} // namespace q3l
