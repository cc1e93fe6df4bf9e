#include "q3light/diff/diff_cli.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <span>

#include <CLI/CLI.hpp>

#include "bsp/error.h"
#include "q3light/diff/diff_json.h"
#include "q3light/diff/diff_report.h"
#include "q3light/diff/fingerprint.h"

namespace q3l::diff {

namespace {

constexpr int kExitPass = 0;
constexpr int kExitFail = 1;
constexpr int kExitBadInput = 2;

std::string format(const char* pattern, double value) {
    if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
    char text[48];
    std::snprintf(text, sizeof text, pattern, value);
    return text;
}

std::string figureRow(const std::string& name, const DiffFigures& figures) {
    char text[256];
    std::snprintf(text, sizeof text, "  %-16s %12llu %9s %8s %8s %8s %8s %8s\n", name.c_str(),
                  static_cast<unsigned long long>(figures.samples), format("%+.3f", figures.mean).c_str(),
                  format("%.3f", figures.rmse).c_str(), format("%.2f", figures.psnr).c_str(),
                  format("%.2f", figures.maxAbs).c_str(), format("%.2f", figures.p99).c_str(),
                  format("%.2f%%", 100.0 * figures.shareOver).c_str());
    return text;
}

// The figures table: the header (`over` the last column's title), the lightmap and vertex colour rows,
// and the grid's two where there are grids to compare.
std::string figureTable(const char* over, const DiffFigures& lightmap, const DiffFigures& vertex,
                        const DiffFigures* gridAmbient, const DiffFigures* gridDirected) {
    char line[512];
    std::snprintf(line, sizeof line, "  %-16s %12s %9s %8s %8s %8s %8s %8s\n", "", "samples", "mean", "RMSE",
                  "PSNR dB", "max", "p99", over);
    std::string text = line;
    text += figureRow("lightmaps", lightmap);
    text += figureRow("vertex colours", vertex);
    if (gridAmbient) text += figureRow("grid ambient", *gridAmbient);
    if (gridDirected) text += figureRow("grid directed", *gridDirected);
    return text;
}

// Against a fingerprint: the figures, the page counts, the noise and the surfaces whose mean moved most.
std::string fingerprintSummaryText(const FingerprintComparison& c, const std::string& oldPath,
                                   const std::string& newPath, int worstCount) {
    std::string text = "q3light diff: " + oldPath + " (fingerprint) -> " + newPath +
                       " (differences are new - old, 0..255; kept samples only)\n";
    text += figureTable(">8", c.lightmap, c.vertex, &c.gridAmbient, &c.gridDirected);
    char line[512];
    std::snprintf(line, sizeof line,
                  "  grid direction   %12llu cells lit in both: mean %.2f deg, p99 %.2f deg\n",
                  static_cast<unsigned long long>(c.gridDirection.cells), c.gridDirection.meanDegrees,
                  c.gridDirection.p99Degrees);
    text += line;
    std::snprintf(line, sizeof line, "  lightmaps over every sample point: mean %+.3f\n", c.lightmapMean);
    text += line;
    std::snprintf(
        line, sizeof line,
        "  lightmap pages: %d old, %d new; luxel noise (p75 |luxel - mean of 8 neighbours|): %.2f old, "
        "%.2f new\n",
        c.oldPages, c.newPages, c.oldNoise.p75, c.newNoise.p75);
    text += line;
    const size_t shown = std::min(c.surfaces.size(), size_t(std::max(worstCount, 0)));
    if (shown > 0) text += "surfaces whose mean moved most (new - old, R G B):\n";
    for (size_t k = 0; k < shown; ++k) {
        const SurfaceMeanDifference& s = c.surfaces[k];
        std::snprintf(line, sizeof line, "  %6d %-40s %+7.2f %+7.2f %+7.2f (%u samples)\n", s.surface,
                      s.shader.c_str(), double(s.difference.x), double(s.difference.y),
                      double(s.difference.z), s.samples);
        text += line;
    }
    for (const int surface : c.lightingMismatches)
        text += "  surface " + std::to_string(surface) + ": lightmapped in one file only\n";
    return text;
}

} // namespace

int runFingerprint(int argc, char** argv) {
    CLI::App app{
        "Records a lit map's lighting fingerprint (per-surface means and kept samples, vertex colours, "
        "grid cells, pages, luxel noise) for parity tests."};
    app.name("q3light fingerprint");
    std::string litPath, outPath, source;
    app.add_option("lit", litPath, "The lit BSP")->required();
    app.add_option("out", outPath, "The fingerprint to write (JSON)")->required();
    app.add_option("--source", source, "What made the lit map (tool and options), recorded as written");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& error) {
        return app.exit(error) == 0 ? kExitPass : kExitBadInput;
    }
    try {
        writeFingerprint(fingerprintOf(bsp::readBsp(litPath), litPath, source), outPath);
        return kExitPass;
    } catch (const std::exception& error) {
        std::cerr << "q3light fingerprint: " << error.what() << "\n";
        return kExitBadInput;
    }
}

