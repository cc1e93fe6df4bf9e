#include "bezier_patch.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <glm/geometric.hpp>

#include "bsp/vec_math.h"

namespace q3view {

namespace {

// d/dt of the quadratic Bernstein weights.
glm::vec3 quadraticWeightDerivatives(float t) {
    return {-2.0f * (1.0f - t), 2.0f - 4.0f * t, 2.0f * t};
}

} // namespace

glm::vec3 quadraticWeights(float t) {
    return {(1.0f - t) * (1.0f - t), 2.0f * t * (1.0f - t), t * t};
}

PatchVertex evaluateSubpatch(std::span<const bsp::DrawVert> controls, int width, int column0, int row0,
                             float u, float v) {
    const glm::vec3 wu = quadraticWeights(u), wv = quadraticWeights(v);
    const glm::vec3 du = quadraticWeightDerivatives(u), dv = quadraticWeightDerivatives(v);
    PatchVertex result;
    glm::vec3 tangentU(0.0f), tangentV(0.0f), controlNormal(0.0f);
    for (int j = 0; j < 3; ++j) {
        for (int i = 0; i < 3; ++i) {
            const bsp::DrawVert& control = controls[size_t(row0 + j) * size_t(width) + size_t(column0 + i)];
            const float weight = wu[i] * wv[j];
            const glm::vec3 position = bsp::toVec3(control.xyz);
            result.position += weight * position;
            result.st += weight * glm::vec2(control.st[0], control.st[1]);
            result.lightmapSt += weight * glm::vec2(control.lightmap[0], control.lightmap[1]);
            result.color +=
                weight * glm::vec4(control.color[0], control.color[1], control.color[2], control.color[3]);
            controlNormal += weight * bsp::toVec3(control.normal);
            tangentU += du[i] * wv[j] * position;
            tangentV += wu[i] * dv[j] * position;
        }
    }
    // The surface normal from the tangents, oriented like the controls' normals; where the tangents
    // degenerate (collapsed rows, flat strips with repeated points) the interpolated control normal.
    const glm::vec3 cross = glm::cross(tangentU, tangentV);
    const float crossLength = glm::length(cross);
    if (crossLength > 1e-6f * std::max(1.0f, glm::length(tangentU) * glm::length(tangentV))) {
        result.normal = cross / crossLength;
        if (glm::dot(result.normal, controlNormal) < 0.0f) result.normal = -result.normal;
    } else if (glm::length(controlNormal) > 1e-6f) {
        result.normal = glm::normalize(controlNormal);
    } else {
        result.normal = {0.0f, 0.0f, 1.0f};
    }
    return result;
}

PatchGrid tessellatePatch(std::span<const bsp::DrawVert> controls, int width, int height, int segments) {
    if (width < 3 || height < 3 || width % 2 == 0 || height % 2 == 0)
        throw std::invalid_argument("patch size " + std::to_string(width) + "x" + std::to_string(height) +
                                    " is not odd and at least 3x3");
    if (controls.size() != size_t(width) * size_t(height))
        throw std::invalid_argument("patch has " + std::to_string(controls.size()) + " controls, expected " +
                                    std::to_string(width * height));
    if (segments < 1) throw std::invalid_argument("patch segments must be at least 1");
    const int subpatchColumns = (width - 1) / 2, subpatchRows = (height - 1) / 2;
    PatchGrid grid;
    grid.columns = subpatchColumns * segments + 1;
    grid.rows = subpatchRows * segments + 1;
    grid.vertices.reserve(size_t(grid.columns) * size_t(grid.rows));
    for (int row = 0; row < grid.rows; ++row) {
        // The last row and column belong to the last subpatch at parameter 1.
        const int subRow = std::min(row / segments, subpatchRows - 1);
        const float v = float(row - subRow * segments) / float(segments);
        for (int column = 0; column < grid.columns; ++column) {
            const int subColumn = std::min(column / segments, subpatchColumns - 1);
            const float u = float(column - subColumn * segments) / float(segments);
            grid.vertices.push_back(evaluateSubpatch(controls, width, subColumn * 2, subRow * 2, u, v));
        }
    }
    for (int row = 0; row + 1 < grid.rows; ++row) {
        for (int column = 0; column + 1 < grid.columns; ++column) {
            const uint32_t a = uint32_t(row * grid.columns + column), b = a + 1;
            const uint32_t c = a + uint32_t(grid.columns), d = c + 1;
            grid.indices.insert(grid.indices.end(), {a, c, b, b, c, d});
        }
    }
    return grid;
}

} // namespace q3view
