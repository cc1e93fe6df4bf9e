// compareLighting on a real map (oacmpdm5) against itself, a re-packed copy, and copies with known changes;
// plus the figures, the sampler and the grid direction decode on small synthetic inputs.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bsp/error.h"
#include "q3light/diff/diff_stats.h"
#include "q3light/diff/fingerprint.h"
#include "q3light/diff/geometry_check.h"
#include "q3light/diff/lighting_diff.h"
#include "q3light/diff/luxel_noise.h"
#include "q3light/diff/surface_mesh.h"
#include "tests/support/test_support.h"

namespace {

using q3l::diff::compareLighting;
using q3l::diff::DiffReport;
using q3l::diff::SurfaceDiff;

const bsp::Bsp& oacmpdm5() {
    static const bsp::Bsp map = [] {
        const std::vector<uint8_t> bytes = q3test::readOpenArena("maps/oacmpdm5.bsp");
        return bsp::parseBsp(bytes, "oacmpdm5.bsp");
    }();
    return map;
}

const SurfaceDiff* findSurface(const DiffReport& report, int surface) {
    for (const SurfaceDiff& entry : report.surfaces)
        if (entry.surface == surface) return &entry;
    return nullptr;
}

size_t luxelOffset(int page, int x, int y, int channel) {
    return size_t(page) * bsp::kLightmapBytes + (size_t(y) * bsp::kLightmapSize + size_t(x)) * 3 +
           size_t(channel);
}
uint8_t& luxel(bsp::Bsp& map, int page, int x, int y, int channel) {
    return map.lightmaps[luxelOffset(page, x, y, channel)];
}
uint8_t luxel(const bsp::Bsp& map, int page, int x, int y, int channel) {
    return map.lightmaps[luxelOffset(page, x, y, channel)];
}

// The texels a lightmapped surface owns: q3map2 leaves lightmapX/Y/Width/Height zero and puts the outer
// vertices on texel centres, so it is the box of texel centres its vertices' coordinates span.
struct TexelBox {
    int page = -1, x0 = 0, y0 = 0, x1 = -1, y1 = -1; // inclusive
    bool overlaps(const TexelBox& o) const {
        return page == o.page && x0 <= o.x1 && o.x0 <= x1 && y0 <= o.y1 && o.y0 <= y1;
    }
};

TexelBox texelBox(const bsp::Bsp& map, int index) {
    const bsp::Surface& s = map.surfaces[size_t(index)];
    float lowX = 1e9f, lowY = 1e9f, highX = -1e9f, highY = -1e9f;
    for (int k = 0; k < s.numVerts; ++k) {
        const float* lightmap = map.drawVerts[size_t(s.firstVert + k)].lightmap;
        lowX = std::min(lowX, lightmap[0] * 128.0f - 0.5f);
        highX = std::max(highX, lightmap[0] * 128.0f - 0.5f);
        lowY = std::min(lowY, lightmap[1] * 128.0f - 0.5f);
        highY = std::max(highY, lightmap[1] * 128.0f - 0.5f);
    }
    return {s.lightmapNum, int(std::floor(lowX + 0.01f)), int(std::floor(lowY + 0.01f)),
            int(std::ceil(highX - 0.01f)), int(std::ceil(highY - 0.01f))};
}

// The largest lightmapped surface of `type` whose texels no other surface shares, at most `maxSide` texels
// wide and high, and whose luxels all stay at or below `maxLuxel`; -1 when there is none.
int isolatedSurface(const bsp::Bsp& map, int type, int maxLuxel = 255, int maxSide = 64) {
    std::vector<TexelBox> boxes(map.surfaces.size());
    for (size_t i = 0; i < map.surfaces.size(); ++i)
        if (map.surfaces[i].lightmapNum >= 0 && map.surfaces[i].surfaceType != bsp::SurfaceFlare)
            boxes[i] = texelBox(map, int(i));
    int best = -1;
    int bestArea = 0;
    for (size_t i = 0; i < map.surfaces.size(); ++i) {
        const TexelBox& box = boxes[i];
        const int width = box.x1 - box.x0 + 1, height = box.y1 - box.y0 + 1;
        if (map.surfaces[i].surfaceType != type || box.page < 0 || width < 3 || height < 3 ||
            width > maxSide || height > maxSide || width * height <= bestArea)
            continue;
        bool shared = false;
        for (size_t j = 0; j < boxes.size() && !shared; ++j)
            shared = j != i && box.overlaps(boxes[j]);
        if (shared) continue;
        int brightest = 0;
        for (int y = box.y0; y <= box.y1; ++y)
            for (int x = box.x0; x <= box.x1; ++x)
                for (int c = 0; c < 3; ++c)
                    brightest = std::max(brightest, int(luxel(map, box.page, x, y, c)));
        if (brightest > maxLuxel) continue;
        best = int(i);
        bestArea = width * height;
    }
    return best;
}

// Moves surface `index`'s texels, with a one-texel margin, to a new page filled white (so any bleeding from
// further out would show) so that its box starts at texel (x, y), and rewrites its vertices' lightmap
// coordinates to match.
void moveToNewPage(bsp::Bsp& map, int index, int x, int y) {
    const TexelBox box = texelBox(map, index);
    ASSERT_GE(x, 1);
    ASSERT_GE(y, 1);
    ASSERT_LE(x + box.x1 - box.x0 + 1, bsp::kLightmapSize - 1);
    ASSERT_LE(y + box.y1 - box.y0 + 1, bsp::kLightmapSize - 1);
    const int page = map.numLightmaps();
    map.lightmaps.resize(map.lightmaps.size() + bsp::kLightmapBytes, 255);
    for (int row = -1; row <= box.y1 - box.y0 + 1; ++row) {
        for (int column = -1; column <= box.x1 - box.x0 + 1; ++column) {
            const int fromX = box.x0 + column, fromY = box.y0 + row;
            if (fromX < 0 || fromY < 0 || fromX >= bsp::kLightmapSize || fromY >= bsp::kLightmapSize)
                continue;
            for (int c = 0; c < 3; ++c)
                luxel(map, page, x + column, y + row, c) = luxel(map, box.page, fromX, fromY, c);
        }
    }
    bsp::Surface& s = map.surfaces[size_t(index)];
    const float du = float(x - box.x0) / float(bsp::kLightmapSize);
    const float dv = float(y - box.y0) / float(bsp::kLightmapSize);
    for (int k = 0; k < s.numVerts; ++k) {
        bsp::DrawVert& vert = map.drawVerts[size_t(s.firstVert + k)];
        vert.lightmap[0] += du;
        vert.lightmap[1] += dv;
    }
    s.lightmapNum = page;
}

// Reverses the order of the lightmap pages, renumbering every surface.
void reversePages(bsp::Bsp& map) {
    const int pages = map.numLightmaps();
    std::vector<uint8_t> reversed(map.lightmaps.size());
    for (int p = 0; p < pages; ++p)
        std::memcpy(&reversed[size_t(pages - 1 - p) * bsp::kLightmapBytes],
                    &map.lightmaps[size_t(p) * bsp::kLightmapBytes], bsp::kLightmapBytes);
    map.lightmaps = std::move(reversed);
    for (bsp::Surface& s : map.surfaces)
        if (s.lightmapNum >= 0) s.lightmapNum = pages - 1 - s.lightmapNum;
}

void expectZero(const q3l::diff::DiffFigures& figures, const char* what) {
    SCOPED_TRACE(what);
    EXPECT_GT(figures.samples, 0u);
    EXPECT_EQ(figures.mean, 0.0);
    EXPECT_EQ(figures.rmse, 0.0);
    EXPECT_EQ(figures.maxAbs, 0.0);
    EXPECT_EQ(figures.p99, 0.0);
    EXPECT_EQ(figures.shareOver, 0.0);
    EXPECT_TRUE(std::isinf(figures.psnr));
}

TEST(FigureAccumulator, HandComputedFigures) {
    q3l::diff::FigureAccumulator accumulator(8.0);
    // 99 differences of +1 and one of -20: mean (99 - 20) / 100, mse (99 + 400) / 100.
    for (int i = 0; i < 99; ++i)
        accumulator.add(1.0);
    accumulator.add(-20.0);
    const q3l::diff::DiffFigures figures = accumulator.figures();
    EXPECT_EQ(figures.samples, 100u);
    EXPECT_DOUBLE_EQ(figures.mean, 0.79);
    EXPECT_DOUBLE_EQ(figures.rmse, std::sqrt(4.99));
    EXPECT_NEAR(figures.psnr, 10.0 * std::log10(255.0 * 255.0 / 4.99), 1e-9);
    EXPECT_DOUBLE_EQ(figures.maxAbs, 20.0);
    EXPECT_DOUBLE_EQ(figures.p99, 1.0); // the 99th of 100 sorted magnitudes
    EXPECT_DOUBLE_EQ(figures.shareOver, 0.01);
}

TEST(FigureAccumulator, MergeEqualsAddingEverything) {
    q3l::diff::FigureAccumulator all(2.0), first(2.0), second(2.0);
    for (int i = 0; i < 50; ++i) {
        const double value = std::sin(double(i)) * 5.0;
        all.add(value);
        (i < 20 ? first : second).add(value);
    }
    first.merge(second);
    const auto a = all.figures(), b = first.figures();
    EXPECT_EQ(a.samples, b.samples);
    EXPECT_NEAR(a.mean, b.mean, 1e-12);
    EXPECT_NEAR(a.rmse, b.rmse, 1e-12);
    EXPECT_EQ(a.maxAbs, b.maxAbs);
    EXPECT_EQ(a.p99, b.p99);
    EXPECT_EQ(a.shareOver, b.shareOver);
}

TEST(GridDirection, DecodesLikeTheRenderer) {
    // Byte 0 is the angle from +Z, byte 1 the azimuth, both 256 steps to the full turn.
    const auto direction = [](uint8_t polar, uint8_t azimuth) {
        bsp::GridPoint cell{};
        cell.latLong[0] = polar;
        cell.latLong[1] = azimuth;
        return q3l::diff::gridDirection(cell);
    };
    const auto near = [](glm::dvec3 a, glm::dvec3 b) { return glm::length(a - b) < 1e-9; };
    EXPECT_TRUE(near(direction(0, 77), {0, 0, 1}));
    EXPECT_TRUE(near(direction(128, 0), {0, 0, -1}));
    EXPECT_TRUE(near(direction(64, 0), {1, 0, 0}));
    EXPECT_TRUE(near(direction(64, 64), {0, 1, 0}));
    EXPECT_TRUE(near(direction(64, 128), {-1, 0, 0}));
    const double tilt = 32 * 2 * std::numbers::pi / 256; // 45°
    EXPECT_TRUE(near(direction(32, 192), {0, -std::sin(tilt), std::cos(tilt)}));
}

// A page that is 200 everywhere except a 4×3 luxel block at texel (10, 20) holding a linear ramp, and one
// surface whose four vertices sit on the block's corner texel centres.
bsp::Bsp rampPage() {
    bsp::Bsp map;
    map.lightmaps.assign(bsp::kLightmapBytes, 200);
    for (int y = 20; y < 23; ++y)
        for (int x = 10; x < 14; ++x)
            for (int c = 0; c < 3; ++c)
                luxel(map, 0, x, y, c) = uint8_t(10 * (x - 10) + 40 * (y - 20) + c);
    bsp::Surface surface{};
    surface.surfaceType = bsp::SurfacePlanar;
    surface.lightmapNum = 0;
    surface.numVerts = 4;
    map.surfaces.push_back(surface);
    for (glm::vec2 texel : {glm::vec2(10, 20), glm::vec2(13, 20), glm::vec2(13, 22), glm::vec2(10, 22)}) {
        bsp::DrawVert vert{};
        vert.lightmap[0] = (texel.x + 0.5f) / 128.0f;
        vert.lightmap[1] = (texel.y + 0.5f) / 128.0f;
        map.drawVerts.push_back(vert);
    }
    return map;
}

// A page with two uniform surfaces: a triangle A (100) and, in the corner of A's rectangle that A leaves
// free, a square B (200), as a packer that fills such corners places them.
TEST(LuxelNoise, WithinSurfacesLeavesOutWhatAnotherSurfacePutInARectangle) {
    bsp::Bsp map;
    map.lightmaps.assign(bsp::kLightmapBytes, 0);
    auto addSurface = [&](std::vector<glm::vec2> corners) { // texel coordinates, a fan
        bsp::Surface surface{};
        surface.surfaceType = bsp::SurfacePlanar;
        surface.lightmapNum = 0;
        surface.firstVert = int(map.drawVerts.size());
        surface.numVerts = int(corners.size());
        surface.firstIndex = int(map.drawIndexes.size());
        for (const glm::vec2 c : corners) {
            bsp::DrawVert vert{};
            vert.lightmap[0] = c.x / 128.0f;
            vert.lightmap[1] = c.y / 128.0f;
            map.drawVerts.push_back(vert);
        }
        for (int k = 1; k + 1 < int(corners.size()); ++k)
            for (int v : {0, k, k + 1})
                map.drawIndexes.push_back(v);
        surface.numIndexes = int(map.drawIndexes.size()) - surface.firstIndex;
        map.surfaces.push_back(surface);
    };
    addSurface({{0, 0}, {40, 0}, {0, 40}});
    addSurface({{28, 28}, {38, 28}, {38, 38}, {28, 38}});
    for (int y = 0; y < 40; ++y)
        for (int x = 0; x < 40; ++x)
            for (int c = 0; c < 3; ++c) {
                const bool inA = float(x) + 0.5f + float(y) + 0.5f <= 40.0f;
                const bool inB = x >= 28 && x < 38 && y >= 28 && y < 38;
                luxel(map, 0, x, y, c) = inB ? 200 : inA ? 100 : 0;
            }
    const q3l::diff::LuxelNoise rectangles = q3l::diff::luxelNoise(map);
    const q3l::diff::LuxelNoise within = q3l::diff::luxelNoiseWithinSurfaces(map);
    // A's rectangle takes in B's edges (and its own diagonal); within the surfaces all is uniform.
    EXPECT_GT(rectangles.rms, 10.0);
    EXPECT_GT(within.values, 3u * 500u);
    EXPECT_EQ(within.rms, 0.0);
}

TEST(LightmapSampler, BilinearInsideTheSurfaceTexelsAndClampedAtTheirBorder) {
    const bsp::Bsp map = rampPage();
    const q3l::diff::LuxelRect rect = q3l::diff::luxelRect(map, 0);
    EXPECT_EQ(rect.x, 10);
    EXPECT_EQ(rect.y, 20);
    EXPECT_EQ(rect.width, 4);
    EXPECT_EQ(rect.height, 3);
    const q3l::diff::LightmapSampler sampler(map, 0);
    const auto at = [](float texelX, float texelY) { return glm::vec2(texelX, texelY) / 128.0f; };
    // A texel centre gives the luxel itself.
    EXPECT_FLOAT_EQ(sampler.sample(at(11.5f, 21.5f)).r, 10.0f + 40.0f);
    EXPECT_FLOAT_EQ(sampler.sample(at(11.5f, 21.5f)).b, 52.0f);
    // Between four centres: their mean (the data is linear, so also the linear value).
    EXPECT_FLOAT_EQ(sampler.sample(at(12.0f, 21.0f)).r, 15.0f + 20.0f);
    // Left of the first column and above the first row: clamped to the block, never the 200 outside.
    EXPECT_FLOAT_EQ(sampler.sample(at(10.0f, 20.0f)).r, 0.0f);
    EXPECT_FLOAT_EQ(sampler.sample(at(-5.0f, 500.0f)).r, 80.0f);
    EXPECT_FLOAT_EQ(sampler.sample(at(14.0f, 23.0f)).g, 30.0f + 80.0f + 1.0f);
    EXPECT_FLOAT_EQ(sampler.sample(glm::vec2(std::nanf(""), 21.5f / 128.0f)).r, 40.0f);
}

TEST(LightmapSampler, FallsBackToTheSurfaceFieldsThenThePage) {
    bsp::Bsp map = rampPage();
    for (bsp::DrawVert& vert : map.drawVerts)
        vert.lightmap[0] = std::nanf("");
    map.surfaces[0].lightmapX = 11;
    map.surfaces[0].lightmapY = 21;
    map.surfaces[0].lightmapWidth = 2;
    map.surfaces[0].lightmapHeight = 2;
    q3l::diff::LuxelRect rect = q3l::diff::luxelRect(map, 0);
    EXPECT_EQ(rect.x, 11);
    EXPECT_EQ(rect.width, 2);
    map.surfaces[0].lightmapWidth = 0;
    rect = q3l::diff::luxelRect(map, 0);
    EXPECT_EQ(rect.x, 0);
    EXPECT_EQ(rect.width, bsp::kLightmapSize);
    EXPECT_EQ(rect.height, bsp::kLightmapSize);
}

TEST(SamplePoints, CoverTheTriangleUniformly) {
    q3l::diff::SurfaceMesh mesh;
    for (glm::vec2 corner : {glm::vec2(0, 0), glm::vec2(8, 0), glm::vec2(0, 8)}) {
        q3l::diff::MeshVertex vertex;
        vertex.position = glm::vec3(corner * 16.0f, 0.0f);
        vertex.oldLightmap = vertex.newLightmap = corner / 128.0f;
        mesh.vertices.push_back(vertex);
    }
    mesh.indices = {0, 1, 2};
    int points = 0;
    glm::dvec2 sum(0.0);
    q3l::diff::forEachSamplePoint(mesh, 1.0f, [&](const q3l::diff::MeshVertex& point) {
        ++points;
        sum += glm::dvec2(point.oldLightmap * 128.0f);
        EXPECT_GE(point.oldLightmap.x, 0.0f);
        EXPECT_GE(point.oldLightmap.y, 0.0f);
        EXPECT_LE(point.oldLightmap.x + point.oldLightmap.y, 8.0f / 128.0f + 1e-6f);
    });
    // Longest edge 8·√2 luxels: n = 12, so 3 vertices and 144 cells.
    EXPECT_EQ(points, 3 + 144);
    // The cells' centroids average to the triangle's centroid (8/3, 8/3); the vertices do too.
    EXPECT_NEAR(sum.x / points, 8.0 / 3.0, 1e-4);
    EXPECT_NEAR(sum.y / points, 8.0 / 3.0, 1e-4);
}

TEST(CompareLighting, MapAgainstItselfIsZero) {
    const bsp::Bsp& map = oacmpdm5();
    const DiffReport report = compareLighting(map, map);
    expectZero(report.lightmap, "lightmap");
    expectZero(report.vertex, "vertex");
    expectZero(report.grid.ambient, "grid ambient");
    expectZero(report.grid.directed, "grid directed");
    EXPECT_EQ(report.grid.direction.maxDegrees, 0.0);
    EXPECT_GT(report.grid.direction.cells, 0u);
    EXPECT_TRUE(report.worst.empty());
    EXPECT_TRUE(report.mismatches.empty());
    EXPECT_TRUE(q3l::diff::limitViolations(report, {}).empty());
    // Every lightmapped surface is sampled at least at its vertices, patches densely on the evaluated
    // surface.
    size_t lightmapped = 0;
    for (const bsp::Surface& s : map.surfaces)
        lightmapped += s.lightmapNum >= 0 && s.surfaceType != bsp::SurfaceFlare ? 1 : 0;
    size_t lightmapEntries = 0;
    for (const SurfaceDiff& entry : report.surfaces) {
        if (entry.lighting != q3l::diff::SurfaceLighting::Lightmap) continue;
        ++lightmapEntries;
        if (entry.buriedSamples > 0) continue;
        const bsp::Surface& s = map.surfaces[size_t(entry.surface)];
        EXPECT_GE(entry.figures.samples, 3u * uint64_t(s.numVerts));
        if (s.surfaceType == bsp::SurfacePatch) {
            EXPECT_GT(entry.figures.samples, 3u * uint64_t(s.numVerts));
        }
    }
    // The wholly buried ones are counted, not listed (CompareLighting.BuriedPointsAreLeftOut).
    EXPECT_EQ(lightmapEntries + size_t(report.buriedSurfaces), lightmapped);
}

// oacmpdm5 has floors under detail brushes that the BSP stage did not clip: no player sees them, and q3map2
// keeps no luxels for them. The comparison leaves those points out, and only those.
TEST(CompareLighting, BuriedPointsAreLeftOut) {
    const bsp::Bsp& original = oacmpdm5();
    // Per lightmapped surface: its sample points, and those whose point just in front lies inside an opaque
    // solid brush.
    int whollyBuried = -1, partlyBuried = -1, visible = isolatedSurface(original, bsp::SurfacePlanar);
    ASSERT_GE(visible, 0);
    for (size_t i = 0; i < original.surfaces.size(); ++i) {
        const bsp::Surface& s = original.surfaces[i];
        if (s.lightmapNum < 0 || s.surfaceType != bsp::SurfacePlanar) continue;
        const q3l::diff::SurfaceMesh mesh = q3l::diff::buildSurfaceMesh(original, original, int(i));
        size_t points = 0, buried = 0;
        q3l::diff::forEachSamplePoint(mesh, 1.0f, [&](const q3l::diff::MeshVertex& point) {
            ++points;
            buried += q3l::diff::buriedInSolid(original, point) ? 1 : 0;
        });
        if (buried == points && whollyBuried < 0) whollyBuried = int(i);
        if (buried > 0 && buried < points && partlyBuried < 0) partlyBuried = int(i);
    }
    ASSERT_GE(whollyBuried, 0);
    ASSERT_GE(partlyBuried, 0);
    ASSERT_NE(visible, whollyBuried);

    // Every vertex of a surface pointed at one texel of another page region: its samples all change.
    auto pointAtOneTexel = [](bsp::Bsp& map, int surface, float u, float v) {
        const bsp::Surface& s = map.surfaces[size_t(surface)];
        for (int k = 0; k < s.numVerts; ++k) {
            map.drawVerts[size_t(s.firstVert + k)].lightmap[0] = u;
            map.drawVerts[size_t(s.firstVert + k)].lightmap[1] = v;
        }
    };
    const TexelBox box = texelBox(original, visible);
    const float u = (float(box.x0) + 0.5f) / float(bsp::kLightmapSize);
    const float v = (float(box.y0) + 0.5f) / float(bsp::kLightmapSize);

    bsp::Bsp buriedChanged = original;
    pointAtOneTexel(buriedChanged, whollyBuried, u, v);
    const DiffReport quiet = compareLighting(original, buriedChanged);
    EXPECT_EQ(quiet.lightmap.maxAbs, 0.0);
    EXPECT_EQ(findSurface(quiet, whollyBuried), nullptr);
    EXPECT_GE(quiet.buriedSurfaces, 1);
    const SurfaceDiff* partly = findSurface(quiet, partlyBuried);
    ASSERT_NE(partly, nullptr);
    EXPECT_GT(partly->buriedSamples, 0u);
    EXPECT_GT(partly->figures.samples, 0u);

    // The same change to a surface in the open is found.
    bsp::Bsp visibleChanged = original;
    const int other = whollyBuried; // its texels, wherever they are, differ from the visible surface's
    const TexelBox otherBox = texelBox(original, other);
    pointAtOneTexel(visibleChanged, visible, (float(otherBox.x0) + 0.5f) / float(bsp::kLightmapSize),
                    (float(otherBox.y0) + 0.5f) / float(bsp::kLightmapSize));
    visibleChanged.surfaces[size_t(visible)].lightmapNum = original.surfaces[size_t(other)].lightmapNum;
    const DiffReport loud = compareLighting(original, visibleChanged);
    const SurfaceDiff* found = findSurface(loud, visible);
    ASSERT_NE(found, nullptr);
    EXPECT_GT(found->figures.maxAbs, 0.0);
}

TEST(CompareLighting, RepackedLightmapsCompareEqual) {
    const bsp::Bsp& original = oacmpdm5();
    bsp::Bsp repacked = original;
    reversePages(repacked);
    const int planar = isolatedSurface(original, bsp::SurfacePlanar);
    const int patch = isolatedSurface(original, bsp::SurfacePatch);
    ASSERT_GE(planar, 0);
    ASSERT_GE(patch, 0);
    // Each to a fresh page, near its far corner (or near its first one when the texels already sit there).
    for (int moved : {planar, patch}) {
        const TexelBox box = texelBox(repacked, moved);
        const int farX = bsp::kLightmapSize - 2 - (box.x1 - box.x0 + 1);
        const int farY = bsp::kLightmapSize - 2 - (box.y1 - box.y0 + 1);
        moveToNewPage(repacked, moved, box.x0 == farX ? 1 : farX, box.y0 == farY ? 1 : farY);
    }
    ASSERT_NE(repacked.lightmaps, original.lightmaps);

    const DiffReport report = compareLighting(original, repacked);
    EXPECT_TRUE(report.mismatches.empty());
    EXPECT_EQ(report.newPages, report.oldPages + 2);
    // Surfaces that only changed page are sampled at bit-identical texel positions: exactly zero.
    for (const SurfaceDiff& entry : report.surfaces) {
        if (entry.surface == planar || entry.surface == patch) continue;
        EXPECT_EQ(entry.figures.maxAbs, 0.0) << "surface " << entry.surface;
    }
    // The moved ones are sampled at the same positions relative to their rectangle up to float rounding of
    // the rewritten coordinates and their interpolation: a few ulps at 128 texels, under 1e-4 texel. Even
    // the steepest possible luxel step (255 units per texel) turns that into less than 255 * 1e-4 units.
    const double bound = 255.0 * 1e-4;
    for (int moved : {planar, patch}) {
        const SurfaceDiff* entry = findSurface(report, moved);
        ASSERT_NE(entry, nullptr);
        EXPECT_GT(entry->figures.samples, 0u);
        EXPECT_LE(entry->figures.maxAbs, bound) << "surface " << moved;
    }
    EXPECT_LE(report.lightmap.maxAbs, bound);
    EXPECT_TRUE(q3l::diff::limitViolations(report, {}).empty());
}

TEST(CompareLighting, KnownChangeIsFound) {
    const bsp::Bsp& original = oacmpdm5();
    bsp::Bsp changed = original;
    const int brightened = isolatedSurface(original, bsp::SurfacePlanar, 245);
    ASSERT_GE(brightened, 0);
    const TexelBox box = texelBox(original, brightened);
    for (int y = box.y0; y <= box.y1; ++y)
        for (int x = box.x0; x <= box.x1; ++x)
            for (int c = 0; c < 3; ++c)
                luxel(changed, box.page, x, y, c) += 10;
    // Grid: 5 darker ambient wherever every channel has room for it.
    size_t darkened = 0, lit = 0;
    for (bsp::GridPoint& cell : changed.lightGrid) {
        const bool black = std::all_of(cell.ambient, cell.ambient + 3, [](uint8_t v) { return v == 0; }) &&
                           std::all_of(cell.directed, cell.directed + 3, [](uint8_t v) { return v == 0; });
        lit += black ? 0 : 1;
        if (std::all_of(cell.ambient, cell.ambient + 3, [](uint8_t v) { return v >= 5; })) {
            for (uint8_t& v : cell.ambient)
                v -= 5;
            ++darkened;
        }
    }
    ASSERT_GT(darkened, lit / 2);

    const DiffReport report = compareLighting(original, changed);
    ASSERT_EQ(report.worst.size(), 1u);
    const SurfaceDiff& worst = report.surfaces[report.worst.front()];
    EXPECT_EQ(worst.surface, brightened);
    EXPECT_EQ(worst.shader, original.shaderName(brightened));
    // Bilinear weights sum to one, so every sample is exactly 10 brighter up to float rounding.
    EXPECT_NEAR(worst.figures.mean, 10.0, 1e-3);
    EXPECT_NEAR(worst.figures.rmse, 10.0, 1e-3);
    EXPECT_NEAR(worst.figures.maxAbs, 10.0, 1e-3);
    EXPECT_NEAR(worst.figures.p99, 10.0, 1.0 / 64);
    EXPECT_EQ(worst.figures.shareOver, 1.0);
    EXPECT_GT(report.lightmap.mean, 0.0);
    EXPECT_LT(report.lightmap.mean, 10.0);

    EXPECT_EQ(report.grid.cellsCompared, lit);
    EXPECT_NEAR(report.grid.ambient.mean, -5.0 * double(darkened) / double(lit), 1e-9);
    EXPECT_LT(report.grid.ambient.mean, -2.5);
    EXPECT_EQ(report.grid.ambient.maxAbs, 5.0);
    EXPECT_EQ(report.grid.directed.maxAbs, 0.0);
    EXPECT_EQ(report.grid.direction.maxDegrees, 0.0);

    // 10 > the default threshold 8: the default check fails; an RMSE limit the whole map meets passes.
    EXPECT_FALSE(q3l::diff::limitViolations(report, {}).empty());
    q3l::diff::PassLimits loose;
    loose.maxRmse = 6.0;
    EXPECT_TRUE(q3l::diff::limitViolations(report, loose).empty());
    q3l::diff::PassLimits strict;
    strict.minPsnr = 60.0;
    EXPECT_FALSE(q3l::diff::limitViolations(report, strict).empty());
}

TEST(CompareLighting, VertexColourChangeIsFound) {
    const bsp::Bsp& original = oacmpdm5();
    bsp::Bsp changed = original;
    int vertexLit = -1;
    for (size_t i = 0; i < changed.surfaces.size() && vertexLit < 0; ++i)
        if (changed.surfaces[i].lightmapNum < 0 && changed.surfaces[i].surfaceType != bsp::SurfaceFlare &&
            changed.surfaces[i].numVerts >= 3)
            vertexLit = int(i);
    ASSERT_GE(vertexLit, 0);
    const bsp::Surface& s = changed.surfaces[size_t(vertexLit)];
    for (int k = 0; k < s.numVerts; ++k) {
        uint8_t* colour = changed.drawVerts[size_t(s.firstVert + k)].color;
        colour[1] = colour[1] >= 30 ? uint8_t(colour[1] - 30) : uint8_t(colour[1] + 30); // green only
    }
    const DiffReport report = compareLighting(original, changed);
    ASSERT_EQ(report.worst.size(), 1u);
    const SurfaceDiff& worst = report.surfaces[report.worst.front()];
    EXPECT_EQ(worst.surface, vertexLit);
    EXPECT_EQ(worst.lighting, q3l::diff::SurfaceLighting::Vertex);
    EXPECT_EQ(worst.figures.samples, 3u * uint64_t(s.numVerts));
    EXPECT_DOUBLE_EQ(worst.figures.maxAbs, 30.0);
    EXPECT_DOUBLE_EQ(worst.figures.rmse, std::sqrt(900.0 / 3.0)); // one channel in three off by 30
    expectZero(report.lightmap, "lightmap");
    EXPECT_GT(report.vertex.rmse, 0.0);
}

TEST(CompareLighting, SurfaceLightmappedInOneFileOnlyIsReported) {
    const bsp::Bsp& original = oacmpdm5();
    bsp::Bsp changed = original;
    const int surface = isolatedSurface(original, bsp::SurfacePlanar);
    ASSERT_GE(surface, 0);
    changed.surfaces[size_t(surface)].lightmapNum = bsp::kLightmapByVertex;
    const DiffReport report = compareLighting(original, changed);
    ASSERT_EQ(report.mismatches.size(), 1u);
    EXPECT_EQ(report.mismatches[0].surface, surface);
    EXPECT_EQ(report.mismatches[0].newLightmapNum, bsp::kLightmapByVertex);
    EXPECT_EQ(findSurface(report, surface), nullptr);
    EXPECT_FALSE(q3l::diff::limitViolations(report, {}).empty());
}

TEST(CompareLighting, DifferentGeometryIsRefused) {
    const bsp::Bsp& original = oacmpdm5();
    const int surface = isolatedSurface(original, bsp::SurfacePlanar);
    ASSERT_GE(surface, 0);
    {
        bsp::Bsp moved = original;
        moved.drawVerts[size_t(moved.surfaces[size_t(surface)].firstVert + 1)].xyz[2] += 4.0f;
        try {
            compareLighting(original, moved);
            FAIL() << "no GeometryMismatchError";
        } catch (const q3l::diff::GeometryMismatchError& error) {
            const std::string message = error.what();
            EXPECT_NE(message.find("surface " + std::to_string(surface)), std::string::npos) << message;
            EXPECT_NE(message.find("vertex 1"), std::string::npos) << message;
            EXPECT_NE(message.find("4 units apart"), std::string::npos) << message;
        }
        // Within the tolerance it is the same geometry.
        q3l::diff::DiffOptions lenient;
        lenient.positionTolerance = 5.0f;
        EXPECT_NO_THROW(compareLighting(original, moved, lenient));
    }
    {
        bsp::Bsp removed = original;
        removed.surfaces.erase(removed.surfaces.begin() + surface);
        try {
            compareLighting(original, removed);
            FAIL() << "no GeometryMismatchError";
        } catch (const q3l::diff::GeometryMismatchError& error) {
            const std::string message = error.what();
            EXPECT_NE(message.find("surface count differs"), std::string::npos) << message;
            EXPECT_NE(message.find("surface " + std::to_string(surface)), std::string::npos) << message;
        }
    }
}

TEST(CompareLighting, BrokenRecordsAreFormatErrors) {
    bsp::Bsp broken = oacmpdm5();
    broken.surfaces[3].firstVert = int32_t(broken.drawVerts.size());
    try {
        compareLighting(oacmpdm5(), broken, {.oldName = "a.bsp", .newName = "b.bsp"});
        FAIL() << "no FormatError";
    } catch (const bsp::FormatError& error) {
        EXPECT_EQ(error.file(), "b.bsp");
        EXPECT_NE(std::string(error.what()).find("surface 3"), std::string::npos) << error.what();
    }
}

TEST(CompareLighting, IsDeterministic) {
    const bsp::Bsp& original = oacmpdm5();
    bsp::Bsp changed = original;
    for (size_t i = 0; i < changed.lightmaps.size(); i += 7)
        changed.lightmaps[i] ^= 0x15;
    const DiffReport a = compareLighting(original, changed);
    const DiffReport b = compareLighting(original, changed);
    EXPECT_GT(a.lightmap.rmse, 0.0);
    EXPECT_EQ(a.lightmap.mean, b.lightmap.mean);
    EXPECT_EQ(a.lightmap.rmse, b.lightmap.rmse);
    EXPECT_EQ(a.lightmap.p99, b.lightmap.p99);
    ASSERT_EQ(a.worst, b.worst);
}

} // namespace

namespace {

// A fingerprint recorded before buried points were left out would compare other points: it is refused,
// with what to do, rather than failing later on a sample count.
TEST(Fingerprint, AVersion2FileAsksToBeRecordedAgain) {
    nlohmann::json json = q3l::diff::toJson(q3l::diff::fingerprintOf(oacmpdm5(), "oacmpdm5.bsp", "test"));
    EXPECT_NO_THROW(q3l::diff::fingerprintFromJson(json, "new.json"));
    json["fingerprint"] = 2;
    try {
        q3l::diff::fingerprintFromJson(json, "old.json");
        FAIL() << "a version 2 fingerprint was read";
    } catch (const bsp::FormatError& e) {
        const std::string message = e.what();
        EXPECT_NE(message.find("old.json"), std::string::npos) << message;
        EXPECT_NE(message.find("record it again"), std::string::npos) << message;
    }
}

} // namespace
