// Bezier patches: evaluation against independent formulas, tessellation shape and winding, arc lengths,
// and the conventions checked against real OpenArena patches.
#include <array>
#include <cmath>
#include <random>
#include <span>
#include <stdexcept>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "q3light/patch.h"
#include "support/test_support.h"

namespace {

using q3l::evaluatePatch;
using q3l::patchArcLengths;
using q3l::tessellatePatch;

bsp::DrawVert vertex(glm::vec3 p, glm::vec3 n = {0, 0, 1}, glm::vec2 st = {0, 0}) {
    bsp::DrawVert v{};
    for (int k = 0; k < 3; ++k) {
        v.xyz[k] = p[k];
        v.normal[k] = n[k];
    }
    v.st[0] = st.x;
    v.st[1] = st.y;
    return v;
}

glm::vec3 position(const bsp::DrawVert& v) {
    return {v.xyz[0], v.xyz[1], v.xyz[2]};
}
glm::vec3 normal(const bsp::DrawVert& v) {
    return {v.normal[0], v.normal[1], v.normal[2]};
}

// Controls on the plane z = 0.5 x + 0.25 y + 3, jittered inside the plane, normals given.
std::vector<bsp::DrawVert> tiltedControls(int width, int height, glm::vec3 controlNormal, unsigned seed) {
    std::mt19937 random(seed);
    std::uniform_real_distribution<float> jitter(-10.0f, 10.0f);
    std::vector<bsp::DrawVert> controls;
    for (int b = 0; b < height; ++b) {
        for (int a = 0; a < width; ++a) {
            const float x = 64.0f * float(a) + jitter(random), y = 48.0f * float(b) + jitter(random);
            controls.push_back(vertex({x, y, 0.5f * x + 0.25f * y + 3.0f}, controlNormal,
                                      {float(a) / float(width - 1), float(b) / float(height - 1)}));
        }
    }
    return controls;
}

const glm::vec3 kTiltedNormal = glm::normalize(glm::vec3(-0.5f, -0.25f, 1.0f));

// A quarter cylinder of radius 100 around the z axis, 3 columns around, `height` rows up (z = 32 per row).
std::vector<bsp::DrawVert> quarterCylinder(int height) {
    const std::array<glm::vec2, 3> arc = {glm::vec2(100, 0), glm::vec2(100, 100), glm::vec2(0, 100)};
    std::vector<bsp::DrawVert> controls;
    for (int b = 0; b < height; ++b)
        for (int a = 0; a < 3; ++a)
            controls.push_back(vertex({arc[a].x, arc[a].y, 32.0f * float(b)},
                                      glm::normalize(glm::vec3(arc[a].x, arc[a].y, 0.0f))));
    return controls;
}

TEST(Patch, CornersAndEvenControlsAreReproducedExactly) {
    const auto controls = tiltedControls(5, 7, kTiltedNormal, 1);
    // Controls at even (column, row) lie on the surface at (column / 2, row / 2).
    for (int b = 0; b < 7; b += 2) {
        for (int a = 0; a < 5; a += 2) {
            const q3l::PatchPoint p = evaluatePatch(controls, 5, 7, 0.5f * float(a), 0.5f * float(b));
            const bsp::DrawVert& c = controls[size_t(b) * 5 + a];
            EXPECT_EQ(p.position, position(c)) << a << "," << b;
            EXPECT_EQ(p.st, glm::vec2(c.st[0], c.st[1]));
        }
    }
}

TEST(Patch, MatchesTheQuadraticBezierFormula) {
    const auto controls = tiltedControls(5, 3, kTiltedNormal, 2);
    // Second subpatch (columns 2..4), local parameters (0.3, 0.8), written out term by term.
    const float s = 0.3f, t = 0.8f;
    const float bs[3] = {(1 - s) * (1 - s), 2 * s * (1 - s), s * s};
    const float bt[3] = {(1 - t) * (1 - t), 2 * t * (1 - t), t * t};
    glm::vec3 expected(0.0f);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            expected += bs[c] * bt[r] * position(controls[size_t(r) * 5 + 2 + c]);
    const q3l::PatchPoint p = evaluatePatch(controls, 5, 3, 1.0f + s, t);
    EXPECT_LT(glm::distance(p.position, expected), 1e-3f);
}

TEST(Patch, FlatPatchStaysOnItsPlaneWithThePlaneNormal) {
    const auto controls = tiltedControls(5, 5, kTiltedNormal, 3);
    for (float u = 0.0f; u <= 2.0f; u += 0.125f) {
        for (float v = 0.0f; v <= 2.0f; v += 0.125f) {
            const q3l::PatchPoint p = evaluatePatch(controls, 5, 5, u, v);
            const float offPlane = p.position.z - (0.5f * p.position.x + 0.25f * p.position.y + 3.0f);
            EXPECT_LT(std::abs(offPlane), 1e-3f) << u << "," << v;
            EXPECT_GT(glm::dot(p.normal, kTiltedNormal), 0.99999f) << u << "," << v;
            // st of the controls is linear in the control index, so it stays linear in (u, v).
            EXPECT_NEAR(p.st.x, u / 2.0f, 1e-5f);
            EXPECT_NEAR(p.st.y, v / 2.0f, 1e-5f);
        }
    }
}

TEST(Patch, NormalFollowsTheControlNormalsFacing) {
    const auto up = tiltedControls(3, 3, kTiltedNormal, 4);
    const auto down = tiltedControls(3, 3, -kTiltedNormal, 4);
    const q3l::PatchPoint a = evaluatePatch(up, 3, 3, 0.4f, 0.6f);
    const q3l::PatchPoint b = evaluatePatch(down, 3, 3, 0.4f, 0.6f);
    EXPECT_EQ(a.position, b.position);
    EXPECT_GT(glm::dot(a.normal, kTiltedNormal), 0.99999f);
    EXPECT_GT(glm::dot(b.normal, -kTiltedNormal), 0.99999f);
}

TEST(Patch, CylinderNormalIsPerpendicularToTheCurveAndOutward) {
    const auto controls = quarterCylinder(3);
    const glm::vec2 p0(100, 0), p1(100, 100), p2(0, 100);
    for (float u = 0.0f; u <= 1.0f; u += 0.1f) {
        const glm::vec2 tangent = 2.0f * (1.0f - u) * (p1 - p0) + 2.0f * u * (p2 - p1);
        const q3l::PatchPoint p = evaluatePatch(controls, 3, 3, u, 0.5f);
        EXPECT_NEAR(glm::length(p.normal), 1.0f, 1e-5f);
        EXPECT_NEAR(p.normal.z, 0.0f, 1e-5f);
        EXPECT_NEAR(glm::dot(glm::vec2(p.normal), glm::normalize(tangent)), 0.0f, 1e-5f) << u;
        EXPECT_GT(glm::dot(glm::vec2(p.normal), glm::vec2(p.position)), 0.0f) << u; // outward
    }
}

TEST(Patch, DegenerateEdgeUsesTheControlNormals) {
    // A cone: row 0 collapsed to the apex, so du = 0 along it.
    std::vector<bsp::DrawVert> controls;
    for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 3; ++a)
            controls.push_back(vertex(b == 0 ? glm::vec3(0, 0, 100) : glm::vec3(50 * a, 50 * b, 0),
                                      glm::normalize(glm::vec3(0.1f * float(a), 0.0f, 1.0f))));
    const q3l::PatchPoint apex = evaluatePatch(controls, 3, 3, 0.5f, 0.0f);
    EXPECT_EQ(apex.position, glm::vec3(0, 0, 100));
    glm::vec3 interpolated =
        0.25f * normal(controls[0]) + 0.5f * normal(controls[1]) + 0.25f * normal(controls[2]);
    EXPECT_GT(glm::dot(apex.normal, glm::normalize(interpolated)), 0.99999f);
    // All normals zero as well: still a unit vector, the tangent plane just inside.
    for (auto& c : controls)
        c.normal[0] = c.normal[1] = c.normal[2] = 0.0f;
    const q3l::PatchPoint bare = evaluatePatch(controls, 3, 3, 0.5f, 0.0f);
    EXPECT_NEAR(glm::length(bare.normal), 1.0f, 1e-5f);
}

