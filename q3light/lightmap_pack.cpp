#include "q3light/lightmap_pack.h"

#include <algorithm>
#include <bit>
#include <cstdlib>
#include <map>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <tuple>

namespace q3l {

namespace {

using Word = uint64_t;
constexpr int kWordBits = 64;

// q3map2's tolerance for identical lightmaps: per channel, and the mean of the summed channel differences
// over 3 × 256.
constexpr int kIdenticalChannel = 3;
constexpr double kIdenticalMean = 0.0025;

// dst = src >> n over `words` words: bit i of dst is bit i + n of src.
void shiftDown(const Word* src, int words, int n, Word* dst) {
    const int wordShift = n / kWordBits, bitShift = n % kWordBits;
    for (int i = 0; i < words; ++i) {
        const int k = i + wordShift;
        Word v = k < words ? src[k] >> bitShift : 0;
        if (bitShift != 0 && k + 1 < words) v |= src[k + 1] << (kWordBits - bitShift);
        dst[i] = v;
    }
}

// The used texels of one page, a bit per texel, row by row, with each row's reach tables: level k holds the
// columns x at which a run of 2^k texels starting at x meets a used texel (row | row >> 1 | ... ), kept up
// to date lazily as stamps land.
class BitPage {
  public:
    explicit BitPage(int size)
        : size_(size), words_((size + kWordBits - 1) / kWordBits), levels_(std::bit_width(unsigned(size))),
          bits_(size_t(size) * size_t(words_), 0), reach_(size_t(size) * size_t(levels_) * size_t(words_), 0),
          fresh_(size_t(size), 1), free_(int64_t(size) * size) {}
    int words() const { return words_; }
    bool get(int x, int y) const {
        return (bits_[size_t(y) * size_t(words_) + size_t(x / kWordBits)] >> (x % kWordBits)) & 1;
    }
    int64_t freeTexels() const { return free_; }
    void set(int x, int y) {
        Word& w = bits_[size_t(y) * size_t(words_) + size_t(x / kWordBits)];
        const Word bit = Word(1) << (x % kWordBits);
        if (!(w & bit)) --free_;
        w |= bit;
        fresh_[size_t(y)] = 0;
    }
    // reach = the columns x at which `length` texels from x on meet a used texel of row y.
    void runReach(int y, int length, Word* reach, Word* shifted) {
        refresh(y);
        std::fill(reach, reach + words_, Word(0));
        int offset = 0;
        for (int level = 0; length > 0; ++level, length >>= 1) {
            if (!(length & 1)) continue;
            shiftDown(level_(y, level), words_, offset, shifted);
            for (int i = 0; i < words_; ++i)
                reach[i] |= shifted[i];
            offset += 1 << level;
        }
    }

  private:
    Word* level_(int y, int level) {
        return &reach_[(size_t(y) * size_t(levels_) + size_t(level)) * size_t(words_)];
    }
    void refresh(int y) {
        if (fresh_[size_t(y)]) return;
        std::copy_n(&bits_[size_t(y) * size_t(words_)], words_, level_(y, 0));
        for (int level = 1; level < levels_; ++level) {
            Word* below = level_(y, level - 1);
            Word* here = level_(y, level);
            shiftDown(below, words_, 1 << (level - 1), here);
            for (int i = 0; i < words_; ++i)
                here[i] |= below[i];
        }
        fresh_[size_t(y)] = 1;
    }

