#include "fuzz/harness.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string_view>

#include "bsp/bsp.h"
#include "bsp/entities.h"
#include "bsp/error.h"
#include "bsp/filesystem.h"
#include "bsp/image.h"
#include "bsp/map_file.h"
#include "bsp/shader_script.h"
#include "bsp/srf.h"

namespace q3fuzz {

namespace {

std::string_view asText(std::span<const uint8_t> bytes) {
    return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

template <typename T> bool sameBytes(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool sameLumps(const bsp::Bsp& a, const bsp::Bsp& b) {
    return a.entities == b.entities && sameBytes(a.shaders, b.shaders) && sameBytes(a.planes, b.planes) &&
           sameBytes(a.nodes, b.nodes) && sameBytes(a.leafs, b.leafs) && sameBytes(a.leafSurfaces, b.leafSurfaces) &&
           sameBytes(a.leafBrushes, b.leafBrushes) && sameBytes(a.models, b.models) &&
           sameBytes(a.brushes, b.brushes) && sameBytes(a.brushSides, b.brushSides) &&
           sameBytes(a.drawVerts, b.drawVerts) && sameBytes(a.drawIndexes, b.drawIndexes) &&
           sameBytes(a.fogs, b.fogs) && sameBytes(a.surfaces, b.surfaces) && a.lightmaps == b.lightmaps &&
           sameBytes(a.lightGrid, b.lightGrid) && a.visibility.numClusters == b.visibility.numClusters &&
           a.visibility.clusterBytes == b.visibility.clusterBytes && a.visibility.bits == b.visibility.bits;
}

void touchEntity(const bsp::Entity& e) {
    for (const auto& [key, value] : e.pairs) {
        check(e.find(key) != nullptr, "Entity::find misses a key the entity has");
        check(e.get(key) == *e.find(key), "Entity::get differs from Entity::find");
        // Like atof, the getters give NaN and infinity for "nan", "inf", "info_null": callers check.
        (void)e.getFloat(key);
        (void)e.getInt(key);
        (void)e.getVec3(key);
        (void)e.getColor(key);
    }
    (void)e.classname();
}

} // namespace

void check(bool condition, const char* what) {
    if (condition) return;
    std::fprintf(stderr, "q3fuzz: invariant broken: %s\n", what);
    std::abort();
}

void runBsp(std::span<const uint8_t> bytes) {
    bsp::Bsp parsed;
    try {
        parsed = bsp::parseBsp(bytes, "fuzz.bsp");
    } catch (const bsp::FormatError&) {
        return;
    }
    for (size_t i = 0; i < parsed.surfaces.size(); ++i)
        (void)parsed.shaderName(int(i));
    const int clusters = parsed.visibility.numClusters;
    for (int from = -1; from <= clusters && from < 64; ++from)
        for (int to = -1; to <= clusters && to < 64; ++to)
            (void)parsed.visibility.visible(from, to);

    // What the light compiler writes back must read again as the same lumps, and a second write must
    // give the same bytes as the first.
    const std::vector<uint8_t> written = bsp::serializeBsp(parsed);
    bsp::Bsp again;
    try {
        again = bsp::parseBsp(written, "fuzz.bsp (rewritten)");
    } catch (const bsp::FormatError& e) {
        std::fprintf(stderr, "%s\n", e.what());
        check(false, "a parsed BSP, serialized, does not parse again");
    }
    check(sameLumps(parsed, again), "a parsed BSP, serialized and parsed again, has different lumps");
    check(bsp::serializeBsp(again) == written, "serializing a rewritten BSP again gives different bytes");
}

void runEntities(std::span<const uint8_t> bytes) {
    std::vector<bsp::Entity> entities;
    try {
        entities = bsp::parseEntities(asText(bytes), "fuzz entities");
    } catch (const bsp::FormatError&) {
        return;
    }
    for (const bsp::Entity& e : entities)
        touchEntity(e);
    (void)bsp::findEntity(entities, "worldspawn");

    // The light compiler writes the lump with serializeEntities: it must read back as the same pairs.
    const std::string text = bsp::serializeEntities(entities);
    std::vector<bsp::Entity> again;
    try {
        again = bsp::parseEntities(text, "fuzz entities (rewritten)");
    } catch (const bsp::FormatError& e) {
        std::fprintf(stderr, "%s\n", e.what());
        check(false, "serialized entities do not parse again");
    }
    check(again.size() == entities.size(), "serialized entities parse to a different count");
    for (size_t i = 0; i < entities.size(); ++i)
        check(again[i].pairs == entities[i].pairs, "serialized entities parse to different pairs");
}

void runMap(std::span<const uint8_t> bytes) {
    bsp::MapFile map;
    try {
        map = bsp::parseMap(asText(bytes), "fuzz.map");
    } catch (const bsp::FormatError&) {
        return;
    }
    for (const bsp::MapEntity& e : map.entities) {
        touchEntity(e.entity);
        for (const bsp::MapBrush& b : e.brushes)
            for (const bsp::MapBrushSide& s : b.sides)
                for (const auto& p : s.points)
                    check(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z),
                          "a .map brush plane point is not finite");
        for (const bsp::MapPatch& p : e.patches) {
            check(p.width >= 3 && p.height >= 3 && p.width % 2 == 1 && p.height % 2 == 1,
                  "a .map patch has a bad size");
            check(p.xyz.size() == size_t(p.width) * size_t(p.height) && p.st.size() == p.xyz.size() * 2,
                  "a .map patch does not hold width × height points");
            check(p.controlIndex(p.width - 1, p.height - 1) < p.xyz.size(), "patch controlIndex out of range");
        }
    }
    const std::vector<const bsp::MapEntity*> lights = map.lights();
    for (const bsp::MapEntity* e : lights)
        check(e >= map.entities.data() && e < map.entities.data() + map.entities.size(),
              "MapFile::lights points outside the entities");
    if (const bsp::MapEntity* w = map.worldspawn())
        check(w >= map.entities.data() && w < map.entities.data() + map.entities.size(),
              "MapFile::worldspawn points outside the entities");
}

void runSrf(std::span<const uint8_t> bytes) {
    bsp::SrfFile srf;
    try {
        srf = bsp::parseSrf(asText(bytes), "fuzz.srf");
    } catch (const bsp::FormatError&) {
        return;
    }
    const int count = int(srf.surfaces.size());
    for (int i = -1; i <= count && i < 4096; ++i) {
        const bsp::SurfaceExtra e = srf.resolved(i);
        if (e.longestCurve) check(std::isfinite(*e.longestCurve), "srf longestCurve is not finite");
        for (const auto& v : {e.ambientColor, e.lightmapAxis})
            if (v) check(std::isfinite(v->x) && std::isfinite(v->y) && std::isfinite(v->z), "srf vector not finite");
    }
}

void runShader(std::span<const uint8_t> bytes) {
    bsp::ShaderLibrary library;
    library.addScript(asText(bytes), "scripts/fuzz.shader");
    for (const auto& [key, shader] : library.all()) {
        check(library.find(shader.name) == &shader, "ShaderLibrary::find misses a shader by its own name");
        (void)shader.colorImage();
        (void)shader.hasLightmapStage();
        (void)shader.hasSurfaceParm("nolightmap");
        (void)shader.find("q3map_sun");
        for (const bsp::SunParams& sun : shader.suns)
            check(std::isfinite(sun.intensity) && std::isfinite(sun.color.r) && std::isfinite(sun.color.g) &&
                      std::isfinite(sun.color.b) && std::isfinite(sun.degrees) && std::isfinite(sun.elevation) &&
                      std::isfinite(sun.deviance) && sun.samples >= 1,
                  "a parsed sun has a non-finite value");
        for (const auto& v : {shader.surfaceLight, shader.lightSubdivide, shader.backsplashFraction,
                              shader.backsplashDistance, shader.bounceScale, shader.shadeAngle, shader.vertexScale,
                              shader.lightmapBrightness})
            if (v) check(std::isfinite(*v), "a typed shader value is not finite");
    }
    for (const bsp::ShaderParseError& e : library.errors())
        check(e.line >= 1 && !e.message.empty(), "a shader error has no line or no message");
}

void runPk3(std::span<const uint8_t> bytes, const std::filesystem::path& scratch) {
    namespace fs = std::filesystem;
    const fs::path game = scratch / "baseq3";
    std::error_code ec;
    fs::remove_all(game, ec);
    fs::create_directories(game);
    {
        std::ofstream out(game / "fuzz.pk3", std::ios::binary);
        out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    }
    try {
        const bsp::FileSystem files(bsp::FileSystemOptions{{scratch.string()}, "baseq3", ""});
        size_t reads = 0;
        for (const char* folder : {"", "scripts", "maps", "textures", "a"}) {
            for (const std::string& name : files.list(folder, "")) {
                check(files.exists(name), "FileSystem::list names a file that does not exist");
                (void)files.describe(name);
                if (++reads > 64) continue; // enough members per input
                try {
                    const auto content = files.read(name);
                    check(content.has_value(), "FileSystem::read misses a listed file");
                } catch (const bsp::FormatError&) {
                    // A corrupt member is reported by read(), naming it.
                }
            }
        }
        try {
            const bsp::ShaderLibrary shaders = bsp::ShaderLibrary::loadAll(files);
            (void)shaders.size();
        } catch (const bsp::FormatError&) {
        }
    } catch (const bsp::FormatError&) {
        // Not a zip archive: reported by the constructor, naming the pk3.
    }
}

void runImage(std::span<const uint8_t> bytes) {
    if (bytes.empty()) return;
    static constexpr const char* kNames[] = {"fuzz.tga", "fuzz.jpg", "fuzz.png", "fuzz"};
    const char* name = kNames[bytes[0] % 4];
    try {
        const bsp::Image image = bsp::decodeImage(bytes.subspan(1), name);
        check(image.width > 0 && image.height > 0 && image.channels == 4, "decoded image has bad dimensions");
        check(image.rgba.size() == size_t(image.width) * size_t(image.height) * 4,
              "decoded image has the wrong number of bytes");
        for (float v : image.average())
            check(v >= 0.0f && v <= 1.0f, "image average outside 0..1");
    } catch (const bsp::FormatError&) {
    }
}

const std::vector<Target>& targets() {
    static const std::vector<Target> kTargets = {
        {"bsp", [](std::span<const uint8_t> b, const std::filesystem::path&) { runBsp(b); }},
        {"entities", [](std::span<const uint8_t> b, const std::filesystem::path&) { runEntities(b); }},
        {"map", [](std::span<const uint8_t> b, const std::filesystem::path&) { runMap(b); }},
        {"srf", [](std::span<const uint8_t> b, const std::filesystem::path&) { runSrf(b); }},
        {"shader", [](std::span<const uint8_t> b, const std::filesystem::path&) { runShader(b); }},
        {"pk3", [](std::span<const uint8_t> b, const std::filesystem::path& s) { runPk3(b, s); }},
        {"image", [](std::span<const uint8_t> b, const std::filesystem::path&) { runImage(b); }},
    };
    return kTargets;
}

} // namespace q3fuzz
