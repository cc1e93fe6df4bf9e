// Phong shading: smoothed vertex normals for surfaces whose shader has q3map_shadeAngle A (or all
// surfaces, with a global shade angle), so that light interpolated across faceted geometry (a cylinder of
// brush faces, a model) shows no facet steps.
//
// Each vertex of a smoothed planar or triangle-soup surface gets the normalised sum, over the triangle
// corners at the same position (within 0.01 units) whose face normal is within A of the vertex's own
// normal, of face normal × triangle area × corner angle. Corners of surfaces that are not smoothed do not
// take part. Patches (Bezier) keep their normals: the lightmap takes theirs from the surface derivatives.
// The lightmap allocator interpolates luxel normals from the vertex normals, so lighting follows.
#pragma once

#include <span>

#include "bsp/bsp.h"
#include "q3light/scene.h"

namespace q3l {

// Vertices farther apart than this (map units) are not the same vertex.
constexpr float kCoincidentVertexDistance = 0.01f;

// A surface's shade angle in degrees: its shader's q3map_shadeAngle, else `globalShadeAngleDegrees`
// (0: not smoothed).
float shadeAngleOf(const SurfaceMaterial& material, float globalShadeAngleDegrees);

// Rewrites the vertex normals of every smoothed surface (materials: one per BSP surface). Returns the
// number of vertices whose normal changed. Deterministic for any thread count.
int smoothNormals(bsp::Bsp& bsp, std::span<const SurfaceMaterial> materials, float globalShadeAngleDegrees);
inline int smoothNormals(bsp::Bsp& bsp, const Scene& scene, float globalShadeAngleDegrees) {
    return smoothNormals(bsp, scene.materials, globalShadeAngleDegrees);
}

} // namespace q3l
