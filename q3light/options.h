// Every option of the light stage, declared once (settings.h): q3map2's light options and common options,
// q3light's own, and the worldspawn keys that set the same values. The command line takes q3map2's
// spelling (`-light -fast -bounce 4 -fs_basepath P maps/foo.map`), and --double-dash too.
//
// Units: map units for distances and sample sizes; 0–255 lightmap units for light values; scales are
// factors on q3map2's defaults (e.g. -pointscale 2: 15000 photons per unit of a light's "light").
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "bsp/entities.h"
#include "q3light/settings.h"

namespace q3l {

namespace group {
constexpr std::string_view Files = "Files and game";
constexpr std::string_view Quality = "Quality";
constexpr std::string_view Lightmaps = "Lightmaps and outputs";
constexpr std::string_view Scales = "Light scales";
constexpr std::string_view Colour = "Colour and bytes";
constexpr std::string_view Dirt = "Dirt mapping";
constexpr std::string_view Floodlight = "Floodlight";
constexpr std::string_view Bounce = "Radiosity";
constexpr std::string_view Grid = "Light grid";
constexpr std::string_view World = "Worldspawn";
constexpr std::string_view Run = "Running";
constexpr std::string_view Pending = "q3map2 options not implemented yet (accepted, no effect)";
constexpr std::string_view Debug = "Debugging and memory (accepted, no effect)";
} // namespace group

class LightOptions : public settings::Container {
  public:
    template <typename T> using Setting = settings::Setting<T>;
    using Status = settings::Status;

    LightOptions() = default;
    LightOptions(const LightOptions& other);
    LightOptions& operator=(const LightOptions& other);

    // ---- derived from the command line, not options ----
    std::string input;       // the .bsp or .map named on the command line
    std::string bspPath;     // the .bsp that is read (input with its extension replaced)
    std::string mapPath;     // the .map beside it, for light entities (may not exist)
    std::string outputPath;  // --output, else bspPath (rewritten in place)
    std::string commandLine; // as given (without -threads, which changes no byte), recorded in worldspawn

    // ---- files and game ----
    Setting<bool> lightStage{
        *this, {{"light"}, {}, group::Files, "The light stage (always on; q3map2's stage switch)"}, false};
    Setting<std::string> output{
        *this,
        {{"output"}, {}, group::Files, "Write the lit BSP here instead of over the input", "PATH"},
        ""};
    Setting<std::vector<std::string>> basePaths{
        *this,
        {{"fs_basepath"},
         {},
         group::Files,
         "Game base path (repeatable); default: two folders above the map",
         "PATH"},
        {}};
    Setting<std::string> baseGame{
        *this, {{"fs_basegame"}, {}, group::Files, "Base game folder (baseq3, baseoa)", "DIR"}, "baseq3"};
    Setting<std::string> game{
        *this, {{"fs_game"}, {}, group::Files, "Mod folder searched before the base game", "DIR"}, ""};
    Setting<std::string> gameName{
        *this, {{"game"}, {}, group::Files, "quake3 (baseq3) or openarena / oa (baseoa)", "NAME"}, ""};
    Setting<std::vector<std::string>> forbiddenPaths{
        *this,
        {{"fs_forbiddenpath"},
         {},
         group::Files,
         "Pk3s and game folders matching this shell pattern are not read (pak?.pk3; repeatable)",
         "PATTERN"},
        {}};
    Setting<bool> noBackup{
        *this, {{"no-backup"}, {}, group::Files, "Do not keep the overwritten BSP as FILE.bsp.bak"}, false};

