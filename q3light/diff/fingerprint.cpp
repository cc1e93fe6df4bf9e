#include "q3light/diff/fingerprint.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "bsp/error.h"
#include "q3light/diff/geometry_check.h"
#include "q3light/diff/surface_mesh.h"
#include "q3light/sampling.h"

namespace q3l::diff {

namespace {

constexpr int kMaxSampleSubdivisions = 32;

// 3: points buried in solid are not sampled (buriedInSolid); 2 sampled them.
constexpr int kFingerprintVersion = 3;

// FNV-1a over bytes, 64 bits.
struct Fnv64 {
    uint64_t h = sampling::kFnvOffset;
    void add(const void* data, size_t size) { h = sampling::fnv1a64(h, data, size); }
    template <typename T> void add(const T& value) { add(&value, sizeof value); }
};

// Every sample of a surface's lightmap at its geometric points that are not buried in solid
// (buriedInSolid), in a fixed order.
std::vector<glm::vec3> surfaceSamples(const bsp::Bsp& bsp, int surface) {
    const SurfaceMesh mesh = buildSurfaceMesh(bsp, bsp, surface);
    const LightmapSampler sampler(bsp, surface);
    std::vector<glm::vec3> out;
    for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3) {
        const MeshVertex& a = mesh.vertices[mesh.indices[i]];
        const MeshVertex& b = mesh.vertices[mesh.indices[i + 1]];
        const MeshVertex& c = mesh.vertices[mesh.indices[i + 2]];
        const float longest =
            std::max({glm::length(b.position - a.position), glm::length(c.position - b.position),
                      glm::length(a.position - c.position)});
        const float cells = std::ceil(longest / kSampleSpacing);
        const int n = std::isfinite(cells) ? std::clamp(int(cells), 1, kMaxSampleSubdivisions) : 1;
        forEachCellCentroid(a, b, c, n, [&](const MeshVertex& p) {
            if (!buriedInSolid(bsp, p)) out.push_back(sampler.sample(p.oldLightmap));
        });
    }
    return out;
}

// The indexes of the kept samples among `count`: evenly spread, always the same for the same count.
std::vector<size_t> keptIndexes(size_t count) {
    std::vector<size_t> out;
    const size_t kept = std::min(count, kKeptSamples);
    for (size_t k = 0; k < kept; ++k)
        out.push_back(k * count / kept);
    return out;
}

Rgb rounded(const glm::vec3& c) {
    Rgb out{};
    for (int i = 0; i < 3; ++i)
        out[size_t(i)] = uint8_t(std::clamp(std::lround(c[i]), 0L, 255L));
    return out;
}

constexpr char kBase64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string toBase64(const std::vector<uint8_t>& bytes) {
    std::string out;
    for (size_t i = 0; i < bytes.size(); i += 3) {
        const size_t n = std::min<size_t>(3, bytes.size() - i);
        uint32_t chunk = uint32_t(bytes[i]) << 16;
        if (n > 1) chunk |= uint32_t(bytes[i + 1]) << 8;
        if (n > 2) chunk |= bytes[i + 2];
        for (size_t k = 0; k < 4; ++k)
            out += k <= n ? kBase64[(chunk >> (18 - 6 * k)) & 63] : '=';
    }
    return out;
}

std::vector<uint8_t> fromBase64(const std::string& text, const std::string& name) {
    std::vector<uint8_t> out;
    uint32_t chunk = 0;
    int bits = 0;
    for (const char c : text) {
        if (c == '=') break;
        const char* at = std::strchr(kBase64, c);
        if (!at || c == '\0') throw bsp::FormatError(name, "bad base64 data in a fingerprint");
        chunk = (chunk << 6) | uint32_t(at - kBase64);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(uint8_t(chunk >> bits));
        }
    }
    return out;
}

template <typename T> std::vector<uint8_t> bytesOf(const std::vector<T>& values) {
    std::vector<uint8_t> out(values.size() * sizeof(T));
    if (!out.empty()) std::memcpy(out.data(), values.data(), out.size());
    return out;
}

