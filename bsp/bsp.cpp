#include "bsp/bsp.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <sys/stat.h>
#include <type_traits>
#include <unistd.h>

#include "bsp/error.h"

namespace bsp {

namespace {

constexpr size_t kHeaderSize = 8 + kLumpCount * 8;

struct LumpEntry {
    int32_t offset;
    int32_t length;
};

// Record size of each lump (1 for byte lumps).
constexpr std::array<size_t, kLumpCount> kRecordSize = {
    1,                 // entities
    sizeof(Shader),    sizeof(Plane),     sizeof(Node),      sizeof(Leaf),     sizeof(int32_t),
    sizeof(int32_t),   sizeof(Model),     sizeof(Brush),     sizeof(BrushSide), sizeof(DrawVert),
    sizeof(int32_t),   sizeof(Fog),       sizeof(Surface),
    1,                 // lightmaps (whole pages are checked separately)
    sizeof(GridPoint), //
    1,                 // visibility
};

template <typename T> std::vector<T> decodeArray(std::span<const uint8_t> lump) {
    std::vector<T> out(lump.size() / sizeof(T));
    if (!out.empty()) std::memcpy(out.data(), lump.data(), out.size() * sizeof(T));
    return out;
}

template <typename T> void appendArray(std::vector<uint8_t>& out, const std::vector<T>& values) {
    const auto* p = reinterpret_cast<const uint8_t*>(values.data());
    out.insert(out.end(), p, p + values.size() * sizeof(T));
}

// Calls f(lump, records) for each lump that is an array of records, in lump order (B: Bsp or const Bsp).
// The entity text, the lightmap pages and visibility are read and written apart.
template <typename B, typename F> void forEachRecordLump(B& bsp, F&& f) {
    f(LumpShaders, bsp.shaders);
    f(LumpPlanes, bsp.planes);
    f(LumpNodes, bsp.nodes);
    f(LumpLeafs, bsp.leafs);
    f(LumpLeafSurfaces, bsp.leafSurfaces);
    f(LumpLeafBrushes, bsp.leafBrushes);
    f(LumpModels, bsp.models);
    f(LumpBrushes, bsp.brushes);
    f(LumpBrushSides, bsp.brushSides);
    f(LumpDrawVerts, bsp.drawVerts);
    f(LumpDrawIndexes, bsp.drawIndexes);
    f(LumpFogs, bsp.fogs);
    f(LumpSurfaces, bsp.surfaces);
    f(LumpLightGrid, bsp.lightGrid);
}

std::string fmt(const char* format, auto... args) {
    char buffer[512];
    std::snprintf(buffer, sizeof buffer, format, args...);
    return buffer;
}

bool finite3(const float* v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

std::string boundedName(const char (&name)[64]) { return std::string(name, strnlen(name, 64)); }

} // namespace

const char* lumpName(int lump) {
    static constexpr const char* kNames[kLumpCount] = {
        "entities",  "shaders",    "planes",      "nodes",    "leafs",    "leafsurfaces",
        "leafbrushes", "models",   "brushes",     "brushsides", "drawverts", "drawindexes",
        "fogs",      "surfaces",   "lightmaps",   "lightgrid", "visibility"};
    return lump >= 0 && lump < kLumpCount ? kNames[lump] : "?";
}

std::string Shader::nameString() const { return boundedName(name); }

std::string Bsp::shaderName(int surfaceIndex) const {
    const Surface& s = surfaces.at(size_t(surfaceIndex));
    return shaders.at(size_t(s.shaderNum)).nameString();
}

Bsp parseBsp(std::span<const uint8_t> bytes, const std::string& name) {
    if (bytes.size() < kHeaderSize)
        throw FormatError(name, fmt("truncated: %zu bytes is smaller than the %zu-byte header", bytes.size(),
                                    kHeaderSize));
    if (std::memcmp(bytes.data(), "IBSP", 4) != 0) {
        std::string magic;
        for (int i = 0; i < 4; ++i)
            magic += std::isprint(bytes[i]) ? char(bytes[i]) : '?';
        throw FormatError(name, "not an IBSP file (magic \"" + magic + "\")");
    }
    int32_t version;
    std::memcpy(&version, bytes.data() + 4, 4);
    if (version != kBspVersion)
        throw FormatError(name, fmt("unsupported BSP version %d (expected %d)", version, kBspVersion));

    std::array<LumpEntry, kLumpCount> lumps;
    std::memcpy(lumps.data(), bytes.data() + 8, sizeof(LumpEntry) * kLumpCount);
    for (int i = 0; i < kLumpCount; ++i) {
        const LumpEntry& l = lumps[i];
        if (l.offset < 0 || l.length < 0)
            throw FormatError(name, fmt("lump %d (%s) has negative offset or length (%d, %d)", i, lumpName(i),
                                        l.offset, l.length));
        if (size_t(l.offset) + size_t(l.length) > bytes.size())
            throw FormatError(name, fmt("lump %d (%s) ends at byte %lld past the end of the file (%zu bytes)",
                                        i, lumpName(i), (long long)l.offset + l.length, bytes.size()));
        if (l.length > 0 && size_t(l.offset) < kHeaderSize)
            throw FormatError(name, fmt("lump %d (%s) overlaps the header", i, lumpName(i)));
        if (l.length % kRecordSize[i] != 0)
            throw FormatError(name, fmt("lump %d (%s) length %d is not a multiple of its %zu-byte record", i,
                                        lumpName(i), l.length, kRecordSize[i]));
    }
    // Overlapping lumps mean a corrupt header (each byte belongs to one lump).
    std::array<int32_t, kLumpCount> order;
    for (int i = 0; i < kLumpCount; ++i)
        order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return lumps[a].offset < lumps[b].offset; });
    int previous = -1;
    for (int k = 0; k < kLumpCount; ++k) {
        const int i = order[k];
        if (lumps[i].length == 0) continue;
        if (previous >= 0 && lumps[previous].offset + lumps[previous].length > lumps[i].offset)
            throw FormatError(name, fmt("lump %d (%s) overlaps lump %d (%s)", i, lumpName(i), previous,
                                        lumpName(previous)));
        previous = i;
    }

