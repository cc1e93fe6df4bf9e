// Radiosity benchmark: sweeps the rays per patch and the patch size of the bounce solver on a real map
// (OpenArena's oacmpdm5, relit from its shipped BSP made unlit and its .map source) and on the
// cornell_bright test map, and measures the wall time of the bounce phase and the RMS error of the
// lightmaps against a converged reference. Prints the figures and writes them as CSV; not a test.
//
//   bounce_bench [--out DIR] [--maps oacmpdm5,cornell_bright] [--bounces N] [--threads N] [--quick]
//
// The reference (1-luxel patches, many rays, two seeds) is computed once per map and bounce count and
// cached in DIR (default: <build>/bench-bounce). The error is the RMS over the luxels, each weighted by the
// area of the surface it covers (buried luxels, inside brushes, count 0), of the lightmap (direct +
// indirect) against the reference. With two independent references A and B the reference (A + B) / 2 has
// a noise variance of mean((A − B)²) / 4, which is subtracted from each configuration's mean squared error
// ("corrected" RMS): what remains is the configuration's own error.
// See docs/performance.md.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include "bsp/bsp.h"
#include "bsp/filesystem.h"
#include "q3light/bounce.h"
#include "q3light/lightmap_alloc.h"
#include "q3light/options.h"
#include "q3light/pipeline.h"

namespace fs = std::filesystem;

namespace {

constexpr const char* kOpenArena = "/usr/share/games/openarena";

// A map run through q3light's stages up to the direct light (q3l::LightCompile, as q3light runs it with
// -bounce), ready for the bounce stage with each configuration's settings.
struct Map {
    std::string name;
    std::unique_ptr<q3l::LightCompile> compile;
    double directSeconds = 0;
    const q3l::Scene& scene() const { return compile->scene(); }
    const q3l::LightmapLayout& layout() const { return compile->result().layout; }
    const q3l::LuxelLight& direct() const { return compile->result().luxels; }
};

double secondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Writes maps/NAME.bsp (unlit) and maps/NAME.map from the OpenArena pk3s into `dir`; returns the .map path.
std::string extractOpenArenaMap(const std::string& name, const fs::path& dir) {
    const bsp::FileSystem oa(bsp::FileSystemOptions{{kOpenArena}, "baseoa", ""});
    const auto bspBytes = oa.read("maps/" + name + ".bsp");
    const auto mapBytes = oa.read("sources/maps/" + name + ".map");
    if (!bspBytes || !mapBytes)
        throw std::runtime_error(name + ": not in the OpenArena data at " + kOpenArena);
    fs::create_directories(dir / "maps");
    bsp::Bsp b = bsp::parseBsp(*bspBytes, name);
    bsp::makeUnlit(b);
    bsp::writeBspAtomic(b, (dir / "maps" / (name + ".bsp")).string());
    std::ofstream((dir / "maps" / (name + ".map")).string(), std::ios::binary)
        .write(reinterpret_cast<const char*>(mapBytes->data()), std::streamsize(mapBytes->size()));
    return (dir / "maps" / (name + ".map")).string();
}

Map loadMap(const std::string& name, const fs::path& work, int bounces) {
    std::vector<std::string> argv = {"bounce_bench", "-light", "-bounce", std::to_string(bounces)};
    if (name == "cornell_bright") {
        argv.insert(argv.end(),
                    {"-fs_basepath", std::string(Q3LIGHT_SOURCE_DIR) + "/maps/testmaps",
                     std::string(Q3LIGHT_SOURCE_DIR) + "/maps/testmaps/baseq3/maps/cornell_bright.map"});
    } else {
        argv.insert(argv.end(), {"-fs_basepath", kOpenArena, "-fs_basegame", "baseoa",
                                 extractOpenArenaMap(name, work / name)});
    }
    std::vector<char*> pointers;
    for (std::string& a : argv)
        pointers.push_back(a.data());
    Map m;
    m.name = name;
    m.compile =
        std::make_unique<q3l::LightCompile>(*q3l::parseLightOptions(int(pointers.size()), pointers.data()));
    m.compile->runThrough(q3l::Stage::Layout);
    const auto start = std::chrono::steady_clock::now();
    m.compile->runThrough(q3l::Stage::Direct);
    m.directSeconds = secondsSince(start);
    return m;
}

// All mapped luxels of all grids, flattened (R, G, B each).
std::vector<float> flatten(const q3l::LightmapLayout& layout, const q3l::LuxelLight& light) {
    std::vector<float> out;
    for (size_t g = 0; g < layout.grids.size(); ++g)
        for (size_t k = 0; k < light.perGrid[g].size(); ++k)
            if (layout.grids[g].mapped[k])
                out.insert(out.end(), {light.perGrid[g][k].x, light.perGrid[g][k].y, light.perGrid[g][k].z});
    return out;
}

struct Run {
    std::vector<float> light;
    q3l::BounceStats stats;
    double seconds = 0;    // wall
    double cpuSeconds = 0; // this process's CPU time over all its threads (less sensitive to other load)
};

// The bounce stage with `settings` on a copy of the map's direct light.
Run solve(const Map& m, const q3l::BounceSettings& settings) {
    q3l::LuxelLight light = m.direct();
    Run run;
    const auto start = std::chrono::steady_clock::now();
    const std::clock_t cpuStart = std::clock();
    q3l::lightBounce(m.scene(), m.compile->tracer(), m.layout(), settings, m.compile->dirt(), light,
                     run.stats);
    run.seconds = secondsSince(start);
    run.cpuSeconds = double(std::clock() - cpuStart) / CLOCKS_PER_SEC;
    run.light = flatten(m.layout(), light);
    return run;
}

std::optional<std::vector<float>> readCache(const fs::path& path, size_t count) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return std::nullopt;
    std::vector<float> values(count);
    in.read(reinterpret_cast<char*>(values.data()), std::streamsize(count * sizeof(float)));
    if (!in || in.peek() != std::ifstream::traits_type::eof()) return std::nullopt;
    return values;
}

