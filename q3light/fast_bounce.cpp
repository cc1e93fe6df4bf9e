#include "q3light/fast_bounce.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <span>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <tbb/parallel_for.h>

#include "bsp/vec_math.h"
#include "q3light/area_lights.h"
#include "q3light/lights.h"

namespace q3l {

namespace {

// How far a patch's bounds reach beyond its pieces when listing the bounce pieces it may hold: the luxel
// mesh of a curved surface lies a little off q3map2's patch mesh.
constexpr float kBoundsSlack = 4.0f;

bool boundsMeet(const glm::vec3& aMin, const glm::vec3& aMax, const glm::vec3& bMin, const glm::vec3& bMax) {
    return aMin.x <= bMax.x && bMin.x <= aMax.x && aMin.y <= bMax.y && bMin.y <= aMax.y && aMin.z <= bMax.z &&
           bMin.z <= aMax.z;
}

} // namespace

std::optional<size_t> projectedLuxel(const LuxelGrid& grid, const glm::vec3& point) {
    const float s2 = glm::dot(grid.sVector, grid.sVector), t2 = glm::dot(grid.tVector, grid.tVector);
    if (grid.projectionAxis < 0 || !(s2 > 0.0f) || !(t2 > 0.0f) || grid.width <= 0 || grid.height <= 0)
        return std::nullopt;
    const glm::vec3 d = point - grid.worldOrigin;
    const int i = std::clamp(int(std::lround(glm::dot(d, grid.sVector) / s2)), 0, grid.width - 1);
    const int j = std::clamp(int(std::lround(glm::dot(d, grid.tVector) / t2)), 0, grid.height - 1);
    return grid.index(i, j);
}

namespace {

// Whether q3map2 halves a piece of a projected grid's surface: (max − min) · max over its sample points
// of ρ · L / 255, L the light of the luxel under each (mapped luxels only), above the limit in a channel.
bool steepGradient(std::span<const glm::vec3> polygon, const LuxelGrid& grid,
                   const std::vector<glm::vec3>& light, const glm::vec3& reflectance) {
    if (light.size() != size_t(grid.width) * size_t(grid.height)) return false;
    glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
    bool any = false;
    radSamplePoints(polygon, [&](const glm::vec3& p) {
        const std::optional<size_t> luxel = projectedLuxel(grid, p);
        if (!luxel || !grid.mapped[*luxel]) return false;
        const size_t k = *luxel;
        const glm::vec3 c = reflectance * light[k] / 255.0f;
        lo = glm::min(lo, c);
        hi = glm::max(hi, c);
        any = true;
        return true;
    });
    if (!any) return false;
    const glm::vec3 gradient = (hi - lo) * hi;
    return gradient.x > kBounceLightMaxGradient || gradient.y > kBounceLightMaxGradient ||
           gradient.z > kBounceLightMaxGradient;
}

// q3map2's bounce lights (RadCreateDiffuseLights): the pieces of every surface that has patches and
// reflects light (not sky, translucent or of q3map_bounceScale 0), in surface order.
std::vector<AreaLight> bounceLightPieces(const Scene& scene, const PatchSet& patches, float bounceScale,
                                         const std::vector<std::vector<glm::vec3>>* emitted) {
    const bsp::Bsp& bsp = *scene.bsp;
    // Each surface's on its own (in parallel), then joined in surface order: the same for any thread count.
    std::vector<std::vector<AreaLight>> ofSurface(bsp.surfaces.size());
    tbb::parallel_for(size_t(0), bsp.surfaces.size(), [&](size_t s) {
        const SurfaceMaterial& m = scene.materials[s];
        if (patches.gridOfSurface(int(s)) < 0 || m.sky || m.translucent || !(m.bounceScale > 0.0f)) return;
        const float side = m.shader && m.shader->lightSubdivide && *m.shader->lightSubdivide > 0.0f
                               ? *m.shader->lightSubdivide
                               : kBounceLightSubdivide;
        const int g = patches.gridOfSurface(int(s));
        const LuxelGrid& grid = patches.layout().grids[size_t(g)];
        PieceRefinement finer;
        finer.smallestSide = kBounceLightSmallest;
        if (emitted && size_t(g) < emitted->size() && grid.projectionAxis >= 0)
            finer.split = [&, g](std::span<const glm::vec3> polygon) {
                return steepGradient(polygon, grid, (*emitted)[size_t(g)], m.reflectance);
            };
        ofSurface[s] =
            surfacePieces(bsp, int(s), m, side, kBounceLightValue * m.bounceScale * bounceScale, &finer);
    });
    std::vector<AreaLight> pieces;
    for (std::vector<AreaLight>& lights : ofSurface) {
        pieces.insert(pieces.end(), lights.begin(), lights.end());
        lights = {};
    }
    return pieces;
}

// The fields a piece shares with the AreaLight it is made of (either way).
template <typename From, typename To> void copyLightFields(const From& from, To& to) {
    to.normal = from.normal;
    to.dist = from.dist;
    to.origin = from.origin;
    to.value = from.value;
    to.centroid = from.centroid;
    to.radius = from.radius;
    to.area = from.area;
    to.twoSided = from.twoSided;
    to.surface = from.surface;
}

template <typename T> bool sameBits(const T& a, const T& b) {
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

} // namespace

FastBounceCut::FastBounceCut(const Scene& scene, const PatchSet& patches, float bounceScale, float tolerance,
                             const std::vector<std::vector<glm::vec3>>* emitted)
    : tolerance_(tolerance) {
    const size_t surfaces = scene.bsp->surfaces.size();
    const std::vector<AreaLight> lights = bounceLightPieces(scene, patches, bounceScale, emitted);
    // The pieces come in surface order: surface s's are [surfaceStart[s], surfaceStart[s + 1]).
    std::vector<uint32_t> surfaceStart(surfaces + 1, 0);
    std::vector<glm::vec3> mins, maxs;
    size_t next = 0;
    for (size_t s = 0; s < surfaces; ++s) {
        surfaceStart[s] = uint32_t(pieces_.size());
        for (; next < lights.size() && size_t(lights[next].surface) == s; ++next) {
            const AreaLight& l = lights[next];
            pieces_.push_back(pieceOf(l, vertices_));
            mins.push_back(l.mins);
            maxs.push_back(l.maxs);
        }
    }
    surfaceStart[surfaces] = uint32_t(pieces_.size());

    std::vector<std::vector<uint32_t>> ofPatch(patches.size());
    tbb::parallel_for(size_t(0), patches.size(), [&](size_t p) {
        const RadiosityPatch& patch = patches[p];
        if (patch.surface < 0 || size_t(patch.surface) >= surfaces) return;
        glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
        for (uint32_t k = 0; k < patch.pieceCount; ++k) {
            const PatchPiece piece = patches.piece(p, k);
            lo = glm::min(lo, glm::min(piece.a, glm::min(piece.b, piece.c)));
            hi = glm::max(hi, glm::max(piece.a, glm::max(piece.b, piece.c)));
        }
        lo -= glm::vec3(kBoundsSlack);
        hi += glm::vec3(kBoundsSlack);
        for (uint32_t k = surfaceStart[size_t(patch.surface)]; k < surfaceStart[size_t(patch.surface) + 1];
             ++k)
            if (boundsMeet(lo, hi, mins[k], maxs[k])) ofPatch[p].push_back(k);
    });
    patchPieceStart_.reserve(patches.size() + 1);
    for (const std::vector<uint32_t>& list : ofPatch) {
        patchPieceStart_.push_back(uint32_t(patchPieces_.size()));
        patchPieces_.insert(patchPieces_.end(), list.begin(), list.end());
    }
    patchPieceStart_.push_back(uint32_t(patchPieces_.size()));
}

FastBounceCut::Piece FastBounceCut::pieceOf(const AreaLight& l, std::vector<glm::vec3>& vertices) {
    Piece piece;
    piece.firstVertex = uint32_t(vertices.size());
    piece.vertexCount = uint32_t(l.vertexCount);
    vertices.insert(vertices.end(), l.vertices.begin(), l.vertices.begin() + l.vertexCount);
    copyLightFields(l, piece);
    piece.faceNormal =
        bsp::safeNormalize(bsp::newellSum(std::span(l.vertices.data(), size_t(l.vertexCount))));
    return piece;
}

AreaLight FastBounceCut::light(size_t index) const {
    const Piece& piece = pieces_[index];
    AreaLight l;
    l.vertexCount = int(piece.vertexCount);
    l.mins = glm::vec3(std::numeric_limits<float>::max());
    l.maxs = glm::vec3(-std::numeric_limits<float>::max());
    for (uint32_t i = 0; i < piece.vertexCount; ++i) {
        l.vertices[i] = vertices_[piece.firstVertex + i];
        l.mins = glm::min(l.mins, l.vertices[i]);
        l.maxs = glm::max(l.maxs, l.vertices[i]);
    }
    copyLightFields(piece, l);
    return l;
}

bool FastBounceCut::cutsAsFor(const Scene& scene, const PatchSet& patches, float bounceScale,
                              const std::vector<std::vector<glm::vec3>>& emitted) const {
    // The pieces are listed in surface order, so equal lists of pieces make equal cuts (the patches' lists
    // depend on the pieces alone). Compared bit for bit: the same cut, not a close one.
    std::vector<glm::vec3> vertices;
    vertices.reserve(vertices_.size());
    size_t next = 0;
    for (const AreaLight& l : bounceLightPieces(scene, patches, bounceScale, &emitted)) {
        if (next >= pieces_.size()) return false;
        const Piece piece = pieceOf(l, vertices), &own = pieces_[next++];
        const bool same = piece.firstVertex == own.firstVertex && piece.vertexCount == own.vertexCount &&
                          sameBits(piece.normal, own.normal) && sameBits(piece.dist, own.dist) &&
                          sameBits(piece.origin, own.origin) && sameBits(piece.value, own.value) &&
                          sameBits(piece.centroid, own.centroid) && sameBits(piece.radius, own.radius) &&
                          sameBits(piece.faceNormal, own.faceNormal) && sameBits(piece.area, own.area) &&
                          piece.twoSided == own.twoSided &&
                          std::memcmp(vertices.data() + piece.firstVertex, vertices_.data() + own.firstVertex,
                                      sizeof(glm::vec3) * piece.vertexCount) == 0;
        if (!same) return false;
    }
    return next == pieces_.size();
}

float FastBounceCut::outside(const Piece& piece, const glm::vec3& point) const {
    const glm::vec3* v = vertices_.data() + piece.firstVertex;
    float beyond = 0.0f;
    for (uint32_t i = 0; i < piece.vertexCount; ++i) {
        const glm::vec3& a = v[i];
        const glm::vec3 edge = v[(i + 1) % piece.vertexCount] - a;
        const float length = glm::length(edge);
        if (!(length > 0.0f)) continue;
        // The winding turns counter-clockwise about the face normal: the inside is left of every edge.
        const float left = glm::dot(glm::cross(edge, point - a), piece.faceNormal) / length;
        beyond = std::max(beyond, -left);
    }
    return beyond + std::abs(glm::dot(point - v[0], piece.faceNormal));
}

int FastBounceCut::pieceAt(size_t patch, const glm::vec3& point) const {
    if (patch + 1 >= patchPieceStart_.size()) return -1;
    // A patch within one piece: that piece, which the search below finds for any finite point (its
    // distance outside is finite) without the distance.
    const uint32_t begin = patchPieceStart_[patch], end = patchPieceStart_[patch + 1];
    if (end == begin + 1 && std::isfinite(point.x) && std::isfinite(point.y) && std::isfinite(point.z))
        return int(patchPieces_[begin]);
    int best = -1;
    float bestOutside = std::numeric_limits<float>::max();
    for (uint32_t k = begin; k < end; ++k) {
        const float d = outside(pieces_[patchPieces_[k]], point);
        if (d < bestOutside) {
            bestOutside = d;
            best = int(patchPieces_[k]);
            if (d <= 1e-3f) break;
        }
    }
    return best;
}

bool FastBounceCut::keeps(int index, const glm::vec3& point, const glm::vec3& normal, bool twoSided) const {
    if (index < 0 || size_t(index) >= pieces_.size()) return false;
    const Piece& l = pieces_[size_t(index)];
    // As q3map2 takes an area light at a luxel (direct.cpp's areaLightTerms, lighting.md): nothing from a
    // light whose origin is behind the receiving surface, nor to a point over a unit behind the light's
    // plane, nor between coplanar faces; within eight units of the plane the form factor is taken from
    // eight units out.
    if (!twoSided && glm::dot(l.origin - point, normal) < 0.0f) return false;
    const std::optional<glm::vec3> pushed = areaLightViewpoint(l.normal, l.dist, l.twoSided, point, &normal);
    if (!pushed) return false;
    // Most cuts need no more than the bound.
    if (formFactorBoundBelow(l.centroid, l.radius, l.area, l.value, *pushed, tolerance_)) return false;
    float factor = polygonFormFactor(*pushed, normal, vertices_.data() + l.firstVertex, int(l.vertexCount));
    if (factor < 0.0f) {
        if (!(l.twoSided || twoSided)) return false;
        factor = -factor;
    }
    return factor * l.value > tolerance_;
}

size_t FastBounceCut::bytes() const {
    return pieces_.capacity() * sizeof(Piece) + vertices_.capacity() * sizeof(glm::vec3) +
           (patchPieceStart_.capacity() + patchPieces_.capacity()) * sizeof(uint32_t);
}

} // namespace q3l
