// Shared helpers for tests: where the real data is, temporary folders, BSP extraction from pk3s.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "bsp/bsp.h"
#include "bsp/filesystem.h"

namespace q3test {

// The installed OpenArena base path (holds baseoa/); the test fails (not skips) when it is missing.
std::string openArenaBase();
// maps/testmaps from the repository: a game base path with baseq3/.
std::string testMapsBase();
std::filesystem::path sourceDir();
std::filesystem::path binaryDir();

// The OpenArena file system (basegame baseoa).
bsp::FileSystem& openArena();

// A fresh empty folder under the build tree, removed at exit of the test process.
std::filesystem::path tempDir(const std::string& tag);

// Every maps/*.bsp virtual path in the OpenArena pk3s, sorted.
std::vector<std::string> allOpenArenaBsps();
// The 13 OACMP map names (oacmpdm1 …).
std::vector<std::string> oacmpMaps();
// Reads a virtual file from the OpenArena file system; fails the test when missing.
std::vector<uint8_t> readOpenArena(const std::string& virtualPath);

using bsp::makeUnlit; // in the format library (bsp.h)

// Runs a shell command, returns its exit status; stdout+stderr go to `output` when given.
int run(const std::string& command, std::string* output = nullptr);

} // namespace q3test

#include <functional>
#include <optional>

#include <glm/vec3.hpp>

namespace q3test {

// Lightmap page `page` at (s, t) in 0..1, bilinear as the engine filters it (0–255 per channel).
glm::vec3 samplePage(const bsp::Bsp& bsp, int page, float s, float t);
// The lightmap value (0–255 per channel, bilinear) at a world point on a lightmapped planar or soup
// surface whose normal is within 1° of `normal` and whose plane passes within 0.5 units of the point.
// nullopt when no such surface covers the point.
std::optional<glm::vec3> lightmapAt(const bsp::Bsp& bsp, const glm::vec3& point, const glm::vec3& normal);

// The light a lightmapped surface shows at points over it, bilinear as the engine filters its page
// (0–255 per channel): each triangle's vertices, edge midpoints and centroid (planar and soups), or points of
// each subpatch at u, v in {0, 1/4, ..., 1} (patches). `texel(x, y)` gives the RGB bytes of texel (x, y) of
// the surface's page, `pageSize` texels a side.
std::vector<glm::vec3> surfaceLightmapSamples(const bsp::Bsp& bsp, const bsp::Surface& surface,
                                              const std::function<const uint8_t*(int, int)>& texel,
                                              int pageSize);

// A lightmapped surface's luxel size as its lightmap coordinates give it: the world distance over the texel
// distance (pages of `pageSize`) of its vertex pair farthest apart in the page, map units; 0 when they all
// share one texel. scripts/q3map2-lightmap-reference.sh measures q3map2's output the same way.
double surfaceLuxelSize(const bsp::Bsp& bsp, const bsp::Surface& surface, int pageSize = bsp::kLightmapSize);

// The BSP compiled by the built q3light from a test map: copies maps/testmaps to a temp folder, runs
// `q3light -light ARGS -fs_basepath TMP maps/NAME.map`, reads the result. Fails the test on a non-zero exit.
bsp::Bsp compileTestMap(const std::string& name, const std::string& args, std::string* output = nullptr);

// The BSP q3light makes of an unlit OACMP map of maps/parity (q3map2's own BSP stage's output, with the
// .map source from OpenArena beside it): `q3light -light -threads 2 ARGS` in a temp folder named after `tag`.
// Fails the test on a non-zero exit.
bsp::Bsp lightParityMap(const std::string& name, const std::string& args, const std::string& tag);

// Path of the built q3light binary.
std::string q3lightBinary();

} // namespace q3test
