// The lights of a map, built from the light entities, the sky shaders and the emitting surfaces.
//
// Units: every contribution is in q3map2's lightmap units (0–255 before gamma/compensate), linear.
//   point light     E = photons · a / max(d, 16)²            photons = light · pointScale · scale
//   linear light    E = max(0, photons / 8000 · a − fade · d)
//     a, the angle term: cosθ, or 1 for a light without one (q3map2: a linear light, spawnflags 2; -wolf
//     inverts), min(1, cosθ / _anglescale) with _anglescale, ((cosθ + 1) / 2)² with -lightanglehl 1
//   sun             E = intensity · cosθ                     where the ray toward the sun reaches sky
//   area light      E = 3 · areaScale · V · F(p → piece)      q3map2's pieces of an emitter, one shadow ray
//   each
// See docs/lighting.md.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "bsp/vec_math.h"
#include "q3light/options.h"
#include "q3light/scene.h"

namespace q3l {

struct PointLight {
    glm::vec3 origin{0.0f};   // map units
    glm::vec3 color{1.0f};    // largest channel 1
    float photons = 0.0f;     // light · pointScale · scale
    bool linear = false;      // spawnflags 1 (-wolf: unless spawnflags 1)
    bool noAngle = false;     // no cosθ term: a linear light, spawnflags 2 (-wolf: neither flag 1 nor 2)
    float angleScale = 0.0f;  // _anglescale: the angle term is min(1, cosθ / angleScale) (0: cosθ)
    bool halfLambert = false; // -lightanglehl 1: the angle term is ((cosθ + 1) / 2)²
    bool grid = true;         // spawnflags 16 (nogrid) clears it: the light grid does not take the light
    float fade = 1.0f;        // linear falloff per map unit
    // _extradist / -extradist: the distance the falloff takes is √(d² + e²), map units (q3map2's soft
    // hot spots).
    float extraDistance = 0.0f;
    bool spot = false;
    glm::vec3 spotDirection{0.0f, 0.0f, -1.0f}; // unit, from the light toward its target
    float spotRadiusByDistance = 0.0f;          // cone radius per unit of distance along the axis
    float envelope = 0.0f;                      // beyond this distance the contribution is under the cut-off
    int cluster = -1; // PVS cluster of the origin (-1: a BSP without clusters: never culled)
    int style = 0;    // _style / style: 0 steady, 1..254 lit into that style's layer (light_styles.h)
};

struct SunLight {
    glm::vec3 direction{0.0f, 0.0f, 1.0f}; // unit, toward the sun
    glm::vec3 color{1.0f};                 // largest channel 1
    float intensity = 0.0f;                // E for a surface facing the sun
    // The BSP shader of the sky that emits it (q3map_sun, q3map_skyLight): q3map2's multisky lets it in
    // only through that sky's surfaces, where a ray's nearest sky surface has that shader. -1: any sky
    // (a sun of no sky shader, or -onesky).
    int32_t skyShader = -1;
    int style = 0; // a _sun entity's _style / style, a sky shader's q3map_lightStyle (0 steady)
};

// An area light as q3map2 makes one (RadSubdivideDiffuseLight): a triangle of an emitting surface (a
// planar surface's or a soup's index triangle, or a quad of its patch mesh, two triangles where the quad
// is not flat), clipped by axis planes through the middle of its bounds until no side of the bounds
// exceeds q3map_lightSubdivide (999 by default); pieces under one square unit are dropped. A point gets
// E = value · F, F the form factor of the piece's polygon from the point, with one shadow ray to the
// piece's origin (docs/lighting.md).
constexpr int kMaxAreaLightVertices = 16;
struct AreaLight {
    std::array<glm::vec3, kMaxAreaLightVertices> vertices{}; // the surface's winding order, as q3map2's
    int vertexCount = 0;
    glm::vec3 normal{0.0f};   // unit: the mean of the vertex normals, the side it emits to
    glm::vec3 origin{0.0f};   // the bounds' centre plus the normal (one unit in front): shadow rays go here
    float dist = 0.0f;        // normal · origin: the plane a point's height d is measured from
    glm::vec3 centroid{0.0f}; // of the vertices
    float radius = 0.0f;      // largest distance from the centroid to a vertex
    float area = 0.0f;        // square map units
    glm::vec3 color{1.0f};    // largest channel 1
    float value = 0.0f;       // 3 · areaScale · V (a backsplash: × 7 × fraction): E = value · F
    float envelope = 0.0f;    // nothing beyond this distance from the origin
    bool twoSided = false;    // emits to both sides (cull none, fog)
    bool backsplash = false;  // the backsplash copy of a piece
    int surface = -1;
    int cluster = -1;                 // PVS cluster of the origin
    glm::vec3 mins{0.0f}, maxs{0.0f}; // bounds of the vertices
    int style = 0;                    // its shader's q3map_lightStyle (0 steady)
};

// The PVS cluster of a light's origin as q3map2 finds it (SetupEnvelopes): where the origin is in solid,
// it tries 64 moves of up to 2 units per axis in q3map2's order, keeping each move that lands in open
// space (so later moves start from there), and the cluster is what the last try found. −1: the light is
// dropped (in a BSP with clusters).
int lightCluster(const Scene& scene, glm::vec3& origin);

// q3map2's form factor of a polygon from a point p with unit normal n, not clipped to the point's
// hemisphere: 1/2π · Σ_k acos(d_k · d_k+1) · n · (d_k × d_k+1) / |d_k × d_k+1| over the unit vectors d_k from
// p to the vertices (edges whose |d_k × d_k+1| < 1e-4 skipped; 0 when the running sum leaves ±6.3).
// Positive when p sees the polygon's front (its vertices clockwise from there, the BSP's winding).
float polygonFormFactor(const glm::vec3& p, const glm::vec3& n, const glm::vec3* polygon, int count);

// q3map2's rules for an area light's polygon seen from a receiving point (its LightContributionToSample),
// the light's plane being `lightNormal · x = lightDist` (one unit in front of the emitter): nothing reaches
// a point over a unit behind a one-sided light's plane, nor one within three units of it whose normal
// faces the same way (the emitter's own surface, or one coplanar with it: `normal` null skips that test);
// within eight units the form factor is taken from eight units out, so that surfaces meeting an emitter
// do not go black at the seam. The point to take the form factor from, or nullopt for nothing.
// Inline, as is the bound below: called per point and area light, and an out-of-line std::optional<vec3>
// came back through the stack with a stalled store forwarding (3 % of oacmpctf1's CPU).
inline std::optional<glm::vec3> areaLightViewpoint(const glm::vec3& lightNormal, float lightDist,
                                                   bool lightTwoSided, const glm::vec3& point,
                                                   const glm::vec3* normal) {
    const float height = glm::dot(point, lightNormal) - lightDist;
    if (!lightTwoSided && height < -1.0f) return std::nullopt;
    if (normal && height > -3.0f && height < 3.0f && glm::dot(*normal, lightNormal) > 0.9f)
        return std::nullopt;
    return height > -8.0f && height < 8.0f ? point + lightNormal * (8.0f - height) : point;
}

// F ≤ A / (π (d − r)²) for a polygon of area A within r of its centroid at distance d > r + 1 from `from`:
// true when even that bound times `value` is at most `cutoff` (the exact sum can be spared).
inline bool formFactorBoundBelow(const glm::vec3& centroid, float radius, float area, float value,
                                 const glm::vec3& from, float cutoff) {
    const float far = glm::length(centroid - from) - radius;
    return far > 1.0f && value * area / (bsp::kPi * far * far) <= cutoff;
}

// A sky dome (q3map_skylight V iterations) is lit as q3map2 lights it: N = 4(it − 1)² + 1 suns of V/N
// each (iterations at least 2), it − 1 rings of 4(it − 1) suns at elevations (k + ½) · 90°/it, the
// azimuth advancing by 360°/(4(it − 1)) per sun and by a further step/(it − 1) per ring, and one at the
// zenith. An open floor gets ≈ 0.59 V (it = 8), an open wall ≈ 0.23 V. Every point sees the same
// directions, so neighbouring luxels agree (no sampling noise) and a penumbra is N hard shadows summed.
// With `probes` (the sky box's images) each sun takes the sky's colour toward it, the dome's colours then
// scaled so that the largest channel of any of its suns is 1; without, all take `color`.
std::vector<SunLight> skyDomeSuns(float value, int iterations, const glm::vec3& color,
                                  const SkyProbes* probes = nullptr);

struct LightSet {
    std::vector<PointLight> points;
    std::vector<SunLight> suns;   // q3map_sun, _sun entities and the sky domes' suns
    std::vector<AreaLight> areas; // the emitters' pieces and their backsplash copies
    glm::vec3 ambient{0.0f};      // worldspawn _ambient × _color, added everywhere
    glm::vec3 minLight{0.0f};     // worldspawn _minlight × _color: the floor of every luxel
    glm::vec3 minVertexLight{0.0f};
    glm::vec3 minGridLight{0.0f};
    // A point or spot light's contribution at or under this (0–255 units) is dropped, and its envelope
    // follows from it: q3map2's falloff tolerance (1.0), which its point lights always apply (their "fast"
    // flag, unless -nofastpoint).
    float pointCutoff = 1.0f;
    // An area light's: the falloff tolerance with -fast, else q3light's own 0.05 (q3map2 keeps all).
    float areaCutoff = 0.05f;
    // -sunonly: surfaces and the light grid take the suns alone (DirectLighting::candidates).
    bool sunOnly = false;
    // -notrace: no shadow rays for surfaces and the grid; every sun reaches every point.
    bool noShadows = false;
    // -lightanglehl 1: suns' angle term ((cosθ + 1) / 2)², cosθ ≤ 0.001 giving none (point lights carry
    // their own flag).
    bool halfLambert = false;
};

// q3map2's angle term of a point light or sun at a surface, for cosθ > 0: cosθ, or with half-Lambert
// ((cosθ + 1) / 2)² (0 where cosθ ≤ 0.001, a coplanar light).
float angleTerm(float cosTheta, bool halfLambert);

// What createLights takes from the options (scales resolved: products with q3map2's defaults).
struct LightSettings {
    std::string mapPath;                 // for messages
    float photonsPerLightUnit = 7500.0f; // point lights: photons per unit of "light" (× -pointscale)
    float sphericalScale = 1.0f;         // -sphericalscale: point lights without a target
    float extraDistance = 0.0f;          // -extradist: point lights' default _extradist, map units
    float spotScale = 1.0f;              // -spotscale: spotlights
    float areaLightScale = 0.25f;        // × -areascale
    float skyScale = 1.0f;               // -skyscale
    float scale = 1.0f;                  // -scale: every light
    bool fast = false;                   // -fast or -faster: q3map2's cut-off and envelopes
    float pointCutoff = 1.0f;            // see LightSet
    float areaCutoff = 0.05f;            // see LightSet
    glm::vec3 worldColor{1.0f};          // worldspawn _color, as written (q3map2 does not normalise it)
    float ambient = 0.0f;                // worldspawn _ambient, 0–255 units
    float minLight = 0.0f, minVertexLight = 0.0f, minGridLight = 0.0f;
    bool oneSky = false;      // -onesky: every sky lets every sun in
    bool sunOnly = false;     // -sunonly (LightSet::sunOnly)
    bool noShadows = false;   // -notrace (LightSet::noShadows)
    bool wolfFalloff = false; // -wolf: lights linear by default, spawnflags 1 makes them 1/d² (-q3 undoes)
    bool halfLambert = false; // -lightanglehl 1
    bool srgbColours = false; // -sRGBcolor: _color, q3map_sun and q3map_lightRGB colours decoded from sRGB
    bool styles = true;       // not -nostyle: lights keep their styles (else every light is steady)
};
LightSettings lightSettings(const LightOptions& options);

// The largest light style: q3map2's 255 means "no style".
constexpr int kMaxLightStyle = 254;

// Builds all lights. Warns (spdlog) about lights that are malformed (NaN, negative radius) and skips them.
// Throws bsp::FormatError naming the .map and the entity for a style key outside 0..kMaxLightStyle.
LightSet createLights(const Scene& scene, const LightSettings& settings);

} // namespace q3l
