#include "q3light/compile.h"

#include <chrono>
#include <cstdio>
#include <optional>
#include <string>
#include <sys/resource.h>
#include <unistd.h>

#include <spdlog/spdlog.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include "bsp/error.h"
#include "q3light/external_lightmaps.h"
#include "q3light/pipeline.h"

namespace q3l {

namespace {

double peakMemoryMiB() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return double(usage.ru_maxrss) / 1024.0;
}

// One line per option given that has no effect in this version.
void noteOptionsWithoutEffect(const LightOptions& options) {
    for (const settings::SettingBase* s : options.all()) {
        if (s->source() != settings::Source::CommandLine) continue;
        if (s->declaration().status == settings::Status::NoEffect)
            spdlog::info("-{}: accepted for q3map2 compatibility, no effect ({})", s->name(),
                         s->declaration().note);
        else if (s->declaration().status == settings::Status::Pending)
            spdlog::warn("-{}: accepted for q3map2 compatibility, but not implemented yet: it has no effect",
                         s->name());
    }
}

void printSummary(const LightCompile& compile, double wall) {
    const LightOptions& o = compile.options();
    const LightCompile::Report& r = compile.report();
    const LightingResult& result = compile.result();
    const LightSet& lights = compile.lights();
    const uint64_t rays = compile.tracer().raysTraced();
    std::printf("q3light: %s → %s\n", o.bspPath.c_str(), o.outputPath.c_str());
    std::printf(
        "  surfaces %zu (lightmapped %zu), luxels %llu in %d pages, lights %zu point + %zu sun + %zu area\n",
        compile.bsp().surfaces.size(), result.layout.grids.size(), (unsigned long long)r.direct.luxels,
        r.stored.lightmapPages, lights.points.size(), lights.suns.size(), lights.areas.size());
    if (!compile.styleLights().empty()) {
        size_t styled = 0;
        for (const StyleLights& style : compile.styleLights())
            styled += style.lights.points.size() + style.lights.areas.size() + style.lights.suns.size();
        std::printf(
            "  light styles: %zu styled lights (points, area pieces, suns) in %zu styles, %d layers, %d page "
            "images, %d shaders\n",
            styled, compile.styleLights().size(), r.stored.styleLayers, r.stored.styleImages,
            r.stored.styleShaders);
    }
    std::printf(
        "  rays %llu (%.2f M/s over the whole run), grid %d×%d×%d, peak memory %.0f MiB, threads %d\n",
        (unsigned long long)rays, wall > 0 ? double(rays) / wall / 1e6 : 0.0, result.gridDimensions.counts[0],
        result.gridDimensions.counts[1], result.gridDimensions.counts[2], peakMemoryMiB(),
        o.threads > 0 ? o.threads.value() : tbb::info::default_concurrency());
    const bool dirty = o.dirty, deluxe = deluxeMaps(o);
    if (dirty || r.floodlight || deluxe || r.stored.external || o.approx > 0 || o.sampleScale != 1.0f) {
        std::printf("  extras:");
        if (dirty)
            std::printf(" dirt (mode %d, depth %g, %llu rays),", o.dirtMode.value(),
                        double(o.dirtDepth.value()), (unsigned long long)compile.dirt().rays);
        if (r.floodlight)
            std::printf(" floodlight %g at %g units,", double(r.floodlight->intensity),
                        double(r.floodlight->distance));
        if (deluxe) std::printf(" deluxe %s space,", o.deluxeMode == 1 ? "tangent" : "world");
        if (o.sampleScale != 1.0f) std::printf(" sample scale %g,", double(o.sampleScale.value()));
        if (o.approx > 0)
            std::printf(" %d surfaces vertex lit by -approx %d,", r.finish.approximated, o.approx.value());
        if (r.stored.external)
            std::printf(" %d external %d² pages (%d images, %d shaders) in %s,", r.stored.lightmapPages,
                        r.stored.pageSize, r.stored.externalImages, r.stored.externalShaders,
                        externalLightmapPaths(o.outputPath, o.lightmapDir).lightmapFolder.c_str());
        std::printf(" seams stitched %llu luxels\n", (unsigned long long)r.finish.seams.stitched);
    }
    std::printf("  time:");
    for (const auto& [name, seconds] : r.phases)
        std::printf(" %s %.2fs,", name.c_str(), seconds);
    std::printf(" total %.2fs\n", wall);
    if (o.bounce > 0) std::printf("  bounce: %s\n", r.bounce.summary().c_str());
    if (!o.verbose) return;
    std::printf("  settings:");
    for (const std::string& line : describeNonDefaultSettings(o))
        std::printf(" %s;", line.c_str());
    std::printf("\n");
    const DirectStats& d = r.direct.direct;
    std::printf(
        "  skipped: %llu light tests culled by PVS, %llu by plane side, %llu by envelope, %llu by spot "
        "cone, %llu suns facing away; %llu of %llu tests traced a shadow ray\n",
        (unsigned long long)d.culledByPvs, (unsigned long long)d.culledByPlane,
        (unsigned long long)d.culledByEnvelope, (unsigned long long)d.culledBySpot,
        (unsigned long long)d.sunSkipped, (unsigned long long)d.shadowRays, (unsigned long long)d.lightTests);
    std::printf("  adaptive subsamples %llu; vertex samples %llu; grid samples %llu\n",
                (unsigned long long)r.direct.adaptiveSamples, (unsigned long long)r.finish.vertex.samples,
                (unsigned long long)r.finish.grid.samples);
}

} // namespace

void compileLighting(const LightOptions& options) {
    const auto wallStart = std::chrono::steady_clock::now();
    std::optional<tbb::global_control> threadLimit;
    if (options.threads > 0)
        threadLimit.emplace(tbb::global_control::max_allowed_parallelism, size_t(options.threads.value()));
    noteOptionsWithoutEffect(options);
    LightCompile compile(options);
    compile.runThrough(Stage::Write);
    printSummary(compile,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count());
}

int runOptions(int argc, char** argv) {
    if (argc == 2 && std::string(argv[1]) == "--markdown") {
        std::fputs(lightOptionsMarkdown().c_str(), stdout);
        return 0;
    }
    if (argc != 1) {
        std::fprintf(stderr, "usage: q3light options [--markdown]\n");
        return 2;
    }
    std::fputs(lightUsage().c_str(), stdout);
    return 0;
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