    // ---- quality ----
    Setting<bool> fast{
        *this,
        {{"fast"},
         {},
         group::Quality,
         "q3map2's -fast: point, area and bounce-light contributions of 1.0 or less dropped (instead "
         "of 0.05), 32 bounce rays"},
        false};
    Setting<bool> noFastPoint{*this,
                              {{"nofastpoint"},
                               {},
                               group::Quality,
                               "Keep point and spot light contributions of 1.0 or less (q3map2 drops them by "
                               "default, as q3light does)"},
                              false};
    Setting<bool> faster{
        *this,
        {{"faster"},
         {},
         group::Quality,
         "As -fast (q3map2's -faster also takes area lights as points; q3light keeps their form factor)"},
        false};
    Setting<int> super{
        *this,
        {{"super", "supersample"}, {}, group::Quality, "N×N ordered supersamples per luxel", "N"},
        1,
        1,
        16};
    Setting<int> samples{*this,
                         {{"samples"},
                          {},
                          group::Quality,
                          "Adaptive subsamples at each light's shadow edges, N − 1 levels deep",
                          "N"},
                         1,
                         1,
                         16};
    Setting<bool> randomSamples{*this,
                                {{"randomsamples"},
                                 {},
                                 group::Quality,
                                 "At shadow edges, random subsamples instead of -samples' levels (16 for "
                                 "-samples 1 or 2, 64 for 3, 256 for 4)"},
                                false};
    Setting<int> samplesSearchBoxSize{
        *this,
        {{"samplessearchboxsize"}, {}, group::Quality, "Scales -samples' subsample offsets (1 to 4)", "S"},
        1,
        1,
        4};
    Setting<bool> filter{
        *this, {{"filter"}, {}, group::Quality, "3×3 Gaussian blur of each lightmap"}, false};
    Setting<bool> dark{*this,
                       {{"dark"},
                        {},
                        group::Quality,
                        "Dark seams: luxels in solid stay there (occluded) and take their lit neighbours' "
                        "mean with two black ones"},
                       false};
    Setting<bool> patchShadows{
        *this, {{"patchshadows"}, {}, group::Quality, "Curved patches cast shadows"}, false};
    Setting<int> subdivisions{
        *this,
        {{"subdivisions"},
         {},
         group::Quality,
         "Patch subdivisions: a patch's tessellation for its lightmap and light doubles "
         "while its longest curve exceeds 16 × N × 2^k units (q3map2's default 8)",
         "N"},
        8,
        1,
        1024};
    Setting<float> sampleSize{*this,
                              {{"samplesize"},
                               {},
                               group::Quality,
                               "Default luxel size, map units (surfaces without their own)",
                               "U"},
                              16.0f,
                              1.0f,
                              1024.0f};
    Setting<float> minSampleSize{
        *this,
        {{"minsamplesize"}, {}, group::Quality, "No surface gets a smaller luxel, map units", "U"},
        1.0f,
        0.125f,
        1024.0f};
    Setting<float> sampleScale{
        *this,
        {{"samplescale"}, {}, group::Quality, "Multiplies every surface's luxel size", "F"},
        1.0f,
        0.01f,
        1024.0f};
    Setting<int> approx{
        *this,
        {{"approx"},
         {},
         group::Quality,
         "Planar surfaces whose lightmap their vertex light matches within N bytes become vertex lit",
         "N"},
        0,
        0,
        255};
    Setting<bool> shade{
        *this,
        {{"shade"}, {}, group::Quality, "Smooth the normals of every surface (as -shadeangle 179)"},
        false};
    Setting<float> shadeAngle{
        *this,
        {{"shadeangle"},
         {},
         group::Quality,
         "Smooth normals across edges under this angle on every surface, degrees (0: by shader)",
         "A"},
        0.0f,
        0.0f,
        180.0f};