    int size_, words_, levels_;
    std::vector<Word> bits_, reach_;
    std::vector<uint8_t> fresh_;
    int64_t free_;
};

// A stamp as runs of used texels per row, ready for the search.
struct Run {
    int row, begin, length;
};

struct PreparedStamp {
    int width = 0, height = 0;
    int64_t usedCount = 0;
    std::vector<Run> runs; // longest first: the likeliest to rule a row out
};

PreparedStamp prepare(const Stamp& s, int pageSize, bool transpose) {
    if (s.width < 1 || s.height < 1 || s.width > pageSize || s.height > pageSize)
        throw std::invalid_argument("lightmap stamp " + std::to_string(s.width) + "x" +
                                    std::to_string(s.height) + " does not fit a " + std::to_string(pageSize) +
                                    " page");
    if (!s.used.empty() && s.used.size() != size_t(s.width) * size_t(s.height))
        throw std::invalid_argument("lightmap stamp: used mask of the wrong size");
    PreparedStamp p;
    p.width = transpose ? s.height : s.width;
    p.height = transpose ? s.width : s.height;
    const auto used = [&](int i, int j) { // in the prepared orientation
        const int x = transpose ? j : i, y = transpose ? i : j;
        return s.used.empty() || s.used[size_t(y) * size_t(s.width) + size_t(x)] != 0;
    };
    for (int y = 0; y < p.height; ++y)
        for (int x = 0; x < p.width;) {
            if (!used(x, y)) {
                ++x;
                continue;
            }
            int end = x;
            while (end < p.width && used(end, y))
                ++end;
            p.runs.push_back({y, x, end - x});
            p.usedCount += end - x;
            x = end;
        }
    if (p.usedCount == 0) throw std::invalid_argument("lightmap stamp without used texels");
    std::stable_sort(p.runs.begin(), p.runs.end(),
                     [](const Run& a, const Run& b) { return a.length > b.length; });
    return p;
}

// Scratch rows for the search, sized once per page size.
struct SearchRows {
    explicit SearchRows(int words)
        : candidates(size_t(words)), reach(size_t(words)), shifted(size_t(words)) {}
    std::vector<Word> candidates, reach, shifted;
};

// The first position in raster order where the stamp's used texels meet none of the page's.
std::optional<std::array<int, 2>> findPlace(BitPage& page, const PreparedStamp& stamp, int pageSize,
                                            SearchRows& s) {
    if (page.freeTexels() < stamp.usedCount) return std::nullopt;
    const int words = page.words();
    const int columns = pageSize - stamp.width + 1; // x in [0, columns)
    for (int y = 0; y + stamp.height <= pageSize; ++y) {
        for (int i = 0; i < words; ++i) {
            const int count = std::clamp(columns - i * kWordBits, 0, kWordBits);
            s.candidates[size_t(i)] = count == kWordBits ? ~Word(0) : ((Word(1) << count) - 1);
        }
        bool open = true;
        for (const Run& run : stamp.runs) {
            page.runReach(y + run.row, run.length, s.reach.data(), s.shifted.data());
            shiftDown(s.reach.data(), words, run.begin, s.shifted.data());
            Word any = 0;
            for (int i = 0; i < words; ++i) {
                s.candidates[size_t(i)] &= ~s.shifted[size_t(i)];
                any |= s.candidates[size_t(i)];
            }
            if (any == 0) {
                open = false;
                break;
            }
        }
        if (!open) continue;
        for (int i = 0; i < words; ++i)
            if (s.candidates[size_t(i)] != 0)
                return std::array<int, 2>{i * kWordBits + std::countr_zero(s.candidates[size_t(i)]), y};
    }
    return std::nullopt;
}

// Whether the stamp fits the page at (x, y): inside it, and its used texels on free ones.
bool fitsAt(const BitPage& page, const PreparedStamp& stamp, int pageSize, int x, int y) {
    if (x < 0 || y < 0 || x + stamp.width > pageSize || y + stamp.height > pageSize) return false;
    if (page.freeTexels() < stamp.usedCount) return false;
    for (const Run& run : stamp.runs)
        for (int k = 0; k < run.length; ++k)
            if (page.get(x + run.begin + k, y + run.row)) return false;
    return true;
}

// q3map2's places for a style layer (packStamps): the leader's position on any page, then that position
// moved by half a page, then the raster search; nullopt: a new page.
std::optional<StampPlacement> followerPlace(std::vector<BitPage>& pages, const PreparedStamp& stamp,
                                            const StampPlacement& leader, int pageSize, SearchRows& rows) {
    for (size_t p = 0; p < pages.size(); ++p)
        if (fitsAt(pages[p], stamp, pageSize, leader.x, leader.y))
            return StampPlacement{int(p), leader.x, leader.y, leader.transposed};
    const int half = pageSize / 2;
    for (size_t p = 0; p < pages.size(); ++p)
        for (int sy = -1; sy <= 1; ++sy)
            for (int sx = -1; sx <= 1; ++sx) {
                const int x = leader.x + sx * half, y = leader.y + sy * half;
                if (fitsAt(pages[p], stamp, pageSize, x, y))
                    return StampPlacement{int(p), x, y, leader.transposed};
            }
    for (size_t p = 0; p < pages.size(); ++p)
        if (const auto place = findPlace(pages[p], stamp, pageSize, rows))
            return StampPlacement{int(p), (*place)[0], (*place)[1], leader.transposed};
    return std::nullopt;
}

void stampOnto(BitPage& page, const PreparedStamp& stamp, int x, int y) {
    for (const Run& run : stamp.runs)
        for (int k = 0; k < run.length; ++k)
            page.set(x + run.begin + k, y + run.row);
}

bool usedAt(const Stamp& s, size_t k) {
    return s.used.empty() || s.used[k] != 0;
}

// Solid: every used texel the same, or a raw lightmap of at most 2 × 2; the colour is the per-channel
// minimum.
std::optional<Texel> solidColour(const LitRawLightmap& raw) {
    std::optional<Texel> lo;
    bool uniform = true;
    for (size_t k = 0; k < raw.texels.size(); ++k) {
        if (!usedAt(raw.stamp, k)) continue;
        const Texel& t = raw.texels[k];
        if (!lo) {
            lo = t;
            continue;
        }
        uniform = uniform && t == *lo;
        for (int c = 0; c < 3; ++c)
            (*lo)[size_t(c)] = std::min((*lo)[size_t(c)], t[size_t(c)]);
    }
    const bool small = raw.stamp.width <= 2 && raw.stamp.height <= 2;
    return lo && (uniform || small) ? lo : std::nullopt;
}

// q3map2's CompareBSPLuxels on stored bytes: no texel used by both differs by kIdenticalChannel or more in a
// channel, and the summed channel differences / 768, averaged over all texels (those not used by both count
// as 0), are at most kIdenticalMean. q3map2 checks that mean as it goes, which on bytes would reject a pair
// whose first texel alone is one unit off in each channel; here it is the mean over the whole lightmap.
bool identical(const LitRawLightmap& a, bool aSolid, const LitRawLightmap& b, bool bSolid) {
    if (aSolid != bSolid) return false;
    if (aSolid) return a.texels[0] == b.texels[0];
    if (a.stamp.width != b.stamp.width || a.stamp.height != b.stamp.height) return false;
    int64_t delta = 0;
    for (size_t k = 0; k < a.texels.size(); ++k) {
        if (!usedAt(a.stamp, k) || !usedAt(b.stamp, k)) continue;
        for (int c = 0; c < 3; ++c) {
            const int d = std::abs(int(a.texels[k][size_t(c)]) - int(b.texels[k][size_t(c)]));
            if (d >= kIdenticalChannel) return false;
            delta += d;
        }
    }
    return double(delta) / 768.0 <= kIdenticalMean * double(a.texels.size());
}

// The group's texels become the mean of those members that use them; its stamp uses what any of them uses.
void mergeGroup(std::vector<LitRawLightmap>& raws, size_t root, const std::vector<size_t>& followers) {
    LitRawLightmap& r = raws[root];
    const size_t count = r.texels.size();
    std::vector<std::array<int, 3>> sum(count, {0, 0, 0});
    std::vector<int> users(count, 0);
    std::vector<uint8_t> used(count, 0);
    auto add = [&](const LitRawLightmap& m) {
        for (size_t k = 0; k < count; ++k) {
            if (!usedAt(m.stamp, k)) continue;
            for (int c = 0; c < 3; ++c)
                sum[k][size_t(c)] += m.texels[k][size_t(c)];
            ++users[k];
            used[k] = 1;
        }
    };
    add(r);
    for (size_t f : followers)
        add(raws[f]);
    for (size_t k = 0; k < count; ++k)
        if (users[k] > 0)
            for (int c = 0; c < 3; ++c)
                r.texels[k][size_t(c)] = uint8_t((sum[k][size_t(c)] + users[k] / 2) / users[k]);
    r.stamp.used = std::move(used);
    for (size_t f : followers)
        raws[f].texels = r.texels;
}

// Each raw lightmap's style layers (follows ≥ 0) right after it in the packing order, in their order.
void insertStyleLayers(const std::vector<LitRawLightmap>& raws, std::vector<size_t>& order) {
    std::vector<std::vector<size_t>> layersOf(raws.size());
    bool any = false;
    for (size_t k = 0; k < raws.size(); ++k)
        if (raws[k].follows >= 0) {
            if (size_t(raws[k].follows) >= raws.size() || raws[size_t(raws[k].follows)].follows >= 0)
                throw std::invalid_argument("lit raw lightmap: a style layer of no raw lightmap");
            layersOf[size_t(raws[k].follows)].push_back(k);
            any = true;
        }
    if (!any) return;
    std::vector<size_t> withLayers;
    withLayers.reserve(raws.size());
    for (size_t k : order) {
        withLayers.push_back(k);
        withLayers.insert(withLayers.end(), layersOf[k].begin(), layersOf[k].end());
    }
    order = std::move(withLayers);
}

} // namespace

StampPacking packStamps(std::span<const Stamp> stamps, int pageSize, bool allowTranspose) {
    if (pageSize < 1) throw std::invalid_argument("lightmap page size " + std::to_string(pageSize) + " < 1");
    StampPacking out;
    out.placements.resize(stamps.size());
    std::vector<BitPage> pages;
    SearchRows rows((pageSize + kWordBits - 1) / kWordBits);
    for (size_t k = 0; k < stamps.size(); ++k) {
        if (const int leader = stamps[k].follows; leader >= 0) {
            if (size_t(leader) >= k) throw std::invalid_argument("lightmap stamp follows a later one");
            const StampPlacement& l = out.placements[size_t(leader)];
            const PreparedStamp prepared = prepare(stamps[k], pageSize, l.transposed);
            const auto place = followerPlace(pages, prepared, l, pageSize, rows);
            StampPlacement& at = out.placements[k];
            if (place) {
                at = *place;
            } else {
                pages.emplace_back(pageSize);
                at = {int(pages.size() - 1), l.x, l.y, l.transposed};
            }
            stampOnto(pages[size_t(at.page)], prepared, at.x, at.y);
            continue;
        }
        std::array<std::optional<PreparedStamp>, 2> orientations{prepare(stamps[k], pageSize, false)};
        if (allowTranspose && stamps[k].width != stamps[k].height)
            orientations[1] = prepare(stamps[k], pageSize, true);
        StampPlacement& at = out.placements[k];
        for (size_t p = 0; p < pages.size() && at.page < 0; ++p) {
            std::optional<std::array<int, 2>> best;
            for (int o = 0; o < 2; ++o) {
                if (!orientations[size_t(o)]) continue;
                const auto place = findPlace(pages[p], *orientations[size_t(o)], pageSize, rows);
                if (place &&
                    (!best || std::pair((*place)[1], (*place)[0]) < std::pair((*best)[1], (*best)[0]))) {
                    best = place;
                    at = {int(p), (*place)[0], (*place)[1], o == 1};
                }
            }
        }
        if (at.page < 0) {
            pages.emplace_back(pageSize);
            at = {int(pages.size() - 1), 0, 0, false};
        }
        stampOnto(pages[size_t(at.page)], *orientations[at.transposed ? 1 : 0], at.x, at.y);
    }
    out.numPages = int(pages.size());
    return out;
}

LitPacking packLitLightmaps(std::vector<LitRawLightmap>& raws, int pageSize,
                            const LitPackingOptions& options) {
    for (const LitRawLightmap& r : raws)
        if (r.texels.size() != size_t(r.stamp.width) * size_t(r.stamp.height))
            throw std::invalid_argument("lit raw lightmap: texels do not match its stamp");
    LitPacking out;
    out.placements.resize(raws.size());
    out.sharesWith.assign(raws.size(), -1);
    std::vector<uint8_t> solid(raws.size(), 0);
    if (options.collapseSolid)
        for (size_t k = 0; k < raws.size(); ++k)
            if (const auto colour = solidColour(raws[k])) {
                solid[k] = 1;
                raws[k].stamp = Stamp{1, 1, {}};
                raws[k].texels.assign(1, *colour);
            }

    if (options.shareIdentical) {
        // Candidates only among raw lightmaps of the same size (solid ones: the same colour).
        std::map<std::tuple<int, int, int, int>, std::vector<size_t>> buckets;
        for (size_t k = 0; k < raws.size(); ++k) {
            const LitRawLightmap& r = raws[k];
            const auto key =
                solid[k] ? std::tuple{-1, int(r.texels[0][0]), int(r.texels[0][1]), int(r.texels[0][2])}
                         : std::tuple{r.stamp.width, r.stamp.height, 0, 0};
            buckets[key].push_back(k);
        }
        for (const auto& [key, members] : buckets) {
            std::vector<uint8_t> taken(members.size(), 0);
            for (size_t a = 0; a < members.size(); ++a) {
                if (taken[a]) continue;
                std::vector<size_t> followers;
                for (size_t b = a + 1; b < members.size(); ++b) {
                    if (taken[b]) continue;
                    if (!identical(raws[members[a]], solid[members[a]], raws[members[b]], solid[members[b]]))
                        continue;
                    taken[b] = 1;
                    followers.push_back(members[b]);
                    out.sharesWith[members[b]] = int(members[a]);
                }
                if (!followers.empty()) mergeGroup(raws, members[a], followers);
            }
        }
    }

    std::vector<size_t> order;
    for (size_t k = 0; k < raws.size(); ++k)
        if (out.sharesWith[k] < 0 && raws[k].follows < 0) order.push_back(k);
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        const LitRawLightmap &ra = raws[a], &rb = raws[b];
        if (const int c = ra.shaderName.compare(rb.shaderName); c != 0) return c < 0;
        const int64_t areaA = int64_t(ra.stamp.width) * ra.stamp.height;
        const int64_t areaB = int64_t(rb.stamp.width) * rb.stamp.height;
        if (areaA != areaB) return areaA > areaB;
        return a < b;
    });
    insertStyleLayers(raws, order);
    std::vector<Stamp> stamps;
    stamps.reserve(order.size());
    std::vector<int> stampOf(raws.size(), -1);
    for (size_t k : order) {
        stampOf[k] = int(stamps.size());
        stamps.push_back(raws[k].stamp);
        if (raws[k].follows >= 0) stamps.back().follows = stampOf[size_t(raws[k].follows)];
    }
    const StampPacking packed = packStamps(stamps, pageSize);
    out.numPages = packed.numPages;
    for (size_t n = 0; n < order.size(); ++n) {
        PagePlacement& p = out.placements[order[n]];
        p.page = packed.placements[n].page;
        p.x = packed.placements[n].x;
        p.y = packed.placements[n].y;
        p.transposed = packed.placements[n].transposed;
        p.solid = solid[order[n]] != 0;
    }
    for (size_t k = 0; k < raws.size(); ++k)
        if (out.sharesWith[k] >= 0) out.placements[k] = out.placements[size_t(out.sharesWith[k])];
    for (size_t k = 0; k < raws.size(); ++k) {
        out.solid += solid[k];
        out.shared += out.sharesWith[k] >= 0;
    }
    for (const Stamp& s : stamps)
        out.usedTexels +=
            s.used.empty() ? int64_t(s.width) * s.height : std::count(s.used.begin(), s.used.end(), 1);
    return out;
}

} // namespace q3l
