#include "q3light/info.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>

#include <CLI/CLI.hpp>

#include "bsp/bsp.h"
#include "bsp/entities.h"
#include "bsp/error.h"

namespace q3l {

namespace {

// The engine's default light grid cell (R_LoadLightGrid), map units.
constexpr float kDefaultGridSize[3] = {64.0f, 64.0f, 128.0f};

const char* surfaceTypeName(int32_t type) {
    switch (type) {
    case bsp::SurfaceBad:
        return "bad";
    case bsp::SurfacePlanar:
        return "planar";
    case bsp::SurfacePatch:
        return "patch";
    case bsp::SurfaceTriangles:
        return "triangles";
    case bsp::SurfaceFlare:
        return "flare";
    case bsp::SurfaceFoliage:
        return "foliage";
    default:
        return "unknown";
    }
}

// Records in each lump as the parsed Bsp holds them (entities: entities; lightmaps: pages; visibility:
// clusters).
int64_t lumpCount(const bsp::Bsp& b, size_t entityCount, int lump) {
    switch (lump) {
    case bsp::LumpEntities:
        return int64_t(entityCount);
    case bsp::LumpShaders:
        return int64_t(b.shaders.size());
    case bsp::LumpPlanes:
        return int64_t(b.planes.size());
    case bsp::LumpNodes:
        return int64_t(b.nodes.size());
    case bsp::LumpLeafs:
        return int64_t(b.leafs.size());
    case bsp::LumpLeafSurfaces:
        return int64_t(b.leafSurfaces.size());
    case bsp::LumpLeafBrushes:
        return int64_t(b.leafBrushes.size());
    case bsp::LumpModels:
        return int64_t(b.models.size());
    case bsp::LumpBrushes:
        return int64_t(b.brushes.size());
    case bsp::LumpBrushSides:
        return int64_t(b.brushSides.size());
    case bsp::LumpDrawVerts:
        return int64_t(b.drawVerts.size());
    case bsp::LumpDrawIndexes:
        return int64_t(b.drawIndexes.size());
    case bsp::LumpFogs:
        return int64_t(b.fogs.size());
    case bsp::LumpSurfaces:
        return int64_t(b.surfaces.size());
    case bsp::LumpLightmaps:
        return b.numLightmaps();
    case bsp::LumpLightGrid:
        return int64_t(b.lightGrid.size());
    case bsp::LumpVisibility:
        return b.visibility.numClusters;
    default:
        return 0;
    }
}

std::string vec3Text(const nlohmann::ordered_json& v) {
    char buffer[128];
    std::snprintf(buffer, sizeof buffer, "%g %g %g", v[0].get<double>(), v[1].get<double>(),
                  v[2].get<double>());
    return buffer;
}

void printText(const nlohmann::ordered_json& info) {
    std::printf("%s: %s version %d, %lld bytes\n", info["file"].get<std::string>().c_str(),
                info["magic"].get<std::string>().c_str(), info["version"].get<int>(),
                info["fileSize"].get<long long>());
    std::printf("\n%-3s %-13s %10s %10s %8s\n", "#", "lump", "offset", "length", "count");
    for (const auto& lump : info["lumps"])
        std::printf("%-3d %-13s %10lld %10lld %8lld\n", lump["index"].get<int>(),
                    lump["name"].get<std::string>().c_str(), lump["offset"].get<long long>(),
                    lump["length"].get<long long>(), lump["count"].get<long long>());

    std::printf("\nsurfaces: %lld\n", info["surfaces"]["total"].get<long long>());
    for (const auto& [type, count] : info["surfaces"]["byType"].items())
        std::printf("  %-10s %lld\n", type.c_str(), count.get<long long>());

    const auto& lightmaps = info["lightmaps"];
    const long long highest = lightmaps["highestIndex"].get<long long>();
    std::printf("\nlightmaps: %lld pages in the BSP", lightmaps["count"].get<long long>());
    if (highest >= 0) {
        std::printf("; surfaces use pages up to %lld\n", highest);
    } else {
        std::printf("; no surface uses a page\n");
    }

    const auto& grid = info["lightGrid"];
    std::printf("\nlight grid: size %s%s, origin %s\n", vec3Text(grid["size"]).c_str(),
                grid["sizeFromWorldspawn"].get<bool>() ? " (worldspawn gridsize)" : " (default)",
                vec3Text(grid["origin"]).c_str());
    std::printf("  bounds %d x %d x %d = %lld points expected, %lld in the lump%s\n",
                grid["bounds"][0].get<int>(), grid["bounds"][1].get<int>(), grid["bounds"][2].get<int>(),
                grid["expectedPoints"].get<long long>(), grid["points"].get<long long>(),
                grid["points"].get<long long>() == 0                                         ? " (unlit)"
                : grid["points"].get<long long>() == grid["expectedPoints"].get<long long>() ? ""
                                                                                             : " (MISMATCH)");

    std::printf("\nentities: %lld\n", info["entities"]["count"].get<long long>());
    for (const auto& [classname, count] : info["entities"]["byClassname"].items())
        std::printf("  %-32s %lld\n", classname.c_str(), count.get<long long>());
}

} // namespace

nlohmann::ordered_json bspInfo(std::span<const uint8_t> bytes, const std::string& name) {
    const bsp::Bsp b = bsp::parseBsp(bytes, name); // validates the header too, so it can be read below
    const std::vector<bsp::Entity> entities = bsp::parseEntities(b.entities, name + " (entities lump)");

    nlohmann::ordered_json info;
    info["file"] = name;
    info["magic"] = std::string(reinterpret_cast<const char*>(bytes.data()), 4);
    int32_t version;
    std::memcpy(&version, bytes.data() + 4, 4);
    info["version"] = version;
    info["fileSize"] = bytes.size();

    nlohmann::ordered_json lumps = nlohmann::ordered_json::array();
    for (int i = 0; i < bsp::kLumpCount; ++i) {
        int32_t offsetAndLength[2];
        std::memcpy(offsetAndLength, bytes.data() + 8 + size_t(i) * 8, 8);
        lumps.push_back({{"index", i},
                         {"name", bsp::lumpName(i)},
                         {"offset", offsetAndLength[0]},
                         {"length", offsetAndLength[1]},
                         {"count", lumpCount(b, entities.size(), i)}});
    }
    info["lumps"] = lumps;

    nlohmann::ordered_json byType;
    for (const char* type : {"planar", "patch", "triangles", "flare", "foliage", "bad"})
        byType[type] = 0;
    int highestLightmap = -1;
    for (const bsp::Surface& s : b.surfaces) {
        byType[surfaceTypeName(s.surfaceType)] = byType[surfaceTypeName(s.surfaceType)].get<int64_t>() + 1;
        highestLightmap = std::max(highestLightmap, int(s.lightmapNum));
    }
    info["surfaces"] = {{"total", b.surfaces.size()}, {"byType", byType}};
    info["lightmaps"] = {{"count", b.numLightmaps()}, {"highestIndex", highestLightmap}};

    // The light grid as the renderer lays it over the world model's bounds (R_LoadLightGrid).
    float size[3] = {kDefaultGridSize[0], kDefaultGridSize[1], kDefaultGridSize[2]};
    bool sizeFromWorldspawn = false;
    if (const int world = bsp::findEntity(entities, "worldspawn"); world >= 0) {
        if (const std::optional<glm::vec3> key = entities[size_t(world)].getVec3("gridsize");
            key && key->x > 0 && key->y > 0 && key->z > 0) {
            size[0] = key->x;
            size[1] = key->y;
            size[2] = key->z;
            sizeFromWorldspawn = true;
        }
    }
    float origin[3] = {0, 0, 0};
    int bounds[3] = {0, 0, 0};
    if (!b.models.empty()) {
        for (int i = 0; i < 3; ++i) {
            const float first = std::ceil(b.models[0].mins[i] / size[i]);
            const float last = std::floor(b.models[0].maxs[i] / size[i]);
            origin[i] = size[i] * first + 0.0f; // + 0 turns ceil's -0 into 0 for printing
            bounds[i] = std::max(0, int(last - first) + 1);
        }
    }
    const int64_t expected = int64_t(bounds[0]) * bounds[1] * bounds[2];
    info["lightGrid"] = {{"size", {size[0], size[1], size[2]}},
                         {"sizeFromWorldspawn", sizeFromWorldspawn},
                         {"origin", {origin[0], origin[1], origin[2]}},
                         {"bounds", {bounds[0], bounds[1], bounds[2]}},
                         {"expectedPoints", expected},
                         {"points", b.lightGrid.size()}};

    std::map<std::string, int64_t> byClassname;
    for (const bsp::Entity& e : entities)
        ++byClassname[e.classname()];
    info["entities"] = {{"count", entities.size()}, {"byClassname", byClassname}};
    return info;
}

int runInfo(int argc, char** argv) {
    CLI::App app{"Prints the structure of a Quake 3 BSP file.", "q3light info"};
    std::string path;
    bool json = false;
    app.add_option("file", path, "the .bsp file")->required();
    app.add_flag("--json", json, "machine-readable output (keys in docs/formats.md)");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }
    try {
        const std::vector<uint8_t> bytes = bsp::readWholeFile(path);
        const nlohmann::ordered_json info = bspInfo(bytes, path);
        if (json) {
            std::printf("%s\n", info.dump(2).c_str());
        } else {
            printText(info);
        }
    } catch (const bsp::FormatError& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
    return 0;
}

} // namespace q3l
