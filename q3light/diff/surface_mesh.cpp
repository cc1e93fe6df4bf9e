#include "q3light/diff/surface_mesh.h"

#include <array>
#include <limits>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "bsp/bsp_tree.h"
#include "bsp/vec_math.h"

namespace q3l::diff {

namespace {

MeshVertex meshVertex(const bsp::DrawVert& oldVert, const bsp::DrawVert& newVert) {
    MeshVertex vertex;
    vertex.position = {oldVert.xyz[0], oldVert.xyz[1], oldVert.xyz[2]};
    vertex.oldLightmap = {oldVert.lightmap[0], oldVert.lightmap[1]};
    vertex.newLightmap = {newVert.lightmap[0], newVert.lightmap[1]};
    vertex.oldColour = {oldVert.color[0], oldVert.color[1], oldVert.color[2]};
    vertex.newColour = {newVert.color[0], newVert.color[1], newVert.color[2]};
    vertex.normal = {oldVert.normal[0], oldVert.normal[1], oldVert.normal[2]};
    return vertex;
}

// Like std::clamp, but NaN goes to `low` so that the texel index computed from it stays defined.
float clampToRange(float value, float low, float high) {
    if (!(value >= low)) return low;
    return value <= high ? value : high;
}

// A texel index in [0, page size - 1] from a whole-numbered float, clamped before converting.
int texelIndex(float value) {
    if (!(value >= 0.0f)) return 0;
    return value >= float(bsp::kLightmapSize - 1) ? bsp::kLightmapSize - 1 : int(value);
}

// Quadratic Bernstein weights at t in [0, 1].
std::array<float, 3> bernstein(float t) {
    const float s = 1.0f - t;
    return {s * s, 2.0f * s * t, t * t};
}

// Picks the subpatch and local parameter for grid line `line` of a patch direction with `subpatches`.
void subpatchAt(int line, int subpatches, int& subpatch, float& local) {
    subpatch = std::min(line / kPatchSegmentsPerSubpatch, subpatches - 1);
    local = float(line - subpatch * kPatchSegmentsPerSubpatch) / float(kPatchSegmentsPerSubpatch);
}

SurfaceMesh patchMesh(const std::vector<MeshVertex>& controls, int width, int height) {
    const int subpatchesU = (width - 1) / 2;
    const int subpatchesV = (height - 1) / 2;
    const int columns = subpatchesU * kPatchSegmentsPerSubpatch + 1;
    const int rows = subpatchesV * kPatchSegmentsPerSubpatch + 1;

    SurfaceMesh mesh;
    mesh.vertices.reserve(size_t(columns) * size_t(rows));
    for (int row = 0; row < rows; ++row) {
        int subpatchV = 0;
        float v = 0;
        subpatchAt(row, subpatchesV, subpatchV, v);
        const auto weightsV = bernstein(v);
        for (int column = 0; column < columns; ++column) {
            int subpatchU = 0;
            float u = 0;
            subpatchAt(column, subpatchesU, subpatchU, u);
            const auto weightsU = bernstein(u);
            MeshVertex point{};
            for (int j = 0; j < 3; ++j) {
                for (int i = 0; i < 3; ++i) {
                    const float weight = weightsV[j] * weightsU[i];
                    const MeshVertex& control =
                        controls[size_t(2 * subpatchV + j) * width + 2 * subpatchU + i];
                    point.position += weight * control.position;
                    point.oldLightmap += weight * control.oldLightmap;
                    point.newLightmap += weight * control.newLightmap;
                    point.oldColour += weight * control.oldColour;
                    point.newColour += weight * control.newColour;
                    point.normal += weight * control.normal;
                }
            }
            mesh.vertices.push_back(point);
        }
    }
    for (int row = 0; row + 1 < rows; ++row) {
        for (int column = 0; column + 1 < columns; ++column) {
            const uint32_t corner = uint32_t(row * columns + column);
            const uint32_t right = corner + 1, below = corner + uint32_t(columns), diagonal = below + 1;
            mesh.indices.insert(mesh.indices.end(), {corner, right, diagonal, corner, diagonal, below});
        }
    }
    return mesh;
}

} // namespace

SurfaceMesh buildSurfaceMesh(const bsp::Bsp& oldBsp, const bsp::Bsp& newBsp, int surfaceIndex) {
    const bsp::Surface& oldSurface = oldBsp.surfaces[size_t(surfaceIndex)];
    const bsp::Surface& newSurface = newBsp.surfaces[size_t(surfaceIndex)];
    std::vector<MeshVertex> vertices;
    vertices.reserve(size_t(oldSurface.numVerts));
    for (int i = 0; i < oldSurface.numVerts; ++i)
        vertices.push_back(meshVertex(oldBsp.drawVerts[size_t(oldSurface.firstVert + i)],
                                      newBsp.drawVerts[size_t(newSurface.firstVert + i)]));

    if (oldSurface.surfaceType == bsp::SurfaceFlare) return {};
    if (oldSurface.surfaceType == bsp::SurfacePatch)
        return patchMesh(vertices, oldSurface.patchWidth, oldSurface.patchHeight);

    SurfaceMesh mesh;
    mesh.vertices = std::move(vertices);
    const int triangleIndexes = oldSurface.numIndexes - oldSurface.numIndexes % 3;
    mesh.indices.reserve(size_t(triangleIndexes));
    for (int i = 0; i < triangleIndexes; ++i)
        mesh.indices.push_back(uint32_t(oldBsp.drawIndexes[size_t(oldSurface.firstIndex + i)]));
    return mesh;
}

bool buriedInSolid(const bsp::Bsp& bsp, const MeshVertex& point) {
    const glm::vec3 normal = bsp::safeNormalize(point.normal);
    if (normal == glm::vec3(0.0f)) return false;
    return bsp::insideSolidBrush(bsp, point.position + normal * kBuriedTestLift, bsp::BrushKind::OpaqueSolid);
}

glm::vec3 meshCentroid(const SurfaceMesh& mesh) {
    glm::dvec3 weighted(0.0);
    double totalArea = 0;
    for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3) {
        const glm::dvec3 a = mesh.vertices[mesh.indices[i]].position;
        const glm::dvec3 b = mesh.vertices[mesh.indices[i + 1]].position;
        const glm::dvec3 c = mesh.vertices[mesh.indices[i + 2]].position;
        const double area = 0.5 * glm::length(glm::cross(b - a, c - a));
        weighted += area * (a + b + c) / 3.0;
        totalArea += area;
    }
    if (totalArea > 0) return glm::vec3(weighted / totalArea);
    glm::dvec3 sum(0.0);
    for (const MeshVertex& vertex : mesh.vertices)
        sum += glm::dvec3(vertex.position);
    return mesh.vertices.empty() ? glm::vec3(0.0f) : glm::vec3(sum / double(mesh.vertices.size()));
}

