// Regression comparison of a map's lighting, old against new, on the surfaces rather than in the lightmap
// pages: every lightmapped surface is sampled at the same surface points through each file's own vertex
// lightmap coordinates, so a re-packed lightmap compares equal. Vertex colours and the light grid are
// compared separately.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "bsp/bsp.h"
#include "q3light/diff/diff_stats.h"
#include "q3light/diff/luxel_noise.h"

namespace q3l::diff {

struct DiffOptions {
    double threshold = 8.0;          // 0..255 units; values off by more count in DiffFigures::shareOver
    float positionTolerance = 0.01f; // map units; vertices further apart mean the geometry differs
    float samplesPerLuxel = 1.0f;    // sample spacing along a triangle's longest edge, per luxel
    std::string oldName = "old";     // how messages name the files
    std::string newName = "new";
};

enum class SurfaceLighting { Lightmap, Vertex };
const char* lightingName(SurfaceLighting lighting); // "lightmap", "vertex"

struct SurfaceDiff {
    int surface = -1;
    std::string shader;
    SurfaceLighting lighting = SurfaceLighting::Lightmap;
    glm::vec3 centroid{}; // area-weighted, map units
    int32_t oldLightmapNum = bsp::kLightmapNone;
    int32_t newLightmapNum = bsp::kLightmapNone;
    DiffFigures figures;
    uint64_t buriedSamples = 0; // lightmap sample points buried in solid, not in `figures`
};

// A surface lightmapped in one file and not in the other.
struct LightingMismatch {
    int surface = -1;
    std::string shader;
    glm::vec3 centroid{};
    int32_t oldLightmapNum = bsp::kLightmapNone;
    int32_t newLightmapNum = bsp::kLightmapNone;
};

// Light grid direction differences in degrees, over cells with directed light in both files.
struct DirectionFigures {
    uint64_t cells = 0;
    double meanDegrees = 0;
    double maxDegrees = 0;
    double p99Degrees = 0;
};

struct GridDiff {
    size_t oldCells = 0;
    size_t newCells = 0;
    bool comparable = true;     // false when the cell counts differ (then nothing else is filled in)
    uint64_t cellsCompared = 0; // cells not black in both files (all-black cells sit inside walls)
    DiffFigures ambient;        // 3 values a cell, 0..255
    DiffFigures directed;
    DirectionFigures direction;
};

struct DiffReport {
    double threshold = 8.0;
    int oldPages = 0, newPages = 0;
    // Luxel-scale noise of each file's lightmaps: over each surface's lightmap rectangle (the figure of
    // ../shared/peer/noise.py) and within the surfaces' own texels (luxel_noise.h).
    LuxelNoise oldNoise, newNoise, oldNoiseWithin, newNoiseWithin;
    DiffFigures lightmap; // every sample of every surface lightmapped in both files, but buried ones
    // Lightmap samples left out because they are buried in solid (surface_mesh.h, buriedInSolid), and the
    // lightmapped surfaces wholly buried (not in `surfaces`).
    uint64_t buriedSamples = 0;
    int buriedSurfaces = 0;
    DiffFigures vertex; // vertex colours of the surfaces lit by vertex (not lightmapped) in both files
    GridDiff grid;
    std::vector<SurfaceDiff> surfaces;        // every compared surface, by surface index
    std::vector<size_t> worst;                // indexes into `surfaces` with RMSE > 0, worst RMSE first
    std::vector<LightingMismatch> mismatches; // by surface index
};

// The two files do not hold the same geometry; what() says where they first differ.
class GeometryMismatchError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

// Throws bsp::FormatError when a file's records are unusable and GeometryMismatchError when the geometry
// differs. Deterministic: the same inputs give the same figures bit for bit.
DiffReport compareLighting(const bsp::Bsp& oldBsp, const bsp::Bsp& newBsp, const DiffOptions& options = {});

// Pass/fail limits. With neither given, passing means no value differs by more than the threshold.
struct PassLimits {
    std::optional<double> maxRmse; // 0..255 units, applied to lightmap, vertex and grid colour figures
    std::optional<double> minPsnr; // dB, likewise
};

// Why the comparison fails the limits, one line each; empty when it passes. Lighting mismatches and
// light grids of different sizes always fail.
std::vector<std::string> limitViolations(const DiffReport& report, const PassLimits& limits);

// Direction to the light stored in a grid cell, decoded as the engine does (unit vector).
glm::dvec3 gridDirection(const bsp::GridPoint& cell);

} // namespace q3l::diff
