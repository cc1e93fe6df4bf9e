// Mode engine: each surface drawn the way the engine draws its shader, stage by stage with the stage's
// blending, depth and alpha test state; the sky box and cloud layers behind everything; fog volumes as the
// engine's fog pass; the display's gamma ramp at the end.
#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "renderer.h"
#include "renderer_internal.h"

namespace q3view {

namespace {

constexpr int kMaxTexMods = 8; // the stage shader's array size

GLenum glBlendFactor(BlendFactor factor) {
    switch (factor) {
    case BlendFactor::Zero:
        return GL_ZERO;
    case BlendFactor::One:
        return GL_ONE;
    case BlendFactor::SrcColor:
        return GL_SRC_COLOR;
    case BlendFactor::OneMinusSrcColor:
        return GL_ONE_MINUS_SRC_COLOR;
    case BlendFactor::DstColor:
        return GL_DST_COLOR;
    case BlendFactor::OneMinusDstColor:
        return GL_ONE_MINUS_DST_COLOR;
    case BlendFactor::SrcAlpha:
        return GL_SRC_ALPHA;
    case BlendFactor::OneMinusSrcAlpha:
        return GL_ONE_MINUS_SRC_ALPHA;
    case BlendFactor::DstAlpha:
        return GL_DST_ALPHA;
    case BlendFactor::OneMinusDstAlpha:
        return GL_ONE_MINUS_DST_ALPHA;
    case BlendFactor::SrcAlphaSaturate:
        return GL_SRC_ALPHA_SATURATE;
    }
    return GL_ONE;
}

// The engine's fog colour adjustment of a blended stage (only when the first stage blends too): which
// channels fade with the fog so the stage adds nothing where the fog is opaque. 0 none, else uFogMode 2..4.
int fogAdjustment(const EngineShader& material, const EngineStage& stage) {
    if (!stage.blend || material.stages.empty() || !material.stages.front().blend) return 0;
    const BlendFactor s = stage.source, d = stage.destination;
    if ((s == BlendFactor::One && d == BlendFactor::One) ||
        (s == BlendFactor::Zero && d == BlendFactor::OneMinusSrcColor))
        return 2;
    if (s == BlendFactor::SrcAlpha && d == BlendFactor::OneMinusSrcAlpha) return 3;
    if (s == BlendFactor::One && d == BlendFactor::OneMinusSrcAlpha) return 4;
    return 0;
}

// The animMap frame at `seconds`: the engine's int(t · frequency) (through its 1024-step fixed point).
size_t animationFrame(const EngineStage& stage, size_t frameCount, double seconds) {
    if (frameCount <= 1) return 0;
    const int64_t index = std::max<int64_t>(0, int64_t(seconds * stage.animFrequency * 1024.0) >> 10);
    return size_t(index) % frameCount;
}

void setCull(const GlApi& gl, CullMode cull) {
    if (cull == CullMode::None) {
        gl.Disable(GL_CULL_FACE);
        return;
    }
    gl.Enable(GL_CULL_FACE);
    // The engine's "cull front" (its default) keeps the faces whose vertices run clockwise on screen.
    gl.CullFace(cull == CullMode::Front ? GL_FRONT : GL_BACK);
}

void setTexMods(const UniformWriter& uniforms, const std::vector<TexMod>& texMods, double seconds) {
    const std::vector<TexModStep> steps = texModSteps(texMods, seconds);
    const size_t count = std::min(steps.size(), size_t(kMaxTexMods));
    std::vector<int> turbulent;
    std::vector<glm::vec3> row0, row1;
    std::vector<glm::vec2> turb;
    for (size_t i = 0; i < count; ++i) {
        turbulent.push_back(steps[i].turbulent ? 1 : 0);
        row0.push_back(steps[i].row0);
        row1.push_back(steps[i].row1);
        turb.push_back({steps[i].amplitude, steps[i].cycles});
    }
    uniforms.set("uTexModCount", int(count));
    uniforms.set("uTexModTurbulent", turbulent);
    uniforms.set("uTexModRow0", row0);
    uniforms.set("uTexModRow1", row1);
    uniforms.set("uTexModTurb", turb);
}

void setFogVolume(const UniformWriter& uniforms, const FogVolume& fog, float identityLight) {
    uniforms.set("uFogVolumeColor", glm::vec4(fog.color * identityLight, 1.0f));
    uniforms.set("uFogTcScale", fog.tcScale);
    uniforms.set("uFogHasSurface", fog.hasSurface ? 1 : 0);
    uniforms.set("uFogPlane", fog.plane);
}

float identityLightOf(const RenderSettings& settings) {
    return 1.0f / float(1 << std::clamp(settings.overbrightBits, 0, 4));
}

// Sets the blend, depth and stage uniforms of one stage and binds its image.
struct StageBinder {
    const GlApi& gl;
    const UniformWriter& uniforms;
    const std::vector<GLuint>& textures;
    GLuint whiteTexture;
    const RenderSettings& settings;

