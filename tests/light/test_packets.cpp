// Shadow rays in packets: RayTracer's 16-wide transmission against its single-ray one (opaque and
// filtering occluders), and DirectLighting's batched, light-by-light evaluation (lightPoints,
// lightArrivals) against the point-by-point one on a real map.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "q3light/direct.h"
#include "q3light/lightgrid.h"
#include "q3light/lights.h"
#include "q3light/trace_embree.h"
#include "support/test_support.h"
#include "test_bounce_support.h"

namespace {

// Appends the quad [lo, hi] (flat in z at lo.z) to `mesh` as two triangles of `surface`, with texture
// coordinates 0..repeat across it.
void addQuad(q3l::OccluderMesh& mesh, glm::vec3 lo, glm::vec3 hi, int surface, float repeat) {
    const uint32_t base = uint32_t(mesh.positions.size());
    mesh.positions.insert(mesh.positions.end(),
                          {lo, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z}});
    mesh.st.insert(mesh.st.end(), {{0.0f, 0.0f}, {repeat, 0.0f}, {repeat, repeat}, {0.0f, repeat}});
    mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    mesh.triangleSurface.insert(mesh.triangleSurface.end(), {surface, surface});
}

// Layers of quads over z = 0..300: opaque ones with holes between them, an alphashadow checkerboard
// and a red-green lightfilter, so that rays cross zero, one or several filters and some are blocked.
struct LayeredScene {
    bsp::Bsp bsp;
    q3l::Scene scene;

    LayeredScene() {
        bsp.surfaces.resize(3);
        scene.bsp = &bsp;
        scene.materials.resize(3);
        scene.materials[1].alphaShadow = true;
        scene.materials[1].translucent = true;
        scene.materials[2].lightFilter = true;
        scene.materials[2].translucent = true;
        scene.filterTextureOfSurface = {-1, 0, 1};
        q3l::FilterTexture checker{4, 4, {}}, tint{2, 2, {}};
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 4; ++x)
                checker.rgba.insert(checker.rgba.end(), {255, 255, 255, uint8_t((x + y) % 2 ? 200 : 40)});
        tint.rgba = {255, 64, 64, 255, 64, 255, 64, 255, 64, 64, 255, 255, 255, 255, 64, 255};
        scene.filterTextures = {checker, tint};
        for (int k = 0; k < 4; ++k)
            addQuad(scene.opaque, {-256.0f + 128.0f * k, -256.0f, 60.0f},
                    {-192.0f + 128.0f * k, 256.0f, 60.0f}, 0, 1);
        addQuad(scene.filtered, {-256.0f, -256.0f, 120.0f}, {0.0f, 256.0f, 120.0f}, 1, 8);
        addQuad(scene.filtered, {-256.0f, -128.0f, 180.0f}, {256.0f, 128.0f, 180.0f}, 2, 4);
        addQuad(scene.opaque, {-64.0f, -64.0f, 240.0f}, {64.0f, 64.0f, 240.0f}, 0, 1);
    }
};

TEST(Packets, TransmissionEqualsTheSingleRayOne) {
    LayeredScene layered;
    const q3l::RayTracer tracer(layered.scene);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::vector<q3l::ShadowRay> rays;
    for (int i = 0; i < 2000; ++i) {
        // From below the layers toward a point above them: coherent groups (one target per 16) and
        // random ones alternate.
        const glm::vec3 from(200.0f * u(rng), 200.0f * u(rng), 10.0f);
        const glm::vec3 to = (i / 16) % 2 ? glm::vec3(40.0f * float(i / 16 % 5), 0.0f, 320.0f)
                                          : glm::vec3(300.0f * u(rng), 300.0f * u(rng), 320.0f);
        const float length = glm::length(to - from);
        rays.push_back({from, (to - from) / length, length});
    }
    int blocked = 0, filtered = 0, clear = 0;
    // Full packets, and partial ones (5 and 11 rays) so that the unused lanes are exercised too.
    for (int size : {16, 5, 11}) {
        for (size_t start = 0; start < rays.size(); start += size_t(size)) {
            const int count = int(std::min(rays.size() - start, size_t(size)));
            glm::vec3 packet[16];
            tracer.transmission(&rays[start], count, packet);
            for (int i = 0; i < count; ++i) {
                const q3l::ShadowRay& r = rays[start + size_t(i)];
                const glm::vec3 single = tracer.transmission(r.origin, r.dir, r.distance);
                for (int c = 0; c < 3; ++c)
                    ASSERT_NEAR(packet[i][c], single[c], 1e-5f)
                        << "ray " << start + size_t(i) << " of packets of " << size;
                if (size != 16) continue;
                const float sum = single.x + single.y + single.z;
                if (sum == 0.0f)
                    ++blocked;
                else if (sum < 2.999f)
                    ++filtered;
                else
                    ++clear;
            }
        }
    }
    // The scene must give all three outcomes, or the comparison proves little.
    EXPECT_GT(blocked, 100);
    EXPECT_GT(filtered, 100);
    EXPECT_GT(clear, 20);
    std::printf("2000 rays: %d blocked, %d filtered, %d clear\n", blocked, filtered, clear);
}

