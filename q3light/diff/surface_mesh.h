// A surface as the renderer draws it, in both files at once: triangles over shared positions carrying each
// file's own lightmap coordinates and vertex colours, and bilinear lightmap lookups confined to the
// surface's luxel rectangle. Sampling the same surface points through each file's own coordinates is what
// makes the comparison independent of how the lightmaps are packed.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "bsp/bsp.h"

namespace q3l::diff {

// Patch tessellation used for sampling: segments per 3×3 subpatch edge.
constexpr int kPatchSegmentsPerSubpatch = 8;
// Upper bound on the barycentric subdivision of one triangle (n² sample points), so sliver triangles with a
// long edge cannot blow up the sample count.
constexpr int kMaxTriangleSubdivisions = 64;

struct MeshVertex {
    glm::vec3 position{};    // map units (the old file's; the geometry check bounds the difference)
    glm::vec2 oldLightmap{}; // page coordinates, 0..1, in the old file
    glm::vec2 newLightmap{}; // likewise in the new file
    glm::vec3 oldColour{};   // vertex colour RGB, 0..255, old file
    glm::vec3 newColour{};   // likewise, new file
    glm::vec3 normal{};      // the old file's vertex normal, interpolated (not unit length between vertices)
};

struct SurfaceMesh {
    std::vector<MeshVertex> vertices;
    std::vector<uint32_t> indices; // triangles, three per triangle
};

// Triangles of surface `surfaceIndex`: its index list for planar faces and triangle soups, the evaluated
// Bezier surface for patches, none for flares. Both files must have passed checkSurfaceRecords and the
// geometry check.
SurfaceMesh buildSurfaceMesh(const bsp::Bsp& oldBsp, const bsp::Bsp& newBsp, int surfaceIndex);

// A surface point is buried when the point this far in front of it (along its normal), map units, lies
// inside a solid brush.
constexpr float kBuriedTestLift = 0.25f;

// True when `point` of a surface lies inside an opaque solid brush of `bsp` (bsp/bsp_tree.h), tested
// kBuriedTestLift in front of it: the surface passes under a detail brush that the BSP stage did not clip it
// against, and no player sees it there. q3map2 keeps no luxels for such points (its pages give their place to
// other surfaces' luxels), so the lighting comparison leaves them out. False for a point without a normal.
bool buriedInSolid(const bsp::Bsp& bsp, const MeshVertex& point);

// Mean position of the mesh weighted by triangle area (the vertex mean when it has no area), map units.
glm::vec3 meshCentroid(const SurfaceMesh& mesh);

// The texel rectangle a surface's lightmap lookups are confined to: the texels whose centres span its
// vertices' lightmap coordinates (q3map2 puts the outer vertices on texel centres and leaves the
// surface's lightmapX/Y/Width/Height zero), else those fields when they lie inside the page, else the page.
struct LuxelRect {
    int page = -1;
    int x = 0, y = 0;                                            // texels
    int width = bsp::kLightmapSize, height = bsp::kLightmapSize; // texels
};
LuxelRect luxelRect(const bsp::Bsp& bsp, int surfaceIndex);

class LightmapSampler {
  public:
    // The surface's lightmapNum must index a page of `bsp` (checkSurfaceRecords ensures it).
    LightmapSampler(const bsp::Bsp& bsp, int surfaceIndex);

    // Bilinear RGB (0..255 per channel) at page coordinates (0..1). The lookup position is clamped to the
    // rectangle's texel centres so neighbouring surfaces in the page never bleed in.
    glm::vec3 sample(glm::vec2 pageCoordinate) const;
    // The stored luxel, texel coordinates inside the page.
    glm::vec3 luxel(int x, int y) const;
    const LuxelRect& rect() const { return rect_; }

  private:
    const uint8_t* page_;
    LuxelRect rect_;
};

// Barycentric subdivisions for a triangle: the longest edge, measured in luxels in either file, times
// `samplesPerLuxel`, rounded up, within [1, kMaxTriangleSubdivisions].
int triangleSubdivisions(const MeshVertex& a, const MeshVertex& b, const MeshVertex& c,
                         float samplesPerLuxel);

// Linear interpolation of every vertex attribute: a (1 - s - t) + b s + c t.
MeshVertex interpolate(const MeshVertex& a, const MeshVertex& b, const MeshVertex& c, float s, float t);

// Visits the centroids of the n² cells of a triangle's n-fold barycentric subdivision (uniform over its
// area, no point twice).
template <typename Visit>
void forEachCellCentroid(const MeshVertex& a, const MeshVertex& b, const MeshVertex& c, int n, Visit&& visit) {
    const float step = 1.0f / float(n);
    for (int row = 0; row < n; ++row) {
        for (int column = 0; row + column < n; ++column) {
            // Cell with corners (row, column), (row+1, column), (row, column+1) in grid units.
            visit(interpolate(a, b, c, (float(row) + 1.0f / 3.0f) * step, (float(column) + 1.0f / 3.0f) * step));
            // The inverted cell beside it, where one fits.
            if (row + column + 2 <= n)
                visit(interpolate(a, b, c, (float(row) + 2.0f / 3.0f) * step,
                                  (float(column) + 2.0f / 3.0f) * step));
        }
    }
}

// The same with n from triangleSubdivisions.
template <typename Visit>
void forEachTriangleSamplePoint(const MeshVertex& a, const MeshVertex& b, const MeshVertex& c,
                                float samplesPerLuxel, Visit&& visit) {
    forEachCellCentroid(a, b, c, triangleSubdivisions(a, b, c, samplesPerLuxel), visit);
}

// Visits the sample points of a mesh: every vertex once, then each triangle's cell centroids.
template <typename Visit>
void forEachSamplePoint(const SurfaceMesh& mesh, float samplesPerLuxel, Visit&& visit) {
    for (const MeshVertex& vertex : mesh.vertices)
        visit(vertex);
    for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3)
        forEachTriangleSamplePoint(mesh.vertices[mesh.indices[i]], mesh.vertices[mesh.indices[i + 1]],
                                   mesh.vertices[mesh.indices[i + 2]], samplesPerLuxel, visit);
}

} // namespace q3l::diff
