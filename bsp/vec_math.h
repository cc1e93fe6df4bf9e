// Small vector helpers shared by the light compiler and the viewer: the BSP stores vectors as float[3],
// the code works in glm.
#pragma once

#include <cmath>
#include <numbers>
#include <span>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace bsp {

inline constexpr float kPi = std::numbers::pi_v<float>;

// A float[3] of a BSP record (a vertex's xyz or normal, a model's mins) as a vector.
inline glm::vec3 toVec3(const float* v) {
    return {v[0], v[1], v[2]};
}

// `v` scaled to unit length, or the zero vector when it is (nearly) zero or not finite.
inline glm::vec3 safeNormalize(glm::vec3 v) {
    const float length = glm::length(v);
    return length > 1e-6f && std::isfinite(length) ? v / length : glm::vec3(0.0f);
}

// Newell's sum Σ v_i × v_(i+1) over a closed polygon: twice its area times its unit normal (the side its
// winding turns counter-clockwise about), for any planar polygon, convex or not.
inline glm::vec3 newellSum(std::span<const glm::vec3> polygon) {
    glm::vec3 sum(0.0f);
    for (size_t i = 0; i < polygon.size(); ++i)
        sum += glm::cross(polygon[i], polygon[(i + 1) % polygon.size()]);
    return sum;
}

} // namespace bsp