std::string summaryText(const DiffReport& report, const std::string& oldPath, const std::string& newPath,
                        const std::vector<std::string>& violations, int worstCount) {
    std::string text = "q3light diff: " + oldPath + " -> " + newPath + " (threshold " +
                       format("%.2f", report.threshold) + " units; differences are new - old, 0..255)\n";
    const bool grid = report.grid.comparable;
    text += figureTable(">thresh", report.lightmap, report.vertex, grid ? &report.grid.ambient : nullptr,
                        grid ? &report.grid.directed : nullptr);
    char line[512];
    if (grid) {
        std::snprintf(
            line, sizeof line,
            "  grid direction   %12llu cells lit in both: mean %.2f deg, p99 %.2f deg, max %.2f deg\n",
            static_cast<unsigned long long>(report.grid.direction.cells), report.grid.direction.meanDegrees,
            report.grid.direction.p99Degrees, report.grid.direction.maxDegrees);
        text += line;
    } else {
        text += "  light grid: " + std::to_string(report.grid.oldCells) + " cells in old, " +
                std::to_string(report.grid.newCells) + " in new: not compared\n";
    }
    if (report.buriedSamples > 0)
        text += "  lightmap samples buried in solid, left out: " + std::to_string(report.buriedSamples) +
                " (" + std::to_string(report.buriedSurfaces) + " surfaces wholly)\n";
    text += "  surfaces compared: " + std::to_string(report.surfaces.size()) +
            ", lightmap pages: " + std::to_string(report.oldPages) + " old, " +
            std::to_string(report.newPages) + " new\n";
    std::snprintf(line, sizeof line,
                  "  luxel noise (p75 |luxel - mean of 8 neighbours|): %.2f old, %.2f new over the surfaces' "
                  "rectangles; %.2f old, %.2f new within the surfaces\n",
                  report.oldNoise.p75, report.newNoise.p75, report.oldNoiseWithin.p75,
                  report.newNoiseWithin.p75);
    text += line;

    const size_t shown = std::min(report.worst.size(), size_t(std::max(worstCount, 0)));
    if (shown > 0) {
        text += "worst surfaces by RMSE:\n";
        std::snprintf(line, sizeof line, "  %6s %-40s %-8s %22s %8s %7s %7s %7s\n", "surf", "shader", "lit",
                      "centroid (x y z)", "mean", "RMSE", "max", ">thr");
        text += line;
    }
    for (size_t rank = 0; rank < shown; ++rank) {
        const SurfaceDiff& surface = report.surfaces[report.worst[rank]];
        char centroid[64];
        std::snprintf(centroid, sizeof centroid, "%.0f %.0f %.0f", double(surface.centroid.x),
                      double(surface.centroid.y), double(surface.centroid.z));
        std::snprintf(line, sizeof line, "  %6d %-40s %-8s %22s %+8.2f %7.2f %7.2f %6.1f%%\n",
                      surface.surface, surface.shader.c_str(), lightingName(surface.lighting), centroid,
                      surface.figures.mean, surface.figures.rmse, surface.figures.maxAbs,
                      100.0 * surface.figures.shareOver);
        text += line;
    }
    for (const LightingMismatch& mismatch : report.mismatches)
        text += "  surface " + std::to_string(mismatch.surface) + " (" + mismatch.shader + "): lightmap " +
                std::to_string(mismatch.oldLightmapNum) + " in old, " +
                std::to_string(mismatch.newLightmapNum) + " in new\n";
    if (violations.empty()) {
        text += "PASS\n";
    } else {
        text += "FAIL:\n";
        for (const std::string& violation : violations)
            text += "  " + violation + "\n";
    }
    return text;
}

