// Where q3map2's light stage lets a grid cell or a vertex sample light, and where its traces stop in the
// BSP's solid space (light_ydnar.cpp ClusterForPointExt, light_trace.cpp TraceLine_r), read from the BSP.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "bsp/bsp.h"

namespace q3l {

// Where q3map2 lets a grid cell or a vertex sample light (its ClusterForPointExt): points in a PVS cluster
// and not inside an opaque world brush. A cell samples at its corner if that is open (on a brush's face
// counts as inside); else at the first of up to 200 points jittered about it within a box that grows to
// the cell's size (q3map2 draws them at random; here a fixed hash of the cell and the try makes them the
// same on every run) that lies at least 0.125 units inside open space.
class SampleSpace {
  public:
    explicit SampleSpace(const bsp::Bsp& bsp);
    // The point's PVS cluster, or -1 where it is closed: in no cluster, or inside an opaque brush, every
    // side's plane within `epsilon` of it or behind it (epsilon 0: on a face counts as inside; -0.125:
    // only points that far inside do).
    int openCluster(const glm::vec3& point, float epsilon) const;
    // The sample point of cell `cellIndex` whose corner is `corner`, or false when there is none.
    bool samplePoint(size_t cellIndex, const glm::vec3& corner, const glm::vec3& size, glm::vec3& out) const;
    // True when the segment from → to crosses no solid leaf of the BSP (cluster −1): q3map2's traces stop
    // there whatever their inhibit radius. Ends within 0.1 unit of a plane count as on either side.
    bool segmentOpen(const glm::vec3& from, const glm::vec3& to) const;
    // Where the segment from → to first enters a solid leaf, as a distance from `from` in map units (the
    // start of the first part of its walk that lies in one; 0 when `from` does), or a negative value when
    // it crosses none: where q3map2's TraceLine stops before it tests any triangle.
    float solidEntry(const glm::vec3& from, const glm::vec3& to) const;
    // True when the ball of `radius` about `centre` touches no solid leaf: then every segment inside it is
    // open (segmentOpen), so one walk answers for all of a grid cell's shadow rays' first part.
    bool ballOpen(const glm::vec3& centre, float radius) const;
    // Where the walks of the segments inside that ball part: the first node whose plane's band the ball
    // meets (a leaf as −1 − leaf; 0 without a tree), every node above it sending the whole ball one way.
    // segmentOpen(from, to, root) answers as segmentOpen(from, to) for a segment in the ball, without
    // walking the common part again.
    int ballRoot(const glm::vec3& centre, float radius) const;
    bool segmentOpen(const glm::vec3& from, const glm::vec3& to, int root) const;
    // ballOpen(centre, radius) walked from that ball's root (ballRoot), the part above it not walked again.
    bool ballOpen(const glm::vec3& centre, float radius, int root) const;
    // True when every point of the box centre ± half (per axis) is closed (openCluster −1, any epsilon):
    // every leaf the box reaches is solid. False where that cannot be shown (a box in an open leaf, or
    // across too many planes): then a cell's jittered tries must be made one by one.
    bool boxClosed(const glm::vec3& centre, const glm::vec3& half) const;

  private:
    bool boxClosed(const glm::dvec3& centre, const glm::dvec3& half, int node, int& budget) const;
    int leafAt(const glm::dvec3& point, int node) const;
    bool segmentOpen(int node, const glm::dvec3& from, const glm::dvec3& to, int depth) const;
    bool solidEntry(int node, const glm::dvec3& from, const glm::dvec3& to, int depth, glm::dvec3& at) const;
    bool ballOpen(int node, const glm::dvec3& centre, double radius, int depth) const;
    const bsp::Bsp& bsp_;
    std::vector<uint8_t> opaqueBrush_; // world brushes that no side makes translucent
    bool hasClusters_ = false; // without clusters (a BSP not built by the BSP stage) only brushes close
};

} // namespace q3l
