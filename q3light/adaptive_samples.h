// -samples N: q3map2's adaptive subsampling at each light's shadow edges (the second pass of its
// IlluminateRawLightmap), run light by light inside the direct pass (DirectLighting::lightPointsByLight).
//
// When one light has reached every sample of a grid, each 2×2 stamp of neighbouring samples (luxels, or
// -super's supersamples) that this light leaves partly lit and partly dark (some sample gets nothing of it,
// another something) and that gets over 4 units in some channel summed over the stamp lies on an edge of
// that light: each of its samples, once per light, takes the mean of itself and four subsamples a quarter
// of the way toward its neighbours (±¼ of the step to the next sample along each axis). A subsample stamp
// that is itself such an edge recurses at half the offset, N − 1 levels in all. A subsample in solid or
// out of the surface's view counts for nothing. The other lights' values stay as the first pass found
// them. -samplessearchboxsize S multiplies the offsets by S. -randomsamples: each sample of an edge stamp
// takes instead the mean of `random` subsamples (q3map2's RandomSubsampleRawLuxel) at q3map2's Gauss-like
// offsets, up to 0.5 · S · 2.74 steps, drawn from a hash of the sample, the light and the subsample (the
// same on every run). docs/lighting.md, "Adaptive samples".
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "q3light/direct.h"
#include "q3light/lightmap_alloc.h"

namespace q3l {

// How a stamp on a light's edge is refined.
struct AdaptiveSettings {
    int levels = 0;         // -samples N: N − 1 levels of subsamples
    float searchBox = 1.0f; // -samplessearchboxsize S (1–4): the offsets × S
    int random = 0;         // -randomsamples: this many random subsamples instead of the levels (0: off)
    bool active() const { return levels > 0 || random > 0; }
};

class AdaptiveSampler {
  public:
    // For grid g's first-pass `samples`: super × super per luxel of `luxels` (indices into the grid), in
    // that order, rows of supersamples first; then as many per luxel of `neighbours`, the raw lightmap's
    // luxels beside the grid that other grids light (grid coordinates from -1 to width / height): their
    // light judges the stamps that reach over the grid's edge, as q3map2's stamps run over the whole raw
    // lightmap (`raw`, whose edges q3map2's steps turn at; nullptr: the grid's), and they are not refined.
    // Subsamples lie in open space that sees one of `lightClusters` (the raw lightmap's,
    // DirectLighting::rawLightmapClusters, as q3map2 places them).
    AdaptiveSampler(const DirectLighting& lighting, const LuxelGrid& g, std::span<const SamplePoint> samples,
                    std::span<const size_t> luxels, std::span<const std::pair<int, int>> neighbours,
                    int super, const AdaptiveSettings& settings, bool receiveShadows,
                    std::vector<int> lightClusters, const RawLightmap* raw);

    // One light's values at the samples (`one` holds only that light), refined at its edges.
    void refine(const LightCandidates& one, std::span<glm::vec3> values, DirectStats& stats);

    uint64_t subsamples() const { return subsamples_; } // subsamples lit so far

  private:
    // The sample at supersample-lattice position (x, y), or −1 (none there, or it found no open space).
    int32_t sampleAt(int x, int y) const;
    // q3map2's step from sample `s` toward its neighbour along one axis of the lattice, for an offset of
    // sign `sign` (SubmapRawLuxel: forward unless at the far end or going back; zero toward a missing
    // neighbour).
    glm::vec3 step(int32_t s, int axis, float sign) const;
    // The four subsamples around `origin` at `bias` steps of sample `root` (its lattice neighbours), each
    // with the root's normal, or no sample (zero normal) where it is not in open space. The step along the
    // second axis is picked by the first offset's sign, as q3map2 picks it.
    void appendStamp(int32_t root, const glm::vec3& origin, float bias, std::vector<SamplePoint>& out) const;
    // appendStamp at the first level's bias around sample `root` itself: the same for every light that
    // refines the sample, so made once (its open-space tests are a walk of the BSP tree per subsample).
    void appendFirstStamp(int32_t root, std::vector<SamplePoint>& out);
    // -randomsamples: the refined samples' values become the means of their random subsamples.
    void refineRandomly(const LightCandidates& one, const std::vector<int32_t>& refined,
                        std::span<glm::vec3> values, DirectStats& stats);

    const DirectLighting& lighting_;
    const LuxelGrid& grid_;
    std::vector<int> lightClusters_;
    std::span<const SamplePoint> samples_;
    AdaptiveSettings settings_;
    bool receiveShadows_;
    int width_, height_;                         // of the supersample lattice, one luxel around the grid
    int super_;                                  // supersamples per luxel along each axis
    int rawX_, rawY_, rawWidth_, rawHeight_;     // the grid's place in the raw lightmap's lattice, luxels
    size_t own_;                                 // samples [0, own_) are the grid's, the rest neighbours
    std::vector<int32_t> sampleAt_;              // lattice position → sample
    std::vector<int32_t> open_;                  // the samples in open space
    std::vector<std::pair<int, int>> latticeOf_; // sample → lattice position
    std::vector<uint32_t> refinedFor_;           // per sample: the number of the last light that refined it
    std::vector<uint8_t> litAt_;           // lattice position → kLit, kDark (the current light), 0: none
    std::vector<int32_t> firstStampOf_;    // per sample: its first stamp in firstStamps_, or −1
    std::vector<SamplePoint> firstStamps_; // four subsamples per stamp made
    uint32_t lightNumber_ = 0;
    uint64_t subsamples_ = 0;
    // litAt_'s values: the current light leaves the sample dark, or lights it.
    static constexpr uint8_t kDark = 1, kLit = 2;
};

} // namespace q3l
