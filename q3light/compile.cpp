#include "q3light/compile.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sys/resource.h>
#include <unistd.h>

#include <glm/geometric.hpp>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include "bsp/bsp.h"
#include "bsp/error.h"
#include "bsp/map_file.h"
#include "bsp/srf.h"
#include "q3light/bounce.h"
#include "q3light/deluxe.h"
#include "q3light/direct.h"
#include "q3light/dirt.h"
#include "q3light/external_lightmaps.h"
#include "q3light/floodlight.h"
#include "q3light/lightgrid.h"
#include "q3light/lightmap_alloc.h"
#include "q3light/lights.h"
#include "q3light/phong.h"
#include "q3light/scene.h"
#include "q3light/seams.h"
#include "q3light/trace_embree.h"
#include "q3light/vertexlight.h"
#include "q3light/write.h"

namespace q3l {

namespace {

using Clock = std::chrono::steady_clock;

// Times each phase and prints one line per phase (the summary lists them again).
class PhaseTimer {
  public:
    void start(const char* name) {
        name_ = name;
        begin_ = Clock::now();
        spdlog::info("{} ...", name);
    }
    double stop() {
        const double seconds = std::chrono::duration<double>(Clock::now() - begin_).count();
        phases_.push_back({name_, seconds});
        spdlog::info("{}: {:.2f} s", name_, seconds);
        return seconds;
    }
    const std::vector<std::pair<std::string, double>>& phases() const { return phases_; }

