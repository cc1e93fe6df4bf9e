// The light stage as a pipeline of stages, each a function with explicit inputs, outputs and settings:
//
//   load → scene → lights → layout → direct → bounce → finish (seams, vertex, -approx, grid) → write
//
// `LightCompile` runs them in order and keeps what each produced, so that compileLighting, the tests and
// the benchmarks all run the same stages; a test may stop after any stage and look at (or change) its
// results before running the next. Data only flows forward: a stage reads the results of earlier stages.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "bsp/bsp.h"
#include "bsp/entities.h"
#include "bsp/filesystem.h"
#include "bsp/shader_script.h"
#include "bsp/srf.h"
#include "q3light/bounce.h"
#include "q3light/direct.h"
#include "q3light/dirt.h"
#include "q3light/floodlight.h"
#include "q3light/light_styles.h"
#include "q3light/lightgrid.h"
#include "q3light/lightmap_alloc.h"
#include "q3light/lights.h"
#include "q3light/options.h"
#include "q3light/scene.h"
#include "q3light/seams.h"
#include "q3light/trace_embree.h"
#include "q3light/vertexlight.h"
#include "q3light/write.h"

namespace q3l {

enum class Stage { Load, Scene, Lights, Layout, Direct, Bounce, Finish, Write };
const char* stageName(Stage stage);

// Wall seconds of named parts of a stage, in order (the summary's time line).
using PhaseTimes = std::vector<std::pair<std::string, double>>;

// ---- load: the files a light compile reads ----
struct MapInput {
    std::unique_ptr<bsp::Bsp> bsp;               // the map, lit in place by the later stages
    std::vector<bsp::Entity> lightEntities;      // the .map's entities (or the BSP's without a .map)
    std::optional<bsp::SrfFile> srf;             // the BSP stage's surface info, when present
    std::unique_ptr<bsp::FileSystem> files;      // the game's folders and pk3s
    std::unique_ptr<bsp::ShaderLibrary> shaders; // every shader script (the scene points into it)
    std::vector<std::string> worldspawnWarnings; // worldspawn keys the option table could not read
};
// Reads the BSP, the .map beside it, the .srf, the shader scripts; applies worldspawn's keys to `options`
// (the settings the command line did not set). Throws bsp::FormatError naming a file on bad input.
MapInput loadMapInput(LightOptions& options);

// ---- layout: which surfaces get lightmaps, their luxel grids and pages ----
struct LayoutSettings {
    float sampleScale = 1.0f;    // -samplescale
    float minSampleSize = 1.0f;  // -minsamplesize, map units
    int pageSize = 128;          // -lightmapsize, texels
    int rawSizeLimit = 0;        // -rawlightmapsizelimit N: no raw lightmap wider than N luxels (0: none)
    int patchSubdivisions = 8;   // -subdivisions
    float shadeAngleDegrees = 0; // -shade / -shadeangle (0: by shader)
};
LayoutSettings layoutSettings(const LightOptions& options);
// Smooths the vertex normals (Phong shading, before luxel normals are interpolated from them) and allocates
// the lightmapped surfaces' grids, then moves their boundary samples to the lattice centres that are open
// (sampleAtLatticeCentres). `requests` receives what was allocated (for -approx's re-packing).
LightmapLayout layoutLightmaps(bsp::Bsp& bsp, const Scene& scene, const RayTracer& tracer,
                               const LayoutSettings& settings, std::vector<LightmapRequest>& requests);

// ---- direct: direct light, floodlight, dirt and deluxe directions on the luxels ----
struct DirectSettings {
    LuxelSettings luxels;
    std::optional<FloodlightSettings> floodlight;
    std::optional<DirtSettings> dirt; // -dirty
    bool dirtDebug = false;           // -dirtdebug: luxels hold 255 × the dirt factor, no light
    bool deluxe = false;              // -deluxe
    bool deluxeTangentSpace = false;  // -deluxemode 1
};
DirectSettings directSettings(const LightOptions& options);
struct DirectResult {
    LuxelLight luxels;                          // direct light (+ floodlight), darkened by dirt
    std::vector<std::vector<glm::vec3>> deluxe; // -deluxe: per luxel light direction
    DirtMaps dirt;                              // -dirty: per luxel factors
    LightmapDirectStats stats;
    PhaseTimes phases;
};
DirectResult lightDirect(const DirectLighting& direct, const LightmapLayout& layout,
                         const DirectSettings& settings);

// ---- bounce: radiosity added to the luxels (darkened by dirt like the rest) ----
// Returns the solution (kept for vertex-lit surfaces and the grid); nullopt without -bounce.
std::optional<BounceSolution> lightBounce(const Scene& scene, const RayTracer& tracer,
                                          const LightmapLayout& layout, const BounceSettings& settings,
                                          const DirtMaps& dirt, LuxelLight& luxels, BounceStats& stats);

// ---- finish: seams, vertex light, -approx, the light grid ----
struct FinishSettings {
    bool seams = true;          // stitch luxels across surface edges
    bool dirtyVertices = false; // -dirty: darken vertex-lit surfaces' vertices too
    DirtSettings dirt;
    std::optional<FloodlightSettings> floodlight;
    int approx = 0;        // -approx N
    ColourPipeline colour; // for -approx's byte comparison
    bool grid = true;      // not -nogrid
    glm::vec3 gridSize{64.0f, 64.0f, 128.0f};
    GridSettings gridLight;     // how cells are split and scaled, -fast's cut-off
    bool bounceGrid = false;    // -bouncegrid
    bool border = false;        // -border: every lightmap's outermost mapped luxels red (debugging)
    bool bounceOnly = false;    // -bounceonly: vertex-lit surfaces keep only their bounced light
    VertexLightSettings vertex; // -cheap, -cpma, -novertex V (its dirt: dirtyVertices and dirt above)
};
FinishSettings finishSettings(const LightOptions& options);
struct FinishStats {
    SeamStats seams;
    DirectStats vertex, grid;
    int approximated = 0; // surfaces made vertex lit by -approx
    PhaseTimes phases;
};
// Fills result.vertexLight, result.grid, and re-packs result.layout for -approx.
// `styled`: the light styles' lights, for the grid's direction (computeLightGrid).
void finishLighting(bsp::Bsp& bsp, const DirectLighting& direct, const Scene& scene, const RayTracer& tracer,
                    const BounceSolution* bounce, const FinishSettings& settings,
                    std::span<const LightmapRequest> requests, LightingResult& result, FinishStats& stats,
                    const DirectLighting* styled = nullptr);

// ---- write: into the BSP, atomically, keeping the old file as .bak ----
StoreSummary writeLitMap(bsp::Bsp& bsp, const Scene& scene, const LightSet& lights,
                         const LightingResult& result, const OutputSettings& settings);

// The whole compile, stage by stage; each stage's results stay for the next stages (and for tests).
class LightCompile {
  public:
    explicit LightCompile(LightOptions options);
    ~LightCompile();

