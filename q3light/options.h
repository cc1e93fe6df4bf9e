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
    float minSampleSize = 1.0f; // -minsamplesize: no surface gets a smaller luxel, map units
    float sampleScale = 1.0f;   // -samplescale: multiplies every surface's sample size
    // -lightmapsize N: page side, texels (a power of two >= 128; > 128 implies -external)
    int lightmapSize = 128;
    // -nocollapse: q3light never shares identical lightmaps between surfaces, so this changes nothing
    bool noCollapse = false;
    // -approx N: planar surfaces whose lightmap their vertex light matches within N bytes become vertex lit
    int approx = 0;

    // Dirt mapping (docs/light-options.md)
    bool dirty = false;       // -dirty
    float dirtDepth = 128.0f; // -dirtdepth: map units
    float dirtScale = 1.0f;   // -dirtscale
    float dirtGain = 1.0f;    // -dirtgain: exponent of the occlusion
    int dirtMode = 0;         // -dirtmode 0: ordered cone, 1: jittered

    // Floodlight: a uniform, occluded sky-like light from every direction (-floodlight; worldspawn
    // _floodlight "r g b distance intensity" enables it too and overrides these)
    bool floodlight = false;
    float floodlightColor[3] = {240.0f, 240.0f, 255.0f}; // normalised so the largest channel is 1
    float floodlightDistance = 1024.0f;                  // map units: rays longer than this are open
    float floodlightIntensity = 128.0f;                  // 0-255 units on an open surface

    // Lightmap storage
    bool external = false;   // -external: pages as maps/<map>/lm_NNNN.tga plus scripts/q3map2_<map>.shader
    std::string lightmapDir; // -lightmapdir: where external pages go, relative to the game folder (default
                             // maps/<map>)
    bool seams = true;       // stitch luxels shared across surface edges (seams.h); --no-seams: don't
    bool deluxe = false;     // -deluxe: a direction page after each lightmap page
    int deluxeMode = 0;      // -deluxemode 0: world space, 1: tangent space

    // Scales (q3map2 semantics)
    // The command line's -pointscale, -areascale, -skyscale, -scale and -bouncescale multiply these
    // defaults, as in q3map2.
    float pointScale = 7500.0f; // photons per unit of a light entity's "light" value
    float areaScale = 0.25f;    // q3map2's area-light scale
    float skyScale = 1.0f;      // sun and sky
    float scale = 1.0f;         // all direct light (-scale; it multiplies bounceScale too)
    float backsplashFraction = 0.05f; // -backsplash F D
    float backsplashDistance = 23.0f;

    // Bounce (radiosity)
    int bounce = 0;             // -bounce N: 0 = none
    float bounceScale = 0.25f;  // 0.25 × -bouncescale × -scale
    int bounceRays = 0;         // -bouncerays N: first-bounce rays per patch (our extension); 0: 64, 32 with -fast
    float bouncePatch = 16.0f;  // -bouncepatch U: patch side, map units (our extension)
    bool bounceGrid = false;    // -bouncegrid: the light grid gets bounced light too
    float shadeAngle = 0.0f;    // -shade (179°) / -shadeangle A: smooth normals of every surface; 0: by shader

    // Byte conversion
    float gamma = 1.0f;      // -gamma
    float compensate = 1.0f; // -compensate
    float exposure = 0.0f;   // -exposure (0: off, clamp instead)

    // Outputs
    bool noGrid = false;    // -nogrid
    bool noVertex = false;  // -novertex
    bool noLightmaps = false; // -nolm
    bool keepLights = false;  // worldspawn _keepLights; also --keeplights
    bool backup = true;       // keep the overwritten BSP as foo.bsp.bak (--no-backup: don't)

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
