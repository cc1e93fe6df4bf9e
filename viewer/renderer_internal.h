// Renderer internals shared by renderer.cpp (programs, upload, the single-pass modes) and
// renderer_engine.cpp (mode engine: shader stages, sky, fog, the display ramp).
#pragma once

#include <vector>

#include <glm/gtc/type_ptr.hpp>

#include "gl_api.h"
#include "mesh.h"
#include "renderer.h"

namespace q3view {

constexpr int kDiffuseUnit = 0;
constexpr int kLightmapUnit = 1;
constexpr int kRampUnit = 2;

// Uniform setters by name; a name the compiler optimised away has location -1, which GL ignores.
struct UniformWriter {
    const GlApi& gl;
    GLuint program;
    GLint at(const char* name) const { return gl.GetUniformLocation(program, name); }
    void set(const char* name, int value) const { gl.Uniform1i(at(name), value); }
    void set(const char* name, float value) const { gl.Uniform1f(at(name), value); }
    void set(const char* name, const glm::vec2& value) const { gl.Uniform2f(at(name), value.x, value.y); }
    void set(const char* name, const glm::vec3& value) const {
        gl.Uniform3f(at(name), value.x, value.y, value.z);
    }
    void set(const char* name, const glm::vec4& value) const {
        gl.Uniform4f(at(name), value.x, value.y, value.z, value.w);
    }
    void set(const char* name, const glm::mat4& value) const {
        gl.UniformMatrix4fv(at(name), 1, GL_FALSE, glm::value_ptr(value));
    }
    void set(const char* name, const std::vector<glm::vec3>& values) const {
        if (!values.empty()) gl.Uniform3fv(at(name), GLsizei(values.size()), glm::value_ptr(values.front()));
    }
    void set(const char* name, const std::vector<glm::vec2>& values) const {
        if (!values.empty()) gl.Uniform2fv(at(name), GLsizei(values.size()), glm::value_ptr(values.front()));
    }
    void set(const char* name, const std::vector<int>& values) const {
        if (!values.empty()) gl.Uniform1iv(at(name), GLsizei(values.size()), values.data());
    }
};

struct Renderer::Programs {
    GLuint smooth = 0; // engine (no material), lightmap, texture, Gouraud, Phong, diff, wireframe
    GLuint flat = 0;   // flat shading (with the geometry shader)
    GLuint stage = 0;  // engine: one shader stage
    GLuint ramp = 0;   // the display's gamma / overbright ramp over the finished frame
    ProgramSet all() const { return {smooth, flat, stage, ramp}; }
};

struct Renderer::GpuScene {
    GLuint vertexArray = 0, vertexBuffer = 0, indexBuffer = 0;
    GLuint whiteTexture = 0, lightmapArray = 0;
    std::vector<GLuint> textures;
    std::vector<Batch> batches;
    std::vector<size_t> engineOrder; // batch indices in the engine's sort order
    std::vector<SceneShader> materials;
    std::vector<FogVolume> fogs;
    int skyMaterial = -1;
    GLuint skyVertexArray = 0, skyVertexBuffer = 0, skyIndexBuffer = 0;
    SkyGeometry sky; // index ranges (the vertices are on the GPU)
    std::pair<glm::vec3, glm::vec3> bounds{glm::vec3(0.0f), glm::vec3(0.0f)}; // of the world, map units
    size_t vertexCount = 0;
};

// Binds the vertex layout of q3view::Vertex to the bound array buffer (attribute locations 0..6).
void bindVertexLayout(const GlApi& gl);

} // namespace q3view
