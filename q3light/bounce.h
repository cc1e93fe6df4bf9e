// Radiosity: interreflected light by Monte Carlo form factors.
//
// The surfaces are cut into patches (luxel blocks, radiosity_patches.h). In light-arriving units (the
// 0–255 luxel units of direct light) the light L_i that reaches patch i solves
//     L_i = E_i + Σ_j F_ij r_j L_j,
// with E_i the direct light the patch received (the mean of its luxels), r_j the effective reflectance of
// patch j (it re-emits r_j L_j) and F_ij the form factor from i to j. The system is solved per colour
// channel by stochastic Jacobi iteration, one bounce per iteration: each patch shoots its unshot power
// A_j r_j ΔL_j with cosine-weighted rays (so a ray lands on i with probability F_ji) and the power landing
// on i, over A_i, is the next bounce's ΔL_i (A_j F_ji = A_i F_ij). Rays go where the unshot power is: every
// ray of a bounce carries the same power. The indirect light is interpolated back to the luxels between
// patch centres and added to their direct light. See docs/radiosity.md.
//
// Effective reflectance (q3map2 units): r = ρ · q3map_bounceScale · bounceScale · 562.5 / 255
// (= 0.5515 ρ with the default bounceScale 0.25; q3map2's -bouncescale F multiplies it: 1.81333 gives r = ρ).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>

#include "q3light/direct.h"
#include "q3light/fast_bounce.h"
#include "q3light/lightmap_alloc.h"
#include "q3light/lights.h"
#include "q3light/options.h"
#include "q3light/radiosity_patches.h"
#include "q3light/sampling.h"
#include "q3light/scene.h"
#include "q3light/trace_embree.h"

namespace q3l {

struct BounceSettings {
    int maxBounces = 0; // -bounce N: at most N bounces (0: none)
    // Defaults from bench/bounce_bench (docs/performance.md): one luxel per patch at the default sample
    // size is the most accurate for a given time on real maps; 64 rays keep -bounce near q3map2's time.
    int raysPerPatch = 64;   // first-bounce rays per patch on average (later bounces: in proportion to power)
    float patchSize = 16.0f; // map units per patch side (see PatchOptions)
    // -bouncetolerance: stop when the unshot power falls below this fraction of the emitted power (what
    // the surfaces first re-emit, Σ A r E: the first bounce's).
    double tolerance = 1e-4;
    int gatherRays = 64; // rays per patch of surfaces that rays cannot land on (gathered instead)
    // Patches expected to catch fewer first-bounce rays than min(this, raysPerPatch / 4) (raysPerPatch ×
    // patches × their share of the area) gather instead: tiny patches and slivers would be speckled by a
    // few landings. 0: none.
    double minLandings = 64.0;
    float bounceScale = 0.25f; // -bouncescale
    float colorRatio = 1.0f;   // -bouncecolorratio: 1 the texture's colour, 0 its grey
    bool bounceOnly = false;   // -bounceonly: the lightmaps keep the bounced light alone (lightBounce)
    // -fast, -faster, -fastbounce: q3map2's -fast cut-off of bounced light (fast_bounce.h): a ray between
    // two surfaces counts only where q3map2 keeps that bounce light's contribution, F · value above
    // `falloffTolerance` (0–255 units).
    bool fastCut = false;
    float falloffTolerance = 1.0f;
    uint64_t seed = kDefaultSeed; // all patch streams derive from it (-bounceseed N: kDefaultSeed ^ N)
    static constexpr uint64_t kDefaultSeed = 0x7133'6c69'6768'7400ull;
};

// The settings for the command line's options (-bounce, -bouncescale, -bouncerays, -bouncepatch,
// -bouncetolerance, -bounceseed).
BounceSettings bounceSettings(const LightOptions& options);

struct BounceStats {
    int patches = 0;
    int iterations = 0;   // bounces done
    uint64_t rays = 0;    // form-factor and gather rays
    uint64_t cutRays = 0; // of them, shot rays whose landing the -fast cut-off dropped (gathers not counted)
    double unshotFraction = 0; // unshot power left / first-bounce power, at the stop
    // Per bounce done: the unshot power it shot, over the first bounce's (the emitted power): 1, then
    // about r̄^(b−1).
    std::vector<double> unshotPerBounce;
    // Memory: what the patches and the solver hold (bytes), and the bounce's per-luxel tables.
    uint64_t patchBytes = 0, luxelBytes = 0, luxels = 0;
    double seconds = 0;
    std::string summary() const;
};

// The solved radiosity: per patch the indirect light it received and what it radiates, for gathering at
// other points. Holds references to the scene, tracer and layout it was solved on: they must outlive it.
class BounceSolution {
  public:
    BounceSolution(const Scene& scene, const RayTracer& tracer, const LightmapLayout& layout,
                   const PatchOptions& patchOptions);