    // ---- lightmaps and outputs ----
    Setting<int> lightmapSize{
        *this,
        {{"lightmapsize", "extlmhacksize"},
         {},
         group::Lightmaps,
         "Lightmap page side, a power of two from 128 to 8192 (above 128: external images that a generated "
         "shader references, what q3map2's -extlmhacksize does for Quake 3)",
         "N"},
        128,
        128,
        8192};
    Setting<bool> external{*this,
                           {{"external"},
                            {},
                            group::Lightmaps,
                            "Lightmap pages as maps/<map>/lm_NNNN.tga with a generated shader"},
                           false};
    Setting<std::string> lightmapDir{*this,
                                     {{"lightmapdir"},
                                      {},
                                      group::Lightmaps,
                                      "External lightmap folder, relative to the game folder (maps/<map>)",
                                      "DIR"},
                                     ""};
    Setting<bool> noSeams{
        *this,
        {{"no-seams"}, {}, group::Lightmaps, "Do not stitch the luxels surfaces share along their edges"},
        false};
    Setting<bool> deluxe{*this,
                         {{"deluxe", "deluxemap"},
                          {},
                          group::Lightmaps,
                          "Deluxe maps: the dominant light direction after each page"},
                         false};
    Setting<bool> noDeluxe{
        *this,
        {{"nodeluxe", "nodeluxemap"}, {}, group::Lightmaps, "No deluxe maps (overrides -deluxe)"},
        false};
    Setting<int> deluxeMode{
        *this,
        {{"deluxemode"}, {}, group::Lightmaps, "Deluxe directions: 0 world space, 1 tangent space", "0|1"},
        0,
        0,
        1};
    Setting<int> rawLightmapSizeLimit{
        *this,
        {{"rawlightmapsizelimit"},
         {},
         group::Lightmaps,
         "No planar surface's lightmap spans more than N luxels: its luxels grow "
         "(0: only the page limits it)",
         "N"},
        0,
        0,
        8192};
    Setting<bool> styles{*this,
                         {{"style", "styles"},
                          {},
                          group::Lightmaps,
                          "Light styles (the default): styled lights in lightmap layers of their own, drawn "
                          "by generated shaders; wins over -nostyle, as in q3map2"},
                         false};
    Setting<bool> noStyles{*this,
                           {{"nostyle", "nostyles"},
                            {},
                            group::Lightmaps,
                            "No light styles: styled lights lit steady into the lightmap"},
                           false};
    Setting<bool> noCollapse{*this,
                             {{"nocollapse"},
                              {},
                              group::Lightmaps,
                              "No lightmap stored as one texel or sharing an identical one's texels"},
                             false};
    Setting<bool> border{*this,
                         {{"border"},
                          {},
                          group::Lightmaps,
                          "Each lightmap's outermost mapped luxels red (debugging, q3map2's)"},
                         false};
    Setting<bool> cheap{*this,
                        {{"cheap"},
                         {},
                         group::Lightmaps,
                         "Vertex light (and the grid's) summed light by light only until white"},
                        false};
    Setting<bool> cheapGrid{
        *this,
        {{"cheapgrid"}, {}, group::Grid, "The grid's light summed light by light only until white"},
        false};
    Setting<bool> cpma{*this,
                       {{"cpma"},
                        {},
                        group::Lightmaps,
                        "Challenge ProMode's vertex light: lightmapped surfaces' vertex colours lit at the "
                        "vertices without shadows, not read from their luxels"},
                       false};
    Setting<bool> noLightmaps{*this, {{"nolm"}, {}, group::Lightmaps, "Do not compute lightmaps"}, false};
    Setting<bool> noVertex{
        *this,
        {{"novertex"},
         {},
         group::Lightmaps,
         "No vertex light: vertex-lit surfaces get the constant 127.5 × V (-novertex V, V 0–1; "
         "1 without it), as q3map2 writes them"},
        false};
    Setting<float> noVertexLight{
        *this, {{}, {}, group::Lightmaps, "-novertex V: the constant's V", "V"}, 1.0f, 0.0f, 1.0f};
    Setting<bool> noGrid{*this, {{"nogrid"}, {}, group::Lightmaps, "Do not compute the light grid"}, false};
    Setting<bool> keepLights{
        *this,
        {{"keeplights"}, {"_keepLights"}, group::Lightmaps, "Keep the light entities in the BSP"},
        false};