TEST(Patch, TessellationGridShapeAndSharedVertices) {
    const auto controls = tiltedControls(5, 3, kTiltedNormal, 5);
    for (int n : {1, 2, 4, 7}) {
        const q3l::PatchMesh mesh = tessellatePatch(controls, 5, 3, n);
        EXPECT_EQ(mesh.columns, 2 * n + 1);
        EXPECT_EQ(mesh.rows, n + 1);
        ASSERT_EQ(mesh.vertices.size(), size_t(mesh.columns) * mesh.rows);
        EXPECT_EQ(mesh.indices.size(), 6u * (mesh.columns - 1) * (mesh.rows - 1));
        std::vector<int> uses(mesh.vertices.size(), 0);
        for (uint32_t i : mesh.indices) {
            ASSERT_LT(i, mesh.vertices.size());
            ++uses[i];
        }
        // Interior vertices of a regular triangulated grid are shared by six triangles.
        for (int r = 1; r + 1 < mesh.rows; ++r)
            for (int c = 1; c + 1 < mesh.columns; ++c)
                EXPECT_EQ(uses[size_t(r) * mesh.columns + c], 6);
        // Subpatch corners are the even controls.
        EXPECT_EQ(mesh.vertices[0].position, position(controls[0]));
        EXPECT_EQ(mesh.vertices[size_t(n)].position, position(controls[2]));
        EXPECT_EQ(mesh.vertices.back().position, position(controls.back()));
    }
}

