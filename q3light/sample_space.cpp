#include "q3light/sample_space.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "q3light/sampling.h"

namespace q3l {

namespace {

// Content and surface flags whose surfaceparms make a brush translucent to q3map2's light stage (its
// C_TRANSLUCENT: trans, areaportal, origin, trigger, the liquids, the clips, nodrop, clusterportal,
// donotenter, botclip, alphashadow, lightfilter). Such a brush does not close a grid point.
constexpr int32_t kTranslucentContents = 0x20000000 /* trans */ | 0x8000 /* areaportal */ |
                                         0x1000000 /* origin */ | 0x40000000 /* trigger */ | 0x8 | 0x10 |
                                         0x20 /* lava, slime, water */ | 0x10000 | 0x20000 /* clips */ |
                                         int32_t(0x80000000u) /* nodrop */ | 0x100000 /* clusterportal */ |
                                         0x200000 /* donotenter */ | 0x400000 /* botclip */;
constexpr int32_t kTranslucentSurfaces = 0x10000 /* alphashadow */ | 0x8000 /* lightfilter */;

// Points within this distance of a node's plane go down the front side first (q3map2's PointInLeafNum).
constexpr double kPlaneBand = 0.1;
// Nudged points must lie this far inside open space (q3map2's VERTEX_EPSILON, as it uses for them).
constexpr float kNudgedEpsilon = -0.125f;
constexpr int kNudgeTries = 200;
// Nodes a box test may visit before it gives up (a box across many planes is rarely closed).
constexpr int kBoxNodeBudget = 256;

// Signed distance of a point from a plane, in doubles (the float plane widened), map units.
double planeDistance(const bsp::Plane& plane, const glm::dvec3& p) {
    return double(plane.normal[0]) * p.x + double(plane.normal[1]) * p.y + double(plane.normal[2]) * p.z -
           double(plane.dist);
}

} // namespace

SampleSpace::SampleSpace(const bsp::Bsp& bsp) : bsp_(bsp), opaqueBrush_(bsp.brushes.size(), 0) {
    for (const bsp::Leaf& leaf : bsp.leafs)
        if (leaf.cluster >= 0) hasClusters_ = true;
    if (bsp.models.empty()) return;
    const bsp::Model& world = bsp.models[0];
    for (int b = world.firstBrush; b < world.firstBrush + world.numBrushes; ++b) {
        if (b < 0 || size_t(b) >= bsp.brushes.size()) continue;
        const bsp::Brush& brush = bsp.brushes[size_t(b)];
        bool translucent = false;
        for (int s = 0; s < brush.numSides && !translucent; ++s) {
            const int shader = bsp.brushSides[size_t(brush.firstSide + s)].shaderNum;
            if (shader < 0 || size_t(shader) >= bsp.shaders.size()) continue;
            const bsp::Shader& record = bsp.shaders[size_t(shader)];
            translucent =
                (record.contentFlags & kTranslucentContents) || (record.surfaceFlags & kTranslucentSurfaces);
        }
        opaqueBrush_[size_t(b)] = !translucent;
    }
}

int SampleSpace::leafAt(const glm::dvec3& p, int node) const {
    // Bounded walk: a validated tree has indices in range; a cyclic one must not hang.
    for (size_t steps = 0; steps <= bsp_.nodes.size(); ++steps) {
        if (node < 0) return -node - 1;
        const bsp::Node& n = bsp_.nodes[size_t(node)];
        const double d = planeDistance(bsp_.planes[size_t(n.planeNum)], p);
        if (d > kPlaneBand) {
            node = n.children[0];
        } else if (d < -kPlaneBand) {
            node = n.children[1];
        } else {
            // On the plane: the front side's leaf unless it is solid.
            const int front = leafAt(p, n.children[0]);
            if (front >= 0 && bsp_.leafs[size_t(front)].cluster != -1) return front;
            node = n.children[1];
        }
    }
    return -1;
}

int SampleSpace::openCluster(const glm::vec3& point, float epsilon) const {
    const glm::dvec3 p(point);
    const int leafIndex = bsp_.nodes.empty() ? (bsp_.leafs.empty() ? -1 : 0) : leafAt(p, 0);
    if (leafIndex < 0) return -1;
    const bsp::Leaf& leaf = bsp_.leafs[size_t(leafIndex)];
    const int cluster = hasClusters_ ? leaf.cluster : 0;
    if (cluster < 0) return -1;
    for (int k = 0; k < leaf.numLeafBrushes; ++k) {
        const int b = bsp_.leafBrushes[size_t(leaf.firstLeafBrush + k)];
        if (b < 0 || size_t(b) >= opaqueBrush_.size() || !opaqueBrush_[size_t(b)]) continue;
        const bsp::Brush& brush = bsp_.brushes[size_t(b)];
        bool inside = true;
        for (int s = 0; s < brush.numSides && inside; ++s) {
            const bsp::Plane& plane =
                bsp_.planes[size_t(bsp_.brushSides[size_t(brush.firstSide + s)].planeNum)];
            inside = planeDistance(plane, p) <= double(epsilon);
        }
        if (inside) return -1;
    }
    return cluster;
}

bool SampleSpace::boxClosed(const glm::vec3& centre, const glm::vec3& half) const {
    int budget = kBoxNodeBudget;
    return !bsp_.nodes.empty() && boxClosed(glm::dvec3(centre), glm::dvec3(half), 0, budget);
}

bool SampleSpace::boxClosed(const glm::dvec3& centre, const glm::dvec3& half, int node, int& budget) const {
    auto reach = [&](const bsp::Plane& plane) { // the box's extent along the plane's normal
        return std::abs(double(plane.normal[0])) * half.x + std::abs(double(plane.normal[1])) * half.y +
               std::abs(double(plane.normal[2])) * half.z;
    };
    for (size_t steps = 0; steps <= bsp_.nodes.size() && node >= 0; ++steps) {
        if (--budget < 0) return false;
        const bsp::Node& n = bsp_.nodes[size_t(node)];
        const bsp::Plane& plane = bsp_.planes[size_t(n.planeNum)];
        const double d = planeDistance(plane, centre), r = reach(plane);
        if (d - r > kPlaneBand) {
            node = n.children[0];
        } else if (d + r < -kPlaneBand) {
            node = n.children[1];
        } else {
            // The box meets the plane's band: its points go either way (a point in the band to the front's
            // leaf or else the back's), so it is closed when it is closed on both sides.
            if (!boxClosed(centre, half, n.children[0], budget)) return false;
            node = n.children[1];
        }
    }
    if (node >= 0) return false;
    // A solid leaf (the void, a structural brush's inside) closes all of the box there. An open leaf
    // might too, with an opaque brush about the whole box, but the OACMP maps have no such cell.
    return hasClusters_ && bsp_.leafs[size_t(-node - 1)].cluster < 0;
}

bool SampleSpace::samplePoint(size_t cellIndex, const glm::vec3& corner, const glm::vec3& size,
                              glm::vec3& out) const {
    if (openCluster(corner, 0.0f) >= 0) {
        out = corner;
        return true;
    }
    // Every try lies within half the cell of the corner: where that whole box is closed, none can open.
    if (boxClosed(corner, size * 0.5f + 0.01f)) return false;
    // The box of the tries grows from nothing to the whole cell (±size/2) in equal steps.
    for (int n = 1; n <= kNudgeTries; ++n) {
        const float step = float(n) / float(kNudgeTries);
        glm::vec3 p = corner;
        for (int a = 0; a < 3; ++a)
            p[a] += step *
                    (sampling::unitFloatFromKey((uint64_t(cellIndex) * kNudgeTries + uint64_t(n)) * 3 +
                                                uint64_t(a)) -
                     0.5f) *
                    size[a];
        if (openCluster(p, kNudgedEpsilon) >= 0) {
            out = p;
            return true;
        }
    }
    return false;
}

bool SampleSpace::segmentOpen(const glm::vec3& from, const glm::vec3& to) const {
    if (!hasClusters_ || bsp_.nodes.empty()) return true;
    return segmentOpen(0, glm::dvec3(from), glm::dvec3(to), 0);
}

bool SampleSpace::segmentOpen(int node, const glm::dvec3& from, const glm::dvec3& to, int depth) const {
    glm::dvec3 at(0.0);
    return !solidEntry(node, from, to, depth, at);
}

float SampleSpace::solidEntry(const glm::vec3& from, const glm::vec3& to) const {
    if (!hasClusters_ || bsp_.nodes.empty()) return -1.0f;
    glm::dvec3 at(0.0);
    if (!solidEntry(0, glm::dvec3(from), glm::dvec3(to), 0, at)) return -1.0f;
    return float(glm::distance(at, glm::dvec3(from)));
}

bool SampleSpace::solidEntry(int node, const glm::dvec3& from, const glm::dvec3& to, int depth,
                             glm::dvec3& at) const {
    // Near side first, stopping at the first solid leaf. A validated tree is far shallower; a cyclic one
    // must not recurse without end.
    for (; depth < 4096; ++depth) {
        if (node < 0) {
            if (bsp_.leafs[size_t(-node - 1)].cluster != -1) return false;
            at = from;
            return true;
        }
        const bsp::Node& n = bsp_.nodes[size_t(node)];
        const double front = planeDistance(bsp_.planes[size_t(n.planeNum)], from);
        const double back = planeDistance(bsp_.planes[size_t(n.planeNum)], to);
        if (front >= -kPlaneBand && back >= -kPlaneBand) {
            node = n.children[0];
        } else if (front < kPlaneBand && back < kPlaneBand) {
            node = n.children[1];
        } else {
            // Crosses the plane: the near side up to the crossing, then the far side from there.
            const glm::dvec3 mid = from + (to - from) * (front / (front - back));
            const int side = front < 0.0 ? 1 : 0;
            if (solidEntry(n.children[side], from, mid, depth + 1, at)) return true;
            return solidEntry(n.children[1 - side], mid, to, depth + 1, at);
        }
    }
    at = from;
    return true;
}

bool SampleSpace::segmentOpen(const glm::vec3& from, const glm::vec3& to, int root) const {
    if (!hasClusters_ || bsp_.nodes.empty()) return true;
    return segmentOpen(root, glm::dvec3(from), glm::dvec3(to), 0);
}

int SampleSpace::ballRoot(const glm::vec3& centre, float radius) const {
    if (!hasClusters_ || bsp_.nodes.empty()) return 0;
    // ballOpen's tests and margin: a segment with an end at the centre and the other within the radius goes
    // the ball's way at every node above the root (segmentOpen's band tests).
    const glm::dvec3 c(centre);
    const double r = double(radius) + 0.01;
    int node = 0;
    for (int depth = 0; depth < 4096 && node >= 0; ++depth) {
        const bsp::Node& n = bsp_.nodes[size_t(node)];
        const double d = planeDistance(bsp_.planes[size_t(n.planeNum)], c);
        if (d - r >= -kPlaneBand)
            node = n.children[0];
        else if (d + r < -kPlaneBand)
            node = n.children[1];
        else
            return node;
    }
    return node;
}

bool SampleSpace::ballOpen(const glm::vec3& centre, float radius) const {
    return ballOpen(centre, radius, ballRoot(centre, radius));
}

bool SampleSpace::ballOpen(const glm::vec3& centre, float radius, int root) const {
    if (!hasClusters_ || bsp_.nodes.empty()) return true;
    // The margin covers the rounding of the segments' ends (a unit direction times the radius, in floats).
    return ballOpen(root, glm::dvec3(centre), double(radius) + 0.01, 0);
}

bool SampleSpace::ballOpen(int node, const glm::dvec3& centre, double radius, int depth) const {
    // As segmentOpen's walk, for every segment in the ball at once: a side is taken where some segment
    // could go (a segment's ends lie within `radius` of the centre, so their distances from a plane within
    // `radius` of the centre's).
    for (; depth < 4096; ++depth) {
        if (node < 0) return bsp_.leafs[size_t(-node - 1)].cluster != -1;
        const bsp::Node& n = bsp_.nodes[size_t(node)];
        const bsp::Plane& plane = bsp_.planes[size_t(n.planeNum)];
        const double d = glm::dot(glm::dvec3(plane.normal[0], plane.normal[1], plane.normal[2]), centre) -
                         double(plane.dist);
        if (d - radius >= -kPlaneBand) {
            node = n.children[0];
        } else if (d + radius < -kPlaneBand) {
            // Only here does every segment go back: segmentOpen sends one with both ends within the band
            // to the front.
            node = n.children[1];
        } else {
            if (!ballOpen(n.children[0], centre, radius, depth + 1)) return false;
            node = n.children[1];
        }
    }
    return false;
}

} // namespace q3l
