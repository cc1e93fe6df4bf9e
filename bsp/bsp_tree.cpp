#include "bsp/bsp_tree.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace bsp {

namespace {

constexpr float kUnbounded = 1e30f;
// A cursor reuses a walk no farther than this (map units), so that the rounding margin of the walk's start
// holds for the points it serves.
constexpr float kFarthestReuse = 64.0f;

float planeDistance(const Plane& p, const glm::vec3& point) {
    return p.normal[0] * point.x + p.normal[1] * point.y + p.normal[2] * point.z - p.dist;
}

} // namespace

int leafContaining(const Bsp& bsp, const glm::vec3& point) {
    if (bsp.nodes.empty()) return bsp.leafs.empty() ? -1 : 0;
    int node = 0;
    for (size_t steps = 0; steps <= bsp.nodes.size(); ++steps) {
        const Node& n = bsp.nodes[size_t(node)];
        const int child = n.children[planeDistance(bsp.planes[size_t(n.planeNum)], point) >= 0.0f ? 0 : 1];
        if (child < 0) return -child - 1;
        node = child;
    }
    return -1;
}

bool insideBrush(const Bsp& bsp, int brush, const glm::vec3& point, float epsilon) {
    if (brush < 0) return false;
    const Brush& b = bsp.brushes[size_t(brush)];
    for (int s = 0; s < b.numSides; ++s)
        if (!(planeDistance(bsp.planes[size_t(bsp.brushSides[size_t(b.firstSide + s)].planeNum)], point) <
              epsilon))
            return false;
    return true;
}

int leafSolidBrush(const Bsp& bsp, int leaf, const glm::vec3& point, BrushKind kind, float epsilon) {
    if (leaf < 0) return -1;
    const Leaf& l = bsp.leafs[size_t(leaf)];
    for (int k = 0; k < l.numLeafBrushes; ++k) {
        const int brush = bsp.leafBrushes[size_t(l.firstLeafBrush + k)];
        const int32_t contents = bsp.shaders[size_t(bsp.brushes[size_t(brush)].shaderNum)].contentFlags;
        if (!(contents & kContentsSolid)) continue;
        if (kind == BrushKind::OpaqueSolid && (contents & kContentsTranslucent)) continue;
        if (insideBrush(bsp, brush, point, epsilon)) return brush;
    }
    return -1;
}

bool insideLeafSolidBrush(const Bsp& bsp, int leaf, const glm::vec3& point, BrushKind kind, float epsilon) {
    return leafSolidBrush(bsp, leaf, point, kind, epsilon) >= 0;
}

bool insideSolidBrush(const Bsp& bsp, const glm::vec3& point, BrushKind kind, float epsilon) {
    return insideLeafSolidBrush(bsp, leafContaining(bsp, point), point, kind, epsilon);
}

LeafReach leafReach(const Bsp& bsp, const glm::vec3& point) {
    if (bsp.nodes.empty()) return {bsp.leafs.empty() ? -1 : 0, bsp.leafs.empty() ? 0.0f : kUnbounded};
    // A plane distance in floats is off by at most a few roundings of |x| + |y| + |z| + |dist| (|normal|
    // is 1): this margin is ten times that, so a point the margin inside lands on the same side.
    const float magnitude = std::abs(point.x) + std::abs(point.y) + std::abs(point.z);
    float nearest = kUnbounded;
    int node = 0;
    for (size_t steps = 0; steps <= bsp.nodes.size(); ++steps) {
        const Node& n = bsp.nodes[size_t(node)];
        const Plane& plane = bsp.planes[size_t(n.planeNum)];
        const float d = planeDistance(plane, point);
        nearest = std::min(nearest, std::abs(d) - 1e-5f * (magnitude + std::abs(plane.dist)) - 1e-3f);
        const int child = n.children[d >= 0.0f ? 0 : 1];
        if (child < 0) return {-child - 1, std::clamp(nearest, 0.0f, kFarthestReuse) / 1.001f};
        node = child;
    }
    return {-1, 0.0f};
}

int LeafCursor::leaf(const glm::vec3& point) {
    const Bsp& bsp = *bsp_;
    if (bsp.nodes.empty()) return bsp.leafs.empty() ? -1 : 0;
    // The last walk's steps while the point falls on the same sides of their planes.
    int step = 0;
    while (step < steps_ && (planeDistance(path_[step].plane, point) >= 0.0f ? 0 : 1) == path_[step].side)
        ++step;
    if (steps_ > 0 && step == steps_ && complete_) return leaf_;
    // Walk on from the first step it leaves (or past the kept ones, or from the root), as leafContaining
    // walks: at most nodes.size() + 1 nodes in all.
    int child = 0;
    if (step < steps_) {
        Step& s = path_[step];
        s.side = 1 - s.side;
        child = s.children[s.side];
        steps_ = step + 1;
        complete_ = true;
    } else if (steps_ > 0) {
        child = path_[steps_ - 1].children[path_[steps_ - 1].side];
    } else {
        complete_ = true;
    }
    for (size_t visited = size_t(steps_); child >= 0; ++visited) {
        if (visited > bsp.nodes.size()) { // a cyclic tree: leafContaining's answer, and nothing kept
            steps_ = 0;
            complete_ = false;
            return leaf_ = -1;
        }
        const Node& n = bsp.nodes[size_t(child)];
        const Plane& plane = bsp.planes[size_t(n.planeNum)];
        const int side = planeDistance(plane, point) >= 0.0f ? 0 : 1;
        if (steps_ < kKeptSteps && complete_)
            path_[steps_++] = {plane, {n.children[0], n.children[1]}, side};
        else
            complete_ = false;
        child = n.children[side];
    }
    return leaf_ = -child - 1;
}

} // namespace bsp