    // ---- scales (factors on q3map2's defaults) ----
    Setting<float> pointScale{*this,
                              {{"pointscale", "point"},
                               {},
                               group::Scales,
                               "Multiplies point lights' photons (7500 per unit of 'light')",
                               "F"},
                              1.0f};
    Setting<float> extraDist{*this,
                             {{"extradist"},
                              {},
                              group::Scales,
                              "Point lights fall off over √(d² + F²) (a light's _extradist wins), map units",
                              "F"},
                             0.0f};
    Setting<bool> noTrace{
        *this,
        {{"notrace"}, {}, group::Scales, "No shadows: every light and sun reaches every point it faces"},
        false};
    Setting<bool> sunOnly{
        *this,
        {{"sunonly"}, {}, group::Scales, "Only the sun and sky light: no point, area or bounced light"},
        false};
    Setting<bool> wolfFalloff{*this,
                              {{"wolf"},
                               {},
                               group::Scales,
                               "Wolfenstein's light model: point lights linear without the angle term unless "
                               "spawnflags 1 (1/d², angle) or 2 (angle)"},
                              false};
    Setting<bool> q3Falloff{
        *this,
        {{"q3"}, {}, group::Scales, "Quake 3's light model (the default; wins over -wolf, as in q3map2)"},
        false};
    Setting<int> lightAngleHl{*this,
                              {{"lightanglehl"},
                               {},
                               group::Scales,
                               "1: half-Lambert angle term ((cosθ + 1) / 2)² for point lights and suns",
                               "0|1"},
                              0,
                              0,
                              1};
    Setting<float> sphericalScale{*this,
                                  {{"sphericalscale", "spherical"},
                                   {},
                                   group::Scales,
                                   "Multiplies point lights without a target (spotlights keep their photons)",
                                   "F"},
                                  1.0f};
    Setting<float> spotScale{
        *this,
        {{"spotscale", "spot"}, {}, group::Scales, "Multiplies spotlights (point lights with a target)", "F"},
        1.0f};
    Setting<float> areaScale{
        *this,
        {{"areascale", "area"}, {}, group::Scales, "Multiplies area lights' scale (q3map2's 0.25)", "F"},
        1.0f};
    Setting<float> skyScale{
        *this, {{"skyscale", "sky"}, {}, group::Scales, "Multiplies sun and sky light", "F"}, 1.0f};
    Setting<float> scale{*this,
                         {{"scale"},
                          {},
                          group::Scales,
                          "Multiplies all light: point, area and sky (bounced light follows)",
                          "F"},
                         1.0f};
    Setting<std::array<float, 2>> backsplash{
        *this,
        {{"backsplash"},
         {},
         group::Scales,
         "Area lights' backsplash fraction and distance, map units (shaders' q3map_backsplash win)",
         "F D"},
        {0.05f, 23.0f}};

    // ---- colour and bytes ----
    Setting<float> gamma{*this, {{"gamma"}, {}, group::Colour, "Lightmap gamma", "F"}, 1.0f, 1e-6f, 1e6f};
    Setting<float> compensate{
        *this,
        {{"compensate"}, {}, group::Colour, "Divides the light by this after gamma", "F"},
        1.0f,
        1e-6f,
        1e6f};
    Setting<float> exposure{
        *this, {{"exposure"}, {}, group::Colour, "Exposure curve instead of clamping (0: off)", "F"}, 0.0f};
    Setting<float> brightness{*this,
                              {{"brightness"},
                               {},
                               group::Colour,
                               "Multiplies every lightmap's brightness (and q3map_lightmapBrightness)",
                               "F"},
                              1.0f,
                              0.0f,
                              1e6f};
    Setting<float> vertexScale{
        *this,
        {{"vertexscale"}, {}, group::Colour, "Multiplies every vertex colour (and q3map_vertexScale)", "F"},
        1.0f,
        0.0f,
        1e6f};
    Setting<float> contrast{
        *this,
        {{"contrast"}, {}, group::Colour, "Lighting contrast, −255 to 255 (0: none)", "C"},
        0.0f,
        -255.0f,
        255.0f};
    Setting<float> saturation{
        *this,
        {{"saturation"}, {}, group::Colour, "Lighting saturation (1: unchanged, 0: grey)", "S"},
        1.0f,
        0.0f,
        1e3f};

    // q3map2 reads these switches in a fixed order whatever their order on the line: each -sRGBx, then its
    // -nosRGBx, then -sRGB, then -nosRGB (srgbModes).
    Setting<bool> srgbLight{
        *this, {{"sRGBlight"}, {}, group::Colour, "Lightmap, vertex and grid bytes sRGB-encoded"}, false};
    Setting<bool> noSrgbLight{
        *this, {{"nosRGBlight"}, {}, group::Colour, "Bytes linear (the default)"}, false};
    Setting<bool> srgbTex{
        *this,
        {{"sRGBtex"}, {}, group::Colour, "Textures sRGB: their colours decoded to linear for bounced light"},
        false};
    Setting<bool> noSrgbTex{
        *this, {{"nosRGBtex"}, {}, group::Colour, "Textures linear (the default)"}, false};
    Setting<bool> srgbColor{*this,
                            {{"sRGBcolor"},
                             {},
                             group::Colour,
                             "Light, sun, sky, floodlight and worldspawn colours sRGB: decoded to linear"},
                            false};
    Setting<bool> noSrgbColor{
        *this, {{"nosRGBcolor"}, {}, group::Colour, "Colours linear (the default)"}, false};
    Setting<bool> srgb{*this, {{"sRGB"}, {}, group::Colour, "-sRGBlight, -sRGBtex and -sRGBcolor"}, false};
    Setting<bool> noSrgb{*this, {{"nosRGB"}, {}, group::Colour, "All three linear"}, false};

