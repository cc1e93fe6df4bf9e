#include "bsp_scene.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <span>

#include <spdlog/spdlog.h>

#include "bezier_patch.h"
#include "bsp/error.h"
#include "bsp/filesystem.h"
#include "bsp/image.h"
#include "bsp/shader_script.h"
#include "lighting.h"

namespace q3view {

namespace {

constexpr float kSpawnLift = 9.0f;   // the game raises a spawned player this much
constexpr float kViewHeight = 26.0f; // DEFAULT_VIEWHEIGHT

std::string lowerCase(std::string text) {
    std::transform(text.begin(), text.end(), text.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return text;
}

bool meansWhite(const std::string& textureName) {
    const std::string name = lowerCase(textureName);
    return name == "$whiteimage" || name == "*white" || name.starts_with('$') || name.starts_with('*');
}

const bsp::ShaderStage* firstTextureStage(const bsp::ShaderDef& shader) {
    for (const bsp::ShaderStage& stage : shader.stages)
        if (!stage.map.empty() && !stage.isLightmap()) return &stage;
    return nullptr;
}

Vertex toVertex(const bsp::DrawVert& drawVert, float lightmapLayer, int overbrightShift) {
    Vertex vertex;
    vertex.position = {drawVert.xyz[0], drawVert.xyz[1], drawVert.xyz[2]};
    vertex.normal = {drawVert.normal[0], drawVert.normal[1], drawVert.normal[2]};
    vertex.st = {drawVert.st[0], drawVert.st[1]};
    vertex.lightmapSt = {drawVert.lightmap[0], drawVert.lightmap[1]};
    const auto shifted =
        colorShiftLighting({drawVert.color[0], drawVert.color[1], drawVert.color[2]}, overbrightShift);
    vertex.color = {shifted[0], shifted[1], shifted[2], drawVert.color[3]};
    vertex.lightmapLayer = lightmapLayer;
    return vertex;
}

Vertex toVertex(const PatchVertex& patchVertex, float lightmapLayer, int overbrightShift) {
    Vertex vertex;
    vertex.position = patchVertex.position;
    vertex.normal = patchVertex.normal;
    vertex.st = patchVertex.st;
    vertex.lightmapSt = patchVertex.lightmapSt;
    const auto byte = [](float value) { return uint8_t(std::clamp(value + 0.5f, 0.0f, 255.0f)); };
    const auto shifted = colorShiftLighting(
        {byte(patchVertex.color.r), byte(patchVertex.color.g), byte(patchVertex.color.b)}, overbrightShift);
    vertex.color = {shifted[0], shifted[1], shifted[2], byte(patchVertex.color.a)};
    vertex.lightmapLayer = lightmapLayer;
    return vertex;
}

// Textures by candidate list, each list loaded once: the first candidate that loads wins; none gives the
// checker with one warning.
class TextureCache {
  public:
    TextureCache(const bsp::FileSystem* fileSystem, Scene& scene) : fileSystem_(fileSystem), scene_(scene) {}

    int indexOf(const std::vector<std::string>& candidates) {
        if (candidates.empty() || meansWhite(candidates.front())) return -1;
        std::string key;
        for (const std::string& candidate : candidates)
            key += lowerCase(candidate) + "\n";
        const auto found = indices_.find(key);
        if (found != indices_.end()) return found->second;
        const int index = int(scene_.textures.size());
        scene_.textures.push_back(load(candidates));
        indices_[key] = index;
        return index;
    }

  private:
    TextureImage load(const std::vector<std::string>& candidates) const {
        if (fileSystem_ == nullptr) return checkerTexture(candidates.front());
        for (const std::string& name : candidates) {
            try {
                if (std::optional<bsp::Image> image = bsp::loadTexture(*fileSystem_, name)) {
                    TextureImage texture;
                    texture.name = name;
                    texture.width = image->width;
                    texture.height = image->height;
                    texture.rgba = std::move(image->rgba);
                    return texture;
                }
            } catch (const std::exception& error) {
                spdlog::warn("texture {} cannot be loaded ({})", name, error.what());
            }
        }
        spdlog::warn("texture {} not found; using a checker", candidates.front());
        return checkerTexture(candidates.front());
    }

    const bsp::FileSystem* fileSystem_;
    Scene& scene_;
    std::map<std::string, int> indices_;
};

// Where a surface's texture may come from, best first: the stage map (or the shader name), then the shader
// name itself and the editor image (skies have no stage map, only qer_editorimage and skyparms).
std::vector<std::string> textureCandidates(const bsp::ShaderLibrary* shaders, const std::string& shaderName) {
    std::vector<std::string> candidates{surfaceTextureName(shaders, shaderName)};
    const auto add = [&candidates](const std::string& name) {
        if (!name.empty() && std::find(candidates.begin(), candidates.end(), name) == candidates.end())
            candidates.push_back(name);
    };
    add(shaderName);
    if (shaders != nullptr)
        if (const bsp::ShaderDef* shader = shaders->find(shaderName)) add(shader->editorImage);
    return candidates;
}

} // namespace

std::string surfaceTextureName(const bsp::ShaderLibrary* shaders, const std::string& shaderName) {
    if (shaders != nullptr)
        if (const bsp::ShaderDef* shader = shaders->find(shaderName))
            if (const bsp::ShaderStage* stage = firstTextureStage(*shader)) return stage->map;
    return shaderName;
}

std::optional<Camera> spawnCamera(const std::vector<bsp::Entity>& entities) {
    int index = bsp::findEntity(entities, "info_player_deathmatch");
    if (index < 0) index = bsp::findEntity(entities, "info_player_start");
    if (index < 0) return std::nullopt;
    const bsp::Entity& spawn = entities[size_t(index)];
    Camera camera;
    camera.position =
        spawn.getVec3("origin").value_or(glm::vec3(0.0f)) + glm::vec3(0.0f, 0.0f, kSpawnLift + kViewHeight);
    if (std::optional<float> angle = spawn.getFloat("angle")) {
        camera.yaw = *angle;
    } else if (std::optional<glm::vec3> angles = spawn.getVec3("angles")) {
        camera.yaw = angles->y;
        camera.pitch = -angles->x; // the engine's pitch is positive down
    }
    return camera;
}

TextureImage checkerTexture(const std::string& name) {
    constexpr int kSize = 64, kCell = 8;
    TextureImage texture;
    texture.name = name;
    texture.width = texture.height = kSize;
    texture.rgba.resize(size_t(kSize) * kSize * 4);
    for (int y = 0; y < kSize; ++y) {
        for (int x = 0; x < kSize; ++x) {
            const bool lit = ((x / kCell) + (y / kCell)) % 2 == 0;
            uint8_t* texel = &texture.rgba[(size_t(y) * kSize + size_t(x)) * 4];
            texel[0] = lit ? 255 : 0;
            texel[1] = 0;
            texel[2] = lit ? 255 : 0;
            texel[3] = 255;
        }
    }
    return texture;
}

Scene buildBspScene(const bsp::Bsp& map, const bsp::FileSystem* fileSystem, const bsp::ShaderLibrary* shaders,
                    const BspSceneOptions& options) {
    Scene scene;
    scene.lightmapSize = bsp::kLightmapSize;
    scene.lightmapPageCount = map.numLightmaps();
    scene.lightmapPages.assign(map.lightmaps.begin(),
                               map.lightmaps.begin() +
                                   std::ptrdiff_t(size_t(scene.lightmapPageCount) * bsp::kLightmapBytes));
    colorShiftLightingBytes(scene.lightmapPages.data(), scene.lightmapPages.size() / 3, 3,
                            options.overbrightShift);

    try {
        scene.spawn = spawnCamera(bsp::parseEntities(map.entities, "entities"));
    } catch (const bsp::FormatError& error) {
        spdlog::warn("entity lump: {}; no spawn camera", error.what());
    }

    TextureCache textures(fileSystem, scene);
    // Triangles gathered per (texture, alpha test), so each becomes one draw batch.
    std::map<std::pair<int, bool>, std::vector<uint32_t>> batchIndices;
    int skippedPatches = 0;
    for (size_t surfaceIndex = 0; surfaceIndex < map.surfaces.size(); ++surfaceIndex) {
        const bsp::Surface& surface = map.surfaces[surfaceIndex];
        if (surface.surfaceType != bsp::SurfacePlanar && surface.surfaceType != bsp::SurfaceTriangles &&
            surface.surfaceType != bsp::SurfacePatch)
            continue;
        if (surface.firstVert < 0 || surface.numVerts < 0 ||
            size_t(surface.firstVert) + size_t(surface.numVerts) > map.drawVerts.size())
            continue;
        const std::string shaderName = map.shaderName(int(surfaceIndex));
        const bsp::ShaderDef* shader = shaders ? shaders->find(shaderName) : nullptr;
        if (shader != nullptr && shader->hasSurfaceParm("nodraw")) continue;

        float layer = kBakedWhite;
        if (surface.lightmapNum >= 0 && surface.lightmapNum < scene.lightmapPageCount)
            layer = float(surface.lightmapNum);
        else if (surface.lightmapNum == bsp::kLightmapByVertex)
            layer = kBakedFromVertexColor;

        const int texture = textures.indexOf(textureCandidates(shaders, shaderName));
        const bsp::ShaderStage* stage = shader ? firstTextureStage(*shader) : nullptr;
        const bool alphaTest =
            stage != nullptr && std::any_of(stage->directives.begin(), stage->directives.end(),
                                            [](const bsp::ShaderDirective& directive) {
                                                return directive.keyword == "alphafunc";
                                            });
        std::vector<uint32_t>& indices = batchIndices[{texture, alphaTest}];
        const uint32_t base = uint32_t(scene.vertices.size());
        const std::span<const bsp::DrawVert> drawVerts(map.drawVerts.data() + surface.firstVert,
                                                       size_t(surface.numVerts));
        if (surface.surfaceType == bsp::SurfacePatch) {
            PatchGrid grid;
            try {
                grid = tessellatePatch(drawVerts, surface.patchWidth, surface.patchHeight,
                                       options.patchSegments);
            } catch (const std::invalid_argument& error) {
                ++skippedPatches;
                spdlog::debug("surface {}: {}", surfaceIndex, error.what());
                continue;
            }
            for (const PatchVertex& patchVertex : grid.vertices)
                scene.vertices.push_back(toVertex(patchVertex, layer, options.overbrightShift));
            for (uint32_t index : grid.indices)
                indices.push_back(base + index);
        } else {
            if (surface.firstIndex < 0 || surface.numIndexes < 0 ||
                size_t(surface.firstIndex) + size_t(surface.numIndexes) > map.drawIndexes.size())
                continue;
            for (const bsp::DrawVert& drawVert : drawVerts)
                scene.vertices.push_back(toVertex(drawVert, layer, options.overbrightShift));
            for (int i = 0; i + 2 < surface.numIndexes; i += 3) {
                const int32_t* triangle = &map.drawIndexes[size_t(surface.firstIndex + i)];
                const bool valid = std::all_of(triangle, triangle + 3, [&](int32_t index) {
                    return index >= 0 && index < surface.numVerts;
                });
                if (!valid) continue;
                for (int corner = 0; corner < 3; ++corner)
                    indices.push_back(base + uint32_t(triangle[corner]));
            }
        }
        scene.surfaces.push_back({int(surfaceIndex), base, uint32_t(scene.vertices.size()) - base});
    }
    if (skippedPatches > 0) spdlog::warn("{} patch surfaces with invalid sizes were skipped", skippedPatches);

    for (const auto& [key, indices] : batchIndices) {
        Batch batch;
        batch.firstIndex = uint32_t(scene.indices.size());
        batch.indexCount = uint32_t(indices.size());
        batch.texture = key.first;
        batch.alphaTest = key.second;
        scene.indices.insert(scene.indices.end(), indices.begin(), indices.end());
        scene.batches.push_back(batch);
    }
    return scene;
}

} // namespace q3view