    auto lumpBytes = [&](int i) { return bytes.subspan(size_t(lumps[i].offset), size_t(lumps[i].length)); };

    Bsp bsp;
    {
        auto e = lumpBytes(LumpEntities);
        bsp.entities.assign(reinterpret_cast<const char*>(e.data()), e.size());
    }
    forEachRecordLump(bsp, [&](int lump, auto& records) {
        records = decodeArray<typename std::decay_t<decltype(records)>::value_type>(lumpBytes(lump));
    });
    {
        auto l = lumpBytes(LumpLightmaps);
        bsp.lightmaps.assign(l.begin(), l.end());
    }
    {
        auto v = lumpBytes(LumpVisibility);
        if (!v.empty()) {
            if (v.size() < 8)
                throw FormatError(name, fmt("visibility lump of %zu bytes is shorter than its 8-byte header",
                                            v.size()));
            std::memcpy(&bsp.visibility.numClusters, v.data(), 4);
            std::memcpy(&bsp.visibility.clusterBytes, v.data() + 4, 4);
            const auto& vis = bsp.visibility;
            if (vis.numClusters < 0 || vis.clusterBytes < 0 ||
                (vis.numClusters > 0 && int64_t(vis.clusterBytes) < (int64_t(vis.numClusters) + 7) / 8) ||
                int64_t(vis.numClusters) * vis.clusterBytes > int64_t(v.size() - 8))
                throw FormatError(name, fmt("visibility lump: %d clusters × %d bytes do not fit in %zu bytes",
                                            vis.numClusters, vis.clusterBytes, v.size() - 8));
            bsp.visibility.bits.assign(v.begin() + 8, v.end());
            bsp.visibility.present = true;
        }
    }

