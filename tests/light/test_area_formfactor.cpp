// The exact form factor of curved area lights (pointToFacingTrianglesFormFactor): the triangles that face
// the point, each clipped to its hemisphere, integrated over the boundary of the unclipped ones. Checked
// against an independent double-precision sum over the triangles one by one, on a half cylinder seen
// from all sides, and against the closed form for a square the receiver's plane cuts.
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "q3light/lights.h"

namespace {

using Triangle = std::array<glm::vec3, 3>;
using glm::dvec3;

// F from p (normal n) to one triangle clipped to n·(x − p) ≥ 0, in double precision with std::atan2.
double referenceTriangle(const dvec3& p, const dvec3& n, const Triangle& t) {
    std::vector<dvec3> clipped;
    for (size_t k = 0; k < 3; ++k) {
        const dvec3 a(t[k]), b(t[(k + 1) % 3]);
        const double da = glm::dot(a - p, n), db = glm::dot(b - p, n);
        if (da >= 0) clipped.push_back(a);
        if ((da >= 0) != (db >= 0)) clipped.push_back(a + (b - a) * (da / (da - db)));
    }
    if (clipped.size() < 3) return 0;
    double sum = 0;
    for (size_t k = 0; k < clipped.size(); ++k) {
        const dvec3 r0 = clipped[k] - p, r1 = clipped[(k + 1) % clipped.size()] - p;
        const dvec3 c = glm::cross(r0, r1);
        const double s = glm::length(c);
        if (s > 0) sum += std::atan2(s, glm::dot(r0, r1)) * glm::dot(n, c) / s;
    }
    return std::abs(sum) / (2 * std::numbers::pi);
}

// Σ over the triangles whose front (the side of cross(v1 − v0, v2 − v0)) faces p.
double referenceFacing(const dvec3& p, const dvec3& n, const std::vector<Triangle>& triangles) {
    double f = 0;
    for (const Triangle& t : triangles) {
        const dvec3 front = glm::cross(dvec3(t[1]) - dvec3(t[0]), dvec3(t[2]) - dvec3(t[0]));
        if (glm::dot(front, p - dvec3(t[0])) > 0) f += referenceTriangle(p, n, t);
    }
    return f;
}

// One emitter made of `triangles`, laid out in a LightSet the way createLights does.
struct OneEmitter {
    q3l::LightSet set;
    q3l::AreaEmitter emitter;

