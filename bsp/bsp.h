// IBSP version 46 (Quake 3 / OpenArena): all 17 lumps as typed arrays.
//
// Records are the on-disk little-endian layouts (static_asserted below), so loading is a bounds-checked
// memcpy. `readBsp` validates every index and float; `writeBsp` reproduces an unchanged file byte for
// byte (it keeps the original lump order and the bytes between lumps).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace bsp {

constexpr int kBspVersion = 46;
constexpr int kLumpCount = 17;
constexpr int kLightmapSize = 128;                                     // internal lightmap page, luxels
constexpr int kLightmapBytes = kLightmapSize * kLightmapSize * 3;      // one RGB page
constexpr int kMaxLightmapsPerSurface = 1;                             // IBSP stores one style

enum Lump : int {
    LumpEntities = 0,
    LumpShaders,
    LumpPlanes,
    LumpNodes,
    LumpLeafs,
    LumpLeafSurfaces,
    LumpLeafBrushes,
    LumpModels,
    LumpBrushes,
    LumpBrushSides,
    LumpDrawVerts,
    LumpDrawIndexes,
    LumpFogs,
    LumpSurfaces,
    LumpLightmaps,
    LumpLightGrid,
    LumpVisibility,
};

const char* lumpName(int lump);

// Surface types (the engine's mapSurfaceType_t).
enum SurfaceType : int32_t {
    SurfaceBad = 0,
    SurfacePlanar = 1,
    SurfacePatch = 2,
    SurfaceTriangles = 3,
    SurfaceFlare = 4,
    SurfaceFoliage = 5,
};

// Special lightmapNum values.
constexpr int32_t kLightmapNone = -1;       // no lightmap, no vertex light
constexpr int32_t kLightmapWhite = -2;      // white image
constexpr int32_t kLightmapByVertex = -3;   // vertex lit; also what the BSP stage leaves
constexpr int32_t kLightmap2D = -4;

struct Shader {
    char name[64];
    int32_t surfaceFlags;
    int32_t contentFlags;
    std::string nameString() const;
};

struct Plane {
    float normal[3];
    float dist; // map units: dot(normal, p) = dist
};

struct Node {
    int32_t planeNum;
    int32_t children[2]; // negative: -(leaf + 1)
    int32_t mins[3];
    int32_t maxs[3];
};

struct Leaf {
    int32_t cluster; // -1: opaque
    int32_t area;
    int32_t mins[3];
    int32_t maxs[3];
    int32_t firstLeafSurface;
    int32_t numLeafSurfaces;
    int32_t firstLeafBrush;
    int32_t numLeafBrushes;
};

struct Model {
    float mins[3];
    float maxs[3];
    int32_t firstSurface;
    int32_t numSurfaces;
    int32_t firstBrush;
    int32_t numBrushes;
};

struct Brush {
    int32_t firstSide;
    int32_t numSides;
    int32_t shaderNum;
};

struct BrushSide {
    int32_t planeNum;
    int32_t shaderNum;
};

struct DrawVert {
    float xyz[3];      // map units
    float st[2];       // texture coordinates
    float lightmap[2]; // lightmap page coordinates, 0..1
    float normal[3];
    uint8_t color[4];  // vertex light, 0..255 after the colour pipeline
};

struct Fog {
    char shader[64];
    int32_t brushNum;
    int32_t visibleSide; // -1: none
};

struct Surface {
    int32_t shaderNum;
    int32_t fogNum;
    int32_t surfaceType;
    int32_t firstVert;
    int32_t numVerts;
    int32_t firstIndex;
    int32_t numIndexes;
    int32_t lightmapNum;
    int32_t lightmapX, lightmapY;
    int32_t lightmapWidth, lightmapHeight;
    float lightmapOrigin[3];
    float lightmapVecs[3][3]; // planar: s, t world vectors and the normal; patch: bounds
    int32_t patchWidth;
    int32_t patchHeight;
};

struct GridPoint {
    uint8_t ambient[3];
    uint8_t directed[3];
    uint8_t latLong[2]; // direction to the light: [0] polar angle from +z, [1] azimuth; byte · 2π/256
};

