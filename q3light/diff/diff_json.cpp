#include "q3light/diff/diff_json.h"

#include <cmath>

namespace q3l::diff {

namespace {

nlohmann::ordered_json vec3ToJson(glm::vec3 v) {
    return nlohmann::ordered_json::array({v.x, v.y, v.z});
}

} // namespace

nlohmann::ordered_json figuresToJson(const DiffFigures& figures) {
    nlohmann::ordered_json json;
    json["samples"] = figures.samples;
    json["mean"] = figures.mean;
    json["rmse"] = figures.rmse;
    json["psnr"] =
        std::isfinite(figures.psnr) ? nlohmann::ordered_json(figures.psnr) : nlohmann::ordered_json(nullptr);
    json["maxAbs"] = figures.maxAbs;
    json["p99"] = figures.p99;
    json["shareOver"] = figures.shareOver;
    return json;
}

nlohmann::ordered_json reportToJson(const DiffReport& report, const std::string& oldPath,
                                    const std::string& newPath, const std::vector<std::string>& violations) {
    nlohmann::ordered_json json;
    json["old"] = oldPath;
    json["new"] = newPath;
    json["threshold"] = report.threshold;
    json["pass"] = violations.empty();
    json["violations"] = violations;
    json["pages"] = {{"old", report.oldPages}, {"new", report.newPages}};
    json["noise"] = {{"old", {{"p75", report.oldNoise.p75}, {"p75Within", report.oldNoiseWithin.p75}}},
                     {"new", {{"p75", report.newNoise.p75}, {"p75Within", report.newNoiseWithin.p75}}}};
    json["lightmap"] = figuresToJson(report.lightmap);
    json["vertex"] = figuresToJson(report.vertex);

    nlohmann::ordered_json grid;
    grid["comparable"] = report.grid.comparable;
    grid["oldCells"] = report.grid.oldCells;
    grid["newCells"] = report.grid.newCells;
    grid["cellsCompared"] = report.grid.cellsCompared;
    grid["ambient"] = figuresToJson(report.grid.ambient);
    grid["directed"] = figuresToJson(report.grid.directed);
    grid["direction"] = {{"cells", report.grid.direction.cells},
                         {"meanDegrees", report.grid.direction.meanDegrees},
                         {"maxDegrees", report.grid.direction.maxDegrees},
                         {"p99Degrees", report.grid.direction.p99Degrees}};
    json["grid"] = grid;

    size_t lightmapSurfaces = 0;
    for (const SurfaceDiff& surface : report.surfaces)
        if (surface.lighting == SurfaceLighting::Lightmap) ++lightmapSurfaces;
    json["surfacesCompared"] = {{"lightmap", lightmapSurfaces},
                                {"vertex", report.surfaces.size() - lightmapSurfaces}};
    json["buried"] = {{"lightmapSamples", report.buriedSamples}, {"wholeSurfaces", report.buriedSurfaces}};

    json["mismatches"] = nlohmann::ordered_json::array();
    for (const LightingMismatch& mismatch : report.mismatches)
        json["mismatches"].push_back({{"surface", mismatch.surface},
                                      {"shader", mismatch.shader},
                                      {"centroid", vec3ToJson(mismatch.centroid)},
                                      {"oldLightmap", mismatch.oldLightmapNum},
                                      {"newLightmap", mismatch.newLightmapNum}});

    json["worst"] = nlohmann::ordered_json::array();
    for (size_t index : report.worst) {
        const SurfaceDiff& surface = report.surfaces[index];
        nlohmann::ordered_json entry = figuresToJson(surface.figures);
        entry["surface"] = surface.surface;
        entry["shader"] = surface.shader;
        entry["lighting"] = lightingName(surface.lighting);
        entry["centroid"] = vec3ToJson(surface.centroid);
        entry["oldLightmap"] = surface.oldLightmapNum;
        entry["newLightmap"] = surface.newLightmapNum;
        json["worst"].push_back(std::move(entry));
    }
    return json;
}

} // namespace q3l::diff
