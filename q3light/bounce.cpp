#include "q3light/bounce.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>

#include <fmt/format.h>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "q3light/bounce_lights.h"
#include "q3light/sampling.h"

namespace q3l {

namespace {

// Rays per work item: a patch holding much of the power shoots many rays, split for the threads.
constexpr uint32_t kRaysPerTask = 512;
// Fixed-point power landing on a patch: integer sums are the same in any order, hence for any thread
// count. A ray's power is at most 2^30 quanta, so 2^33 rays per bounce cannot overflow.
constexpr double kQuantaPerMaxRay = 1073741824.0; // 2^30

// Stream tags, so that the shooting, gathering and ray-count streams of one patch are independent.
constexpr uint64_t kShootTag = 1, kGatherTag = 2, kRouletteTag = 3, kBounceLightTag = 4;

uint64_t patchStream(uint64_t seed, uint64_t tag, uint64_t patch, uint64_t bounce) {
    return sampling::hashCombine(sampling::hashCombine(sampling::hashCombine(seed, tag), patch), bounce);
}

bool finiteNonNegative(const glm::vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && v.x >= 0.0f && v.y >= 0.0f &&
           v.z >= 0.0f;
}

// Where a shot ray went: the patch it landed on (−1: none), the surface point it left and where it landed.
struct Landing {
    int target = -1;
    glm::vec3 from{0.0f}, at{0.0f};
};

// One ray of a patch's stream: a point uniform over the patch, a cosine-weighted direction about its
// surface.
Landing shootRay(const PatchSet& patches, const RayTracer& tracer, size_t patch,
                 const sampling::RayStream& stream, uint64_t streamSeed, uint32_t index) {
    const SurfaceSample sample =
        patches.samplePoint(patch, stream.position(index), sampling::hashCombine(streamSeed, index));
    const glm::vec3 dir = sampling::cosineDirection(sample.normal, stream.direction(index));
    Landing landing{-1, sample.position, glm::vec3(0.0f)};
    glm::vec3 origin = patches.rayOrigin(patch, sample);
    RayHit hit = tracer.intersect(origin, dir, RayTracer::kBeyondMapDistance);
    landing.target = patches.locate(origin, dir, hit);
    if (landing.target < 0 && hit.hit && !hit.sky) {
        // Landed on something without a patch facing it: a ray that slipped through a face it started in
        // the plane of, at the surface's edge. Try once more from a little inside.
        const SurfaceSample inside = patches.pulledInside(patch, sample);
        landing.from = inside.position;
        origin = patches.rayOrigin(patch, inside);
        hit = tracer.intersect(origin, dir, RayTracer::kBeyondMapDistance);
        landing.target = patches.locate(origin, dir, hit);
    }
    if (landing.target >= 0) landing.at = origin + dir * hit.t;
    return landing;
}

} // namespace

std::string BounceStats::summary() const {
    // Each bounce's unshot power; a long convergent run lists its first 8 and last 4.
    std::string perBounce;
    for (size_t b = 0; b < unshotPerBounce.size(); ++b) {
        if (unshotPerBounce.size() > 12 && b == 8) {
            perBounce += " …";
            b = unshotPerBounce.size() - 4;
        }
        perBounce += fmt::format("{}{:.3g}", b == 0 ? "" : " ", unshotPerBounce[b]);
    }
    const std::string cut = cutRays > 0 ? fmt::format(" ({:.1f} % cut as -fast cuts them)",
                                                      100.0 * double(cutRays) / double(rays))
                                        : std::string();
    return fmt::format("{} patches, {} bounces, {} rays{}, unshot power per bounce (of the emitted) [{}], "
                       "left {:.2e}, {:.2f} s; memory {:.0f} B per patch, {:.1f} B per luxel ({:.1f} MiB)",
                       patches, iterations, rays, cut, perBounce, unshotFraction, seconds,
                       patches > 0 ? double(patchBytes) / patches : 0.0,
                       luxels > 0 ? double(luxelBytes) / double(luxels) : 0.0,
                       double(patchBytes + luxelBytes) / 1048576.0);
}

BounceSettings bounceSettings(const LightOptions& options) {
    BounceSettings settings;
    // q3map2's -sunonly drops its bounce lights too (they are not suns).
    settings.maxBounces = options.sunOnly ? 0 : std::max(options.bounce.value(), 0);
    settings.bounceScale = effectiveBounceScale(options);
    settings.colorRatio = options.bounceColorRatio;
    settings.bounceOnly = options.bounceOnly;
    // -fast halves the rays (options.cpp): docs/performance.md measures 23.8 % of the mean indirect light as
    // RMS error at 32 rays against 17.5 % at 64 on oacmpdm5 (0.47 against 0.35 lightmap units), for 56 %
    // of the time.
    settings.raysPerPatch = options.bounceRays;
    settings.gatherRays = qualityTier(options).gatherRays;
    settings.patchSize = options.bouncePatch;
    settings.tolerance = double(options.bounceTolerance.value());
    settings.seed = BounceSettings::kDefaultSeed ^ uint64_t(options.bounceSeed.value());
    settings.fastCut = qualityTier(options).fast || options.fastBounce;
    settings.falloffTolerance = falloffTolerance(options);
    return settings;
}

glm::vec3 effectiveReflectance(const SurfaceMaterial& material, float bounceScale, float colorRatio) {
    // -bouncecolorratio: the texture's colour mixed with its grey, (r + g + b) / 3, as q3map2 mixes them.
    const glm::vec3& c = material.reflectance;
    const glm::vec3 coloured = c * colorRatio + glm::vec3((c.x + c.y + c.z) / 3.0f * (1.0f - colorRatio));
    return coloured * material.bounceScale * bounceScale * (562.5f / 255.0f);
}

glm::vec3 effectiveReflectance(const SurfaceMaterial& material, const LightOptions& options) {
    return effectiveReflectance(material, effectiveBounceScale(options), options.bounceColorRatio);
}

bool reflectsLight(const SurfaceMaterial& material) {
    return !material.sky && !material.translucent;
}

BounceSolution::BounceSolution(const Scene& scene, const RayTracer& tracer, const LightmapLayout& layout,
                               const PatchOptions& patchOptions)
    : scene_(&scene), tracer_(&tracer), patches_(scene, layout, patchOptions),
      indirect_(patches_.size(), glm::vec3(0.0f)), radiosity_(patches_.size(), glm::vec3(0.0f)) {}

uint64_t BounceSolution::pointSeed(const glm::vec3& point, const glm::vec3& normal) {
    uint64_t h = 0;
    for (float f : {point.x, point.y, point.z, normal.x, normal.y, normal.z})
        h = sampling::hashCombine(h, std::bit_cast<uint32_t>(f));
    return h;
}

glm::vec3 BounceSolution::radiosityAlong(const glm::vec3& origin, const glm::vec3& dir,
                                         const glm::vec3* normal, bool twoSided) const {
    const RayHit hit = tracer_->intersect(origin, dir, RayTracer::kBeyondMapDistance);
    const int patch = patches_.locate(origin, dir, hit);
    if (patch < 0) return glm::vec3(0.0f);
    if (fastCut_) {
        const glm::vec3 seen = origin + dir * hit.t;
        if (!fastCut_->keeps(fastCut_->pieceAt(size_t(patch), seen), origin, normal ? *normal : dir,
                             twoSided || !normal))
            return glm::vec3(0.0f);
    }
    return radiosity_[size_t(patch)];
}

glm::vec3 BounceSolution::indirectAt(const glm::vec3& point, const glm::vec3& normal, int rays) const {
    if (rays <= 0) return glm::vec3(0.0f);
    const sampling::RayStream stream(sampling::hashCombine(seed_, pointSeed(point, normal)));
    glm::vec3 sum(0.0f);
    // Cosine-weighted directions: the irradiance is the plain mean of the radiosity seen.
    for (int m = 0; m < rays; ++m)
        sum +=
            radiosityAlong(point, sampling::cosineDirection(normal, stream.direction(uint32_t(m))), &normal);
    return sum / float(rays);
}

std::vector<std::pair<int, double>> estimateFormFactors(const PatchSet& patches, const RayTracer& tracer,
                                                        size_t patch, int rays, uint64_t seed) {
    const uint64_t streamSeed = sampling::hashCombine(seed, patch);
    const sampling::RayStream stream(streamSeed);
    std::map<int, int> hits;
    for (int m = 0; m < rays; ++m) {
        const int target = shootRay(patches, tracer, patch, stream, streamSeed, uint32_t(m)).target;
        if (target >= 0) ++hits[target];
    }
    std::vector<std::pair<int, double>> out;
    for (const auto& [target, count] : hits)
        out.emplace_back(target, double(count) / double(rays));
    return out;
}

namespace {

// What the solver keeps per patch besides the PatchSet (B each): reflectance, collects, unshot,
// fixed-point landings, ray count, and the solution's indirect light and radiosity.
constexpr size_t kSolverBytesPerPatch = sizeof(glm::vec3) * 4 + sizeof(int64_t) * 3 + sizeof(uint32_t) + 1;

// The effective reflectance of every patch (0 for surfaces that reflect nothing). Throws for r >= 1.
std::vector<glm::vec3> patchReflectance(const Scene& scene, const PatchSet& patches,
                                        const BounceSettings& settings) {
    std::vector<glm::vec3> reflectance(patches.size(), glm::vec3(0.0f));
    for (size_t p = 0; p < patches.size(); ++p) {
        const SurfaceMaterial& material = scene.materials[size_t(patches[p].surface)];
        if (!reflectsLight(material)) continue;
        const glm::vec3 r = effectiveReflectance(material, settings.bounceScale, settings.colorRatio);
        if (!(r.x < 1.0f && r.y < 1.0f && r.z < 1.0f) && settings.maxBounces > 0)
            throw std::runtime_error(fmt::format(
                "shader {}: effective reflectance ({:.4f} {:.4f} {:.4f}) >= 1 (reflectance × "
                "q3map_bounceScale {} × "
                "-bouncescale {} × 562.5/255): the bounces would not converge; lower q3map_bounceScale or "
                "-bouncescale",
                material.shaderName, r.x, r.y, r.z, material.bounceScale, settings.bounceScale));
        reflectance[p] = finiteNonNegative(r) ? r : glm::vec3(0.0f);
    }
    return reflectance;
}

// Patches too small to expect min(minLandings, raysPerPatch / 4) first-bounce landings (slivers, tiny
// plates: their share of the area times the first bounce's rays) would be speckled by the few that land:
// they do not collect landings (the little power that lands on them is dropped) and gather instead. The
// choice is made a priori, by area, so that neither estimate is biased by it.
std::vector<uint8_t> collectingPatches(const PatchSet& patches, const BounceSettings& settings) {
    double totalArea = 0.0;
    for (size_t p = 0; p < patches.size(); ++p)
        totalArea += patches[p].area;
    const double raysPerPatch = double(std::max(settings.raysPerPatch, 1));
    const double minLandings = std::min(settings.minLandings, raysPerPatch / 4.0);
    std::vector<uint8_t> collects(patches.size(), 0);
    for (size_t p = 0; p < patches.size(); ++p)
        collects[p] = patches[p].receives &&
                      raysPerPatch * double(patches.size()) * patches[p].area / totalArea >= minLandings;
    return collects;
}

// Per grid and luxel, per-patch values interpolated as the luxels take them (PatchSet::interpolate).
std::vector<std::vector<glm::vec3>> luxelsFromPatches(const PatchSet& patches,
                                                      const std::vector<glm::vec3>& perPatch) {
    const LightmapLayout& layout = patches.layout();
    std::vector<std::vector<glm::vec3>> out(layout.grids.size());
    tbb::parallel_for(size_t(0), layout.grids.size(), [&](size_t g) {
        const LuxelGrid& grid = layout.grids[g];
        out[g].resize(size_t(grid.width) * size_t(grid.height));
        for (int j = 0; j < grid.height; ++j)
            for (int i = 0; i < grid.width; ++i)
                out[g][grid.index(i, j)] = patches.interpolate(g, i, j, perPatch);
    });
    return out;
}

// The stochastic Jacobi iteration: shoots the unshot light (per patch, 0–255 units; E on entry) bounce by
// bounce into `indirect` until settings.maxBounces or the tolerance; on return `unshot` holds the last
// bounce's light. Fills stats.iterations, rays, unshotPerBounce, unshotFraction.
void shootBounces(const PatchSet& patches, const RayTracer& tracer, const std::vector<glm::vec3>& reflectance,
                  const std::vector<uint8_t>& collects, const FastBounceCut* firstCut,
                  const BounceSettings& settings, std::vector<glm::vec3>& unshot,
                  std::vector<glm::vec3>& indirect, BounceStats& stats) {
    const size_t count = patches.size();
    const Scene& scene = patches.scene();
    std::atomic<uint64_t> cutRays{0};
    std::vector<std::atomic<int64_t>> landed(3 * count);
    std::vector<uint32_t> rayCount(count);
    // The unshot power of a patch, per channel (0–255 units × square map units).
    auto powerOf = [&](size_t p) {
        return patches[p].area * glm::dvec3(reflectance[p]) * glm::dvec3(unshot[p]);
    };
    auto unshotPower = [&] {
        double total = 0.0; // in patch order: the same sum for any thread count
        for (size_t p = 0; p < count; ++p) {
            const glm::dvec3 power = powerOf(p);
            total += power.x + power.y + power.z;
        }
        return total;
    };
    double firstPower = 0.0;
    for (int bounce = 1; bounce <= settings.maxBounces; ++bounce) {
        const auto bounceStart = std::chrono::steady_clock::now();
        const double total = unshotPower();
        if (bounce == 1) firstPower = total;
        if (!(firstPower > 0.0) || !std::isfinite(total) || total <= settings.tolerance * firstPower) break;

        // Rays in proportion to power, so that every ray of the bounce carries the same power; the
        // fractional ray of each patch is shot with that probability (unbiased).
        const double rays = double(std::max(settings.raysPerPatch, 1)) * double(count) * (total / firstPower);
        // A patch's expected rays, and each ray's power: its unshot power over them.
        auto expectedRays = [&](const glm::dvec3& power) {
            const double share = power.x + power.y + power.z;
            return share > 0.0 ? rays * share / total : 0.0;
        };
        double maxRayPower = 0.0;
        std::vector<std::pair<uint32_t, uint32_t>> tasks; // (patch, first ray)
        for (size_t p = 0; p < count; ++p) {
            const glm::dvec3 power = powerOf(p);
            const double expected = expectedRays(power);
            const double whole = std::floor(expected);
            const double u =
                sampling::unitFromHash(patchStream(settings.seed, kRouletteTag, p, uint64_t(bounce)));
            rayCount[p] = uint32_t(std::min(whole + (u < expected - whole ? 1.0 : 0.0), 4.0e9));
            if (rayCount[p] == 0) continue;
            const glm::dvec3 rayPower = power / expected;
            maxRayPower = std::max({maxRayPower, rayPower.x, rayPower.y, rayPower.z});
            for (uint32_t first = 0; first < rayCount[p]; first += kRaysPerTask)
                tasks.emplace_back(uint32_t(p), first);
            stats.rays += rayCount[p];
        }
        const double quantum = maxRayPower > 0.0 ? maxRayPower / kQuantaPerMaxRay : 1.0;
        // q3map2 cuts each bounce's lights anew from the light they re-emit (fast_bounce.h); where they
        // cut as the first bounce's did, the first cut serves.
        std::optional<FastBounceCut> laterCut;
        if (firstCut && bounce > 1) {
            const std::vector<std::vector<glm::vec3>> emitted = luxelsFromPatches(patches, unshot);
            if (!firstCut->cutsAsFor(scene, patches, settings.bounceScale, emitted))
                laterCut.emplace(scene, patches, settings.bounceScale, settings.falloffTolerance, &emitted);
        }
        const FastBounceCut* cut = laterCut ? &*laterCut : firstCut;
        for (auto& a : landed)
            a.store(0, std::memory_order_relaxed);

        tbb::parallel_for(
            tbb::blocked_range<size_t>(0, tasks.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
                for (size_t t = r.begin(); t != r.end(); ++t) {
                    const auto [p, first] = tasks[t];
                    const uint64_t streamSeed = patchStream(settings.seed, kShootTag, p, uint64_t(bounce));
                    const sampling::RayStream stream(streamSeed);
                    const glm::dvec3 power = powerOf(p);
                    const glm::dvec3 rayPower = power / expectedRays(power);
                    const int64_t quanta[3] = {std::llround(rayPower.x / quantum),
                                               std::llround(rayPower.y / quantum),
                                               std::llround(rayPower.z / quantum)};
                    const uint32_t end = std::min(rayCount[p], first + kRaysPerTask);
                    uint64_t cutHere = 0;
                    for (uint32_t m = first; m < end; ++m) {
                        const Landing landing = shootRay(patches, tracer, p, stream, streamSeed, m);
                        const int target = landing.target;
                        if (target < 0 || !collects[size_t(target)]) continue;
                        if (cut) {
                            const RadiosityPatch& receiver = patches[size_t(target)];
                            if (!cut->keeps(cut->pieceAt(p, landing.from), landing.at, receiver.normal,
                                            scene.materials[size_t(receiver.surface)].twoSided)) {
                                ++cutHere;
                                continue;
                            }
                        }
                        for (int c = 0; c < 3; ++c)
                            landed[3 * size_t(target) + size_t(c)].fetch_add(quanta[c],
                                                                             std::memory_order_relaxed);
                    }
                    cutRays.fetch_add(cutHere, std::memory_order_relaxed);
                }
            });

        for (size_t p = 0; p < count; ++p) {
            const glm::dvec3 arrived(double(landed[3 * p].load()), double(landed[3 * p + 1].load()),
                                     double(landed[3 * p + 2].load()));
            const glm::vec3 light = glm::vec3(arrived * quantum / patches[p].area);
            unshot[p] = finiteNonNegative(light) ? light : glm::vec3(0.0f);
            indirect[p] += unshot[p];
        }
        stats.iterations = bounce;
        stats.unshotPerBounce.push_back(total / firstPower);
        spdlog::debug("bounce {}: {:.0f} rays, unshot power {:.3e} of the first bounce's, {:.2f} s", bounce,
                      rays, total / firstPower,
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - bounceStart).count());
    }
    stats.unshotFraction = firstPower > 0.0 ? unshotPower() / firstPower : 0.0;
    stats.cutRays += cutRays.load();
}

// Adds the solved indirect light to the luxels: interpolated between patch centres; grids too thin for
// any patch gather per luxel.
void addIndirectToLuxels(const BounceSolution& solution, const Scene& scene, const LightmapLayout& layout,
                         int gatherRays, LuxelLight& luxels, BounceStats& stats);

// q3map2's bounce lights of the solved radiosity (bounce_lights.h): the cut's pieces, or without -fast
// pieces cut for that alone.
LightSet bounceLights(const Scene& scene, const PatchSet& patches, const FastBounceCut* cut,
                      const LuxelLight& luxels, std::span<const glm::vec3> radiosity,
                      const BounceSettings& settings) {
    std::optional<FastBounceCut> lookup;
    if (!cut)
        lookup.emplace(scene, patches, settings.bounceScale, settings.falloffTolerance, &luxels.perGrid);
    return bounceLightSet(scene, patches, cut ? *cut : *lookup, radiosity,
                          settings.fastCut ? settings.falloffTolerance : QualityTier{}.cutoff,
                          settings.fastCut);
}

} // namespace

