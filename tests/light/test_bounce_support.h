// Helpers for the radiosity tests: a test map run through the pipeline's stages (q3l::LightCompile) up to
// the lightmap layout, so that a test can change the materials or the direct light before solving the
// bounces.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "q3light/bounce.h"
#include "q3light/direct.h"
#include "q3light/lightmap_alloc.h"
#include "q3light/lights.h"
#include "q3light/options.h"
#include "q3light/pipeline.h"
#include "q3light/scene.h"
#include "q3light/trace_embree.h"
#include "support/test_support.h"

namespace q3test {

// A map run through the pipeline's stages up to the lightmap layout (q3l::LightCompile, as q3light runs
// it), with short names for what the tests use. The references point into `compile`.
struct LoadedMap {
    explicit LoadedMap(q3l::LightOptions options)
        : compile(std::make_unique<q3l::LightCompile>(std::move(options))), options(compile->options()),
          lights(compile->lights()), layout(compile->result().layout) {
        compile->runThrough(q3l::Stage::Layout);
        scene = &compile->scene();
        tracer = &compile->tracer();
        bsp = &compile->bsp();
    }
    std::unique_ptr<q3l::LightCompile> compile;
    q3l::LightOptions& options;
    q3l::LightSet& lights;
    q3l::LightmapLayout& layout;
    q3l::Scene* scene = nullptr;
    const q3l::RayTracer* tracer = nullptr;
    bsp::Bsp* bsp = nullptr;
    q3l::LuxelLight direct; // filled by lightDirect()

    // The direct stage's luxels (direct light, floodlight, dirt) with the map's options.
    void lightDirect() {
        direct = q3l::lightDirect(compile->direct(), layout, q3l::directSettings(options)).luxels;
    }
};

// Loads maps/testmaps/baseq3/maps/NAME (read only) with q3light's command-line `args` (e.g.
// {"-backsplash", "0", "0"}).
inline LoadedMap loadMapWith(std::vector<std::string> argv);
inline LoadedMap loadTestMap(const std::string& name, std::vector<std::string> args = {}) {
    const std::string map = testMapsBase() + "/baseq3/maps/" + name + ".map";
    std::vector<std::string> argv = {"q3light", "-light"};
    argv.insert(argv.end(), args.begin(), args.end());
    argv.insert(argv.end(), {"-fs_basepath", testMapsBase(), map});
    return loadMapWith(std::move(argv));
}

// A test map as `q3light -bounce 1 ARGS` loads it: with -bounce every surface's reflectance is decoded from
// its colour image (each test runs the solver with its own BounceSettings).
inline LoadedMap loadBounceMap(const std::string& name, std::vector<std::string> args = {}) {
    args.insert(args.end(), {"-bounce", "1"});
    return loadTestMap(name, std::move(args));
}

// Loads an OpenArena map (a .map or .bsp path, e.g. one copied out of a pk3 into a temporary folder)
// with OpenArena's game files and q3light's command-line `args`.
inline LoadedMap loadOpenArenaMap(const std::string& path, std::vector<std::string> args = {}) {
    std::vector<std::string> argv = {"q3light", "-light"};
    argv.insert(argv.end(), args.begin(), args.end());
    argv.insert(argv.end(), {"-fs_basepath", openArenaBase(), "-fs_basegame", "baseoa", path});
    return loadMapWith(std::move(argv));
}

// An OACMP map as OpenArena ships it (maps/NAME.bsp, lit, and its source sources/maps/NAME.map for the
// lights) copied into a temporary folder `tag`, loaded as loadOpenArenaMap loads it.
inline LoadedMap loadShippedOacmpMap(const std::string& name, const std::string& tag,
                                     std::vector<std::string> args = {}) {
    const std::filesystem::path dir = tempDir(tag);
    for (const std::string& file : {"maps/" + name + ".bsp", "sources/maps/" + name + ".map"}) {
        const std::vector<uint8_t> bytes = readOpenArena(file);
        std::ofstream((dir / std::filesystem::path(file).filename()).string(), std::ios::binary)
            .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    }
    return loadOpenArenaMap((dir / (name + ".bsp")).string(), std::move(args));
}

// The stages up to the lightmap layout for a q3light command line.
inline LoadedMap loadMapWith(std::vector<std::string> argv) {
    std::vector<char*> pointers;
    for (std::string& a : argv)
        pointers.push_back(a.data());
    return LoadedMap(*q3l::parseLightOptions(int(pointers.size()), pointers.data()));
}

// Direct light of `value` on every luxel (what the furnace's direct pass gives, without its noise).
inline q3l::LuxelLight uniformLight(const q3l::LightmapLayout& layout, glm::vec3 value) {
    q3l::LuxelLight light;
    for (const q3l::LuxelGrid& g : layout.grids)
        light.perGrid.emplace_back(size_t(g.width) * size_t(g.height), value);
    return light;
}

// A scene built by hand: planar surfaces (convex polygons) that are lightmapped, occlude, and reflect.
// No BSP tree: nothing is inside solid, every point is in no cluster.
struct SyntheticScene {
    std::unique_ptr<bsp::Bsp> bsp = std::make_unique<bsp::Bsp>();
    std::unique_ptr<q3l::Scene> scene = std::make_unique<q3l::Scene>();
    std::unique_ptr<q3l::RayTracer> tracer;
    q3l::LightmapLayout layout;
    std::vector<glm::vec3> surfaceNormals;

    SyntheticScene() {
        bsp::Shader shader{};
        std::snprintf(shader.name, sizeof shader.name, "%s", "textures/synthetic/wall");
        bsp->shaders.push_back(shader);
    }

