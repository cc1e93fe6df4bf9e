// Hashes and sampling, one module (after pbrt-v4's util/hash and util/sampling): integer mixes and the
// FNV-1a byte hash, hashes as uniform numbers, scrambled low-discrepancy sequences, cosine-weighted
// hemisphere directions and uniform points on triangles. Everything is a pure function of its inputs, so
// a ray's samples depend only on what it lights (a patch and bounce, a luxel, a vertex) and the seed,
// never on the thread that traces it.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <numbers>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace q3l::sampling {

// SplitMix64 finaliser: a bijective 64-bit mix, used to derive independent streams from (seed, ids).
constexpr uint64_t mix64(uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

constexpr uint64_t hashCombine(uint64_t seed, uint64_t value) {
    return mix64(seed ^ mix64(value));
}

// A bijective 32-bit mix (well mixed bits from small integers), for the jitter of dirt and floodlight.
constexpr uint32_t mix32(uint32_t x) {
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}

// MurmurHash3's 64-bit finaliser (fmix64): a bijective mix that spreads every input bit over the output.
constexpr uint64_t fmix64(uint64_t h) {
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ull;
    h ^= h >> 33;
    return h;
}

// FNV-1a, 64 bits: `h` (kFnvOffset to start) folded with `size` bytes.
inline constexpr uint64_t kFnvOffset = 0xcbf29ce484222325ull;
inline uint64_t fnv1a64(uint64_t h, const void* data, size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < size; ++i)
        h = (h ^ bytes[i]) * 0x100000001b3ull;
    return h;
}

// A 64-bit hash as a uniform number in [0, 1).
inline double unitFromHash(uint64_t h) {
    return double(h >> 11) * 0x1.0p-53;
}

// The top 24 bits of a 32-bit hash as a uniform float in [0, 1) (exactly representable, strictly below 1).
inline float unitFloat(uint32_t bits) {
    return float(bits >> 8) / 16777216.0f;
}

// A 64-bit key as a uniform float in [0, 1): its SplitMix64 mix, top 24 bits.
inline float unitFloatFromKey(uint64_t key) {
    return unitFloat(uint32_t(mix64(key) >> 32));
}

// The Sobol sequence's first four dimensions (primitive polynomials x + 1, x² + x + 1, x³ + x + 1 after the
// van der Corput dimension; initial direction numbers 1; 1, 3; 1, 3, 1, as in Joe and Kuo's tables). Any
// aligned power-of-two run of points is a (t, m, 4)-net; of its 2D projections used here, dimensions 0-1
// form a (0, m, 2)-net, dimensions 2-3 only a (t, m, 2)-net of small t (each of the two alone is stratified).
class Sobol4 {
  public:
    Sobol4() {
        for (int i = 0; i < 32; ++i)
            direction_[0][i] = 1u << (31 - i);
        initialise(1, 1, 0, {1});
        initialise(2, 2, 1, {1, 3});
        initialise(3, 3, 1, {1, 3, 1});
    }
    uint32_t sample(int dimension, uint32_t index) const {
        uint32_t result = 0;
        for (; index != 0; index &= index - 1) // one XOR per set bit
            result ^= direction_[dimension][std::countr_zero(index)];
        return result;
    }
    static const Sobol4& instance() {
        static const Sobol4 table; // immutable once built
        return table;
    }

  private:
    // Direction numbers of a dimension whose primitive polynomial has degree s and interior coefficients a.
    void initialise(int dimension, int s, uint32_t a, std::initializer_list<uint32_t> m) {
        uint32_t* v = direction_[dimension];
        int i = 0;
        for (uint32_t mi : m) {
            v[i] = mi << (31 - i);
            ++i;
        }
        for (; i < 32; ++i) {
            v[i] = v[i - s] ^ (v[i - s] >> s);
            for (int k = 1; k < s; ++k)
                if ((a >> (s - 1 - k)) & 1u) v[i] ^= v[i - k];
        }
    }
    uint32_t direction_[4][32] = {};
};

// Four-dimensional randomised quasi-random points for one (patch, bounce) stream: the 4D Sobol sequence
// with a random digital shift per dimension (XOR, which keeps the net property and makes every point
// uniform over [0, 1)^4, hence the estimates unbiased). Dimensions 0–1 for the direction, 2–3 for the
// position (one joint sequence: two independent 2D sequences with the same index would correlate).
class RayStream {
  public:
    explicit RayStream(uint64_t streamSeed) : sobol_(&Sobol4::instance()) {
        for (int d = 0; d < 4; ++d)
            shift_[d] = uint32_t(mix64(streamSeed + uint64_t(d)) >> 32);
    }
    glm::vec2 direction(uint32_t index) const { return {value(0, index), value(1, index)}; }
    glm::vec2 position(uint32_t index) const { return {value(2, index), value(3, index)}; }

  private:
    float value(int dimension, uint32_t index) const {
        return unitFloat(sobol_->sample(dimension, index) ^ shift_[dimension]);
    }
    const Sobol4* sobol_;
    uint32_t shift_[4];
};

// Two unit vectors completing a right-handed orthonormal basis with unit `n` (Duff et al. 2017: no
// branch on a cut-off, continuous except at n.z = 0 exactly).
inline void orthonormalBasis(const glm::vec3& n, glm::vec3& tangent, glm::vec3& bitangent) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float b = n.x * n.y * a;
    tangent = glm::vec3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    bitangent = glm::vec3(b, sign + n.y * n.y * a, -n.y);
}

// The other frame about unit `n`: t = normalize(up × n) with up the z axis (the x axis where |n.z| ≥ 0.9),
// b = n × t. A branch at the cut-off, but each pass that took its directions or moves from it (dirt's
// cones, a sun's jitter, deluxe's fallback, a patch luxel's nudges) keeps them as they were.
inline void upVectorFrame(const glm::vec3& n, glm::vec3& t, glm::vec3& b) {
    const glm::vec3 up = std::abs(n.z) < 0.9f ? glm::vec3(0.0f, 0.0f, 1.0f) : glm::vec3(1.0f, 0.0f, 0.0f);
    t = glm::normalize(glm::cross(up, n));
    b = glm::cross(n, t);
}

// Cosine-weighted direction about unit `n` (density cosθ / π) from a uniform point of the square:
// the square's area maps to the projected solid angle, so a stratified u stays stratified in the disc.
inline glm::vec3 cosineDirection(const glm::vec3& n, glm::vec2 u) {
    glm::vec3 t, b;
    orthonormalBasis(n, t, b);
    const float radius = std::sqrt(u.x);
    const float phi = 2.0f * std::numbers::pi_v<float> * u.y;
    const float z = std::sqrt(std::max(0.0f, 1.0f - u.x));
    return glm::normalize(t * (radius * std::cos(phi)) + b * (radius * std::sin(phi)) + n * z);
}

// Uniform direction on the whole sphere (for gathering at points without a surface).
inline glm::vec3 sphereDirection(glm::vec2 u) {
    const float z = 1.0f - 2.0f * u.x;
    const float radius = std::sqrt(std::max(0.0f, 1.0f - z * z));
    const float phi = 2.0f * std::numbers::pi_v<float> * u.y;
    return {radius * std::cos(phi), radius * std::sin(phi), z};
}

// Uniform point of triangle (a, b, c) from a uniform point of the square.
inline glm::vec3 trianglePoint(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c, glm::vec2 u) {
    const float s = std::sqrt(u.x);
    return a * (1.0f - s) + b * (s * (1.0f - u.y)) + c * (s * u.y);
}

} // namespace q3l::sampling
