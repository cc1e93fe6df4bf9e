// The --report folder: index.html with the summary table, the worst surfaces' lightmaps old / new / heat
// map side by side, every lightmap page, and a top-down heat map of the whole map.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "bsp/bsp.h"
#include "q3light/diff/lighting_diff.h"

namespace q3l::diff {

struct HtmlReportOptions {
    std::string oldPath; // shown in the page
    std::string newPath;
    std::vector<std::string> violations; // limitViolations' lines
    int worstSurfaces = 12;              // how many of the worst surfaces get images
    int cropScale = 4;                   // nearest-neighbour upscaling of the worst surfaces' luxel crops
    int mapLongSide = 1024;              // top-down heat map, pixels on its long side
    float samplesPerLuxel = 1.0f;        // as DiffOptions::samplesPerLuxel
};

// Writes DIRECTORY/index.html and the PNG images it references, creating the folder. The report must come
// from compareLighting(oldBsp, newBsp, ...). Throws bsp::FormatError naming the file that failed.
void writeHtmlReport(const std::string& directory, const bsp::Bsp& oldBsp, const bsp::Bsp& newBsp,
                     const DiffReport& report, const HtmlReportOptions& options);

// Heat-map colour (RGB) of a difference magnitude in 0..255 units: dark at 0, blue at half the threshold,
// green at the threshold, yellow at twice, red from four times on.
std::array<uint8_t, 3> heatColour(float magnitude, double threshold);

} // namespace q3l::diff