  private:
    std::string name_;
    Clock::time_point begin_;
    std::vector<std::pair<std::string, double>> phases_;
};

double peakMemoryMiB() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return double(usage.ru_maxrss) / 1024.0;
}

std::vector<bsp::Entity> loadLightEntities(const LightOptions& options, const std::vector<bsp::Entity>& bspEntities) {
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

// Vertex-lit surfaces gather the solved radiosity at each vertex (lightmapped ones read their luxels).
void addVertexBounce(const Scene& scene, const BounceSolution& bounce, std::vector<glm::vec3>& vertexLight) {
    forEachVertexSample(
        scene, [&](size_t si) { return isVertexLit(scene, si); },
        [&](size_t v, const glm::vec3& p, const glm::vec3& n) { vertexLight[v] += bounce.indirectAt(p, n, 64); });
}

// -bouncegrid: each cell's incoming bounced light split into directed and ambient parts the way the
// direct lights are (lightgrid.h), along the cell's existing dominant direction (without the extra eighth
// of the directed colour, which q3map2 adds for direct light only).
void addGridBounce(const BounceSolution& bounce, const GridDimensions& dims, std::vector<GridCellLight>& cells) {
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

} // namespace

void compileLighting(const LightOptions& options) {
    PhaseTimer timer;
    const auto wallStart = Clock::now();
    std::optional<tbb::global_control> threadLimit;
    if (options.threads > 0)
        threadLimit.emplace(tbb::global_control::max_allowed_parallelism, size_t(options.threads));
    for (const std::string& name : options.unimplemented)
        spdlog::warn("option -{} is accepted but not implemented in this version; it has no effect", name);

    timer.start("load");
    bsp::Bsp bsp = bsp::readBsp(options.bspPath);
    const std::vector<bsp::Entity> bspEntities = bsp::parseEntities(bsp.entities, options.bspPath);
    std::vector<bsp::Entity> lightEntities = loadLightEntities(options, bspEntities);
    const std::optional<bsp::SrfFile> srf =
        bsp::readSrfIfPresent(std::filesystem::path(options.bspPath).replace_extension(".srf").string());
    bsp::FileSystemOptions fsOptions{options.basePaths, options.baseGame, options.game};
    const bsp::FileSystem fs(fsOptions);
    const bsp::ShaderLibrary shaders = bsp::ShaderLibrary::loadAll(fs);
    for (const auto& e : shaders.errors())
        spdlog::warn("{}:{}: {}", e.file, e.line, e.message);
    timer.stop();

    // A BSP lit before with -external points at generated shaders: back to the shaders it was built with.
    restoreBaseShaders(bsp, shaders);

    timer.start("scene");
    const Scene scene = buildScene(bsp, shaders, fs, srf, std::move(lightEntities), options);
    const RayTracer tracer(scene);
    const LightSet lights = createLights(scene, options);
    timer.stop();
    spdlog::info("{} surfaces, {} occluder triangles ({} sky, {} filtering); {} point lights, {} suns, "
                 "{} area-light triangles",
                 bsp.surfaces.size(), scene.opaque.triangleCount(), scene.sky.triangleCount(),
                 scene.filtered.triangleCount(), lights.points.size(), lights.suns.size(), lights.areas.size());

    timer.start("lightmaps");
    // Phong shading: smoothed vertex normals (q3map_shadeAngle, -shade/-shadeangle) before the luxel
    // normals are interpolated from them.
    smoothNormals(bsp, scene, options.shadeAngle);
    std::vector<LightmapRequest> requests;
    for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
        const SurfaceMaterial& m = scene.materials[i];
        if (m.mode != LightingMode::Lightmap) continue;
        // -samplescale multiplies every surface's sample size; -minsamplesize stays the floor.
        requests.push_back(
            {int(i), std::max(m.sampleSize * options.sampleScale, options.minSampleSize), m.lightmapAxis});
    }
    LightingResult result;
    result.layout = allocateLightmaps(bsp, requests, options.lightmapSize);
    timer.stop();

    timer.start("direct light");
    const DirectLighting direct(scene, lights, tracer);
    LightmapDirectStats luxelStats;
    result.luxels = lightLuxels(direct, result.layout, options, luxelStats);
    timer.stop();

    // Floodlight adds to the direct light; dirt then darkens both (and, below, what bounces).
    const std::optional<FloodlightSettings> floodlight = floodlightSettings(options, scene.entities);
    if (floodlight) {
        timer.start("floodlight");
        addLuxelFloodlight(scene, tracer, result.layout, *floodlight, result.luxels.grids);
        timer.stop();
    }
    DirtMaps dirt;
    const DirtSettings dirtParameters = dirtSettings(options);
    if (options.dirty) {
        timer.start("dirt");
        dirt = computeLuxelDirt(scene, tracer, result.layout, dirtParameters);
        for (size_t gi = 0; gi < dirt.grids.size(); ++gi)
            for (size_t k = 0; k < dirt.grids[gi].size(); ++k)
                result.luxels.grids[gi][k] *= dirt.grids[gi][k];
        timer.stop();
    }
    if (options.deluxe) {
        timer.start("deluxe");
        result.deluxe = computeDeluxeDirections(direct, result.layout, options.deluxeMode == 1);
        timer.stop();
    }

    BounceStats bounceStats;
    std::optional<BounceSolution> bounce; // kept for vertex-lit surfaces and the grid
    if (options.bounce > 0) {
        timer.start("bounce");
        // Dirt applies to all light, bounced light too: the bounce pass adds to the luxels, and what it
        // added is darkened like the rest.
        std::vector<std::vector<glm::vec3>> beforeBounce;
        if (options.dirty) beforeBounce = result.luxels.grids;
        bounce.emplace(solveBounce(scene, tracer, result.layout, result.luxels, bounceSettings(options), bounceStats));
        if (options.dirty)
            for (size_t gi = 0; gi < dirt.grids.size(); ++gi)
                for (size_t k = 0; k < dirt.grids[gi].size(); ++k) {
                    glm::vec3& c = result.luxels.grids[gi][k];
                    c = beforeBounce[gi][k] + (c - beforeBounce[gi][k]) * dirt.grids[gi][k];
                }
        timer.stop();
    }

    SeamStats seamStats;
    if (options.seams) {
        // Light may cross a seam only where nothing stands between the two luxels' sample points.
        const SeamConnected connected = [&](const glm::vec3& pa, const glm::vec3& na, const glm::vec3& pb,
                                            const glm::vec3& nb) {
            const glm::vec3 a = liftSamplePoint(scene, pa, na), b = liftSamplePoint(scene, pb, nb);
            const float distance = glm::length(b - a);
            if (distance <= RayTracer::startOffset(a)) return true;
            return tracer.intersect(a, (b - a) / distance, distance).hit == false;
        };
        timer.start("seams");
        seamStats = stitchSeams(result.layout, result.luxels.grids, connected);
        timer.stop();
    }

    DirectStats vertexStats, gridStats;
    timer.start("vertex light");
    result.vertexLight = computeVertexLight(direct, result.layout, result.luxels, vertexStats);
    if (bounce) addVertexBounce(scene, *bounce, result.vertexLight);
    if (floodlight) addVertexFloodlight(scene, tracer, *floodlight, result.vertexLight);
    if (options.dirty) {
        const std::vector<float> vertexDirt = computeVertexDirt(scene, tracer, dirtParameters);
        for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
            if (scene.materials[i].mode != LightingMode::Vertex) continue;
            const bsp::Surface& s = bsp.surfaces[i];
            for (int k = 0; k < s.numVerts; ++k)
                result.vertexLight[size_t(s.firstVert + k)] *= vertexDirt[size_t(s.firstVert + k)];
        }
    }
    timer.stop();

