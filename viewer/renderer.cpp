#include "renderer.h"

#include "renderer_internal.h"

#include <algorithm>
#include <cstddef>
#include <stdexcept>

#include <glm/gtc/type_ptr.hpp>

namespace q3view {

namespace {

// Values of the fragment shader's uMode.
enum ShaderMode : int {
    ModeEngine = 0,
    ModeBaked = 1,
    ModeTexture = 2,
    ModeDynamic = 3,
    ModeHeat = 4,
    ModeSolid = 5
};
// Values of uShading.
enum ShaderShading : int { ShadingNone = 0, ShadingGouraud = 1, ShadingPhong = 2 };

GLuint compileStage(const GlApi& gl, GLenum stage, const std::string& source, const std::string& name) {
    const GLuint shader = gl.CreateShader(stage);
    const char* text = source.c_str();
    gl.ShaderSource(shader, 1, &text, nullptr);
    gl.CompileShader(shader);
    GLint ok = GL_FALSE;
    gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (ok != GL_TRUE) {
        GLint length = 0;
        gl.GetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
        std::string log(size_t(std::max(length, 1)), '\0');
        gl.GetShaderInfoLog(shader, length, nullptr, log.data());
        gl.DeleteShader(shader);
        throw std::runtime_error(name + ": GLSL compile failed:\n" + log);
    }
    return shader;
}

// One program from its stage files (an empty name: no such stage), with `defines` after each #version.
struct ProgramFiles {
    const char* name;
    const char* vertex;
    const char* geometry;
    const char* fragment;
    const char* defines;
};

GLuint linkProgram(const GlApi& gl, const ShaderSources& sources, const ProgramFiles& files) {
    std::vector<GLuint> stages;
    try {
        const std::pair<GLenum, const char*> parts[] = {{GL_VERTEX_SHADER, files.vertex},
                                                        {GL_GEOMETRY_SHADER, files.geometry},
                                                        {GL_FRAGMENT_SHADER, files.fragment}};
        for (const auto& [kind, file] : parts)
            if (file[0] != '\0')
                stages.push_back(compileStage(gl, kind, expandShader(sources, file, files.defines), file));
    } catch (...) {
        for (GLuint stage : stages)
            gl.DeleteShader(stage);
        throw;
    }
    const GLuint program = gl.CreateProgram();
    for (GLuint stage : stages)
        gl.AttachShader(program, stage);
    gl.LinkProgram(program);
    for (GLuint stage : stages)
        gl.DeleteShader(stage); // stays alive while attached
    GLint ok = GL_FALSE;
    gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
    if (ok != GL_TRUE) {
        GLint length = 0;
        gl.GetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
        std::string log(size_t(std::max(length, 1)), '\0');
        gl.GetProgramInfoLog(program, length, nullptr, log.data());
        gl.DeleteProgram(program);
        throw std::runtime_error(std::string(files.name) + " program: GLSL link failed:\n" + log);
    }
    return program;
}

constexpr ProgramFiles kSmoothProgram{"smooth", "scene.vert.glsl", "", "scene.frag.glsl",
                                      "#define SHADED smooth\n"};
constexpr ProgramFiles kFlatProgram{"flat", "scene.vert.glsl", "scene.geom.glsl", "scene.frag.glsl",
                                    "#define FLAT_SHADING\n#define SHADED flat\n"};
constexpr ProgramFiles kStageProgram{"stage", "scene.vert.glsl", "", "stage.frag.glsl",
                                     "#define SHADED smooth\n"};
constexpr ProgramFiles kRampProgram{"ramp", "screen.vert.glsl", "", "ramp.frag.glsl", ""};

void deletePrograms(const GlApi& gl, const Renderer::ProgramSet& programs) {
    for (GLuint program : programs)
        if (program != 0) gl.DeleteProgram(program);
}

GLuint makeTexture2D(const GlApi& gl, int width, int height, const uint8_t* rgba, bool mipmaps,
                     bool clamp = false) {
    GLuint texture = 0;
    gl.GenTextures(1, &texture);
    gl.BindTexture(GL_TEXTURE_2D, texture);
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
    const GLint wrap = clamp ? GL_CLAMP_TO_EDGE : GL_REPEAT;
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    if (mipmaps) {
        gl.GenerateMipmap(GL_TEXTURE_2D);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    } else {
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    }
    return texture;
}

// The dynamic lights (at most the shader's kMaxLights) and the material of the Phong model.
void setLightingUniforms(const UniformWriter& uniforms, const RenderSettings& settings,
                         const Camera& camera) {
    const size_t lightCount = std::min(settings.lights.size(), size_t(kMaxLights));
    std::vector<glm::vec3> positions, intensities, attenuations;
    for (size_t i = 0; i < lightCount; ++i) {
        const PointLight& light = settings.lights[i];
        positions.push_back(light.followCamera ? camera.position : light.position);
        intensities.push_back(light.color * light.intensity);
        attenuations.push_back(light.attenuation);
    }
    uniforms.set("uLightCount", int(lightCount));
    uniforms.set("uLightPosition", positions);
    uniforms.set("uLightIntensity", intensities);
    uniforms.set("uLightAttenuation", attenuations);
    const Material& material = settings.material;
    uniforms.set("uKa", material.ka);
    uniforms.set("uKd", material.kd);
    uniforms.set("uKs", material.ks);
    uniforms.set("uShininess", std::max(material.shininess, 1e-3f));
    uniforms.set("uSpecularColor", material.specularColor);
}

} // namespace

void bindVertexLayout(const GlApi& gl) {
    const auto attribute = [&gl](GLuint location, GLint size, GLenum type, bool normalized, size_t offset) {
        gl.EnableVertexAttribArray(location);
        gl.VertexAttribPointer(location, size, type, normalized ? GL_TRUE : GL_FALSE, GLsizei(sizeof(Vertex)),
                               reinterpret_cast<const void*>(offset));
    };
    attribute(0, 3, GL_FLOAT, false, offsetof(Vertex, position));
    attribute(1, 3, GL_FLOAT, false, offsetof(Vertex, normal));
    attribute(2, 2, GL_FLOAT, false, offsetof(Vertex, st));
    attribute(3, 2, GL_FLOAT, false, offsetof(Vertex, lightmapSt));
    attribute(4, 4, GL_UNSIGNED_BYTE, true, offsetof(Vertex, color));
    attribute(5, 1, GL_FLOAT, false, offsetof(Vertex, lightmapLayer));
    attribute(6, 3, GL_FLOAT, false, offsetof(Vertex, heat));
}

Renderer::Renderer(const GlApi& gl, const ShaderSources& sources) : gl_(gl) {
    setShaderSources(sources);
}

Renderer::~Renderer() {
    releaseScene();
    if (programs_) deletePrograms(gl_, programs_->all());
    if (rampTexture_ != 0) gl_.DeleteTextures(1, &rampTexture_);
    if (frameCopy_ != 0) gl_.DeleteTextures(1, &frameCopy_);
    if (emptyVertexArray_ != 0) gl_.DeleteVertexArrays(1, &emptyVertexArray_);
}

void Renderer::setShaderSources(const ShaderSources& sources) {
    auto programs = std::make_unique<Programs>();
    try {
        programs->smooth = linkProgram(gl_, sources, kSmoothProgram);
        programs->flat = linkProgram(gl_, sources, kFlatProgram);
        programs->stage = linkProgram(gl_, sources, kStageProgram);
        programs->ramp = linkProgram(gl_, sources, kRampProgram);
    } catch (...) {
        deletePrograms(gl_, programs->all());
        throw;
    }
    if (programs_) deletePrograms(gl_, programs_->all());
    programs_ = std::move(programs);
    for (GLuint program : programs_->all()) {
        gl_.UseProgram(program);
        const UniformWriter uniforms{gl_, program};
        uniforms.set("uDiffuseMap", kDiffuseUnit);
        uniforms.set("uLightmaps", kLightmapUnit);
        uniforms.set("uRamp", kRampUnit);
    }
    gl_.UseProgram(0);
    checkGlError(gl_, "building the shader programs");
}

void Renderer::releaseScene() {
    if (!scene_) return;
    gl_.DeleteVertexArrays(1, &scene_->vertexArray);
    gl_.DeleteBuffers(1, &scene_->vertexBuffer);
    gl_.DeleteBuffers(1, &scene_->indexBuffer);
    gl_.DeleteTextures(1, &scene_->whiteTexture);
    gl_.DeleteTextures(1, &scene_->lightmapArray);
    if (!scene_->textures.empty())
        gl_.DeleteTextures(GLsizei(scene_->textures.size()), scene_->textures.data());
    gl_.DeleteVertexArrays(1, &scene_->skyVertexArray);
    gl_.DeleteBuffers(1, &scene_->skyVertexBuffer);
    gl_.DeleteBuffers(1, &scene_->skyIndexBuffer);
    scene_.reset();
}

void Renderer::upload(const Scene& scene) {
    releaseScene();
    scene_ = std::make_unique<GpuScene>();
    GpuScene& gpu = *scene_;
    gpu.batches = scene.batches;
    gpu.vertexCount = scene.vertices.size();

    gl_.GenVertexArrays(1, &gpu.vertexArray);
    gl_.BindVertexArray(gpu.vertexArray);
    gl_.GenBuffers(1, &gpu.vertexBuffer);
    gl_.BindBuffer(GL_ARRAY_BUFFER, gpu.vertexBuffer);
    gl_.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(scene.vertices.size() * sizeof(Vertex)), scene.vertices.data(),
                   GL_STATIC_DRAW);
    gl_.GenBuffers(1, &gpu.indexBuffer);
    gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, gpu.indexBuffer);
    gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(scene.indices.size() * sizeof(uint32_t)),
                   scene.indices.data(), GL_STATIC_DRAW);
    bindVertexLayout(gl_);
    gl_.BindVertexArray(0);

    const uint8_t white[4] = {255, 255, 255, 255};
    gpu.whiteTexture = makeTexture2D(gl_, 1, 1, white, false);
    for (const TextureImage& image : scene.textures)
        gpu.textures.push_back(
            makeTexture2D(gl_, image.width, image.height, image.rgba.data(), true, image.clamp));
    uploadEngineData(scene);

    // All lightmap pages in one array texture; an empty scene still gets one white layer to sample.
    gl_.GenTextures(1, &gpu.lightmapArray);
    gl_.BindTexture(GL_TEXTURE_2D_ARRAY, gpu.lightmapArray);
    gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    const size_t pageBytes = size_t(scene.lightmapSize) * size_t(scene.lightmapSize) * 3;
    if (scene.lightmapPageCount > 0 &&
        scene.lightmapPages.size() >= pageBytes * size_t(scene.lightmapPageCount)) {
        gl_.TexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGB8, scene.lightmapSize, scene.lightmapSize,
                       scene.lightmapPageCount, 0, GL_RGB, GL_UNSIGNED_BYTE, scene.lightmapPages.data());
    } else {
        gl_.TexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGB8, 1, 1, 1, 0, GL_RGB, GL_UNSIGNED_BYTE, white);
    }
    gl_.TexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl_.TexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl_.TexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl_.TexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    checkGlError(gl_, "uploading the scene");
}

