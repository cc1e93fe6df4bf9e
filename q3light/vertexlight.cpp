#include "q3light/vertexlight.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "bsp/vec_math.h"
#include "q3light/sample_space.h"
#include "q3light/sampling.h"

namespace q3l {

namespace {

// Vertex sample points must lie this far inside open space (q3map2's VERTEX_EPSILON).
constexpr float kVertexEpsilon = -0.125f;
// q3map2's vertex traces see no surface nearer than this, map units (DEFAULT_INHIBIT_RADIUS).
constexpr float kVertexInhibitRadius = 1.5f;
// q3map2's nudge step for vertex samples, map units (VERTEX_NUDGE).
constexpr float kVertexNudge = 4.0f;
// Its offsets per axis, in the order it tries them: 0, 0, 1, −1, 2 steps.
constexpr int kNudgeSteps[5] = {0, 0, 1, -1, 2};
constexpr int kNudgeTries = 5 * 5 * 5;

// The offsets of q3map2's nudge loop (x outermost, z innermost), as indices of the 4 distinct steps per axis
// (0, 1, −1, 2) packed into one number, so that a repeated offset is recognised.
std::array<int, kNudgeTries> nudgeSequence() {
    auto distinct = [](int step) { return step == 0 ? 0 : step == 1 ? 1 : step == -1 ? 2 : 3; };
    std::array<int, kNudgeTries> out{};
    int n = 0;
    for (int x = 0; x < 5; ++x)
        for (int y = 0; y < 5; ++y)
            for (int z = 0; z < 5; ++z)
                out[size_t(n++)] =
                    distinct(kNudgeSteps[x]) * 16 + distinct(kNudgeSteps[y]) * 4 + distinct(kNudgeSteps[z]);
    return out;
}

glm::vec3 nudgeOffset(int packed) {
    constexpr float kStep[4] = {0.0f, 1.0f, -1.0f, 2.0f};
    return glm::vec3(kStep[packed / 16], kStep[packed / 4 % 4], kStep[packed % 4]) * kVertexNudge;
}

bool anyLight(const glm::vec3& c) {
    return c.x > 0.0f || c.y > 0.0f || c.z > 0.0f;
}

// The place of the one light of `one` in q3map2's light list.
uint64_t cheapOrder(const LightCandidates& one) {
    using Source = DirectLighting::Source;
    if (!one.areas.empty()) return DirectLighting::q3map2LightOrder(Source::Area, one.areas[0]);
    if (!one.suns.empty()) return DirectLighting::q3map2LightOrder(Source::Sun, one.suns[0]);
    return DirectLighting::q3map2LightOrder(Source::Point, one.points.empty() ? 0 : one.points[0]);
}

// One vertex-lit surface: the light of each of its vertices (q3map2's IlluminateVertexes, lm == nullptr).
class VertexLitSurface {
  public:
    VertexLitSurface(const DirectLighting& lighting, const SampleSpace& space, const DirtSettings* dirt,
                     bool cheap, bool unshadowed, size_t surface, DirectStats& stats)
        : lighting_(lighting), space_(space), dirt_(dirt), cheap_(cheap), surface_(surface), stats_(stats),
          material_(lighting.scene().materials[surface]), shadows_(material_.receiveShadows && !unshadowed),
          twoSided_(material_.shader && material_.shader->twoSided) {
        const bsp::Bsp& bsp = *lighting.scene().bsp;
        const bsp::Surface& s = bsp.surfaces[surface];
        glm::vec3 mins(1e30f), maxs(-1e30f);
        for (int k = 0; k < s.numVerts; ++k) {
            const float* p = bsp.drawVerts[size_t(s.firstVert + k)].xyz;
            mins = glm::min(mins, bsp::toVec3(p));
            maxs = glm::max(maxs, bsp::toVec3(p));
        }
        // The nudges reach 8 units on each axis, and the sample point lies off the surface.
        const glm::vec3 margin(2.0f * kVertexNudge + 8.0f);
        candidates_ = lighting.candidates(mins - margin, maxs + margin,
                                          lighting.surfaceClusters(int(surface)), nullptr, 0.0f, stats);
        // q3map_forceSunlight: q3map2's vertex light takes the suns without shadows there.
        if (material_.shader && material_.shader->find("q3map_forcesunlight")) {
            forcedSuns_.twoSided = candidates_.twoSided;
            forcedSuns_.suns = std::move(candidates_.suns);
            candidates_.suns.clear();
        }
        backCandidates_ = candidates_;
        backCandidates_.backOfTwoSided = true;
    }

