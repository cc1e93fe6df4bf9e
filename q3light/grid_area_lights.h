// Area lights as q3map2's light grid takes them (light.cpp LightContributionToPoint, light_bounce.cpp
// RadSubdivideDiffuseLight). Each triangle of an emitting surface is a light of its own, halved at its
// bounding box's middle while the box is wider than q3map_lightSubdivide (999 units by default), with its
// origin at the box's centre 1 unit off the surface. A cell point p receives from a piece
//   E = value · F(p', d, piece)
// where d is the unit direction from p to the piece's origin (a model facing the piece), p' is p pushed to
// 8 units in front of the piece's plane when it lies within 8 units of it, and F is q3map2's point-to-
// polygon form factor, not clipped to the hemisphere (polygons behind count negative, a negative total
// nothing). Points more than 1 unit behind the plane get nothing. Beyond 5 of its radii a piece is a point
// source, F = A cosθr cosθe / (π r²) within about 4 % (as lights.h's emitters). So cells next to a lamp, and
// cells on the ceiling a lamp is set in, get the light q3map2's do, and each piece arrives from its own
// direction (its share of the cell's ambient).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "q3light/direct.h"
#include "q3light/lights.h"
#include "q3light/scene.h"

namespace q3l {

class SampleSpace;

// q3map2's default q3map_lightSubdivide for surface lights, map units.
constexpr float kDefaultGridLightSubdivide = 999.0f;

struct GridAreaPiece {
    std::vector<glm::vec3> winding; // convex, in the emitter triangle's winding
    glm::vec3 origin{0.0f};         // box centre, 1 unit in front of the plane
    glm::vec3 normal{0.0f};         // unit, the side it emits to
    float planeDist = 0.0f;         // normal · origin
    glm::vec3 centroid{0.0f};       // of the winding
    float area = 0.0f;              // square map units
    float radius = 0.0f;            // farthest vertex from the centroid
    int cluster = -1;               // PVS cluster of the origin (-1: unknown, not culled)
};

class GridAreaLights {
  public:
    GridAreaLights(const Scene& scene, const LightSet& lights, const SampleSpace& space);

    // The arrivals of the candidate emitters at each of `points` (whose PVS clusters are `clusters`),
    // point indices as given, shadow rays started as `start` says (DirectLighting::ShadowStart). Pieces
    // that give a point `dropAtOrBelow` or less (q3map2's -fast cut-off; 0: none), or less than the light
    // set's cut-off, are dropped before their shadow ray.
    void arrivals(std::span<const glm::vec3> points, std::span<const int> clusters,
                  const std::vector<uint32_t>& emitters, const RayTracer& tracer,
                  const DirectLighting::ShadowStart* start, float dropAtOrBelow,
                  std::vector<DirectLighting::LightArrival>& out, DirectStats& stats) const;

    size_t pieceCount() const { return pieces_.size(); }
    std::span<const GridAreaPiece> piecesOf(uint32_t emitter) const {
        return std::span(pieces_).subspan(first_[emitter], first_[emitter + 1] - first_[emitter]);
    }

  private:
    const Scene& scene_;
    const LightSet& lights_;
    std::vector<GridAreaPiece> pieces_;
    std::vector<uint32_t> first_; // per emitter, its first piece; one more at the end
};

// q3map2's PointToPolygonFormFactor: 1/2π Σ γ_k · n·(u_k × u_k+1)/|u_k × u_k+1| over the polygon's edges
// (u_k the unit vectors to its vertices), without clipping; signed by the polygon's winding as seen from p.
float unclippedFormFactor(const glm::vec3& p, const glm::vec3& n, std::span<const glm::vec3> polygon);

} // namespace q3l
