#include "q3light/patch.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include <glm/geometric.hpp>

#include "bsp/vec_math.h"

namespace q3l {

namespace {

// Below this relative size (|du × dv| / (|du| |dv|), the sine of the angle between the derivatives) the
// tangent plane is ill-defined: collapsed edges (cone tips) and straight control rows.
constexpr float kDegenerateSine = 1e-5f;
// Curve samples per subpatch span when measuring arc lengths (the chord error of a quadratic at 1/16 of
// its span is far below a luxel).
constexpr int kArcSamplesPerSpan = 16;

void checkPatchShape(size_t controlCount, int width, int height) {
    if (width < 3 || height < 3 || width % 2 == 0 || height % 2 == 0)
        throw std::invalid_argument("patch: control grid " + std::to_string(width) + "x" +
                                    std::to_string(height) + " is not odd and >= 3 in both directions");
    if (controlCount < size_t(width) * size_t(height))
        throw std::invalid_argument("patch: " + std::to_string(controlCount) + " control points for a " +
                                    std::to_string(width) + "x" + std::to_string(height) + " grid");
}

// Which 3×3 subpatch a global parameter falls in, and the local parameter in [0, 1] within it.
struct SpanParameter {
    int first = 0; // index of the subpatch's first control row/column
    float t = 0.0f;
};

SpanParameter locate(float global, int controlCount) {
    const int spans = (controlCount - 1) / 2;
    const float clamped = std::clamp(global, 0.0f, float(spans));
    const int span = std::min(int(std::floor(clamped)), spans - 1);
    return {2 * span, clamped - float(span)};
}

// Quadratic Bernstein basis and its derivative at t.
std::array<float, 3> basis(float t) {
    const float s = 1.0f - t;
    return {s * s, 2.0f * t * s, t * t};
}
std::array<float, 3> basisDerivative(float t) {
    return {-2.0f * (1.0f - t), 2.0f - 4.0f * t, 2.0f * t};
}

struct Evaluation {
    glm::vec3 position{0.0f}, du{0.0f}, dv{0.0f}, controlNormal{0.0f};
    glm::vec2 st{0.0f}, lightmap{0.0f};
};

Evaluation evaluate(std::span<const bsp::DrawVert> controls, int width, int height, float u, float v) {
    const SpanParameter pu = locate(u, width);
    const SpanParameter pv = locate(v, height);
    const auto bu = basis(pu.t), bv = basis(pv.t);
    const auto du = basisDerivative(pu.t), dv = basisDerivative(pv.t);
    Evaluation e;
    for (int row = 0; row < 3; ++row) {
        for (int column = 0; column < 3; ++column) {
            const bsp::DrawVert& c = controls[size_t(pv.first + row) * width + size_t(pu.first + column)];
            const glm::vec3 p(c.xyz[0], c.xyz[1], c.xyz[2]);
            const float w = bu[column] * bv[row];
            e.position += w * p;
            e.du += du[column] * bv[row] * p;
            e.dv += bu[column] * dv[row] * p;
            e.controlNormal += w * glm::vec3(c.normal[0], c.normal[1], c.normal[2]);
            e.st += w * glm::vec2(c.st[0], c.st[1]);
            e.lightmap += w * glm::vec2(c.lightmap[0], c.lightmap[1]);
        }
    }
    return e;
}

// Unit tangent-plane normal du × dv, or the zero vector where the derivatives do not span a plane.
glm::vec3 derivativeNormal(const Evaluation& e) {
    const glm::vec3 n = glm::cross(e.du, e.dv);
    const float length = glm::length(n);
    if (!(length > 0.0f) || !(length > kDegenerateSine * glm::length(e.du) * glm::length(e.dv)))
        return glm::vec3(0.0f);
    return n / length;
}

} // namespace

PatchPoint evaluatePatch(std::span<const bsp::DrawVert> controls, int width, int height, float u, float v) {
    checkPatchShape(controls.size(), width, height);
    const Evaluation e = evaluate(controls, width, height, u, v);
    const glm::vec3 interpolated = bsp::safeNormalize(e.controlNormal);

    glm::vec3 normal = derivativeNormal(e);
    if (normal == glm::vec3(0.0f)) {
        // Degenerate tangent plane: trust the mapper's normals; failing those, the tangent plane a small
        // step towards the subpatch centre, where a collapsed edge opens up.
        normal = interpolated;
        if (normal == glm::vec3(0.0f)) {
            const SpanParameter pu = locate(u, width), pv = locate(v, height);
            constexpr float kStep = 1e-3f;
            const float nudgedU = float(pu.first / 2) + (pu.t < 0.5f ? pu.t + kStep : pu.t - kStep);
            const float nudgedV = float(pv.first / 2) + (pv.t < 0.5f ? pv.t + kStep : pv.t - kStep);
            normal = derivativeNormal(evaluate(controls, width, height, nudgedU, nudgedV));
            if (normal == glm::vec3(0.0f)) normal = glm::vec3(0.0f, 0.0f, 1.0f);
        }
    } else if (glm::dot(normal, interpolated) < 0.0f) {
        normal = -normal;
    }
    return {e.position, normal, e.st, e.lightmap};
}

int subdivisionsWithin(std::span<const bsp::DrawVert> controls, int width, int height, float deviation,
                       int base, int most) {
    checkPatchShape(controls.size(), width, height);
    const int spansU = (width - 1) / 2, spansV = (height - 1) / 2;
    int n = std::max(base, 1);
    std::vector<glm::vec3> corners;
    for (; n < most; n *= 2) {
        // The facets' corners once, then each quad's centre against the mean of its corners.
        const int columns = spansU * n + 1, rows = spansV * n + 1;
        const float step = 1.0f / float(n);
        corners.resize(size_t(columns) * size_t(rows));
        for (int r = 0; r < rows; ++r)
            for (int c = 0; c < columns; ++c)
                corners[size_t(r) * size_t(columns) + size_t(c)] =
                    evaluatePatch(controls, width, height, float(c) * step, float(r) * step).position;
        float worst = 0.0f;
        for (int r = 0; r + 1 < rows && worst <= deviation; ++r)
            for (int c = 0; c + 1 < columns && worst <= deviation; ++c) {
                const size_t k = size_t(r) * size_t(columns) + size_t(c);
                const glm::vec3 flat = 0.25f * (corners[k] + corners[k + 1] + corners[k + size_t(columns)] +
                                                corners[k + size_t(columns) + 1]);
                const glm::vec3 curved =
                    evaluatePatch(controls, width, height, (float(c) + 0.5f) * step, (float(r) + 0.5f) * step)
                        .position;
                worst = std::max(worst, glm::length(curved - flat));
            }
        if (worst <= deviation) break;
    }
    return std::min(n, std::max(most, 1));
}

PatchMesh tessellatePatch(std::span<const bsp::DrawVert> controls, int width, int height, int subdivisions) {
    checkPatchShape(controls.size(), width, height);
    if (subdivisions < 1)
        throw std::invalid_argument("patch: subdivisions " + std::to_string(subdivisions) + " < 1");
    PatchMesh mesh;
    mesh.columns = (width - 1) / 2 * subdivisions + 1;
    mesh.rows = (height - 1) / 2 * subdivisions + 1;
    mesh.vertices.reserve(size_t(mesh.columns) * mesh.rows);
    for (int row = 0; row < mesh.rows; ++row)
        for (int column = 0; column < mesh.columns; ++column)
            mesh.vertices.push_back(evaluatePatch(controls, width, height,
                                                  float(column) / float(subdivisions),
                                                  float(row) / float(subdivisions)));

    // Quad corners a = (c, r), b = (c + 1, r), c = (c, r + 1), d = (c + 1, r + 1). The BSP's front faces
    // satisfy dot(cross(p1 - p0, p2 - p0), normal) < 0; (a, c, b) and (b, c, d) are front facing when the
    // normals agree with du × dv. Vote over the whole mesh so that the winding stays consistent across
    // quads even where single normals disagree.
    const auto at = [&](int column, int row) { return uint32_t(row * mesh.columns + column); };
    double facing = 0.0;
    for (int row = 0; row + 1 < mesh.rows; ++row) {
        for (int column = 0; column + 1 < mesh.columns; ++column) {
            const std::array<uint32_t, 6> quad = {at(column, row),     at(column, row + 1),
                                                  at(column + 1, row), at(column + 1, row),
                                                  at(column, row + 1), at(column + 1, row + 1)};
            for (int k = 0; k < 6; k += 3) {
                const PatchPoint& p0 = mesh.vertices[quad[k]];
                const PatchPoint& p1 = mesh.vertices[quad[k + 1]];
                const PatchPoint& p2 = mesh.vertices[quad[k + 2]];
                const glm::vec3 geometric = glm::cross(p1.position - p0.position, p2.position - p0.position);
                facing += double(glm::dot(geometric, p0.normal + p1.normal + p2.normal));
            }
            mesh.indices.insert(mesh.indices.end(), quad.begin(), quad.end());
        }
    }
    if (facing > 0.0)
        for (size_t k = 0; k < mesh.indices.size(); k += 3)
            std::swap(mesh.indices[k + 1], mesh.indices[k + 2]);
    return mesh;
}

glm::vec2 patchArcLengths(std::span<const bsp::DrawVert> controls, int width, int height) {
    checkPatchShape(controls.size(), width, height);
    const auto curveLength = [&](bool alongU, float fixed) {
        const int spans = ((alongU ? width : height) - 1) / 2;
        const int samples = spans * kArcSamplesPerSpan;
        float length = 0.0f;
        glm::vec3 previous{0.0f};
        for (int k = 0; k <= samples; ++k) {
            const float t = float(k) / float(kArcSamplesPerSpan);
            const glm::vec3 p = alongU ? evaluate(controls, width, height, t, fixed).position
                                       : evaluate(controls, width, height, fixed, t).position;
            if (k > 0) length += glm::distance(previous, p);
            previous = p;
        }
        return length;
    };
    // The surface curve at each control row's parameter (v = r / 2; odd control rows themselves lie off the
    // surface), and likewise for columns.
    glm::vec2 longest{0.0f};
    for (int row = 0; row < height; ++row)
        longest.x = std::max(longest.x, curveLength(true, 0.5f * float(row)));
    for (int column = 0; column < width; ++column)
        longest.y = std::max(longest.y, curveLength(false, 0.5f * float(column)));
    return longest;
}

} // namespace q3l