LuxelRect luxelRect(const bsp::Bsp& bsp, int surfaceIndex) {
    const bsp::Surface& surface = bsp.surfaces[size_t(surfaceIndex)];
    LuxelRect rect;
    rect.page = surface.lightmapNum;

    // Texel-centre space: texel i's centre is at i. The slack absorbs float noise in coordinates meant to
    // sit exactly on a centre, so a neighbour's texel is not pulled in with a weight of 1e-7.
    constexpr float kSlack = 1e-3f;
    glm::vec2 low(std::numeric_limits<float>::max()), high(std::numeric_limits<float>::lowest());
    for (int i = 0; i < surface.numVerts; ++i) {
        const float* coordinate = bsp.drawVerts[size_t(surface.firstVert + i)].lightmap;
        const glm::vec2 texel(coordinate[0] * float(bsp::kLightmapSize) - 0.5f,
                              coordinate[1] * float(bsp::kLightmapSize) - 0.5f);
        if (!std::isfinite(texel.x) || !std::isfinite(texel.y)) continue;
        low = glm::min(low, texel);
        high = glm::max(high, texel);
    }
    if (low.x <= high.x && low.y <= high.y) {
        const int last = bsp::kLightmapSize - 1;
        const int x0 = std::min(texelIndex(std::floor(low.x + kSlack)), last);
        const int y0 = std::min(texelIndex(std::floor(low.y + kSlack)), last);
        const int x1 = std::max(texelIndex(std::ceil(high.x - kSlack)), x0);
        const int y1 = std::max(texelIndex(std::ceil(high.y - kSlack)), y0);
        rect.x = x0;
        rect.y = y0;
        rect.width = x1 - x0 + 1;
        rect.height = y1 - y0 + 1;
        return rect;
    }
    const bool fieldsInside = surface.lightmapWidth > 0 && surface.lightmapHeight > 0 &&
                              surface.lightmapX >= 0 && surface.lightmapY >= 0 &&
                              surface.lightmapX <= bsp::kLightmapSize - surface.lightmapWidth &&
                              surface.lightmapY <= bsp::kLightmapSize - surface.lightmapHeight;
    if (fieldsInside) {
        rect.x = surface.lightmapX;
        rect.y = surface.lightmapY;
        rect.width = surface.lightmapWidth;
        rect.height = surface.lightmapHeight;
    }
    return rect;
}

