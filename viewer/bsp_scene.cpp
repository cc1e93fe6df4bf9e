#include "bsp_scene.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <functional>
#include <map>
#include <set>
#include <span>
#include <tuple>

#include <spdlog/spdlog.h>

#include "bezier_patch.h"
#include "bsp/error.h"
#include "bsp/filesystem.h"
#include "bsp/image.h"
#include "bsp/shader_script.h"
#include "engine_shader.h"
#include "lighting.h"
#include "sky.h"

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

// One step of the engine's r_picmip: each 2 × 2 block of texels averaged (its R_MipMap, truncating), a
// dimension of 1 kept.
void halveTexture(TextureImage& texture) {
    if (texture.width <= 1 && texture.height <= 1) return;
    const int width = std::max(texture.width / 2, 1), height = std::max(texture.height / 2, 1);
    std::vector<uint8_t> halved(size_t(width) * size_t(height) * 4);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            for (int c = 0; c < 4; ++c) {
                int sum = 0, count = 0;
                for (int dy = 0; dy < 2; ++dy)
                    for (int dx = 0; dx < 2; ++dx) {
                        const int sx = std::min(2 * x + dx, texture.width - 1);
                        const int sy = std::min(2 * y + dy, texture.height - 1);
                        if ((texture.width == 1 && dx == 1) || (texture.height == 1 && dy == 1)) continue;
                        sum +=
                            texture.rgba[(size_t(sy) * size_t(texture.width) + size_t(sx)) * 4 + size_t(c)];
                        ++count;
                    }
                halved[(size_t(y) * size_t(width) + size_t(x)) * 4 + size_t(c)] = uint8_t(sum / count);
            }
    texture.width = width;
    texture.height = height;
    texture.rgba = std::move(halved);
}

// Textures by candidate list (and wrap mode), each list loaded once: the first candidate that loads wins.
class TextureCache {
  public:
    TextureCache(const bsp::FileSystem* fileSystem, Scene& scene) : fileSystem_(fileSystem), scene_(scene) {}

    // The texture, or the checker with one warning when none loads.
    int indexOf(const std::vector<std::string>& candidates) {
        if (candidates.empty() || meansWhite(candidates.front())) return -1;
        if (const std::optional<int> index = tryIndex(candidates, false)) return *index;
        const std::string key = "checker\n" + lowerCase(candidates.front());
        const auto found = indices_.find(key);
        if (found != indices_.end()) return found->second;
        spdlog::warn("texture {} not found; using a checker", candidates.front());
        return add(key, checkerTexture(candidates.front()));
    }

    // The texture, or nullopt when none of the candidates loads (remembered, so asked once).
    // `picmip`: halve the image that many times, as the engine's r_picmip does.
    std::optional<int> tryIndex(const std::vector<std::string>& candidates, bool clamp, int picmip = 0) {
        std::string key = (clamp ? "clamp\n" : "repeat\n") + std::to_string(picmip) + "\n";
        for (const std::string& candidate : candidates)
            key += lowerCase(candidate) + "\n";
        if (const auto found = indices_.find(key); found != indices_.end()) return found->second;
        if (missing_.count(key) > 0) return std::nullopt;
        std::optional<TextureImage> texture = load(candidates);
        if (!texture) {
            missing_.insert(key);
            return std::nullopt;
        }
        texture->clamp = clamp;
        for (int level = 0; level < picmip; ++level)
            halveTexture(*texture);
        return add(key, std::move(*texture));
    }

    // A generated image, under its own name.
    int indexOfGenerated(const std::string& name, const std::function<TextureImage()>& make) {
        const std::string key = "generated\n" + name;
        if (const auto found = indices_.find(key); found != indices_.end()) return found->second;
        return add(key, make());
    }

  private:
    int add(const std::string& key, TextureImage texture) {
        const int index = int(scene_.textures.size());
        scene_.textures.push_back(std::move(texture));
        indices_[key] = index;
        return index;
    }

    std::optional<TextureImage> load(const std::vector<std::string>& candidates) const {
        if (fileSystem_ == nullptr) return std::nullopt;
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
        return std::nullopt;
    }

    const bsp::FileSystem* fileSystem_;
    Scene& scene_;
    std::map<std::string, int> indices_;
    std::set<std::string> missing_;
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

// The engine's shaders per (shader name, surface lighting), their images resolved through the texture cache.
class MaterialCache {
  public:
    MaterialCache(const bsp::ShaderLibrary* shaders, const bsp::FileSystem* fileSystem,
                  TextureCache& textures, Scene& scene, int picmip)
        : shaders_(shaders), fileSystem_(fileSystem), textures_(textures), scene_(scene), picmip_(picmip) {}