static_assert(sizeof(Shader) == 72);
static_assert(sizeof(Plane) == 16);
static_assert(sizeof(Node) == 36);
static_assert(sizeof(Leaf) == 48);
static_assert(sizeof(Model) == 40);
static_assert(sizeof(Brush) == 12);
static_assert(sizeof(BrushSide) == 8);
static_assert(sizeof(DrawVert) == 44);
static_assert(sizeof(Fog) == 72);
static_assert(sizeof(Surface) == 104);
static_assert(sizeof(GridPoint) == 8);

// Visibility lump: numClusters × clusterBytes bit rows.
struct Visibility {
    int32_t numClusters = 0;
    int32_t clusterBytes = 0;
    std::vector<uint8_t> bits;
    bool present = false; // the file had a visibility lump (possibly a bare 0-cluster header)
    bool empty() const { return numClusters == 0; }
    // True when cluster `to` is potentially visible from `from` (or there is no vis data).
    // Inline: the direct pass asks it per point and area light.
    bool visible(int from, int to) const {
        if (numClusters == 0 || from < 0 || to < 0) return true;
        if (from >= numClusters || to >= numClusters) return true;
        const uint8_t row = bits[size_t(from) * size_t(clusterBytes) + size_t(to >> 3)];
        return (row >> (to & 7)) & 1;
    }
};

// How the lumps lay in the file that was read; used to write an unchanged file back byte for byte.
struct FileLayout {
    std::array<int32_t, kLumpCount> order{};        // lumps by ascending original offset
    std::array<std::vector<uint8_t>, kLumpCount> trailing; // bytes between a lump's end and the next
    std::array<int32_t, kLumpCount> emptyOffset{};  // header offset of lumps of length 0
    std::vector<uint8_t> headerGap;                  // bytes between the header and the first lump
    bool valid = false;
};

struct Bsp {
    std::string entities; // lump 0 as text, including its trailing NUL if the file had one
    std::vector<Shader> shaders;
    std::vector<Plane> planes;
    std::vector<Node> nodes;
    std::vector<Leaf> leafs;
    std::vector<int32_t> leafSurfaces;
    std::vector<int32_t> leafBrushes;
    std::vector<Model> models;
    std::vector<Brush> brushes;
    std::vector<BrushSide> brushSides;
    std::vector<DrawVert> drawVerts;
    std::vector<int32_t> drawIndexes;
    std::vector<Fog> fogs;
    std::vector<Surface> surfaces;
    std::vector<uint8_t> lightmaps; // kLightmapBytes per page, RGB, 0..255
    std::vector<GridPoint> lightGrid;
    Visibility visibility;

    FileLayout layout;

    int numLightmaps() const { return int(lightmaps.size() / kLightmapBytes); }
    std::string shaderName(int surfaceIndex) const;
};

// Parses and validates; throws FormatError("name: problem") on any violation. `name` is used in messages.
Bsp parseBsp(std::span<const uint8_t> bytes, const std::string& name);
Bsp readBsp(const std::string& path);

// Checks every index and float of an in-memory Bsp (what parseBsp runs after decoding). Throws FormatError.
void validateBsp(const Bsp& bsp, const std::string& name);

std::vector<uint8_t> serializeBsp(const Bsp& bsp);
// Writes to PATH.tmp-XXXX in the same folder, fsyncs, renames over `path`. Throws FormatError on failure,
// leaving any existing `path` untouched.
void writeBspAtomic(const Bsp& bsp, const std::string& path);

// Makes a lit BSP unlit the way the BSP stage leaves it: lightmapNum -3, zero lightmap fields, vertex
// lightmap coordinates and colours zeroed, lightmaps and grid lumps empty (for tests and benchmarks that
// relight shipped maps).
void makeUnlit(Bsp& bsp);

// Writes `bytes` atomically (temporary file in the same folder, fsync, rename). Throws FormatError.
void writeFileAtomic(const std::string& path, std::span<const uint8_t> bytes);
std::vector<uint8_t> readWholeFile(const std::string& path); // throws FormatError

} // namespace bsp
