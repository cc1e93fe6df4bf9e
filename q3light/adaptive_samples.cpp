#include "q3light/adaptive_samples.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <glm/gtc/constants.hpp>

#include "q3light/sampling.h"

namespace q3l {

namespace {

// q3map2's offsets of a stamp's four subsamples, in steps (× bias).
constexpr float kStampOffsets[4][2] = {{-1.0f, -1.0f}, {1.0f, -1.0f}, {-1.0f, 1.0f}, {1.0f, 1.0f}};
// The first level's offset: a quarter of the step to the next sample.
constexpr float kFirstBias = 0.25f;
// A stamp gets subsamples only where it gets more than this in some channel, summed (0–255 units).
constexpr float kStampFloor = 4.0f;

bool isSample(const SamplePoint& p) {
    return p.normal != glm::vec3(0.0f);
}

// Whether a light's value lights a sample: q3map2 tests the sum of the channels.
bool lights(const glm::vec3& v) {
    return v.x + v.y + v.z > 0.0f;
}

// Whether the samples of a stamp lie on an edge of the light: partly lit, partly dark, and bright enough.
struct StampTest {
    int mapped = 0, lit = 0;
    glm::vec3 total{0.0f};
    void add(const glm::vec3& v) {
        ++mapped;
        if (lights(v)) ++lit;
        total += v;
    }
    bool onEdge() const {
        return lit != 0 && lit != mapped && std::max({total.x, total.y, total.z}) > kStampFloor;
    }
};

} // namespace

AdaptiveSampler::AdaptiveSampler(const DirectLighting& lighting, const LuxelGrid& g,
                                 std::span<const SamplePoint> samples, std::span<const size_t> luxels,
                                 std::span<const std::pair<int, int>> neighbours, int super,
                                 const AdaptiveSettings& settings, bool receiveShadows,
                                 std::vector<int> lightClusters, const RawLightmap* raw)
    : lighting_(lighting), grid_(g), lightClusters_(std::move(lightClusters)), samples_(samples),
      settings_(settings), receiveShadows_(receiveShadows), width_((g.width + 2) * super),
      height_((g.height + 2) * super), super_(super), rawX_(raw ? g.rawX : 0), rawY_(raw ? g.rawY : 0),
      rawWidth_(raw ? raw->width : g.width), rawHeight_(raw ? raw->height : g.height),
      own_(luxels.size() * size_t(super) * size_t(super)), sampleAt_(size_t(width_) * size_t(height_), -1),
      latticeOf_(samples.size(), {0, 0}), refinedFor_(samples.size(), 0), litAt_(sampleAt_.size(), 0),
      firstStampOf_(samples.size(), -1) {
    const size_t perLuxel = size_t(super) * size_t(super);
    // Luxel (i, j) of the grid (i, j ≥ -1) at lattice (i + 1, j + 1) × super.
    auto place = [&](size_t first, int i, int j) {
        for (int b = 0; b < super; ++b)
            for (int a = 0; a < super; ++a) {
                const size_t s = first + size_t(b * super + a);
                const int x = (i + 1) * super + a, y = (j + 1) * super + b;
                latticeOf_[s] = {x, y};
                if (!isSample(samples[s])) continue;
                sampleAt_[size_t(y) * size_t(width_) + size_t(x)] = int32_t(s);
                open_.push_back(int32_t(s));
            }
    };
    for (size_t k = 0; k < luxels.size(); ++k)
        place(k * perLuxel, int(luxels[k] % size_t(g.width)), int(luxels[k] / size_t(g.width)));
    for (size_t k = 0; k < neighbours.size() && own_ + (k + 1) * perLuxel <= samples.size(); ++k)
        place(own_ + k * perLuxel, neighbours[k].first, neighbours[k].second);
}

int32_t AdaptiveSampler::sampleAt(int x, int y) const {
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return -1;
    return sampleAt_[size_t(y) * size_t(width_) + size_t(x)];
}

glm::vec3 AdaptiveSampler::step(int32_t s, int axis, float sign) const {
    const auto [x, y] = latticeOf_[size_t(s)];
    // q3map2 turns at the raw lightmap's edges (SubmapRawLuxel).
    const int at = (axis == 0 ? x + rawX_ * super_ : y + rawY_ * super_) - super_;
    const int size = (axis == 0 ? rawWidth_ : rawHeight_) * super_;
    const int dx = axis == 0 ? 1 : 0, dy = axis == 0 ? 0 : 1;
    const glm::vec3& here = samples_[size_t(s)].position;
    if ((at < size - 1 && sign >= 0.0f) || (at == 0 && sign <= 0.0f)) {
        const int32_t next = sampleAt(x + dx, y + dy);
        return next >= 0 ? samples_[size_t(next)].position - here : glm::vec3(0.0f);
    }
    const int32_t previous = sampleAt(x - dx, y - dy);
    return previous >= 0 ? here - samples_[size_t(previous)].position : glm::vec3(0.0f);
}

void AdaptiveSampler::appendStamp(int32_t root, const glm::vec3& origin, float bias,
                                  std::vector<SamplePoint>& out) const {
    const SamplePoint& sample = samples_[size_t(root)];
    const std::vector<int>& clusters = lightClusters_;
    for (const auto& offset : kStampOffsets) {
        const glm::vec3 q = origin + step(root, 0, offset[0]) * (bias * offset[0]) +
                            step(root, 1, offset[0]) * (bias * offset[1]);
        const auto open =
            openSamplePoint(lighting_.scene(), clusters, q, sample.normal, 2.0f * kLuxelEpsilon);
        out.push_back(open ? *open : SamplePoint{q, glm::vec3(0.0f), -1});
    }
}

void AdaptiveSampler::appendFirstStamp(int32_t root, std::vector<SamplePoint>& out) {
    int32_t& first = firstStampOf_[size_t(root)];
    if (first < 0) {
        first = int32_t(firstStamps_.size());
        appendStamp(root, samples_[size_t(root)].position, kFirstBias * settings_.searchBox, firstStamps_);
    }
    out.insert(out.end(), firstStamps_.begin() + first, firstStamps_.begin() + first + 4);
}

void AdaptiveSampler::refine(const LightCandidates& one, std::span<glm::vec3> values, DirectStats& stats) {
    ++lightNumber_;
    // A light that leaves every sample lit, or every one dark, has no edge here.
    size_t lit = 0;
    for (int32_t s : open_) {
        const bool on = lights(values[size_t(s)]);
        lit += on;
        const auto [x, y] = latticeOf_[size_t(s)];
        litAt_[size_t(y) * size_t(width_) + size_t(x)] = on ? kLit : kDark;
    }
    if (lit == 0 || lit == open_.size()) return;
    // The samples of the stamps on this light's edges. All stamps are judged by the first pass's values
    // (q3map2 judges each by values its earlier stamps may have refined already). Only a stamp with a lit
    // and a dark sample can be on an edge: the lattice's flags find those without reading the values.
    std::vector<int32_t> refined;
    for (int y = 0; y + 1 < height_; ++y) {
        const uint8_t* row = &litAt_[size_t(y) * size_t(width_)];
        const uint8_t* below = row + width_;
        for (int x = 0; x + 1 < width_; ++x) {
            if ((row[x] | row[x + 1] | below[x] | below[x + 1]) != (kLit | kDark)) continue;
            const int32_t stamp[4] = {sampleAt(x, y), sampleAt(x + 1, y), sampleAt(x, y + 1),
                                      sampleAt(x + 1, y + 1)};
            StampTest test;
            for (int32_t s : stamp)
                if (s >= 0) test.add(values[size_t(s)]);
            if (!test.onEdge()) continue;
            for (int32_t s : stamp)
                if (s >= 0 && size_t(s) < own_ && refinedFor_[size_t(s)] != lightNumber_) {
                    refinedFor_[size_t(s)] = lightNumber_;
                    refined.push_back(s);
                }
        }
    }
    if (refined.empty()) return;
    if (settings_.random > 0) return refineRandomly(one, refined, values, stats);

    // Level by level: each level's subsamples lit in one pass; groups of four share a parent (a refined
    // sample for the first level, a subsample of the level above for the others).
    struct Level {
        std::vector<SamplePoint> points;
        std::vector<int32_t> root;   // per group of four: the refined sample it belongs to
        std::vector<int32_t> parent; // per group: index into the level above's points (−1: the sample)
        std::vector<glm::vec3> light;
    };
    std::vector<Level> levels(1);
    float bias = kFirstBias * settings_.searchBox;
    for (int32_t s : refined) {
        appendFirstStamp(s, levels[0].points);
        levels[0].root.push_back(s);
        levels[0].parent.push_back(-1);
    }
    for (int depth = 0;; ++depth) {
        Level& level = levels.back();
        level.light.assign(level.points.size(), glm::vec3(0.0f));
        lighting_.lightPoints(level.points, one, receiveShadows_, level.light, stats);
        subsamples_ += uint64_t(std::count_if(level.points.begin(), level.points.end(), isSample));
        if (depth + 1 >= settings_.levels) break;
        bias *= 0.5f;
        Level next;
        for (size_t group = 0; group < level.root.size(); ++group) {
            StampTest test;
            for (size_t b = group * 4; b < group * 4 + 4; ++b)
                if (isSample(level.points[b])) test.add(level.light[b]);
            if (!test.onEdge()) continue;
            for (size_t b = group * 4; b < group * 4 + 4; ++b) {
                if (!isSample(level.points[b])) continue;
                appendStamp(level.root[group], level.points[b].position, bias, next.points);
                next.root.push_back(level.root[group]);
                next.parent.push_back(int32_t(b));
            }
        }
        if (next.points.empty()) break;
        levels.push_back(std::move(next));
    }
    // Bottom up: each parent takes the mean of itself and its subsamples in open space.
    for (size_t l = levels.size(); l-- > 0;) {
        const Level& level = levels[l];
        for (size_t group = 0; group < level.root.size(); ++group) {
            glm::vec3& parent = level.parent[group] < 0 ? values[size_t(level.root[group])]
                                                        : levels[l - 1].light[size_t(level.parent[group])];
            glm::vec3 sum = parent;
            int count = 1;
            for (size_t b = group * 4; b < group * 4 + 4; ++b)
                if (isSample(level.points[b])) {
                    sum += level.light[b];
                    ++count;
                }
            parent = sum / float(count);
        }
    }
}

void AdaptiveSampler::refineRandomly(const LightCandidates& one, const std::vector<int32_t>& refined,
                                     std::span<glm::vec3> values, DirectStats& stats) {
    // q3map2's GaussLikeRandom: a direction, and a radius of sigma · 2.7386 · (1 − √(1 − √u)).
    const float sigma = 0.5f * settings_.searchBox;
    const std::vector<int>& clusters = lightClusters_;
    const size_t n = size_t(settings_.random);
    std::vector<SamplePoint> points;
    points.reserve(refined.size() * n);
    for (int32_t s : refined) {
        const SamplePoint& sample = samples_[size_t(s)];
        for (size_t b = 0; b < n; ++b) {
            const uint64_t key = sampling::hashCombine(
                sampling::hashCombine(uint64_t(grid_.surface) * 0x9e3779b97f4a7c15ull + uint64_t(s),
                                      lightNumber_),
                b);
            const float angle = sampling::unitFloatFromKey(key * 2) * 2.0f * glm::pi<float>();
            const float radius =
                sigma * 2.73861278752581783822f *
                (1.0f - std::sqrt(1.0f - std::sqrt(sampling::unitFloatFromKey(key * 2 + 1))));
            const float dx = radius * std::cos(angle), dy = radius * std::sin(angle);
            const glm::vec3 q = sample.position + step(s, 0, dx) * dx + step(s, 1, dx) * dy;
            const auto open =
                openSamplePoint(lighting_.scene(), clusters, q, sample.normal, 2.0f * kLuxelEpsilon);
            points.push_back(open ? *open : SamplePoint{q, glm::vec3(0.0f), -1});
        }
    }
    std::vector<glm::vec3> light(points.size(), glm::vec3(0.0f));
    lighting_.lightPoints(points, one, receiveShadows_, light, stats);
    for (size_t r = 0; r < refined.size(); ++r) {
        glm::vec3 sum(0.0f);
        int mapped = 0;
        for (size_t b = r * n; b < (r + 1) * n; ++b)
            if (isSample(points[b])) {
                sum += light[b];
                ++mapped;
            }
        subsamples_ += uint64_t(mapped);
        if (mapped > 0) values[size_t(refined[r])] = sum / float(mapped);
    }
}

} // namespace q3l
