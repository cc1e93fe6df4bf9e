// Area lights as q3map2 makes and evaluates them (area_lights.cpp, DirectLighting): the emitting surface's
// triangles and patch quads clipped by axis planes until no side of their bounds exceeds
// q3map_lightSubdivide, one light per piece with its backsplash copy; at a point, the unclipped polygon
// form factor (from eight units out of the light's plane when nearer), one shadow ray to the piece's origin.
// The references are closed forms and q3map2's rules written out again here.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <tuple>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "q3light/area_lights.h"
#include "test_bounce_support.h"

namespace {

constexpr double kPi = std::numbers::pi;

// Form factor from a point to a parallel a × b rectangle with one corner straight above it at height h.
double cornerFormFactor(double a, double b, double h) {
    const double A = a / h, B = b / h;
    return (A / std::sqrt(1 + A * A) * std::atan(B / std::sqrt(1 + A * A)) +
            B / std::sqrt(1 + B * B) * std::atan(A / std::sqrt(1 + B * B))) /
           (2 * kPi);
}

TEST(AreaLights, PolygonFormFactorIsQ3map2sUnclippedSum) {
    // A 2 × 2 square 1 above a point facing it, clockwise seen from the point: four corner rectangles.
    const glm::vec3 square[4] = {{1, -1, 1}, {1, 1, 1}, {-1, 1, 1}, {-1, -1, 1}};
    EXPECT_NEAR(q3l::polygonFormFactor({0, 0, 0}, {0, 0, 1}, square, 4), 4 * cornerFormFactor(1, 1, 1), 1e-5);
    // The other winding reads negative: its back faces the point.
    const glm::vec3 reversed[4] = {square[3], square[2], square[1], square[0]};
    EXPECT_NEAR(q3l::polygonFormFactor({0, 0, 0}, {0, 0, 1}, reversed, 4), -4 * cornerFormFactor(1, 1, 1),
                1e-5);
    // Not clipped to the point's hemisphere: a square standing across the horizon, half above and half
    // below, sums to zero (the clipped form factor would be that of its upper half).
    const glm::vec3 across[4] = {{1, -1, -1}, {1, -1, 1}, {1, 1, 1}, {1, 1, -1}};
    EXPECT_NEAR(q3l::polygonFormFactor({0, 0, 0}, {0, 0, 1}, across, 4), 0.0, 1e-6);
}

TEST(AreaLights, EmittersAreSplitUntilNoSideExceedsTheSubdivision) {
    q3test::LoadedMap m = q3test::loadTestMap("plates");
    // plates: a 256² emit_white (q3map_surfacelight 100) 256 above the floor, two triangles, facing down.
    ASSERT_EQ(m.lights.areas.size(), 4u); // two pieces and their backsplash copies
    for (q3l::SurfaceMaterial& material : m.scene->materials)
        if (material.surfaceLight > 0.0f) material.lightSubdivide = 100.0f;
    q3l::LightSet split;
    split.areaCutoff = 0.05f;
    q3l::addAreaLights(split, *m.scene, q3l::lightSettings(m.options));
    double area = 0;
    int pieces = 0;
    for (const q3l::AreaLight& l : split.areas) {
        if (l.backsplash) continue;
        ++pieces;
        area += l.area;
        for (int axis = 0; axis < 3; ++axis)
            EXPECT_LE(l.maxs[axis] - l.mins[axis], 100.0f + 0.25f);
        EXPECT_NEAR(l.normal.z, -1.0f, 1e-5f);
        EXPECT_NEAR(glm::length(l.origin - ((l.mins + l.maxs) * 0.5f + l.normal)), 0.0f, 1e-3f);
        EXPECT_FLOAT_EQ(l.value, 75.0f); // 3 · 0.25 · 100
    }
    // Each half of the square cut at 128 on both axes, then at 64: the pieces tile it.
    EXPECT_GT(pieces, 8);
    EXPECT_NEAR(area, 256.0 * 256.0, 1.0);
}

TEST(AreaLights, AtAPointQ3map2sRulesHold) {
    q3test::LoadedMap m = q3test::loadTestMap("plates");
    const q3l::DirectLighting direct(*m.scene, m.lights, *m.tracer);
    auto at = [&](glm::vec3 p, glm::vec3 n, bool backsplash) {
        q3l::LightCandidates c;
        for (uint32_t i = 0; i < m.lights.areas.size(); ++i)
            if (m.lights.areas[i].backsplash == backsplash) c.areas.push_back(i);
        const std::vector<q3l::SamplePoint> points{{p, n}};
        glm::vec3 out;
        q3l::DirectStats stats;
        direct.lightPoints(points, c, /*receiveShadows=*/false, std::span(&out, 1), stats);
        return out.x;
    };
    // Under the centre, far: the exact form factor of the square, 0.75 · 100 · F.
    EXPECT_NEAR(at({0, 0, 1}, {0, 0, 1}, false), 75 * 4 * cornerFormFactor(128, 128, 255), 0.01);
    // Six units under the emitter (five under its light plane, a unit in front of it): the form factor is
    // taken from eight units under the plane instead.
    EXPECT_NEAR(at({0, 0, 250}, {0, 0, 1}, false), 75 * 4 * cornerFormFactor(128, 128, 9), 0.05);
    // On the emitter, facing as it does: its own pieces give nothing, its backsplash (23 units out,
    // facing back, 7 × 5 % of its value) lights it.
    EXPECT_EQ(at({0, 0, 255}, {0, 0, -1}, false), 0.0f);
    EXPECT_NEAR(at({0, 0, 255}, {0, 0, -1}, true), 75 * 0.35 * 4 * cornerFormFactor(128, 128, 22), 0.05);
    // The backsplash faces the emitter: the floor below it gets none.
    EXPECT_EQ(at({0, 0, 1}, {0, 0, 1}, true), 0.0f);
}

// q3map2's patch mesh: the surface at 2^(k+1) steps per subpatch side, rows and columns that are straight
// to 0.1 units removed.
TEST(AreaLights, PatchMeshDropsStraightRowsAndColumns) {
    // A 3 × 3 patch bent along u only (a quarter of a cylinder of radius 64), 128 long along v.
    std::vector<bsp::DrawVert> controls(9);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            const glm::vec3 bend[3] = {{64, 0, 0}, {64, 64, 0}, {0, 64, 0}};
            bsp::DrawVert& v = controls[size_t(r * 3 + c)];
            v.xyz[0] = bend[c].x;
            v.xyz[1] = bend[c].y;
            v.xyz[2] = float(r) * 64.0f;
            v.normal[0] = v.normal[1] = 0.7f;
        }
    for (int iterations = 0; iterations <= 3; ++iterations) {
        const q3l::PatchGrid g = q3l::q3map2PatchGrid(controls, 3, 3, iterations);
        EXPECT_EQ(g.columns, (2 << iterations) + 1) << iterations;
        EXPECT_EQ(g.rows, 2) << iterations; // straight along v: only its two edges stay
        ASSERT_EQ(g.positions.size(), size_t(g.columns * g.rows));
        EXPECT_NEAR(g.positions.back().z, 128.0f, 1e-4f);
    }
    // Flat: a single quad.
    for (bsp::DrawVert& v : controls)
        v.xyz[1] = 0.0f;
    const q3l::PatchGrid flat = q3l::q3map2PatchGrid(controls, 3, 3, 2);
    EXPECT_EQ(flat.columns, 2);
    EXPECT_EQ(flat.rows, 2);
}