    // Remember the layout so that an unchanged file is written back byte for byte.
    FileLayout& layout = bsp.layout;
    layout.order = order;
    size_t firstData = bytes.size();
    for (int i = 0; i < kLumpCount; ++i) {
        layout.emptyOffset[i] = lumps[i].offset;
        if (lumps[i].length > 0) firstData = std::min(firstData, size_t(lumps[i].offset));
    }
    if (firstData < bytes.size() || firstData == bytes.size()) {
        layout.headerGap.assign(bytes.begin() + kHeaderSize, bytes.begin() + std::max(firstData, kHeaderSize));
    }
    for (int k = 0; k < kLumpCount; ++k) {
        const int i = order[k];
        if (lumps[i].length == 0) continue;
        const size_t end = size_t(lumps[i].offset) + size_t(lumps[i].length);
        size_t next = bytes.size();
        for (int m = k + 1; m < kLumpCount; ++m)
            if (lumps[order[m]].length > 0) {
                next = size_t(lumps[order[m]].offset);
                break;
            }
        layout.trailing[i].assign(bytes.begin() + end, bytes.begin() + next);
    }
    layout.valid = true;

    validateBsp(bsp, name);
    return bsp;
}

namespace {

// The checks of validateBsp, one group of lumps each; the first problem found is thrown.
struct BspChecks {
    const Bsp& bsp;
    const std::string& name;
    const int64_t nShaders = int64_t(bsp.shaders.size());
    const int64_t nPlanes = int64_t(bsp.planes.size());
    const int64_t nNodes = int64_t(bsp.nodes.size());
    const int64_t nLeafs = int64_t(bsp.leafs.size());
    const int64_t nLeafSurfaces = int64_t(bsp.leafSurfaces.size());
    const int64_t nLeafBrushes = int64_t(bsp.leafBrushes.size());
    const int64_t nBrushes = int64_t(bsp.brushes.size());
    const int64_t nSides = int64_t(bsp.brushSides.size());
    const int64_t nVerts = int64_t(bsp.drawVerts.size());
    const int64_t nIndexes = int64_t(bsp.drawIndexes.size());
    const int64_t nFogs = int64_t(bsp.fogs.size());
    const int64_t nSurfaces = int64_t(bsp.surfaces.size());
    const int64_t nLightmaps = int64_t(bsp.numLightmaps());

    [[noreturn]] void fail(const std::string& problem) const { throw FormatError(name, problem); }
    // "<record> i has <field> value past total<things>" unless lowest <= value < total.
    void index(const char* record, int64_t i, const char* field, int32_t value, int32_t lowest, int64_t total,
               const char* things) const {
        if (value < lowest || value >= total)
            fail(fmt("%s %lld has %s %d past %lld%s", record, (long long)i, field, value, (long long)total,
                     things));
    }
    // "<record> i has <field> first+count past total<things>" unless the records first to first + count
    // are among the total.
    void span(const char* record, int64_t i, const char* field, int32_t first, int32_t count, int64_t total,
              const char* things) const {
        if (first < 0 || count < 0 || int64_t(first) + count > total)
            fail(fmt("%s %lld has %s %d+%d past %lld%s", record, (long long)i, field, first, count,
                     (long long)total, things));
    }

