#include "q3light/diff/lighting_diff.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <glm/geometric.hpp>

#include "q3light/diff/geometry_check.h"
#include "q3light/diff/surface_mesh.h"

namespace q3l::diff {

namespace {

void addColourDifference(FigureAccumulator& accumulator, glm::vec3 oldColour, glm::vec3 newColour) {
    for (int channel = 0; channel < 3; ++channel)
        accumulator.add(double(newColour[channel]) - double(oldColour[channel]));
}

// The surface's lightmap samples, except those buried in solid (counted in `buried`).
FigureAccumulator compareLightmapSurface(const bsp::Bsp& oldBsp, const bsp::Bsp& newBsp, size_t index,
                                         const SurfaceMesh& mesh, const DiffOptions& options,
                                         uint64_t& buried) {
    const LightmapSampler oldSampler(oldBsp, int(index));
    const LightmapSampler newSampler(newBsp, int(index));
    FigureAccumulator accumulator(options.threshold);
    forEachSamplePoint(mesh, options.samplesPerLuxel, [&](const MeshVertex& point) {
        if (buriedInSolid(oldBsp, point)) {
            buried += 3; // samples: one per colour channel, as FigureAccumulator counts them
            return;
        }
        addColourDifference(accumulator, oldSampler.sample(point.oldLightmap),
                            newSampler.sample(point.newLightmap));
    });
    return accumulator;
}

FigureAccumulator compareVertexSurface(const bsp::Bsp& oldBsp, const bsp::Bsp& newBsp, size_t index,
                                       const DiffOptions& options) {
    const bsp::Surface& oldSurface = oldBsp.surfaces[index];
    const bsp::Surface& newSurface = newBsp.surfaces[index];
    FigureAccumulator accumulator(options.threshold);
    for (int i = 0; i < oldSurface.numVerts; ++i) {
        const uint8_t* oldColour = oldBsp.drawVerts[size_t(oldSurface.firstVert + i)].color;
        const uint8_t* newColour = newBsp.drawVerts[size_t(newSurface.firstVert + i)].color;
        for (int channel = 0; channel < 3; ++channel)
            accumulator.add(double(newColour[channel]) - oldColour[channel]);
    }
    return accumulator;
}

bool allBlack(const bsp::GridPoint& cell) {
    for (int i = 0; i < 3; ++i)
        if (cell.ambient[i] != 0 || cell.directed[i] != 0) return false;
    return true;
}

bool hasDirectedLight(const bsp::GridPoint& cell) {
    return cell.directed[0] != 0 || cell.directed[1] != 0 || cell.directed[2] != 0;
}

GridDiff compareGrid(const bsp::Bsp& oldBsp, const bsp::Bsp& newBsp, const DiffOptions& options) {
    GridDiff grid;
    grid.oldCells = oldBsp.lightGrid.size();
    grid.newCells = newBsp.lightGrid.size();
    grid.comparable = grid.oldCells == grid.newCells;
    if (!grid.comparable) return grid;

    FigureAccumulator ambient(options.threshold);
    FigureAccumulator directed(options.threshold);
    std::vector<double> angles;
    double angleSum = 0;
    for (size_t i = 0; i < grid.oldCells; ++i) {
        const bsp::GridPoint& oldCell = oldBsp.lightGrid[i];
        const bsp::GridPoint& newCell = newBsp.lightGrid[i];
        if (allBlack(oldCell) && allBlack(newCell)) continue;
        ++grid.cellsCompared;
        for (int channel = 0; channel < 3; ++channel) {
            ambient.add(double(newCell.ambient[channel]) - oldCell.ambient[channel]);
            directed.add(double(newCell.directed[channel]) - oldCell.directed[channel]);
        }
        if (hasDirectedLight(oldCell) && hasDirectedLight(newCell)) {
            // atan2 of sine and cosine stays accurate near 0°, where acos of the dot product does not.
            const glm::dvec3 a = gridDirection(oldCell), b = gridDirection(newCell);
            const double degrees =
                std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)) * 180.0 / std::numbers::pi;
            angles.push_back(degrees);
            angleSum += degrees;
        }
    }
    grid.ambient = ambient.figures();
    grid.directed = directed.figures();
    grid.direction.cells = angles.size();
    if (!angles.empty()) {
        grid.direction.meanDegrees = angleSum / double(angles.size());
        grid.direction.maxDegrees = *std::max_element(angles.begin(), angles.end());
        grid.direction.p99Degrees = percentile(angles, 0.99);
    }
    return grid;
}

std::string formatFigure(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", value);
    return text;
}

} // namespace

const char* lightingName(SurfaceLighting lighting) {
    return lighting == SurfaceLighting::Lightmap ? "lightmap" : "vertex";
}

glm::dvec3 gridDirection(const bsp::GridPoint& cell) {
    // The renderer's decode (tr_light.c): byte 1 is the azimuth about +Z, byte 0 the angle from +Z, both in
    // steps of 2π/256.
    constexpr double kStep = 2.0 * std::numbers::pi / 256.0;
    const double azimuth = double(cell.latLong[1]) * kStep;
    const double polar = double(cell.latLong[0]) * kStep;
    return {std::cos(azimuth) * std::sin(polar), std::sin(azimuth) * std::sin(polar), std::cos(polar)};
}

