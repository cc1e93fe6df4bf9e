#include "sky.h"

#include <cmath>

#include <glm/geometric.hpp>

namespace q3view {

namespace {

constexpr int kHalfSubdivisions = 4;    // HALF_SKY_SUBDIVISIONS: 8 × 8 cells per face
constexpr float kCloudRadius = 4096.0f; // the engine's radiusWorld, map units

// Appends one face as a (2·half + 1)² grid with the coordinates `st` gives.
template <typename StOf>
std::pair<uint32_t, uint32_t> addFace(SkyGeometry& sky, int face, float distance, StOf st) {
    const uint32_t base = uint32_t(sky.vertices.size());
    const int side = 2 * kHalfSubdivisions + 1;
    for (int t = 0; t < side; ++t)
        for (int s = 0; s < side; ++s) {
            const float fs = float(s - kHalfSubdivisions) / kHalfSubdivisions;
            const float ft = float(t - kHalfSubdivisions) / kHalfSubdivisions;
            Vertex vertex;
            const glm::vec3 direction = skyFaceDirection(face, fs, ft);
            vertex.position = direction * distance;
            vertex.normal = -glm::normalize(direction);
            vertex.st = st(direction, fs, ft);
            vertex.lightmapLayer = kBakedWhite;
            sky.vertices.push_back(vertex);
        }
    const uint32_t first = uint32_t(sky.indices.size());
    for (int t = 0; t + 1 < side; ++t)
        for (int s = 0; s + 1 < side; ++s) {
            const uint32_t a = base + uint32_t(t * side + s), b = a + 1, c = a + uint32_t(side), d = c + 1;
            sky.indices.insert(sky.indices.end(), {a, c, b, c, d, b});
        }
    return {first, uint32_t(sky.indices.size()) - first};
}

} // namespace

glm::vec3 skyFaceDirection(int face, float s, float t) {
    // The engine's st_to_vec table: which of (s, t, 1) goes to x, y, z, and with which sign.
    static constexpr int kAxes[6][3] = {{3, -1, 2},  {-3, 1, 2},  {1, 3, 2},
                                        {-1, -3, 2}, {-2, -1, 3}, {2, -1, -3}};
    const float b[3] = {s, t, 1.0f};
    glm::vec3 direction;
    for (int j = 0; j < 3; ++j) {
        const int k = kAxes[face][j];
        direction[j] = k < 0 ? -b[-k - 1] : b[k - 1];
    }
    return direction;
}

glm::vec2 skyBoxSt(float s, float t) {
    return {(s + 1.0f) * 0.5f, 1.0f - (t + 1.0f) * 0.5f};
}

glm::vec2 cloudSt(const glm::vec3& direction, float cloudHeight) {
    const glm::vec3 d = glm::normalize(direction);
    const float r = kCloudRadius, h = cloudHeight;
    // |p·d + (0, 0, r)| = r + h, the positive root.
    const float p = -r * d.z + std::sqrt(r * r * d.z * d.z + 2.0f * r * h + h * h);
    glm::vec3 onDome = d * p;
    onDome.z += r;
    onDome = glm::normalize(onDome);
    return {std::acos(onDome.x), std::acos(onDome.y)};
}

SkyGeometry makeSkyGeometry(float cloudHeight, float distance) {
    SkyGeometry sky;
    for (int face = 0; face < 6; ++face)
        sky.boxFaces[size_t(face)] =
            addFace(sky, face, distance, [](const glm::vec3&, float s, float t) { return skyBoxSt(s, t); });
    const uint32_t cloudsFirst = uint32_t(sky.indices.size());
    for (int face = 0; face < 5; ++face) // no clouds beneath the eye
        addFace(sky, face, distance, [cloudHeight](const glm::vec3& direction, float, float) {
            return cloudSt(direction, cloudHeight);
        });
    sky.clouds = {cloudsFirst, uint32_t(sky.indices.size()) - cloudsFirst};
    return sky;
}

} // namespace q3view