void Renderer::updateVertices(const Scene& scene) {
    if (!scene_ || scene.vertices.size() != scene_->vertexCount)
        throw std::logic_error("updateVertices: no scene uploaded or the vertex count changed");
    gl_.BindBuffer(GL_ARRAY_BUFFER, scene_->vertexBuffer);
    gl_.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(scene.vertices.size() * sizeof(Vertex)), scene.vertices.data(),
                   GL_STATIC_DRAW);
    checkGlError(gl_, "updating the vertices");
}

void Renderer::render(const Camera& camera, const RenderSettings& settings, int width, int height) const {
    gl_.Viewport(0, 0, width, height);
    gl_.ClearColor(settings.clearColor.r, settings.clearColor.g, settings.clearColor.b, 1.0f);
    gl_.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (!scene_ || height <= 0 || width <= 0) return;

    const bool flat = settings.mode == ViewMode::Flat;
    const GLuint program = flat ? programs_->flat : programs_->smooth;
    const UniformWriter uniforms{gl_, program};
    gl_.UseProgram(program);

    int mode = ModeEngine, shading = ShadingNone;
    switch (settings.mode) {
    case ViewMode::Engine:
        mode = ModeEngine;
        break;
    case ViewMode::Lightmap:
        mode = ModeBaked;
        break;
    case ViewMode::Texture:
        mode = ModeTexture;
        break;
    case ViewMode::Flat:
        mode = ModeDynamic;
        break;
    case ViewMode::Gouraud:
        mode = ModeDynamic, shading = ShadingGouraud;
        break;
    case ViewMode::Phong:
        mode = ModeDynamic, shading = ShadingPhong;
        break;
    case ViewMode::Diff:
        mode = ModeHeat;
        break;
    }
    const float aspect = float(width) / float(height);
    uniforms.set("uViewProjection", camera.projection(aspect) * camera.view());
    uniforms.set("uEye", camera.position);
    uniforms.set("uMode", mode);
    uniforms.set("uShading", shading);
    uniforms.set("uFollowEye", 0);

    setLightingUniforms(uniforms, settings, camera);
    uniforms.set("uAmbient", settings.ambient);
    uniforms.set("uFogEnabled", settings.fog.enabled ? 1 : 0);
    uniforms.set("uFogColor", settings.fog.color);
    uniforms.set("uFogDistance", glm::vec2(settings.fog.nearDistance, settings.fog.farDistance));
    uniforms.set("uFogScale", glm::vec2(settings.fog.nearScale, settings.fog.farScale));
    uniforms.set("uSolidColor", settings.wireColor);

    gl_.Enable(GL_DEPTH_TEST);
    gl_.DepthFunc(GL_LEQUAL);
    gl_.Disable(GL_CULL_FACE); // map surfaces come in both windings and two-sided shaders
    gl_.ActiveTexture(GL_TEXTURE0 + kLightmapUnit);
    gl_.BindTexture(GL_TEXTURE_2D_ARRAY, scene_->lightmapArray);
    gl_.BindVertexArray(scene_->vertexArray);

    // Mode engine draws the batches that have a material through their shader stages (renderEngine).
    const bool engine = settings.mode == ViewMode::Engine;
    const auto drawBatches = [&](bool useTextures) {
        for (const Batch& batch : scene_->batches) {
            if (batch.indexCount == 0 || (engine && useTextures && batch.material >= 0)) continue;
            if (useTextures) {
                const bool hasTexture = batch.texture >= 0 && size_t(batch.texture) < scene_->textures.size();
                gl_.ActiveTexture(GL_TEXTURE0 + kDiffuseUnit);
                gl_.BindTexture(GL_TEXTURE_2D,
                                hasTexture ? scene_->textures[size_t(batch.texture)] : scene_->whiteTexture);
                uniforms.set("uObjectColor", batch.color);
                uniforms.set("uAlphaTest", batch.alphaTest ? 1 : 0);
            }
            gl_.DrawElements(GL_TRIANGLES, GLsizei(batch.indexCount), GL_UNSIGNED_INT,
                             reinterpret_cast<const void*>(size_t(batch.firstIndex) * sizeof(uint32_t)));
        }
    };

    if (settings.wireframe) {
        // Push the faces back a little so the edges drawn next win the depth test.
        gl_.Enable(GL_POLYGON_OFFSET_FILL);
        gl_.PolygonOffset(1.0f, 1.0f);
    }
    drawBatches(true);
    if (engine) {
        renderEngine(camera, settings, camera.projection(aspect) * camera.view());
        gl_.UseProgram(program);
        gl_.BindVertexArray(scene_->vertexArray);
    }
    if (settings.wireframe) {
        gl_.Disable(GL_POLYGON_OFFSET_FILL);
        const GLuint wireProgram = programs_->smooth;
        gl_.UseProgram(wireProgram);
        const UniformWriter wireUniforms{gl_, wireProgram};
        if (flat) {
            // The flat program had the frame's uniforms; give the wire program the ones it reads.
            wireUniforms.set("uViewProjection", camera.projection(aspect) * camera.view());
            wireUniforms.set("uEye", camera.position);
            wireUniforms.set("uFogEnabled", settings.fog.enabled ? 1 : 0);
            wireUniforms.set("uFogColor", settings.fog.color);
            wireUniforms.set("uFogDistance", glm::vec2(settings.fog.nearDistance, settings.fog.farDistance));
            wireUniforms.set("uFogScale", glm::vec2(settings.fog.nearScale, settings.fog.farScale));
            wireUniforms.set("uSolidColor", settings.wireColor);
        }
        wireUniforms.set("uMode", int(ModeSolid));
        wireUniforms.set("uShading", int(ShadingNone));
        wireUniforms.set("uAlphaTest", 0);
        gl_.PolygonMode(GL_FRONT_AND_BACK, GL_LINE);
        drawBatches(false);
        gl_.PolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    }
    gl_.BindVertexArray(0);
    gl_.UseProgram(0);
    applyDisplayRamp(settings, width, height);
    checkGlError(gl_, "rendering");
}