    // Writes the light of the surface's vertices into out[firstVert …].
    void light(std::vector<glm::vec3>& out) {
        const bsp::Bsp& bsp = *lighting_.scene().bsp;
        const bsp::Surface& s = bsp.surfaces[surface_];
        std::vector<uint8_t> found(size_t(s.numVerts), 0);
        glm::vec3 litSum(0.0f);
        int litCount = 0;
        for (int k = 0; k < s.numVerts; ++k) {
            const bsp::DrawVert& v = bsp.drawVerts[size_t(s.firstVert + k)];
            glm::vec3 light(0.0f);
            if (dirt_ && dirt_->mode != 0)
                dirtDirections_ = dirtDirections(dirt_->mode, sampling::mix32(uint32_t(s.firstVert + k)));
            found[size_t(k)] = vertexLight(glm::vec3(v.xyz[0], v.xyz[1], v.xyz[2]),
                                           glm::vec3(v.normal[0], v.normal[1], v.normal[2]), light);
            out[size_t(s.firstVert + k)] = light;
            if (anyLight(light)) {
                litSum += light;
                ++litCount;
            }
        }
        // Vertices with no open point take the mean of the lit ones (none lit: no light, the ambient only).
        const glm::vec3 mean = litCount > 0 ? litSum / float(litCount) : glm::vec3(0.0f);
        for (int k = 0; k < s.numVerts; ++k)
            if (!found[size_t(k)]) out[size_t(s.firstVert + k)] = mean;
    }

  private:
    // True when q3map2 would sample at `p`: open space in view of one of the surface's clusters.
    bool open(const glm::vec3& p) const {
        const int cluster = space_.openCluster(p, kVertexEpsilon);
        if (cluster < 0) return false;
        const std::vector<int>& clusters = lighting_.surfaceClusters(int(surface_));
        if (clusters.empty()) return true;
        const bsp::Visibility& vis = lighting_.scene().bsp->visibility;
        return std::any_of(clusters.begin(), clusters.end(),
                           [&](int c) { return c == cluster || vis.visible(cluster, c); });
    }

