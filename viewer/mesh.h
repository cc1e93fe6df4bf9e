// The GL-independent scene q3view draws: one vertex/index buffer, draw batches by texture, lightmap pages,
// and synthetic meshes (UV sphere, plane) for tests and the gallery.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "camera.h"
#include "engine_shader.h"

namespace q3view {

// What Ia (the baked light) comes from for a vertex; stored as the float vertex attribute lightmapLayer.
constexpr float kBakedFromVertexColor = -1.0f; // the vertex colour
constexpr float kBakedWhite = -2.0f;           // 1 (surfaces without a lightmap stage)

struct Vertex {
    glm::vec3 position{0.0f}; // map units
    glm::vec3 normal{0.0f, 0.0f, 1.0f};
    glm::vec2 st{0.0f};                               // texture coordinates
    glm::vec2 lightmapSt{0.0f};                       // within the lightmap page, 0..1
    std::array<uint8_t, 4> color{255, 255, 255, 255}; // baked vertex light, after the overbright shift
    float lightmapLayer = kBakedFromVertexColor;      // page index, or kBakedFromVertexColor / kBakedWhite
    glm::vec3 heat{0.0f};                             // diff-view colour, 0..1
};
static_assert(sizeof(Vertex) == 60, "the renderer's attribute offsets assume this layout");

struct Mesh {
    std::vector<Vertex> vertices;
    std::vector<uint32_t> indices; // triangles
};

// A UV sphere: `slices` segments around the z axis, `stacks` from pole to pole; outward unit normals.
Mesh makeUvSphere(const glm::vec3& center, float radius, int slices, int stacks);
// A rectangle centred at `center` spanning ±halfU·u and ±halfV·v (u, v orthonormal), normal = u × v, split
// into `divisions` × `divisions` quads.
Mesh makePlane(const glm::vec3& center, const glm::vec3& u, const glm::vec3& v, float halfU, float halfV,
               int divisions);

// The RGBA texels of one texture, rows top to bottom (t = 0 at the top row, as Quake 3 maps them).
struct TextureImage {
    std::string name;
    int width = 0, height = 0;
    std::vector<uint8_t> rgba;
    bool clamp = false; // clamp to edge (clampMap, sky box faces) instead of repeating
};

// Stage image slots that are not in Scene::textures.
constexpr int kTextureWhite = -1;
constexpr int kTextureLightmap = -2;

// A shader as the engine draws it, with its images resolved to Scene::textures indices.
struct SceneShader {
    EngineShader material;
    std::vector<std::vector<int>> stageTextures;       // per stage, per animMap frame: index or kTexture*
    std::array<int, 6> skyBox{-1, -1, -1, -1, -1, -1}; // far box faces rt, bk, lf, ft, up, dn (loaded)
    bool skyBoxComplete = false;
    glm::vec3 skyFlatColor{0.0f}; // sky without images: the average of its editor image
};

// A fog volume (BSP fog lump): the brush's fogParms and its visible side.
struct FogVolume {
    glm::vec3 color{0.0f}; // fogParms colour
    float tcScale = 1.0f;  // 1 / (8 · depthForOpaque), per map unit
    bool hasSurface = false;
    glm::vec4 plane{0.0f}; // inward normal and distance: dot(p, n) + d ≥ 0 inside
};

// The engine's sky box around the eye (positions relative to it): the far box faces with their image
// coordinates, and the cloud layer's faces (all but the bottom) with the cloud coordinates.
struct SkyGeometry {
    std::vector<Vertex> vertices;
    std::vector<uint32_t> indices;
    std::array<std::pair<uint32_t, uint32_t>, 6> boxFaces{}; // first index, count, per face rt..dn order
    std::pair<uint32_t, uint32_t> clouds{0, 0};              // first index, count
};

struct Batch {
    uint32_t firstIndex = 0;
    uint32_t indexCount = 0;
    int texture = -1;       // index into Scene::textures; -1 = white
    glm::vec3 color{1.0f};  // multiplies the texture: Od = texture × color
    bool alphaTest = false; // discard texels with alpha < 0.5 (shader alphaFunc)
    int material = -1;      // index into Scene::materials (mode engine); -1: texture × baked light
    int fog = -1;           // index into Scene::fogs, -1: not fogged
};

// The vertices one BSP surface became, for the diff view's per-surface colours.
struct SurfaceSpan {
    int surface = 0;
    uint32_t firstVertex = 0;
    uint32_t vertexCount = 0;
};

struct Scene {
    std::vector<Vertex> vertices;
    std::vector<uint32_t> indices;
    std::vector<Batch> batches;
    std::vector<TextureImage> textures;
    int lightmapSize = 128; // page width and height, luxels
    int lightmapPageCount = 0;
    std::vector<uint8_t> lightmapPages; // RGB, lightmapSize² × 3 bytes per page, after the overbright shift
    std::vector<SurfaceSpan> surfaces;
    std::optional<Camera> spawn; // where the map's player starts
    std::vector<SceneShader> materials;
    std::vector<FogVolume> fogs;
    int skyMaterial = -1; // the material of the sky drawn behind everything (mode engine), -1: none
    SkyGeometry sky;

    // Appends a mesh as its own batch.
    void addMesh(const Mesh& mesh, int texture = -1, const glm::vec3& color = glm::vec3(1.0f));
    size_t triangleCount() const { return indices.size() / 3; }
    // Axis-aligned bounds of all vertices (both zero for an empty scene).
    std::pair<glm::vec3, glm::vec3> bounds() const;
};

struct RayHit {
    float distance = 0.0f; // along the unit direction, map units
    glm::vec3 point{0.0f};
    glm::vec3 normal{0.0f}; // of the hit triangle, facing the ray origin
    size_t triangle = 0;
};
// The nearest triangle the ray hits (both faces count), or nullopt. Brute force; for picking on a key press.
std::optional<RayHit> intersectRay(const Scene& scene, const glm::vec3& origin,
                                   const glm::vec3& unitDirection);

} // namespace q3view