    // ---- dirt mapping ----
    Setting<bool> dirty{
        *this, {{"dirty"}, {}, group::Dirt, "Dirt mapping: darken light in corners and crevices"}, false};
    Setting<float> dirtDepth{
        *this, {{"dirtdepth"}, {}, group::Dirt, "Dirt ray length, map units", "U"}, 128.0f, 1.0f, 1e5f};
    Setting<float> dirtScale{
        *this, {{"dirtscale"}, {}, group::Dirt, "Dirt amount scale", "F"}, 1.0f, 0.0f, 100.0f};
    Setting<float> dirtGain{
        *this, {{"dirtgain"}, {}, group::Dirt, "Dirt exponent; lower is stronger", "F"}, 1.0f, 0.01f, 100.0f};
    Setting<int> dirtMode{
        *this, {{"dirtmode"}, {}, group::Dirt, "Dirt rays: 0 ordered, 1 jittered", "0|1"}, 0, 0, 1};
    Setting<bool> debugDirt{*this,
                            {{"dirtdebug", "debugdirt"},
                             {},
                             group::Dirt,
                             "With -dirty: lightmaps show the dirt factor alone (255 where nothing is near)"},
                            false};

    // ---- floodlight ----
    Setting<bool> floodlight{
        *this,
        {{"floodlight"},
         {},
         group::Floodlight,
         "Floodlight: occluded uniform light from every direction (worldspawn _floodlight enables it too)"},
        false};
    Setting<std::array<float, 5>> floodlightParameters{
        *this,
        {{},
         {"_floodlight"},
         group::Floodlight,
         "Floodlight colour (r g b), ray distance (map units) and intensity (0–255 units)",
         "R G B D I"},
        {240.0f, 240.0f, 255.0f, 1024.0f, 128.0f},
        {0.0f, 0.0f, 0.0f, 1e-6f, 0.0f},
        {1e9f, 1e9f, 1e9f, 1e9f, 1e9f}};
    Setting<bool> lowQuality{*this,
                             {{"lowquality"},
                              {},
                              group::Floodlight,
                              "Floodlight with 16 rays instead of 64 (q3map2's traces none: no floodlight)"},
                             false};

    // ---- radiosity ----
    Setting<int> bounce{
        *this, {{"bounce"}, {}, group::Bounce, "Radiosity bounces (0: none)", "N"}, 0, 0, 1000};
    Setting<float> bounceScale{*this,
                               {{"bouncescale"},
                                {},
                                group::Bounce,
                                "Multiplies q3map2's bounce scale 0.25 (1.81333 makes r = ρ)",
                                "F"},
                               1.0f};
    Setting<int> bounceRays{
        *this,
        {{"bouncerays"}, {}, group::Bounce, "First-bounce rays per patch (q3light; 32 with -fast)", "N"},
        64,
        1,
        1 << 20};
    Setting<float> bouncePatch{
        *this,
        {{"bouncepatch"}, {}, group::Bounce, "Radiosity patch side, map units (q3light; 32 with -fast)", "U"},
        16.0f,
        1.0f,
        4096.0f};
    Setting<bool> fastBounce{*this,
                             {{"fastbounce"},
                              {},
                              group::Bounce,
                              "q3map2's -fast cut-off for bounced light only (implied by -fast): each bounce "
                              "light's contribution of 1.0 or less dropped"},
                             false};
    Setting<float> bounceColorRatio{*this,
                                    {{"bouncecolorratio"},
                                     {},
                                     group::Bounce,
                                     "How much bounced light takes the texture's colour: 1 all, 0 its grey",
                                     "F"},
                                    1.0f,
                                    0.0f,
                                    1.0f};
    Setting<bool> bounceOnly{*this,
                             {{"bounceonly"},
                              {},
                              group::Bounce,
                              "With -bounce: lightmaps and vertex colours hold the bounced light alone"},
                             false};
    Setting<bool> bounceGrid{
        *this, {{"bouncegrid"}, {}, group::Bounce, "Add bounced light to the light grid"}, false};
    Setting<float> bounceTolerance{
        *this,
        {{"bouncetolerance"},
         {},
         group::Bounce,
         "Stop bouncing once the unshot power is below F × the power the "
         "surfaces first re-emit (q3light; with a large -bounce N: to convergence)",
         "F"},
        1e-4f,
        0.0f,
        1.0f};
    Setting<int> bounceSeed{
        *this,
        {{"bounceseed"}, {}, group::Bounce, "Seed of the radiosity's random sequences (q3light)", "N"},
        0,
        0,
        INT32_MAX};