template <typename T> std::vector<T> valuesOf(const std::vector<uint8_t>& bytes, const std::string& name) {
    if (bytes.size() % sizeof(T) != 0)
        throw bsp::FormatError(name, "a fingerprint's data has a partial record");
    std::vector<T> out(bytes.size() / sizeof(T));
    if (!bytes.empty()) std::memcpy(out.data(), bytes.data(), bytes.size());
    return out;
}

void addDifferences(FigureAccumulator& accumulator, const Rgb& oldValue, const Rgb& newValue) {
    for (size_t c = 0; c < 3; ++c)
        accumulator.add(double(newValue[c]) - double(oldValue[c]));
}

bool black(const bsp::GridPoint& cell) {
    for (int i = 0; i < 3; ++i)
        if (cell.ambient[i] != 0 || cell.directed[i] != 0) return false;
    return true;
}

bool directed(const bsp::GridPoint& cell) {
    return cell.directed[0] != 0 || cell.directed[1] != 0 || cell.directed[2] != 0;
}

} // namespace

double SurfaceMeanDifference::maxAbs() const {
    return std::max({std::abs(difference.x), std::abs(difference.y), std::abs(difference.z)});
}

uint64_t geometryHash(const bsp::Bsp& bsp) {
    Fnv64 hash;
    for (const bsp::DrawVert& v : bsp.drawVerts)
        hash.add(v.xyz);
    for (const int32_t index : bsp.drawIndexes)
        hash.add(index);
    for (const bsp::Surface& s : bsp.surfaces) {
        const int32_t fields[] = {s.surfaceType, s.firstVert,  s.numVerts,   s.firstIndex,
                                  s.numIndexes,  s.patchWidth, s.patchHeight};
        hash.add(fields);
    }
    return hash.h;
}

Fingerprint fingerprintOf(const bsp::Bsp& bsp, const std::string& name, std::string source) {
    checkSurfaceRecords(bsp, name);
    Fingerprint f;
    f.source = std::move(source);
    f.geometryHash = geometryHash(bsp);
    f.pages = bsp.numLightmaps();
    f.noise = luxelNoise(bsp);
    for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
        const bsp::Surface& s = bsp.surfaces[i];
        FingerprintSurface surface;
        surface.shader = bsp.shaderName(int(i));
        surface.lightmapped = s.lightmapNum >= 0 && s.surfaceType != bsp::SurfaceFlare;
        if (surface.lightmapped) {
            const std::vector<glm::vec3> samples = surfaceSamples(bsp, int(i));
            surface.samples = uint32_t(samples.size());
            glm::dvec3 sum(0.0);
            for (const glm::vec3& c : samples)
                sum += glm::dvec3(c);
            if (!samples.empty()) surface.mean = glm::vec3(sum / double(samples.size()));
            for (const size_t k : keptIndexes(samples.size()))
                surface.kept.push_back(rounded(samples[k]));
        }
        f.surfaces.push_back(std::move(surface));
    }
    for (size_t k = 0; k < bsp.drawVerts.size(); k += kVertexStride) {
        const uint8_t* c = bsp.drawVerts[k].color;
        f.vertexColours.push_back({c[0], c[1], c[2]});
    }
    f.gridCells = bsp.lightGrid.size();
    for (size_t k = 0; k < bsp.lightGrid.size(); k += kGridStride)
        f.grid.push_back(bsp.lightGrid[k]);
    return f;
}