LightmapSampler::LightmapSampler(const bsp::Bsp& bsp, int surfaceIndex)
    : page_(bsp.lightmaps.data() +
            size_t(bsp.surfaces[size_t(surfaceIndex)].lightmapNum) * bsp::kLightmapBytes),
      rect_(luxelRect(bsp, surfaceIndex)) {}

glm::vec3 LightmapSampler::luxel(int x, int y) const {
    const uint8_t* texel = page_ + (size_t(y) * bsp::kLightmapSize + size_t(x)) * 3;
    return {texel[0], texel[1], texel[2]};
}

glm::vec3 LightmapSampler::sample(glm::vec2 pageCoordinate) const {
    // Texel centres sit at (i + 0.5) / size; clamping first also keeps huge coordinates out of int range.
    const float lastX = float(rect_.x + rect_.width - 1);
    const float lastY = float(rect_.y + rect_.height - 1);
    const float x = clampToRange(pageCoordinate.x * float(bsp::kLightmapSize) - 0.5f, float(rect_.x), lastX);
    const float y = clampToRange(pageCoordinate.y * float(bsp::kLightmapSize) - 0.5f, float(rect_.y), lastY);
    const int x0 = int(std::floor(x));
    const int y0 = int(std::floor(y));
    const int x1 = std::min(x0 + 1, rect_.x + rect_.width - 1);
    const int y1 = std::min(y0 + 1, rect_.y + rect_.height - 1);
    const float fx = x - float(x0);
    const float fy = y - float(y0);
    const glm::vec3 top = luxel(x0, y0) * (1.0f - fx) + luxel(x1, y0) * fx;
    const glm::vec3 bottom = luxel(x0, y1) * (1.0f - fx) + luxel(x1, y1) * fx;
    return top * (1.0f - fy) + bottom * fy;
}

int triangleSubdivisions(const MeshVertex& a, const MeshVertex& b, const MeshVertex& c,
                         float samplesPerLuxel) {
    const auto longestEdge = [&](glm::vec2 pa, glm::vec2 pb, glm::vec2 pc) {
        return std::max({glm::length(pb - pa), glm::length(pc - pb), glm::length(pa - pc)});
    };
    const float luxels =
        float(bsp::kLightmapSize) * std::max(longestEdge(a.oldLightmap, b.oldLightmap, c.oldLightmap),
                                             longestEdge(a.newLightmap, b.newLightmap, c.newLightmap));
    const float wanted = std::ceil(luxels * samplesPerLuxel);
    if (!(wanted >= 1.0f)) return 1; // also catches NaN
    return int(std::min(wanted, float(kMaxTriangleSubdivisions)));
}

MeshVertex interpolate(const MeshVertex& a, const MeshVertex& b, const MeshVertex& c, float s, float t) {
    const float r = 1.0f - s - t;
    MeshVertex result;
    result.position = a.position * r + b.position * s + c.position * t;
    result.oldLightmap = a.oldLightmap * r + b.oldLightmap * s + c.oldLightmap * t;
    result.newLightmap = a.newLightmap * r + b.newLightmap * s + c.newLightmap * t;
    result.oldColour = a.oldColour * r + b.oldColour * s + c.oldColour * t;
    result.newColour = a.newColour * r + b.newColour * s + c.newColour * t;
    result.normal = a.normal * r + b.normal * s + c.normal * t;
    return result;
}

} // namespace q3l::diff
