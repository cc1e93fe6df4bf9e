#include "q3light/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <utility>

#include <glm/geometric.hpp>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include "bsp/error.h"
#include "bsp/map_file.h"
#include "q3light/deluxe.h"
#include "q3light/external_lightmaps.h"
#include "q3light/phong.h"
#include "q3light/vertexlight.h"

namespace q3l {

namespace {

std::vector<bsp::Entity> loadLightEntities(const LightOptions& options,
                                           const std::vector<bsp::Entity>& bspEntities) {
    std::vector<bsp::Entity> lights;
    if (std::filesystem::exists(options.mapPath)) {
        const bsp::MapFile map = bsp::readMap(options.mapPath);
        for (const bsp::MapEntity& e : map.entities)
            lights.push_back(e.entity); // all entities: lights plus their targets
        return lights;
    }
    spdlog::warn("{}: no .map beside the BSP; using the light entities of the BSP itself", options.mapPath);
    return bspEntities;
}

// Every luxel's light × its dirt factor.
void darkenByDirt(const DirtMaps& dirt, LuxelLight& light) {
    for (size_t gi = 0; gi < dirt.grids.size(); ++gi)
        for (size_t k = 0; k < dirt.grids[gi].size(); ++k)
            light.perGrid[gi][k] *= dirt.grids[gi][k];
}

// `after` × dirt where the light was added after the dirt factors were taken: what a stage added to
// `before` is darkened like the rest.
void darkenAddedLight(const DirtMaps& dirt, const std::vector<std::vector<glm::vec3>>& before,
                      LuxelLight& after) {
    for (size_t gi = 0; gi < dirt.grids.size(); ++gi)
        for (size_t k = 0; k < dirt.grids[gi].size(); ++k) {
            glm::vec3& c = after.perGrid[gi][k];
            c = before[gi][k] + (c - before[gi][k]) * dirt.grids[gi][k];
        }
}

// Vertex-lit surfaces take the bounce as q3map2 gives it: lit by its bounce lights (bounce_lights.h) as
// by emitters (lightmapped ones read their luxels, which hold their bounce already).
void addVertexBounce(const Scene& scene, const RayTracer& tracer, const BounceSolution& bounce,
                     const LightingResult& result, std::vector<glm::vec3>& vertexLight, DirectStats& stats) {
    const DirectLighting lighting(scene, bounce.lights(), tracer);
    const std::vector<glm::vec3> bounced = computeVertexLight(lighting, result.layout, result.luxels, stats);
    const bsp::Bsp& bsp = *scene.bsp;
    for (size_t si = 0; si < bsp.surfaces.size(); ++si)
        if (isVertexLit(scene, si))
            for (int k = 0; k < bsp.surfaces[si].numVerts; ++k) {
                const size_t v = size_t(bsp.surfaces[si].firstVert + k);
                vertexLight[v] += bounced[v];
            }
}

// -bouncegrid: each cell's incoming bounced light split into directed and ambient parts the way the
// direct lights are (lightgrid.h), along the cell's existing dominant direction (without the extra eighth
// of the directed colour, which q3map2 adds for direct light only).
void addGridBounce(const BounceSolution& bounce, const GridDimensions& dims,
                   std::vector<GridCellLight>& cells) {
    tbb::parallel_for(size_t(0), cells.size(), [&](size_t index) {
        const int x = int(index % size_t(dims.counts[0]));
        const int y = int(index / size_t(dims.counts[0]) % size_t(dims.counts[1]));
        const int z = int(index / (size_t(dims.counts[0]) * size_t(dims.counts[1])));
        const glm::vec3 p = dims.origin + glm::vec3(float(x), float(y), float(z)) * dims.size;
        GridCellLight& cell = cells[index];
        bounce.forEachIncoming(p, 64, [&](const glm::vec3& dir, const glm::vec3& colour) {
            const float along = std::max(glm::dot(dir, cell.direction), 0.0f);
            cell.directed += colour * along;
            cell.ambient += colour * (1.0f - along) * kGridAmbientShare;
        });
    });
}

// Light may cross a seam only where nothing stands between the two luxels' sample points.
SeamStats stitch(const Scene& scene, const RayTracer& tracer, LightingResult& result) {
    const SeamConnected connected = [&](const glm::vec3& pa, const glm::vec3& na, const glm::vec3& pb,
                                        const glm::vec3& nb) {
        return tracer.clearBetween(liftSamplePoint(scene, pa, na), liftSamplePoint(scene, pb, nb));
    };
    return stitchSeams(result.layout, result.luxels.perGrid, connected);
}

// The original stays as foo.bsp.bak when it is overwritten (a hard link when possible, else a copy), made
// before the new file is renamed over it.
void keepBackup(const std::string& path) {
    if (!std::filesystem::exists(path)) return;
    const std::string backupPath = path + ".bak";
    std::error_code ec;
    std::filesystem::remove(backupPath, ec);
    std::filesystem::create_hard_link(path, backupPath, ec);
    if (ec) std::filesystem::copy_file(path, backupPath, ec);
    if (ec) throw bsp::FormatError(backupPath, "cannot write the backup: " + ec.message());
}

// Runs `work` and appends its wall time to `phases` under `name`.
template <typename Work> void timed(PhaseTimes& phases, const char* name, Work&& work) {
    const auto start = std::chrono::steady_clock::now();
    work();
    phases.emplace_back(name,
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

// The styled lights out of `lights`; with external lightmaps (whose generated shaders would have to carry
// the style stages too, not done) they stay steady, with a warning.
std::vector<StyleLights> separateStyledLights(LightSet& lights, bool external) {
    if (external) {
        bool any = false;
        for (PointLight& p : lights.points)
            any = std::exchange(p.style, 0) != 0 || any;
        for (AreaLight& a : lights.areas)
            any = std::exchange(a.style, 0) != 0 || any;
        if (any)
            spdlog::warn("light styles with external lightmaps are not supported: styled lights lit steady");
        return {};
    }
    return takeStyledLights(lights);
}

// The styles' layers after the direct pass, darkened by dirt as the steady light is.
void lightStyles(const Scene& scene, const RayTracer& tracer, std::span<const StyleLights> styleLights,
                 const DirectSettings& settings, const DirtMaps& dirt, LightingResult& result,
                 LightmapDirectStats& stats, PhaseTimes& phases) {
    if (styleLights.empty()) return;
    timed(phases, "light styles", [&] {
        int dropped = 0;
        result.styles =
            lightStyleLayers(scene, tracer, styleLights, result.layout, settings.luxels, stats, dropped);
        for (LuxelLight& layer : result.styles.light)
            darkenByDirt(dirt, layer);
    });
}

} // namespace

const char* stageName(Stage stage) {
    switch (stage) {
    case Stage::Load:
        return "load";
    case Stage::Scene:
        return "scene";
    case Stage::Lights:
        return "lights";
    case Stage::Layout:
        return "lightmaps";
    case Stage::Direct:
        return "direct light";
    case Stage::Bounce:
        return "bounce";
    case Stage::Finish:
        return "finish";
    case Stage::Write:
        return "write";
    }
    return "?";
}

MapInput loadMapInput(LightOptions& options) {
    MapInput in;
    in.bsp = std::make_unique<bsp::Bsp>(bsp::readBsp(options.bspPath));
    const std::vector<bsp::Entity> bspEntities = bsp::parseEntities(in.bsp->entities, options.bspPath);
    if (const int world = bsp::findEntity(bspEntities, "worldspawn"); world >= 0)
        in.worldspawnWarnings = applyWorldspawnKeys(options, bspEntities[size_t(world)], options.bspPath);
    in.lightEntities = loadLightEntities(options, bspEntities);
    in.srf = bsp::readSrfIfPresent(std::filesystem::path(options.bspPath).replace_extension(".srf").string());
    in.files = std::make_unique<bsp::FileSystem>(
        bsp::FileSystemOptions{options.basePaths, options.baseGame, options.game},
        options.forbiddenPaths.value());
    in.shaders = std::make_unique<bsp::ShaderLibrary>(bsp::ShaderLibrary::loadAll(*in.files));
    // A BSP lit before with -external points at generated shaders: back to the shaders it was built with.
    restoreBaseShaders(*in.bsp, *in.shaders);
    return in;
}

LayoutSettings layoutSettings(const LightOptions& options) {
    LayoutSettings s;
    s.sampleScale = options.sampleScale;
    s.minSampleSize = options.minSampleSize;
    s.pageSize = options.lightmapSize;
    s.rawSizeLimit = std::max(options.rawLightmapSizeLimit.value(), 0);
    s.patchSubdivisions = options.subdivisions;
    s.shadeAngleDegrees = shadeAngleDegrees(options);
    return s;
}

LightmapLayout layoutLightmaps(bsp::Bsp& bsp, const Scene& scene, const RayTracer& tracer,
                               const LayoutSettings& settings, std::vector<LightmapRequest>& requests) {
    // Phong shading: smoothed vertex normals (q3map_shadeAngle, -shade/-shadeangle) before the luxel
    // normals are interpolated from them.
    smoothNormals(bsp, scene, settings.shadeAngleDegrees);
    requests.clear();
    for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
        const SurfaceMaterial& m = scene.materials[i];
        if (m.mode != LightingMode::Lightmap) continue;
        // -samplescale multiplies every surface's sample size; -minsamplesize stays the floor.
        LightmapRequest request{int(i), std::max(m.sampleSize * settings.sampleScale, settings.minSampleSize),
                                m.lightmapAxis};
        // Surfaces share a raw lightmap only where these agree too (q3map2's rule).
        request.receiveShadows = m.receiveShadows;
        request.ambient = m.ambient;
        if (m.shader && m.shader->lightmapBrightness) request.brightness = *m.shader->lightmapBrightness;
        request.patchSubdivisions = settings.patchSubdivisions;
        requests.push_back(request);
    }
    LightmapLayout layout = allocateLightmaps(bsp, requests, settings.pageSize, settings.rawSizeLimit);
    sampleAtLatticeCentres(layout, scene, tracer);
    return layout;
}

DirectSettings directSettings(const LightOptions& options) {
    DirectSettings s;
    s.luxels = luxelSettings(options);
    s.floodlight = floodlightSettings(options);
    if (options.dirty) s.dirt = dirtSettings(options);
    s.dirtDebug = options.dirty && options.debugDirt;
    s.deluxe = deluxeMaps(options);
    s.deluxeTangentSpace = options.deluxeMode == 1;
    return s;
}

DirectResult lightDirect(const DirectLighting& direct, const LightmapLayout& layout,
                         const DirectSettings& settings) {
    DirectResult out;
    if (settings.dirtDebug && settings.dirt) {
        // q3map2's -dirtdebug: the dirt map in place of the light (its debug fill, then its dirt pass).
        timed(out.phases, "dirt", [&] { out.dirt = computeLuxelDirt(direct, layout, *settings.dirt); });
        out.luxels.perGrid.resize(layout.grids.size());
        for (size_t gi = 0; gi < layout.grids.size(); ++gi) {
            const LuxelGrid& g = layout.grids[gi];
            out.luxels.perGrid[gi].assign(out.dirt.grids[gi].size(), glm::vec3(0.0f));
            for (int j = 0; j < g.height; ++j)
                for (int i = 0; i < g.width; ++i)
                    if (g.lit(i, j))
                        out.luxels.perGrid[gi][g.index(i, j)] =
                            glm::vec3(255.0f * out.dirt.grids[gi][g.index(i, j)]);
        }
        return out;
    }
    timed(out.phases, "direct light",
          [&] { out.luxels = lightLuxels(direct, layout, settings.luxels, out.stats); });
    // Floodlight adds to the direct light; dirt then darkens both (and, in the bounce stage, what bounces).
    if (settings.floodlight)
        timed(out.phases, "floodlight",
              [&] { addLuxelFloodlight(direct, layout, *settings.floodlight, out.luxels.perGrid); });
    if (settings.dirt)
        timed(out.phases, "dirt", [&] {
            out.dirt = computeLuxelDirt(direct, layout, *settings.dirt);
            darkenByDirt(out.dirt, out.luxels);
        });
    if (settings.deluxe)
        timed(out.phases, "deluxe",
              [&] { out.deluxe = computeDeluxeDirections(direct, layout, settings.deluxeTangentSpace); });
    return out;
}

std::optional<BounceSolution> lightBounce(const Scene& scene, const RayTracer& tracer,
                                          const LightmapLayout& layout, const BounceSettings& settings,
                                          const DirtMaps& dirt, LuxelLight& luxels, BounceStats& stats) {
    if (settings.maxBounces <= 0) return std::nullopt;
    // Dirt applies to all light, bounced light too: what the bounce adds is darkened like the rest.
    std::vector<std::vector<glm::vec3>> beforeBounce;
    if (!dirt.grids.empty() || settings.bounceOnly) beforeBounce = luxels.perGrid;
    std::optional<BounceSolution> solution(solveBounce(scene, tracer, layout, luxels, settings, stats));
    if (!dirt.grids.empty()) darkenAddedLight(dirt, beforeBounce, luxels);
    // -bounceonly: the lightmaps keep the bounced light alone, as q3map2 stores them.
    if (settings.bounceOnly)
        for (size_t gi = 0; gi < luxels.perGrid.size(); ++gi)
            for (size_t k = 0; k < luxels.perGrid[gi].size(); ++k)
                luxels.perGrid[gi][k] =
                    glm::max(luxels.perGrid[gi][k] - beforeBounce[gi][k], glm::vec3(0.0f));
    return solution;
}

namespace {

// Each style's light bounces on its own into its layers (q3map2 makes its bounce lights of a style from the
// luxels of that style's layers): the solver is linear in the light it starts from. Light a raw lightmap
// has no layer for is dropped there, as the direct pass dropped it.
void bounceStyleLayers(const Scene& scene, const RayTracer& tracer, const BounceSettings& settings,
                       const DirtMaps& dirt, LightingResult& result) {
    for (size_t k = 0; k < result.styles.light.size(); ++k) {
        BounceStats stats;
        lightBounce(scene, tracer, result.layout, settings, dirt, result.styles.light[k], stats);
        keepStyleLayer(result.layout, result.styles, k);
    }
}

} // namespace

FinishSettings finishSettings(const LightOptions& options) {
    FinishSettings s;
    s.seams = !options.noSeams;
    s.dirtyVertices = options.dirty;
    s.dirt = dirtSettings(options);
    s.floodlight = floodlightSettings(options);
    s.approx = options.approx;
    s.colour = colourPipeline(options);
    s.grid = !options.noGrid;
    s.gridSize = options.gridSize;
    s.gridLight.scale = options.gridScale;
    s.gridLight.ambientScale = options.gridAmbientScale;
    s.gridLight.directionality = options.gridDirectionality;
    s.gridLight.ambientDirectionality = options.gridAmbientDirectionality;
    s.gridLight.fast = qualityTier(options).fast || options.fastGrid;
    s.gridLight.falloffTolerance = falloffTolerance(options);
    s.gridLight.floodlight = s.floodlight;
    s.bounceGrid = options.bounceGrid;
    s.border = options.border;
    s.bounceOnly = options.bounceOnly;
    s.vertex.cheap = options.cheap;
    s.vertex.cpma = options.cpma;
    if (options.noVertex) s.vertex.constantLight = options.noVertexLight.value();
    s.gridLight.cheap = options.cheap || options.cheapGrid;
    return s;
}

namespace {

// q3map2's -border: each lightmap's outermost row and column of mapped luxels become pure red (255 0 0),
// so that the designer sees where every surface's lightmap ends.
void markLightmapBorders(const LightmapLayout& layout, LuxelLight& luxels) {
    for (size_t g = 0; g < layout.grids.size() && g < luxels.perGrid.size(); ++g) {
        const LuxelGrid& grid = layout.grids[g];
        std::vector<glm::vec3>& light = luxels.perGrid[g];
        for (int j = 0; j < grid.height; ++j)
            for (int i = 0; i < grid.width; ++i) {
                const size_t k = grid.index(i, j);
                const bool edge = i == 0 || j == 0 || i == grid.width - 1 || j == grid.height - 1;
                if (edge && k < light.size() && grid.mapped[k]) light[k] = glm::vec3(255.0f, 0.0f, 0.0f);
            }
    }
}

} // namespace

void finishLighting(bsp::Bsp& bsp, const DirectLighting& direct, const Scene& scene, const RayTracer& tracer,
                    const BounceSolution* bounce, const FinishSettings& settings,
                    std::span<const LightmapRequest> requests, LightingResult& result, FinishStats& stats,
                    const DirectLighting* styled) {
    if (settings.seams) timed(stats.phases, "seams", [&] { stats.seams = stitch(scene, tracer, result); });

    timed(stats.phases, "vertex light", [&] {
        // Dirt darkens a vertex's direct light only; floodlight and bounce come after it (q3map2).
        VertexLightSettings vertex = settings.vertex;
        if (settings.dirtyVertices) vertex.dirt = &settings.dirt;
        result.vertexLight = computeVertexLight(direct, result.layout, result.luxels, stats.vertex, vertex);
        // -novertex [V]: the constant alone, no bounce or floodlight on it.
        if (vertex.constantLight) return;
        // -bounceonly (with a bounce): vertex-lit surfaces keep their bounced light alone too, without the
        // floodlight of q3map2's first pass.
        const bool bounceOnly = bounce && settings.bounceOnly;
        if (bounceOnly)
            for (size_t si = 0; si < bsp.surfaces.size(); ++si)
                if (isVertexLit(scene, si))
                    for (int k = 0; k < bsp.surfaces[si].numVerts; ++k)
                        result.vertexLight[size_t(bsp.surfaces[si].firstVert + k)] = glm::vec3(0.0f);
        if (bounce) addVertexBounce(scene, tracer, *bounce, result, result.vertexLight, stats.vertex);
        if (settings.floodlight && !bounceOnly)
            addVertexFloodlight(scene, tracer, *settings.floodlight, result.vertexLight);
    });

    if (settings.border) markLightmapBorders(result.layout, result.luxels);

    if (settings.approx > 0) {
        const std::vector<uint8_t> approximable =
            approximableSurfaces(bsp, scene, direct.lights(), result.layout, result.luxels,
                                 result.vertexLight, settings.approx, settings.colour);
        stats.approximated = int(std::count(approximable.begin(), approximable.end(), uint8_t(1)));
        dropApproximatedGrids(bsp, requests, approximable, result);
    }

    if (settings.grid)
        timed(stats.phases, "light grid", [&] {
            result.gridDimensions = gridDimensions(scene.worldMins, scene.worldMaxs, settings.gridSize);
            result.grid =
                computeLightGrid(direct, result.gridDimensions, stats.grid, settings.gridLight, styled);
            if (bounce && settings.bounceGrid) addGridBounce(*bounce, result.gridDimensions, result.grid);
            result.hasGrid = true;
        });
}

StoreSummary writeLitMap(bsp::Bsp& bsp, const Scene& scene, const LightSet& lights,
                         const LightingResult& result, const OutputSettings& settings) {
    const StoreSummary stored = storeLighting(bsp, scene, lights, result, settings);
    validateBsp(bsp, settings.outputPath);
    if (settings.backup) keepBackup(settings.outputPath);
    bsp::writeBspAtomic(bsp, settings.outputPath);
    return stored;
}

LightCompile::LightCompile(LightOptions options) : options_(std::move(options)) {}

LightCompile::~LightCompile() = default;

void LightCompile::runThrough(Stage last) {
    const int from = last_ ? int(*last_) + 1 : 0;
    for (int s = from; s <= int(last); ++s)
        run(Stage(s));
}

void LightCompile::run(Stage stage) {
    spdlog::info("{} ...", stageName(stage));
    PhaseTimes own;
    timed(own, stageName(stage), [&] { runStage(stage); });
    spdlog::info("{}: {:.2f} s", stageName(stage), own.back().second);
    // The direct and finish stages are listed by their parts.
    const PhaseTimes& parts = stage == Stage::Direct   ? directPhases_
                              : stage == Stage::Finish ? report_.finish.phases
                                                       : own;
    report_.phases.insert(report_.phases.end(), parts.begin(), parts.end());
    last_ = stage;
}

void LightCompile::runStage(Stage stage) {
    switch (stage) {
    case Stage::Load:
        input_ = loadMapInput(options_);
        for (const std::string& w : input_.worldspawnWarnings)
            spdlog::warn("{}", w);
        for (const auto& e : input_.shaders->errors())
            spdlog::warn("{}:{}: {}", e.file, e.line, e.message);
        break;
    case Stage::Scene:
        scene_ =
            std::make_unique<Scene>(buildScene(*input_.bsp, *input_.shaders, *input_.files, input_.srf,
                                               std::move(input_.lightEntities), sceneSettings(options_)));
        tracer_ = std::make_unique<RayTracer>(*scene_);
        break;
    case Stage::Lights:
        lights_ = createLights(*scene_, lightSettings(options_));
        styleLights_ = separateStyledLights(lights_, externalLightmaps(options_));
        if (!styleLights_.empty()) {
            styledLights_ = mergedStyleLights(styleLights_);
            styledDirect_ = std::make_unique<DirectLighting>(*scene_, styledLights_, *tracer_);
        }
        direct_ = std::make_unique<DirectLighting>(*scene_, lights_, *tracer_);
        spdlog::info("{} surfaces, {} occluder triangles ({} sky, {} filtering); {} point lights, {} suns, "
                     "{} area-light triangles",
                     input_.bsp->surfaces.size(), scene_->opaque.triangleCount(), scene_->sky.triangleCount(),
                     scene_->filtered.triangleCount(), lights_.points.size(), lights_.suns.size(),
                     lights_.areas.size());
        break;
    case Stage::Layout:
        result_.layout = layoutLightmaps(*input_.bsp, *scene_, *tracer_, layoutSettings(options_), requests_);
        break;
    case Stage::Direct: {
        const DirectSettings settings = directSettings(options_);
        DirectResult direct = lightDirect(*direct_, result_.layout, settings);
        result_.luxels = std::move(direct.luxels);
        result_.deluxe = std::move(direct.deluxe);
        dirt_ = std::move(direct.dirt);
        report_.direct = direct.stats;
        report_.floodlight = settings.floodlight;
        directPhases_ = std::move(direct.phases);
        lightStyles(*scene_, *tracer_, styleLights_, settings, dirt_, result_, report_.direct, directPhases_);
        break;
    }
    case Stage::Bounce:
        bounce_ = lightBounce(*scene_, *tracer_, result_.layout, bounceSettings(options_), dirt_,
                              result_.luxels, report_.bounce);
        if (bounce_) bounceStyleLayers(*scene_, *tracer_, bounceSettings(options_), dirt_, result_);
        break;
    case Stage::Finish: {
        FinishSettings settings = finishSettings(options_);
        // -approx re-packs the grids, which the style layers are not remapped for: off with styles (q3map2
        // does not approximate styled lightmaps either).
        if (!result_.styles.empty() && settings.approx > 0) {
            spdlog::warn("-approx is not applied to a map with light styles");
            settings.approx = 0;
        }
        finishLighting(*input_.bsp, *direct_, *scene_, *tracer_, bounce_ ? &*bounce_ : nullptr, settings,
                       requests_, result_, report_.finish, styledDirect_.get());
        break;
    }
    case Stage::Write:
        report_.stored = writeLitMap(*input_.bsp, *scene_, lights_, result_, outputSettings(options_));
        break;
    }
}

} // namespace q3l
