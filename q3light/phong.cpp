#include "q3light/phong.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_map>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <tbb/parallel_for.h>

#include "bsp/vec_math.h"
#include "q3light/hash_grid.h"

namespace q3l {

namespace {

// A triangle corner's share in the smoothed normals at its position.
struct Corner {
    glm::vec3 position;
    glm::vec3 faceNormal; // unit
    float weight;         // triangle area × corner angle (radians)
};

// Hash cells a little larger than the coincidence distance: a vertex's matches lie in the 27 cells around it.
constexpr float kCellSize = 4.0f * kCoincidentVertexDistance;

float cornerAngle(const glm::vec3& at, const glm::vec3& p, const glm::vec3& q) {
    const glm::vec3 u = p - at, v = q - at;
    const float lu = glm::length(u), lv = glm::length(v);
    if (!(lu > 0.0f) || !(lv > 0.0f)) return 0.0f;
    return std::acos(std::clamp(glm::dot(u, v) / (lu * lv), -1.0f, 1.0f));
}

} // namespace

float shadeAngleOf(const SurfaceMaterial& material, float globalShadeAngleDegrees) {
    if (material.shader && material.shader->shadeAngle) return std::max(*material.shader->shadeAngle, 0.0f);
    return std::max(globalShadeAngleDegrees, 0.0f);
}

int smoothNormals(bsp::Bsp& bsp, std::span<const SurfaceMaterial> materials, float globalShadeAngleDegrees) {
    std::vector<size_t> smoothed;
    for (size_t s = 0; s < bsp.surfaces.size() && s < materials.size(); ++s) {
        const bsp::Surface& surface = bsp.surfaces[s];
        const bool meshLike =
            surface.surfaceType == bsp::SurfacePlanar || surface.surfaceType == bsp::SurfaceTriangles;
        if (!meshLike || materials[s].mode == LightingMode::None) continue;
        if (!(shadeAngleOf(materials[s], globalShadeAngleDegrees) > 0.0f)) continue;
        if (surface.firstVert < 0 || surface.numVerts <= 0 ||
            size_t(surface.firstVert) + size_t(surface.numVerts) > bsp.drawVerts.size() ||
            surface.firstIndex < 0 || surface.numIndexes < 0 ||
            size_t(surface.firstIndex) + size_t(surface.numIndexes) > bsp.drawIndexes.size())
            continue;
        smoothed.push_back(s);
    }
    if (smoothed.empty()) return 0;

    // Every corner of every smoothed triangle, hashed by position.
    std::vector<Corner> corners;
    for (size_t s : smoothed) {
        const bsp::Surface& surface = bsp.surfaces[s];
        const bsp::DrawVert* v = &bsp.drawVerts[size_t(surface.firstVert)];
        for (int k = 0; k + 2 < surface.numIndexes; k += 3) {
            const int32_t* index = &bsp.drawIndexes[size_t(surface.firstIndex + k)];
            if (std::min({index[0], index[1], index[2]}) < 0 ||
                std::max({index[0], index[1], index[2]}) >= surface.numVerts)
                continue;
            const glm::vec3 a = bsp::toVec3(v[index[0]].xyz), b = bsp::toVec3(v[index[1]].xyz),
                            c = bsp::toVec3(v[index[2]].xyz);
            const glm::vec3 cross = glm::cross(b - a, c - a);
            const float length = glm::length(cross);
            if (!(length > 0.0f) || !std::isfinite(length)) continue;
            // BSP front faces wind clockwise; the vertex normals settle which side is in front.
            glm::vec3 faceNormal = -cross / length;
            const glm::vec3 vertexNormals = bsp::toVec3(v[index[0]].normal) +
                                            bsp::toVec3(v[index[1]].normal) + bsp::toVec3(v[index[2]].normal);
            if (glm::dot(faceNormal, vertexNormals) < 0.0f) faceNormal = -faceNormal;
            const float area = 0.5f * length;
            corners.push_back({a, faceNormal, area * cornerAngle(a, b, c)});
            corners.push_back({b, faceNormal, area * cornerAngle(b, c, a)});
            corners.push_back({c, faceNormal, area * cornerAngle(c, a, b)});
        }
    }
    std::unordered_map<uint64_t, std::vector<uint32_t>> cells;
    for (size_t k = 0; k < corners.size(); ++k) {
        const glm::vec3& p = corners[k].position;
        cells[gridCellKey(gridCell(p.x, kCellSize), gridCell(p.y, kCellSize), gridCell(p.z, kCellSize))]
            .push_back(uint32_t(k));
    }

    // Each vertex reads only the corners (computed above) and writes only its own normal.
    std::vector<std::pair<size_t, float>> vertices; // (drawVert index, cos of the shade angle)
    for (size_t s : smoothed) {
        const float cosAngle =
            std::cos(std::min(shadeAngleOf(materials[s], globalShadeAngleDegrees), 180.0f) *
                     std::numbers::pi_v<float> / 180.0f);
        for (int k = 0; k < bsp.surfaces[s].numVerts; ++k)
            vertices.emplace_back(size_t(bsp.surfaces[s].firstVert + k), cosAngle);
    }
    std::vector<uint8_t> changed(vertices.size(), 0);
    tbb::parallel_for(size_t(0), vertices.size(), [&](size_t n) {
        const auto [index, cosAngle] = vertices[n];
        bsp::DrawVert& vertex = bsp.drawVerts[index];
        const glm::vec3 p = bsp::toVec3(vertex.xyz);
        const glm::vec3 own = bsp::toVec3(vertex.normal);
        const float ownLength = glm::length(own);
        if (!(ownLength > 0.0f) || !std::isfinite(ownLength)) return;
        const glm::vec3 reference = own / ownLength;
        glm::dvec3 sum(0.0);
        const int64_t cx = gridCell(p.x, kCellSize), cy = gridCell(p.y, kCellSize),
                      cz = gridCell(p.z, kCellSize);
        for (int64_t z = cz - 1; z <= cz + 1; ++z)
            for (int64_t y = cy - 1; y <= cy + 1; ++y)
                for (int64_t x = cx - 1; x <= cx + 1; ++x) {
                    const auto it = cells.find(gridCellKey(x, y, z));
                    if (it == cells.end()) continue;
                    for (uint32_t k : it->second) {
                        const Corner& corner = corners[k];
                        const glm::vec3 d = corner.position - p;
                        if (glm::dot(d, d) > kCoincidentVertexDistance * kCoincidentVertexDistance) continue;
                        if (glm::dot(corner.faceNormal, reference) < cosAngle - 1e-6f) continue;
                        sum += glm::dvec3(corner.faceNormal) * double(corner.weight);
                    }
                }
        const double length = glm::length(sum);
        if (!(length > 0.0) || !std::isfinite(length)) return;
        const glm::vec3 normal(sum / length);
        if (glm::dot(normal, reference) > 1.0f - 1e-7f) return;
        for (int c = 0; c < 3; ++c)
            vertex.normal[c] = normal[c];
        changed[n] = 1;
    });
    int count = 0;
    for (uint8_t c : changed)
        count += c;
    return count;
}

} // namespace q3l