    // ---- light grid ----
    Setting<glm::vec3> gridSize{*this,
                                {{}, {"gridsize"}, group::Grid, "Light grid cell size, map units", "X Y Z"},
                                glm::vec3(64.0f, 64.0f, 128.0f),
                                glm::vec3(1e-6f),
                                glm::vec3(1e9f)};
    Setting<bool> fastGrid{*this,
                           {{"fastgrid"},
                            {},
                            group::Grid,
                            "q3map2's -fast cut-off for the grid's area lights (implied by -fast)"},
                           false};
    Setting<float> gridScale{
        *this, {{"gridscale"}, {}, group::Grid, "Scales the light grid's bytes only", "F"}, 1.0f, 0.0f, 1e6f};
    Setting<float> gridAmbientScale{
        *this,
        {{"gridambientscale"}, {}, group::Grid, "Scales the grid's ambient part, on top of -gridscale", "F"},
        1.0f,
        0.0f,
        1e6f};
    Setting<float> gridDirectionality{*this,
                                      {{"griddirectionality"},
                                       {},
                                       group::Grid,
                                       "Share of light from the dominant direction taken as directed",
                                       "F"},
                                      1.0f,
                                      0.0f,
                                      1.0f};
    Setting<float> gridAmbientDirectionality{
        *this,
        {{"gridambientdirectionality"},
         {},
         group::Grid,
         "Share of light from across the dominant direction taken as directed",
         "F"},
        0.0f,
        -1.0f,
        1.0f};

    // ---- worldspawn lighting ----
    Setting<float> ambient{
        *this,
        {{}, {"_ambient", "ambient"}, group::World, "Ambient light added everywhere, 0–255 units", "V"},
        0.0f};
    Setting<glm::vec3> worldColor{
        *this,
        {{},
         {"_color"},
         group::World,
         "Colour of the ambient and minimum light, as written (not normalised; black: white)",
         "R G B"},
        glm::vec3(1.0f)};
    Setting<float> minLight{
        *this, {{}, {"_minlight"}, group::World, "Floor of every luxel, 0–255 units", "V"}, 0.0f};
    Setting<float> minVertexLight{*this,
                                  {{},
                                   {"_minvertexlight"},
                                   group::World,
                                   "Floor of every vertex colour, 0–255 units (default: _minlight)",
                                   "V"},
                                  0.0f};
    Setting<float> minGridLight{*this,
                                {{},
                                 {"_mingridlight"},
                                 group::World,
                                 "Floor of every light grid cell, 0–255 units (default: _minlight)",
                                 "V"},
                                0.0f};

    // ---- running ----
    Setting<int> threads{*this,
                         {{"threads"}, {}, group::Run, "Worker threads (0: all cores); changes no byte", "N"},
                         0,
                         0,
                         1024};
    Setting<bool> verbose{
        *this, {{"v"}, {}, group::Run, "Verbose: counts of skipped work, per-phase details"}, false};

    // ---- q3map2 options not implemented, or with no effect in this version ----
    // Accepted so that build menus keep working; each is named in a one-line note when given.

