// The scene the light stage works on: what each BSP surface is made of (its material: how it is lit,
// whether it casts shadows, what it reflects and emits) and the triangles that occlude light.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "bsp/bsp.h"
#include "bsp/bsp_tree.h"
#include "bsp/entities.h"
#include "bsp/filesystem.h"
#include "bsp/shader_script.h"
#include "bsp/srf.h"
#include "q3light/options.h"
#include "q3light/sky_probes.h"

namespace q3l {

// Quake 3 surface and content flags (the game's surfaceflags.h values, as the BSP stage writes them).
namespace flags {
constexpr int32_t SurfSky = 0x4;
constexpr int32_t SurfNoDraw = 0x80;
constexpr int32_t SurfHint = 0x100;
constexpr int32_t SurfSkip = 0x200;
constexpr int32_t SurfNoLightmap = 0x400;
constexpr int32_t SurfPointLight = 0x800;
constexpr int32_t SurfLightFilter = 0x8000;
constexpr int32_t SurfAlphaShadow = 0x10000;
constexpr int32_t ContentsSolid = bsp::kContentsSolid;
constexpr int32_t ContentsLava = 0x8;
constexpr int32_t ContentsSlime = 0x10;
constexpr int32_t ContentsWater = 0x20;
constexpr int32_t ContentsFog = 0x40;
constexpr int32_t ContentsTranslucent = bsp::kContentsTranslucent;
} // namespace flags

enum class LightingMode : uint8_t {
    None,     // not lit at all (sky, nodraw, flares)
    Lightmap, // gets a lightmap; its vertex colours are read back from the luxels
    Vertex,   // vertex lit (nolightmap, pointlight)
};

// How one BSP surface takes part in lighting.
struct SurfaceMaterial {
    std::string shaderName;
    const bsp::ShaderDef* shader = nullptr; // nullptr: no script defines it (implicit lightmapped shader)
    int32_t surfaceFlags = 0;
    int32_t contentFlags = 0;
    int model = 0; // BSP model that owns the surface
    LightingMode mode = LightingMode::None;
    bool castShadows = true;
    bool receiveShadows = true;
    bool sky = false;         // sun and sky light pass through it
    bool translucent = false; // does not occlude (surfaceparm trans), unless filtering below
    bool alphaShadow = false; // occludes by 1 − texel alpha
    bool lightFilter = false; // tints by the texel colour
    float sampleSize = 16.0f; // map units per luxel
    std::optional<glm::vec3> lightmapAxis;
    glm::vec3 reflectance{0.5f};     // 0..1 average colour of the shader's colour image (decoded with -bounce
                                     // only; -sRGBtex: linear)
    glm::vec3 imageAverage{0.5f};    // 0..1 the same as stored (a sky's colour)
    float bounceScale = 1.0f;        // q3map_bounceScale
    float surfaceLight = 0.0f;       // q3map_surfacelight value (0: not an emitter)
    glm::vec3 emitColor{1.0f};       // emission colour, largest channel 1
    float lightSubdivide = 999.0f;   // q3map_lightSubdivide: largest side of an area light's bounds
    bool twoSided = false;           // cull none / disable / twosided, or fog: lit and emitting both ways
    float sampleOffset = 1.0f;       // q3map_lightmapSampleOffset: a luxel's light is gathered this far out
    int patchIterations = 0;         // q3map2's patch tessellation level (from the .srf's longestCurve)
    float backsplashFraction = 0.0f; // resolved: shader value or the global default
    float backsplashDistance = 23.0f;
    glm::vec3 ambient{0.0f}; // .srf ambientColor, 0..255 units
};

// Which texture a filtering occluder samples (alphashadow / lightfilter).
struct FilterTexture {
    int width = 0, height = 0;
    std::vector<uint8_t> rgba;
};

// Triangles that can block light, in world space (map units).
struct OccluderMesh {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec2> st;            // texture coordinates (filtering occluders)
    std::vector<uint32_t> indices;        // 3 per triangle
    std::vector<int32_t> triangleSurface; // BSP surface of each triangle; -1 for brush faces
    std::vector<int32_t> triangleShader;  // BSP shader of each triangle (the brush side's for a brush face)
    size_t triangleCount() const { return indices.size() / 3; }
};

struct Scene {
    const bsp::Bsp* bsp = nullptr;
    std::vector<bsp::Entity> entities;      // the BSP's entity lump
    std::vector<bsp::Entity> lightEntities; // light entities: the .map's (or the BSP's when it kept them)
    std::vector<SurfaceMaterial> materials; // one per BSP surface

