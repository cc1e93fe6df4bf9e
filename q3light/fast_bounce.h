// q3map2's -fast cut-off of bounced light (its "fastbounce", set by -fast, -faster and -fastbounce).
//
// q3map2 re-emits each bounce through area lights, one per piece of every reflecting surface: its index
// triangles or patch-mesh quads, clipped by axis planes through the middle of their bounds until no side
// exceeds 256 units (or the shader's q3map_lightSubdivide). With fastbounce it drops each piece's
// contribution to a point where the piece's form factor F from there, times the light's value
// 562.5 · q3map_bounceScale · bounceScale, is at or under its falloff tolerance (1.0). The cut is
// geometric: the same in every bounce and whatever the light, so the solver stays linear in the light.
// With the defaults (bounceScale 0.25) a piece counts only where F > 1/140.6: far and small pieces (the
// slivers of -meta triangulation) add nothing, and q3map2's -fast bounce is about half its full one.
//
// The Monte Carlo solver (bounce.h) mimics it ray by ray: a ray that joins a point x of a surface to a
// point y of another (shot from x and landing on y, or gathered from y and seeing x) counts only where q3map2
// keeps the contribution at y of the piece that holds x. Its expectation is then q3map2's sum over the
// pieces it keeps. q3map2 also halves a piece again (down to 64 units) where the light it re-emits varies
// strongly over it: (max − min) · max > 0.75 in a channel of ρ · L / 255 over its sample points (its
// colour gradient test, which only luxels brighter than white pass: near hot spots). The cut takes that
// from the light each bounce re-emits, with the material's mean reflectance for the texture's colour, so
// the pieces and the cut can differ from bounce to bounce. Not mimicked: the envelope (a coarser form of
// the same cut) and q3map_noFast. See docs/radiosity.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "q3light/lights.h"
#include "q3light/radiosity_patches.h"
#include "q3light/scene.h"

namespace q3l {

// The side q3map2 cuts a surface's bounce lights to when its shader sets no q3map_lightSubdivide, the
// smallest side its colour-gradient test halves them to, and the gradient that asks for it.
constexpr float kBounceLightSubdivide = 256.0f;
constexpr float kBounceLightSmallest = 64.0f;
constexpr float kBounceLightMaxGradient = 0.75f;
// q3map2's bounce light value per unit of q3map_bounceScale × bounceScale: RADIOSITY_VALUE 500 × 0.375 ×
// formFactorValueScale 3 (the same 562.5 as in the effective reflectance).
constexpr float kBounceLightValue = 562.5f;

// q3map2's RadSample points of a polygon (a bounce light's piece): in each triangle of its fan, the
// barycentric blends (i, j, k) / (i + j + k) for i, j, k in 1..5, at most 150 that count: `visit(point)`
// returns whether the point counted (q3map2 counts those over a mapped luxel).
template <typename Visit> void radSamplePoints(std::span<const glm::vec3> polygon, Visit&& visit) {
    constexpr int kGranularity = 6, kMaxSamples = 150;
    int samples = 0;
    for (size_t v = 1; v + 1 < polygon.size(); ++v)
        for (int i = 1; i < kGranularity; ++i)
            for (int j = 1; j < kGranularity; ++j)
                for (int k = 1; k < kGranularity; ++k) {
                    if (samples >= kMaxSamples) return;
                    const float sum = float(i + j + k);
                    if (visit((polygon[0] * float(i) + polygon[v] * float(j) + polygon[v + 1] * float(k)) /
                              sum))
                        ++samples;
                }
}

// The luxel (its index) of a projected grid under `point`: the nearest of its lattice, clamped to the
// grid; nullopt for a grid without a projection (a curved patch's).
std::optional<size_t> projectedLuxel(const LuxelGrid& grid, const glm::vec3& point);

class FastBounceCut {
  public:
    // The pieces of every surface that has patches, with q3map2's value for `bounceScale` (0.25 ×
    // -bouncescale); contributions at or under `tolerance` (0–255 units) are cut. `emitted`, when given,
    // is the light each luxel re-emits in this bounce (per grid of the patches' layout, 0–255 units before
    // the reflectance: q3map2's radiosity luxels), for the colour-gradient halving.
    FastBounceCut(const Scene& scene, const PatchSet& patches, float bounceScale, float tolerance,
                  const std::vector<std::vector<glm::vec3>>* emitted = nullptr);

    // The piece that holds `point` of patch `patch` (the nearest of the pieces its bounds meet); −1 when
    // none does (its surface's pieces are all under one square unit). Pieces are numbered in surface order.
    int pieceAt(size_t patch, const glm::vec3& point) const;
    // Whether q3map2 keeps piece `piece`'s contribution at `point` of a surface with unit `normal`
    // (`twoSided`: lit from both sides). False for piece −1.
    bool keeps(int piece, const glm::vec3& point, const glm::vec3& normal, bool twoSided) const;

    // Whether the cut of a later bounce that re-emits `emitted` (as for the constructor) is this one, piece
    // for piece: q3map2 halves pieces only where the re-emitted light passes white, which later bounces
    // seldom reach, so their cut is mostly the first one's and need not be built again.
    bool cutsAsFor(const Scene& scene, const PatchSet& patches, float bounceScale,
                   const std::vector<std::vector<glm::vec3>>& emitted) const;

    size_t pieceCount() const { return pieces_.size(); }
    // Piece `piece` as q3map2's bounce light (value 562.5 · q3map_bounceScale · bounceScale, white, no
    // cluster, no envelope).
    AreaLight light(size_t piece) const;
    size_t bytes() const;

  private:
    struct Piece {
        uint32_t firstVertex = 0;
        uint32_t vertexCount = 0;
        glm::vec3 normal{0.0f};     // unit: the mean of the vertex normals (q3map2's emitting side)
        float dist = 0.0f;          // normal · origin, the origin one unit in front of the bounds' centre
        glm::vec3 origin{0.0f};     // the bounds' centre plus the normal
        float value = 0.0f;         // 562.5 · q3map_bounceScale · bounceScale
        glm::vec3 centroid{0.0f};   // of the vertices
        float radius = 0.0f;        // largest distance from the centroid to a vertex
        glm::vec3 faceNormal{0.0f}; // unit, from the vertices' winding (for the point-in-piece test)
        float area = 0.0f;          // square map units
        bool twoSided = false;      // emits to both sides (cull none, fog)
        int surface = -1;
    };
    // The piece of a bounce light, its vertices appended to `vertices`.
    static Piece pieceOf(const AreaLight& light, std::vector<glm::vec3>& vertices);
    // How far `point` lies outside `piece` (0 inside), along its plane and off it.
    float outside(const Piece& piece, const glm::vec3& point) const;

    float tolerance_ = 1.0f;
    std::vector<Piece> pieces_;
    std::vector<glm::vec3> vertices_;
    // Per patch: the pieces of its surface whose bounds meet the patch's (patchPieces_[start[p],
    // start[p+1])).
    std::vector<uint32_t> patchPieceStart_, patchPieces_;
};

} // namespace q3l