    const PatchSet& patches() const { return patches_; }
    // Per patch: indirect light that arrived (bounces 1..N), 0–255 units.
    std::span<const glm::vec3> indirect() const { return indirect_; }
    // Per patch: what it radiates toward other points, r (E + bounces 1..N−1), so that a point gathering
    // from it gets N bounces like the patches do.
    std::span<const glm::vec3> radiosity() const { return radiosity_; }

    // q3map2's bounce lights of this solution (bounce_lights.h): what vertex-lit surfaces are lit by.
    const LightSet& lights() const { return lights_; }

    // Indirect light arriving at `point` (a sample point already lifted off its surface) on a surface with
    // unit `normal`, 0–255 units: the mean radiosity of the patches that `rays` cosine-weighted rays
    // land on. Deterministic (the stream is seeded by the point and normal); thread-safe.
    glm::vec3 indirectAt(const glm::vec3& point, const glm::vec3& normal, int rays = 64) const;

    // For the light grid: calls visit(direction, colour) for `rays` uniform directions over the sphere,
    // where colour × max(0, n·direction) summed over the calls is the indirect light a surface with
    // normal n at `point` would get (colour = 4 B / rays, B the radiosity seen that way).
    template <typename Visit> void forEachIncoming(const glm::vec3& point, int rays, Visit&& visit) const;

  private:
    friend BounceSolution solveBounce(const Scene&, const RayTracer&, const LightmapLayout&, LuxelLight&,
                                      const BounceSettings&, BounceStats&);
    // The radiosity of what a ray from `origin` (a point of a surface with unit `*normal`, or with no
    // normal a grid point, which faces every ray) along `dir` sees first; 0 where the -fast cut-off drops
    // it. The same convention as the direct pass's area lights (null: a grid cell).
    glm::vec3 radiosityAlong(const glm::vec3& origin, const glm::vec3& dir, const glm::vec3* normal,
                             bool twoSided = false) const;
    static uint64_t pointSeed(const glm::vec3& point, const glm::vec3& normal);

    const Scene* scene_;
    const RayTracer* tracer_;
    PatchSet patches_;
    std::optional<FastBounceCut> fastCut_; // with settings.fastCut
    std::vector<glm::vec3> indirect_, radiosity_;
    LightSet lights_;
    uint64_t seed_ = 0;
};

// Solves the radiosity on `luxels` (direct light in, direct + indirect out) for at most
// settings.maxBounces bounces. Throws std::runtime_error naming the shader when an effective reflectance
// is >= 1 (the bounces would not converge). Deterministic for any thread count.
BounceSolution solveBounce(const Scene& scene, const RayTracer& tracer, const LightmapLayout& layout,
                           LuxelLight& luxels, const BounceSettings& settings, BounceStats& stats);

// The effective reflectance r of a material, per channel (see the header comment).
glm::vec3 effectiveReflectance(const SurfaceMaterial& material, float bounceScale, float colorRatio = 1.0f);
glm::vec3 effectiveReflectance(const SurfaceMaterial& material, const LightOptions& options);
// Whether a surface re-emits light at all: sky and translucent surfaces do not.
bool reflectsLight(const SurfaceMaterial& material);

// Monte Carlo form factors from one patch: `rays` rays from points uniform over the patch, cosine-weighted
// about the surface (the solver's own sampling, stream `seed`); F_ij ≈ (rays landing on j) / rays.
// Returns (j, F_ij) for every patch hit, ascending j. The standard error of F_ij is about
// sqrt(F_ij (1 − F_ij) / rays) (less: the points are stratified).
std::vector<std::pair<int, double>> estimateFormFactors(const PatchSet& patches, const RayTracer& tracer,
                                                        size_t patch, int rays, uint64_t seed);

// ---- template implementation ----

template <typename Visit>
void BounceSolution::forEachIncoming(const glm::vec3& point, int rays, Visit&& visit) const {
    if (rays <= 0) return;
    const sampling::RayStream stream(sampling::hashCombine(seed_, pointSeed(point, glm::vec3(0.0f))));
    const float share = 4.0f / float(rays);
    for (int m = 0; m < rays; ++m) {
        const glm::vec3 dir = sampling::sphereDirection(stream.direction(uint32_t(m)));
        const glm::vec3 b = radiosityAlong(point, dir, nullptr);
        if (b.x + b.y + b.z > 0.0f) visit(dir, b * share);
    }
}

} // namespace q3l