// Fraction of non-degenerate triangles facing their vertex normals in the BSP's sense:
// dot(cross(p1 - p0, p2 - p0), n) < 0.
double frontFacingFraction(const q3l::PatchMesh& mesh) {
    int front = 0, total = 0;
    for (size_t k = 0; k < mesh.indices.size(); k += 3) {
        const auto& a = mesh.vertices[mesh.indices[k]];
        const auto& b = mesh.vertices[mesh.indices[k + 1]];
        const auto& c = mesh.vertices[mesh.indices[k + 2]];
        const glm::vec3 cross = glm::cross(b.position - a.position, c.position - a.position);
        if (glm::length(cross) < 1e-3f) continue;
        ++total;
        if (glm::dot(cross, a.normal + b.normal + c.normal) < 0.0f) ++front;
    }
    return total ? double(front) / total : 1.0;
}

TEST(Patch, WindingFacesLikeTheNormalsEitherWay) {
    const auto up = tiltedControls(5, 5, kTiltedNormal, 6);
    const auto down = tiltedControls(5, 5, -kTiltedNormal, 6);
    const q3l::PatchMesh a = tessellatePatch(up, 5, 5, 3);
    const q3l::PatchMesh b = tessellatePatch(down, 5, 5, 3);
    EXPECT_EQ(frontFacingFraction(a), 1.0);
    EXPECT_EQ(frontFacingFraction(b), 1.0);
    EXPECT_NE(a.indices, b.indices);
    const q3l::PatchMesh cylinder = tessellatePatch(quarterCylinder(5), 3, 5, 6);
    EXPECT_EQ(frontFacingFraction(cylinder), 1.0);
}