// A real area- and point-lit map: the batched luxel evaluation gives what the light at each point alone
// gives, and the grid's arrivals carry the same total light.
TEST(Packets, BatchedLightEqualsPointByPointOnOacmpdm8) {
    q3test::LoadedMap m = q3test::loadShippedOacmpMap("oacmpdm8", "packets", {"-fast"});
    const q3l::DirectLighting lighting(*m.scene, m.lights, *m.tracer);
    ASSERT_GT(m.lights.points.size(), 10u);
    ASSERT_GT(m.lights.areas.size(), 10u);

    // Packets and single rays may disagree on degenerate rays only (axis-parallel rays through the
    // T-junction cracks between BSP faces: trace_embree.cpp), a handful in millions: so almost every
    // luxel must agree to float precision, and the few others by little on the mean.
    size_t compared = 0, lit = 0, differing = 0, arrivalsCompared = 0, arrivalsDiffering = 0;
    double sumDifference = 0.0;
    auto agree = [](const glm::vec3& a, const glm::vec3& b) {
        for (int c = 0; c < 3; ++c)
            if (std::abs(a[c] - b[c]) > 1e-4f * std::max(1.0f, std::abs(b[c]))) return false;
        return true;
    };
    for (size_t gi = 0; gi < m.layout.grids.size(); gi += 7) {
        const q3l::LuxelGrid& g = m.layout.grids[gi];
        q3l::DirectStats stats;
        const q3l::LightCandidates candidates = lighting.candidatesForGrid(m.layout, g, stats);
        std::vector<q3l::SamplePoint> points;
        for (size_t k = 0; k < g.position.size(); ++k)
            if (g.mapped[k])
                points.push_back(
                    {q3l::liftSamplePoint(*m.scene, g.samplePosition[k], g.normal[k]), g.normal[k]});
        std::vector<glm::vec3> batched(points.size());
        lighting.lightPoints(points, candidates, true, batched, stats);
        std::vector<glm::vec3> positions;
        for (size_t k = 0; k < points.size(); ++k) {
            positions.push_back(points[k].position);
            const glm::vec3 alone =
                lighting.lightAt(points[k].position, points[k].normal, candidates, true, stats);
            if (!agree(batched[k], alone)) ++differing;
            sumDifference += std::abs(double(batched[k].x) - double(alone.x));
            ++compared;
            if (alone.x + alone.y + alone.z > 1.0f) ++lit;
        }
        // Arrivals: their per-point sum over lights equals the sum of forEachLight's visits.
        const auto arrivals = lighting.lightArrivals(positions, candidates, stats);
        std::vector<glm::vec3> total(positions.size(), glm::vec3(0.0f));
        for (const auto& a : arrivals)
            total[a.point] += a.color;
        for (size_t k = 0; k < positions.size(); k += 5) {
            glm::vec3 visited(0.0f);
            lighting.forEachLight(positions[k], candidates, stats,
                                  [&](const glm::vec3&, const glm::vec3& color) { visited += color; });
            if (!agree(total[k], visited)) ++arrivalsDiffering;
            ++arrivalsCompared;
        }
    }
    std::printf(
        "%zu luxels compared (%zu lit), %zu differ, mean |difference| %.2e; %zu grid points, %zu differ\n",
        compared, lit, differing, sumDifference / double(compared), arrivalsCompared, arrivalsDiffering);
    EXPECT_GT(compared, 5000u);
    EXPECT_GT(lit, compared / 4);
    EXPECT_LE(differing, compared / 1000);
    EXPECT_LT(sumDifference / double(compared), 0.01);
    EXPECT_LE(arrivalsDiffering, arrivalsCompared / 1000);
}

} // namespace