int runDiff(int argc, char** argv) {
    CLI::App app{
        "Compares the lighting of two compiles of the same map, on the surfaces (independent of how the "
        "lightmaps are packed), in the vertex colours and in the light grid."};
    app.name("q3light diff");
    std::string oldPath, newPath, jsonPath, reportDir;
    double maxRmse = 0, minPsnr = 0;
    DiffOptions options;
    int worstCount = 12;
    app.add_option("old", oldPath, "The reference BSP")->required();
    app.add_option("new", newPath, "The BSP to check")->required();
    app.add_option("--json", jsonPath, "Write the figures as JSON to FILE");
    app.add_option("--report", reportDir, "Write an HTML report with images into DIR");
    app.add_option("--max-rmse", maxRmse, "Fail when an RMSE (0..255 units) exceeds X");
    app.add_option("--min-psnr", minPsnr, "Fail when a PSNR falls below DB");
    app.add_option("--threshold", options.threshold,
                   "Difference (0..255 units) a sample counts as off beyond")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    app.add_option("--tolerance", options.positionTolerance, "Vertex position tolerance, map units")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    app.add_option("--samples-per-luxel", options.samplesPerLuxel, "Sample density along triangle edges")
        ->capture_default_str()
        ->check(CLI::Range(0.05, 8.0));
    app.add_option("--worst", worstCount, "How many worst surfaces to list and picture")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& error) {
        const int status = app.exit(error);
        return status == 0 ? kExitPass : kExitBadInput;
    }

    PassLimits limits;
    if (app.count("--max-rmse")) limits.maxRmse = maxRmse;
    if (app.count("--min-psnr")) limits.minPsnr = minPsnr;
    options.oldName = oldPath;
    options.newName = newPath;

    try {
        const auto start = std::chrono::steady_clock::now();
        if (oldPath.ends_with(".json")) {
            const FingerprintComparison c =
                compareWithFingerprint(readFingerprint(oldPath), bsp::readBsp(newPath), newPath);
            std::cout << fingerprintSummaryText(c, oldPath, newPath, worstCount) << std::flush;
            return kExitPass;
        }
        const bsp::Bsp oldBsp = bsp::readBsp(oldPath);
        const bsp::Bsp newBsp = bsp::readBsp(newPath);
        const DiffReport report = compareLighting(oldBsp, newBsp, options);
        const std::vector<std::string> violations = limitViolations(report, limits);
        std::cout << summaryText(report, oldPath, newPath, violations, worstCount);

        if (!jsonPath.empty()) {
            const std::string json = reportToJson(report, oldPath, newPath, violations).dump(2) + "\n";
            bsp::writeFileAtomic(jsonPath,
                                 std::span(reinterpret_cast<const uint8_t*>(json.data()), json.size()));
        }
        if (!reportDir.empty()) {
            HtmlReportOptions reportOptions;
            reportOptions.oldPath = oldPath;
            reportOptions.newPath = newPath;
            reportOptions.violations = violations;
            reportOptions.worstSurfaces = worstCount;
            reportOptions.samplesPerLuxel = options.samplesPerLuxel;
            writeHtmlReport(reportDir, oldBsp, newBsp, report, reportOptions);
            std::cout << "report: " << reportDir << "/index.html\n";
        }
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::cout << "done in " << format("%.2f", seconds) << " s\n" << std::flush;
        return violations.empty() ? kExitPass : kExitFail;
    } catch (const GeometryMismatchError& error) {
        std::cout.flush();
        std::cerr << "q3light diff: the maps' geometry differs, lighting not compared: " << error.what()
                  << "\n";
    } catch (const bsp::FormatError& error) {
        std::cout.flush();
        std::cerr << "q3light diff: " << error.what() << "\n";
    } catch (const std::exception& error) {
        std::cout.flush();
        std::cerr << "q3light diff: " << error.what() << "\n";
    }
    return kExitBadInput;
}

} // namespace q3l::diff