    void bind(const SceneShader& material, size_t stageIndex, int fogMode) const {
        const EngineStage& stage = material.material.stages[stageIndex];
        if (stage.blend) {
            gl.Enable(GL_BLEND);
            gl.BlendFunc(glBlendFactor(stage.source), glBlendFactor(stage.destination));
        } else {
            gl.Disable(GL_BLEND);
        }
        gl.DepthMask(stage.depthWrite ? GL_TRUE : GL_FALSE);
        gl.DepthFunc(stage.depthEqual ? GL_EQUAL : GL_LEQUAL);

        const std::vector<int>& frames = material.stageTextures[stageIndex];
        const int image =
            frames.empty() ? kTextureWhite : frames[animationFrame(stage, frames.size(), settings.time)];
        uniforms.set("uStageLightmap", image == kTextureLightmap ? 1 : 0);
        gl.ActiveTexture(GL_TEXTURE0 + kDiffuseUnit);
        gl.BindTexture(GL_TEXTURE_2D, image >= 0 && size_t(image) < textures.size() ? textures[size_t(image)]
                                                                                    : whiteTexture);
        const float identityLight = identityLightOf(settings);
        uniforms.set("uStageColor", glm::vec4(stageConstantColor(stage, settings.time, identityLight),
                                              stageConstantAlpha(stage, settings.time)));
        const bool vertex = stage.rgbGen == ColorGen::Vertex || stage.rgbGen == ColorGen::ExactVertex;
        uniforms.set("uColorSource", vertex ? 1 : stage.rgbGen == ColorGen::OneMinusVertex ? 2 : 0);
        uniforms.set("uVertexScale", stage.rgbGen == ColorGen::ExactVertex ? 1.0f : identityLight);
        uniforms.set("uAlphaSource", stage.alphaGen == AlphaGen::Vertex           ? 1
                                     : stage.alphaGen == AlphaGen::OneMinusVertex ? 2
                                                                                  : 0);
        uniforms.set("uTcGen", int(stage.tcGen));
        uniforms.set("uTcVector", std::vector<glm::vec3>(stage.tcVectors.begin(), stage.tcVectors.end()));
        setTexMods(uniforms, stage.texMods, settings.time);
        uniforms.set("uAlphaFunc", int(stage.alphaTest));
        uniforms.set("uFogMode", fogMode);
    }
};

} // namespace

void Renderer::uploadEngineData(const Scene& scene) {
    GpuScene& gpu = *scene_;
    gpu.materials = scene.materials;
    gpu.fogs = scene.fogs;
    gpu.skyMaterial = scene.skyMaterial;
    gpu.sky = scene.sky;
    gpu.bounds = scene.bounds();
    // The engine draws by sort key; equal keys keep the order the shaders were first met.
    for (size_t i = 0; i < gpu.batches.size(); ++i)
        if (gpu.batches[i].material >= 0) gpu.engineOrder.push_back(i);
    std::stable_sort(gpu.engineOrder.begin(), gpu.engineOrder.end(), [&gpu](size_t a, size_t b) {
        return gpu.materials[size_t(gpu.batches[a].material)].material.sort <
               gpu.materials[size_t(gpu.batches[b].material)].material.sort;
    });
    if (scene.sky.vertices.empty()) return;
    gl_.GenVertexArrays(1, &gpu.skyVertexArray);
    gl_.BindVertexArray(gpu.skyVertexArray);
    gl_.GenBuffers(1, &gpu.skyVertexBuffer);
    gl_.BindBuffer(GL_ARRAY_BUFFER, gpu.skyVertexBuffer);
    gl_.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(scene.sky.vertices.size() * sizeof(Vertex)),
                   scene.sky.vertices.data(), GL_STATIC_DRAW);
    gl_.GenBuffers(1, &gpu.skyIndexBuffer);
    gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, gpu.skyIndexBuffer);
    gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(scene.sky.indices.size() * sizeof(uint32_t)),
                   scene.sky.indices.data(), GL_STATIC_DRAW);
    bindVertexLayout(gl_);
    gl_.BindVertexArray(0);
}

