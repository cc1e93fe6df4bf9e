// A corpus of broken BSPs made from a real one: each must give a FormatError naming the file and the
// problem, never a crash or an out-of-bounds read (run under Q3LIGHT_SANITIZE to check the latter).
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "bsp/error.h"
#include "tests/support/test_support.h"

namespace {

constexpr size_t kHeaderBytes = 8 + bsp::kLumpCount * 8;
const std::string kName = "broken.bsp";

const std::vector<uint8_t>& original() {
    static const std::vector<uint8_t> bytes = q3test::readOpenArena("maps/oacmpdm8.bsp");
    return bytes;
}

int32_t readInt(const std::vector<uint8_t>& b, size_t at) {
    int32_t v;
    std::memcpy(&v, b.data() + at, 4);
    return v;
}
void writeInt(std::vector<uint8_t>& b, size_t at, int32_t v) {
    std::memcpy(b.data() + at, &v, 4);
}
void writeFloat(std::vector<uint8_t>& b, size_t at, float v) {
    std::memcpy(b.data() + at, &v, 4);
}

// Header fields, read here independently of bsp.cpp.
int32_t lumpOffset(const std::vector<uint8_t>& b, int lump) {
    return readInt(b, 8 + size_t(lump) * 8);
}
int32_t lumpLength(const std::vector<uint8_t>& b, int lump) {
    return readInt(b, 12 + size_t(lump) * 8);
}
void setLump(std::vector<uint8_t>& b, int lump, int32_t offset, int32_t length) {
    writeInt(b, 8 + size_t(lump) * 8, offset);
    writeInt(b, 12 + size_t(lump) * 8, length);
}
// Byte position of field `fieldOffset` of record `index` in a lump of `recordSize`-byte records.
size_t recordField(const std::vector<uint8_t>& b, int lump, size_t recordSize, size_t index,
                   size_t fieldOffset) {
    return size_t(lumpOffset(b, lump)) + index * recordSize + fieldOffset;
}
size_t records(const std::vector<uint8_t>& b, int lump, size_t recordSize) {
    return size_t(lumpLength(b, lump)) / recordSize;
}

// Applies `edit` to a copy of the real BSP and expects FormatError("broken.bsp: …phrase…").
void expectError(const std::function<void(std::vector<uint8_t>&)>& edit, const std::string& phrase) {
    std::vector<uint8_t> bytes = original();
    edit(bytes);
    try {
        bsp::parseBsp(bytes, kName);
        ADD_FAILURE() << "no error; expected \"" << phrase << "\"";
    } catch (const bsp::FormatError& e) {
        const std::string what = e.what();
        EXPECT_EQ(e.file(), kName);
        EXPECT_EQ(what.rfind(kName + ": ", 0), 0u) << what;
        EXPECT_NE(what.find(phrase), std::string::npos) << "expected \"" << phrase << "\" in: " << what;
        EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
}

TEST(BspMalformed, TheBaseFileIsValid) {
    const bsp::Bsp b = bsp::parseBsp(original(), kName);
    EXPECT_GT(b.surfaces.size(), 0u);
    EXPECT_GT(b.nodes.size(), 0u);
    EXPECT_GT(b.numLightmaps(), 0);
}

TEST(BspMalformed, TruncatedAnywhere) {
    const std::vector<uint8_t>& whole = original();
    size_t dataEnd = 0;
    for (int i = 0; i < bsp::kLumpCount; ++i)
        dataEnd = std::max(dataEnd, size_t(lumpOffset(whole, i)) + size_t(lumpLength(whole, i)));
    ASSERT_LE(dataEnd, whole.size());
    std::vector<size_t> cuts = {0, 1, 3, 4, 7, 8, 100, kHeaderBytes - 1};
    for (size_t cut = kHeaderBytes; cut < dataEnd; cut += dataEnd / 97 + 1)
        cuts.push_back(cut);
    cuts.push_back(dataEnd - 1);
    for (size_t cut : cuts) {
        const std::vector<uint8_t> prefix(whole.begin(), whole.begin() + cut);
        try {
            bsp::parseBsp(prefix, kName);
            ADD_FAILURE() << "a " << cut << "-byte prefix parsed";
        } catch (const bsp::FormatError& e) {
            const std::string what = e.what();
            EXPECT_EQ(what.rfind(kName + ": ", 0), 0u) << what;
            const char* phrase = cut < kHeaderBytes ? "truncated" : "past the end of the file";
            EXPECT_NE(what.find(phrase), std::string::npos) << cut << ": " << what;
        }
    }
}

TEST(BspMalformed, HeaderProblems) {
    expectError([](auto& b) { std::memcpy(b.data(), "VBSP", 4); }, "not an IBSP file (magic \"VBSP\")");
    expectError([](auto& b) { writeInt(b, 4, 47); }, "unsupported BSP version 47");
    expectError([](auto& b) { writeInt(b, 4, 0x2e000000); }, "unsupported BSP version");
    expectError([](auto& b) { setLump(b, bsp::LumpPlanes, int32_t(b.size()) - 8, 16); },
                "lump 2 (planes) ends at byte");
    expectError([](auto& b) { setLump(b, bsp::LumpNodes, lumpOffset(b, bsp::LumpNodes), -36); },
                "negative offset or length");
    expectError([](auto& b) { setLump(b, bsp::LumpNodes, std::numeric_limits<int32_t>::max(), 36); },
                "past the end of the file");
    expectError([](auto& b) { setLump(b, bsp::LumpShaders, 16, 72); }, "overlaps the header");
    expectError(
        [](auto& b) {
            setLump(b, bsp::LumpSurfaces, lumpOffset(b, bsp::LumpSurfaces),
                    lumpLength(b, bsp::LumpSurfaces) - 4);
        },
        "lump 13 (surfaces) length");
    expectError(
        [](auto& b) {
            setLump(b, bsp::LumpDrawVerts, lumpOffset(b, bsp::LumpDrawVerts),
                    lumpLength(b, bsp::LumpDrawVerts) - 1);
        },
        "is not a multiple of its 44-byte record");
    expectError(
        [](auto& b) {
            setLump(b, bsp::LumpLightmaps, lumpOffset(b, bsp::LumpLightmaps),
                    lumpLength(b, bsp::LumpLightmaps) - 3);
        },
        "lightmaps lump length");
    expectError(
        [](auto& b) {
            // Planes moved onto the shaders' bytes.
            setLump(b, bsp::LumpPlanes, lumpOffset(b, bsp::LumpShaders), 16 * 4);
        },
        "overlaps lump");
}

TEST(BspMalformed, IndexesOutOfRange) {
    constexpr size_t kSurface = 104, kNode = 36;
    const std::vector<uint8_t>& b0 = original();
    const auto numShaders = int32_t(records(b0, bsp::LumpShaders, 72));
    const auto numVerts = int32_t(records(b0, bsp::LumpDrawVerts, 44));
    const auto numIndexes = int32_t(records(b0, bsp::LumpDrawIndexes, 4));
    const auto numLightmaps = lumpLength(b0, bsp::LumpLightmaps) / (128 * 128 * 3);
    const auto numNodes = int32_t(records(b0, bsp::LumpNodes, kNode));
    const auto numLeafs = int32_t(records(b0, bsp::LumpLeafs, 48));
    const auto numPlanes = int32_t(records(b0, bsp::LumpPlanes, 16));
    const size_t last = records(b0, bsp::LumpSurfaces, kSurface) - 1;
    auto surfaceField = [&](size_t index, size_t field) {
        return recordField(b0, bsp::LumpSurfaces, kSurface, index, field);
    };
    // The first surface with triangles (patches have no indexes in the file).
    size_t tri = 0;
    while (tri <= last && readInt(b0, surfaceField(tri, 24)) == 0)
        ++tri;
    ASSERT_LE(tri, last);
    const std::string triName = "surface " + std::to_string(tri);

    expectError([&](auto& b) { writeInt(b, surfaceField(0, 0), numShaders); }, "surface 0 has shaderNum");
    expectError([&](auto& b) { writeInt(b, surfaceField(last, 0), -1); }, "has shaderNum -1");
    expectError([&](auto& b) { writeInt(b, surfaceField(3, 8), 9); }, "surface 3 has unknown type 9");
    expectError([&](auto& b) { writeInt(b, surfaceField(0, 12), numVerts); }, "surface 0 has firstVert");
    expectError([&](auto& b) { writeInt(b, surfaceField(0, 16), std::numeric_limits<int32_t>::max()); },
                "surface 0 has firstVert");
    expectError([&](auto& b) { writeInt(b, surfaceField(tri, 20), numIndexes); },
                triName + " has firstIndex");
    expectError([&](auto& b) { writeInt(b, surfaceField(tri, 20), -6); }, triName + " has firstIndex");
    expectError([&](auto& b) { writeInt(b, surfaceField(2, 28), numLightmaps); },
                "surface 2 has lightmapNum");
    expectError([&](auto& b) { writeInt(b, surfaceField(2, 28), -5); }, "surface 2 has lightmapNum -5");
    // A triangle index past the surface's own vertices.
    expectError(
        [&](auto& b) {
            const int32_t firstIndex = readInt(b, surfaceField(tri, 20));
            const int32_t vertsOfSurface = readInt(b, surfaceField(tri, 16));
            writeInt(b, size_t(lumpOffset(b, bsp::LumpDrawIndexes)) + size_t(firstIndex) * 4, vertsOfSurface);
        },
        triName + " index 0 is vertex");

    const size_t childField = 4;
    expectError([&](auto& b) { writeInt(b, recordField(b, bsp::LumpNodes, kNode, 0, childField), numNodes); },
                "node 0 has child");
    expectError(
        [&](auto& b) {
            writeInt(b, recordField(b, bsp::LumpNodes, kNode, 5, childField + 4), -(numLeafs + 1));
        },
        "node 5 has child");
    expectError([&](auto& b) { writeInt(b, recordField(b, bsp::LumpNodes, kNode, 0, 0), numPlanes); },
                "node 0 has planeNum");
    // A leaf's surface list past the leafsurfaces lump.
    expectError([&](auto& b) { writeInt(b, recordField(b, bsp::LumpLeafs, 48, 1, 32), 1 << 30); },
                "leaf 1 has leaf surfaces");
    // A model's surfaces past the surfaces lump.
    expectError([&](auto& b) { writeInt(b, recordField(b, bsp::LumpModels, 40, 0, 28), int32_t(last + 2)); },
                "model 0 has surfaces");
}

TEST(BspMalformed, NonFiniteFloats) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    expectError([&](auto& b) { writeFloat(b, recordField(b, bsp::LumpDrawVerts, 44, 0, 0), nan); },
                "vertex 0 has a non-finite position");
    expectError([&](auto& b) { writeFloat(b, recordField(b, bsp::LumpDrawVerts, 44, 7, 8), inf); },
                "vertex 7 has a non-finite position");
    expectError([&](auto& b) { writeFloat(b, recordField(b, bsp::LumpDrawVerts, 44, 2, 28), nan); },
                "vertex 2 has a non-finite normal");
    expectError([&](auto& b) { writeFloat(b, recordField(b, bsp::LumpPlanes, 16, 3, 12), nan); },
                "plane 3 is not finite");
    expectError([&](auto& b) { writeFloat(b, recordField(b, bsp::LumpModels, 40, 0, 12), -inf); },
                "model 0 bounds are not finite");
}

TEST(BspMalformed, VisibilityHeader) {
    ASSERT_GT(lumpLength(original(), bsp::LumpVisibility), 8);
    expectError([](auto& b) { writeInt(b, size_t(lumpOffset(b, bsp::LumpVisibility)), 1 << 20); },
                "visibility lump");
    expectError([](auto& b) { writeInt(b, size_t(lumpOffset(b, bsp::LumpVisibility)) + 4, -1); },
                "visibility lump");
}

TEST(BspMalformed, RandomCorruptionNeverCrashes) {
    // Random byte changes in the header and the records: each result parses or throws FormatError.
    std::mt19937 random(1234);
    int rejected = 0;
    constexpr int kTrials = 150;
    for (int trial = 0; trial < kTrials; ++trial) {
        std::vector<uint8_t> bytes = original();
        const int edits = 1 + int(random() % 8);
        for (int e = 0; e < edits; ++e) {
            // Half of the edits in the header, where they matter most.
            const size_t at = (random() % 2) ? random() % kHeaderBytes : random() % bytes.size();
            bytes[at] = uint8_t(random());
        }
        try {
            bsp::parseBsp(bytes, kName);
        } catch (const bsp::FormatError& e) {
            ++rejected;
            EXPECT_EQ(std::string(e.what()).rfind(kName + ": ", 0), 0u) << e.what();
        }
    }
    EXPECT_GT(rejected, kTrials / 4);
}

TEST(BspMalformed, MissingFile) {
    try {
        bsp::readBsp("/nonexistent/folder/x.bsp");
        FAIL() << "no error";
    } catch (const bsp::FormatError& e) {
        EXPECT_EQ(e.file(), "/nonexistent/folder/x.bsp");
        EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos) << e.what();
    }
}

} // namespace