namespace {

// The light grid of a real map, computed slice by slice in packets: a cell whose corner stands in open
// space (SampleSpace) gets the light its corner gets from each light (one point at a time),
// split into directed and ambient parts; a cell for which no open point is found stays black, so that
// the engine, which skips all-black cells, ignores it.
TEST(Packets, GridCellsInOpenSpaceAreLitAndClosedCellsAreBlack) {
    q3test::LoadedMap m = q3test::loadShippedOacmpMap("oacmpdm5", "packets_grid", {"-fast"});
    const q3l::DirectLighting lighting(*m.scene, m.lights, *m.tracer);
    const q3l::GridDimensions dims =
        q3l::gridDimensions(m.scene->worldMins, m.scene->worldMaxs, glm::vec3(64, 64, 128));
    q3l::DirectStats stats;
    const std::vector<q3l::GridCellLight> cells = q3l::computeLightGrid(lighting, dims, stats);
    ASSERT_EQ(cells.size(), dims.total());
    const q3l::SampleSpace space(*m.bsp);
    size_t closed = 0, nudged = 0, open = 0, openLit = 0, checked = 0;
    for (int z = 0; z < dims.counts[2]; ++z)
        for (int y = 0; y < dims.counts[1]; ++y)
            for (int x = 0; x < dims.counts[0]; ++x) {
                const glm::vec3 p = dims.origin + glm::vec3(float(x), float(y), float(z)) * dims.size;
                const q3l::GridCellLight& cell = cells[(size_t(z) * dims.counts[1] + y) * dims.counts[0] + x];
                const float total = cell.ambient.x + cell.ambient.y + cell.ambient.z + cell.directed.x +
                                    cell.directed.y + cell.directed.z;
                if (!cell.open) {
                    ++closed;
                    EXPECT_EQ(total, 0.0f) << "closed cell at " << p.x << " " << p.y << " " << p.z;
                    continue;
                }
                ++open;
                if (total > 0.0f) ++openLit;
                if (space.openCluster(p, 0.0f) < 0) {
                    ++nudged;
                    continue;
                }
                // Every 23rd open cell whose point was not nudged: its total against the point's alone.
                if (open % 23 != 0) continue;
                // One point at a time, shadow rays starting as the grid's do (half a cell out, through no
                // solid).
                glm::vec3 arriving(0.0f);
                const q3l::DirectLighting::ShadowStart start{
                    64.0f,
                    [&](size_t, const glm::vec3& a, const glm::vec3& b) { return space.segmentOpen(a, b); }};
                // oacmpdm5 has point lights only: those that give 1 or less do not count (lightgrid.h).
                for (const auto& a :
                     lighting.lightArrivals(std::span(&p, 1), lighting.allLights(), stats, &start))
                    if (std::max({a.color.x, a.color.y, a.color.z}) > 1.0f) arriving += a.color;
                const float want = arriving.x + arriving.y + arriving.z;
                // Directed light counts whole, the rest a quarter (lightgrid.h): the total lies between a
                // quarter and all of what arrives.
                EXPECT_GE(total, 0.25f * want - 1e-3f);
                EXPECT_LE(total, want + 1e-3f);
                ++checked;
            }
    std::printf("grid %zu cells: %zu closed, %zu open (%zu nudged, %zu lit), %zu checked alone\n",
                cells.size(), closed, open, nudged, openLit, checked);
    // The shipped oacmpdm5 (58 410 cells): q3map2 2.5.17n closes 4 428 of them on the BSP its own BSP stage
    // makes from the source; most of the rest lie beyond the hull or in the solid structure.
    EXPECT_NEAR(double(closed), 4428.0, 4428.0 * 0.05);
    EXPECT_GT(nudged, 1000u);
    EXPECT_GT(openLit, open / 2);
    EXPECT_GT(checked, 50u);
}

} // namespace

