// Every option of the light stage, in one struct passed down the phases. The command line takes
// q3map2's spelling (`-light -fast -bounce 4 -fs_basepath P maps/foo.map`), and --double-dash too.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace q3l {

struct LightOptions {
    std::string input;               // the .bsp or .map named on the command line
    std::string bspPath;             // the .bsp that is read (input with its extension replaced)
    std::string mapPath;             // the .map beside it, for light entities (may not exist)
    std::string outputPath;          // --output; default: bspPath (rewritten in place)
    std::string commandLine;         // as given, recorded in worldspawn

    // File system
    std::vector<std::string> basePaths; // -fs_basepath (repeatable); default: the input's game root
    std::string baseGame = "baseq3";    // -fs_basegame; -game quake3 → baseq3; -game oa → baseoa
    std::string game;                   // -fs_game

    // Quality
    bool fast = false;     // -fast: looser light envelopes (see docs/lighting.md), q3map2's cut-off not copied
    bool faster = false;   // -faster: also coarser area-light sampling
    int super = 1;         // -super N: N×N ordered supersamples per luxel
    int samples = 1;       // -samples N: N×N adaptive subsamples where neighbouring luxels differ
    bool filter = false;   // -filter: 3×3 Gaussian blur of each lightmap
    bool patchShadows = false; // -patchshadows: patches cast shadows (q3map2 default: they don't)
    float sampleSize = 16.0f;  // -samplesize: map units per luxel (default for surfaces without one)
    float minSampleSize = 1.0f; // -minsamplesize
    int lightmapSize = 128;     // -lightmapsize (only 128 is supported in this version)

    // Scales (q3map2 semantics)
    float pointScale = 7500.0f; // -pointscale: photons per unit of a light entity's "light" value
    float areaScale = 0.25f;    // -areascale: q3map2's area-light scale (0.25 by default)
    float skyScale = 1.0f;      // -skyscale
    float scale = 1.0f;         // -scale: all lights
    float backsplashFraction = 0.05f; // -backsplash F D
    float backsplashDistance = 23.0f;

    // Bounce (radiosity)
    int bounce = 0;             // -bounce N: 0 = none
    float bounceScale = 0.25f;  // -bouncescale

    // Byte conversion
    float gamma = 1.0f;      // -gamma
    float compensate = 1.0f; // -compensate
    float exposure = 0.0f;   // -exposure (0: off, clamp instead)

    // Outputs
    bool noGrid = false;    // -nogrid
    bool noVertex = false;  // -novertex
    bool noLightmaps = false; // -nolm
    bool keepLights = false;  // worldspawn _keepLights; also --keeplights

    int threads = 0;        // -threads N (0: all cores)
    bool verbose = false;   // -v

    // Options accepted for compatibility whose effect is not implemented; warned about by name.
    std::vector<std::string> unimplemented;
};

// Parses argv (argv[0] is the program). Throws std::runtime_error with a one-line message on bad usage.
// Returns nullopt when --help was printed.
std::optional<LightOptions> parseLightOptions(int argc, char** argv);

// The usage text for `q3light --help`.
std::string lightUsage();

} // namespace q3l