void Renderer::drawSky(const SceneShader& sky, const RenderSettings& settings,
                       const UniformWriter& uniforms) const {
    const GpuScene& gpu = *scene_;
    const StageBinder binder{gl_, uniforms, gpu.textures, gpu.whiteTexture, settings};
    const auto drawRange = [this](std::pair<uint32_t, uint32_t> range) {
        gl_.DrawElements(GL_TRIANGLES, GLsizei(range.second), GL_UNSIGNED_INT,
                         reinterpret_cast<const void*>(size_t(range.first) * sizeof(uint32_t)));
    };
    gl_.BindVertexArray(gpu.skyVertexArray);
    uniforms.set("uFollowEye", 1);
    gl_.Disable(GL_DEPTH_TEST);
    gl_.Disable(GL_CULL_FACE);
    gl_.Disable(GL_BLEND);
    gl_.DepthMask(GL_FALSE);
    // The far box: each face's image at identityLight, or the flat colour where the image is missing.
    EngineStage boxStage;
    boxStage.rgbGen = ColorGen::Constant;
    const float identityLight = identityLightOf(settings);
    const bool hasFarBox = !sky.material.sky.farBox.empty();
    for (size_t face = 0; face < 6 && (hasFarBox || sky.material.stages.empty()); ++face) {
        SceneShader box;
        const bool loaded = sky.skyBox[face] >= 0;
        boxStage.constantColor = loaded ? glm::vec3(identityLight) : sky.skyFlatColor * identityLight;
        box.material.stages = {boxStage};
        box.stageTextures = {{loaded ? sky.skyBox[face] : kTextureWhite}};
        binder.bind(box, 0, 0);
        drawRange(gpu.sky.boxFaces[face]);
    }
    // The cloud layers: the shader's stages over the dome coordinates.
    for (size_t stage = 0; stage < sky.material.stages.size(); ++stage) {
        binder.bind(sky, stage, 0);
        drawRange(gpu.sky.clouds);
    }
    uniforms.set("uFollowEye", 0);
    gl_.Enable(GL_DEPTH_TEST);
    gl_.DepthMask(GL_TRUE);
    gl_.Disable(GL_BLEND);
}

void Renderer::drawEngineBatch(const Batch& batch, const RenderSettings& settings,
                               const UniformWriter& uniforms) const {
    const GpuScene& gpu = *scene_;
    const SceneShader& material = gpu.materials[size_t(batch.material)];
    const EngineShader& shader = material.material;
    const auto draw = [&] {
        gl_.DrawElements(GL_TRIANGLES, GLsizei(batch.indexCount), GL_UNSIGNED_INT,
                         reinterpret_cast<const void*>(size_t(batch.firstIndex) * sizeof(uint32_t)));
    };
    const bool fogged = batch.fog >= 0 && size_t(batch.fog) < gpu.fogs.size();
    if (shader.isSky) {
        // The box is already drawn; the sky surfaces only hide what lies beyond them.
        gl_.ColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
        gl_.Disable(GL_BLEND);
        gl_.DepthMask(GL_TRUE);
        gl_.Disable(GL_CULL_FACE);
        draw();
        gl_.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
        // Sky surfaces in a fog volume: the engine fogs the cloud layers drawn over them, at the box's
        // distance (a sky without cloud stages gets none).
        if (fogged && !shader.stages.empty()) {
            setFogVolume(uniforms, gpu.fogs[size_t(batch.fog)], identityLightOf(settings));
            gl_.Enable(GL_BLEND);
            gl_.BlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
            gl_.DepthMask(GL_FALSE);
            uniforms.set("uFogMode", 5);
            draw();
            gl_.Disable(GL_BLEND);
            gl_.DepthMask(GL_TRUE);
        }
        return;
    }
    if (fogged) setFogVolume(uniforms, gpu.fogs[size_t(batch.fog)], identityLightOf(settings));
    setCull(gl_, shader.cull);
    if (shader.polygonOffset) {
        gl_.Enable(GL_POLYGON_OFFSET_FILL);
        gl_.PolygonOffset(-1.0f, -2.0f); // r_offsetFactor, r_offsetUnits
    }
    const StageBinder binder{gl_, uniforms, gpu.textures, gpu.whiteTexture, settings};
    for (size_t stage = 0; stage < shader.stages.size(); ++stage) {
        binder.bind(material, stage, fogged ? fogAdjustment(shader, shader.stages[stage]) : 0);
        draw();
    }
    // The fog pass: opaque shaders (depth equal) and the fog volume's own surfaces.
    if (fogged && (shader.sort <= sort::kOpaque || shader.isFog)) {
        gl_.Enable(GL_BLEND);
        gl_.BlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
        gl_.DepthMask(GL_FALSE);
        gl_.DepthFunc(shader.sort <= sort::kOpaque ? GL_EQUAL : GL_LEQUAL);
        uniforms.set("uFogMode", 1);
        draw();
    }
    gl_.Disable(GL_POLYGON_OFFSET_FILL);
}

