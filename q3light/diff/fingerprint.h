// A lit map's lighting in a few tens of kilobytes, for parity tests against another compiler's result
// (q3map2's, recorded once by scripts/record-parity.sh) without keeping its lit BSP:
//
//   - per surface, the lightmap sampled at points fixed by the geometry alone (a barycentric grid of about
//     one point per kSampleSpacing map units on each triangle, patches tessellated as q3light diff does):
//     the mean over all of them, and up to kKeptSamples of them kept for per-point figures (PSNR);
//   - every kVertexStride-th vertex colour, of every surface, drawn or not;
//   - every kGridStride-th light grid cell, whole;
//   - the lightmap page count, the luxel noise (luxel_noise.h), the shader of each surface.
//
// A fingerprint and a lit BSP of the same geometry compare like two BSPs in `q3light diff`: the BSP is
// sampled at the fingerprint's points (found again from the geometry, whose hash must match).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json_fwd.hpp>

#include "bsp/bsp.h"
#include "q3light/diff/diff_stats.h"
#include "q3light/diff/lighting_diff.h"
#include "q3light/diff/luxel_noise.h"

namespace q3l::diff {

constexpr float kSampleSpacing = 8.0f; // map units between a triangle's sample points
constexpr size_t kKeptSamples = 12;    // per surface
constexpr size_t kVertexStride = 4;
constexpr size_t kGridStride = 16;

using Rgb = std::array<uint8_t, 3>;

struct FingerprintSurface {
    bool lightmapped = false;
    std::string shader;
    uint32_t samples = 0;  // points sampled (all of them count in the mean)
    glm::vec3 mean{0.0f};  // lightmapped: the mean of the samples, 0–255 per channel
    std::vector<Rgb> kept; // lightmapped: the kept samples, rounded
};

struct Fingerprint {
    std::string source;        // what made the lit map (tool, options), free text
    uint64_t geometryHash = 0; // of positions, indexes and surface records (geometryHash())
    int pages = 0;             // 128² lightmap pages in the BSP
    LuxelNoise noise;
    std::vector<FingerprintSurface> surfaces; // one per BSP surface
    std::vector<Rgb> vertexColours;           // drawVerts[k · kVertexStride]
    size_t gridCells = 0;                     // cells in the lump
    std::vector<bsp::GridPoint> grid;         // cells[k · kGridStride]
};

// What the light stages cannot change: vertex positions, indexes, surface types and ranges.
uint64_t geometryHash(const bsp::Bsp& bsp);

// Throws bsp::FormatError (naming `name`) when the BSP's surface records are unusable.
Fingerprint fingerprintOf(const bsp::Bsp& bsp, const std::string& name, std::string source);

nlohmann::json toJson(const Fingerprint& fingerprint);
// Throws bsp::FormatError naming `name` on a malformed document.
Fingerprint fingerprintFromJson(const nlohmann::json& json, const std::string& name);
// Files: JSON text; reads throw bsp::FormatError naming the path, writes go through a temporary file.
Fingerprint readFingerprint(const std::string& path);
void writeFingerprint(const Fingerprint& fingerprint, const std::string& path);

// `lit` against `reference` (reference is "old"). Throws GeometryMismatchError when the geometry hashes
// differ.
struct SurfaceMeanDifference {
    int surface = -1;
    std::string shader;
    bool lightmapped = false;
    uint32_t samples = 0;
    glm::vec3 difference{0.0f}; // new − old, per channel
    double maxAbs() const;
};
struct FingerprintComparison {
    DiffFigures lightmap;    // over the kept samples of surfaces lightmapped in both
    double lightmapMean = 0; // new − old over every sample point (the surfaces' means by their counts)
    DiffFigures vertex;      // over the kept vertex colours
    DiffFigures gridAmbient; // over the kept cells not black in both
    DiffFigures gridDirected;
    DirectionFigures gridDirection;
    int oldPages = 0, newPages = 0;
    LuxelNoise oldNoise, newNoise;
    std::vector<SurfaceMeanDifference> surfaces; // lightmapped in both, by |mean difference|, largest first
    std::vector<int> lightingMismatches;         // lightmapped in one only
};
FingerprintComparison compareWithFingerprint(const Fingerprint& reference, const bsp::Bsp& lit,
                                             const std::string& litName);

} // namespace q3l::diff
