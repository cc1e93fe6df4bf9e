// Phong shading: smoothed vertex normals on a faceted cylinder lit by a sun show no facet steps, follow
// the smooth cylinder's shading, and leave edges sharper than the shade angle alone.
#include <cmath>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>
#include <gtest/gtest.h>

#include "bsp/shader_script.h"
#include "q3light/direct.h"
#include "q3light/lights.h"
#include "q3light/phong.h"
#include "test_bounce_support.h"

namespace {

constexpr float kRadius = 128.0f, kHeight = 128.0f, kSampleSize = 8.0f;
constexpr int kFacets = 16;
constexpr float kSun = 200.0f;
const glm::vec3 kSunDirection = glm::normalize(glm::vec3(1.0f, 0.3f, 0.2f));

// A cylinder of kFacets planar quads around the z axis, each with its facet normal at its vertices (as the
// BSP stage writes them).
q3test::SyntheticScene cylinder() {
    q3test::SyntheticScene s;
    for (int k = 0; k < kFacets; ++k) {
        const float a0 = 2.0f * std::numbers::pi_v<float> * float(k) / kFacets;
        const float a1 = 2.0f * std::numbers::pi_v<float> * float(k + 1) / kFacets;
        const glm::vec3 p0(kRadius * std::cos(a0), kRadius * std::sin(a0), 0.0f);
        const glm::vec3 p1(kRadius * std::cos(a1), kRadius * std::sin(a1), 0.0f);
        const float mid = 0.5f * (a0 + a1);
        const glm::vec3 normal(std::cos(mid), std::sin(mid), 0.0f);
        // Counter-clockwise seen from outside.
        s.addPolygon({p0, p1, p1 + glm::vec3(0, 0, kHeight), p0 + glm::vec3(0, 0, kHeight)}, normal);
    }
    s.finish(kSampleSize);
    return s;
}

// Re-allocates the lightmaps after the normals changed (luxel normals come from the vertex normals).
void reallocate(q3test::SyntheticScene& s) {
    std::vector<q3l::LightmapRequest> requests;
    for (size_t i = 0; i < s.bsp->surfaces.size(); ++i)
        requests.push_back({int(i), kSampleSize, std::nullopt});
    s.layout = q3l::allocateLightmaps(*s.bsp, requests);
}

q3l::LuxelLight sunlit(const q3test::SyntheticScene& s) {
    q3l::LightSet lights;
    q3l::SunLight sun;
    sun.direction = kSunDirection;
    sun.intensity = kSun;
    lights.suns.push_back(sun);
    const q3l::DirectLighting direct(*s.scene, lights, *s.tracer);
    q3l::LightmapDirectStats stats;
    return q3l::lightLuxels(direct, s.layout, q3l::LuxelSettings{}, stats);
}

struct Shading {
    double seamJump = 0;      // largest difference between the two facets' luxels at a shared seam point
    double maxError = 0;      // largest difference from the smooth cylinder's I cos θ
    double neighbourStep = 0; // largest difference between neighbouring luxels of one facet
    int seamPairs = 0;
};

// Over the lit side (true cosθ > 0.2, away from the top and bottom rims).
Shading measure(const q3test::SyntheticScene& s, const q3l::LuxelLight& light) {
    Shading out;
    struct Sample {
        glm::vec3 position;
        float value;
        int facet;
    };
    std::vector<Sample> seam;
    for (size_t g = 0; g < s.layout.grids.size(); ++g) {
        const q3l::LuxelGrid& grid = s.layout.grids[g];
        auto lit = [&](size_t k) {
            const glm::vec3 p = grid.position[k];
            const glm::vec3 radial = glm::normalize(glm::vec3(p.x, p.y, 0.0f));
            return grid.mapped[k] && glm::dot(radial, kSunDirection) > 0.2f && p.z > 4.0f &&
                   p.z < kHeight - 4.0f;
        };
        for (int j = 0; j < grid.height; ++j)
            for (int i = 0; i < grid.width; ++i) {
                const size_t k = grid.index(i, j);
                if (!lit(k)) continue;
                const glm::vec3 p = grid.position[k];
                const glm::vec3 radial = glm::normalize(glm::vec3(p.x, p.y, 0.0f));
                const double value = light.perGrid[g][k].x;
                out.maxError =
                    std::max(out.maxError, std::abs(value - kSun * glm::dot(radial, kSunDirection)));
                if (i + 1 < grid.width && lit(grid.index(i + 1, j)))
                    out.neighbourStep =
                        std::max(out.neighbourStep,
                                 std::abs(value - double(light.perGrid[g][grid.index(i + 1, j)].x)));
                // On a seam: the point's angle is a multiple of the facet angle.
                const double angle = std::atan2(p.y, p.x) / (2 * std::numbers::pi / kFacets);
                if (std::abs(angle - std::round(angle)) < 1e-3)
                    seam.push_back({p, float(value), grid.surface});
            }
    }
    for (size_t a = 0; a < seam.size(); ++a)
        for (size_t b = a + 1; b < seam.size(); ++b)
            if (seam[a].facet != seam[b].facet && glm::length(seam[a].position - seam[b].position) < 0.05f) {
                out.seamJump = std::max(out.seamJump, double(std::abs(seam[a].value - seam[b].value)));
                ++out.seamPairs;
            }
    return out;
}

TEST(Phong, SmoothedCylinderHasNoFacetSteps) {
    q3test::SyntheticScene flat = cylinder();
    const Shading faceted = measure(flat, sunlit(flat));

    q3test::SyntheticScene smooth = cylinder();
    const int changed = q3l::smoothNormals(*smooth.bsp, *smooth.scene, 60.0f);
    EXPECT_EQ(changed, 4 * kFacets); // every vertex lies on a seam
    reallocate(smooth);
    const Shading phong = measure(smooth, sunlit(smooth));

    ASSERT_GT(faceted.seamPairs, 20);
    ASSERT_GT(phong.seamPairs, 20);
    // Facets: a jump of I (cos θ₁ − cos θ₂) at each seam, up to I sin(22.5°) ≈ 77; shading off by up to
    // I (1 − cos 11.25°) and more.
    EXPECT_GT(faceted.seamJump, 20.0);
    EXPECT_GT(faceted.maxError, 10.0);
    // Smoothed: both sides of a seam share its normal; a luxel on the chord between two seams gets the
    // normalised mix of their normals, which is the cylinder's own radial normal there, so the shading is
    // the smooth cylinder's (to float rounding); and no step between neighbours beyond the smooth gradient
    // I · Δs / R, with luxels up to √2 ss apart along a facet at 45° to its projection axis.
    EXPECT_LT(phong.seamJump, 0.5);
    EXPECT_LT(phong.maxError, 0.01 * kSun);
    EXPECT_LT(phong.neighbourStep, kSun * std::sqrt(2.0f) * kSampleSize / kRadius);
    std::printf("faceted: seam jump %.2f, max error %.2f; smoothed: seam jump %.3f, max error %.3f, largest "
                "neighbour step %.2f (%d seam pairs)\n",
                faceted.seamJump, faceted.maxError, phong.seamJump, phong.maxError, phong.neighbourStep,
                phong.seamPairs);
}

TEST(Phong, ShaderShadeAngleSelectsSurfaces) {
    // q3map_shadeAngle on the shader of facets 0–7 only: their 7 shared seams smooth (28 vertices); the seams
    // to facets 8–15, which are not smoothed, stay hard, and facets 8–15 keep their normals.
    q3test::SyntheticScene s = cylinder();
    bsp::ShaderDef smoothShader;
    smoothShader.name = "textures/synthetic/wall";
    smoothShader.shadeAngle = 45.0f;
    for (size_t i = 0; i < s.scene->materials.size() / 2; ++i)
        s.scene->materials[i].shader = &smoothShader;
    std::vector<glm::vec3> before;
    for (const bsp::DrawVert& v : s.bsp->drawVerts)
        before.emplace_back(v.normal[0], v.normal[1], v.normal[2]);
    EXPECT_EQ(q3l::smoothNormals(*s.bsp, *s.scene, 0.0f), 2 * 2 * (kFacets / 2 - 1));
    auto turn = [&](size_t k) {
        const bsp::DrawVert& v = s.bsp->drawVerts[k];
        const glm::vec3 n(v.normal[0], v.normal[1], v.normal[2]);
        return glm::degrees(std::acos(std::min(1.0f, glm::dot(n, before[k]))));
    };
    for (size_t i = 0; i < s.bsp->surfaces.size(); ++i) {
        const bsp::Surface& surface = s.bsp->surfaces[i];
        for (int k = 0; k < surface.numVerts; ++k) {
            const size_t v = size_t(surface.firstVert + k);
            // Corners 0 and 3 are on the facet's first seam (angle 2πi/16), 1 and 2 on its second.
            const bool firstSeam = k == 0 || k == 3;
            const bool smoothed = i < kFacets / 2 && (firstSeam ? i > 0 : i + 1 < kFacets / 2);
            if (smoothed)
                EXPECT_NEAR(turn(v), 180.0 / kFacets, 1e-2) << "surface " << i << " corner " << k;
            else
                EXPECT_LT(turn(v), 0.05f) << "surface " << i << " corner " << k; // acos near 1 in floats
        }
    }
}

TEST(Phong, EdgesSharperThanTheAngleStayHard) {
    // A cube's 90° edges with a 60° shade angle: nothing changes. With 100°: the corners smooth.
    q3test::SyntheticScene s;
    s.addRectangle({0, 0, 0}, {64, 64, 0}, {0, 0, -1});
    s.addRectangle({0, 0, 64}, {64, 64, 64}, {0, 0, 1});
    s.addRectangle({0, 0, 0}, {0, 64, 64}, {-1, 0, 0});
    s.addRectangle({64, 0, 0}, {64, 64, 64}, {1, 0, 0});
    s.addRectangle({0, 0, 0}, {64, 0, 64}, {0, -1, 0});
    s.addRectangle({0, 64, 0}, {64, 64, 64}, {0, 1, 0});
    s.finish(16.0f);
    EXPECT_EQ(q3l::smoothNormals(*s.bsp, *s.scene, 60.0f), 0);
    EXPECT_EQ(q3l::smoothNormals(*s.bsp, *s.scene, 100.0f), 24); // every corner of the 6 faces
    // A corner's normal is the mean of its three faces', weighted alike (equal areas, equal 90° corners).
    const bsp::DrawVert& v = s.bsp->drawVerts[0];
    const glm::vec3 n(v.normal[0], v.normal[1], v.normal[2]);
    EXPECT_NEAR(std::abs(n.x), 1.0f / std::sqrt(3.0f), 1e-5f);
    EXPECT_NEAR(std::abs(n.y), 1.0f / std::sqrt(3.0f), 1e-5f);
    EXPECT_NEAR(std::abs(n.z), 1.0f / std::sqrt(3.0f), 1e-5f);
}

TEST(Phong, OnlyCoincidentVerticesAreMerged) {
    // Two facets at 20° whose shared edge is split by 0.02 units: not the same vertices, no smoothing; at
    // 0.005 units apart they are.
    for (const float gap : {0.02f, 0.005f}) {
        q3test::SyntheticScene s;
        const float c = std::cos(glm::radians(20.0f)), sn = std::sin(glm::radians(20.0f));
        s.addPolygon({{-64, 0, 0}, {0, 0, 0}, {0, 64, 0}, {-64, 64, 0}}, {0, 0, 1});
        s.addPolygon({{gap, 0, 0}, {gap + 64 * c, 0, 64 * sn}, {gap + 64 * c, 64, 64 * sn}, {gap, 64, 0}},
                     {-sn, 0, c});
        s.finish(16.0f);
        const int changed = q3l::smoothNormals(*s.bsp, *s.scene, 30.0f);
        EXPECT_EQ(changed, gap > q3l::kCoincidentVertexDistance ? 0 : 4) << "gap " << gap;
    }
}

} // namespace

