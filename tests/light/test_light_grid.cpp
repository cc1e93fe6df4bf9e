// The light grid against q3map2's model: the byte encoding of directions and colours, the split of a cell's
// light into directed and ambient parts, the grid's size rules, and the pointlights test map's grid against
// the bytes q3map2 2.5.17n writes for it (recorded with ../shared/peer/pair.sh pointlights -fast).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>
#include <gtest/gtest.h>

#include "q3light/lightgrid.h"
#include "support/test_support.h"
#include "test_bounce_support.h"

namespace {

using q3l::encodeGridDirection;

// q3map2's NormalToLatLong: byte = trunc(degrees · 255/360), polar angle from +z first, azimuth second.
TEST(LightGrid, DirectionsEncodeAsQ3map2Truncates) {
    EXPECT_EQ(encodeGridDirection({1, 0, 0}), (std::array<uint8_t, 2>{63, 0}));    // 90° · 255/360 = 63.75
    EXPECT_EQ(encodeGridDirection({-1, 0, 0}), (std::array<uint8_t, 2>{63, 127})); // azimuth 180° = 127.5
    EXPECT_EQ(encodeGridDirection({0, -1, 0}), (std::array<uint8_t, 2>{63, 193})); // −63.75 → −63 → 193
    EXPECT_EQ(encodeGridDirection({0, 1, 0}), (std::array<uint8_t, 2>{63, 63}));
    EXPECT_EQ(encodeGridDirection({0, 0, 1}), (std::array<uint8_t, 2>{0, 0}));
    EXPECT_EQ(encodeGridDirection({0, 0, -1}), (std::array<uint8_t, 2>{128, 0}));
    EXPECT_EQ(encodeGridDirection({0, 0, 0}),
              (std::array<uint8_t, 2>{128, 0})); // no light: q3map2's (128, 0)
    // A small negative azimuth truncates to 0, not to 255.
    EXPECT_EQ(encodeGridDirection(glm::normalize(glm::vec3(1, -0.01f, 0)))[1], 0);
    // The decode (the engine's, 2π/256 per byte) lands within a byte's step of the direction.
    const glm::vec3 d = glm::normalize(glm::vec3(0.3f, -0.5f, 0.8f));
    const auto bytes = encodeGridDirection(d);
    EXPECT_GT(glm::dot(q3l::decodeGridDirection(bytes.data()), d), std::cos(glm::radians(3.0f)));
}

// The bytes of a cell: colours truncated; the ambient raised per channel to _mingridlight (the directed
// part is not counted); a black ambient beside directed light written as 1; closed cells all zero.
TEST(LightGrid, CellBytesFollowQ3map2sRules) {
    const q3l::ColourPipeline colour;
    std::vector<q3l::GridCellLight> cells(4);
    cells[0] = {true, glm::vec3(10.9f, 0.2f, 3.0f), glm::vec3(100.7f, 50.2f, 0.0f), glm::vec3(1, 0, 0)};
    cells[1] = {true, glm::vec3(0.0f), glm::vec3(40.0f), glm::vec3(0, 0, 1)};
    cells[2] = {false, glm::vec3(50.0f), glm::vec3(50.0f), glm::vec3(0, 0, 1)};
    cells[3] = {true, glm::vec3(0.0f), glm::vec3(0.0f), glm::vec3(0.0f)};
    const glm::vec3 ambient(0.0f), minimum(5.0f, 5.0f, 2.0f);
    const std::vector<bsp::GridPoint> out = q3l::encodeLightGrid(cells, colour, ambient, minimum);
    ASSERT_EQ(out.size(), 4u);
    EXPECT_EQ(out[0].ambient[0], 10); // 10.9 truncated
    EXPECT_EQ(out[0].ambient[1], 5);  // raised to the minimum
    EXPECT_EQ(out[0].ambient[2], 3);  // above its channel's minimum
    EXPECT_EQ(out[0].directed[0], 100);
    EXPECT_EQ(out[0].directed[1], 50);
    EXPECT_EQ(out[0].latLong[0], 63);
    EXPECT_EQ(out[1].ambient[0], 5); // the minimum, not 1
    for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(out[2].ambient[k], 0);
        EXPECT_EQ(out[2].directed[k], 0);
    }
    EXPECT_EQ(out[2].latLong[0], 0);
    EXPECT_EQ(out[3].latLong[0], 128);
    // Without a minimum, a cell whose light is all directed gets ambient 1.
    const std::vector<bsp::GridPoint> bare = q3l::encodeLightGrid(cells, colour, ambient, glm::vec3(0.0f));
    EXPECT_EQ(bare[1].ambient[0], 1);
    EXPECT_EQ(bare[3].ambient[0], 0); // nothing at all stays black
    // -gridscale scales both parts, -gridambientscale the ambient part on top.
    q3l::GridSettings settings;
    settings.scale = 0.5f;
    settings.ambientScale = 0.5f;
    const std::vector<bsp::GridPoint> scaled =
        q3l::encodeLightGrid(cells, colour, ambient, glm::vec3(0.0f), settings);
    EXPECT_EQ(scaled[0].directed[0], 50); // 100.7 / 2
    EXPECT_EQ(scaled[0].ambient[0], 2);   // 10.9 / 4
}

