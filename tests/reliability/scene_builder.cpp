#include "reliability/scene_builder.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "reliability/process.h"
#include "support/test_support.h"

namespace q3rel {

namespace fs = std::filesystem;

namespace {

constexpr int32_t kContentsSolid = 0x1;
constexpr int32_t kSurfNoDraw = 0x80;
constexpr const char* kCaulk = "textures/q3light_test/caulk";

bsp::DrawVert vertex(const glm::vec3& p, const glm::vec3& n) {
    bsp::DrawVert v{};
    for (int k = 0; k < 3; ++k) {
        v.xyz[k] = p[k];
        v.normal[k] = n[k];
    }
    // Any finite texture projection: the shaders are uniform colours.
    v.st[0] = (p.x + p.y) / 128.0f;
    v.st[1] = (p.z - p.y) / 128.0f;
    v.color[3] = 255;
    return v;
}

// A surface as the BSP stage leaves it: no fog, no lightmap yet.
bsp::Surface unlitSurface(int shader, int32_t type, int32_t firstVert, int32_t numVerts) {
    bsp::Surface s{};
    s.shaderNum = shader;
    s.fogNum = -1;
    s.surfaceType = type;
    s.firstVert = firstVert;
    s.numVerts = numVerts;
    s.lightmapNum = bsp::kLightmapByVertex;
    return s;
}

std::string vecText(const glm::vec3& v) {
    char text[96];
    std::snprintf(text, sizeof text, "%g %g %g", double(v.x), double(v.y), double(v.z));
    return text;
}

} // namespace

SceneBuilder::SceneBuilder() {
    worldspawn_.set("classname", "worldspawn");
    worldspawn_.set("message", "q3light reliability scene");
}

int SceneBuilder::shaderIndex(const std::string& name, int surfaceFlags, int contentFlags) {
    for (size_t i = 0; i < bsp_.shaders.size(); ++i)
        if (bsp_.shaders[i].nameString() == name) return int(i);
    bsp::Shader s{};
    std::strncpy(s.name, name.c_str(), sizeof s.name - 1);
    s.surfaceFlags = surfaceFlags;
    s.contentFlags = contentFlags;
    bsp_.shaders.push_back(s);
    return int(bsp_.shaders.size()) - 1;
}

int SceneBuilder::plane(const glm::vec3& normal, float dist) {
    bsp::Plane p{};
    for (int k = 0; k < 3; ++k)
        p.normal[k] = normal[k];
    p.dist = dist;
    bsp_.planes.push_back(p);
    return int(bsp_.planes.size()) - 1;
}

int SceneBuilder::quad(const glm::vec3& corner, const glm::vec3& u, const glm::vec3& v,
                       const glm::vec3& normal, const std::string& shader, int surfaceFlags) {
    bsp::Surface s = unlitSurface(shaderIndex(shader, surfaceFlags, kContentsSolid), bsp::SurfacePlanar,
                                  int32_t(bsp_.drawVerts.size()), 4);
    s.firstIndex = int32_t(bsp_.drawIndexes.size());
    s.numIndexes = 6;
    const glm::vec3 n = glm::normalize(normal);
    for (const glm::vec3& p : {corner, corner + u, corner + u + v, corner + v})
        bsp_.drawVerts.push_back(vertex(p, n));
    // Quake 3 winds triangles clockwise seen from the front: (p1 - p0) × (p2 - p0) points away from it.
    const bool frontIsCross = glm::dot(glm::cross(u, v), n) > 0.0f;
    const int32_t order[2][6] = {{0, 1, 2, 0, 2, 3}, {0, 3, 2, 0, 2, 1}};
    for (int32_t i : order[frontIsCross ? 1 : 0])
        bsp_.drawIndexes.push_back(i);
    for (int k = 0; k < 3; ++k) {
        s.lightmapOrigin[k] = corner[k];
        s.lightmapVecs[2][k] = n[k];
    }
    bsp_.surfaces.push_back(s);
    return int(bsp_.surfaces.size()) - 1;
}

int SceneBuilder::flatPatch(const glm::vec3& corner, const glm::vec3& u, const glm::vec3& v,
                            const glm::vec3& normal, const std::string& shader) {
    bsp::Surface s = unlitSurface(shaderIndex(shader, 0, kContentsSolid), bsp::SurfacePatch,
                                  int32_t(bsp_.drawVerts.size()), 9);
    s.patchWidth = 3;
    s.patchHeight = 3;
    const glm::vec3 n = glm::normalize(normal);
    for (int row = 0; row < 3; ++row)
        for (int column = 0; column < 3; ++column)
            bsp_.drawVerts.push_back(
                vertex(corner + u * (float(column) / 2.0f) + v * (float(row) / 2.0f), n));
    bsp_.surfaces.push_back(s);
    return int(bsp_.surfaces.size()) - 1;
}

int SceneBuilder::patch(const std::array<glm::vec3, 9>& controls, const std::array<glm::vec3, 9>& normals,
                        const std::string& shader) {
    bsp::Surface s = unlitSurface(shaderIndex(shader, 0, kContentsSolid), bsp::SurfacePatch,
                                  int32_t(bsp_.drawVerts.size()), 9);
    s.patchWidth = 3;
    s.patchHeight = 3;
    for (size_t k = 0; k < 9; ++k)
        bsp_.drawVerts.push_back(vertex(controls[k], glm::normalize(normals[k])));
    bsp_.surfaces.push_back(s);
    return int(bsp_.surfaces.size()) - 1;
}

int SceneBuilder::solidBox(const glm::vec3& mins, const glm::vec3& maxs) {
    bsp::Brush b{};
    b.firstSide = int32_t(bsp_.brushSides.size());
    b.numSides = 6;
    b.shaderNum = shaderIndex(kCaulk, kSurfNoDraw, kContentsSolid);
    for (int axis = 0; axis < 3; ++axis) {
        for (int sign : {1, -1}) {
            glm::vec3 n(0.0f);
            n[axis] = float(sign);
            bsp::BrushSide side{};
            side.planeNum = plane(n, sign > 0 ? maxs[axis] : -mins[axis]);
            side.shaderNum = b.shaderNum;
            bsp_.brushSides.push_back(side);
        }
    }
    bsp_.brushes.push_back(b);
    return int(bsp_.brushes.size()) - 1;
}

void SceneBuilder::drawnBox(const glm::vec3& lo, const glm::vec3& hi, const std::string& shader) {
    solidBox(lo, hi);
    const glm::vec3 d = hi - lo;
    const glm::vec3 x(d.x, 0, 0), y(0, d.y, 0), z(0, 0, d.z);
    quad({lo.x, lo.y, hi.z}, x, y, {0, 0, 1}, shader); // top
    quad(lo, x, y, {0, 0, -1}, shader);                // bottom
    quad({hi.x, lo.y, lo.z}, y, z, {1, 0, 0}, shader); // +x
    quad(lo, y, z, {-1, 0, 0}, shader);                // -x
    quad({lo.x, hi.y, lo.z}, x, z, {0, 1, 0}, shader); // +y
    quad(lo, x, z, {0, -1, 0}, shader);                // -y
}

void SceneBuilder::room(const glm::vec3& lo, const glm::vec3& hi, float t, const std::string& shader) {
    const glm::vec3 d = hi - lo;
    // Six slabs, overlapping at the corners so that the shell is closed.
    solidBox({lo.x - t, lo.y - t, lo.z - t}, {hi.x + t, hi.y + t, lo.z}); // floor
    solidBox({lo.x - t, lo.y - t, hi.z}, {hi.x + t, hi.y + t, hi.z + t}); // ceiling
    solidBox({lo.x - t, lo.y - t, lo.z}, {lo.x, hi.y + t, hi.z});         // -x wall
    solidBox({hi.x, lo.y - t, lo.z}, {hi.x + t, hi.y + t, hi.z});         // +x wall
    solidBox({lo.x, lo.y - t, lo.z}, {hi.x, lo.y, hi.z});                 // -y wall
    solidBox({lo.x, hi.y, lo.z}, {hi.x, hi.y + t, hi.z});                 // +y wall
    const glm::vec3 x(d.x, 0, 0), y(0, d.y, 0), z(0, 0, d.z);
    quad(lo, x, y, {0, 0, 1}, shader);                  // floor, facing up
    quad({lo.x, lo.y, hi.z}, x, y, {0, 0, -1}, shader); // ceiling, facing down
    quad(lo, y, z, {1, 0, 0}, shader);                  // -x wall, facing +x
    quad({hi.x, lo.y, lo.z}, y, z, {-1, 0, 0}, shader); // +x wall, facing -x
    quad(lo, x, z, {0, 1, 0}, shader);                  // -y wall, facing +y
    quad({lo.x, hi.y, lo.z}, x, z, {0, -1, 0}, shader); // +y wall, facing -y
}

void SceneBuilder::light(const glm::vec3& origin, float intensity, const std::string& color) {
    bsp::Entity e;
    e.set("classname", "light");
    e.set("origin", vecText(origin));
    char value[32];
    std::snprintf(value, sizeof value, "%g", double(intensity));
    e.set("light", value);
    if (!color.empty()) e.set("_color", color);
    entities_.push_back(e);
}

void SceneBuilder::worldspawnKey(const std::string& key, const std::string& value) {
    worldspawn_.set(key, value);
}

bsp::Bsp SceneBuilder::build() const {
    bsp::Bsp b = bsp_;
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (const bsp::DrawVert& v : b.drawVerts)
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], v.xyz[k]);
            hi[k] = std::max(hi[k], v.xyz[k]);
        }
    if (b.drawVerts.empty()) lo = hi = glm::vec3(0.0f);
    bsp::Model world{};
    for (int k = 0; k < 3; ++k) {
        world.mins[k] = lo[k];
        world.maxs[k] = hi[k];
    }
    world.numSurfaces = int32_t(b.surfaces.size());
    world.numBrushes = int32_t(b.brushes.size());
    b.models = {world};
    bsp::Leaf leaf{};
    leaf.cluster = 0;
    for (int k = 0; k < 3; ++k) {
        leaf.mins[k] = int32_t(std::floor(lo[k])) - 1;
        leaf.maxs[k] = int32_t(std::ceil(hi[k])) + 1;
    }
    leaf.numLeafSurfaces = int32_t(b.surfaces.size());
    leaf.numLeafBrushes = int32_t(b.brushes.size());
    b.leafs = {leaf};
    for (size_t i = 0; i < b.surfaces.size(); ++i)
        b.leafSurfaces.push_back(int32_t(i));
    for (size_t i = 0; i < b.brushes.size(); ++i)
        b.leafBrushes.push_back(int32_t(i));
    std::vector<bsp::Entity> all{worldspawn_};
    all.insert(all.end(), entities_.begin(), entities_.end());
    b.entities = bsp::serializeEntities(all);
    b.entities.push_back('\0');
    bsp::validateBsp(b, "SceneBuilder");
    return b;
}