    int approximated = 0;
    if (options.approx > 0) {
        const std::vector<uint8_t> approximable = approximableSurfaces(
            bsp, scene, lights, result.layout, result.luxels, result.vertexLight, options);
        approximated = int(std::count(approximable.begin(), approximable.end(), uint8_t(1)));
        dropApproximatedGrids(bsp, requests, approximable, result);
    }

    if (!options.noGrid) {
        timer.start("light grid");
        glm::vec3 gridSize(64.0f, 64.0f, 128.0f);
        for (const bsp::Entity& e : scene.entities)
            if (e.classname() == "worldspawn")
                if (auto g = e.getVec3("gridsize")) {
                    if (std::isfinite(g->x + g->y + g->z) && g->x > 0 && g->y > 0 && g->z > 0)
                        gridSize = *g;
                    else
                        spdlog::warn("{}: worldspawn gridsize '{}' is not three positive numbers; using 64 64 128",
                                     options.mapPath, e.get("gridsize"));
                }
        result.gridDimensions = gridDimensions(scene.worldMins, scene.worldMaxs, gridSize);
        GridSettings gridSettings;
        gridSettings.fast = options.fast || options.faster;
        result.grid = computeLightGrid(direct, result.gridDimensions, gridStats, gridSettings);
        if (bounce && options.bounceGrid) addGridBounce(*bounce, result.gridDimensions, result.grid);
        result.hasGrid = true;
        timer.stop();
    }

    timer.start("write");
    const StoreSummary stored = storeLighting(bsp, scene, lights, result, options);
    validateBsp(bsp, options.outputPath);
    // The original stays as foo.bsp.bak when it is overwritten (a hard link when possible, else a copy),
    // made before the new file is renamed over it.
    if (options.backup && std::filesystem::exists(options.outputPath)) {
        const std::string backupPath = options.outputPath + ".bak";
        std::error_code ec;
        std::filesystem::remove(backupPath, ec);
        std::filesystem::create_hard_link(options.outputPath, backupPath, ec);
        if (ec) std::filesystem::copy_file(options.outputPath, backupPath, ec);
        if (ec) throw bsp::FormatError(backupPath, "cannot write the backup: " + ec.message());
    }
    bsp::writeBspAtomic(bsp, options.outputPath);
    timer.stop();