namespace {

// Vertices of `lit` whose normal differs from the unlit input's by more than 1e-4.
int changedNormals(const bsp::Bsp& input, const bsp::Bsp& lit) {
    int changed = 0;
    for (size_t i = 0; i < input.drawVerts.size() && i < lit.drawVerts.size(); ++i)
        for (int k = 0; k < 3; ++k)
            if (std::abs(input.drawVerts[i].normal[k] - lit.drawVerts[i].normal[k]) > 1e-4f) {
                ++changed;
                break;
            }
    return changed;
}

} // namespace

// The command line: -shadeangle A smooths the pointlights room's 90° corners only when A > 90, -shade as
// 179°, and the smoothed normals are what the lit BSP holds. Without them no normal changes.
TEST(Phong, ShadeOptionsSmoothTheMapsNormals) {
    const bsp::Bsp input = bsp::readBsp(q3test::testMapsBase() + "/baseq3/maps/pointlights.bsp");
    EXPECT_EQ(changedNormals(input, q3test::compileTestMap("pointlights", "-fast")), 0);
    EXPECT_EQ(changedNormals(input, q3test::compileTestMap("pointlights", "-fast -shadeangle 60")), 0);
    const int smoothed = changedNormals(input, q3test::compileTestMap("pointlights", "-fast -shadeangle 100"));
    EXPECT_GT(smoothed, 0);
    EXPECT_EQ(changedNormals(input, q3test::compileTestMap("pointlights", "-fast -shade")), smoothed);
}
