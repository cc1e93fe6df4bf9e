// Lightmap seams: where two surfaces meet, each has its own grid, and the engine filters each grid on its
// own side of the edge; luxels that lie at the same place on both sides must hold the same light or the
// edge shows a step. Coplanar neighbours of one raw lightmap share luxel centres (its lattice,
// lightmap_alloc.h; neighbours in different raw lightmaps only where their lattices coincide), and a luxel
// whose footprint merely touches a surface is mapped on it, so both grids hold the luxels on both sides of
// the edge. Those past the edge in the open are sampled at their lattice centre and agree already
// (sampleAtLatticeCentres); those against a wall, and supersamples that are not open on the lattice, are
// sampled on their own surface, at different points. Stitching sets every such luxel to the mean of all
// luxels at the same point:
//
//   seam point: LuxelGrid::latticeCentre: planar/soup grids: worldOrigin + i·sVector + j·tVector moved
//               along the projection axis onto the grid's plane; patches: the luxel position
//   a matches b  when they are in different grids, |p_a − p_b| ≤ 0.01 · min(ss_a, ss_b) and n_a · n_b ≥ 0.98
//   light_a ← (light_a + Σ_matches light_b) / (1 + matches)       (from the values before stitching)
//
//   and the two luxels' sample points see each other (`connected`): surfaces that share a lattice point
//   across a thin wall (a floor on each side of a 2-unit brush) must not average light through it.
//
// Only luxels within two luxels of their grid's unmapped border take part (no others can match). Luxels of
// grids with different sample sizes or projection axes rarely coincide and are left as they are. Runs after
// bounce (and dirt), before vertex light.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <glm/vec3.hpp>

#include "q3light/lightmap_alloc.h"

namespace q3l {

struct SeamStats {
    uint64_t candidates = 0; // border luxels considered
    uint64_t stitched = 0;   // luxels that matched at least one luxel of another grid
};

// Whether light may flow between two luxels: called with each one's sample position and normal. Must be
// thread-safe and symmetric.
using SeamConnected = std::function<bool(const glm::vec3& pointA, const glm::vec3& normalA,
                                         const glm::vec3& pointB, const glm::vec3& normalB)>;

// Stitches `light` (per grid, in layout order) in place. Without `connected`, every match is stitched.
SeamStats stitchSeams(const LightmapLayout& layout, std::vector<std::vector<glm::vec3>>& light,
                      const SeamConnected& connected = {});

} // namespace q3l
