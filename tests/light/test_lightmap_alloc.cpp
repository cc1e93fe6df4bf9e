// Lightmap allocation: grid sizes and sample points against hand-computed geometry, packing invariants,
// the lightmap fields written back, and all of that on the analytic test maps and real OpenArena maps.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <set>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <gtest/gtest.h>

#include "bsp/srf.h"
#include "q3light/lightmap_alloc.h"
#include "q3light/patch.h"
#include "support/test_support.h"

namespace {

using q3l::LightmapLayout;
using q3l::LightmapRequest;
using q3l::LuxelGrid;

glm::vec3 position(const bsp::DrawVert& v) {
    return {v.xyz[0], v.xyz[1], v.xyz[2]};
}

bsp::DrawVert vertex(glm::vec3 p, glm::vec3 n) {
    bsp::DrawVert v{};
    for (int k = 0; k < 3; ++k) {
        v.xyz[k] = p[k];
        v.normal[k] = n[k];
    }
    return v;
}

// A BSP holding only what allocation reads: shaders, vertices, indexes, surfaces.
struct MapBuilder {
    bsp::Bsp map;

    MapBuilder() {
        addShader("textures/test/white");
        addShader("textures/test/flare");
    }
    void addShader(const std::string& name) {
        bsp::Shader shader{};
        std::snprintf(shader.name, sizeof shader.name, "%s", name.c_str());
        map.shaders.push_back(shader);
    }
    int addSurface(int type, std::span<const bsp::DrawVert> vertices, std::span<const int32_t> indexes) {
        bsp::Surface s{};
        s.surfaceType = type;
        s.lightmapNum = bsp::kLightmapByVertex;
        s.firstVert = int32_t(map.drawVerts.size());
        s.numVerts = int32_t(vertices.size());
        s.firstIndex = int32_t(map.drawIndexes.size());
        s.numIndexes = int32_t(indexes.size());
        map.drawVerts.insert(map.drawVerts.end(), vertices.begin(), vertices.end());
        map.drawIndexes.insert(map.drawIndexes.end(), indexes.begin(), indexes.end());
        map.surfaces.push_back(s);
        return int(map.surfaces.size() - 1);
    }
    // A convex polygon as a triangle fan, every vertex with the same normal; like the BSP stage, the plane's
    // normal goes to lightmapVecs[2].
    int addFace(const std::vector<glm::vec3>& corners, glm::vec3 normal, int shader = 0) {
        std::vector<bsp::DrawVert> vertices;
        for (glm::vec3 c : corners)
            vertices.push_back(vertex(c, normal));
        std::vector<int32_t> indexes;
        for (int k = 1; k + 1 < int(corners.size()); ++k)
            indexes.insert(indexes.end(), {0, k + 1, k});
        const int s = addSurface(bsp::SurfacePlanar, vertices, indexes);
        map.surfaces[s].shaderNum = shader;
        for (int k = 0; k < 3; ++k)
            map.surfaces[s].lightmapVecs[2][k] = normal[k];
        return s;
    }
    int addFloor(float x0, float y0, float x1, float y1, float z = 0.0f, int shader = 0) {
        return addFace({{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}}, {0, 0, 1}, shader);
    }
    int addPatch(const std::vector<bsp::DrawVert>& controls, int width, int height) {
        const int s = addSurface(bsp::SurfacePatch, controls, {});
        map.surfaces[s].patchWidth = width;
        map.surfaces[s].patchHeight = height;
        return s;
    }
};

LightmapLayout allocate(const bsp::Bsp& map, const std::vector<LightmapRequest>& requests, int page = 128) {
    return q3l::allocateLightmaps(map, requests, page);
}

// Controls of a flat patch spanning [0, sizeX] × [0, sizeY] at z = 0, evenly spaced.
std::vector<bsp::DrawVert> flatPatch(int width, int height, float sizeX, float sizeY) {
    std::vector<bsp::DrawVert> controls;
    for (int b = 0; b < height; ++b)
        for (int a = 0; a < width; ++a)
            controls.push_back(
                vertex({sizeX * float(a) / float(width - 1), sizeY * float(b) / float(height - 1), 0.0f},
                       {0, 0, 1}));
    return controls;
}

TEST(LightmapAlloc, FloorSizeFollowsQ3map2sGrid) {
    struct Case {
        float x0, y0, size, sampleSize;
        int luxels;
    };
    // 512 units at 16: centres at x0, x0 + 16, ..., x0 + 512 → 33, wherever the floor starts (q3map2's grid
    // starts at the low corner); 100 units: centres up to x0 + 112 → 8.
    for (const Case& c : {Case{0, 0, 512, 16, 33}, Case{-256, -256, 512, 16, 33}, Case{0, 0, 512, 32, 17},
                          Case{0, 0, 512, 8, 65}, Case{8, 8, 512, 16, 33}, Case{0, 0, 100, 16, 8},
                          Case{3, 3, 0.125f, 16, 2}}) {
        MapBuilder b;
        const int floor = b.addFloor(c.x0, c.y0, c.x0 + c.size, c.y0 + c.size);
        const LightmapLayout layout = allocate(b.map, {{floor, c.sampleSize, {}}});
        ASSERT_EQ(layout.grids.size(), 1u);
        const LuxelGrid& g = layout.grids[0];
        EXPECT_EQ(g.width, c.luxels) << c.x0 << " " << c.size << " " << c.sampleSize;
        EXPECT_EQ(g.height, c.luxels) << c.x0 << " " << c.size << " " << c.sampleSize;
        EXPECT_EQ(g.sampleSize, c.sampleSize);
        EXPECT_EQ(g.projectionAxis, 2);
        EXPECT_EQ(layout.numPages, 1);
    }
}

TEST(LightmapAlloc, FloorLuxelsSitOnTheirCentres) {
    MapBuilder b;
    const int floor = b.addFloor(0, 0, 512, 512, 40);
    const LuxelGrid g = allocate(b.map, {{floor, 16, {}}}).grids[0];
    ASSERT_EQ(g.width, 33);
    for (int j = 0; j < g.height; ++j) {
        for (int i = 0; i < g.width; ++i) {
            EXPECT_LT(glm::distance(g.position[g.index(i, j)], glm::vec3(16 * i, 16 * j, 40)), 1e-3f);
            EXPECT_EQ(g.normal[g.index(i, j)], glm::vec3(0, 0, 1));
            EXPECT_EQ(g.mapped[g.index(i, j)], 1);
        }
    }
    EXPECT_EQ(g.worldOrigin, glm::vec3(0, 0, 40));
    EXPECT_EQ(g.sVector, glm::vec3(16, 0, 0));
    EXPECT_EQ(g.tVector, glm::vec3(0, 16, 0));
    EXPECT_EQ(g.vertexLuxel[2], glm::vec2(32, 32)); // corner (512, 512)
}

TEST(LightmapAlloc, CentresOffTheFaceAreClampedOntoIt) {
    MapBuilder b;
    const int floor = b.addFloor(8, 8, 516, 200);
    const LuxelGrid g = allocate(b.map, {{floor, 16, {}}}).grids[0];
    ASSERT_EQ(g.width, 33); // centres at 8, 24, ..., 520
    ASSERT_EQ(g.height, 13);
    EXPECT_EQ(g.worldOrigin, glm::vec3(8, 8, 0));
    EXPECT_EQ(g.vertexLuxel[0], glm::vec2(0, 0)); // the lowest corner sits on luxel (0, 0)'s centre
    for (int j = 0; j < g.height; ++j) {
        EXPECT_NEAR(g.position[g.index(0, j)].x, 8.0f, 1e-4f);
        EXPECT_NEAR(g.position[g.index(1, j)].x, 24.0f, 1e-4f);
        EXPECT_NEAR(g.position[g.index(32, j)].x, 516.0f, 1e-4f); // centre at 520, edge at 516
        EXPECT_NEAR(g.position[g.index(1, j)].y, 8.0f + 16.0f * float(j), 1e-4f);
        EXPECT_EQ(g.mapped[g.index(32, j)], 1); // footprint [512, 528] touches the face
    }
}

TEST(LightmapAlloc, TriangleCoverageAndNearestPoints) {
    // Right triangle with legs of 100 units: in luxels (ss 16) the legs are 6.25 long. The closed
    // footprint of luxel (i, j) meets {x, y >= 0, x + y <= 6.25} iff its corner nearest the origin does.
    MapBuilder b;
    const int tri = b.addFace({{0, 0, 0}, {100, 0, 0}, {0, 100, 0}}, {0, 0, 1});
    const LuxelGrid g = allocate(b.map, {{tri, 16, {}}}).grids[0];
    ASSERT_EQ(g.width, 8);
    ASSERT_EQ(g.height, 8);
    int mapped = 0;
    for (int j = 0; j < g.height; ++j) {
        for (int i = 0; i < g.width; ++i) {
            const bool touches = std::max(i - 0.5, 0.0) + std::max(j - 0.5, 0.0) <= 6.25;
            EXPECT_EQ(g.mapped[g.index(i, j)], touches ? 1 : 0) << i << "," << j;
            mapped += touches;
            const glm::vec3 p = g.position[g.index(i, j)];
            // On the triangle always.
            EXPECT_GE(p.x, -1e-3f);
            EXPECT_GE(p.y, -1e-3f);
            EXPECT_LE(p.x + p.y, 100.0f + 1e-3f);
            EXPECT_EQ(p.z, 0.0f);
            const glm::vec2 centre(16.0f * i, 16.0f * j);
            if (centre.x + centre.y <= 100.0f) {
                EXPECT_LT(glm::distance(glm::vec2(p), centre), 1e-3f);
            } else {
                // Beyond the hypotenuse: the foot of the perpendicular, where it falls on the segment.
                const glm::vec2 foot((centre.x - centre.y + 100.0f) / 2, (centre.y - centre.x + 100.0f) / 2);
                if (foot.x >= 0 && foot.y >= 0) {
                    EXPECT_LT(glm::distance(glm::vec2(p), foot), 1e-3f) << i << "," << j;
                }
            }
        }
    }
    EXPECT_GT(mapped, 0);
}

TEST(LightmapAlloc, TiltedPlaneAndAxisChoice) {
    MapBuilder b;
    // z = 0.25 x + 10 over [0, 256] × [0, 128]: normal mostly +z.
    const glm::vec3 n = glm::normalize(glm::vec3(-0.25f, 0, 1));
    const int slope = b.addFace({{0, 0, 10}, {256, 0, 74}, {256, 128, 74}, {0, 128, 10}}, n);
    // A wall facing -x, slightly leaning: normal mostly x.
    const glm::vec3 wallNormal = glm::normalize(glm::vec3(-1, 0, 0.2f));
    const int wall = b.addFace({{0, 0, 0}, {0, 64, 0}, {40, 64, 200}, {40, 0, 200}}, wallNormal);
    const LightmapLayout layout = allocate(b.map, {{slope, 16, {}}, {wall, 16, {}}});
    const LuxelGrid& g = layout.grids[0];
    EXPECT_EQ(g.projectionAxis, 2);
    EXPECT_EQ(g.width, 17);
    EXPECT_EQ(g.height, 9);
    EXPECT_GT(glm::dot(g.planeNormal, n), 0.99999f);
    for (int j = 0; j < g.height; ++j) {
        for (int i = 0; i < g.width; ++i) {
            const glm::vec3 p = g.position[g.index(i, j)];
            EXPECT_LT(std::abs(p.z - (0.25f * p.x + 10.0f)), 0.01f);
            EXPECT_LT(glm::distance(glm::vec2(p), glm::vec2(16 * i, 16 * j)), 1e-3f); // all centres inside
        }
    }
    const LuxelGrid& w = layout.grids[1];
    EXPECT_EQ(w.projectionAxis, 0);
    EXPECT_EQ(w.width, 5);   // y: 0..64
    EXPECT_EQ(w.height, 14); // z: 0..200 → ceil(12.5) + 1
    for (size_t k = 0; k < w.position.size(); ++k) {
        const glm::vec3 p = w.position[k];
        EXPECT_LT(std::abs(glm::dot(p, wallNormal)), 0.01f);
    }
    // The .srf axis wins over the normal.
    const LuxelGrid forced = allocate(b.map, {{slope, 16, glm::vec3(1, 0, 0)}}).grids[0];
    EXPECT_EQ(forced.projectionAxis, 0);
    EXPECT_EQ(forced.width, 9);  // y: 0..128
    EXPECT_EQ(forced.height, 5); // z: 10..74 → centres at 10, 26, ..., 74
}

TEST(LightmapAlloc, NormalsInterpolateTheVertexNormals) {
    MapBuilder b;
    const std::array<glm::vec3, 4> normals = {
        glm::normalize(glm::vec3(-1, -1, 4)), glm::normalize(glm::vec3(1, -1, 4)),
        glm::normalize(glm::vec3(1, 1, 4)), glm::normalize(glm::vec3(-1, 1, 4))};
    const std::array<glm::vec3, 4> corners = {glm::vec3(0, 0, 0), glm::vec3(256, 0, 0),
                                              glm::vec3(256, 256, 0), glm::vec3(0, 256, 0)};
    std::vector<bsp::DrawVert> vertices;
    for (int k = 0; k < 4; ++k)
        vertices.push_back(vertex(corners[k], normals[k]));
    const std::vector<int32_t> fan = {0, 2, 1, 0, 3, 2};
    const int quad = b.addSurface(bsp::SurfacePlanar, vertices, fan);
    const LuxelGrid g = allocate(b.map, {{quad, 16, {}}}).grids[0];
    ASSERT_EQ(g.width, 17);
    EXPECT_GT(glm::dot(g.normal[g.index(0, 0)], normals[0]), 0.99999f);
    EXPECT_GT(glm::dot(g.normal[g.index(16, 16)], normals[2]), 0.99999f);
    // The centre lies on the shared diagonal 0–2: halfway between those two normals.
    EXPECT_GT(glm::dot(g.normal[g.index(8, 8)], glm::normalize(normals[0] + normals[2])), 0.99999f);
    // A quarter along edge 0–1.
    EXPECT_GT(glm::dot(g.normal[g.index(4, 0)], glm::normalize(0.75f * normals[0] + 0.25f * normals[1])),
              0.99999f);
    for (const glm::vec3& n : g.normal)
        EXPECT_NEAR(glm::length(n), 1.0f, 1e-5f);
    EXPECT_EQ(g.planeNormal, glm::vec3(0, 0, 1)); // the geometric normal, not the smoothed ones
}

TEST(LightmapAlloc, SoupSamplesLieOnTheirOwnTriangles) {
    // A ridge along y: z = x / 2 up to x = 128, then back down to 0 at x = 256.
    MapBuilder b;
    std::vector<bsp::DrawVert> vertices;
    for (glm::vec3 p : {glm::vec3(0, 0, 0), glm::vec3(128, 0, 64), glm::vec3(128, 128, 64),
                        glm::vec3(0, 128, 0), glm::vec3(256, 0, 0), glm::vec3(256, 128, 0)})
        vertices.push_back(vertex(p, {0, 0, 1}));
    const std::vector<int32_t> indexes = {0, 2, 1, 0, 3, 2, 1, 5, 4, 1, 2, 5};
    const int soup = b.addSurface(bsp::SurfaceTriangles, vertices, indexes);
    const LuxelGrid g = allocate(b.map, {{soup, 16, {}}}).grids[0];
    EXPECT_EQ(g.projectionAxis, 2);
    EXPECT_EQ(g.width, 17);
    EXPECT_EQ(g.height, 9);
    for (int j = 0; j < g.height; ++j) {
        for (int i = 0; i < g.width; ++i) {
            const glm::vec3 p = g.position[g.index(i, j)];
            const float ridge = p.x <= 128.0f ? p.x / 2 : (256.0f - p.x) / 2;
            EXPECT_LT(std::abs(p.z - ridge), 0.01f) << i << "," << j;
            EXPECT_EQ(g.mapped[g.index(i, j)], 1);
        }
    }
}

TEST(LightmapAlloc, OversizedSurfacesGrowTheirSampleSizeInWholeUnits) {
    // q3map2's rule: the sample size grows by one map unit until the bounds span at most a page of luxels
    // along each world axis. A 4096 × 64 runway at 16: 4096 / 32 + 1 = 129 luxels is one too many, 33 gives
    // ceil(124.1) + 1 = 126.
    MapBuilder b;
    const int runway = b.addFloor(0, 0, 4096, 64);
    const LuxelGrid g = allocate(b.map, {{runway, 16, {}}}).grids[0];
    EXPECT_EQ(g.sampleSize, 33.0f);
    EXPECT_EQ(g.width, 126);
    EXPECT_EQ(g.height, 3); // 64 / 33: 0 .. ceil(1.94)
    for (glm::vec2 v : g.vertexLuxel) {
        EXPECT_GE(v.x, 0.0f);
        EXPECT_LE(v.x, float(g.width - 1));
    }
    // A smaller page: a 512 floor at 4 needs 129 luxels; 63 steps must span it: 9 (= 4 + 5) is the first
    // whole size that does (512 / 9 = 56.9: 58 luxels).
    const int floor = b.addFloor(0, 0, 512, 512, 8);
    const LuxelGrid small = allocate(b.map, {{floor, 4, {}}}, 64).grids[0];
    EXPECT_EQ(small.sampleSize, 9.0f);
    EXPECT_EQ(small.width, 58);
    // The third axis counts too: the ramp z = 0.9 (x + y) over [0, 1200]² projects onto z (76 luxels a
    // side at 16) but rises 2160 units: 137 luxels along z; at 17, 129; at 18, 121.
    const glm::vec3 n = glm::normalize(glm::vec3(-0.9f, -0.9f, 1.0f));
    const int ramp = b.addFace({{0, 0, 0}, {1200, 0, 1080}, {1200, 1200, 2160}, {0, 1200, 1080}}, n);
    const LuxelGrid r = allocate(b.map, {{ramp, 16, {}}}).grids[0];
    EXPECT_EQ(r.projectionAxis, 2);
    EXPECT_EQ(r.sampleSize, 18.0f);
    EXPECT_EQ(r.width, 68); // ceil(1200 / 18) + 1
}

TEST(LightmapAlloc, CoplanarSurfacesShareARawLightmap) {
    // Two floors with different shaders that touch, a third touching only the second (joins as the group's
    // bounds grow), one apart, one on another plane, one with another sample size.
    MapBuilder b;
    const int a = b.addFloor(0, 0, 200, 100, 0, 0);
    const int touching = b.addFloor(200, 0, 300, 64, 0, 1);
    const int chained = b.addFloor(300, 0, 364, 10, 0, 0);
    const int apart = b.addFloor(500, 0, 600, 100, 0, 0);
    const int higher = b.addFloor(0, 0, 200, 100, 8, 0);
    const int finer = b.addFloor(0, 100, 200, 150, 0, 0);
    const LightmapLayout layout = allocate(b.map, {{a, 16, {}},
                                                   {touching, 16, {}},
                                                   {chained, 16, {}},
                                                   {apart, 16, {}},
                                                   {higher, 16, {}},
                                                   {finer, 8, {}}});
    const auto& g = layout.grids;
    EXPECT_EQ(g[0].raw, g[1].raw);
    EXPECT_EQ(g[0].raw, g[2].raw);
    EXPECT_NE(g[0].raw, g[3].raw);
    EXPECT_NE(g[0].raw, g[4].raw);
    EXPECT_NE(g[0].raw, g[5].raw);
    ASSERT_EQ(layout.raws.size(), 4u);
    // One lattice: x from 0 to 364 at 16 is 0 .. ceil(22.75) = 24 luxels, y 0 .. 100: 8.
    const q3l::RawLightmap& raw = layout.raws[size_t(g[0].raw)];
    EXPECT_EQ(raw.width, 24);
    EXPECT_EQ(raw.height, 8);
    EXPECT_EQ(raw.grids, (std::vector<int>{0, 1, 2}));
    EXPECT_EQ(g[1].rawX, 12); // floor(200 / 16)
    EXPECT_EQ(g[1].width, 8); // 12 .. ceil(18.75)
    EXPECT_EQ(g[2].rawX, 18);
    EXPECT_EQ(g[2].rawY, 0);
    // The shared column at x = 192 and 208 (luxels 12, 13) is the same texels for both.
    EXPECT_EQ(g[1].x, g[0].x + (g[0].transposed ? 0 : 12));
    // Every member sits on the one lattice: its luxel i's centre is the raw lightmap's luxel rawX + i.
    for (int m : raw.grids)
        EXPECT_FLOAT_EQ(g[size_t(m)].worldOrigin.x, 16.0f * float(g[size_t(m)].rawX));
}

TEST(LightmapAlloc, ModelsAndAttributesKeepRawLightmapsApart) {
    MapBuilder b;
    const int a = b.addFloor(0, 0, 200, 100);
    const int other = b.addFloor(200, 0, 300, 100);
    // Surfaces of different BSP models (entities) never merge.
    bsp::Model world{}, door{};
    world.firstSurface = 0;
    world.numSurfaces = 1;
    door.firstSurface = 1;
    door.numSurfaces = 1;
    b.map.models = {world, door};
    const LightmapLayout byModel = allocate(b.map, {{a, 16, {}}, {other, 16, {}}});
    EXPECT_NE(byModel.grids[0].raw, byModel.grids[1].raw);
    b.map.models.clear();
    const LightmapLayout together = allocate(b.map, {{a, 16, {}}, {other, 16, {}}});
    EXPECT_EQ(together.grids[0].raw, together.grids[1].raw);
    // Nor do those whose lighting attributes differ.
    for (int attribute = 0; attribute < 4; ++attribute) {
        LightmapRequest second{other, 16, {}};
        if (attribute == 0) second.entity = 3;
        if (attribute == 1) second.receiveShadows = false;
        if (attribute == 2) second.ambient = glm::vec3(1, 0, 0);
        if (attribute == 3) second.brightness = 2.0f;
        const LightmapLayout apart = allocate(b.map, {{a, 16, {}}, second});
        EXPECT_NE(apart.grids[0].raw, apart.grids[1].raw) << attribute;
    }
    // Nor surfaces without a plane from the BSP stage (non-planar meta surfaces).
    b.map.surfaces[size_t(other)].lightmapVecs[2][2] = 0.0f;
    const LightmapLayout nonPlanar = allocate(b.map, {{a, 16, {}}, {other, 16, {}}});
    EXPECT_NE(nonPlanar.grids[0].raw, nonPlanar.grids[1].raw);
}

TEST(LightmapAlloc, PatchesWithALightmapAxisAreProjected) {
    // A flat patch on the floor plane with the .srf's axis +z joins the floor it touches; the same patch
    // without an axis is curved: a parameter-space grid of its own.
    MapBuilder b;
    const int floor = b.addFloor(0, 0, 128, 128);
    std::vector<bsp::DrawVert> controls = flatPatch(3, 3, 64, 96);
    for (bsp::DrawVert& v : controls)
        v.xyz[0] += 128.0f;
    const int patch = b.addPatch(controls, 3, 3);
    b.map.surfaces[size_t(patch)].lightmapVecs[2][2] = 1.0f;
    const LightmapLayout layout = allocate(b.map, {{floor, 16, {}}, {patch, 16, glm::vec3(0, 0, 1)}});
    const LuxelGrid& p = layout.grids[1];
    EXPECT_EQ(p.raw, layout.grids[0].raw);
    EXPECT_EQ(p.projectionAxis, 2);
    EXPECT_EQ(p.rawX, 8);
    EXPECT_EQ(p.width, 5);      // x 128 .. 192
    EXPECT_EQ(p.height, 7);     // y 0 .. 96
    for (int k = 0; k < 9; ++k) // controls at their projection
        EXPECT_EQ(p.vertexLuxel[size_t(k)], glm::vec2(float(k % 3) * 2.0f, float(k / 3) * 3.0f)) << k;
    for (int j = 0; j < p.height; ++j)
        for (int i = 0; i < p.width; ++i) {
            EXPECT_LT(glm::distance(p.position[p.index(i, j)], glm::vec3(128 + 16 * i, 16 * j, 0)), 1e-3f);
            EXPECT_EQ(p.mapped[p.index(i, j)], 1);
        }
    const LightmapLayout curved = allocate(b.map, {{floor, 16, {}}, {patch, 16, {}}});
    EXPECT_NE(curved.grids[1].raw, curved.grids[0].raw);
    EXPECT_EQ(curved.grids[1].projectionAxis, -1);
}

TEST(LightmapAlloc, RejectsInvalidRequests) {
    MapBuilder b;
    const int floor = b.addFloor(0, 0, 64, 64);
    bsp::DrawVert flareVertex = vertex({0, 0, 0}, {0, 0, 1});
    const int flare = b.addSurface(bsp::SurfaceFlare, std::span(&flareVertex, 1), {});
    b.map.surfaces[flare].shaderNum = 1;
    try {
        allocate(b.map, {{floor, 16, {}}, {flare, 16, {}}});
        FAIL() << "a flare was given a lightmap";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("surface 1"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("textures/test/flare"), std::string::npos) << e.what();
    }
    EXPECT_THROW(allocate(b.map, {{7, 16, {}}}), std::invalid_argument);
    EXPECT_THROW(allocate(b.map, {{floor, 0, {}}}), std::invalid_argument);
    EXPECT_THROW(allocate(b.map, {{floor, NAN, {}}}), std::invalid_argument);
    EXPECT_THROW(allocate(b.map, {{floor, 16, {}}}, 2), std::invalid_argument);
    const int patch = b.addPatch(flatPatch(3, 3, 64, 64), 3, 3);
    b.map.surfaces[patch].patchWidth = 4;
    EXPECT_THROW(allocate(b.map, {{patch, 16, {}}}), std::invalid_argument);
    b.map.drawIndexes[1] = 9; // outside the floor's 4 vertices
    EXPECT_THROW(allocate(b.map, {{floor, 16, {}}}), std::invalid_argument);
}

TEST(LightmapAlloc, PatchGridsLandOnTexelCentres) {
    MapBuilder b;
    const int flat = b.addPatch(flatPatch(5, 3, 256, 128), 5, 3);
    const LightmapLayout layout = allocate(b.map, {{flat, 16, {}}});
    const LuxelGrid& g = layout.grids[0];
    ASSERT_EQ(g.width, 17);
    ASSERT_EQ(g.height, 9);
    for (int j = 0; j < g.height; ++j)
        for (int i = 0; i < g.width; ++i) {
            EXPECT_LT(glm::distance(g.position[g.index(i, j)], glm::vec3(16 * i, 16 * j, 0)), 1e-3f);
            EXPECT_EQ(g.mapped[g.index(i, j)], 1);
        }
    EXPECT_EQ(g.vertexLuxel[0], glm::vec2(0, 0));
    EXPECT_EQ(g.vertexLuxel[6], glm::vec2(4, 4)); // control (1, 1)
    EXPECT_EQ(g.vertexLuxel[14], glm::vec2(16, 8));

    // What the engine does: interpolate the controls' lightmap st with the Bezier at luxel parameters.
    bsp::Bsp lit = b.map;
    q3l::applyLightmapLayout(lit, layout);
    const bsp::Surface& s = lit.surfaces[flat];
    const std::span<const bsp::DrawVert> controls(&lit.drawVerts[size_t(s.firstVert)], size_t(s.numVerts));
    for (int j = 0; j < g.height; ++j) {
        for (int i = 0; i < g.width; ++i) {
            const float u = float(i) / float(g.width - 1) * 2.0f, v = float(j) / float(g.height - 1);
            const q3l::PatchPoint p = q3l::evaluatePatch(controls, 5, 3, u, v);
            EXPECT_NEAR(p.lightmap.x * 128.0f, float(g.x + i) + 0.5f, 1e-3f);
            EXPECT_NEAR(p.lightmap.y * 128.0f, float(g.y + j) + 0.5f, 1e-3f);
        }
    }
}

TEST(LightmapAlloc, CurvedPatchSizeFollowsQ3map2sTessellation) {
    // Quarter cylinder, radius 100, 64 high. q3map2 measures a patch on its tessellation: its estimate of the
    // longest control curve (eight chords between a + (b - a)(1 - t) + (c - b) t: 223.7 here) gives one
    // subdivision, so 4 chords per subpatch along the curve; the straight columns are measured end to end.
    // Then W = ceil(length / ss) + 1, at least the control count.
    const std::array<glm::vec2, 3> arc = {glm::vec2(100, 0), glm::vec2(100, 100), glm::vec2(0, 100)};
    std::vector<bsp::DrawVert> controls;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            controls.push_back(vertex({arc[c].x, arc[c].y, 32.0f * r}, glm::normalize(glm::vec3(arc[c], 0))));
    const auto at = [&](float t) {
        return (1 - t) * (1 - t) * arc[0] + 2 * t * (1 - t) * arc[1] + t * t * arc[2];
    };
    double chords = 0.0;
    for (int k = 0; k < 4; ++k)
        chords += glm::distance(at(float(k) / 4.0f), at(float(k + 1) / 4.0f));
    MapBuilder b;
    const int patch = b.addPatch(controls, 3, 3);
    for (float ss : {4.0f, 16.0f, 32.0f, 256.0f}) {
        const LuxelGrid g = allocate(b.map, {{patch, ss, {}}}).grids[0];
        EXPECT_EQ(g.width, std::max(int(std::ceil(chords / ss)) + 1, 3)) << ss;
        EXPECT_EQ(g.height, std::max(int(std::ceil(64.0f / ss)) + 1, 3)) << ss;
        EXPECT_EQ(g.projectionAxis, -1);
        for (size_t k = 0; k < g.normal.size(); ++k) // outward, horizontal
            EXPECT_GT(glm::dot(g.normal[k], glm::normalize(glm::vec3(glm::vec2(g.position[k]), 0))), 0.99f);
    }
    EXPECT_EQ(allocate(b.map, {{patch, 16, {}}}).grids[0].width, 12); // 161.3 / 16
    // A long one is capped at the page.
    const int longPatch = b.addPatch(flatPatch(3, 3, 8192, 8), 3, 3);
    const LuxelGrid capped = allocate(b.map, {{longPatch, 16, {}}}).grids[0];
    EXPECT_EQ(capped.width, 128);
    EXPECT_EQ(capped.height, 3);
}

// Raw lightmaps, placements and the written fields: used texels of different raw lightmaps never share a
// texel; a raw lightmap's members sit on its lattice; every luxel a member maps is used; bilinear lookups
// at points of a face (vertices, edge points, interior points) give weight only to its raw lightmap's used
// texels; samples lie on the surface; the written st reproduces the grid positions.
void checkLayout(const bsp::Bsp& map, const LightmapLayout& layout,
                 const std::vector<LightmapRequest>& requests) {
    ASSERT_EQ(layout.grids.size(), requests.size());
    const int page = layout.pageSize;
    std::vector<std::vector<int>> owner(size_t(layout.numPages), std::vector<int>(size_t(page) * page, -1));
    std::vector<int> grids(layout.grids.size(), 0);
    for (size_t r = 0; r < layout.raws.size(); ++r) {
        const q3l::RawLightmap& raw = layout.raws[r];
        const q3l::PagePlacement& at = raw.placement;
        ASSERT_GE(at.page, 0);
        ASSERT_LT(at.page, layout.numPages);
        ASSERT_FALSE(raw.grids.empty());
        ASSERT_EQ(raw.used.size(), size_t(raw.width) * raw.height);
        const int w = at.transposed ? raw.height : raw.width, h = at.transposed ? raw.width : raw.height;
        ASSERT_GE(at.x, 0);
        ASSERT_GE(at.y, 0);
        ASSERT_LE(at.x + w, page);
        ASSERT_LE(at.y + h, page);
        for (int j = 0; j < raw.height; ++j)
            for (int i = 0; i < raw.width; ++i) {
                if (!raw.used[raw.index(i, j)]) continue;
                const int x = at.x + (at.transposed ? j : i), y = at.y + (at.transposed ? i : j);
                int& cell = owner[size_t(at.page)][size_t(y) * page + size_t(x)];
                ASSERT_EQ(cell, -1) << "raw lightmaps " << cell << " and " << r << " share a texel";
                cell = int(r);
            }
        for (int g : raw.grids) {
            ASSERT_EQ(layout.grids[size_t(g)].raw, int(r));
            ++grids[size_t(g)];
        }
    }
    for (int n : grids)
        ASSERT_EQ(n, 1); // every grid in exactly one raw lightmap
    for (size_t k = 0; k < layout.grids.size(); ++k) {
        const LuxelGrid& g = layout.grids[k];
        const q3l::RawLightmap& raw = layout.raws[size_t(g.raw)];
        ASSERT_EQ(g.surface, requests[k].surface);
        ASSERT_GE(g.rawX, 0);
        ASSERT_GE(g.rawY, 0);
        ASSERT_LE(g.rawX + g.width, raw.width);
        ASSERT_LE(g.rawY + g.height, raw.height);
        ASSERT_EQ(g.sampleSize, raw.sampleSize);
        const bsp::Surface& s = map.surfaces[size_t(g.surface)];
        ASSERT_EQ(g.vertexLuxel.size(), size_t(s.numVerts));
        ASSERT_EQ(g.position.size(), size_t(g.width) * g.height);
        EXPECT_GT(std::count(g.mapped.begin(), g.mapped.end(), 1), 0) << "surface " << g.surface;
        for (size_t l = 0; l < g.mapped.size(); ++l) {
            if (g.mapped[l]) {
                ASSERT_EQ(g.read[l], 1) << "surface " << g.surface;
            }
            if (g.read[l]) {
                ASSERT_EQ(raw.used[raw.index(g.rawX + int(l) % g.width, g.rawY + int(l) / g.width)], 1);
            }
        }
        for (const glm::vec3& n : g.normal)
            ASSERT_NEAR(glm::length(n), 1.0f, 1e-3f) << "surface " << g.surface;
        if (g.projectionAxis >= 0) {
            // The raw lightmap's lattice: luxel i's centre is at (rawX + i + the raw lightmap's first index)
            // · ss.
            const q3l::LuxelGrid& first = layout.grids[size_t(raw.grids[0])];
            const auto [sAxis, tAxis] = g.projectionAxis == 0   ? std::array<int, 2>{1, 2}
                                        : g.projectionAxis == 1 ? std::array<int, 2>{0, 2}
                                                                : std::array<int, 2>{0, 1};
            ASSERT_EQ(first.projectionAxis, g.projectionAxis);
            for (int axis : {sAxis, tAxis}) {
                const int offset = axis == sAxis ? g.rawX - first.rawX : g.rawY - first.rawY;
                ASSERT_NEAR(g.worldOrigin[axis] - first.worldOrigin[axis], float(offset) * g.sampleSize,
                            1e-3f * std::max(1.0f, std::abs(g.worldOrigin[axis])));
            }
        }
        if (s.surfaceType == bsp::SurfacePlanar) {
            // Brush faces' vertices are snapped (to 1/8 unit here), so a slanted face's own vertices can sit
            // a little off its plane; the samples may stray no further than that.
            const float d = glm::dot(g.planeNormal, position(map.drawVerts[size_t(s.firstVert)]));
            const auto offPlane = [&](glm::vec3 p) { return std::abs(glm::dot(g.planeNormal, p) - d); };
            float vertexOffset = 0.0f;
            for (int v = 0; v < s.numVerts; ++v)
                vertexOffset =
                    std::max(vertexOffset, offPlane(position(map.drawVerts[size_t(s.firstVert + v)])));
            const float scale = std::max(1.0f, std::abs(d) * 1e-5f); // float resolution far out
            for (size_t l = 0; l < g.position.size(); ++l)
                ASSERT_LE(offPlane(g.position[l]), vertexOffset + 0.01f * scale)
                    << "surface " << g.surface << " luxel " << l;
        }
    }

    bsp::Bsp lit = map;
    q3l::applyLightmapLayout(lit, layout);
    for (const LuxelGrid& g : layout.grids) {
        const bsp::Surface& s = lit.surfaces[size_t(g.surface)];
        EXPECT_EQ(s.lightmapNum, g.page);
        EXPECT_EQ(s.lightmapX, g.x);
        EXPECT_EQ(s.lightmapY, g.y);
        EXPECT_EQ(s.lightmapWidth, g.transposed ? g.height : g.width);
        EXPECT_EQ(s.lightmapHeight, g.transposed ? g.width : g.height);
        const auto texelCoordinates = [&](int k) {
            const bsp::DrawVert& v = lit.drawVerts[size_t(s.firstVert + k)];
            return glm::vec2(v.lightmap[0], v.lightmap[1]) * float(page) - 0.5f; // texel centres at integers
        };
        for (int k = 0; k < s.numVerts; ++k) {
            const glm::vec2 t = texelCoordinates(k);
            const glm::vec2 luxel = g.vertexLuxel[size_t(k)];
            const glm::vec2 expected = g.transposed ? glm::vec2(float(g.x) + luxel.y, float(g.y) + luxel.x)
                                                    : glm::vec2(float(g.x) + luxel.x, float(g.y) + luxel.y);
            ASSERT_NEAR(t.x, expected.x, 2e-3f) << "surface " << g.surface;
            ASSERT_NEAR(t.y, expected.y, 2e-3f) << "surface " << g.surface;
        }
        if (s.surfaceType == bsp::SurfacePatch) continue;
        // Bilinear lookups on the face: each texel given a weight above the filtering precision is used.
        const q3l::RawLightmap& raw = layout.raws[size_t(g.raw)];
        const auto usedAt = [&](int x, int y) {
            // Back from the page to the raw lightmap.
            const q3l::PagePlacement& at = raw.placement;
            const int i = at.transposed ? y - at.y : x - at.x, j = at.transposed ? x - at.x : y - at.y;
            return i >= 0 && j >= 0 && i < raw.width && j < raw.height && raw.used[raw.index(i, j)];
        };
        for (int k = 0; k + 2 < s.numIndexes; k += 3) {
            const int32_t* index = &lit.drawIndexes[size_t(s.firstIndex + k)];
            const glm::vec2 a = texelCoordinates(index[0]), b = texelCoordinates(index[1]),
                            c = texelCoordinates(index[2]);
            for (int u = 0; u <= 6; ++u)
                for (int v = 0; u + v <= 6; ++v) {
                    const glm::vec2 p = a + (b - a) * (float(u) / 6.0f) + (c - a) * (float(v) / 6.0f);
                    const glm::ivec2 base(int(std::floor(p.x)), int(std::floor(p.y)));
                    const glm::vec2 f = p - glm::vec2(base);
                    for (int dy = 0; dy < 2; ++dy)
                        for (int dx = 0; dx < 2; ++dx) {
                            const float weight = (dx ? f.x : 1 - f.x) * (dy ? f.y : 1 - f.y);
                            if (weight < 1.0f / 128.0f) continue;
                            ASSERT_TRUE(usedAt(base.x + dx, base.y + dy))
                                << "surface " << g.surface << " reads an unused texel at " << base.x + dx
                                << "," << base.y + dy;
                        }
                }
        }
    }
}

TEST(LightmapAlloc, PackingIsTightDisjointAndDeterministic) {
    MapBuilder b;
    std::mt19937 random(12345);
    std::uniform_real_distribution<float> size(1.0f, 700.0f);
    std::vector<LightmapRequest> requests;
    for (int k = 0; k < 400; ++k) { // each on its own plane: 400 raw lightmaps
        const float x = 64.0f * float(k % 20), y = 64.0f * float(k / 20);
        requests.push_back({b.addFloor(x, y, x + size(random), y + size(random), float(k)), 16, {}});
    }
    const LightmapLayout layout = allocate(b.map, requests);
    ASSERT_EQ(layout.raws.size(), 400u);
    checkLayout(b.map, layout, requests);
    const LightmapLayout again = allocate(b.map, requests);
    ASSERT_EQ(again.numPages, layout.numPages);
    for (size_t k = 0; k < layout.grids.size(); ++k) {
        EXPECT_EQ(again.grids[k].page, layout.grids[k].page);
        EXPECT_EQ(again.grids[k].x, layout.grids[k].x);
        EXPECT_EQ(again.grids[k].y, layout.grids[k].y);
        EXPECT_EQ(again.grids[k].transposed, layout.grids[k].transposed);
    }
    // Every page but the last (which takes the leftovers) is mostly full.
    double area = 0.0;
    for (const q3l::RawLightmap& raw : layout.raws)
        if (raw.placement.page < layout.numPages - 1)
            area += double(std::count(raw.used.begin(), raw.used.end(), 1));
    EXPECT_GT(area / (double(layout.numPages - 1) * 128 * 128), 0.85);
    std::printf("[measured] 400 floors: %d pages, fill %.3f, before the last %.3f\n", layout.numPages,
                q3l::layoutFillRatio(layout), area / (double(layout.numPages - 1) * 128 * 128));
}

TEST(LightmapAlloc, FullPagesAndSlivers) {
    MapBuilder b;
    std::vector<LightmapRequest> requests;
    for (int k = 0; k < 3; ++k)
        requests.push_back({b.addFloor(0, 0, 127 * 16, 127 * 16, float(k)), 16, {}}); // 128×128
    for (int k = 0; k < 1000; ++k)
        requests.push_back({b.addFloor(0, 0, 0.5f, 0.5f, float(10 + k)), 16, {}}); // 2×2
    const LightmapLayout layout = allocate(b.map, requests);
    checkLayout(b.map, layout, requests);
    EXPECT_EQ(layout.numPages, 4);
    EXPECT_EQ(layout.grids[0].width, 128);
    // Each full page holds one floor; the slivers (2 × 2 used texels each) share the fourth.
    std::set<int> fullPages;
    for (int k = 0; k < 3; ++k)
        fullPages.insert(layout.grids[size_t(k)].page);
    EXPECT_EQ(fullPages, (std::set<int>{0, 1, 2}));
    for (size_t k = 3; k < layout.grids.size(); ++k)
        ASSERT_EQ(layout.grids[k].page, 3);
}

// A ring (a floor with a square hole) and a floor that fits the hole: the second goes inside the first, on
// the texels the ring does not use.
TEST(LightmapAlloc, ARawLightmapFillsAnotherOnesHole) {
    MapBuilder b;
    std::vector<LightmapRequest> requests;
    // The ring: four strips around [512, 1536]² of a 2032² floor at 16 (128 luxels a side).
    for (const auto& [x0, y0, x1, y1] : {std::array<float, 4>{0, 0, 2032, 512},
                                         {0, 1536, 2032, 2032},
                                         {0, 512, 512, 1536},
                                         {1536, 512, 2032, 1536}})
        requests.push_back({b.addFloor(x0, y0, x1, y1), 16, {}});
    requests.push_back({b.addFloor(0, 0, 800, 800, 64), 16, {}}); // 51 luxels, another plane
    const LightmapLayout layout = allocate(b.map, requests);
    checkLayout(b.map, layout, requests);
    ASSERT_EQ(layout.raws.size(), 2u);
    EXPECT_EQ(layout.numPages, 1);
    const LuxelGrid& inner = layout.grids[4];
    EXPECT_GT(inner.x, 32); // inside the hole, luxels 33 .. 95
    EXPECT_GT(inner.y, 32);
}

TEST(LightmapAlloc, ApplyWritesPlanarVectorsAndKeepsPatchLodBounds) {
    MapBuilder b;
    const int floor = b.addFloor(0, 0, 512, 512, 40);
    const int untouched = b.addFloor(0, 0, 64, 64);
    const int lodPatch = b.addPatch(flatPatch(3, 3, 64, 64), 3, 3);
    const int barePatch = b.addPatch(flatPatch(3, 5, 32, 96), 3, 5);
    b.map.surfaces[lodPatch].lightmapVecs[0][0] = -100.0f; // the BSP stage's LOD group bounds
    b.map.surfaces[lodPatch].lightmapVecs[1][0] = 100.0f;
    const bsp::Bsp before = b.map;
    const LightmapLayout layout = allocate(b.map, {{floor, 16, {}}, {lodPatch, 16, {}}, {barePatch, 16, {}}});
    q3l::applyLightmapLayout(b.map, layout);
    const bsp::Surface& f = b.map.surfaces[floor];
    EXPECT_EQ(glm::vec3(f.lightmapOrigin[0], f.lightmapOrigin[1], f.lightmapOrigin[2]), glm::vec3(0, 0, 40));
    EXPECT_EQ(glm::vec3(f.lightmapVecs[0][0], f.lightmapVecs[0][1], f.lightmapVecs[0][2]),
              glm::vec3(1 / 16.0f, 0, 0));
    EXPECT_EQ(glm::vec3(f.lightmapVecs[1][0], f.lightmapVecs[1][1], f.lightmapVecs[1][2]),
              glm::vec3(0, 1 / 16.0f, 0));
    EXPECT_EQ(glm::vec3(f.lightmapVecs[2][0], f.lightmapVecs[2][1], f.lightmapVecs[2][2]),
              glm::vec3(0, 0, 1));
    EXPECT_EQ(std::memcmp(&b.map.surfaces[untouched], &before.surfaces[untouched], sizeof(bsp::Surface)), 0);
    EXPECT_EQ(b.map.surfaces[lodPatch].lightmapVecs[0][0], -100.0f);
    EXPECT_EQ(b.map.surfaces[lodPatch].lightmapVecs[1][0], 100.0f);
    EXPECT_EQ(b.map.surfaces[lodPatch].lightmapNum, layout.grids[1].page);
    const bsp::Surface& bare = b.map.surfaces[barePatch];
    EXPECT_EQ(glm::vec3(bare.lightmapVecs[0][0], bare.lightmapVecs[0][1], bare.lightmapVecs[0][2]),
              glm::vec3(0));
    EXPECT_EQ(glm::vec3(bare.lightmapVecs[1][0], bare.lightmapVecs[1][1], bare.lightmapVecs[1][2]),
              glm::vec3(32, 96, 0));
    // The floor's corner vertices sit on the outer texel centres.
    const bsp::DrawVert& corner = b.map.drawVerts[size_t(f.firstVert + 2)]; // (512, 512)
    EXPECT_FLOAT_EQ(corner.lightmap[0] * 128.0f, float(layout.grids[0].x) + 32.5f);
    EXPECT_FLOAT_EQ(corner.lightmap[1] * 128.0f, float(layout.grids[0].y) + 32.5f);
}

// Surfaces a light compiler would give a lightmap, judged from the shader name and surface flags only; with
// the .srf beside a test map, their lightmap axes from it (patches with one are projected).
std::vector<LightmapRequest> lightmappedSurfaces(const bsp::Bsp& map, float sampleSize = 16.0f,
                                                 const std::optional<bsp::SrfFile>& srf = std::nullopt) {
    constexpr int32_t kSurfSky = 0x4, kSurfNoDraw = 0x80, kSurfNoLightmap = 0x400;
    std::vector<LightmapRequest> requests;
    for (size_t k = 0; k < map.surfaces.size(); ++k) {
        const bsp::Surface& s = map.surfaces[k];
        if (s.surfaceType != bsp::SurfacePlanar && s.surfaceType != bsp::SurfacePatch &&
            s.surfaceType != bsp::SurfaceTriangles)
            continue;
        const bsp::Shader& shader = map.shaders[size_t(s.shaderNum)];
        if (shader.surfaceFlags & (kSurfSky | kSurfNoDraw | kSurfNoLightmap)) continue;
        const std::string name = shader.nameString();
        if (name.find("sky") != std::string::npos || name.find("nodraw") != std::string::npos ||
            name.find("caulk") != std::string::npos || name.find("flare") != std::string::npos)
            continue;
        LightmapRequest request{int(k), sampleSize, {}};
        if (srf) request.axis = srf->resolved(int(k)).lightmapAxis;
        requests.push_back(request);
    }
    return requests;
}

std::optional<bsp::SrfFile> testMapSrf(const std::string& name) {
    return bsp::readSrfIfPresent(q3test::testMapsBase() + "/baseq3/maps/" + name + ".srf");
}

TEST(LightmapAlloc, AnalyticTestMaps) {
    for (const char* name : {"pointlights", "cornell", "plates", "sun", "stress_tiny", "stress_huge"}) {
        SCOPED_TRACE(name);
        const bsp::Bsp map = bsp::readBsp(q3test::testMapsBase() + "/baseq3/maps/" + name + ".bsp");
        const auto srf = testMapSrf(name);
        ASSERT_TRUE(srf.has_value());
        const auto requests = lightmappedSurfaces(map, 16.0f, srf);
        ASSERT_FALSE(requests.empty());
        const LightmapLayout layout = allocate(map, requests);
        checkLayout(map, layout, requests);
        // Halving the sample size roughly quadruples the luxels of big faces; never fewer.
        const LightmapLayout fine = allocate(map, lightmappedSurfaces(map, 8.0f, srf));
        for (size_t k = 0; k < requests.size(); ++k) {
            EXPECT_GE(fine.grids[k].width, layout.grids[k].width);
            EXPECT_GE(fine.grids[k].height, layout.grids[k].height);
            // w16 - 1 steps of 16 become 2 (w16 - 1) steps of 8, less up to one at each rounded end.
            if (layout.grids[k].sampleSize == 16.0f && fine.grids[k].sampleSize == 8.0f) {
                EXPECT_GE(fine.grids[k].width, 2 * layout.grids[k].width - 3);
                EXPECT_LE(fine.grids[k].width, 2 * layout.grids[k].width - 1);
                EXPECT_GE(fine.grids[k].height, 2 * layout.grids[k].height - 3);
                EXPECT_LE(fine.grids[k].height, 2 * layout.grids[k].height - 1);
            }
        }
    }
}

TEST(LightmapAlloc, PointlightsFloorIsTheRoomSize) {
    // pointlights.map: a 1024 × 1024 room; its floor's grid spans the room's extent at 16 units.
    const bsp::Bsp map = bsp::readBsp(q3test::testMapsBase() + "/baseq3/maps/pointlights.bsp");
    const auto requests = lightmappedSurfaces(map);
    const LightmapLayout layout = allocate(map, requests);
    int floors = 0;
    for (const LuxelGrid& g : layout.grids) {
        const bsp::Surface& s = map.surfaces[size_t(g.surface)];
        float lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
        for (int k = 0; k < s.numVerts; ++k) {
            const bsp::DrawVert& v = map.drawVerts[size_t(s.firstVert + k)];
            for (int a = 0; a < 2; ++a) {
                lo[a] = std::min(lo[a], v.xyz[a]);
                hi[a] = std::max(hi[a], v.xyz[a]);
            }
        }
        if (g.projectionAxis != 2) continue;
        ++floors;
        EXPECT_EQ(g.width, int(std::ceil(hi[0] / 16.0f) - std::floor(lo[0] / 16.0f)) + 1);
        EXPECT_EQ(g.height, int(std::ceil(hi[1] / 16.0f) - std::floor(lo[1] / 16.0f)) + 1);
    }
    EXPECT_GT(floors, 0);
}

TEST(LightmapAlloc, OpenArenaMaps) {
    for (const char* name : {"oacmpdm1", "oacmpdm8", "oacmpctf2", "aggressor"}) {
        SCOPED_TRACE(name);
        const auto bytes = q3test::readOpenArena(std::string("maps/") + name + ".bsp");
        bsp::Bsp map = bsp::parseBsp(bytes, name);
        q3test::makeUnlit(map);
        const auto requests = lightmappedSurfaces(map);
        ASSERT_GT(requests.size(), 500u);
        const LightmapLayout layout = allocate(map, requests);
        checkLayout(map, layout, requests);
        // The packing leaves little but the last page's tail empty (docs/lightmaps.md).
        double used = 0.0;
        for (const q3l::RawLightmap& raw : layout.raws)
            if (raw.placement.page < layout.numPages - 1)
                used += double(std::count(raw.used.begin(), raw.used.end(), 1));
        const double beforeLast =
            layout.numPages > 1 ? used / (double(layout.numPages - 1) * 128 * 128) : 1.0;
        std::printf(
            "[measured] %s: %zu grids in %zu raw lightmaps, %d pages, fill %.3f, before the last %.3f\n",
            name, layout.grids.size(), layout.raws.size(), layout.numPages, q3l::layoutFillRatio(layout),
            beforeLast);
        EXPECT_GT(beforeLast, 0.80);
        if (layout.numPages >= 4) {
            EXPECT_GT(q3l::layoutFillRatio(layout), 0.75);
        }
    }
}

} // namespace