// A patch emitter's pieces face along q3map2's mesh normals: SubdivideMesh2 gives each new vertex the
// normalised sum of the two it halves, and nothing recomputes them from the surface (MakeMeshNormals is
// left out of TessellatedMesh). On the quarter cylinder above, with its controls' normals pointing at the
// axis, the first inner vertex of a row (u = ¼) takes the normal at 202.5°, where the surface's own normal
// is at 198.4°.
TEST(AreaLights, PatchMeshNormalsAreTheSubdividedControlNormals) {
    std::vector<bsp::DrawVert> controls(9);
    const glm::vec3 bend[3] = {{64, 0, 0}, {64, 64, 0}, {0, 64, 0}};
    const glm::vec3 inward[3] = {{-1, 0, 0}, glm::normalize(glm::vec3(-1, -1, 0)), {0, -1, 0}};
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            bsp::DrawVert& v = controls[size_t(r * 3 + c)];
            for (int a = 0; a < 3; ++a) {
                v.xyz[a] = bend[c][a];
                v.normal[a] = inward[c][a];
            }
            v.xyz[2] = float(r) * 64.0f;
        }
    const q3l::PatchGrid g = q3l::q3map2PatchGrid(controls, 3, 3, 1);
    ASSERT_EQ(g.columns, 5);
    const double degrees = std::atan2(double(g.normals[1].y), double(g.normals[1].x)) * 180.0 / kPi + 360.0;
    EXPECT_NEAR(degrees, 202.5, 0.01);
    EXPECT_NEAR(std::atan2(double(g.normals[2].y), double(g.normals[2].x)) * 180.0 / kPi + 360.0, 225.0,
                0.01);
    // The surface's normal at u = ¼, B'(¼) = 1.5 (P1 − P0) + 0.5 (P2 − P1) turned a quarter inward, is not
    // it.
    const glm::vec3 tangent = 1.5f * (bend[1] - bend[0]) + 0.5f * (bend[2] - bend[1]);
    const double surface = std::atan2(double(tangent.x), double(-tangent.y)) * 180.0 / kPi + 360.0;
    EXPECT_NEAR(surface, 198.43, 0.01);
    EXPECT_GT(std::abs(degrees - surface), 4.0);
}

