#include "q3light/area_lights.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <glm/geometric.hpp>

#include "bsp/vec_math.h"
#include "q3light/patch.h"

namespace q3l {

namespace {

// q3map2's constants: the clip plane's thickness (RADIOSITY_CLIP_EPSILON), the largest piece, the distance
// of a patch quad's fourth corner from the plane of the other three for it to count as flat
// (PLANAR_EPSILON), the backsplash's value scale, and the step of the -fast envelope search.
constexpr float kClipEpsilon = 0.125f;
constexpr float kLargestArea = 20000000.0f;
constexpr float kPlanarEpsilon = 0.1f;
constexpr float kBacksplashValueScale = 7.0f;
constexpr float kEnvelopeStep = 10.0f;
constexpr float kFarthest = 65536.0f * 8.0f; // q3map2's MAX_WORLD_COORD × 8

// A polygon of an emitting surface being subdivided: positions and vertex normals.
struct Winding {
    std::array<glm::vec3, kMaxAreaLightVertices> xyz{};
    std::array<glm::vec3, kMaxAreaLightVertices> normal{};
    int count = 0;
    void push(const glm::vec3& p, const glm::vec3& n) {
        if (count == kMaxAreaLightVertices) return;
        xyz[size_t(count)] = p;
        normal[size_t(count)] = n;
        ++count;
    }
};

// Splits `in` by the plane x[axis] = dist into the parts in front and behind; vertices within the
// epsilon of the plane go to both, and a part with no vertex on its side is empty (RadClipWindingEpsilon).
void clipWinding(const Winding& in, int axis, float dist, Winding& front, Winding& back) {
    std::array<float, kMaxAreaLightVertices> d{};
    std::array<int, kMaxAreaLightVertices> side{}; // 0 front, 1 back, 2 on
    int counts[3] = {0, 0, 0};
    for (int i = 0; i < in.count; ++i) {
        d[size_t(i)] = in.xyz[size_t(i)][axis] - dist;
        side[size_t(i)] = d[size_t(i)] > kClipEpsilon ? 0 : d[size_t(i)] < -kClipEpsilon ? 1 : 2;
        ++counts[side[size_t(i)]];
    }
    front.count = back.count = 0;
    if (counts[0] == 0) {
        back = in;
        return;
    }
    if (counts[1] == 0) {
        front = in;
        return;
    }
    for (int i = 0; i < in.count; ++i) {
        const int j = (i + 1) % in.count;
        const size_t a = size_t(i), b = size_t(j);
        if (side[a] == 2) {
            front.push(in.xyz[a], in.normal[a]);
            back.push(in.xyz[a], in.normal[a]);
            continue;
        }
        (side[a] == 0 ? front : back).push(in.xyz[a], in.normal[a]);
        if (side[b] == 2 || side[b] == side[a]) continue;
        const float t = d[a] / (d[a] - d[b]);
        const glm::vec3 p = in.xyz[a] + (in.xyz[b] - in.xyz[a]) * t;
        glm::vec3 n = in.normal[a] + (in.normal[b] - in.normal[a]) * t;
        if (glm::length(n) > 0.0f) n = glm::normalize(n);
        front.push(p, n);
        back.push(p, n);
    }
}

// A piece of an emitting surface as an AreaLight (without cluster and envelope); false when it is under
// one square unit (or absurdly large) or its vertex normals cancel.
bool makePiece(const Winding& w, const SurfaceMaterial& m, int surface, float value, AreaLight& out) {
    if (w.count < 3) return false;
    float area = 0.0f;
    for (int i = 2; i < w.count; ++i)
        area += 0.5f * glm::length(glm::cross(w.xyz[size_t(i - 1)] - w.xyz[0], w.xyz[size_t(i)] - w.xyz[0]));
    if (area < 1.0f || area > kLargestArea) return false;
    glm::vec3 normal(0.0f), mins(1e30f), maxs(-1e30f), centroid(0.0f);
    for (int i = 0; i < w.count; ++i) {
        normal += w.normal[size_t(i)];
        mins = glm::min(mins, w.xyz[size_t(i)]);
        maxs = glm::max(maxs, w.xyz[size_t(i)]);
        centroid += w.xyz[size_t(i)];
    }
    if (glm::length(normal) <= 0.0f) return false;
    out = AreaLight{};
    out.vertexCount = w.count;
    for (int i = 0; i < w.count; ++i)
        out.vertices[size_t(i)] = w.xyz[size_t(i)];
    out.normal = glm::normalize(normal);
    out.origin = (mins + maxs) * 0.5f + out.normal;
    out.dist = glm::dot(out.origin, out.normal);
    out.centroid = centroid / float(w.count);
    for (int i = 0; i < w.count; ++i)
        out.radius = std::max(out.radius, glm::length(w.xyz[size_t(i)] - out.centroid));
    out.area = area;
    out.color = m.emitColor;
    out.value = value;
    out.twoSided = m.twoSided;
    out.surface = surface;
    out.mins = mins;
    out.maxs = maxs;
    return true;
}

// q3map2's backsplash copy of a piece: moved `distance` along its normal, turned to face back (its
// vertices in reverse order), `fraction` × 7 of its value.
AreaLight backsplashOf(const AreaLight& piece, float fraction, float distance) {
    AreaLight splash = piece;
    const glm::vec3 offset = piece.normal * distance;
    for (int i = 0; i < piece.vertexCount; ++i)
        splash.vertices[size_t(i)] = piece.vertices[size_t(piece.vertexCount - 1 - i)] + offset;
    splash.origin = piece.origin + offset;
    splash.normal = -piece.normal;
    splash.dist = glm::dot(splash.origin, splash.normal);
    splash.centroid = piece.centroid + offset;
    splash.mins = piece.mins + offset;
    splash.maxs = piece.maxs + offset;
    splash.value = piece.value * kBacksplashValueScale * fraction;
    splash.twoSided = false;
    splash.backsplash = true;
    return splash;
}

// The polygons q3map2 subdivides for one emitting surface: its index triangles, or its patch mesh's quads.
std::vector<Winding> emitterPolygons(const bsp::Bsp& bsp, int surfaceIndex, const SurfaceMaterial& m) {
    const bsp::Surface& s = bsp.surfaces[size_t(surfaceIndex)];
    std::span<const bsp::DrawVert> verts(bsp.drawVerts.data() + s.firstVert, size_t(s.numVerts));
    auto position = [](const bsp::DrawVert& v) { return glm::vec3(v.xyz[0], v.xyz[1], v.xyz[2]); };
    auto normal = [](const bsp::DrawVert& v) { return glm::vec3(v.normal[0], v.normal[1], v.normal[2]); };
    std::vector<Winding> out;
    if (s.surfaceType == bsp::SurfacePlanar || s.surfaceType == bsp::SurfaceTriangles) {
        for (int k = 0; k + 2 < s.numIndexes; k += 3) {
            Winding w;
            for (int c = 0; c < 3; ++c) {
                const int index = bsp.drawIndexes[size_t(s.firstIndex + k + c)];
                if (index < 0 || index >= s.numVerts) return {};
                w.push(position(verts[size_t(index)]), normal(verts[size_t(index)]));
            }
            out.push_back(w);
        }
    } else if (s.surfaceType == bsp::SurfacePatch && s.patchWidth >= 3 && s.patchHeight >= 3) {
        const PatchGrid g = q3map2PatchGrid(verts, s.patchWidth, s.patchHeight, m.patchIterations);
        for (int y = 0; y + 1 < g.rows; ++y)
            for (int x = 0; x + 1 < g.columns; ++x) {
                // q3map2's quad order, its start turning on alternate quads (MeshQuadIterator).
                const int ring[5] = {y * g.columns + x, (y + 1) * g.columns + x, (y + 1) * g.columns + x + 1,
                                     y * g.columns + x + 1, y * g.columns + x};
                const int r = (x + y) & 1;
                const int q[4] = {ring[r], ring[r + 1], ring[r + 2], ring[r + 3]};
                const glm::vec3 p0 = g.positions[size_t(q[0])], p1 = g.positions[size_t(q[1])],
                                p2 = g.positions[size_t(q[2])], p3 = g.positions[size_t(q[3])];
                const glm::vec3 n = glm::cross(p2 - p0, p1 - p0);
                const bool flat =
                    glm::length(n) > 1e-6f && std::abs(glm::dot(glm::normalize(n), p3 - p0)) < kPlanarEpsilon;
                auto add = [&](std::initializer_list<int> corners) {
                    Winding w;
                    for (int c : corners)
                        w.push(g.positions[size_t(c)], g.normals[size_t(c)]);
                    out.push_back(w);
                };
                if (flat)
                    add({q[0], q[1], q[2], q[3]});
                else {
                    add({q[0], q[1], q[2]});
                    add({q[0], q[2], q[3]});
                }
            }
    }
    return out;
}

// Clips `w` by axis planes through the middle of its bounds until no side exceeds `largestSide`; a piece
// that `finer` asks to split (while largestSide > smallestSide) goes again at half the side.
void subdivide(const Winding& w, float largestSide, std::vector<Winding>& out, const PieceRefinement* finer,
               int depth = 0) {
    if (w.count < 3) return;
    glm::vec3 mins(1e30f), maxs(-1e30f);
    for (int i = 0; i < w.count; ++i) {
        mins = glm::min(mins, w.xyz[size_t(i)]);
        maxs = glm::max(maxs, w.xyz[size_t(i)]);
    }
    for (int axis = 0; axis < 3 && depth < 64; ++axis)
        if (maxs[axis] - mins[axis] > largestSide) {
            Winding front, back;
            clipWinding(w, axis, (maxs[axis] + mins[axis]) * 0.5f, front, back);
            subdivide(front, largestSide, out, finer, depth + 1);
            subdivide(back, largestSide, out, finer, depth + 1);
            return;
        }
    if (finer && *finer && largestSide > finer->smallestSide && depth < 64 &&
        finer->split(std::span<const glm::vec3>(w.xyz.data(), size_t(w.count)))) {
        subdivide(w, largestSide * 0.5f, out, finer, depth + 1);
        return;
    }
    out.push_back(w);
}

} // namespace

float envelopeOf(const AreaLight& l, float cutoff, bool q3map2Search) {
    if (l.value <= 0.0f || cutoff <= 0.0f) return kFarthest;
    if (q3map2Search) {
        for (float radius = 100.0f; radius < kFarthest; radius += kEnvelopeStep) {
            const glm::vec3 p = l.origin + l.normal * radius;
            const float f = std::abs(polygonFormFactor(p, -l.normal, l.vertices.data(), l.vertexCount));
            if (f * l.value <= cutoff) return radius;
        }
        return kFarthest;
    }
    return l.radius + std::sqrt(l.value * l.area / (bsp::kPi * cutoff)) + glm::length(l.origin - l.centroid);
}

float polygonFormFactor(const glm::vec3& p, const glm::vec3& n, const glm::vec3* polygon, int count) {
    std::array<glm::vec3, kMaxAreaLightVertices + 1> d;
    count = std::min(count, kMaxAreaLightVertices);
    for (int i = 0; i < count; ++i) {
        const glm::vec3 r = polygon[i] - p;
        const float len = glm::length(r);
        d[size_t(i)] = len > 0.0f ? r / len : r;
    }
    d[size_t(count)] = d[0];
    double total = 0.0;
    for (int i = 0; i < count; ++i) {
        const glm::vec3 c = glm::cross(d[size_t(i)], d[size_t(i + 1)]);
        const float len = glm::length(c);
        if (len < 0.0001f) continue;
        const double angle =
            std::acos(std::clamp(double(glm::dot(d[size_t(i)], d[size_t(i + 1)])), -1.0, 1.0));
        total += double(glm::dot(n, c / len)) * angle;
        if (total > 6.3 || total < -6.3) return 0.0f;
    }
    return float(total / (2.0 * 3.14159265358979));
}

namespace {

// The normals of q3map2's subdivided patch mesh (SubdivideMesh2): each pass halves every span of three
// vertices, rows first then columns, and a new vertex takes the normalised sum of the two it lies between
// (the first of them where that sum vanishes), as de Casteljau's construction takes their midpoint. The
// positions then move onto the curve (PutMeshOnCurve); the normals stay. They are not the surface's
// normals: q3map2 never recomputes them (MakeMeshNormals is left out), and a piece's normal is the mean of
// its corners'. On a U-shaped strip they differ from du × dv by up to a few degrees, enough to move a
// receiver beside the strip across the piece's "behind the plane" line (areaLightViewpoint).
std::vector<glm::vec3> subdividedControlNormals(std::span<const bsp::DrawVert> controls, int width,
                                                int height, int iterations) {
    std::vector<std::vector<glm::vec3>> grid(size_t(height),
                                             std::vector<glm::vec3>(size_t(width), glm::vec3(0.0f)));
    for (int r = 0; r < height; ++r)
        for (int c = 0; c < width; ++c) {
            const float* n = controls[size_t(r) * size_t(width) + size_t(c)].normal;
            grid[size_t(r)][size_t(c)] = glm::vec3(n[0], n[1], n[2]);
        }
    auto between = [](const glm::vec3& a, const glm::vec3& b) {
        const glm::vec3 sum = a + b;
        const float length = glm::length(sum);
        return length > 0.0f ? sum / length : a;
    };
    // One pass over a line of normals: every span (a, b, c) becomes (a, ab, (ab)(bc), bc, c).
    auto halve = [&](const std::vector<glm::vec3>& line) {
        std::vector<glm::vec3> out{line[0]};
        for (size_t j = 0; j + 2 < line.size(); j += 2) {
            const glm::vec3 ab = between(line[j], line[j + 1]), bc = between(line[j + 1], line[j + 2]);
            out.insert(out.end(), {ab, between(ab, bc), bc, line[j + 2]});
        }
        return out;
    };
    for (int pass = 0; pass < std::clamp(iterations, 0, 3); ++pass) {
        for (auto& row : grid)
            row = halve(row);
        const size_t columns = grid[0].size();
        std::vector<std::vector<glm::vec3>> next;
        for (size_t c = 0; c < columns; ++c) {
            std::vector<glm::vec3> column;
            for (const auto& row : grid)
                column.push_back(row[c]);
            column = halve(column);
            next.resize(column.size(), std::vector<glm::vec3>(columns));
            for (size_t r = 0; r < column.size(); ++r)
                next[r][c] = column[r];
        }
        grid = std::move(next);
    }
    std::vector<glm::vec3> out;
    for (const auto& row : grid)
        out.insert(out.end(), row.begin(), row.end());
    return out;
}

} // namespace

PatchGrid q3map2PatchGrid(std::span<const bsp::DrawVert> controls, int width, int height, int iterations) {
    const int steps = 2 << std::clamp(iterations, 0, 3);
    const PatchMesh mesh = tessellatePatch(controls, width, height, steps);
    const std::vector<glm::vec3> meshNormals = subdividedControlNormals(controls, width, height, iterations);
    std::vector<int> columns(size_t(mesh.columns)), rows(size_t(mesh.rows));
    for (int c = 0; c < mesh.columns; ++c)
        columns[size_t(c)] = c;
    for (int r = 0; r < mesh.rows; ++r)
        rows[size_t(r)] = r;
    auto at = [&](int c, int r) {
        return mesh.vertices[size_t(r) * size_t(mesh.columns) + size_t(c)].position;
    };
    // Distance of q from the line through a toward b.
    auto offLine = [](const glm::vec3& q, const glm::vec3& a, const glm::vec3& b) {
        const float len = glm::length(b - a);
        if (len <= 0.0f) return glm::length(q - a);
        const glm::vec3 dir = (b - a) / len;
        return glm::length(q - (a + dir * glm::dot(q - a, dir)));
    };
    for (size_t j = 1; j + 1 < columns.size();) {
        float worst = 0.0f;
        for (int r : rows)
            worst = std::max(worst, offLine(at(columns[j], r), at(columns[j - 1], r), at(columns[j + 1], r)));
        if (worst < kPlanarEpsilon)
            columns.erase(columns.begin() + std::ptrdiff_t(j));
        else
            ++j;
    }
    for (size_t j = 1; j + 1 < rows.size();) {
        float worst = 0.0f;
        for (int c : columns)
            worst = std::max(worst, offLine(at(c, rows[j]), at(c, rows[j - 1]), at(c, rows[j + 1])));
        if (worst < kPlanarEpsilon)
            rows.erase(rows.begin() + std::ptrdiff_t(j));
        else
            ++j;
    }
    PatchGrid g;
    g.columns = int(columns.size());
    g.rows = int(rows.size());
    for (int r : rows)
        for (int c : columns) {
            const size_t k = size_t(r) * size_t(mesh.columns) + size_t(c);
            g.positions.push_back(mesh.vertices[k].position);
            g.normals.push_back(meshNormals[k]); // the same grid as mesh.vertices
        }
    return g;
}

std::vector<AreaLight> surfacePieces(const bsp::Bsp& bsp, int surface, const SurfaceMaterial& material,
                                     float largestSide, float value, const PieceRefinement* finer) {
    std::vector<Winding> windings;
    for (const Winding& w : emitterPolygons(bsp, surface, material))
        subdivide(w, largestSide, windings, finer);
    std::vector<AreaLight> pieces;
    pieces.reserve(windings.size());
    for (const Winding& w : windings) {
        AreaLight piece;
        if (makePiece(w, material, surface, value, piece)) pieces.push_back(piece);
    }
    return pieces;
}

void addAreaLights(LightSet& set, const Scene& scene, const LightSettings& settings) {
    const bsp::Bsp& bsp = *scene.bsp;
    const float areaFactor =
        3.0f * settings.areaLightScale * settings.scale; // q3map2's formFactorValueScale × areaScale
    const bool q3map2Envelope = settings.fast;
    for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
        const SurfaceMaterial& m = scene.materials[i];
        if (m.surfaceLight <= 0.0f) continue;
        const float value = areaFactor * m.surfaceLight;
        if (value <= 0.0f) continue;
        for (const AreaLight& piece : surfacePieces(bsp, int(i), m, m.lightSubdivide, value)) {
            std::array<AreaLight, 2> lights{piece, piece};
            int count = 1;
            if (m.backsplashFraction > 0.0f && !m.sky)
                lights[size_t(count++)] = backsplashOf(piece, m.backsplashFraction, m.backsplashDistance);
            for (int k = 0; k < count; ++k) {
                AreaLight& l = lights[size_t(k)];
                l.cluster = lightCluster(scene, l.origin);
                if (scene.hasClusters && l.cluster < 0) continue; // q3map2 drops lights left in solid
                l.envelope = envelopeOf(l, set.areaCutoff, q3map2Envelope);
                l.style = settings.styles && m.shader ? m.shader->lightStyle : 0;
                set.areas.push_back(l);
            }
        }
    }
}

} // namespace q3l
