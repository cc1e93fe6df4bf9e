// Lightmap pages: stamps placed without two used texels sharing a texel (transposed where only that fits),
// and the store-time rules: one-colour raw lightmaps as one texel, identical ones sharing texels, both with
// q3map2's tolerances, and the shader order of the packing.
#include <algorithm>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "q3light/lightmap_pack.h"

namespace {

using q3l::LitPacking;
using q3l::LitRawLightmap;
using q3l::Stamp;
using q3l::StampPacking;
using q3l::Texel;

Stamp full(int width, int height) {
    return Stamp{width, height, std::vector<uint8_t>(size_t(width) * size_t(height), 1)};
}

bool used(const Stamp& s, int i, int j) {
    return s.used.empty() || s.used[size_t(j) * size_t(s.width) + size_t(i)] != 0;
}

// No two used texels on one page texel, every used texel inside its page. Returns the used texels per page.
std::vector<int> checkDisjoint(const std::vector<Stamp>& stamps, const StampPacking& packing, int page) {
    EXPECT_EQ(packing.placements.size(), stamps.size());
    std::vector<std::vector<int>> owner(size_t(packing.numPages), std::vector<int>(size_t(page) * page, -1));
    std::vector<int> count(size_t(packing.numPages), 0);
    for (size_t k = 0; k < stamps.size(); ++k) {
        const q3l::StampPlacement& at = packing.placements[k];
        EXPECT_GE(at.page, 0);
        EXPECT_LT(at.page, packing.numPages);
        for (int j = 0; j < stamps[k].height; ++j)
            for (int i = 0; i < stamps[k].width; ++i) {
                if (!used(stamps[k], i, j)) continue;
                const int x = at.x + (at.transposed ? j : i), y = at.y + (at.transposed ? i : j);
                EXPECT_TRUE(x >= 0 && y >= 0 && x < page && y < page) << "stamp " << k;
                if (!(x >= 0 && y >= 0 && x < page && y < page)) continue;
                int& cell = owner[size_t(at.page)][size_t(y) * page + size_t(x)];
                EXPECT_EQ(cell, -1) << "stamps " << cell << " and " << k << " share texel " << x << "," << y;
                cell = int(k);
                ++count[size_t(at.page)];
            }
    }
    return count;
}

TEST(LightmapPack, FirstFitInRasterOrder) {
    const std::vector<Stamp> stamps = {full(64, 64), full(64, 64), full(64, 64), full(64, 64), full(1, 1)};
    const StampPacking p = q3l::packStamps(stamps, 128);
    checkDisjoint(stamps, p, 128);
    ASSERT_EQ(p.numPages, 2);
    const std::vector<std::array<int, 3>> expected = {
        {0, 0, 0}, {0, 64, 0}, {0, 0, 64}, {0, 64, 64}, {1, 0, 0}};
    for (size_t k = 0; k < stamps.size(); ++k) {
        EXPECT_EQ(p.placements[k].page, expected[k][0]) << k;
        EXPECT_EQ(p.placements[k].x, expected[k][1]) << k;
        EXPECT_EQ(p.placements[k].y, expected[k][2]) << k;
        EXPECT_FALSE(p.placements[k].transposed);
    }
}

TEST(LightmapPack, UnusedTexelsHoldOtherStamps) {
    // A 100 × 100 frame two texels wide leaves a 96 × 96 hole, which a 96 × 96 stamp fills exactly.
    Stamp frame = full(100, 100);
    for (int j = 2; j < 98; ++j)
        for (int i = 2; i < 98; ++i)
            frame.used[size_t(j) * 100 + size_t(i)] = 0;
    const std::vector<Stamp> framed = {frame, full(96, 96)};
    const StampPacking p = q3l::packStamps(framed, 128);
    checkDisjoint(framed, p, 128);
    EXPECT_EQ(p.numPages, 1);
    EXPECT_EQ(p.placements[1].x, 2);
    EXPECT_EQ(p.placements[1].y, 2);
    // A page-sized L (its top right quarter free) takes a quarter-page stamp in that quarter.
    Stamp ell = full(128, 128);
    for (int j = 0; j < 64; ++j)
        for (int i = 64; i < 128; ++i)
            ell.used[size_t(j) * 128 + size_t(i)] = 0;
    const std::vector<Stamp> corner = {ell, full(64, 64)};
    const StampPacking q = q3l::packStamps(corner, 128);
    checkDisjoint(corner, q, 128);
    EXPECT_EQ(q.numPages, 1);
    EXPECT_EQ(q.placements[1].x, 64);
    EXPECT_EQ(q.placements[1].y, 0);
}

TEST(LightmapPack, TransposesWhereOnlyThatFits) {
    // After a 128 × 100 stamp, 28 rows are left: a 10 × 60 stamp fits only lying down (60 × 10).
    const std::vector<Stamp> stamps = {full(128, 100), full(10, 60), full(10, 60)};
    const StampPacking p = q3l::packStamps(stamps, 128);
    checkDisjoint(stamps, p, 128);
    EXPECT_EQ(p.numPages, 1);
    EXPECT_TRUE(p.placements[1].transposed);
    EXPECT_EQ(p.placements[1].x, 0);
    EXPECT_EQ(p.placements[1].y, 100);
    EXPECT_TRUE(p.placements[2].transposed);
    EXPECT_EQ(p.placements[2].x, 60);
    // Without transposing they take another page.
    const StampPacking upright = q3l::packStamps(stamps, 128, false);
    checkDisjoint(stamps, upright, 128);
    EXPECT_EQ(upright.numPages, 2);
}

TEST(LightmapPack, RandomMasksNeverShareTexelsAndRepeat) {
    std::mt19937 random(7);
    std::uniform_int_distribution<int> side(1, 90);
    std::vector<Stamp> stamps;
    for (int k = 0; k < 300; ++k) {
        Stamp s = full(side(random), side(random));
        // Triangles, rings and speckle: the shapes raw lightmaps have.
        for (int j = 0; j < s.height; ++j)
            for (int i = 0; i < s.width; ++i) {
                const bool keep = k % 3 == 0   ? i * s.height <= (s.height - j) * s.width
                                  : k % 3 == 1 ? (i < 3 || j < 3 || i >= s.width - 3 || j >= s.height - 3)
                                               : (random() % 4 != 0);
                s.used[size_t(j) * size_t(s.width) + size_t(i)] = keep;
            }
        s.used[0] = 1;
        stamps.push_back(s);
    }
    const StampPacking p = q3l::packStamps(stamps, 128);
    const std::vector<int> count = checkDisjoint(stamps, p, 128);
    int64_t total = 0;
    for (int c : count)
        total += c;
    // Pages before the last hold more than half their texels' worth of used texels (measured 0.60: the
    // speckled third leaves holes too small for anything, in random order the rest interlock poorly).
    EXPECT_GT(double(total - count.back()) / (double(p.numPages - 1) * 128 * 128), 0.55);
    const StampPacking again = q3l::packStamps(stamps, 128);
    for (size_t k = 0; k < stamps.size(); ++k) {
        EXPECT_EQ(again.placements[k].page, p.placements[k].page);
        EXPECT_EQ(again.placements[k].x, p.placements[k].x);
        EXPECT_EQ(again.placements[k].y, p.placements[k].y);
        EXPECT_EQ(again.placements[k].transposed, p.placements[k].transposed);
    }
}

TEST(LightmapPack, RejectsStampsThatCannotBePlaced) {
    EXPECT_THROW(q3l::packStamps(std::vector<Stamp>{full(129, 4)}, 128), std::invalid_argument);
    EXPECT_THROW(q3l::packStamps(std::vector<Stamp>{Stamp{4, 4, std::vector<uint8_t>(3, 1)}}, 128),
                 std::invalid_argument);
    EXPECT_THROW(q3l::packStamps(std::vector<Stamp>{Stamp{4, 4, std::vector<uint8_t>(16, 0)}}, 128),
                 std::invalid_argument);
    EXPECT_THROW(q3l::packStamps(std::vector<Stamp>{full(4, 4)}, 0), std::invalid_argument);
}

LitRawLightmap lit(int width, int height, Texel colour, std::string shader = "textures/a") {
    LitRawLightmap r;
    r.stamp = full(width, height);
    r.texels.assign(size_t(width) * size_t(height), colour);
    r.shaderName = std::move(shader);
    return r;
}

TEST(LightmapPack, OneColourRawLightmapsAreOneTexel) {
    std::vector<LitRawLightmap> raws = {lit(40, 30, {7, 8, 9}), lit(2, 2, {50, 60, 70}),
                                        lit(3, 1, {50, 60, 70}), lit(40, 30, {7, 8, 9})};
    raws[0].texels[5] = {200, 8, 9};  // not one colour
    raws[1].texels[3] = {40, 90, 10}; // 2 × 2: forced, per-channel minimum
    raws[2].texels[1] = {51, 60, 70}; // 3 × 1 and not one colour
    raws[3].stamp.used[0] = 0;        // an unused texel does not count
    raws[3].texels[0] = {255, 255, 255};
    const LitPacking p = q3l::packLitLightmaps(raws, 128, {});
    EXPECT_FALSE(p.placements[0].solid);
    EXPECT_TRUE(p.placements[1].solid);
    EXPECT_EQ(raws[1].texels, (std::vector<Texel>{{40, 60, 10}}));
    EXPECT_FALSE(p.placements[2].solid);
    EXPECT_TRUE(p.placements[3].solid);
    EXPECT_EQ(raws[3].texels, (std::vector<Texel>{{7, 8, 9}}));
    EXPECT_EQ(p.solid, 2);
    // Solid ones are one used texel each: two 40 × 30, a 3 × 1 and two texels.
    EXPECT_EQ(p.usedTexels, 40 * 30 + 3 + 2);

    std::vector<LitRawLightmap> kept = {lit(40, 30, {7, 8, 9})};
    const LitPacking off = q3l::packLitLightmaps(kept, 128, {false, false});
    EXPECT_FALSE(off.placements[0].solid);
    EXPECT_EQ(kept[0].texels.size(), 1200u);
}

TEST(LightmapPack, IdenticalRawLightmapsShareTexels) {
    // q3map2's tolerance: every channel of every texel used by both less than 3 apart, and the mean of
    // (|Δr| + |Δg| + |Δb|) / 768 over all texels at most 0.0025 (1.92 units summed over the channels).
    const auto gradient = [](int width, int height) {
        LitRawLightmap r = lit(width, height, {0, 0, 0});
        for (size_t k = 0; k < r.texels.size(); ++k)
            r.texels[k] = {uint8_t(k % 200), uint8_t(k % 150), uint8_t(k % 100)};
        return r;
    };
    std::vector<LitRawLightmap> raws = {gradient(20, 10), gradient(20, 10), gradient(20, 10),
                                        gradient(20, 10), gradient(10, 20)};
    raws[1].texels[7][0] += 2;      // within: shares with 0
    raws[2].texels[7][1] += 3;      // one channel 3 apart: not
    for (Texel& t : raws[3].texels) // every texel 2 apart in one channel: mean
        t[2] = uint8_t(t[2] + 2);   // 2 / 768 = 0.0026 > 0.0025: not
    const LitPacking p = q3l::packLitLightmaps(raws, 128, {});
    EXPECT_EQ(p.sharesWith, (std::vector<int>{-1, 0, -1, -1, -1})); // the 10 × 20 has another size
    EXPECT_EQ(p.shared, 1);
    EXPECT_EQ(p.placements[1].page, p.placements[0].page);
    EXPECT_EQ(p.placements[1].x, p.placements[0].x);
    EXPECT_EQ(p.placements[1].y, p.placements[0].y);
    EXPECT_EQ(raws[0].texels[7][0], uint8_t(7 + 1)); // the mean of 7 and 9
    EXPECT_EQ(raws[1].texels, raws[0].texels);

    // Used texels that never meet are identical: the shared stamp uses what either uses.
    std::vector<LitRawLightmap> halves = {gradient(20, 10), gradient(20, 10)};
    for (Texel& t : halves[1].texels)
        t[0] = uint8_t(t[0] + 50);
    for (int j = 0; j < 10; ++j)
        for (int i = 0; i < 20; ++i) {
            halves[0].stamp.used[size_t(j) * 20 + size_t(i)] = i < 10;
            halves[1].stamp.used[size_t(j) * 20 + size_t(i)] = i >= 10;
        }
    const LitPacking h = q3l::packLitLightmaps(halves, 128, {});
    EXPECT_EQ(h.sharesWith[1], 0);
    EXPECT_EQ(std::count(halves[0].stamp.used.begin(), halves[0].stamp.used.end(), 1), 200);
    EXPECT_EQ(halves[0].texels[0], (Texel{0, 0, 0}));     // the first one's
    EXPECT_EQ(halves[0].texels[19], (Texel{69, 19, 19})); // the second one's

    std::vector<LitRawLightmap> apart = {gradient(20, 10), gradient(20, 10)};
    const LitPacking off = q3l::packLitLightmaps(apart, 128, {true, false});
    EXPECT_EQ(off.sharesWith, (std::vector<int>{-1, -1}));
}

TEST(LightmapPack, ShadersKeepTheirRawLightmapsTogether) {
    // Packed by shader name first (q3map2's order: a shader's surfaces share pages), then by area.
    std::vector<LitRawLightmap> raws = {lit(100, 100, {1, 2, 3}, "textures/b"),
                                        lit(30, 30, {1, 2, 3}, "textures/a"),
                                        lit(60, 60, {1, 2, 3}, "textures/a")};
    for (LitRawLightmap& r : raws)
        r.texels[0] = {9, 9, 9};
    const LitPacking p = q3l::packLitLightmaps(raws, 128, {});
    EXPECT_EQ(p.placements[2].x, 0); // textures/a, the larger: first
    EXPECT_EQ(p.placements[2].y, 0);
    EXPECT_EQ(p.placements[1].x, 60);
    EXPECT_EQ(p.placements[1].y, 0);
    EXPECT_EQ(p.numPages, 2); // the 100 × 100 fits beside neither
}

} // namespace