    int indexOf(const std::string& shaderName, SurfaceLighting lighting) {
        const std::string key = lowerCase(shaderName) + "\n" + std::to_string(int(lighting));
        if (const auto found = indices_.find(key); found != indices_.end()) return found->second;
        const bsp::ShaderDef* script = shaders_ ? shaders_->find(shaderName) : nullptr;
        const int index = int(scene_.materials.size());
        const int picmip = script != nullptr && script->find("nopicmip") != nullptr ? 0 : picmip_;
        scene_.materials.push_back(resolve(interpretShader(script, shaderName, lighting), picmip));
        indices_[key] = index;
        return index;
    }

  private:
    SceneShader resolve(EngineShader material, int picmip) {
        SceneShader resolved;
        bool complete = true;
        for (const EngineStage& stage : material.stages) {
            std::vector<int> frames;
            for (const StageImage& image : stage.frames) {
                if (image.kind == StageImage::Kind::White) {
                    frames.push_back(kTextureWhite);
                } else if (image.kind == StageImage::Kind::Lightmap) {
                    frames.push_back(kTextureLightmap);
                } else if (const std::optional<int> index =
                               textures_.tryIndex({image.name}, image.clamp, picmip)) {
                    frames.push_back(*index);
                } else {
                    complete = false;
                }
            }
            resolved.stageTextures.push_back(std::move(frames));
        }
        if (!complete) {
            // As the engine: a shader with a missing image is replaced by the default shader.
            spdlog::debug("shader {}: an image is missing; drawn with the default image", material.name);
            EngineShader fallback;
            fallback.name = material.name;
            EngineStage stage;
            stage.rgbGen = ColorGen::Identity;
            stage.frames.push_back({StageImage::Kind::Texture, "*default", false});
            fallback.stages.push_back(stage);
            resolved.stageTextures = {{textures_.indexOfGenerated("*default", engineDefaultTexture)}};
            material = fallback;
        }
        if (material.isSky) resolveSky(material, resolved, picmip);
        resolved.material = std::move(material);
        return resolved;
    }

    void resolveSky(const EngineShader& material, SceneShader& resolved, int picmip) {
        resolved.skyBoxComplete = !material.sky.farBox.empty();
        for (size_t face = 0; face < 6; ++face) {
            if (material.sky.farBox.empty()) break;
            const std::string name = material.sky.farBox + "_" + kSkyFaceSuffixes[face];
            const std::optional<int> index = textures_.tryIndex({name}, true, picmip);
            resolved.skyBox[face] = index.value_or(-1);
            if (!index) resolved.skyBoxComplete = false;
        }
        if (resolved.skyBoxComplete || fileSystem_ == nullptr) return;
        // Faces without an image get one flat colour: the average of the sky's editor image.
        const std::string image = !material.fallbackImage.empty() ? material.fallbackImage : material.name;
        try {
            if (const std::optional<bsp::Image> loaded = bsp::loadTexture(*fileSystem_, image)) {
                const std::array<float, 4> average = loaded->average();
                resolved.skyFlatColor = {average[0], average[1], average[2]};
            }
        } catch (const std::exception& error) {
            spdlog::warn("sky image {} cannot be loaded ({})", image, error.what());
        }
        spdlog::warn("sky {}: far box images missing; drawn in the flat colour of {}", material.name, image);
    }