    explicit OneEmitter(const std::vector<Triangle>& triangles) {
        set.emitterTriangles = triangles;
        for (const Triangle& t : triangles) {
            const glm::vec3 n = glm::normalize(glm::cross(t[1] - t[0], t[2] - t[0]));
            set.emitterTrianglePlanes.emplace_back(n, glm::dot(n, t[0]));
        }
        set.emitterTriangleNeighbours = q3l::triangleNeighbours(triangles);
        emitter.firstTriangle = 0;
        emitter.triangleCount = uint32_t(triangles.size());
    }
    float at(const glm::vec3& p, const glm::vec3& n) {
        std::vector<uint8_t> scratch;
        return q3l::pointToFacingTrianglesFormFactor(p, n, set, emitter, scratch);
    }
};

// The upper half of a cylinder along x (radius 64, x in [0, 128]), `around` × `along` quads, each split
// in two, wound so that the front faces outward.
std::vector<Triangle> halfCylinder(int around, int along) {
    auto at = [&](int i, int j) {
        const float x = 128.0f * float(i) / float(along);
        const float theta = std::numbers::pi_v<float> * float(j) / float(around);
        return glm::vec3(x, 64.0f * std::cos(theta), 64.0f * std::sin(theta));
    };
    std::vector<Triangle> out;
    for (int i = 0; i < along; ++i)
        for (int j = 0; j < around; ++j) {
            const glm::vec3 a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
            out.push_back({a, d, c});
            out.push_back({a, c, b});
        }
    return out;
}

TEST(TriangleNeighbours, PairInteriorEdgesSymmetrically) {
    const auto triangles = halfCylinder(8, 2);
    const auto neighbours = q3l::triangleNeighbours(triangles);
    ASSERT_EQ(neighbours.size(), triangles.size());
    int outline = 0;
    for (size_t t = 0; t < triangles.size(); ++t)
        for (size_t k = 0; k < 3; ++k) {
            const int32_t u = neighbours[t][k];
            if (u < 0) {
                ++outline;
                continue;
            }
            // u holds the same edge reversed, and names t back.
            const glm::vec3 a = triangles[t][k], b = triangles[t][(k + 1) % 3];
            bool found = false;
            for (size_t m = 0; m < 3; ++m)
                if (triangles[size_t(u)][m] == b && triangles[size_t(u)][(m + 1) % 3] == a) {
                    found = true;
                    EXPECT_EQ(neighbours[size_t(u)][m], int32_t(t));
                }
            EXPECT_TRUE(found) << "triangle " << t << " edge " << k;
        }
    EXPECT_EQ(outline, 2 * (8 + 2)); // the rim: 8 segments at each end, 2 along each straight side
}

TEST(FacingTrianglesFormFactor, HalfCylinderFromEverySide) {
    OneEmitter cylinder(halfCylinder(8, 3));
    std::mt19937 rng(12345);
    std::uniform_real_distribution<float> coord(-200.0f, 330.0f), unit(-1.0f, 1.0f);
    int facingSome = 0, clipped = 0;
    for (int i = 0; i < 400; ++i) {
        const glm::vec3 p(coord(rng), coord(rng) - 65.0f, coord(rng) - 65.0f);
        glm::vec3 n(unit(rng), unit(rng), unit(rng));
        if (glm::length(n) < 0.1f) continue;
        n = glm::normalize(n);
        const double expected = referenceFacing(dvec3(p), dvec3(n), cylinder.set.emitterTriangles);
        const double got = cylinder.at(p, n);
        EXPECT_NEAR(got, expected, 2e-5 + 1e-4 * expected) << "point " << i;
        facingSome += expected > 0;
        bool cut = false;
        for (const Triangle& t : cylinder.set.emitterTriangles) {
            int front = 0;
            for (const glm::vec3& v : t)
                front += glm::dot(v - p, n) >= 0.0f;
            cut = cut || (front > 0 && front < 3);
        }
        clipped += cut;
    }
    // The random points cover the cases that matter: lit, and cut by the receiver's plane.
    EXPECT_GT(facingSome, 100);
    EXPECT_GT(clipped, 50);
}

TEST(FacingTrianglesFormFactor, BackFacingTrianglesGiveNothing) {
    OneEmitter cylinder(halfCylinder(8, 3));
    // On the axis, inside the half cylinder, looking up at its concave (back) side: nothing.
    EXPECT_EQ(cylinder.at(glm::vec3(64.0f, 0.0f, 10.0f), glm::vec3(0.0f, 0.0f, 1.0f)), 0.0f);
    // Above it, looking down: only the upper triangles face the point, and the sum matches.
    const glm::vec3 p(64.0f, 0.0f, 200.0f), n(0.0f, 0.0f, -1.0f);
    const double expected = referenceFacing(dvec3(p), dvec3(n), cylinder.set.emitterTriangles);
    EXPECT_GT(expected, 0.01);
    EXPECT_NEAR(cylinder.at(p, n), expected, 1e-4 * expected);
}

TEST(FacingTrianglesFormFactor, SquareCutByTheReceiversPlane) {
    // A 128² square at z = 100 facing down, split into 2 × 2 × 2 triangles, seen from the origin: facing
    // it (the closed form), and with the normal +x, whose tangent plane x = 0 cuts it in half.
    std::vector<Triangle> square;
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
            const float x0 = -64.0f + 64.0f * float(i), y0 = -64.0f + 64.0f * float(j);
            const glm::vec3 a(x0, y0, 100.0f), b(x0 + 64.0f, y0, 100.0f), c(x0 + 64.0f, y0 + 64.0f, 100.0f),
                d(x0, y0 + 64.0f, 100.0f);
            square.push_back({a, c, b}); // front: −z
            square.push_back({a, d, c});
        }
    OneEmitter emitter(square);
    // Point to a coaxial parallel square of half-side a at distance h: (2/π)·(X/√(1+X²))·atan(X/√(1+X²))
    // with X = a/h, summed over its four quarter rectangles.
    const double X = 64.0 / 100.0, sx = std::sqrt(1 + X * X);
    const double coaxial = 4 * (X / sx * std::atan(X / sx)) / std::numbers::pi;
    EXPECT_NEAR(emitter.at(glm::vec3(0.0f), glm::vec3(0.0f, 0.0f, 1.0f)), coaxial, 1e-5);
    // Normal +x: only the half x > 0 counts, each direction weighted by its x component.
    const double half = referenceFacing(dvec3(0.0), dvec3(1, 0, 0), square);
    EXPECT_GT(half, 0.0);
    EXPECT_NEAR(emitter.at(glm::vec3(0.0f), glm::vec3(1.0f, 0.0f, 0.0f)), half, 1e-5);
}

} // namespace