// q3map2's SetupGrid: sizes floored to whole units (at least 8); while there are too many points, one axis
// after the other grows by 16.
TEST(LightGrid, SizeRoundsAndGrowsAsQ3map2s) {
    const q3l::GridDimensions fine =
        q3l::gridDimensions(glm::vec3(-100), glm::vec3(100), glm::vec3(64.7f, 3, 128));
    EXPECT_EQ(fine.size, glm::vec3(64, 8, 128));
    EXPECT_TRUE(fine.grown);
    const q3l::GridDimensions same =
        q3l::gridDimensions(glm::vec3(-100), glm::vec3(100), glm::vec3(64, 64, 128));
    EXPECT_FALSE(same.grown);
    EXPECT_EQ(same.origin, glm::vec3(-64, -64, 0));
    EXPECT_EQ(same.counts[0], 3); // -64, 0, 64
    EXPECT_EQ(same.counts[2], 1); // 0
    const q3l::GridDimensions huge =
        q3l::gridDimensions(glm::vec3(-16384), glm::vec3(16384), glm::vec3(64, 64, 128));
    EXPECT_LE(huge.total(), q3l::kMaxGridPoints);
    EXPECT_TRUE(huge.grown);
    for (int a = 0; a < 3; ++a)
        EXPECT_EQ(std::fmod(huge.size[a] - (a == 2 ? 128.0f : 64.0f), 16.0f), 0.0f);
    // Round robin: no axis is more than one step ahead of the next.
    EXPECT_LE(huge.size.x - 64.0f - (huge.size.z - 128.0f), 16.0f);
}