BounceSolution solveBounce(const Scene& scene, const RayTracer& tracer, const LightmapLayout& layout,
                           LuxelLight& luxels, const BounceSettings& settings, BounceStats& stats) {
    const auto start = std::chrono::steady_clock::now();
    BounceSolution solution(scene, tracer, layout, PatchOptions{settings.patchSize});
    solution.seed_ = settings.seed;
    const PatchSet& patches = solution.patches_;
    const size_t count = patches.size();
    stats.patches = int(count);
    {
        int nearSolid = 0, buried = 0, receivers = 0;
        for (const RadiosityPatch& p : patches.patches()) {
            nearSolid += p.nearSolid;
            buried += p.partlyBuried;
            receivers += p.receives;
        }
        spdlog::debug(
            "bounce: {} patches in {:.2f} s: {} receive rays, {} start near solid, {} partly buried", count,
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), receivers,
            nearSolid, buried);
    }
    if (luxels.perGrid.size() != layout.grids.size())
        throw std::invalid_argument("bounce: the luxel light does not match the lightmap layout");

    const std::vector<glm::vec3> reflectance = patchReflectance(scene, patches, settings);
    const std::vector<uint8_t> collects = collectingPatches(patches, settings);
    // The direct light E of every patch, kept in `radiosity` until the end; `unshot` starts as E.
    std::vector<glm::vec3>& radiosity = solution.radiosity_;
    for (size_t p = 0; p < count; ++p)
        radiosity[p] = patches.meanOverPatch(p, luxels.perGrid[size_t(patches[p].grid)]);
    std::vector<glm::vec3> unshot = radiosity;
    std::vector<glm::vec3>& indirect = solution.indirect_;
    if (settings.fastCut)
        solution.fastCut_.emplace(scene, patches, settings.bounceScale, settings.falloffTolerance,
                                  &luxels.perGrid);
    const FastBounceCut* cut = solution.fastCut_ ? &*solution.fastCut_ : nullptr;
    shootBounces(patches, tracer, reflectance, collects, cut, settings, unshot, indirect, stats);
    const bool capped = stats.iterations == settings.maxBounces;

    // What each patch radiates for gathering: N − 1 bounces of its own, so a gathering point gets N.
    for (size_t p = 0; p < count; ++p)
        radiosity[p] =
            stats.iterations > 0
                ? reflectance[p] * (radiosity[p] + indirect[p] - (capped ? unshot[p] : glm::vec3(0.0f)))
                : glm::vec3(0.0f);
    if (stats.iterations > 0)
        solution.lights_ = bounceLights(scene, patches, cut, luxels, radiosity, settings);
    const PatchMemory memory = patches.memory();
    spdlog::debug("bounce: patch tables {:.1f} MiB, solver {:.1f} MiB, luxel tables {:.1f} MiB",
                  double(memory.patchBytes) / 1048576.0, double(count * kSolverBytesPerPatch) / 1048576.0,
                  double(memory.luxelBytes) / 1048576.0);
    stats.patchBytes = memory.patchBytes + count * kSolverBytesPerPatch + (cut ? cut->bytes() : 0) +
                       solution.lights_.areas.capacity() * sizeof(AreaLight);
    stats.luxelBytes = memory.luxelBytes;
    for (const LuxelGrid& grid : layout.grids)
        stats.luxels += uint64_t(grid.width) * uint64_t(grid.height);
    { // the solver's arrays go before the gathers
        std::vector<glm::vec3>().swap(unshot);
    }

    // Surfaces rays cannot land on (patches without shadows, translucent ones) and the tiny patches above
    // gather their light instead: G cosine-weighted rays from points over the patch, each seeing the
    // radiosity of the patch it hits, N bounces like the others.
    const int gatherRays = std::max(settings.gatherRays, 1);
    std::vector<uint32_t> gatherers;
    for (size_t p = 0; p < count; ++p)
        if (!collects[p]) gatherers.push_back(uint32_t(p));
    // Of them, those on surfaces out of the tracer (patch meshes without -patchshadows) are lit as q3map2
    // lights them, by its bounce lights (bounce_lights.h): no ray can see those surfaces, so what they
    // send to each other reaches them that way only, and what q3map2 gives them is its lights' light.
    const std::vector<uint8_t> traced = tracedSurfaces(patches);
    std::vector<uint32_t> rayGatherers, lightGatherers;
    for (uint32_t p : gatherers)
        (traced[size_t(patches[p].surface)] ? rayGatherers : lightGatherers).push_back(p);
    if (stats.iterations > 0) {
        tbb::parallel_for(size_t(0), rayGatherers.size(), [&](size_t k) {
            const uint32_t p = rayGatherers[k];
            const bool twoSided = scene.materials[size_t(patches[p].surface)].twoSided;
            const uint64_t streamSeed = patchStream(settings.seed, kGatherTag, p, 0);
            const sampling::RayStream stream(streamSeed);
            glm::vec3 sum(0.0f);
            for (int m = 0; m < gatherRays; ++m) {
                const SurfaceSample sample = patches.samplePoint(
                    p, stream.position(uint32_t(m)), sampling::hashCombine(streamSeed, uint64_t(m)));
                const glm::vec3 origin = patches.rayOrigin(p, sample);
                sum += solution.radiosityAlong(
                    origin, sampling::cosineDirection(sample.normal, stream.direction(uint32_t(m))),
                    &sample.normal, twoSided);
            }
            indirect[p] = sum / float(gatherRays);
        });
        stats.rays += uint64_t(rayGatherers.size()) * uint64_t(gatherRays);
        stats.rays += addBounceLightsToGatherers(scene, tracer, patches, solution.lights_, traced,
                                                 rayGatherers, lightGatherers,
                                                 patchStream(settings.seed, kBounceLightTag, 0, 0), indirect);
        spdlog::debug("bounce: {} patches gathered {} rays each, {} lit by {} bounce lights, at {:.2f} s",
                      rayGatherers.size(), gatherRays, lightGatherers.size(), solution.lights_.areas.size(),
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    addIndirectToLuxels(solution, scene, layout, gatherRays, luxels, stats);
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return solution;
}

namespace {

void addIndirectToLuxels(const BounceSolution& solution, const Scene& scene, const LightmapLayout& layout,
                         int gatherRays, LuxelLight& luxels, BounceStats& stats) {
    if (stats.iterations == 0) return;
    const PatchSet& patches = solution.patches();
    std::span<const glm::vec3> indirect = solution.indirect();
    std::vector<uint64_t> luxelGatherRays(layout.grids.size(), 0);
    tbb::parallel_for(size_t(0), layout.grids.size(), [&](size_t g) {
        const LuxelGrid& grid = layout.grids[g];
        std::vector<glm::vec3>& light = luxels.perGrid[g];
        if (light.size() != size_t(grid.width) * size_t(grid.height)) return;
        const GridBlocks& blocks = patches.blocks(g);
        const bool anyPatch = !blocks.empty();
        for (int j = 0; j < grid.height; ++j)
            for (int i = 0; i < grid.width; ++i) {
                const size_t k = grid.index(i, j);
                const bool ring = grid.ring(i, j);
                if (!grid.mapped[k] && !ring) continue;
                glm::vec3 add;
                if (anyPatch) {
                    add = patches.interpolate(g, i, j, indirect);
                } else {
                    const glm::vec3 point = liftSamplePoint(
                        scene, ring ? grid.latticeCentre(i, j) : grid.position[k], grid.normal[k]);
                    add = solution.indirectAt(point, grid.normal[k], gatherRays);
                    luxelGatherRays[g] += uint64_t(gatherRays);
                }
                if (finiteNonNegative(add)) light[k] += add;
            }
    });
    for (uint64_t n : luxelGatherRays)
        stats.rays += n;
}

} // namespace

} // namespace q3l