    // Whole lightmap pages; planes, nodes, leafs and the two leaf lists.
    void lightmapsAndTree() const {
        if (bsp.lightmaps.size() % kLightmapBytes != 0)
            fail(fmt("lightmaps lump length %zu is not a multiple of the %d-byte 128×128 page",
                     bsp.lightmaps.size(), kLightmapBytes));

        for (int64_t i = 0; i < nPlanes; ++i) {
            const Plane& p = bsp.planes[i];
            if (!finite3(p.normal) || !std::isfinite(p.dist))
                fail(fmt("plane %lld is not finite", (long long)i));
        }
        for (int64_t i = 0; i < nNodes; ++i) {
            const Node& n = bsp.nodes[i];
            index("node", i, "planeNum", n.planeNum, 0, nPlanes, " planes");
            for (int c = 0; c < 2; ++c) {
                const int32_t child = n.children[c];
                if (child >= 0 ? child >= nNodes : (-int64_t(child) - 1) >= nLeafs)
                    fail(fmt("node %lld has child %d out of range (%lld nodes, %lld leafs)", (long long)i,
                             child, (long long)nNodes, (long long)nLeafs));
            }
        }
        for (int64_t i = 0; i < nLeafs; ++i) {
            const Leaf& l = bsp.leafs[i];
            span("leaf", i, "leaf surfaces", l.firstLeafSurface, l.numLeafSurfaces, nLeafSurfaces, "");
            span("leaf", i, "leaf brushes", l.firstLeafBrush, l.numLeafBrushes, nLeafBrushes, "");
            if (l.cluster < -1 || (bsp.visibility.numClusters > 0 && l.cluster >= bsp.visibility.numClusters))
                fail(fmt("leaf %lld has cluster %d past %d clusters", (long long)i, l.cluster,
                         bsp.visibility.numClusters));
        }
        for (int64_t i = 0; i < nLeafSurfaces; ++i)
            if (bsp.leafSurfaces[i] < 0 || bsp.leafSurfaces[i] >= nSurfaces)
                fail(fmt("leafsurface %lld is surface %d past %lld surfaces", (long long)i,
                         bsp.leafSurfaces[i], (long long)nSurfaces));
        for (int64_t i = 0; i < nLeafBrushes; ++i)
            if (bsp.leafBrushes[i] < 0 || bsp.leafBrushes[i] >= nBrushes)
                fail(fmt("leafbrush %lld is brush %d past %lld brushes", (long long)i, bsp.leafBrushes[i],
                         (long long)nBrushes));
    }

    // Models, brushes and brush sides.
    void modelsAndBrushes() const {
        for (int64_t i = 0; i < int64_t(bsp.models.size()); ++i) {
            const Model& m = bsp.models[i];
            if (!finite3(m.mins) || !finite3(m.maxs))
                fail(fmt("model %lld bounds are not finite", (long long)i));
            span("model", i, "surfaces", m.firstSurface, m.numSurfaces, nSurfaces, " surfaces");
            span("model", i, "brushes", m.firstBrush, m.numBrushes, nBrushes, " brushes");
        }
        for (int64_t i = 0; i < nBrushes; ++i) {
            const Brush& b = bsp.brushes[i];
            span("brush", i, "sides", b.firstSide, b.numSides, nSides, " brush sides");
            index("brush", i, "shaderNum", b.shaderNum, 0, nShaders, " shaders");
        }
        for (int64_t i = 0; i < nSides; ++i) {
            const BrushSide& s = bsp.brushSides[i];
            index("brush side", i, "planeNum", s.planeNum, 0, nPlanes, " planes");
            index("brush side", i, "shaderNum", s.shaderNum, -1, nShaders, " shaders");
        }
    }

    // Vertices and fogs.
    void verticesAndFogs() const {
        for (int64_t i = 0; i < nVerts; ++i) {
            const DrawVert& v = bsp.drawVerts[i];
            // Lightmap coordinates are not checked: q3map2 writes NaN for degenerate lightmap projections
            // (18 of the 85 shipped OpenArena BSPs have some), and the light stage rewrites them anyway.
            if (!finite3(v.xyz)) fail(fmt("vertex %lld has a non-finite position", (long long)i));
            if (!finite3(v.normal)) fail(fmt("vertex %lld has a non-finite normal", (long long)i));
            if (!std::isfinite(v.st[0]) || !std::isfinite(v.st[1]))
                fail(fmt("vertex %lld has non-finite texture coordinates", (long long)i));
        }
        for (int64_t i = 0; i < nFogs; ++i) {
            const Fog& f = bsp.fogs[i];
            index("fog", i, "brushNum", f.brushNum, 0, nBrushes, " brushes");
        }
    }