namespace {

struct Q3map2Lightmaps {
    std::string map, options;
    int pages = 0;
    int64_t rawLuxels = 0;                      // the luxels of all its raw lightmaps (q3map2's log)
    std::vector<std::pair<int, double>> luxels; // (surface, luxel size)
};

// tests/light/data/q3map2_lightmaps.txt (scripts/q3map2-lightmap-reference.sh).
std::vector<Q3map2Lightmaps> readQ3map2Lightmaps() {
    std::ifstream in(q3test::sourceDir() / "tests" / "light" / "data" / "q3map2_lightmaps.txt");
    EXPECT_TRUE(in.good());
    std::vector<Q3map2Lightmaps> out;
    for (std::string line; std::getline(in, line);) {
        std::istringstream words(line);
        std::string key;
        words >> key;
        if (key == "map") {
            Q3map2Lightmaps m;
            std::string word;
            words >> m.map >> word; // "options"
            while (words >> word && word != "pages")
                m.options += (m.options.empty() ? "" : " ") + word;
            words >> m.pages >> word >> m.rawLuxels; // "luxels"
            out.push_back(m);
        } else if (key == "surface" && !out.empty()) {
            int surface = -1;
            std::string word;
            double luxel = 0.0;
            words >> surface >> word >> luxel;
            out.back().luxels.emplace_back(surface, luxel);
        }
    }
    return out;
}

// The luxels of all raw lightmaps as q3light's log gives them ("N raw lightmaps (L luxels)"), or -1.
int64_t loggedRawLuxels(const std::string& output) {
    const std::string key = "raw lightmaps (";
    const size_t at = output.find(key);
    if (at == std::string::npos) return -1;
    return std::stoll(output.substr(at + key.size()));
}

} // namespace