// On oacmpdm8 a glowing strip (q3j/white_glowing_2k, y = -806.25, x from -440 to 392, z 17 to 24) ends beside
// the arm of a U-shaped glowing patch. With the surface's normals the arm's piece faced 1.9° off -x and the
// strip's corner luxel, 0.03 units in front of the arm's plane, took 147 of its light; with q3map2's mesh
// normals that luxel lies behind the piece's plane by more than the one unit q3map2 allows, as in q3map2,
// whose vertices there read (27 30 31) and (28 32 33) (q3map2 2.5.17n, -fast, the input of maps/parity).
TEST(AreaLights, AGlowingStripBesideAPatchArmReadsQ3map2sColours) {
    const bsp::Bsp lit = q3test::lightParityMap("oacmpdm8", "-fast", "area_lights_patch_arm");
    const double worst = q3test::stripEndsDifference(lit, 17.25f, {27, 30, 31}, {28, 32, 33});
    std::printf("[measured] oacmpdm8 strip beside the patch arm: largest difference from q3map2 %.0f\n",
                worst);
    EXPECT_LE(worst, 4.0);
}

// Recorded figures of q3map2 2.5.17n (its log's "diffuse (area) lights" and "total lights") on the test
// maps: stress_bright's six emitting faces, two triangles each, 12 lights and 12 backsplash copies;
// furnace with -backsplash 0 0, 12 and none. (On oacmpdm8, from q3map2's own BSP stage, both make 829 and
// 369: docs/lighting.md.)
TEST(AreaLights, TestMapsHaveQ3map2sAreaLights) {
    for (auto [map, args, pieces, splashes] :
         {std::tuple{"stress_bright", std::vector<std::string>{"-fast"}, 12u, 12u},
          std::tuple{"furnace", std::vector<std::string>{"-fast", "-backsplash", "0", "0"}, 12u, 0u},
          std::tuple{"plates", std::vector<std::string>{}, 2u, 2u}}) {
        const q3test::LoadedMap m = q3test::loadTestMap(map, args);
        size_t p = 0, s = 0;
        for (const q3l::AreaLight& l : m.lights.areas)
            ++(l.backsplash ? s : p);
        EXPECT_EQ(p, pieces) << map;
        EXPECT_EQ(s, splashes) << map;
    }
}

// A point light whose origin is in solid moves out of it as q3map2 moves it, or is dropped (q3map2's
// SetupEnvelopes culls it). On oacmpdm5 q3map2 2.5.17n reports "224 point lights … 2 culled lights"; the
// two are the lights at (-672 16 656) and (602.4 601.0 96), the second inside the block beside the
// jump pad at (546 706 0), whose surfaces it lit by +38 units where q3map2 leaves them dark.
TEST(Lights, PointLightsLeftInSolidAreDroppedAsQ3map2CullsThem) {
    q3test::LoadedMap m = q3test::loadShippedOacmpMap("oacmpdm5", "lights_in_solid", {"-fast"});
    int entities = 0;
    for (const bsp::Entity& e : m.scene->lightEntities)
        entities += e.classname() == "light" ? 1 : 0;
    EXPECT_EQ(entities, 224);
    EXPECT_EQ(m.lights.points.size(), 222u);
    for (const q3l::PointLight& light : m.lights.points) {
        EXPECT_GT(glm::distance(light.origin, glm::vec3(-672, 16, 656)), 8.0f);
        EXPECT_GT(glm::distance(light.origin, glm::vec3(602.381775f, 600.970825f, 96)), 8.0f);
        EXPECT_GE(light.cluster, 0); // every kept light is in open space
    }
}

} // namespace