    // Surfaces: shader, fog, type, vertex and index ranges, lightmap, patch size, lightmap axes.
    void surfaces() const {
        for (int64_t i = 0; i < nSurfaces; ++i) {
            const Surface& s = bsp.surfaces[i];
            const long long si = i;
            index("surface", i, "shaderNum", s.shaderNum, 0, nShaders, " shaders");
            // A shipped map (aggressor, pak1-maps.pk3) has surfaces with fogNum 0 and no fogs at all:
            // accepted when the fog lump is empty, since nothing can refer to a fog then.
            if (s.fogNum < -1 || (nFogs > 0 && s.fogNum >= nFogs))
                fail(fmt("surface %lld has fogNum %d past %lld fogs", si, s.fogNum, (long long)nFogs));
            if (s.surfaceType < SurfaceBad || s.surfaceType > SurfaceFoliage)
                fail(fmt("surface %lld has unknown type %d", si, s.surfaceType));
            if (s.numVerts < 0 || s.firstVert < 0 || s.firstVert > nVerts ||
                s.numVerts > nVerts - s.firstVert)
                fail(fmt("surface %lld has firstVert %d + %d vertices past %lld vertices", si, s.firstVert,
                         s.numVerts, (long long)nVerts));
            if (s.numIndexes < 0 || s.firstIndex < 0 || s.firstIndex > nIndexes ||
                s.numIndexes > nIndexes - s.firstIndex)
                fail(fmt("surface %lld has firstIndex %d + %d indexes past %lld indexes", si, s.firstIndex,
                         s.numIndexes, (long long)nIndexes));
            for (int k = 0; k < s.numIndexes; ++k) {
                const int32_t index = bsp.drawIndexes[size_t(s.firstIndex) + k];
                if (index < 0 || index >= s.numVerts)
                    fail(fmt("surface %lld index %d is vertex %d past its %d vertices", si, k, index,
                             s.numVerts));
            }
            if (s.lightmapNum < kLightmap2D ||
                (s.lightmapNum >= 0 && nLightmaps > 0 && s.lightmapNum >= nLightmaps))
                fail(fmt("surface %lld has lightmapNum %d past %lld lightmaps", si, s.lightmapNum,
                         (long long)nLightmaps));
            if (s.surfaceType == SurfacePatch) {
                if (s.patchWidth < 0 || s.patchHeight < 0 ||
                    int64_t(s.patchWidth) * s.patchHeight != s.numVerts)
                    fail(fmt("surface %lld is a %d×%d patch but has %d vertices", si, s.patchWidth,
                             s.patchHeight, s.numVerts));
            }
            if (!finite3(s.lightmapOrigin) || !finite3(s.lightmapVecs[0]) || !finite3(s.lightmapVecs[1]) ||
                !finite3(s.lightmapVecs[2]))
                fail(fmt("surface %lld has non-finite lightmap vectors", si));
        }
    }
};

} // namespace

void validateBsp(const Bsp& bsp, const std::string& name) {
    const BspChecks checks{bsp, name};
    checks.lightmapsAndTree();
    checks.modelsAndBrushes();
    checks.verticesAndFogs();
    checks.surfaces();
}

std::vector<uint8_t> serializeBsp(const Bsp& bsp) {
    std::array<std::vector<uint8_t>, kLumpCount> data;
    data[LumpEntities].assign(bsp.entities.begin(), bsp.entities.end());
    forEachRecordLump(bsp, [&](int lump, const auto& records) { appendArray(data[lump], records); });
    data[LumpLightmaps] = bsp.lightmaps;
    if (bsp.visibility.present || !bsp.visibility.empty() || !bsp.visibility.bits.empty()) {
        auto& v = data[LumpVisibility];
        v.resize(8);
        std::memcpy(v.data(), &bsp.visibility.numClusters, 4);
        std::memcpy(v.data() + 4, &bsp.visibility.clusterBytes, 4);
        v.insert(v.end(), bsp.visibility.bits.begin(), bsp.visibility.bits.end());
    }

    // Lump order: the original file's, else q3map2's order.
    std::array<int32_t, kLumpCount> order = bsp.layout.order;
    if (!bsp.layout.valid)
        order = {LumpShaders,    LumpPlanes,      LumpLeafs,       LumpNodes,     LumpBrushes,   LumpBrushSides,
                 LumpLeafSurfaces, LumpLeafBrushes, LumpModels,    LumpDrawVerts, LumpSurfaces,  LumpVisibility,
                 LumpLightmaps,  LumpLightGrid,   LumpEntities,    LumpFogs,      LumpDrawIndexes};

    std::vector<uint8_t> out(kHeaderSize);
    std::memcpy(out.data(), "IBSP", 4);
    const int32_t version = kBspVersion;
    std::memcpy(out.data() + 4, &version, 4);
    if (bsp.layout.valid) out.insert(out.end(), bsp.layout.headerGap.begin(), bsp.layout.headerGap.end());

    std::array<LumpEntry, kLumpCount> entries{};
    for (int k = 0; k < kLumpCount; ++k) {
        const int i = order[k];
        const auto& d = data[i];
        if (d.empty()) {
            // Keep the original header value of an empty lump when it still points inside the file.
            const bool keep = bsp.layout.valid && size_t(bsp.layout.emptyOffset[i]) <= out.size();
            entries[i] = {keep ? bsp.layout.emptyOffset[i] : int32_t(out.size()), 0};
            continue;
        }
        entries[i] = {int32_t(out.size()), int32_t(d.size())};
        out.insert(out.end(), d.begin(), d.end());
        const auto& trailing = bsp.layout.trailing[i];
        if (bsp.layout.valid && (d.size() + trailing.size()) % 4 == 0) {
            out.insert(out.end(), trailing.begin(), trailing.end());
        } else {
            while (out.size() % 4 != 0)
                out.push_back(0);
        }
    }
    std::memcpy(out.data() + 8, entries.data(), sizeof(LumpEntry) * kLumpCount);
    return out;
}