void Renderer::renderEngine(const Camera& camera, const RenderSettings& settings,
                            const glm::mat4& viewProjection) const {
    const GpuScene& gpu = *scene_;
    if (gpu.engineOrder.empty()) return;
    const GLuint program = programs_->stage;
    gl_.UseProgram(program);
    const UniformWriter uniforms{gl_, program};
    uniforms.set("uViewProjection", viewProjection);
    uniforms.set("uEye", camera.position);
    uniforms.set("uViewForward", camera.forward());
    uniforms.set("uShading", 0);
    uniforms.set("uFollowEye", 0);
    // The engine's sky box distance: its far clip (the farthest corner of the world from the eye) / 1.75.
    float farthest = 0.0f;
    for (int corner = 0; corner < 8; ++corner) {
        const glm::vec3 point((corner & 1) ? gpu.bounds.second.x : gpu.bounds.first.x,
                              (corner & 2) ? gpu.bounds.second.y : gpu.bounds.first.y,
                              (corner & 4) ? gpu.bounds.second.z : gpu.bounds.first.z);
        farthest = std::max(farthest, glm::distance(point, camera.position));
    }
    uniforms.set("uSkyDistance", farthest / 1.75f);
    gl_.ActiveTexture(GL_TEXTURE0 + kLightmapUnit);
    gl_.BindTexture(GL_TEXTURE_2D_ARRAY, gpu.lightmapArray);

    if (gpu.skyMaterial >= 0 && gpu.skyVertexArray != 0)
        drawSky(gpu.materials[size_t(gpu.skyMaterial)], settings, uniforms);
    gl_.BindVertexArray(gpu.vertexArray);
    gl_.Enable(GL_DEPTH_TEST);
    // Sky surfaces first (sort environment), so that nothing beyond them shows.
    for (size_t index : gpu.engineOrder)
        drawEngineBatch(gpu.batches[index], settings, uniforms);

    gl_.Disable(GL_BLEND);
    gl_.Disable(GL_CULL_FACE);
    gl_.DepthMask(GL_TRUE);
    gl_.DepthFunc(GL_LEQUAL);
}

void Renderer::applyDisplayRamp(const RenderSettings& settings, int width, int height) const {
    if (settings.gamma == 1.0f && settings.overbrightBits <= 0) return;
    if (rampTexture_ == 0 || rampGamma_ != settings.gamma || rampBits_ != settings.overbrightBits) {
        const std::array<uint8_t, 256> ramp = gammaRamp(settings.gamma, settings.overbrightBits);
        if (rampTexture_ == 0) gl_.GenTextures(1, &rampTexture_);
        gl_.BindTexture(GL_TEXTURE_2D, rampTexture_);
        gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
        gl_.TexImage2D(GL_TEXTURE_2D, 0, GL_R8, 256, 1, 0, GL_RED, GL_UNSIGNED_BYTE, ramp.data());
        gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        rampGamma_ = settings.gamma;
        rampBits_ = settings.overbrightBits;
    }
    if (frameCopy_ == 0 || frameCopyWidth_ != width || frameCopyHeight_ != height) {
        if (frameCopy_ == 0) gl_.GenTextures(1, &frameCopy_);
        gl_.BindTexture(GL_TEXTURE_2D, frameCopy_);
        gl_.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
        gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        frameCopyWidth_ = width;
        frameCopyHeight_ = height;
    }
    if (emptyVertexArray_ == 0) gl_.GenVertexArrays(1, &emptyVertexArray_);
    gl_.ActiveTexture(GL_TEXTURE0 + kDiffuseUnit);
    gl_.BindTexture(GL_TEXTURE_2D, frameCopy_);
    gl_.CopyTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, 0, 0, width, height);
    gl_.ActiveTexture(GL_TEXTURE0 + kRampUnit);
    gl_.BindTexture(GL_TEXTURE_2D, rampTexture_);
    gl_.Disable(GL_DEPTH_TEST);
    gl_.Disable(GL_BLEND);
    gl_.UseProgram(programs_->ramp);
    gl_.BindVertexArray(emptyVertexArray_);
    gl_.DrawArrays(GL_TRIANGLES, 0, 3);
    gl_.BindVertexArray(0);
    gl_.UseProgram(0);
    gl_.ActiveTexture(GL_TEXTURE0 + kDiffuseUnit);
    gl_.Enable(GL_DEPTH_TEST);
}

} // namespace q3view
