#include "support/test_support.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

namespace q3test {

namespace fs = std::filesystem;

std::string openArenaBase() {
    const std::string base = Q3LIGHT_OPENARENA_BASE;
    if (!fs::exists(fs::path(base) / "baseoa"))
        ADD_FAILURE() << "OpenArena data missing at " << base << "/baseoa: run scripts/setup.sh";
    return base;
}

std::string testMapsBase() {
    return Q3LIGHT_TESTMAPS;
}
fs::path sourceDir() {
    return Q3LIGHT_SOURCE_DIR;
}
fs::path binaryDir() {
    return Q3LIGHT_BINARY_DIR;
}

bsp::FileSystem& openArena() {
    // One per test process: opening ~10 pk3 indexes is the slow part, and the object is read-only.
    static bsp::FileSystem fileSystem(bsp::FileSystemOptions{{openArenaBase()}, "baseoa", ""});
    return fileSystem;
}

namespace {
struct TempRoot {
    fs::path path;
    TempRoot() {
        path = binaryDir() / "tests" / "tmp" / ("p" + std::to_string(::getpid()));
        fs::create_directories(path);
    }
    ~TempRoot() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
};
} // namespace

fs::path tempDir(const std::string& tag) {
    static TempRoot root;
    static int counter = 0;
    fs::path dir = root.path / (tag + "_" + std::to_string(counter++));
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

std::vector<std::string> allOpenArenaBsps() {
    std::vector<std::string> maps = openArena().list("maps", ".bsp");
    // Only top-level maps/*.bsp.
    std::erase_if(maps, [](const std::string& p) { return p.find('/', 5) != std::string::npos; });
    return maps;
}

std::vector<std::string> oacmpMaps() {
    return {"oacmpctf1", "oacmpctf2", "oacmpctf3", "oacmpdm1", "oacmpdm2", "oacmpdm3", "oacmpdm4",
            "oacmpdm5",  "oacmpdm6",  "oacmpdm7",  "oacmpdm8", "oacmpdm9", "oacmpdm10"};
}

std::vector<uint8_t> readOpenArena(const std::string& virtualPath) {
    auto bytes = openArena().read(virtualPath);
    if (!bytes) {
        ADD_FAILURE() << "missing in the OpenArena data: " << virtualPath;
        return {};
    }
    return std::move(*bytes);
}

int run(const std::string& command, std::string* output) {
    std::unique_ptr<FILE, int (*)(FILE*)> pipe(::popen((command + " 2>&1").c_str(), "r"), ::pclose);
    if (!pipe) return -1;
    std::string text;
    char buffer[4096];
    size_t n;
    while ((n = std::fread(buffer, 1, sizeof buffer, pipe.get())) > 0)
        text.append(buffer, n);
    const int status = ::pclose(pipe.release());
    if (output) *output = std::move(text);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

} // namespace q3test

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

namespace q3test {

glm::vec3 samplePage(const bsp::Bsp& b, int page, float s, float t) {
    // Bilinear filtering as the engine does: texel centres at (i + 0.5) / 128.
    const float x = s * bsp::kLightmapSize - 0.5f, y = t * bsp::kLightmapSize - 0.5f;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const float fx = x - float(x0), fy = y - float(y0);
    const uint8_t* data = b.lightmaps.data() + size_t(page) * bsp::kLightmapBytes;
    auto texel = [&](int tx, int ty) {
        tx = std::clamp(tx, 0, bsp::kLightmapSize - 1);
        ty = std::clamp(ty, 0, bsp::kLightmapSize - 1);
        const uint8_t* p = data + (size_t(ty) * bsp::kLightmapSize + size_t(tx)) * 3;
        return glm::vec3(p[0], p[1], p[2]);
    };
    return (texel(x0, y0) * (1 - fx) + texel(x0 + 1, y0) * fx) * (1 - fy) +
           (texel(x0, y0 + 1) * (1 - fx) + texel(x0 + 1, y0 + 1) * fx) * fy;
}

std::vector<glm::vec3> surfaceLightmapSamples(const bsp::Bsp& b, const bsp::Surface& s,
                                              const std::function<const uint8_t*(int, int)>& texel,
                                              int pageSize) {
    const auto lookup = [&](glm::vec2 st) {
        const float x = st.x * float(pageSize) - 0.5f, y = st.y * float(pageSize) - 0.5f;
        const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
        const float fx = x - float(x0), fy = y - float(y0);
        const auto at = [&](int tx, int ty) {
            const uint8_t* p = texel(std::clamp(tx, 0, pageSize - 1), std::clamp(ty, 0, pageSize - 1));
            return glm::vec3(p[0], p[1], p[2]);
        };
        return (at(x0, y0) * (1 - fx) + at(x0 + 1, y0) * fx) * (1 - fy) +
               (at(x0, y0 + 1) * (1 - fx) + at(x0 + 1, y0 + 1) * fx) * fy;
    };
    const auto lightmapOf = [&](int k) {
        const bsp::DrawVert& v = b.drawVerts[size_t(s.firstVert + k)];
        return glm::vec2(v.lightmap[0], v.lightmap[1]);
    };
    std::vector<glm::vec3> out;
    if (s.surfaceType == bsp::SurfacePatch) {
        const auto basis = [](float t) { return glm::vec3((1 - t) * (1 - t), 2 * t * (1 - t), t * t); };
        for (int sv = 0; sv + 2 < s.patchHeight; sv += 2)
            for (int su = 0; su + 2 < s.patchWidth; su += 2)
                for (int j = 0; j <= 4; ++j)
                    for (int i = 0; i <= 4; ++i) {
                        const glm::vec3 bu = basis(float(i) / 4.0f), bv = basis(float(j) / 4.0f);
                        glm::vec2 st(0.0f);
                        for (int r = 0; r < 3; ++r)
                            for (int c = 0; c < 3; ++c)
                                st += bu[c] * bv[r] * lightmapOf((sv + r) * s.patchWidth + su + c);
                        out.push_back(lookup(st));
                    }
        return out;
    }
    for (int k = 0; k + 2 < s.numIndexes; k += 3) {
        glm::vec2 corner[3];
        for (int c = 0; c < 3; ++c)
            corner[c] = lightmapOf(b.drawIndexes[size_t(s.firstIndex + k + c)]);
        for (int c = 0; c < 3; ++c) {
            out.push_back(lookup(corner[c]));
            out.push_back(lookup((corner[c] + corner[(c + 1) % 3]) * 0.5f));
        }
        out.push_back(lookup((corner[0] + corner[1] + corner[2]) / 3.0f));
    }
    return out;
}

double surfaceLuxelSize(const bsp::Bsp& b, const bsp::Surface& s, int pageSize) {
    double bestTexels = 0.0, luxel = 0.0;
    for (int i = 0; i < s.numVerts; ++i)
        for (int k = i + 1; k < s.numVerts; ++k) {
            const bsp::DrawVert &a = b.drawVerts[size_t(s.firstVert + i)],
                                &c = b.drawVerts[size_t(s.firstVert + k)];
            const double texels = std::hypot(double(a.lightmap[0] - c.lightmap[0]) * pageSize,
                                             double(a.lightmap[1] - c.lightmap[1]) * pageSize);
            if (texels > bestTexels) {
                bestTexels = texels;
                luxel = std::sqrt(std::pow(double(a.xyz[0]) - c.xyz[0], 2) +
                                  std::pow(double(a.xyz[1]) - c.xyz[1], 2) +
                                  std::pow(double(a.xyz[2]) - c.xyz[2], 2)) /
                        texels;
            }
        }
    return bestTexels > 0.5 ? luxel : 0.0;
}

std::optional<glm::vec3> lightmapAt(const bsp::Bsp& b, const glm::vec3& point, const glm::vec3& normal) {
    for (const bsp::Surface& s : b.surfaces) {
        if (s.lightmapNum < 0 ||
            (s.surfaceType != bsp::SurfacePlanar && s.surfaceType != bsp::SurfaceTriangles))
            continue;
        for (int k = 0; k + 2 < s.numIndexes; k += 3) {
            const bsp::DrawVert* v[3];
            for (int c = 0; c < 3; ++c)
                v[c] = &b.drawVerts[size_t(s.firstVert + b.drawIndexes[size_t(s.firstIndex + k + c)])];
            const glm::vec3 a(v[0]->xyz[0], v[0]->xyz[1], v[0]->xyz[2]);
            const glm::vec3 e1 = glm::vec3(v[1]->xyz[0], v[1]->xyz[1], v[1]->xyz[2]) - a;
            const glm::vec3 e2 = glm::vec3(v[2]->xyz[0], v[2]->xyz[1], v[2]->xyz[2]) - a;
            glm::vec3 n = glm::cross(e1, e2);
            const float area2 = glm::length(n);
            if (area2 <= 0.0f) continue;
            n /= area2;
            // Quake 3 winds triangles clockwise seen from the front: the vertex normal says which side.
            if (glm::dot(n, glm::vec3(v[0]->normal[0], v[0]->normal[1], v[0]->normal[2])) < 0.0f) n = -n;
            if (glm::dot(n, normal) < 0.9998f) continue;
            if (std::abs(glm::dot(point - a, n)) > 0.5f) continue;
            // Barycentric coordinates of the point projected onto the triangle.
            const glm::vec3 q = point - a;
            const float d00 = glm::dot(e1, e1), d01 = glm::dot(e1, e2), d11 = glm::dot(e2, e2);
            const float d20 = glm::dot(q, e1), d21 = glm::dot(q, e2);
            const float denom = d00 * d11 - d01 * d01;
            const float bv = (d11 * d20 - d01 * d21) / denom;
            const float bw = (d00 * d21 - d01 * d20) / denom;
            const float bu = 1.0f - bv - bw;
            constexpr float kEps = -1e-4f;
            if (bu < kEps || bv < kEps || bw < kEps) continue;
            const float st[2] = {bu * v[0]->lightmap[0] + bv * v[1]->lightmap[0] + bw * v[2]->lightmap[0],
                                 bu * v[0]->lightmap[1] + bv * v[1]->lightmap[1] + bw * v[2]->lightmap[1]};
            return samplePage(b, s.lightmapNum, st[0], st[1]);
        }
    }
    return std::nullopt;
}

std::string q3lightBinary() {
    return (binaryDir() / "q3light" / "q3light").string();
}

bsp::Bsp compileTestMap(const std::string& name, const std::string& args, std::string* output) {
    const fs::path dir = tempDir("map_" + name);
    fs::copy(testMapsBase(), dir, fs::copy_options::recursive);
    const fs::path map = dir / "baseq3" / "maps" / (name + ".map");
    const std::string command =
        q3lightBinary() + " -light " + args + " -fs_basepath " + dir.string() + " " + map.string();
    std::string text;
    const int status = run(command, &text);
    if (output) *output = text;
    EXPECT_EQ(status, 0) << command << "\n" << text;
    return bsp::readBsp((dir / "baseq3" / "maps" / (name + ".bsp")).string());
}

bsp::Bsp lightParityMap(const std::string& name, const std::string& args, const std::string& tag) {
    const fs::path dir = tempDir(tag);
    for (const char* ext : {".bsp", ".srf"})
        fs::copy_file(sourceDir() / "maps/parity" / (name + ext), dir / (name + ext),
                      fs::copy_options::overwrite_existing);
    const std::vector<uint8_t> source = readOpenArena("sources/maps/" + name + ".map");
    std::ofstream((dir / (name + ".map")).string(), std::ios::binary)
        .write(reinterpret_cast<const char*>(source.data()), std::streamsize(source.size()));
    const std::string bspPath = (dir / (name + ".bsp")).string();
    const std::string command = q3lightBinary() + " -light -threads 2 " + args + " -fs_basepath " +
                                openArenaBase() + " -fs_basegame baseoa " + bspPath + " > " +
                                (dir / "light.log").string() + " 2>&1";
    EXPECT_EQ(run(command), 0) << command;
    return bsp::readBsp(bspPath);
}

} // namespace q3test
