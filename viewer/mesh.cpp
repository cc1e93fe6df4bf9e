#include "mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>

namespace q3view {

Mesh makeUvSphere(const glm::vec3& center, float radius, int slices, int stacks) {
    slices = std::max(slices, 3);
    stacks = std::max(stacks, 2);
    Mesh mesh;
    // (slices + 1) columns so the seam gets its own texture coordinates.
    for (int stack = 0; stack <= stacks; ++stack) {
        const float polar = glm::pi<float>() * float(stack) / float(stacks); // 0 at +z
        for (int slice = 0; slice <= slices; ++slice) {
            const float azimuth = glm::two_pi<float>() * float(slice) / float(slices);
            const glm::vec3 normal{std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth),
                                   std::cos(polar)};
            Vertex vertex;
            vertex.position = center + radius * normal;
            vertex.normal = normal;
            vertex.st = {float(slice) / float(slices), float(stack) / float(stacks)};
            mesh.vertices.push_back(vertex);
        }
    }
    const auto index = [slices](int stack, int slice) { return uint32_t(stack * (slices + 1) + slice); };
    for (int stack = 0; stack < stacks; ++stack) {
        for (int slice = 0; slice < slices; ++slice) {
            const uint32_t a = index(stack, slice), b = index(stack, slice + 1);
            const uint32_t c = index(stack + 1, slice), d = index(stack + 1, slice + 1);
            // The pole rows would give zero-area triangles; leave them out.
            if (stack != 0) mesh.indices.insert(mesh.indices.end(), {a, c, b});
            if (stack != stacks - 1) mesh.indices.insert(mesh.indices.end(), {b, c, d});
        }
    }
    return mesh;
}

Mesh makePlane(const glm::vec3& center, const glm::vec3& u, const glm::vec3& v, float halfU, float halfV,
               int divisions) {
    divisions = std::max(divisions, 1);
    Mesh mesh;
    const glm::vec3 normal = glm::normalize(glm::cross(u, v));
    for (int row = 0; row <= divisions; ++row) {
        for (int column = 0; column <= divisions; ++column) {
            const float s = float(column) / float(divisions), t = float(row) / float(divisions);
            Vertex vertex;
            vertex.position = center + u * (halfU * (2.0f * s - 1.0f)) + v * (halfV * (2.0f * t - 1.0f));
            vertex.normal = normal;
            vertex.st = {s, t};
            mesh.vertices.push_back(vertex);
        }
    }
    const auto index = [divisions](int row, int column) { return uint32_t(row * (divisions + 1) + column); };
    for (int row = 0; row < divisions; ++row) {
        for (int column = 0; column < divisions; ++column) {
            const uint32_t a = index(row, column), b = index(row, column + 1);
            const uint32_t c = index(row + 1, column), d = index(row + 1, column + 1);
            mesh.indices.insert(mesh.indices.end(), {a, b, d, a, d, c});
        }
    }
    return mesh;
}

void Scene::addMesh(const Mesh& mesh, int texture, const glm::vec3& color) {
    const uint32_t base = uint32_t(vertices.size());
    Batch batch;
    batch.firstIndex = uint32_t(indices.size());
    batch.indexCount = uint32_t(mesh.indices.size());
    batch.texture = texture;
    batch.color = color;
    vertices.insert(vertices.end(), mesh.vertices.begin(), mesh.vertices.end());
    for (uint32_t index : mesh.indices)
        indices.push_back(base + index);
    batches.push_back(batch);
}

std::pair<glm::vec3, glm::vec3> Scene::bounds() const {
    if (vertices.empty()) return {glm::vec3(0.0f), glm::vec3(0.0f)};
    glm::vec3 low(std::numeric_limits<float>::max()), high(std::numeric_limits<float>::lowest());
    for (const Vertex& vertex : vertices) {
        low = glm::min(low, vertex.position);
        high = glm::max(high, vertex.position);
    }
    return {low, high};
}

std::optional<RayHit> intersectRay(const Scene& scene, const glm::vec3& origin,
                                   const glm::vec3& unitDirection) {
    std::optional<RayHit> nearest;
    for (size_t triangle = 0; triangle * 3 + 2 < scene.indices.size(); ++triangle) {
        const glm::vec3& p0 = scene.vertices[scene.indices[triangle * 3]].position;
        const glm::vec3& p1 = scene.vertices[scene.indices[triangle * 3 + 1]].position;
        const glm::vec3& p2 = scene.vertices[scene.indices[triangle * 3 + 2]].position;
        // Möller–Trumbore.
        const glm::vec3 edge1 = p1 - p0, edge2 = p2 - p0;
        const glm::vec3 p = glm::cross(unitDirection, edge2);
        const float determinant = glm::dot(edge1, p);
        if (std::abs(determinant) < 1e-9f) continue;
        const glm::vec3 fromP0 = origin - p0;
        const float u = glm::dot(fromP0, p) / determinant;
        if (u < 0.0f || u > 1.0f) continue;
        const glm::vec3 q = glm::cross(fromP0, edge1);
        const float v = glm::dot(unitDirection, q) / determinant;
        if (v < 0.0f || u + v > 1.0f) continue;
        const float distance = glm::dot(edge2, q) / determinant;
        if (distance <= 1e-3f || (nearest && distance >= nearest->distance)) continue;
        glm::vec3 normal = glm::normalize(glm::cross(edge1, edge2));
        if (glm::dot(normal, unitDirection) > 0.0f) normal = -normal;
        nearest = RayHit{distance, origin + unitDirection * distance, normal, triangle};
    }
    return nearest;
}

} // namespace q3view