    // The lights at a sample point; with cheap_ only until white, in q3map2's order (cheapOrder).
    glm::vec3 lightsAt(const glm::vec3& point, const glm::vec3& normal, const LightCandidates& candidates) {
        if (!cheap_) return lighting_.lightAt(point, normal, candidates, shadows_, stats_);
        const SamplePoint sample{point, normal};
        glm::vec3 light(0.0f);
        std::vector<std::pair<uint64_t, glm::vec3>> each;
        lighting_.lightPointsByLight(std::span(&sample, 1), candidates, shadows_, std::span(&light, 1),
                                     stats_, [&](const LightCandidates& one, std::span<glm::vec3> values) {
                                         if (values[0] != glm::vec3(0.0f))
                                             each.emplace_back(cheapOrder(one), values[0]);
                                     });
        std::sort(each.begin(), each.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
        glm::vec3 sum(0.0f);
        for (const auto& [order, value] : each) {
            if (sum.x >= 255.0f && sum.y >= 255.0f && sum.z >= 255.0f) break;
            sum += value;
        }
        return sum;
    }

    glm::vec3 lightAt(const glm::vec3& p, const glm::vec3& normal) {
        const Scene& scene = lighting_.scene();
        const glm::vec3 lifted = liftSamplePoint(scene, p, normal);
        glm::vec3 sum = lightsAt(lifted, normal, candidates_);
        if (!forcedSuns_.suns.empty()) sum += lighting_.lightAt(lifted, normal, forcedSuns_, false, stats_);
        // Two-sided shaders take the light on the back as well (q3map2: |cos θ|), unless the back faces solid
        // (a pad on a floor): q3map2's traces from the vertex stop there, where a lift through the solid
        // would see the lights beyond it.
        if (twoSided_) {
            const SolidLift back = liftOutOfSolid(scene, p, -normal);
            if (!back.moved) sum += lightsAt(back.point, -normal, backCandidates_);
        }
        if (dirt_)
            sum *= dirtFactor(dirtOcclusion(lighting_.tracer(), space_, p, normal, dirtDirections_,
                                            dirt_->depth, kVertexInhibitRadius),
                              *dirt_);
        return sum;
    }

    // The light of one vertex; false when none of its points was open.
    bool vertexLight(const glm::vec3& position, glm::vec3 normal, glm::vec3& out) {
        const float length = glm::length(normal);
        normal = length > 0.0f ? normal / length : glm::vec3(0.0f, 0.0f, 1.0f);
        bool found = false;
        if (open(position)) {
            out = lightAt(position, normal);
            found = true;
            if (anyLight(out)) return true;
        }
        // The nudges, in q3map2's order, each distinct point lit once; the last open one's light stays if
        // none gets any.
        static const std::array<int, kNudgeTries> sequence = nudgeSequence();
        std::array<int8_t, 64> state{}; // 0 not tried, 1 closed, 2 open
        std::array<glm::vec3, 64> cache{};
        for (int packed : sequence) {
            if (state[size_t(packed)] == 0) {
                const glm::vec3 p = position + nudgeOffset(packed);
                state[size_t(packed)] = open(p) ? 2 : 1;
                if (state[size_t(packed)] == 2) cache[size_t(packed)] = lightAt(p, normal);
            }
            if (state[size_t(packed)] != 2) continue;
            out = cache[size_t(packed)];
            found = true;
            if (anyLight(out)) return true;
        }
        return found;
    }

    const DirectLighting& lighting_;
    const SampleSpace& space_;
    const DirtSettings* dirt_;                                     // -dirty, else nullptr
    bool cheap_;                                                   // -cheap
    std::vector<glm::vec3> dirtDirections_ = dirtDirections(0, 0); // the vertex's (mode 1: per vertex)
    size_t surface_;
    DirectStats& stats_;
    const SurfaceMaterial& material_;
    bool shadows_; // the material's, unless unshadowed (-cpma on a lightmapped surface)
    bool twoSided_;
    LightCandidates candidates_;
    LightCandidates backCandidates_; // the back of a two-sided shader's vertex
    LightCandidates forcedSuns_;     // q3map_forceSunlight: the suns, taken unshadowed
};

} // namespace

bool isVertexLit(const Scene& scene, size_t surface) {
    return scene.materials[surface].mode != LightingMode::Lightmap &&
           scene.bsp->surfaces[surface].surfaceType != bsp::SurfaceFlare;
}

bool writesVertexColours(const Scene& scene, size_t surface) {
    const SurfaceMaterial& m = scene.materials[surface];
    return scene.bsp->surfaces[surface].surfaceType != bsp::SurfaceFlare &&
           !(m.shader && m.shader->noVertexLight);
}

glm::vec3 luxelUnderVertex(const LuxelGrid& g, const std::vector<glm::vec3>& light,
                           const glm::vec2& vertexLuxel) {
    const int x = std::clamp(int(std::floor(vertexLuxel.x + 0.5f)), 0, g.width - 1);
    const int y = std::clamp(int(std::floor(vertexLuxel.y + 0.5f)), 0, g.height - 1);
    const int maxRadius = std::max(g.width, g.height);
    for (int radius = 0; radius < maxRadius; ++radius) {
        glm::vec3 sum(0.0f);
        int count = 0;
        for (int j = std::max(y - radius, 0); j <= std::min(y + radius, g.height - 1); ++j)
            for (int i = std::max(x - radius, 0); i <= std::min(x + radius, g.width - 1); ++i)
                if (g.mapped[g.index(i, j)]) {
                    sum += light[g.index(i, j)];
                    ++count;
                }
        if (count > 0) return sum / float(count);
    }
    return glm::vec3(0.0f);
}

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
                                          const LuxelLight& luxels, DirectStats& stats,
                                          const VertexLightSettings& settings) {
    const Scene& scene = lighting.scene();
    const bsp::Bsp& bsp = *scene.bsp;
    std::vector<glm::vec3> out(bsp.drawVerts.size(), glm::vec3(0.0f));
    for (size_t gi = 0; gi < layout.grids.size(); ++gi) {
        const LuxelGrid& g = layout.grids[gi];
        const bsp::Surface& s = bsp.surfaces[size_t(g.surface)];
        for (int k = 0; k < s.numVerts && size_t(k) < g.vertexLuxel.size(); ++k)
            out[size_t(s.firstVert + k)] = luxelUnderVertex(g, luxels.perGrid[gi], g.vertexLuxel[size_t(k)]);
    }
    std::vector<size_t> vertexLit;
    for (size_t i = 0; i < bsp.surfaces.size(); ++i)
        if (isVertexLit(scene, i) && settings.constantLight) {
            const bsp::Surface& s = bsp.surfaces[i];
            for (int k = 0; k < s.numVerts; ++k)
                out[size_t(s.firstVert + k)] = glm::vec3(127.5f * *settings.constantLight);
        } else if ((isVertexLit(scene, i) ||
                    (settings.cpma && scene.materials[i].mode == LightingMode::Lightmap)) &&
                   bsp.surfaces[i].numVerts > 0) {
            vertexLit.push_back(i);
        }
    const SampleSpace space(bsp);
    std::vector<DirectStats> perSurface(vertexLit.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, vertexLit.size(), 1),
                      [&](const tbb::blocked_range<size_t>& r) {
                          for (size_t n = r.begin(); n != r.end(); ++n)
                              VertexLitSurface(lighting, space, settings.dirt, settings.cheap,
                                               scene.materials[vertexLit[n]].mode == LightingMode::Lightmap,
                                               vertexLit[n], perSurface[n])
                                  .light(out);
                      });
    for (const DirectStats& s : perSurface)
        stats.add(s);
    return out;
}

} // namespace q3l
