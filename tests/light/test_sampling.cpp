// The hash and sampling module (q3light/sampling.h): the hashes against their published reference values
// and as bijections that mix every bit, the uniform numbers in [0, 1), the Sobol points stratified,
// and the sampled directions and points against their analytic means.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <string_view>
#include <unordered_set>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "q3light/sampling.h"

namespace {

using namespace q3l::sampling;

uint64_t fnvOf(std::string_view text) {
    return fnv1a64(kFnvOffset, text.data(), text.size());
}

// Mean number of output bits that one flipped input bit changes, over `inputs` inputs and every input bit.
template <typename Mix> double meanFlippedBits(Mix mix, int bits, int inputs) {
    double flipped = 0.0;
    for (int k = 0; k < inputs; ++k) {
        const uint64_t x = mix64(uint64_t(k)) & (bits == 64 ? ~0ull : (1ull << bits) - 1);
        for (int b = 0; b < bits; ++b)
            flipped += double(std::popcount(uint64_t(mix(x) ^ mix(x ^ (1ull << b)))));
    }
    return flipped / (double(inputs) * bits);
}

TEST(Sampling, HashesMatchTheirReferenceValues) {
    // SplitMix64's first output from state 0 (Vigna's splitmix64.c) is the finaliser of the golden gamma.
    EXPECT_EQ(mix64(0), 0xe220a8397b1dcdafull);
    // FNV-1a 64 test vectors (Fowler, Noll and Vo's reference list).
    EXPECT_EQ(fnvOf(""), 0xcbf29ce484222325ull);
    EXPECT_EQ(fnvOf("a"), 0xaf63dc4c8601ec8cull);
    EXPECT_EQ(fnvOf("foobar"), 0x85944171f73967e8ull);
    // Folding in two pieces is folding the whole.
    const uint64_t half = fnvOf("foo");
    EXPECT_EQ(fnv1a64(half, "bar", 3), fnvOf("foobar"));
}

TEST(Sampling, MixesAreBijectionsThatSpreadEveryBit) {
    std::unordered_set<uint32_t> seen32;
    std::unordered_set<uint64_t> seen64, seenFmix;
    for (uint32_t x = 0; x < (1u << 16); ++x) {
        seen32.insert(mix32(x));
        seen64.insert(mix64(x));
        seenFmix.insert(fmix64(x));
    }
    EXPECT_EQ(seen32.size(), size_t(1) << 16);
    EXPECT_EQ(seen64.size(), size_t(1) << 16);
    EXPECT_EQ(seenFmix.size(), size_t(1) << 16);
    // Avalanche: a flipped input bit flips about half of the output bits.
    EXPECT_NEAR(meanFlippedBits([](uint64_t x) { return uint64_t(mix32(uint32_t(x))); }, 32, 512) / 32.0, 0.5,
                0.02);
    EXPECT_NEAR(meanFlippedBits([](uint64_t x) { return mix64(x); }, 64, 256) / 64.0, 0.5, 0.02);
    EXPECT_NEAR(meanFlippedBits([](uint64_t x) { return fmix64(x); }, 64, 256) / 64.0, 0.5, 0.02);
}

TEST(Sampling, UniformNumbersStayBelowOne) {
    EXPECT_EQ(unitFloat(0), 0.0f);
    EXPECT_LT(unitFloat(~0u), 1.0f);
    EXPECT_LT(unitFromHash(~0ull), 1.0);
    double sum = 0.0;
    constexpr int kCount = 1 << 16;
    for (int k = 0; k < kCount; ++k) {
        const float u = unitFloatFromKey(uint64_t(k));
        ASSERT_GE(u, 0.0f);
        ASSERT_LT(u, 1.0f);
        sum += u;
    }
    EXPECT_NEAR(sum / kCount, 0.5, 0.005); // uniform: mean 1/2, standard error 1/√(12·2^16) ≈ 0.0011
}

// The points of one of the stream's pairs (direction or position), the first 2^m.
std::vector<glm::vec2> streamPoints(const RayStream& stream, bool position, int m) {
    std::vector<glm::vec2> points;
    for (uint32_t i = 0; i < (1u << m); ++i) {
        points.push_back(position ? stream.position(i) : stream.direction(i));
        EXPECT_GE(std::min(points.back().x, points.back().y), 0.0f);
        EXPECT_LT(std::max(points.back().x, points.back().y), 1.0f);
    }
    return points;
}

// True when each box 2^-a × 2^-(m-a) (a from aLow to aHigh) holds exactly one of the 2^m points.
bool oneInEveryBox(const std::vector<glm::vec2>& points, int m, int aLow, int aHigh) {
    for (int a = aLow; a <= aHigh; ++a) {
        std::vector<int> inBox(points.size(), 0);
        for (const glm::vec2& p : points) {
            const uint32_t x = uint32_t(p.x * float(1u << a)), y = uint32_t(p.y * float(1u << (m - a)));
            ++inBox[(x << (m - a)) | y];
        }
        for (int n : inBox)
            if (n != 1) return false;
    }
    return true;
}

TEST(Sampling, ScrambledSobolPointsAreStratified) {
    constexpr int m = 8;
    for (const uint64_t seed : {uint64_t(0), uint64_t(12345), mix64(7)}) {
        const RayStream stream(seed);
        // Dimensions 0-1 (directions): a (0, m, 2)-net, one point in every elementary box of volume 2^-m.
        EXPECT_TRUE(oneInEveryBox(streamPoints(stream, false, m), m, 0, m)) << seed;
        // Dimensions 2-3 (positions): each axis alone a (0, m, 1)-net (one point in every 2^-m interval).
        const std::vector<glm::vec2> positions = streamPoints(stream, true, m);
        EXPECT_TRUE(oneInEveryBox(positions, m, m, m)) << seed;
        EXPECT_TRUE(oneInEveryBox(positions, m, 0, 0)) << seed;
    }
}

TEST(Sampling, CosineDirectionsHaveTheCosineMean) {
    // Density cosθ / π over the hemisphere: E[cosθ] = 2/3, E[sinθ cosφ] = 0.
    const glm::vec3 n = glm::normalize(glm::vec3(0.3f, -0.5f, 0.8f));
    glm::vec3 t, b;
    orthonormalBasis(n, t, b);
    const RayStream stream(99);
    constexpr int kCount = 4096;
    double cosine = 0.0, along = 0.0;
    for (int i = 0; i < kCount; ++i) {
        const glm::vec3 d = cosineDirection(n, stream.direction(uint32_t(i)));
        ASSERT_NEAR(glm::length(d), 1.0f, 1e-5f);
        ASSERT_GE(glm::dot(d, n), 0.0f);
        cosine += glm::dot(d, n);
        along += glm::dot(d, t);
    }
    EXPECT_NEAR(cosine / kCount, 2.0 / 3.0, 2e-3);
    EXPECT_NEAR(along / kCount, 0.0, 2e-3);
    EXPECT_NEAR(glm::dot(t, n), 0.0f, 1e-6f);
    EXPECT_NEAR(glm::dot(b, n), 0.0f, 1e-6f);
    EXPECT_NEAR(glm::dot(glm::cross(t, b), n), 1.0f, 1e-6f); // right-handed
}

TEST(Sampling, TrianglePointsAreUniform) {
    // Uniform over the triangle: the points' mean is its centroid, and they stay inside it.
    const glm::vec3 a(0.0f), b(4.0f, 0.0f, 0.0f), c(0.0f, 2.0f, 1.0f);
    const RayStream stream(3);
    constexpr int kCount = 4096;
    glm::dvec3 sum(0.0);
    for (int i = 0; i < kCount; ++i) {
        const glm::vec3 p = trianglePoint(a, b, c, stream.position(uint32_t(i)));
        // Barycentric coordinates in the plane (x = 4s, y = 2t, z = t).
        const float s = p.x / 4.0f, w = p.y / 2.0f;
        ASSERT_NEAR(p.z, w, 1e-5f);
        ASSERT_GE(s, -1e-6f);
        ASSERT_GE(w, -1e-6f);
        ASSERT_LE(s + w, 1.0f + 1e-5f);
        sum += glm::dvec3(p);
    }
    const glm::dvec3 mean = sum / double(kCount), centroid = glm::dvec3(a + b + c) / 3.0;
    EXPECT_NEAR(mean.x, centroid.x, 5e-3);
    EXPECT_NEAR(mean.y, centroid.y, 5e-3);
    EXPECT_NEAR(mean.z, centroid.z, 5e-3);
}

} // namespace
