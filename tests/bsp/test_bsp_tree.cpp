// Point queries on the BSP tree (bsp/bsp_tree.h) against a brute-force test of every world brush, on a
// real map: the tree walk and the leaves' brush lists must find exactly the brushes that enclose a point.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "bsp/bsp_tree.h"
#include "tests/support/test_support.h"

namespace {

// Inside a brush of `kind` by more than 0.01 units, over every brush of the world model.
bool insideAnyWorldBrush(const bsp::Bsp& map, const glm::vec3& p, bsp::BrushKind kind) {
    const bsp::Model& world = map.models[0];
    for (int b = world.firstBrush; b < world.firstBrush + world.numBrushes; ++b) {
        const bsp::Brush& brush = map.brushes[size_t(b)];
        const int32_t contents = map.shaders[size_t(brush.shaderNum)].contentFlags;
        if (!(contents & bsp::kContentsSolid)) continue;
        if (kind == bsp::BrushKind::OpaqueSolid && (contents & bsp::kContentsTranslucent)) continue;
        bool inside = true;
        for (int s = 0; s < brush.numSides && inside; ++s) {
            const bsp::Plane& plane = map.planes[size_t(map.brushSides[size_t(brush.firstSide + s)].planeNum)];
            inside = plane.normal[0] * p.x + plane.normal[1] * p.y + plane.normal[2] * p.z - plane.dist < -0.01f;
        }
        if (inside) return true;
    }
    return false;
}

// `count` points uniform in the world model's box.
std::vector<glm::vec3> pointsInTheWorld(const bsp::Bsp& map, unsigned seed, int count) {
    const bsp::Model& world = map.models[0];
    std::mt19937 random(seed);
    std::uniform_real_distribution<float> x(world.mins[0], world.maxs[0]), y(world.mins[1], world.maxs[1]),
        z(world.mins[2], world.maxs[2]);
    std::vector<glm::vec3> out;
    for (int k = 0; k < count; ++k) {
        const float a = x(random), b = y(random);
        out.emplace_back(a, b, z(random));
    }
    return out;
}

TEST(BspTree, InsideSolidBrushAgreesWithEveryWorldBrush) {
    const bsp::Bsp map = bsp::parseBsp(q3test::readOpenArena("maps/oacmpdm5.bsp"), "oacmpdm5.bsp");
    int inside = 0, outside = 0;
    for (const glm::vec3& p : pointsInTheWorld(map, 7, 20000)) {
        for (const bsp::BrushKind kind : {bsp::BrushKind::Solid, bsp::BrushKind::OpaqueSolid}) {
            const bool expected = insideAnyWorldBrush(map, p, kind);
            ASSERT_EQ(bsp::insideSolidBrush(map, p, kind), expected) << p.x << " " << p.y << " " << p.z;
            if (kind == bsp::BrushKind::Solid) ++(expected ? inside : outside);
        }
    }
    // Both answers occur often enough for the agreement to mean something.
    EXPECT_GT(inside, 1000);
    EXPECT_GT(outside, 1000);
}

TEST(BspTree, ACursorGivesTheWalksAnswersOverRunsOfNearbyPoints) {
    // Runs of points a lift or a patch's probes make: steps of 0.01 to 8 units from a random start, some
    // along an axis (exactly on the planes the BSP stage aligns to the grid), some in any direction.
    const bsp::Bsp map = bsp::parseBsp(q3test::readOpenArena("maps/oacmpdm5.bsp"), "oacmpdm5.bsp");
    std::mt19937 random(23);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    int reused = 0, walked = 0, inside = 0;
    for (const glm::vec3& start : pointsInTheWorld(map, 13, 2000)) {
        bsp::LeafCursor cursor(map);
        glm::vec3 dir(unit(random), unit(random), unit(random));
        if (random() % 3 == 0) dir = glm::vec3(0.0f, 0.0f, 1.0f);
        dir = glm::normalize(dir);
        const float step = std::pow(10.0f, 2.0f * unit(random) - 1.0f) * 0.8f; // 0.008 … 8 units
        glm::vec3 p = start, walkStart = start;
        bsp::LeafReach reach; // of the last walk here: the points a ball of its clearance would serve too
        for (int k = 0; k < 12; ++k, p += dir * step) {
            const int leaf = cursor.leaf(p);
            ASSERT_EQ(leaf, bsp::leafContaining(map, p)) << p.x << " " << p.y << " " << p.z;
            const bool solid = cursor.insideSolidBrush(p);
            ASSERT_EQ(solid, bsp::insideSolidBrush(map, p));
            inside += solid;
            if (k > 0 && glm::distance(p, walkStart) < reach.clearance) {
                ++reused;
            } else {
                ++walked;
                walkStart = p;
                reach = bsp::leafReach(map, p);
                ASSERT_EQ(reach.leaf, leaf);
            }
        }
    }
    // The runs exercise both paths, and points in solid.
    EXPECT_GT(reused, 2000) << walked;
    EXPECT_GT(walked, 2000) << reused;
    EXPECT_GT(inside, 500);
    std::printf("[cursor] %d points served without a walk, %d walked, %d in solid\n", reused, walked, inside);
}

TEST(BspTree, OpenLeafOfAPointHoldsItInItsBox) {
    const bsp::Bsp map = bsp::parseBsp(q3test::readOpenArena("maps/oacmpdm5.bsp"), "oacmpdm5.bsp");
    int open = 0;
    for (const glm::vec3& p : pointsInTheWorld(map, 11, 2000)) {
        const int leaf = bsp::leafContaining(map, p);
        ASSERT_GE(leaf, 0);
        // An open leaf's box holds every point that reaches it (the boxes are whole units, rounded
        // outward; the solid leaves' boxes are not kept to their space).
        const bsp::Leaf& l = map.leafs[size_t(leaf)];
        if (l.cluster < 0) continue;
        ++open;
        for (int axis = 0; axis < 3; ++axis) {
            EXPECT_GE(p[axis], float(l.mins[axis]) - 1.0f);
            EXPECT_LE(p[axis], float(l.maxs[axis]) + 1.0f);
        }
    }
    EXPECT_GT(open, 200);
}

} // namespace

