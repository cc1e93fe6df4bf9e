// Point queries on a BSP's node tree and the brushes its leaves list: which leaf holds a point, and whether
// a solid brush encloses it. The light compiler places samples with them; the lighting diff uses them to
// leave out surface points no player can see.
#pragma once

#include <glm/vec3.hpp>

#include "bsp/bsp.h"

namespace bsp {

// Bits of a shader's content flags (the game's surfaceflags.h).
inline constexpr int32_t kContentsSolid = 0x1;
inline constexpr int32_t kContentsTranslucent = 0x20000000; // glass, grates: solid but seen through

// Which brushes a point test counts.
enum class BrushKind {
    Solid,       // solid content
    OpaqueSolid, // solid content and not translucent: what hides what lies inside it
};

// The leaf that holds `point` (a point on a node's plane goes to its front child), or −1 when the BSP has
// no leaves. A map without nodes is its one leaf 0. The walk is bounded, so a cyclic tree cannot hang it.
int leafContaining(const Bsp& bsp, const glm::vec3& point);

// True when `point` lies more than 0.01 units behind every side of one of the brushes of `kind` that leaf
// `leaf` lists (a leaf lists every brush that touches it, so for the leaf holding the point this is
// "inside some such brush"). `epsilon` > 0: within that distance in front of every side counts too
// (q3map2's test of a luxel's sample, LUXEL_EPSILON 0.125).
bool insideLeafSolidBrush(const Bsp& bsp, int leaf, const glm::vec3& point, BrushKind kind = BrushKind::Solid,
                          float epsilon = -0.01f);

// The first brush of `kind` that leaf `leaf` lists and that holds `point` as insideLeafSolidBrush tests it
// (−1: none).
int leafSolidBrush(const Bsp& bsp, int leaf, const glm::vec3& point, BrushKind kind = BrushKind::Solid,
                   float epsilon = -0.01f);
// Whether `point` lies more than 0.01 units behind every side of brush `brush` (false for −1).
bool insideBrush(const Bsp& bsp, int brush, const glm::vec3& point, float epsilon = -0.01f);

// Both at once: inside a brush of `kind` that the leaf holding the point lists.
bool insideSolidBrush(const Bsp& bsp, const glm::vec3& point, BrushKind kind = BrushKind::Solid,
                      float epsilon = -0.01f);

// leafContaining's leaf, and a distance (map units) within which every point takes the same walk: each
// point that close lies on the same side of every plane the walk tested, with room for float rounding.
struct LeafReach {
    int leaf = -1;
    float clearance = 0.0f;
};
LeafReach leafReach(const Bsp& bsp, const glm::vec3& point);

// Point queries over nearby points (the steps of a lift out of solid, probes over a patch, a grid's
// luxels): the cursor keeps the planes of its last walk, and a point follows them while it falls on the
// sides the last one did, then walks on from where it leaves them. The same plane tests in the same order
// as leafContaining's walk, so the answers are leafContaining's and insideSolidBrush's, exactly; what it
// saves is the walk's loads from node to plane to node (a point near the last takes most of its path).
class LeafCursor {
  public:
    explicit LeafCursor(const Bsp& bsp) : bsp_(&bsp) {}
    int leaf(const glm::vec3& point);
    bool insideSolidBrush(const glm::vec3& point, BrushKind kind = BrushKind::Solid) {
        return insideLeafSolidBrush(*bsp_, leaf(point), point, kind);
    }
    // insideSolidBrush's brush: the first the point's leaf lists that holds it (−1: none).
    int solidBrushAt(const glm::vec3& point, BrushKind kind = BrushKind::Solid) {
        return leafSolidBrush(*bsp_, leaf(point), point, kind);
    }
    const Bsp& bsp() const { return *bsp_; }

  private:
    // One node of the last walk: its plane, its children, and the side the walk took (0 front, 1 back).
    struct Step {
        Plane plane;
        int32_t children[2];
        int32_t side;
    };
    // Walks deeper than this keep their first steps only (the OACMP maps' trees are 13 deep on the mean).
    static constexpr int kKeptSteps = 64;
    const Bsp* bsp_;
    Step path_[kKeptSteps];
    int steps_ = 0;        // kept steps of the last walk
    int leaf_ = -1;        // where it ended
    bool complete_ = false; // all its steps are kept (else it goes on from path_[steps_ − 1])
};

} // namespace bsp
