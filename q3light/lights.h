// The lights of a map, built from the light entities, the sky shaders and the emitting surfaces.
//
// Units: every contribution is in q3map2's lightmap units (0–255 before gamma/compensate), linear.
//   point light     E = photons · cosθ / max(d, 16)²         photons = light · pointScale · scale
//   linear light    E = max(0, photons / 8000 · cosθ − fade · d)
//   sun             E = intensity · cosθ                     where the ray toward the sun reaches sky
//   area light      E = 3 · areaScale · V · F(p → polygon)   F the exact point-to-polygon form factor
// See docs/lighting.md.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "q3light/options.h"
#include "q3light/scene.h"

namespace q3l {

struct PointLight {
    glm::vec3 origin{0.0f}; // map units
    glm::vec3 color{1.0f};  // largest channel 1
    float photons = 0.0f;   // light · pointScale · scale
    bool linear = false;    // spawnflags 1
    bool noAngle = false;   // spawnflags 2: no cosθ term
    float fade = 1.0f;      // linear falloff per map unit
    bool spot = false;
    glm::vec3 spotDirection{0.0f, 0.0f, -1.0f}; // unit, from the light toward its target
    float spotRadiusByDistance = 0.0f;          // cone radius per unit of distance along the axis
    float envelope = 0.0f;                      // beyond this distance the contribution is under the cut-off
    int cluster = -1; // PVS cluster of the origin (-1: outside or in solid: never culled)
};

struct SunLight {
    glm::vec3 direction{0.0f, 0.0f, 1.0f}; // unit, toward the sun
    glm::vec3 color{1.0f};                 // largest channel 1
    float intensity = 0.0f;                // E for a surface facing the sun
};

struct AreaLight {
    glm::vec3 vertices[3];  // a triangle of the emitting surface, map units
    glm::vec3 normal{0.0f}; // unit, the side it emits to
    glm::vec3 centroid{0.0f};
    float area = 0.0f;     // square map units
    float radius = 0.0f;   // largest distance from the centroid to a vertex
    glm::vec3 color{1.0f}; // largest channel 1
    float value = 0.0f;    // 3 · areaScale · V · scale: E = value · F
    float envelope = 0.0f; // beyond this distance from the centroid, under the cut-off
    // The cut-off applies to the whole emitting surface, not to each piece: a piece is skipped where its
    // value is under cutoff · area / surfaceArea, so the pieces of one surface drop at most `cutoff`.
    float cutoffShare = 1.0f; // area / surfaceArea
    int surface = -1;
    int cluster = -1;
};

// A whole emitting surface. Far from it (beyond 2 radii) it is evaluated at once — the exact form factor
// of its own triangles, one shadow ray. Nearer, each triangle is split 4-way on the fly, recursively,
// while a piece is closer than 2 of its radii, down to `lightSubdivide`: the form factor stays exact and
// the shadow rays grow with the log of the emitter's size over the distance, not with its area.
struct AreaEmitter {
    int surface = -1;
    glm::vec3 centroid{0.0f};
    glm::vec3 normal{0.0f}; // area-weighted mean normal (unit; planar: the plane's)
    glm::vec3 mins{0.0f}, maxs{0.0f};
    float area = 0.0f;
    float radius = 0.0f; // bounding sphere about the centroid
    glm::vec3 color{1.0f};
    float value = 0.0f;    // as AreaLight::value
    float envelope = 0.0f; // distance from the bounding box beyond which E < cut-off
    int cluster = -1;
    bool planar = true;
    uint32_t firstPiece = 0, pieceCount = 0;       // in LightSet::areas
    uint32_t firstTriangle = 0, triangleCount = 0; // in LightSet::emitterTriangles (unsubdivided)
    // The outline (edges used by one triangle only, in triangle winding). Interior edges cancel in the
    // contour integral, so F over the outline equals the sum over the triangles wherever no triangle
    // needs clipping and (curved emitters) every triangle faces the point.
    uint32_t firstEdge = 0, edgeCount = 0; // in LightSet::emitterEdges
    float finestEdge = 120.0f; // pieces are not split below this edge length (q3map_lightSubdivide)
    bool backsplash = false;   // the backsplash copy of its surface's emitter
};

// A near-field piece of an emitter triangle (see AreaEmitter): what the per-point subdivision needs of
// it, computed once. Its two halves (bisected at the longest edge) are at `child` and `child + 1`; -1:
// not precomputed (a leaf of the split, or past the node budget: then split on the fly).
struct EmitterPiece {
    glm::vec3 v[3];
    glm::vec3 centre{0.0f};
    glm::vec3 crossNormal{0.0f}; // cross(v1 − v0, v2 − v0): 2 × area × unit normal
    float area = 0.0f;
    float radius2 = 0.0f;      // squared, from the centre to the farthest vertex
    float longestEdge2 = 0.0f; // squared
    int longestEdge = 0;       // edge k runs from v[k] to v[k + 1]
    int32_t child = -1;
};

// A sky dome (q3map_skylight V iterations), in q3map2's units: its 4(it−1)² + 1 suns of V/N each, rings of
// directions uniform in elevation up to (it − 1)/it · 90° plus one at the zenith, so an open floor
// receives ≈ 0.59 V (it = 8) and an open wall ≈ 0.23 V. docs/lighting.md gives the continuous form that
// is sampled.
struct SkyDome {
    float value = 0.0f; // V, 0–255 units
    glm::vec3 color{1.0f};
    int iterations = 2; // at least 2, as q3map2 clamps it