DiffReport compareLighting(const bsp::Bsp& oldBsp, const bsp::Bsp& newBsp, const DiffOptions& options) {
    checkSurfaceRecords(oldBsp, options.oldName);
    checkSurfaceRecords(newBsp, options.newName);
    if (auto difference = findGeometryDifference(oldBsp, options.oldName, newBsp, options.newName,
                                                 options.positionTolerance))
        throw GeometryMismatchError(*difference);

    DiffReport report;
    report.threshold = options.threshold;
    report.oldPages = oldBsp.numLightmaps();
    report.newPages = newBsp.numLightmaps();
    report.oldNoise = luxelNoise(oldBsp);
    report.newNoise = luxelNoise(newBsp);
    report.oldNoiseWithin = luxelNoiseWithinSurfaces(oldBsp);
    report.newNoiseWithin = luxelNoiseWithinSurfaces(newBsp);
    FigureAccumulator lightmapTotal(options.threshold);
    FigureAccumulator vertexTotal(options.threshold);

    for (size_t index = 0; index < oldBsp.surfaces.size(); ++index) {
        const bsp::Surface& oldSurface = oldBsp.surfaces[index];
        const bsp::Surface& newSurface = newBsp.surfaces[index];
        if (oldSurface.surfaceType == bsp::SurfaceFlare) continue;
        const bool oldLightmapped = oldSurface.lightmapNum >= 0;
        const bool newLightmapped = newSurface.lightmapNum >= 0;
        const SurfaceMesh mesh = buildSurfaceMesh(oldBsp, newBsp, int(index));

        if (oldLightmapped != newLightmapped) {
            report.mismatches.push_back({int(index), oldBsp.shaderName(int(index)), meshCentroid(mesh),
                                         oldSurface.lightmapNum, newSurface.lightmapNum});
            continue;
        }
        if (!oldLightmapped && oldSurface.numVerts == 0) continue;

        SurfaceDiff surface;
        surface.surface = int(index);
        surface.shader = oldBsp.shaderName(int(index));
        surface.centroid = meshCentroid(mesh);
        surface.oldLightmapNum = oldSurface.lightmapNum;
        surface.newLightmapNum = newSurface.lightmapNum;
        surface.lighting = oldLightmapped ? SurfaceLighting::Lightmap : SurfaceLighting::Vertex;
        uint64_t buried = 0;
        FigureAccumulator accumulator =
            oldLightmapped ? compareLightmapSurface(oldBsp, newBsp, index, mesh, options, buried)
                           : compareVertexSurface(oldBsp, newBsp, index, options);
        report.buriedSamples += buried;
        surface.buriedSamples = buried;
        surface.figures = accumulator.figures();
        if (oldLightmapped && surface.figures.samples == 0 && buried > 0) {
            ++report.buriedSurfaces;
            continue;
        }
        (oldLightmapped ? lightmapTotal : vertexTotal).merge(accumulator);
        report.surfaces.push_back(std::move(surface));
    }
    report.lightmap = lightmapTotal.figures();
    report.vertex = vertexTotal.figures();
    report.grid = compareGrid(oldBsp, newBsp, options);

    for (size_t i = 0; i < report.surfaces.size(); ++i)
        if (report.surfaces[i].figures.rmse > 0) report.worst.push_back(i);
    std::stable_sort(report.worst.begin(), report.worst.end(), [&](size_t a, size_t b) {
        return report.surfaces[a].figures.rmse > report.surfaces[b].figures.rmse;
    });
    return report;
}

std::vector<std::string> limitViolations(const DiffReport& report, const PassLimits& limits) {
    std::vector<std::string> violations;
    if (!report.mismatches.empty())
        violations.push_back(std::to_string(report.mismatches.size()) +
                             " surface(s) lightmapped in one file only, first surface " +
                             std::to_string(report.mismatches.front().surface));
    if (!report.grid.comparable)
        violations.push_back("light grids differ in size (" + std::to_string(report.grid.oldCells) + " and " +
                             std::to_string(report.grid.newCells) + " cells)");

    const std::pair<const char*, const DiffFigures*> figures[] = {{"lightmap", &report.lightmap},
                                                                  {"vertex colours", &report.vertex},
                                                                  {"grid ambient", &report.grid.ambient},
                                                                  {"grid directed", &report.grid.directed}};
    const bool defaultLimit = !limits.maxRmse && !limits.minPsnr;
    for (const auto& [name, value] : figures) {
        if (value->samples == 0) continue;
        if (defaultLimit && value->maxAbs > report.threshold)
            violations.push_back(std::string(name) + ": max difference " + formatFigure(value->maxAbs) +
                                 " exceeds the threshold " + formatFigure(report.threshold));
        if (limits.maxRmse && value->rmse > *limits.maxRmse)
            violations.push_back(std::string(name) + ": RMSE " + formatFigure(value->rmse) + " exceeds " +
                                 formatFigure(*limits.maxRmse));
        if (limits.minPsnr && value->psnr < *limits.minPsnr)
            violations.push_back(std::string(name) + ": PSNR " + formatFigure(value->psnr) + " dB is below " +
                                 formatFigure(*limits.minPsnr) + " dB");
    }
    return violations;
}

} // namespace q3l::diff