    // Summary.
    const double wall = std::chrono::duration<double>(Clock::now() - wallStart).count();
    const uint64_t rays = tracer.raysTraced();
    std::printf("q3light: %s → %s\n", options.bspPath.c_str(), options.outputPath.c_str());
    std::printf("  surfaces %zu (lightmapped %zu), luxels %llu in %d pages, lights %zu point + %zu sun + %zu area\n",
                bsp.surfaces.size(), result.layout.grids.size(), (unsigned long long)luxelStats.luxels,
                result.layout.numPages, lights.points.size(), lights.suns.size(), lights.areas.size());
    std::printf("  rays %llu (%.2f M/s over the whole run), grid %d×%d×%d, peak memory %.0f MiB, threads %d\n",
                (unsigned long long)rays, wall > 0 ? double(rays) / wall / 1e6 : 0.0,
                result.gridDimensions.counts[0], result.gridDimensions.counts[1],
                result.gridDimensions.counts[2], peakMemoryMiB(),
                options.threads > 0 ? options.threads : tbb::info::default_concurrency());
    if (options.dirty || floodlight || options.deluxe || stored.external || options.approx > 0 ||
        options.sampleScale != 1.0f) {
        std::printf("  extras:");
        if (options.dirty)
            std::printf(" dirt (mode %d, depth %g, %llu rays),", options.dirtMode, double(options.dirtDepth),
                        (unsigned long long)dirt.rays);
        if (floodlight)
            std::printf(" floodlight %g at %g units,", double(floodlight->intensity),
                        double(floodlight->distance));
        if (options.deluxe) std::printf(" deluxe %s space,", options.deluxeMode == 1 ? "tangent" : "world");
        if (options.sampleScale != 1.0f) std::printf(" sample scale %g,", double(options.sampleScale));
        if (options.approx > 0)
            std::printf(" %d surfaces vertex lit by -approx %d,", approximated, options.approx);
        if (stored.external)
            std::printf(" %d external %d² pages (%d images, %d shaders) in %s,", stored.lightmapPages,
                        stored.pageSize, stored.externalImages, stored.externalShaders,
                        externalLightmapPaths(options).lightmapFolder.c_str());
        std::printf(" seams stitched %llu luxels\n", (unsigned long long)seamStats.stitched);
    }
    std::printf("  time:");
    for (const auto& [name, seconds] : timer.phases())
        std::printf(" %s %.2fs,", name.c_str(), seconds);
    std::printf(" total %.2fs\n", wall);
    if (options.verbose) {
        const DirectStats& d = luxelStats.direct;
        std::printf("  skipped: %llu light tests culled by PVS, %llu by plane side, %llu by envelope, %llu by spot "
                    "cone, %llu suns facing away; %llu of %llu tests traced a shadow ray\n",
                    (unsigned long long)d.culledByPvs, (unsigned long long)d.culledByPlane,
                    (unsigned long long)d.culledByEnvelope, (unsigned long long)d.culledBySpot,
                    (unsigned long long)d.sunSkipped, (unsigned long long)d.shadowRays,
                    (unsigned long long)d.lightTests);
        std::printf("  adaptive subsamples on %llu luxels; vertex samples %llu; grid samples %llu\n",
                    (unsigned long long)luxelStats.adaptiveLuxels, (unsigned long long)vertexStats.samples,
                    (unsigned long long)gridStats.samples);
        if (options.bounce > 0)
            std::printf("  bounce: %s\n", bounceStats.summary().c_str());
    }
}

int runLight(int argc, char** argv) {
    std::optional<LightOptions> options;
    try {
        options = parseLightOptions(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
    if (!options) return 0;
    spdlog::set_pattern(isatty(fileno(stderr)) ? "%^%l%$: %v" : "%l: %v");
    spdlog::set_level(options->verbose ? spdlog::level::debug : spdlog::level::info);
    try {
        compileLighting(*options);
    } catch (const bsp::FormatError& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "q3light: %s\n", e.what());
        return 2;
    }
    return 0;
}

} // namespace q3l