TEST(Patch, ArcLengthsOfFlatAndCurvedPatches) {
    // Evenly spaced straight rows: the lengths are the sides.
    std::vector<bsp::DrawVert> flat;
    for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 5; ++a)
            flat.push_back(vertex({50.0f * a, 50.0f * b, 0.0f}));
    const glm::vec2 sides = patchArcLengths(flat, 5, 3);
    EXPECT_NEAR(sides.x, 200.0f, 1e-2f);
    EXPECT_NEAR(sides.y, 100.0f, 1e-2f);

    // The cylinder's arc: compare with a fine polyline of the closed-form curve.
    const glm::vec2 p0(100, 0), p1(100, 100), p2(0, 100);
    double reference = 0.0;
    glm::vec2 previous = p0;
    for (int k = 1; k <= 10000; ++k) {
        const float t = float(k) / 10000.0f;
        const glm::vec2 q = (1 - t) * (1 - t) * p0 + 2 * t * (1 - t) * p1 + t * t * p2;
        reference += glm::distance(previous, q);
        previous = q;
    }
    const glm::vec2 curved = patchArcLengths(quarterCylinder(5), 3, 5);
    EXPECT_NEAR(curved.x, reference, reference * 1e-3);
    EXPECT_NEAR(curved.y, 4 * 32.0f, 1e-2f);
}

TEST(Patch, RejectsBadShapes) {
    const auto controls = tiltedControls(5, 3, kTiltedNormal, 7);
    EXPECT_THROW(evaluatePatch(controls, 4, 3, 0, 0), std::invalid_argument);
    EXPECT_THROW(evaluatePatch(controls, 1, 15, 0, 0), std::invalid_argument);
    EXPECT_THROW(evaluatePatch(controls, 5, 5, 0, 0), std::invalid_argument); // too few controls
    EXPECT_THROW(tessellatePatch(controls, 5, 3, 0), std::invalid_argument);
    EXPECT_THROW(patchArcLengths(controls, 3, 4), std::invalid_argument);
}

TEST(Patch, RealPatchesFollowTheBspConventions) {
    const auto bytes = q3test::readOpenArena("maps/oacmpdm1.bsp");
    const bsp::Bsp map = bsp::parseBsp(bytes, "oacmpdm1.bsp");
    int patches = 0;
    double frontSum = 0.0;
    for (const bsp::Surface& s : map.surfaces) {
        if (s.surfaceType != bsp::SurfacePatch) continue;
        ++patches;
        const std::span<const bsp::DrawVert> controls(&map.drawVerts[size_t(s.firstVert)],
                                                      size_t(s.numVerts));
        const int w = s.patchWidth, h = s.patchHeight;
        // Corners exact, normals unit length and facing like the mapper's.
        for (int b : {0, h - 1}) {
            for (int a : {0, w - 1}) {
                const auto p = evaluatePatch(controls, w, h, 0.5f * float(a), 0.5f * float(b));
                const bsp::DrawVert& c = controls[size_t(b) * w + a];
                EXPECT_EQ(p.position, position(c));
                EXPECT_NEAR(glm::length(p.normal), 1.0f, 1e-4f);
                if (glm::length(normal(c)) > 0.5f) {
                    EXPECT_GT(glm::dot(p.normal, normal(c)), 0.0f);
                }
            }
        }
        frontSum += frontFacingFraction(tessellatePatch(controls, w, h, 4));
    }
    ASSERT_GT(patches, 100);
    // The planar faces of the same map obey the winding the tessellation writes.
    int planarFront = 0, planarTotal = 0;
    for (const bsp::Surface& s : map.surfaces) {
        if (s.surfaceType != bsp::SurfacePlanar) continue;
        for (int k = 0; k < s.numIndexes; k += 3) {
            const auto& a = map.drawVerts[size_t(s.firstVert + map.drawIndexes[size_t(s.firstIndex + k)])];
            const auto& b =
                map.drawVerts[size_t(s.firstVert + map.drawIndexes[size_t(s.firstIndex + k + 1)])];
            const auto& c =
                map.drawVerts[size_t(s.firstVert + map.drawIndexes[size_t(s.firstIndex + k + 2)])];
            const glm::vec3 cross = glm::cross(position(b) - position(a), position(c) - position(a));
            if (glm::length(cross) < 1e-3f) continue;
            ++planarTotal;
            if (glm::dot(cross, normal(a)) < 0.0f) ++planarFront;
        }
    }
    EXPECT_GT(double(planarFront) / planarTotal, 0.98);
    EXPECT_GT(frontSum / patches, 0.99);
}

} // namespace
