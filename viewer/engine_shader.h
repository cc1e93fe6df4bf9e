// The engine's reading of a shader script: bsp::ShaderDef keeps every directive as written; this turns the
// ones the renderer draws (stage maps, blendFunc, rgbGen, alphaGen, alphaFunc, tcGen, tcMod, animMap,
// depthWrite, cull, sort, skyParms, fogParms) into plain data, with the engine's defaults and its implicit
// shaders for surfaces that have no script. What is not interpreted is listed in docs/viewer.md.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace bsp {
struct ShaderDef;
}

namespace q3view {

enum class WaveFunc { Sin, Triangle, Square, Sawtooth, InverseSawtooth, Noise };

struct WaveForm {
    WaveFunc func = WaveFunc::Sin;
    float base = 0.0f, amplitude = 0.0f, phase = 0.0f, frequency = 0.0f; // frequency: cycles per second
};

// The engine's 1024-entry function tables, looked up the way it does: table[int((phase + t·freq)·1024) &
// 1023].
float waveTable(WaveFunc func, double cycles);
// base + amplitude · table(phase + seconds · frequency). Noise is a smooth deterministic stand-in.
float evaluateWave(const WaveForm& wave, double seconds);

// GL blend factors, as blendFunc names them.
enum class BlendFactor {
    Zero,
    One,
    SrcColor,
    OneMinusSrcColor,
    DstColor,
    OneMinusDstColor,
    SrcAlpha,
    OneMinusSrcAlpha,
    DstAlpha,
    OneMinusDstAlpha,
    SrcAlphaSaturate
};

enum class ColorGen { Identity, IdentityLighting, Vertex, ExactVertex, OneMinusVertex, Wave, Constant };
enum class AlphaGen { Identity, Vertex, OneMinusVertex, Wave, Constant };
enum class TexCoordGen { Base, Lightmap, Environment, Vector };
enum class AlphaTest { None, Gt0, Lt128, Ge128 };
enum class CullMode { Front, Back, None }; // the engine's names: Front culls the back faces

enum class TexModKind { Scroll, Scale, Turb, Rotate, Stretch, Transform };
struct TexMod {
    TexModKind kind = TexModKind::Scale;
    std::array<float, 6> values{}; // scroll s t; scale s t; rotate deg/s; transform m00 m01 m10 m11 t0 t1
    WaveForm wave;                 // turb (base unused), stretch
};

// An image a stage reads: a texture path, the lightmap, or white.
struct StageImage {
    enum class Kind { Texture, Lightmap, White } kind = Kind::Texture;
    std::string name;
    bool clamp = false; // clampMap
};

struct EngineStage {
    std::vector<StageImage> frames; // one image, or the animMap frames
    float animFrequency = 0.0f;     // animMap frames per second
    bool blend = false;             // blending on (a blendFunc other than GL_ONE GL_ZERO)
    BlendFactor source = BlendFactor::One, destination = BlendFactor::Zero;
    bool depthWrite = true;
    bool depthEqual = false; // depthFunc equal
    AlphaTest alphaTest = AlphaTest::None;
    ColorGen rgbGen = ColorGen::IdentityLighting;
    glm::vec3 constantColor{1.0f};
    WaveForm rgbWave;
    AlphaGen alphaGen = AlphaGen::Identity;
    float constantAlpha = 1.0f;
    WaveForm alphaWave;
    TexCoordGen tcGen = TexCoordGen::Base;
    std::array<glm::vec3, 2> tcVectors{}; // tcGen vector
    std::vector<TexMod> texMods;          // in order
    bool usesLightmap() const;
};

// Sort keys as the engine numbers them (a shader's `sort` may give any number).
namespace sort {
constexpr float kPortal = 1, kEnvironment = 2, kOpaque = 3, kDecal = 4, kSeeThrough = 5, kBanner = 6,
                kFog = 7, kUnderwater = 8, kBlend0 = 9, kBlend1 = 10, kNearest = 16;
}

struct SkyParms {
    std::string farBox; // "env/x": images env/x_rt, _bk, _lf, _ft, _up, _dn; empty for "-"
    float cloudHeight = 512.0f;
};

struct FogParms {
    glm::vec3 color{0.0f};
    float depthForOpaque = 1.0f; // map units at which the fog is opaque
};

struct EngineShader {
    std::string name;
    std::vector<EngineStage> stages;
    float sort = sort::kOpaque;
    CullMode cull = CullMode::Front;
    bool polygonOffset = false;
    bool isSky = false;
    SkyParms sky;
    bool isFog = false;
    FogParms fog;
    bool fromScript = false;   // false: the engine's implicit shader for an image of that name
    std::string fallbackImage; // the shader's qer_editorimage (a sky's flat colour comes from it)
};

// What a surface's light comes from; the engine builds its implicit shader from it.
enum class SurfaceLighting { Lightmap, Vertex, None };

// The engine's shader for a surface: the script's when there is one (its $lightmap stages read white when the
// surface has no lightmap), else the implicit one: lightmap then the image with blendFunc filter, the image
// with rgbGen exactVertex for vertex light, the image with rgbGen vertex otherwise.
EngineShader interpretShader(const bsp::ShaderDef* script, const std::string& name, SurfaceLighting lighting);

// blendFunc arguments ("add", "filter", "blend", or two GL_ names); false for what it does not know.
bool parseBlendFunc(const std::vector<std::string>& args, BlendFactor& source, BlendFactor& destination);

// The texture-coordinate transform of the tcMods at `seconds`, for the affine ones: st' = M·(s, t, 1). Turb
// is not affine: it is returned separately per position of the list (see the renderer).
struct TexModStep {
    bool turbulent = false;
    glm::vec3 row0{1, 0, 0}, row1{0, 1, 0}; // affine: s' = row0·(s,t,1), t' = row1·(s,t,1)
    float amplitude = 0.0f, cycles = 0.0f;  // turb: amplitude, phase + seconds·frequency
};
std::vector<TexModStep> texModSteps(const std::vector<TexMod>& texMods, double seconds);

// rgbGen/alphaGen values that do not depend on the vertex (identity, identityLighting, wave, const) at
// `seconds`, with identityLight = 1 / 2^overbrightBits; the vertex-dependent ones return white.
glm::vec3 stageConstantColor(const EngineStage& stage, double seconds, float identityLight);
float stageConstantAlpha(const EngineStage& stage, double seconds);

} // namespace q3view