    // Common options of q3map2 that a light compile does not use.
    Setting<std::string> connect{*this, noEffect("connect", "q3light reports to no editor", "ADDRESS"), ""};
    Setting<bool> force{*this, noEffect("force", "a broken BSP is an error"), false};
    Setting<std::string> home{*this, noEffect("fs_home", "the game is read from -fs_basepath", "DIR"), ""};
    Setting<std::string> homeBase{*this, noEffect("fs_homebase", "the game is read from -fs_basepath", "DIR"),
                                  ""};
    Setting<std::string> homePath{*this,
                                  noEffect("fs_homepath", "the game is read from -fs_basepath", "PATH"), ""};
    Setting<std::string> pakPath{*this, noEffect("fs_pakpath", "the game is read from -fs_basepath", "PATH"),
                                 ""};
    Setting<std::string> maxMapDrawSurfs{*this, noEffect("maxmapdrawsurfs", "a BSP-stage limit", "N"), ""};
    // Light-stage options of q3map2 that change the lighting: not implemented yet.
    Setting<bool> noSurf{
        *this, noEffect("nosurf", "q3light always traces the surfaces (q3map2's BSP-nodes-only speed hack)"),
        false};
    Setting<bool> oneSky{
        *this,
        {{"onesky"},
         {},
         group::Scales,
         "Every sky lets in every shader's suns and sky light (else only its own, q3map2's multisky)"},
        false};
    Setting<float> thresh{
        *this,
        noEffect("thresh", "q3light maps luxels to triangles exactly (q3map2's subdivision precision)", "F"),
        0.0f};
    Setting<bool> triSoup{*this,
                          {{"trisoup"},
                           {},
                           group::Lightmaps,
                           "Brush faces written as triangle soups lit by their vertex colours (the lightmaps "
                           "stay in the BSP)"},
                          false};
    Setting<bool> custInfoParms{
        *this,
        noEffect("custinfoparms", "surface flags come from the BSP, which the BSP stage wrote with them"),
        false};
    // Debugging and memory switches: accepted with a note.
    Setting<bool> debug{*this, noEffect("debug", "a debug colouring"), false};
    Setting<bool> debugAxis{*this, noEffect("debugaxis", "a debug colouring"), false};
    Setting<bool> debugCluster{*this, noEffect("debugcluster", "a debug colouring"), false};
    Setting<bool> debugDeluxe{*this, noEffect("debugdeluxe", "a debug colouring"), false};
    Setting<bool> debugNormals{*this, noEffect("debugnormals", "a debug colouring"), false};
    Setting<bool> debugOrigin{*this, noEffect("debugorigin", "a debug colouring"), false};
    Setting<bool> debugSurfaces{*this, noEffect({"debugsurfaces", "debugsurface"}, "a debug colouring"),
                                false};
    Setting<bool> normalMap{*this, noEffect("normalmap", "a debug colouring"), false};
    Setting<bool> debugSampleSize{*this, noEffect("debugsamplesize", "a debug listing"), false};
    Setting<bool> fillPink{*this, noEffect("fillpink", "a debug colouring of unused texels"), false};
    Setting<bool> fill{*this, noEffect("fill", "unused texels already repeat their neighbours"), false};
    Setting<bool> dump{*this, noEffect("dump", "radiosity prefabs are not written"), false};
    Setting<bool> exportLightmaps{*this, noEffect("export", "use -external for lightmap images"), false};
    Setting<bool> extraVisNudge{*this, noEffect("extravisnudge", "a broken q3map2 feature"), false};
    Setting<bool> triangleCheck{*this, noEffect("trianglecheck", "a broken q3map2 check"), false};
    Setting<bool> loMem{*this, noEffect("lomem", "a memory switch"), false};
    Setting<bool> noBounceStore{*this, noEffect("nobouncestore", "the BSP is written once, at the end"),
                                false};
    Setting<std::string> lightmapSearchBlockSize{
        *this, noEffect("lightmapsearchblocksize", "a packing heuristic of q3map2", "N"), ""};
    Setting<std::string> lightmapSearchPower{
        *this, noEffect("lightmapsearchpower", "a packing heuristic of q3map2", "N"), ""};
    Setting<bool> noLightmapSearch{*this, noEffect("nolightmapsearch", "a packing heuristic of q3map2"),
                                   false};
    Setting<bool> slowAllocate{*this, noEffect("slowallocate", "a packing heuristic of q3map2"), false};
    Setting<bool> smooth{*this, noEffect("smooth", "an old q3map2 switch"), false};