    OccluderMesh opaque;   // blocks all light
    OccluderMesh sky;      // sky surfaces: stop sun rays as "reached the sky", block other lights
    OccluderMesh filtered; // alphashadow / lightfilter surfaces
    std::vector<int32_t> filterTextureOfSurface; // index into filterTextures, per surface (-1: none)
    std::vector<FilterTexture> filterTextures;

    // Per sky shader with q3map_skyLight and a skyparms far box: the colour of its six images by
    // direction, which q3map2 gives the dome's suns (absent: an image is missing; the shader's colour).
    std::map<const bsp::ShaderDef*, SkyProbes> skyProbes;

    glm::vec3 worldMins{0.0f}, worldMaxs{0.0f}; // model 0 bounds
    int patchSubdivisions = 8;                  // segments per patch edge for occluders

    // BSP leaf containing a point (walks the node tree), and its PVS cluster (-1: solid or none).
    int leafAt(const glm::vec3& point) const;
    int clusterAt(const glm::vec3& point) const;
    // True when the point lies inside a solid brush of the world model.
    bool insideSolid(const glm::vec3& point) const;
    // The point's PVS cluster, or −1 when it is in no cluster or in an opaque solid brush (q3map2's
    // opaqueBrushes: a translucent one, glass or a grate, does not close space): its distance from every
    // side's plane under `epsilon` (q3map2's luxel margin 0.125: points that near in front count too). One
    // walk down the tree for both: clusterAt and the brush test.
    int openCluster(const glm::vec3& point, float epsilon) const;
    // True when the point lies in no PVS cluster of a BSP that has clusters: inside the solid structure
    // or in the void outside the hull, where no model can stand. q3map2's grid takes such points as solid.
    bool outsideClusters(const glm::vec3& point) const;
    bool hasClusters = false; // some leaf has a cluster
};

// What buildScene takes from the options.
struct SceneSettings {
    std::string bspPath;              // for messages
    float sampleSize = 16.0f;         // -samplesize: map units per luxel where nothing else says
    float minSampleSize = 1.0f;       // -minsamplesize
    bool patchShadows = false;        // -patchshadows
    bool noLightmaps = false;         // -nolm: lightmapped surfaces become vertex lit
    bool decodeReflectance = false;   // -bounce: every surface's colour image is averaged
    float backsplashFraction = 0.05f; // -backsplash F D (shaders' q3map_backsplash win)
    float backsplashDistance = 23.0f; // map units
    bool srgbColours = false;         // -sRGBcolor: q3map_lightRGB decoded from sRGB
    bool srgbTextures = false;        // -sRGBtex: reflectance from the images' texels decoded from sRGB
    int patchSubdivisions = 8;        // -subdivisions (q3map2's IterationsForCurve)
};
SceneSettings sceneSettings(const LightOptions& options);

// Builds the scene: materials from shader scripts, surface flags and the .srf; occluders from the
// drawn surfaces (patches tessellated) and the solid brushes' faces. Throws FormatError on bad input.
Scene buildScene(const bsp::Bsp& bsp, const bsp::ShaderLibrary& shaders, const bsp::FileSystem& fs,
                 const std::optional<bsp::SrfFile>& srf, std::vector<bsp::Entity> lightEntities,
                 const SceneSettings& settings);

// The polygon of each face of a convex brush (planes pointing out), clipped from a large square.
// Faces that clip away are returned empty.
std::vector<std::vector<glm::dvec3>> brushFaceWindings(const bsp::Bsp& bsp, int brushIndex);

} // namespace q3l