std::vector<uint8_t> readWholeFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FormatError(path, std::string("cannot open: ") + std::strerror(errno));
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) throw FormatError(path, "is a folder, not a file");
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    if (size < 0) throw FormatError(path, "cannot determine the file size");
    in.seekg(0, std::ios::beg);
    std::vector<uint8_t> bytes(static_cast<size_t>(size));
    if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size))
        throw FormatError(path, "read error");
    return bytes;
}

Bsp readBsp(const std::string& path) {
    const std::vector<uint8_t> bytes = readWholeFile(path);
    return parseBsp(bytes, path);
}

void writeFileAtomic(const std::string& path, std::span<const uint8_t> bytes) {
    namespace fs = std::filesystem;
    const fs::path target(path);
    const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::string pattern = (folder / (target.filename().string() + ".tmp-XXXXXX")).string();
    std::vector<char> name(pattern.begin(), pattern.end());
    name.push_back('\0');
    const int fd = mkstemp(name.data());
    if (fd < 0)
        throw FormatError(path, std::string("cannot create a temporary file beside it: ") + std::strerror(errno));
    const std::string tmp(name.data());
    auto failWith = [&](const std::string& what) {
        const int saved = errno;
        ::close(fd);
        ::unlink(tmp.c_str());
        throw FormatError(path, what + ": " + std::strerror(saved));
    };
    size_t written = 0;
    while (written < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
        if (n < 0) {
            if (errno == EINTR) continue;
            failWith("write failed");
        }
        written += size_t(n);
    }
    if (::fchmod(fd, 0644) != 0) failWith("chmod failed");
    if (::fsync(fd) != 0) failWith("fsync failed");
    if (::close(fd) != 0) {
        const int saved = errno;
        ::unlink(tmp.c_str());
        throw FormatError(path, std::string("close failed: ") + std::strerror(saved));
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const int saved = errno;
        ::unlink(tmp.c_str());
        throw FormatError(path, std::string("cannot rename the temporary file into place: ") +
                                    std::strerror(saved));
    }
    // Make the rename itself durable.
    const int dirFd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY);
    if (dirFd >= 0) {
        ::fsync(dirFd);
        ::close(dirFd);
    }
}

void makeUnlit(Bsp& b) {
    for (Surface& s : b.surfaces) {
        s.lightmapNum = kLightmapByVertex;
        s.lightmapX = s.lightmapY = s.lightmapWidth = s.lightmapHeight = 0;
    }
    for (DrawVert& v : b.drawVerts) {
        v.lightmap[0] = v.lightmap[1] = 0.0f;
        std::memset(v.color, 0, sizeof v.color);
    }
    b.lightmaps.clear();
    b.lightGrid.clear();
}

void writeBspAtomic(const Bsp& bsp, const std::string& path) {
    const std::vector<uint8_t> bytes = serializeBsp(bsp);
    writeFileAtomic(path, bytes);
}

} // namespace bsp