  private:
    static settings::Declaration noEffect(std::vector<std::string> names, std::string_view note,
                                          std::string_view argument = "") {
        return {std::move(names), {},  group::Debug, "Accepted for q3map2 compatibility", argument,
                Status::NoEffect, note};
    }
    static settings::Declaration noEffect(const char* name, std::string_view note,
                                          std::string_view argument = "") {
        return noEffect(std::vector<std::string>{name}, note, argument);
    }
    static settings::Declaration pending(std::vector<std::string> names, std::string_view argument,
                                         std::string_view help) {
        return {std::move(names),
                {},
                group::Pending,
                help,
                argument,
                Status::Pending,
                "not implemented yet: no effect"};
    }
    static settings::Declaration pending(const char* name, std::string_view argument, std::string_view help) {
        return pending(std::vector<std::string>{name}, argument, help);
    }
};

// ---- values the options resolve to ----

// q3map2's photons per unit of a light entity's "light", times -pointscale.
inline float photonsPerLightUnit(const LightOptions& o) {
    return 7500.0f * o.pointScale.value();
}
// q3map2's area-light scale 0.25, times -areascale.
inline float areaLightScale(const LightOptions& o) {
    return 0.25f * o.areaScale.value();
}
// q3map2's bounce scale 0.25, times -bouncescale. Not -scale: the bounce scale is part of the reflectance,
// and scaling it by -scale k would scale bounce n by k^(n+1) (q3map2's -scale leaves it alone too); bounced
// light scales with the direct light it comes from.
inline float effectiveBounceScale(const LightOptions& o) {
    return 0.25f * o.bounceScale.value();
}
// -shadeangle, else 179° with -shade, else 0 (by shader).
inline float shadeAngleDegrees(const LightOptions& o) {
    return o.shadeAngle > 0.0f ? o.shadeAngle.value() : o.shade ? 179.0f : 0.0f;
}
inline bool deluxeMaps(const LightOptions& o) {
    return o.deluxe && !o.noDeluxe;
}
// Light styles on: the default, -nostyle turns them off, -style anywhere on again (q3map2 reads -style last).
inline bool lightStyles(const LightOptions& o) {
    return !o.noStyles || o.styles;
}
// Pages larger than the BSP's 128 only exist as external images (as in q3map2).
inline bool externalLightmaps(const LightOptions& o) {
    return o.external || o.lightmapSize != 128;
}

// What -fast and -faster change beyond the option defaults they set (resolved here only).
struct QualityTier {
    // -fast or -faster: q3map2's fast flags (area lights' cut-off, and the bounce's and the grid's, which
    // -fastbounce and -fastgrid also set alone).
    bool fast = false;
    // Area (and with -nofastpoint point) contributions at or under this (0–255 units) are dropped:
    // q3map2's falloff tolerance (1.0) with -fast or -faster; without, a small cut-off of q3light's own.
    float cutoff = 0.05f;
    int gatherRays = 64; // radiosity gather rays per patch
};
QualityTier qualityTier(const LightOptions& options);

// The sRGB switches resolved as q3map2 resolves them.
struct SrgbModes {
    bool lightmaps = false; // bytes sRGB-encoded
    bool textures = false;  // texture colours decoded (bounce)
    bool colours = false;   // entity and shader colours decoded
};
SrgbModes srgbModes(const LightOptions& options);

// q3map2's falloff tolerance, 0–255 linear units: 1.0, or what one sRGB byte step is in linear units with
// -sRGBlight (0.077).
float falloffTolerance(const LightOptions& options);

// Parses argv (argv[0] is the program). Throws std::runtime_error with a one-line message on bad usage.
// Returns nullopt when --help was printed.
std::optional<LightOptions> parseLightOptions(int argc, char** argv);

// Applies worldspawn's keys to the settings the command line did not set (keys are case-insensitive, as
// the engine's). Returns a warning naming `where` per value that does not parse (its setting keeps its
// value).
std::vector<std::string> applyWorldspawnKeys(LightOptions& options, const bsp::Entity& worldspawn,
                                             const std::string& where);

// The usage text for `q3light --help`, from the option table.
std::string lightUsage();
// The option table as Markdown (docs/light-options.md), one table per group.
std::string lightOptionsMarkdown();
// One line per setting that is not at its default: "name value (source)", for -v.
std::vector<std::string> describeNonDefaultSettings(const LightOptions& options);

} // namespace q3l