    int sunCount() const { return 4 * (iterations - 1) * (iterations - 1) + 1; }
    float topElevation() const { return 1.57079633f * float(iterations - 1) / float(iterations); } // radians
};

struct LightSet {
    std::vector<PointLight> points;
    std::vector<SunLight> suns;
    std::vector<AreaLight> areas; // pieces, grouped by emitter
    std::vector<AreaEmitter> emitters;
    std::vector<std::array<glm::vec3, 3>> emitterTriangles;
    std::vector<glm::vec4> emitterTrianglePlanes; // per emitterTriangles entry: unit front normal, distance
    // Near-field piece trees, one per emitterTriangles entry, rooted at emitterPieces[emitterPieceRoots[t]].
    std::vector<EmitterPiece> emitterPieces;
    std::vector<uint32_t> emitterPieceRoots;
    std::vector<std::array<glm::vec3, 2>> emitterEdges;
    // Per emitterTriangles entry, for its edge k (v[k] → v[k + 1]): the triangle (an emitterTriangles
    // index) with the same edge reversed, or -1 (the outline, and non-manifold edges). Symmetric.
    std::vector<std::array<int32_t, 3>> emitterTriangleNeighbours;
    std::vector<SkyDome> skies;
    int skySamples = 32;         // rays per sample point for sky domes
    float nearFieldSplit = 2.0f; // area-light pieces split while nearer than this many radii
    glm::vec3 ambient{0.0f};     // worldspawn _ambient × _color, added everywhere
    glm::vec3 minLight{0.0f};    // worldspawn _minlight × _color: the floor of every luxel
    glm::vec3 minVertexLight{0.0f};
    glm::vec3 minGridLight{0.0f};
    float cutoff = 0.05f; // contributions under this (0–255 units) are skipped; see envelopes
};

// Pieces precomputed per emitter triangle (breadth first, the rest split on the fly).
constexpr int kPrecomputedPiecesPerTriangle = 1024;

// A piece's geometry from its corners.
EmitterPiece makeEmitterPiece(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c);

// Builds all lights. Warns (spdlog) about lights that are malformed (NaN, negative radius) and skips them.
LightSet createLights(const Scene& scene, const LightOptions& options);

// Exact form factor from a point with unit normal n to a polygon (any winding), the polygon first
// clipped to the half-space in front of the point: F = 1/2π · Σ γ_k · n·(r_k × r_k+1)/|r_k × r_k+1|.
float pointToPolygonFormFactor(const glm::vec3& p, const glm::vec3& n, const glm::vec3* polygon, int count);

// The contour integral Σ γ_k · n·(r_k × r_k+1)/|r_k × r_k+1| of a polygon clipped to the point's front
// half-space, not yet |·|/2π: its sign says which way the polygon is wound as seen from p.
float signedContourIntegral(const glm::vec3& p, const glm::vec3& n, const glm::vec3* polygon, int count);

// The contour integral's terms, summed: add(r0, edge) per edge (r0 from the point to the edge's start,
// edge = end − start), evaluated in chunks without branches so that they run several at a time.
class ContourSum {
  public:
    explicit ContourSum(const glm::vec3& n) : n_(n) {}
    void add(const glm::vec3& r0, const glm::vec3& edge);
    float total();

  private:
    static constexpr int kChunk = 32; // a multiple of kLanes
    static constexpr int kLanes = 4;  // one SSE register of floats
    void flush();
    glm::vec3 n_;
    float sum_ = 0.0f;
    int count_ = 0;
    alignas(32) float x_[kChunk], y_[kChunk], z_[kChunk], ex_[kChunk], ey_[kChunk], ez_[kChunk];
};

// The same clipped polygon's terms added to `sum`.
void addClippedPolygon(ContourSum& sum, const glm::vec3& p, const glm::vec3& n, const glm::vec3* polygon,
                       int count);

// Form factor from a point with unit normal n to a planar polygon given by its outline edges (the
// polygon wholly in front of the point: no clipping).
float pointToOutlineFormFactor(const glm::vec3& p, const glm::vec3& n, const std::array<glm::vec3, 2>* edges,
                               int count);

// For each triangle's edge k (v[k] → v[k + 1]): the triangle with the same edge reversed (same vertex
// bits), or -1 where there is none or the edge is not manifold. Symmetric.
std::vector<std::array<int32_t, 3>> triangleNeighbours(std::span<const std::array<glm::vec3, 3>> triangles);

// Exact form factor from a point with unit normal n to the triangles of emitter `e` that face it (the
// side their winding makes the front), each clipped to the point's front half-space: curved emitters,
// and planar ones the receiver's plane cuts. Edges between two facing, unclipped triangles cancel and are
// skipped. `triangleClass`: scratch space.
float pointToFacingTrianglesFormFactor(const glm::vec3& p, const glm::vec3& n, const LightSet& set,
                                       const AreaEmitter& e, std::vector<uint8_t>& triangleClass);

// atan2 to within 1e-5 rad, several times faster than the library's (the form factor's edge terms where
// SSE is missing; lights.cpp has its four-lane twin).
float fastAtan2(float y, float x);

} // namespace q3l