// A point light standing exactly on a grid point: q3map2 takes it at its 16-unit minimum distance from no
// direction, so a quarter of it goes to the ambient part. The linear light of the pointlights map (300,
// spawnflags 1) stands on a grid point: 0.25 · (300 · 7500 / 8000 − 16) = 66.3. The coloured light (500,
// _color 1 0.5 0.2): 0.25 · 500 · 7500 / 16² = 3662 on red, clamped to 255 with its hue kept: 255 127 51.
TEST(LightGrid, PointlightsGridMatchesQ3map2) {
    const bsp::Bsp lit = q3test::compileTestMap("pointlights", "-fast");
    ASSERT_EQ(lit.lightGrid.size(), 1445u); // 17 × 17 × 5
    struct Recorded {
        size_t cell;
        uint8_t bytes[8];
    };
    // q3map2 2.5.17n's bytes for these cells (ambient, directed, latLong).
    const Recorded recorded[] = {
        {650, {255, 255, 255, 14, 7, 2, 63, 0}}, // the default light 300 on the cell
        {658, {255, 127, 51, 8, 8, 8, 63, 127}}, // the coloured light on the cell
        {786, {66, 66, 66, 8, 8, 8, 63, 193}},   // the linear light on the cell
        {1182, {1, 1, 1, 31, 19, 12, 101, 59}},  // several lights, one coloured: |c|-weighted direction
        {129, {1, 1, 0, 35, 20, 11, 26, 195}},   //
        {932, {1, 1, 1, 106, 55, 24, 91, 110}},  //
        {979, {3, 3, 3, 74, 37, 15, 93, 213}},   // light off the dominant direction: a quarter as ambient
        {529, {1, 1, 1, 63, 63, 63, 39, 222}},   //
        {244, {1, 1, 1, 4, 4, 4, 48, 185}},      //
    };
    for (const Recorded& r : recorded) {
        const bsp::GridPoint& g = lit.lightGrid[r.cell];
        const uint8_t ours[8] = {g.ambient[0],  g.ambient[1],  g.ambient[2], g.directed[0],
                                 g.directed[1], g.directed[2], g.latLong[0], g.latLong[1]};
        for (int k = 0; k < 8; ++k)
            EXPECT_NEAR(ours[k], r.bytes[k], 1) << "cell " << r.cell << " byte " << k;
    }
    // The whole grid: q3map2 sums 7 014 ambient and 144 574 directed bytes over its 1 430 lit cells.
    long ambient = 0, directed = 0, litCells = 0;
    for (const bsp::GridPoint& g : lit.lightGrid) {
        ambient += g.ambient[0] + g.ambient[1] + g.ambient[2];
        directed += g.directed[0] + g.directed[1] + g.directed[2];
        litCells +=
            (g.ambient[0] | g.ambient[1] | g.ambient[2] | g.directed[0] | g.directed[1] | g.directed[2]) != 0;
    }
    std::printf(
        "pointlights grid: %ld lit cells, ambient bytes %ld, directed %ld (q3map2: 1430, 7014, 144574)\n",
        litCells, ambient, directed);
    EXPECT_EQ(litCells, 1430);
    EXPECT_NEAR(double(ambient), 7014.0, 7014.0 * 0.01);
    EXPECT_NEAR(double(directed), 144574.0, 144574.0 * 0.005);
}

// The solid space of the BSP, which q3map2's grid traces stop in whatever their inhibit radius: the
// pointlights room's pillar (x, y in ±64, z 0–512, structural) and its floor are solid, the room is not.
TEST(LightGrid, SegmentsStopInTheBspsSolidLeaves) {
    const bsp::Bsp bsp =
        bsp::readBsp((q3test::sourceDir() / "maps/testmaps/baseq3/maps/pointlights.bsp").string());
    const q3l::SampleSpace space(bsp);
    EXPECT_TRUE(space.segmentOpen({-300, -200, 100}, {300, -200, 100}));
    EXPECT_FALSE(space.segmentOpen({-100, 0, 100}, {100, 0, 100}));     // through the pillar
    EXPECT_FALSE(space.segmentOpen({200, 200, 100}, {200, 200, -100})); // through the floor
    EXPECT_TRUE(space.segmentOpen({200, 200, 0.05f}, {200, 200, 300})); // from the floor's face up
    EXPECT_GE(space.openCluster({200, 200, 100}, 0.0f), 0);
    EXPECT_LT(space.openCluster({0, 0, 100}, 0.0f), 0);  // in the pillar
    EXPECT_LT(space.openCluster({60, 0, 100}, 0.0f), 0); // just inside it
}

// A small deterministic generator of floats in [0, 1) (a linear congruence), for test points.
struct UnitRandom {
    uint32_t state;
    float operator()() {
        state = state * 1664525u + 1013904223u;
        return float(state >> 8) / float(1u << 24);
    }
};