TEST(BspTree, OneCursorGivesTheWalksAnswersOverJumpsAndSteps) {
    // One cursor for every point: jumps across the map (its kept path left near the root) between runs of
    // small steps (left deep down), and points exactly on the grid-aligned planes.
    const bsp::Bsp map = bsp::parseBsp(q3test::readOpenArena("maps/oacmpdm8.bsp"), "oacmpdm8.bsp");
    std::mt19937 random(29);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    bsp::LeafCursor cursor(map);
    int points = 0;
    for (const glm::vec3& start : pointsInTheWorld(map, 31, 3000)) {
        const glm::vec3 dir = glm::normalize(glm::vec3(unit(random), unit(random), unit(random)));
        glm::vec3 p = random() % 4 == 0 ? glm::round(start / 16.0f) * 16.0f : start;
        for (int k = 0; k < 4; ++k, p += dir * 2.0f, ++points) {
            ASSERT_EQ(cursor.leaf(p), bsp::leafContaining(map, p)) << p.x << " " << p.y << " " << p.z;
            ASSERT_EQ(cursor.insideSolidBrush(p), bsp::insideSolidBrush(map, p));
        }
    }
    EXPECT_EQ(points, 12000);
}

TEST(BspTree, APointAUnitInsideABrushIsInSolidByItsLeaf) {
    // What a lift out of solid counts on when it skips the walk for a step still inside the last brush
    // (direct.cpp's liftOutOfSolid): the leaf holding a point a unit or more inside a solid brush lists it.
    for (const char* name : {"maps/oacmpdm5.bsp", "maps/oacmpdm8.bsp", "maps/oacmpctf1.bsp"}) {
        const bsp::Bsp map = bsp::parseBsp(q3test::readOpenArena(name), name);
        int deep = 0;
        for (const glm::vec3& p : pointsInTheWorld(map, 37, 40000)) {
            const int leaf = bsp::leafContaining(map, p);
            const bsp::Model& world = map.models[0];
            for (int b = world.firstBrush; b < world.firstBrush + world.numBrushes; ++b) {
                const int32_t contents = map.shaders[size_t(map.brushes[size_t(b)].shaderNum)].contentFlags;
                if (!(contents & bsp::kContentsSolid) || !bsp::insideBrush(map, b, p, -1.0f)) continue;
                ++deep;
                ASSERT_TRUE(bsp::insideLeafSolidBrush(map, leaf, p)) << name << " " << p.x << " " << p.y;
            }
        }
        EXPECT_GT(deep, 1000) << name;
    }
}