// The test maps lit by q3light with the options q3map2 was run with: no more pages than q3map2's, the same
// surfaces lightmapped, each surface's luxel size as q3map2 chose it (where neither stored it as a single
// texel, which depends on the light), and as many raw lightmap luxels as q3map2 allocates: the same luxel
// density, surface by surface and merged as q3map2 merges them.
TEST(LightmapAlloc, TestMapsAgainstQ3map2) {
    const std::vector<Q3map2Lightmaps> reference = readQ3map2Lightmaps();
    ASSERT_GE(reference.size(), 11u);
    for (const Q3map2Lightmaps& r : reference) {
        SCOPED_TRACE(r.map + " " + r.options);
        std::string output;
        const bsp::Bsp lit = q3test::compileTestMap(r.map, r.options, &output);
        const int64_t rawLuxels = loggedRawLuxels(output);
        std::printf("[measured] %s %s: %d pages, q3map2 %d; %lld raw lightmap luxels, q3map2 %lld\n",
                    r.map.c_str(), r.options.c_str(), lit.numLightmaps(), r.pages, (long long)rawLuxels,
                    (long long)r.rawLuxels);
        EXPECT_LE(lit.numLightmaps(), r.pages);
        EXPECT_GT(r.rawLuxels, 0);
        EXPECT_EQ(rawLuxels, r.rawLuxels);
        int compared = 0;
        for (const auto& [surface, luxel] : r.luxels) {
            ASSERT_LT(size_t(surface), lit.surfaces.size());
            const bsp::Surface& s = lit.surfaces[size_t(surface)];
            ASSERT_GE(s.lightmapNum, 0) << "surface " << surface;
            const double ours = q3test::surfaceLuxelSize(lit, s);
            if (ours == 0.0 || luxel == 0.0) continue;
            EXPECT_NEAR(ours, luxel, 0.01 * luxel) << "surface " << surface;
            ++compared;
        }
        EXPECT_GT(compared, 0);
    }
}