std::string SceneBuilder::mapText() const {
    std::vector<bsp::Entity> all{worldspawn_};
    all.insert(all.end(), entities_.begin(), entities_.end());
    return bsp::serializeEntities(all);
}

fs::path SceneBuilder::write(const fs::path& root, const std::string& name) const {
    if (!fs::exists(root / "baseq3" / "scripts"))
        fs::copy(q3test::testMapsBase(), root, fs::copy_options::recursive);
    const fs::path maps = root / "baseq3" / "maps";
    fs::create_directories(maps);
    writeBytes(maps / (name + ".bsp"), bsp::serializeBsp(build()));
    writeText(maps / (name + ".map"), mapText());
    return maps / (name + ".map");
}

namespace {

glm::vec3 xyzOf(const bsp::DrawVert& v) {
    return {v.xyz[0], v.xyz[1], v.xyz[2]};
}

} // namespace

std::optional<glm::vec3> lightmapOfSurfaceAt(const bsp::Bsp& b, int surface, const glm::vec3& point) {
    const bsp::Surface& s = b.surfaces.at(size_t(surface));
    if (s.lightmapNum < 0 || size_t(s.lightmapNum) >= size_t(b.numLightmaps())) return std::nullopt;
    const bsp::DrawVert* verts = &b.drawVerts[size_t(s.firstVert)];
    if (s.surfaceType == bsp::SurfacePatch) {
        // Flat patch: solve point = corner + a·u + b·v over the control grid's outer corners.
        const int w = s.patchWidth, h = s.patchHeight;
        const glm::vec3 corner = xyzOf(verts[0]);
        const glm::vec3 u = xyzOf(verts[w - 1]) - corner, v = xyzOf(verts[size_t(w) * (h - 1)]) - corner;
        const glm::vec3 q = point - corner;
        const float uu = glm::dot(u, u), uv = glm::dot(u, v), vv = glm::dot(v, v);
        const float qu = glm::dot(q, u), qv = glm::dot(q, v), det = uu * vv - uv * uv;
        if (det <= 0.0f) return std::nullopt;
        const float a = (vv * qu - uv * qv) / det, c = (uu * qv - uv * qu) / det;
        if (a < -1e-4f || a > 1.0001f || c < -1e-4f || c > 1.0001f) return std::nullopt;
        const float gx = std::clamp(a, 0.0f, 1.0f) * float(w - 1),
                    gy = std::clamp(c, 0.0f, 1.0f) * float(h - 1);
        const int i0 = std::min(int(gx), w - 2), j0 = std::min(int(gy), h - 2);
        const float fx = gx - float(i0), fy = gy - float(j0);
        auto st = [&](int i, int j, int k) { return verts[size_t(j) * w + i].lightmap[k]; };
        float lm[2];
        for (int k = 0; k < 2; ++k)
            lm[k] = (st(i0, j0, k) * (1 - fx) + st(i0 + 1, j0, k) * fx) * (1 - fy) +
                    (st(i0, j0 + 1, k) * (1 - fx) + st(i0 + 1, j0 + 1, k) * fx) * fy;
        return q3test::samplePage(b, s.lightmapNum, lm[0], lm[1]);
    }
    for (int k = 0; k + 2 < s.numIndexes; k += 3) {
        const bsp::DrawVert* v[3];
        for (int c = 0; c < 3; ++c)
            v[c] = &verts[size_t(b.drawIndexes[size_t(s.firstIndex + k + c)])];
        const glm::vec3 a = xyzOf(*v[0]), e1 = xyzOf(*v[1]) - a, e2 = xyzOf(*v[2]) - a;
        const glm::vec3 n = glm::cross(e1, e2);
        const float area2 = glm::length(n);
        if (area2 <= 0.0f || std::abs(glm::dot(point - a, n / area2)) > 0.5f) continue;
        const glm::vec3 q = point - a;
        const float d00 = glm::dot(e1, e1), d01 = glm::dot(e1, e2), d11 = glm::dot(e2, e2);
        const float d20 = glm::dot(q, e1), d21 = glm::dot(q, e2), denom = d00 * d11 - d01 * d01;
        const float bv = (d11 * d20 - d01 * d21) / denom, bw = (d00 * d21 - d01 * d20) / denom,
                    bu = 1 - bv - bw;
        if (bu < -1e-4f || bv < -1e-4f || bw < -1e-4f) continue;
        return q3test::samplePage(b, s.lightmapNum,
                                  bu * v[0]->lightmap[0] + bv * v[1]->lightmap[0] + bw * v[2]->lightmap[0],
                                  bu * v[0]->lightmap[1] + bv * v[1]->lightmap[1] + bw * v[2]->lightmap[1]);
    }
    return std::nullopt;
}

bsp::Bsp compile(const fs::path& map, const std::string& args, std::string* output) {
    // The .map sits in ROOT/baseq3/maps.
    const fs::path root = map.parent_path().parent_path().parent_path();
    ProcessOptions options;
    options.argv = {q3test::q3lightBinary(), "-light"};
    size_t at = 0;
    while (at < args.size()) {
        const size_t space = args.find(' ', at);
        const std::string word = args.substr(at, space == std::string::npos ? std::string::npos : space - at);
        if (!word.empty()) options.argv.push_back(word);
        if (space == std::string::npos) break;
        at = space + 1;
    }
    for (const std::string& a : {std::string("-fs_basepath"), root.string(), map.string()})
        options.argv.push_back(a);
    options.timeoutSeconds = 300;
    const ProcessResult r = runProcess(options);
    if (output) *output = r.output;
    if (r.exitCode != 0) {
        ADD_FAILURE() << "q3light on " << map << ": " << r.describe() << "\n" << r.output;
        return {};
    }
    if (auto report = sanitizerReport(r.output)) ADD_FAILURE() << "sanitizer report: " << *report;
    fs::path bspPath = map;
    bspPath.replace_extension(".bsp");
    return bsp::readBsp(bspPath.string());
}

} // namespace q3rel