// oacmpdm5 as OpenArena ships it and its sample space (which keeps a reference to the BSP).
struct OacmpDm5Space {
    bsp::Bsp bsp = bsp::parseBsp(q3test::readOpenArena("maps/oacmpdm5.bsp"), "oacmpdm5.bsp");
    q3l::SampleSpace space{bsp};
    // A point uniform in the world model's box grown by `margin` on every side.
    glm::vec3 randomPoint(UnitRandom& next, float margin = 0.0f) const {
        const bsp::Model& world = bsp.models[0];
        glm::vec3 p;
        for (int axis = 0; axis < 3; ++axis)
            p[axis] =
                world.mins[axis] - margin + (world.maxs[axis] - world.mins[axis] + 2.0f * margin) * next();
        return p;
    }
};

// A light with spawnflags 16 (nogrid) lights the surfaces but not the grid, as q3map2's grid pass culls a
// light without its grid flag: on the pointlights map with the white light 300 at (-256 -256 256) made
// nogrid, the lightmaps are the same bytes, and the cell it stood on (650, which it fills to 255
// ambient) keeps only what the other lights bring.
TEST(LightGrid, NogridLightsLightTheSurfacesButNotTheGrid) {
    const bsp::Bsp normal = q3test::compileTestMap("pointlights", "-fast");
    const std::filesystem::path dir = q3test::tempDir("nogrid");
    std::filesystem::copy(q3test::testMapsBase(), dir, std::filesystem::copy_options::recursive);
    const std::filesystem::path map = dir / "baseq3" / "maps" / "pointlights.map";
    std::string text;
    {
        std::ifstream in(map.string());
        text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    const std::string light = "\"origin\" \"-256 -256 256\"\n\"light\" \"300\"\n";
    const size_t at = text.find(light);
    ASSERT_NE(at, std::string::npos);
    text.insert(at + light.size(), "\"spawnflags\" \"16\"\n");
    std::ofstream(map.string()) << text;
    std::string output;
    ASSERT_EQ(q3test::run(q3test::q3lightBinary() + " -light -fast -fs_basepath " + dir.string() + " " +
                              map.string(),
                          &output),
              0)
        << output;
    const bsp::Bsp nogrid = bsp::readBsp((dir / "baseq3" / "maps" / "pointlights.bsp").string());
    EXPECT_EQ(nogrid.lightmaps, normal.lightmaps);
    ASSERT_EQ(nogrid.lightGrid.size(), normal.lightGrid.size());
    EXPECT_EQ(normal.lightGrid[650].ambient[0], 255);
    EXPECT_LT(nogrid.lightGrid[650].ambient[0], 16);
    // Cell 658, which the coloured light stands on, keeps that light; the white directed part it had from
    // the nogrid light (8 8 8) is gone.
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(nogrid.lightGrid[658].ambient[c], normal.lightGrid[658].ambient[c], 1);
        EXPECT_EQ(normal.lightGrid[658].directed[c], 8);
        EXPECT_EQ(nogrid.lightGrid[658].directed[c], 0);
    }
    std::printf("[nogrid] cell 650 ambient %d directed %d, normally %d %d\n",
                nogrid.lightGrid[650].ambient[0], nogrid.lightGrid[650].directed[0],
                normal.lightGrid[650].ambient[0], normal.lightGrid[650].directed[0]);
}