    const bsp::ShaderLibrary* shaders_;
    const bsp::FileSystem* fileSystem_;
    TextureCache& textures_;
    Scene& scene_;
    int picmip_;
    std::map<std::string, int> indices_;
};

SurfaceLighting surfaceLighting(const bsp::Surface& surface, int lightmapPageCount) {
    if (surface.lightmapNum >= 0 && surface.lightmapNum < lightmapPageCount) return SurfaceLighting::Lightmap;
    if (surface.lightmapNum == bsp::kLightmapByVertex) return SurfaceLighting::Vertex;
    return SurfaceLighting::None;
}

// The fog volumes of the fog lump: each brush's shader gives the colour and opaque distance, its visible
// side the plane the fog deepens below.
std::vector<FogVolume> fogVolumes(const bsp::Bsp& map, const bsp::ShaderLibrary* shaders) {
    std::vector<FogVolume> volumes;
    for (const bsp::Fog& fog : map.fogs) {
        FogVolume volume;
        const std::string name(fog.shader, strnlen(fog.shader, sizeof fog.shader));
        const EngineShader material =
            interpretShader(shaders ? shaders->find(name) : nullptr, name, SurfaceLighting::None);
        volume.color = material.fog.color;
        volume.tcScale = 1.0f / (std::max(material.fog.depthForOpaque, 1.0f) * 8.0f);
        if (fog.brushNum >= 0 && size_t(fog.brushNum) < map.brushes.size() && fog.visibleSide >= 0) {
            const bsp::Brush& brush = map.brushes[size_t(fog.brushNum)];
            const size_t side = size_t(brush.firstSide) + size_t(fog.visibleSide);
            if (fog.visibleSide < brush.numSides && side < map.brushSides.size()) {
                const int32_t planeNum = map.brushSides[side].planeNum;
                if (planeNum >= 0 && size_t(planeNum) < map.planes.size()) {
                    const bsp::Plane& plane = map.planes[size_t(planeNum)];
                    volume.hasSurface = true;
                    volume.plane = {-plane.normal[0], -plane.normal[1], -plane.normal[2], plane.dist};
                }
            }
        }
        volumes.push_back(volume);
    }
    return volumes;
}

} // namespace

std::string surfaceTextureName(const bsp::ShaderLibrary* shaders, const std::string& shaderName) {
    if (shaders != nullptr)
        if (const bsp::ShaderDef* shader = shaders->find(shaderName))
            if (const bsp::ShaderStage* stage = firstTextureStage(*shader)) return stage->map;
    return shaderName;
}

int overbrightShift(int mapOverBrightBits, int overbrightBits) {
    return std::max(0, mapOverBrightBits - overbrightBits);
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

TextureImage engineDefaultTexture() {
    constexpr int kSize = 16; // the engine's DEFAULT_SIZE
    TextureImage texture;
    texture.name = "*default";
    texture.width = texture.height = kSize;
    texture.rgba.assign(size_t(kSize) * kSize * 4, 32);
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
            uint8_t* texel = &texture.rgba[(size_t(y) * kSize + size_t(x)) * 4];
            const bool edge = x == 0 || y == 0 || x == kSize - 1 || y == kSize - 1;
            std::fill(texel, texel + 3, edge ? uint8_t(255) : uint8_t(32));
            texel[3] = 255;
        }
    return texture;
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
    MaterialCache materials(shaders, fileSystem, textures, scene, options.picmip);
    scene.fogs = fogVolumes(map, shaders);
    // Triangles gathered per (texture, alpha test, material, fog), so each becomes one draw batch.
    std::map<std::tuple<int, bool, int, int>, std::vector<uint32_t>> batchIndices;
    std::map<int, size_t> skyTriangles; // per sky material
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
        const int material = materials.indexOf(shaderName, surfaceLighting(surface, scene.lightmapPageCount));
        const int fog =
            surface.fogNum >= 0 && size_t(surface.fogNum) < scene.fogs.size() ? surface.fogNum : -1;
        std::vector<uint32_t>& indices = batchIndices[{texture, alphaTest, material, fog}];
        const size_t indicesBefore = indices.size();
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
        if (scene.materials[size_t(material)].material.isSky)
            skyTriangles[material] += (indices.size() - indicesBefore) / 3;
    }
    // The engine draws each sky shader's box where its surfaces are; q3view draws the most used one behind
    // everything.
    for (const auto& [material, triangles] : skyTriangles)
        if (scene.skyMaterial < 0 || triangles > skyTriangles[scene.skyMaterial])
            scene.skyMaterial = material;
    if (scene.skyMaterial >= 0)
        scene.sky = makeSkyGeometry(scene.materials[size_t(scene.skyMaterial)].material.sky.cloudHeight);
    if (skippedPatches > 0) spdlog::warn("{} patch surfaces with invalid sizes were skipped", skippedPatches);

    for (const auto& [key, indices] : batchIndices) {
        Batch batch;
        batch.firstIndex = uint32_t(scene.indices.size());
        batch.indexCount = uint32_t(indices.size());
        batch.texture = std::get<0>(key);
        batch.alphaTest = std::get<1>(key);
        batch.material = std::get<2>(key);
        batch.fog = std::get<3>(key);
        scene.indices.insert(scene.indices.end(), indices.begin(), indices.end());
        scene.batches.push_back(batch);
    }
    return scene;
}

} // namespace q3view