namespace {

// The sun rays' two savings on oacmpdm8's sky dome (197 suns): the PVS (clusters that see no sky surface
// trace no sun rays) changes nothing, and the lattice (skyLattice: half the luxels in each direction take
// their lattice neighbours' visibility where those agree) changes the sky light little, on the mean and
// per luxel, for a third of the rays.
TEST(Packets, SunRaysSkipWhatTheyCanOnOacmpdm8) {
    const std::filesystem::path dir = q3test::tempDir("packets_sky");
    const std::string bspPath = (dir / "oacmpdm8.bsp").string();
    {
        bsp::Bsp unlit = bsp::parseBsp(q3test::readOpenArena("maps/oacmpdm8.bsp"), "oacmpdm8");
        q3test::makeUnlit(unlit);
        bsp::writeBspAtomic(unlit, bspPath);
        const std::vector<uint8_t> map = q3test::readOpenArena("sources/maps/oacmpdm8.map");
        std::ofstream((dir / "oacmpdm8.map").string(), std::ios::binary)
            .write(reinterpret_cast<const char*>(map.data()), std::streamsize(map.size()));
    }
    q3test::LoadedMap m = q3test::loadOpenArenaMap(bspPath, {"-fast"});
    ASSERT_EQ(m.lights.suns.size(), 197u);
    m.lights.points.clear();
    m.lights.areas.clear();
    const q3l::DirectLighting lighting(*m.scene, m.lights, *m.tracer);
    bsp::Bsp withoutVis = *m.bsp;
    withoutVis.visibility = {};
    q3l::Scene sceneWithoutVis = *m.scene;
    sceneWithoutVis.bsp = &withoutVis;
    const q3l::DirectLighting everywhere(sceneWithoutVis, m.lights, *m.tracer);

    size_t compared = 0, off = 0, rays = 0, latticeRays = 0, pvsDiffer = 0;
    double sum = 0, sumDifference = 0;
    for (size_t gi = 0; gi < m.layout.grids.size(); gi += 3) {
        const q3l::LuxelGrid& g = m.layout.grids[gi];
        std::vector<size_t> luxels;
        std::vector<q3l::SamplePoint> points;
        for (size_t k = 0; k < g.position.size(); ++k)
            if (g.mapped[k]) {
                luxels.push_back(k);
                points.push_back(
                    {q3l::liftSamplePoint(*m.scene, g.samplePosition[k], g.normal[k]), g.normal[k]});
            }
        const auto parents = q3l::skyLattice(g, luxels, 1, points);
        std::vector<glm::vec3> full(points.size()), lattice(points.size()), noVis(points.size());
        q3l::DirectStats fullStats, latticeStats, noVisStats;
        const q3l::LightCandidates all = lighting.allLights();
        lighting.lightPoints(points, all, true, full, fullStats);
        lighting.lightPoints(points, all, true, lattice, latticeStats, parents);
        everywhere.lightPoints(points, all, true, noVis, noVisStats);
        rays += fullStats.shadowRays;
        latticeRays += latticeStats.shadowRays;
        for (size_t k = 0; k < points.size(); ++k) {
            pvsDiffer += full[k] != noVis[k];
            const float d = std::abs(lattice[k].x - full[k].x);
            off += d > 2.0f;
            sum += full[k].x;
            sumDifference += lattice[k].x - full[k].x;
            ++compared;
        }
    }
    std::printf("%zu luxels: lattice %zu of %zu rays, mean difference %+.3f (of %.1f), %zu off by > 2\n",
                compared, latticeRays, rays, sumDifference / double(compared), sum / double(compared), off);
    EXPECT_GT(compared, 10000u);
    EXPECT_EQ(pvsDiffer, 0u);
    EXPECT_LT(latticeRays, rays / 2);
    EXPECT_LT(std::abs(sumDifference) / double(compared), 0.05);
    EXPECT_LE(off, compared / 200);
}

} // namespace

namespace {

// q3map2 ignores what a luxel's shadow ray meets within 1.5 units of its start (its inhibit radius): a
// thin plate 1.2 units above a sample does not shadow it; 2 units above it does.
TEST(Packets, ShadowRaysIgnoreTheFirstUnitAndAHalf) {
    q3test::SyntheticScene synthetic;
    synthetic.addRectangle({-64, -64, 10}, {64, 64, 10}, {0, 0, -1}); // a plate, open to both sides
    synthetic.finish();
    q3l::LightSet lights;
    lights.pointCutoff = 0.0f;
    q3l::PointLight light;
    light.origin = {0, 0, 200};
    light.photons = 300.0f * 7500.0f;
    light.envelope = 1e9f;
    lights.points.push_back(light);
    const q3l::DirectLighting direct(*synthetic.scene, lights, *synthetic.tracer);
    const std::vector<q3l::SamplePoint> points = {{{0, 0, 8.8f}, {0, 0, 1}}, {{0, 0, 8.0f}, {0, 0, 1}}};
    std::vector<glm::vec3> out(points.size());
    q3l::DirectStats stats;
    direct.lightPoints(points, direct.allLights(), true, out, stats);
    EXPECT_NEAR(out[0].x, 300.0f * 7500.0f / (191.2f * 191.2f), 0.01f);
    EXPECT_EQ(out[1].x, 0.0f);
}

} // namespace