// A ball that touches no solid leaf answers for every segment inside it (the grid tests it once per cell
// instead of each shadow ray's first half cell): on oacmpdm5, wherever ballOpen holds, every one of 64
// segments from the centre to the ball's surface is open; and the ball is closed where some is not.
TEST(LightGrid, AnOpenBallHoldsOnlyOpenSegments) {
    const OacmpDm5Space dm5;
    const q3l::SampleSpace& space = dm5.space;
    UnitRandom next{12345};
    int open = 0, closed = 0;
    for (int k = 0; k < 3000; ++k) {
        const glm::vec3 centre = dm5.randomPoint(next);
        const float radius = 64.0f;
        bool everySegment = true;
        for (int d = 0; d < 64; ++d) {
            const float z = 1.0f - 2.0f * next(), phi = 6.2831853f * next();
            const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
            const glm::vec3 dir(r * std::cos(phi), r * std::sin(phi), z);
            everySegment = everySegment && space.segmentOpen(centre, centre + dir * radius);
        }
        if (space.ballOpen(centre, radius)) {
            ++open;
            EXPECT_TRUE(everySegment) << centre.x << " " << centre.y << " " << centre.z;
        } else if (!everySegment) {
            ++closed;
        }
    }
    EXPECT_GT(open, 100);
    EXPECT_GT(closed, 100);
}

// A grid cell whose box of jittered tries is closed as a whole needs none of its 200 tries: on oacmpdm5,
// for boxes the size of its grid's cells (about points of the grid's lattice, on the planes the BSP stage
// aligns to it, and about random points) and for small boxes, every point of a box said closed is closed
// for both epsilons the tries use; and the test says so often, for boxes across planes too.
TEST(LightGrid, AClosedBoxHoldsOnlyClosedPoints) {
    const OacmpDm5Space dm5;
    UnitRandom next{777};
    int closed = 0, undecided = 0;
    for (int k = 0; k < 8000; ++k) {
        const glm::vec3 half = k < 4000 ? glm::vec3(32.0f, 32.0f, 64.0f) : glm::vec3(0.5f + 3.0f * next());
        glm::vec3 centre = dm5.randomPoint(next, 256.0f);
        if (k % 2 == 0) // on the grid's lattice
            centre = glm::round(centre / 64.0f) * 64.0f;
        if (!dm5.space.boxClosed(centre, half)) {
            ++undecided;
            continue;
        }
        ++closed;
        for (int m = 0; m < 300; ++m) {
            glm::vec3 p; // the corners and the faces' middles (m < 27), then points inside
            for (int axis = 0; axis < 3; ++axis) {
                const int digit = (m / (axis == 0 ? 1 : axis == 1 ? 3 : 9)) % 3;
                p[axis] = centre[axis] + half[axis] * (m < 27 ? float(digit) - 1.0f : 2.0f * next() - 1.0f);
            }
            ASSERT_LT(dm5.space.openCluster(p, 0.0f), 0) << p.x << " " << p.y << " " << p.z;
            ASSERT_LT(dm5.space.openCluster(p, -0.125f), 0) << p.x << " " << p.y << " " << p.z;
        }
    }
    EXPECT_GT(closed, 1000);
    EXPECT_GT(undecided, 1000);
    std::printf("[box] %d boxes closed, %d not shown closed\n", closed, undecided);
}

// q3map2's grid ignores occluders within half a cell (64 units) of a cell's point, but not solid space: the
// oacmpdm5 cell at (0, -1024, 0) lies on the floor under the 0.2-unit ring of a jump pad, which would shadow
// it from every light. q3map2 2.5.17n writes 40 44 42 / 215 218 222 there (directions 17 195).
TEST(LightGrid, CellsSeePastOccludersBesideThem) {
    q3test::LoadedMap m = q3test::loadShippedOacmpMap("oacmpdm5", "grid_inhibit", {"-fast"});
    const q3l::DirectLighting lighting(*m.scene, m.lights, *m.tracer);
    const q3l::GridDimensions dims =
        q3l::gridDimensions(m.scene->worldMins, m.scene->worldMaxs, glm::vec3(64, 64, 128));
    q3l::DirectStats stats;
    const std::vector<q3l::GridCellLight> cells = q3l::computeLightGrid(lighting, dims, stats);
    const glm::vec3 corner(0, -1024, 0);
    const glm::vec3 index = (corner - dims.origin) / dims.size;
    const size_t cell =
        (size_t(index.z) * size_t(dims.counts[1]) + size_t(index.y)) * size_t(dims.counts[0]) +
        size_t(index.x);
    ASSERT_TRUE(cells[cell].open);
    const std::vector<bsp::GridPoint> bytes =
        q3l::encodeLightGrid({cells[cell]}, q3l::ColourPipeline{}, glm::vec3(0.0f), glm::vec3(0.0f));
    const uint8_t want[6] = {40, 44, 42, 215, 218, 222};
    const uint8_t got[6] = {bytes[0].ambient[0],  bytes[0].ambient[1],  bytes[0].ambient[2],
                            bytes[0].directed[0], bytes[0].directed[1], bytes[0].directed[2]};
    for (int k = 0; k < 6; ++k)
        EXPECT_NEAR(got[k], want[k], 2) << "byte " << k;
    EXPECT_NEAR(bytes[0].latLong[0], 17, 2);
    EXPECT_NEAR(bytes[0].latLong[1], 195, 2);
}