Framebuffer::Framebuffer(const GlApi& gl, int width, int height) : gl_(gl), width_(width), height_(height) {
    gl_.GenFramebuffers(1, &framebuffer_);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
    gl_.GenRenderbuffers(1, &colorBuffer_);
    gl_.BindRenderbuffer(GL_RENDERBUFFER, colorBuffer_);
    gl_.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colorBuffer_);
    gl_.GenRenderbuffers(1, &depthBuffer_);
    gl_.BindRenderbuffer(GL_RENDERBUFFER, depthBuffer_);
    gl_.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depthBuffer_);
    const GLenum status = gl_.CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
        gl_.BindFramebuffer(GL_FRAMEBUFFER, 0);
        gl_.DeleteFramebuffers(1, &framebuffer_);
        gl_.DeleteRenderbuffers(1, &colorBuffer_);
        gl_.DeleteRenderbuffers(1, &depthBuffer_);
        throw std::runtime_error("off-screen framebuffer " + std::to_string(width) + "x" +
                                 std::to_string(height) + " is incomplete");
    }
    checkGlError(gl_, "creating the off-screen framebuffer");
}

Framebuffer::~Framebuffer() {
    gl_.BindFramebuffer(GL_FRAMEBUFFER, 0);
    gl_.DeleteFramebuffers(1, &framebuffer_);
    gl_.DeleteRenderbuffers(1, &colorBuffer_);
    gl_.DeleteRenderbuffers(1, &depthBuffer_);
}

void Framebuffer::bind() const {
    gl_.BindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
}

std::vector<uint8_t> Framebuffer::readPixels() const {
    bind();
    return readFramebufferPixels(gl_, width_, height_);
}

std::vector<uint8_t> readFramebufferPixels(const GlApi& gl, int width, int height) {
    const size_t rowBytes = size_t(width) * 4;
    std::vector<uint8_t> bottomUp(rowBytes * size_t(height));
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, bottomUp.data());
    checkGlError(gl, "reading the framebuffer");
    std::vector<uint8_t> topDown(bottomUp.size());
    for (int row = 0; row < height; ++row)
        std::copy_n(bottomUp.begin() + std::ptrdiff_t(size_t(height - 1 - row) * rowBytes), rowBytes,
                    topDown.begin() + std::ptrdiff_t(size_t(row) * rowBytes));
    return topDown;
}

} // namespace q3view