    // Runs every stage after the last one run, up to and including `last`. Prints one line per stage.
    void runThrough(Stage last);
    std::optional<Stage> lastStage() const { return last_; }

    LightOptions& options() { return options_; }
    const LightOptions& options() const { return options_; }
    MapInput& input() { return input_; }
    bsp::Bsp& bsp() { return *input_.bsp; }
    const bsp::Bsp& bsp() const { return *input_.bsp; }
    Scene& scene() { return *scene_; }
    const Scene& scene() const { return *scene_; }
    const RayTracer& tracer() const { return *tracer_; }
    LightSet& lights() { return lights_; }
    const LightSet& lights() const { return lights_; }
    const DirectLighting& direct() const { return *direct_; }
    LightingResult& result() { return result_; }
    const LightingResult& result() const { return result_; }
    DirtMaps& dirt() { return dirt_; }
    const DirtMaps& dirt() const { return dirt_; }
    const std::optional<BounceSolution>& bounce() const { return bounce_; }
    const std::vector<LightmapRequest>& requests() const { return requests_; }
    // The styled lights, taken out of lights() (light_styles.h).
    const std::vector<StyleLights>& styleLights() const { return styleLights_; }

    // What the summary prints.
    struct Report {
        PhaseTimes phases; // every stage, with the direct and finish stages by their parts
        LightmapDirectStats direct;
        BounceStats bounce;
        FinishStats finish;
        StoreSummary stored;
        std::optional<FloodlightSettings> floodlight;
    };
    const Report& report() const { return report_; }

  private:
    void run(Stage stage);
    void runStage(Stage stage);

    LightOptions options_;
    std::optional<Stage> last_;
    MapInput input_;
    std::unique_ptr<Scene> scene_;
    std::unique_ptr<RayTracer> tracer_;
    LightSet lights_;
    std::vector<StyleLights> styleLights_;
    LightSet styledLights_;                        // all of styleLights_ in one set, for the grid
    std::unique_ptr<DirectLighting> styledDirect_; // of styledLights_; null without styled lights
    std::unique_ptr<DirectLighting> direct_;
    std::vector<LightmapRequest> requests_;
    LightingResult result_;
    DirtMaps dirt_;
    std::optional<BounceSolution> bounce_;
    Report report_;
    PhaseTimes directPhases_;
};

} // namespace q3l