// Area lights in the grid as q3map2's grid takes them (DirectLighting::lightArrivals): furnace_white's 512²
// ceiling lamp, its two triangles each a light with its own direction, and the cells on the ceiling (nudged
// just under it) pushed 8 units in front of it. q3map2 2.5.17n -fast writes 30 960 directed bytes over the
// 405 cells, and these cells on the ceiling (ambient 1 1 1, then directed, then direction):
TEST(LightGrid, AreaLightsReachCellsAsInQ3map2) {
    const bsp::Bsp lit = q3test::compileTestMap("furnace_white", "-fast");
    ASSERT_EQ(lit.lightGrid.size(), 405u);
    const struct {
        size_t cell;
        int directed;
        int polar, azimuth;
    } recorded[] = {{324, 35, 64, 31}, {328, 48, 64, 63}, {332, 34, 64, 95}, {334, 10, 65, 31},
                    {337, 9, 66, 63},  {355, 13, 74, 63}, {360, 48, 64, 0}};
    for (const auto& r : recorded) {
        const bsp::GridPoint& g = lit.lightGrid[r.cell];
        EXPECT_NEAR(g.directed[0], r.directed, 0.1 * r.directed + 1) << "cell " << r.cell;
        EXPECT_NEAR(g.latLong[0], r.polar, 2) << "cell " << r.cell;
        EXPECT_NEAR(g.latLong[1], r.azimuth, 2) << "cell " << r.cell;
    }
    long directed = 0;
    for (const bsp::GridPoint& g : lit.lightGrid)
        directed += g.directed[0] + g.directed[1] + g.directed[2];
    EXPECT_NEAR(double(directed), 30960.0, 30960.0 * 0.01);
}

// q3map2's grid drops a light's contribution of 1.0 or less: always for light entities (they all carry
// its "fast" flag), for area lights with -fast only. The plates lamp lights 469 cells of the grid under
// -fast in q3map2 2.5.17n (directed bytes 10 527) and 711 without it (11 529): where the two triangles of
// the lamp give some 0.5 each, far off to the side, they count without -fast.
TEST(LightGrid, FastDropsDimAreaContributions) {
    auto litCells = [](const bsp::Bsp& b, long* directed) {
        long n = 0;
        *directed = 0;
        for (const bsp::GridPoint& g : b.lightGrid) {
            n += (g.directed[0] | g.directed[1] | g.directed[2] | g.ambient[0] | g.ambient[1] |
                  g.ambient[2]) != 0;
            *directed += g.directed[0] + g.directed[1] + g.directed[2];
        }
        return n;
    };
    long directed = 0;
    EXPECT_EQ(litCells(q3test::compileTestMap("plates", "-fast"), &directed), 469);
    EXPECT_NEAR(double(directed), 10527.0, 10527.0 * 0.01);
    EXPECT_EQ(litCells(q3test::compileTestMap("plates", ""), &directed), 711);
    EXPECT_NEAR(double(directed), 11529.0, 11529.0 * 0.01);
}

} // namespace
