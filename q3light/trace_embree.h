// Ray queries against the scene's occluders, through Embree. Two BVHs: the blockers (opaque and sky
// triangles) and the filtering surfaces (alphashadow / lightfilter), which attenuate instead of block.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>

#include <glm/vec3.hpp>

#include "q3light/scene.h"

namespace q3l {

struct RayHit {
    bool hit = false;
    float t = 0.0f;      // distance along the unit direction, map units
    int surface = -1;    // BSP surface (-1: a brush face)
    bool sky = false;    // the hit is a sky surface or a face of a sky brush
    glm::vec3 normal{0}; // geometric normal of the hit triangle, unit, facing the ray origin
    // The hit triangle's index in its mesh: scene.sky for a drawn sky surface, else scene.opaque (a sky
    // brush's face included).
    uint32_t primitive = UINT32_MAX;
};

// One shadow ray of a packet: from `origin` along unit `dir` for `distance` map units.
struct ShadowRay {
    glm::vec3 origin{0.0f};
    glm::vec3 dir{0.0f, 0.0f, 1.0f};
    float distance = 0.0f;
};

class RayTracer {
  public:
    // Rays per packet in transmission(rays, count, out) and skyTransmission(rays, count, out).
    static constexpr int kPacketSize = 16;

    explicit RayTracer(const Scene& scene);
    ~RayTracer();
    RayTracer(const RayTracer&) = delete;
    RayTracer& operator=(const RayTracer&) = delete;

    // Colour of the light that gets from `origin` to `origin + dir * distance` (dir unit): 0 where a
    // blocker (opaque or sky) is in the way, else the product of the filters crossed (1 when none).
    glm::vec3 transmission(const glm::vec3& origin, const glm::vec3& dir, float distance) const;
    // The same for up to kPacketSize rays at once, traced as one Embree packet: coherent rays (neighbouring
    // luxels toward one light) traverse the BVH together, two to three times faster than one by one.
    // out[i] is rays[i]'s transmission, exactly as the single-ray call gives it.
    void transmission(const ShadowRay* rays, int count, glm::vec3* out) const;
    // Sun and sky light: the light that reaches `origin` from direction `dir` (unit, toward the sky). It
    // must reach a sky surface (or leave the world) before any opaque one.
    glm::vec3 skyTransmission(const glm::vec3& origin, const glm::vec3& dir) const;
    // The same for up to kPacketSize rays at once (their `distance` is ignored), as one Embree packet.
    // `skyShader` >= 0: a ray gets through only where its nearest sky surface has that BSP shader (q3map2's
    // multisky: a sun shines in through its own sky only).
    void skyTransmission(const ShadowRay* rays, int count, glm::vec3* out, int32_t skyShader = -1) const;
    // Farther than any two points of a map (coordinates are bounded by ±65536 and a little): a ray this long
    // leaves the map from anywhere (sky rays, bounce rays).
    static constexpr float kBeyondMapDistance = 4.0e5f;
    // Nearest blocker (opaque or sky) along the ray, up to `distance`.
    RayHit intersect(const glm::vec3& origin, const glm::vec3& dir, float distance) const;
    // True when no blocker lies between the two points, leaving out the start offset at each end (faces
    // through either point; points that close always are).
    bool clearBetween(const glm::vec3& a, const glm::vec3& b) const;

    // Rays traced so far by this tracer (all threads), for the summary.
    uint64_t raysTraced() const;

    // Smallest distance a ray starts from its origin, scaled to the magnitude of the coordinates so that
    // float precision far from the origin (±65536) does not make a surface shadow itself. Inline: every
    // ray's lane asks it.
    static float startOffset(const glm::vec3& origin) {
        const float magnitude = std::max({std::abs(origin.x), std::abs(origin.y), std::abs(origin.z)});
        return 0.02f + magnitude * 4e-6f;
    }

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace q3l