nlohmann::json toJson(const Fingerprint& f) {
    // Compact: the shader names once, each surface an array [shader] or, lightmapped, [shader, samples,
    // R, G, B, kept] with the means to 0.01.
    std::vector<std::string> shaders;
    std::map<std::string, size_t> shaderIndex;
    nlohmann::json surfaces = nlohmann::json::array();
    auto hundredths = [](float v) { return std::round(double(v) * 100.0) / 100.0; };
    for (const FingerprintSurface& s : f.surfaces) {
        const auto [it, added] = shaderIndex.try_emplace(s.shader, shaders.size());
        if (added) shaders.push_back(s.shader);
        nlohmann::json j = nlohmann::json::array({it->second});
        if (s.lightmapped) {
            j.push_back(s.samples);
            j.push_back(hundredths(s.mean.x));
            j.push_back(hundredths(s.mean.y));
            j.push_back(hundredths(s.mean.z));
            j.push_back(toBase64(bytesOf(s.kept)));
        }
        surfaces.push_back(std::move(j));
    }
    char hash[17];
    std::snprintf(hash, sizeof hash, "%016llx", (unsigned long long)f.geometryHash);
    return {{"fingerprint", kFingerprintVersion},
            {"source", f.source},
            {"geometryHash", hash},
            {"pages", f.pages},
            {"noise",
             {{"values", f.noise.values}, {"p50", f.noise.p50}, {"p75", f.noise.p75}, {"rms", f.noise.rms}}},
            {"vertexStride", kVertexStride},
            {"vertexColours", toBase64(bytesOf(f.vertexColours))},
            {"gridStride", kGridStride},
            {"gridCells", f.gridCells},
            {"grid", toBase64(bytesOf(f.grid))},
            {"shaders", std::move(shaders)},
            {"surfaces", std::move(surfaces)}};
}

Fingerprint fingerprintFromJson(const nlohmann::json& j, const std::string& name) {
    try {
        const int version = j.at("fingerprint").get<int>();
        if (version == 2)
            throw bsp::FormatError(name,
                                   "fingerprint version 2 samples points buried in solid, which version " +
                                       std::to_string(kFingerprintVersion) +
                                       " leaves out: record it again (q3light fingerprint)");
        if (version != kFingerprintVersion) throw bsp::FormatError(name, "unknown fingerprint version");
        if (j.at("vertexStride").get<size_t>() != kVertexStride ||
            j.at("gridStride").get<size_t>() != kGridStride)
            throw bsp::FormatError(name, "the fingerprint was recorded with other strides");
        Fingerprint f;
        f.source = j.at("source").get<std::string>();
        f.geometryHash = std::stoull(j.at("geometryHash").get<std::string>(), nullptr, 16);
        f.pages = j.at("pages").get<int>();
        const nlohmann::json& noise = j.at("noise");
        f.noise = {noise.at("values").get<uint64_t>(), noise.at("p50").get<double>(),
                   noise.at("p75").get<double>(), noise.at("rms").get<double>()};
        f.vertexColours = valuesOf<Rgb>(fromBase64(j.at("vertexColours").get<std::string>(), name), name);
        f.gridCells = j.at("gridCells").get<size_t>();
        f.grid = valuesOf<bsp::GridPoint>(fromBase64(j.at("grid").get<std::string>(), name), name);
        const auto shaders = j.at("shaders").get<std::vector<std::string>>();
        for (const nlohmann::json& s : j.at("surfaces")) {
            FingerprintSurface surface;
            surface.shader = shaders.at(s.at(0).get<size_t>());
            surface.lightmapped = s.size() == 6;
            if (surface.lightmapped) {
                surface.samples = s.at(1).get<uint32_t>();
                surface.mean = {s.at(2).get<float>(), s.at(3).get<float>(), s.at(4).get<float>()};
                surface.kept = valuesOf<Rgb>(fromBase64(s.at(5).get<std::string>(), name), name);
            }
            f.surfaces.push_back(std::move(surface));
        }
        return f;
    } catch (const nlohmann::json::exception& e) {
        throw bsp::FormatError(name, std::string("not a lighting fingerprint: ") + e.what());
    } catch (const std::logic_error& e) { // stoull, a shader index out of range
        throw bsp::FormatError(name, std::string("not a lighting fingerprint: ") + e.what());
    }
}

Fingerprint readFingerprint(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw bsp::FormatError(path, "cannot open the fingerprint");
    nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded()) throw bsp::FormatError(path, "not JSON");
    return fingerprintFromJson(j, path);
}

void writeFingerprint(const Fingerprint& fingerprint, const std::string& path) {
    const std::string text = toJson(fingerprint).dump() + "\n";
    bsp::writeFileAtomic(path, std::vector<uint8_t>(text.begin(), text.end()));
}

