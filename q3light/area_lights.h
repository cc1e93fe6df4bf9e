// The area lights of a map's emitting surfaces (q3map_surfacelight), made as q3map2 makes them
// (CreateSurfaceLights → RadSubdivideDiffuseLight): each index triangle of a planar surface or soup, each
// quad of a patch's mesh (two triangles where the quad is not flat), is clipped by axis planes through the
// middle of its bounds until no side of the bounds exceeds q3map_lightSubdivide (999 by default), and each
// piece becomes an AreaLight (lights.h); a backsplash copy of each piece, `distance` in front and facing
// back, shines onto the emitter and what stands around it. See docs/lighting.md.
#pragma once

#include <functional>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "bsp/bsp.h"
#include "q3light/lights.h"
#include "q3light/scene.h"

namespace q3l {

// Appends the pieces of every emitting surface and their backsplash copies to set.areas, with their PVS
// clusters and envelopes (set.areaCutoff must be set). Pieces whose origin stays in solid are dropped, as
// q3map2 drops them.
void addAreaLights(LightSet& set, const Scene& scene, const LightSettings& settings);

// Where an area light's contribution stops counting (its envelope, map units from its origin). With
// q3map2's -fast tolerance (`q3map2Search`): its own search, the first distance from 100 units on, in steps
// of 10 along the normal, where the form factor times the value is at or under `cutoff`. Otherwise a bound:
// F ≤ A / (π (d − r)²) from anywhere (d from the centroid).
float envelopeOf(const AreaLight& light, float cutoff, bool q3map2Search);

// The bounce's extra test (RadSubdivideDiffuseLight's colour gradient): a piece for which `split` returns
// true is cut again at half the side, down to `smallestSide`.
struct PieceRefinement {
    std::function<bool(std::span<const glm::vec3> polygon)> split;
    float smallestSide = 64.0f;
    explicit operator bool() const { return bool(split); }
};

// The pieces q3map2 cuts a surface into (RadSubdivideDiffuseLight): its index triangles or patch-mesh quads,
// clipped until no side of their bounds exceeds `largestSide` (and, with `finer`, further where it asks),
// each as an AreaLight of `value` (colour the material's emitColor, no cluster, no envelope); pieces under
// one square unit are left out. Surface lights take q3map_lightSubdivide; the bounce's lights 256 units.
std::vector<AreaLight> surfacePieces(const bsp::Bsp& bsp, int surface, const SurfaceMaterial& material,
                                     float largestSide, float value, const PieceRefinement* finer = nullptr);

// q3map2's mesh of a patch (TessellatedMesh): the biquadratic surface at 2^(iterations + 1) uniform
// parameter steps per 3×3 subpatch side, then every inner row and column of vertices that lies within 0.1
// units of the line through its neighbours removed. Row-major: vertex (column c, row r) at r · columns + c.
struct PatchGrid {
    int columns = 0, rows = 0;
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3>
        normals; // unit: q3map2's subdivided control normals, not the surface's (area_lights.cpp)
};
PatchGrid q3map2PatchGrid(std::span<const bsp::DrawVert> controls, int width, int height, int iterations);

} // namespace q3l
