// Point queries on the BSP tree (bsp/bsp_tree.h) against a brute-force test of every world brush, on a
// real map: the tree walk and the leaves' brush lists must find exactly the brushes that enclose a point.
#include <random>
#include <vector>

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