FingerprintComparison compareWithFingerprint(const Fingerprint& reference, const bsp::Bsp& lit,
                                             const std::string& litName) {
    checkSurfaceRecords(lit, litName);
    if (geometryHash(lit) != reference.geometryHash || lit.surfaces.size() != reference.surfaces.size())
        throw GeometryMismatchError(litName + ": not the geometry the fingerprint was recorded on");
    FingerprintComparison out;
    out.oldPages = reference.pages;
    out.newPages = lit.numLightmaps();
    out.oldNoise = reference.noise;
    out.newNoise = luxelNoise(lit);

    FigureAccumulator lightmap(8.0);
    double weightedSum = 0, weight = 0;
    for (size_t i = 0; i < lit.surfaces.size(); ++i) {
        const FingerprintSurface& ref = reference.surfaces[i];
        const bsp::Surface& s = lit.surfaces[i];
        const bool litLightmapped = s.lightmapNum >= 0 && s.surfaceType != bsp::SurfaceFlare;
        if (ref.lightmapped != litLightmapped) {
            out.lightingMismatches.push_back(int(i));
            continue;
        }
        if (!ref.lightmapped) continue;
        const std::vector<glm::vec3> samples = surfaceSamples(lit, int(i));
        if (samples.size() != ref.samples)
            throw GeometryMismatchError(litName + ": surface sample counts differ");
        if (samples.empty()) continue; // buried in solid where it is lightmapped
        glm::dvec3 sum(0.0);
        for (const glm::vec3& c : samples)
            sum += glm::dvec3(c);
        const glm::vec3 mean = samples.empty() ? glm::vec3(0.0f) : glm::vec3(sum / double(samples.size()));
        const std::vector<size_t> kept = keptIndexes(samples.size());
        for (size_t k = 0; k < kept.size() && k < ref.kept.size(); ++k)
            addDifferences(lightmap, ref.kept[k], rounded(samples[kept[k]]));
        out.surfaces.push_back({int(i), ref.shader, true, ref.samples, mean - ref.mean});
        const glm::vec3 d = mean - ref.mean;
        weightedSum += double(d.x + d.y + d.z) / 3.0 * double(samples.size());
        weight += double(samples.size());
    }
    out.lightmap = lightmap.figures();
    out.lightmapMean = weight > 0 ? weightedSum / weight : 0.0;
    std::sort(out.surfaces.begin(), out.surfaces.end(), [](const auto& a, const auto& b) {
        return a.maxAbs() != b.maxAbs() ? a.maxAbs() > b.maxAbs() : a.surface < b.surface;
    });

    FigureAccumulator vertex(8.0);
    for (size_t k = 0; k < reference.vertexColours.size(); ++k) {
        const size_t v = k * kVertexStride;
        if (v >= lit.drawVerts.size()) break;
        const uint8_t* c = lit.drawVerts[v].color;
        addDifferences(vertex, reference.vertexColours[k], {c[0], c[1], c[2]});
    }
    out.vertex = vertex.figures();

    if (lit.lightGrid.size() == reference.gridCells) {
        FigureAccumulator ambient(8.0), directedLight(8.0);
        std::vector<double> angles;
        double angleSum = 0;
        for (size_t k = 0; k < reference.grid.size(); ++k) {
            const bsp::GridPoint& a = reference.grid[k];
            const bsp::GridPoint& b = lit.lightGrid[k * kGridStride];
            if (black(a) && black(b)) continue;
            for (int c = 0; c < 3; ++c) {
                ambient.add(double(b.ambient[c]) - double(a.ambient[c]));
                directedLight.add(double(b.directed[c]) - double(a.directed[c]));
            }
            if (directed(a) && directed(b)) {
                const glm::dvec3 da = gridDirection(a), db = gridDirection(b);
                const double degrees =
                    std::atan2(glm::length(glm::cross(da, db)), glm::dot(da, db)) * 180.0 / std::numbers::pi;
                angles.push_back(degrees);
                angleSum += degrees;
            }
        }
        out.gridAmbient = ambient.figures();
        out.gridDirected = directedLight.figures();
        out.gridDirection.cells = angles.size();
        if (!angles.empty()) {
            out.gridDirection.meanDegrees = angleSum / double(angles.size());
            out.gridDirection.maxDegrees = *std::max_element(angles.begin(), angles.end());
            out.gridDirection.p99Degrees = percentile(angles, 0.99);
        }
    }
    return out;
}

} // namespace q3l::diff