void writeCache(const fs::path& path, const std::vector<float>& values) {
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(values.data()), std::streamsize(values.size() * sizeof(float)));
}

// Per flattened value: the weight of its luxel in the error, the area of the surface it covers, 0 where
// it is buried (inside a brush: no one sees it).
std::vector<double> luxelWeights(const Map& m) {
    const q3l::PatchSet patches(m.scene(), m.layout());
    std::vector<double> out;
    for (size_t g = 0; g < m.layout().grids.size(); ++g)
        for (size_t k = 0; k < m.direct().perGrid[g].size(); ++k)
            if (m.layout().grids[g].mapped[k]) {
                const double w = patches.luxelBuried(g, k) ? 0.0 : double(patches.luxelArea(g)[k]);
                out.insert(out.end(), {w, w, w});
            }
    return out;
}

// The weighted mean of (a − b)².
double meanSquare(const std::vector<float>& a, const std::vector<float>& b,
                  const std::vector<double>& weight) {
    double sum = 0, total = 0;
    for (size_t k = 0; k < a.size(); ++k) {
        sum += weight[k] * (double(a[k]) - double(b[k])) * (double(a[k]) - double(b[k]));
        total += weight[k];
    }
    return sum / total;
}

} // namespace

int main(int argc, char** argv) {
    fs::path out = fs::path(Q3LIGHT_BINARY_DIR) / "bench-bounce";
    std::vector<std::string> maps = {"oacmpdm5", "cornell_bright"};
    int bounces = 2, threads = 0;
    bool quick = false;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&]() -> std::string {
            if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
            return argv[++i];
        };
        if (a == "--out") {
            out = next();
        } else if (a == "--maps") {
            maps.clear();
            std::stringstream list(next());
            for (std::string name; std::getline(list, name, ',');)
                maps.push_back(name);
        } else if (a == "--bounces") {
            bounces = std::stoi(next());
        } else if (a == "--threads") {
            threads = std::stoi(next());
        } else if (a == "--quick") {
            quick = true;
        } else {
            std::fprintf(
                stderr,
                "usage: bounce_bench [--out DIR] [--maps a,b] [--bounces N] [--threads N] [--quick]\n");
            return 2;
        }
    }
    spdlog::set_level(spdlog::level::warn);
    std::optional<tbb::global_control> limit;
    if (threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, size_t(threads));
    fs::create_directories(out);
    const fs::path csvPath = out / "bounce_bench.csv";
    std::ofstream csv(csvPath);
    csv << "map,patch_size,rays_per_patch,patches,rays,seconds,cpu_seconds,rms_error,rms_error_corrected,"
           "relative_error_percent\n";

    for (const std::string& name : maps) {
        const Map m = loadMap(name, out / "work", bounces);
        const std::vector<float> direct = flatten(m.layout(), m.direct());
        const std::vector<double> weight = luxelWeights(m);
        std::printf("%s: %zu mapped luxels, direct light %.2f s\n", name.c_str(), direct.size() / 3,
                    m.directSeconds);

        // Reference: 1-luxel patches, many rays, two seeds.
        q3l::BounceSettings reference;
        reference.maxBounces = bounces;
        reference.patchSize = 1.0f; // clamps to one luxel per patch
        reference.raysPerPatch = quick ? 256 : (name == "cornell_bright" ? 8192 : 512);
        std::vector<float> refs[2];
        for (int k = 0; k < 2; ++k) {
            const fs::path cache =
                out / (name + "-reference-b" + std::to_string(bounces) + "-r" +
                       std::to_string(reference.raysPerPatch) + "-s" + std::to_string(k) + ".f32");
            if (auto cached = readCache(cache, direct.size())) {
                refs[k] = std::move(*cached);
                continue;
            }
            q3l::BounceSettings settings = reference;
            settings.seed += uint64_t(k) * 0x9E3779B97F4A7C15ull;
            const Run run = solve(m, settings);
            std::printf("  reference %d: %d patches, %llu rays, %.1f s (CPU %.1f s)\n", k, run.stats.patches,
                        (unsigned long long)run.stats.rays, run.seconds, run.cpuSeconds);
            std::fflush(stdout);
            refs[k] = run.light;
            writeCache(cache, refs[k]);
        }
        std::vector<float> ref(direct.size());
        double indirectSum = 0, weightSum = 0;
        for (size_t k = 0; k < ref.size(); ++k) {
            ref[k] = 0.5f * (refs[0][k] + refs[1][k]);
            indirectSum += weight[k] * (ref[k] - direct[k]);
            weightSum += weight[k];
        }
        const double meanIndirect = indirectSum / weightSum;
        const double referenceNoise = meanSquare(refs[0], refs[1], weight) / 4.0; // variance of (A + B) / 2
        std::printf("  reference: mean indirect %.3f, its own RMS noise %.4f\n", meanIndirect,
                    std::sqrt(referenceNoise));

        const std::vector<float> patchSizes = {16.0f, 32.0f, 64.0f};
        const std::vector<int> rays =
            quick ? std::vector<int>{16, 64, 256} : std::vector<int>{16, 32, 64, 128, 256, 512, 1024};
        const double rayBudget = quick ? 5e6 : 6e7; // skip configurations tracing more first-bounce rays
        for (const float patchSize : patchSizes)
            for (const int n : rays) {
                q3l::BounceSettings settings;
                settings.maxBounces = bounces;
                settings.patchSize = patchSize;
                settings.raysPerPatch = n;
                const q3l::PatchSet probe(m.scene(), m.layout(), q3l::PatchOptions{patchSize});
                if (double(n) * double(probe.size()) > rayBudget) continue;
                const Run run = solve(m, settings);
                const double mse = meanSquare(run.light, ref, weight);
                const double corrected = std::sqrt(std::max(0.0, mse - referenceNoise));
                std::printf(
                    "  patch %4.0f, %5d rays/patch: %7d patches, %10llu rays, %7.2f s (CPU %7.2f s), RMS "
                    "error %.4f (corrected %.4f, %.2f %% of the mean indirect)\n",
                    patchSize, n, run.stats.patches, (unsigned long long)run.stats.rays, run.seconds,
                    run.cpuSeconds, std::sqrt(mse), corrected, 100.0 * corrected / meanIndirect);
                std::fflush(stdout);
                csv << name << ',' << patchSize << ',' << n << ',' << run.stats.patches << ','
                    << run.stats.rays << ',' << run.seconds << ',' << run.cpuSeconds << ',' << std::sqrt(mse)
                    << ',' << corrected << ',' << 100.0 * corrected / meanIndirect << '\n';
            }
    }
    std::printf("wrote %s\n", csvPath.string().c_str());
    return 0;
}