    // A convex polygon with its corners counter-clockwise seen from the front (`normal`); returns the
    // BSP surface index.
    int addPolygon(const std::vector<glm::vec3>& corners, glm::vec3 normal) {
        bsp::Surface s{};
        s.surfaceType = bsp::SurfacePlanar;
        s.shaderNum = 0;
        s.lightmapNum = bsp::kLightmapByVertex;
        s.firstVert = int32_t(bsp->drawVerts.size());
        s.numVerts = int32_t(corners.size());
        s.firstIndex = int32_t(bsp->drawIndexes.size());
        for (const glm::vec3& c : corners) {
            bsp::DrawVert v{};
            for (int k = 0; k < 3; ++k) {
                v.xyz[k] = c[k];
                v.normal[k] = normal[k];
            }
            bsp->drawVerts.push_back(v);
        }
        // Quake 3 winds front faces clockwise: the fan (0, k + 1, k).
        for (int k = 1; k + 1 < int(corners.size()); ++k)
            bsp->drawIndexes.insert(bsp->drawIndexes.end(), {0, k + 1, k});
        s.numIndexes = int32_t(bsp->drawIndexes.size()) - s.firstIndex;
        bsp->surfaces.push_back(s);
        surfaceNormals.push_back(normal);
        return int(bsp->surfaces.size()) - 1;
    }
    // An axis-aligned rectangle [lo, hi] (flat along one axis) facing `normal` (± an axis).
    int addRectangle(glm::vec3 lo, glm::vec3 hi, glm::vec3 normal) {
        const int axis = std::abs(normal.x) > 0.5f ? 0 : (std::abs(normal.y) > 0.5f ? 1 : 2);
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        auto corner = [&](bool a, bool b) {
            glm::vec3 c = lo;
            c[u] = a ? hi[u] : lo[u];
            c[v] = b ? hi[v] : lo[v];
            return c;
        };
        // (u, v, axis) is right-handed: counter-clockwise about +axis is (0,0), (1,0), (1,1), (0,1).
        std::vector<glm::vec3> corners = {corner(false, false), corner(true, false), corner(true, true),
                                          corner(false, true)};
        if (normal[axis] < 0.0f) std::reverse(corners.begin(), corners.end());
        return addPolygon(corners, normal);
    }

    // Materials (lightmapped, reflectance `reflectance`), occluders, lightmaps (sample size `sampleSize`)
    // and the tracer.
    void finish(float sampleSize = 16.0f, glm::vec3 reflectance = glm::vec3(0.5f)) {
        scene->bsp = bsp.get();
        scene->materials.assign(bsp->surfaces.size(), q3l::SurfaceMaterial{});
        std::vector<q3l::LightmapRequest> requests;
        for (size_t i = 0; i < bsp->surfaces.size(); ++i) {
            q3l::SurfaceMaterial& m = scene->materials[i];
            m.shaderName = "textures/synthetic/wall";
            m.mode = q3l::LightingMode::Lightmap;
            m.reflectance = reflectance;
            m.sampleSize = sampleSize;
            requests.push_back({int(i), sampleSize, std::nullopt});
            const bsp::Surface& s = bsp->surfaces[i];
            for (int k = 0; k + 2 < s.numIndexes; k += 3) {
                const uint32_t base = uint32_t(scene->opaque.positions.size());
                for (int c = 0; c < 3; ++c) {
                    const float* p =
                        bsp->drawVerts[size_t(s.firstVert + bsp->drawIndexes[size_t(s.firstIndex + k + c)])]
                            .xyz;
                    scene->opaque.positions.emplace_back(p[0], p[1], p[2]);
                    scene->opaque.st.emplace_back(0.0f);
                }
                scene->opaque.indices.insert(scene->opaque.indices.end(), {base, base + 1, base + 2});
                scene->opaque.triangleSurface.push_back(int32_t(i));
            }
        }
        layout = q3l::allocateLightmaps(*bsp, requests);
        tracer = std::make_unique<q3l::RayTracer>(*scene);
    }
};

// oacmpdm8's glowing strips along y = -806.25 (q3j/white_glowing_2k, x from -440 to 392; the one whose lower
// edge lies at z = `bottom`): the largest difference of its four vertex colours from q3map2's, `atStart` at
// x = -440 and `atEnd` at x = 392 (0–255). The strips end beside the arm of a U-shaped glowing patch.
inline double stripEndsDifference(const bsp::Bsp& lit, float bottom, std::array<int, 3> atStart,
                                  std::array<int, 3> atEnd) {
    int found = 0;
    double worst = 0.0;
    for (const bsp::Surface& s : lit.surfaces) {
        if (std::string(lit.shaders[size_t(s.shaderNum)].name) != "textures/q3j/white_glowing_2k" ||
            s.numVerts != 4)
            continue;
        bool strip = true;
        float low = 1e9f;
        for (int k = 0; k < 4; ++k) {
            const float* p = lit.drawVerts[size_t(s.firstVert + k)].xyz;
            strip = strip && std::abs(p[1] + 806.25f) < 0.01f &&
                    (std::abs(p[0] + 440.0f) < 0.01f || std::abs(p[0] - 392.0f) < 0.01f);
            low = std::min(low, p[2]);
        }
        if (!strip || std::abs(low - bottom) > 0.01f) continue;
        for (int k = 0; k < 4; ++k) {
            const bsp::DrawVert& v = lit.drawVerts[size_t(s.firstVert + k)];
            const std::array<int, 3>& q3map2 = v.xyz[0] < 0.0f ? atStart : atEnd;
            ++found;
            for (int c = 0; c < 3; ++c)
                worst = std::max(worst, std::abs(double(v.color[c]) - double(q3map2[size_t(c)])));
        }
    }
    EXPECT_EQ(found, 4) << "the strip at z = " << bottom;
    return worst;
}

} // namespace q3test
