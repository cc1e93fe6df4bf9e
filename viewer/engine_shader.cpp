#include "engine_shader.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <optional>

#include "bsp/shader_script.h"

namespace q3view {

namespace {

constexpr int kTableSize = 1024; // FUNCTABLE_SIZE
constexpr size_t kMaxAnimFrames = 8;

std::string lowerCase(std::string text) {
    std::transform(text.begin(), text.end(), text.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return text;
}

// atof of an argument, "(" and ")" glued to numbers stripped (rgbGen const ( 1 0.5 0 )).
float number(const std::string& text) {
    std::string digits;
    for (char c : text)
        if (c != '(' && c != ')') digits += c;
    return float(std::atof(digits.c_str()));
}

// The numeric arguments from `first` on, parentheses dropped.
std::vector<float> numbers(const std::vector<std::string>& args, size_t first) {
    std::vector<float> values;
    for (size_t i = first; i < args.size(); ++i)
        if (args[i] != "(" && args[i] != ")") values.push_back(number(args[i]));
    return values;
}

// The value a lower-case keyword table gives `name` (case-insensitive), else `fallback`.
template <typename Value, size_t N>
Value namedIn(const std::pair<const char*, Value> (&table)[N], const std::string& name, Value fallback) {
    const std::string n = lowerCase(name);
    for (const auto& [text, value] : table)
        if (n == text) return value;
    return fallback;
}

WaveFunc waveFuncNamed(const std::string& name) {
    static const std::pair<const char*, WaveFunc> kNames[] = {{"sin", WaveFunc::Sin},
                                                              {"triangle", WaveFunc::Triangle},
                                                              {"square", WaveFunc::Square},
                                                              {"sawtooth", WaveFunc::Sawtooth},
                                                              {"inversesawtooth", WaveFunc::InverseSawtooth},
                                                              {"noise", WaveFunc::Noise}};
    return namedIn(kNames, name, WaveFunc::Sin);
}

// "FUNC base amplitude phase frequency" starting at args[first].
WaveForm parseWave(const std::vector<std::string>& args, size_t first) {
    WaveForm wave;
    if (first >= args.size()) return wave;
    wave.func = waveFuncNamed(args[first]);
    const std::vector<float> v = numbers(args, first + 1);
    if (v.size() > 0) wave.base = v[0];
    if (v.size() > 1) wave.amplitude = v[1];
    if (v.size() > 2) wave.phase = v[2];
    if (v.size() > 3) wave.frequency = v[3];
    return wave;
}

bool blendFactorNamed(const std::string& name, BlendFactor& factor) {
    static const std::pair<const char*, std::optional<BlendFactor>> kNames[] = {
        {"gl_zero", BlendFactor::Zero},
        {"gl_one", BlendFactor::One},
        {"gl_src_color", BlendFactor::SrcColor},
        {"gl_one_minus_src_color", BlendFactor::OneMinusSrcColor},
        {"gl_dst_color", BlendFactor::DstColor},
        {"gl_one_minus_dst_color", BlendFactor::OneMinusDstColor},
        {"gl_src_alpha", BlendFactor::SrcAlpha},
        {"gl_one_minus_src_alpha", BlendFactor::OneMinusSrcAlpha},
        {"gl_dst_alpha", BlendFactor::DstAlpha},
        {"gl_one_minus_dst_alpha", BlendFactor::OneMinusDstAlpha},
        {"gl_src_alpha_saturate", BlendFactor::SrcAlphaSaturate},
    };
    const std::optional<BlendFactor> found = namedIn(kNames, name, std::optional<BlendFactor>());
    if (found) factor = *found;
    return found.has_value();
}

StageImage imageNamed(const std::string& name, bool clamp, SurfaceLighting lighting) {
    const std::string n = lowerCase(name);
    StageImage image;
    image.clamp = clamp;
    if (n == "$lightmap") {
        // The engine gives a surface without a lightmap the white image here.
        image.kind =
            lighting == SurfaceLighting::Lightmap ? StageImage::Kind::Lightmap : StageImage::Kind::White;
    } else if (n == "$whiteimage" || n == "*white") {
        image.kind = StageImage::Kind::White;
    } else {
        image.name = name;
    }
    return image;
}

TexMod parseTexMod(const std::vector<std::string>& args) {
    TexMod mod;
    if (args.empty()) return mod;
    const std::string kind = lowerCase(args[0]);
    const std::vector<float> v = numbers(args, 1);
    const auto at = [&v](size_t i) { return i < v.size() ? v[i] : 0.0f; };
    if (kind == "scroll") {
        mod.kind = TexModKind::Scroll;
        mod.values = {at(0), at(1)};
    } else if (kind == "scale") {
        mod.kind = TexModKind::Scale;
        mod.values = {at(0), at(1)};
    } else if (kind == "rotate") {
        mod.kind = TexModKind::Rotate;
        mod.values = {at(0)};
    } else if (kind == "turb") {
        mod.kind = TexModKind::Turb;
        mod.wave.base = at(0);
        mod.wave.amplitude = at(1);
        mod.wave.phase = at(2);
        mod.wave.frequency = at(3);
    } else if (kind == "stretch") {
        mod.kind = TexModKind::Stretch;
        mod.wave = parseWave(args, 1);
    } else if (kind == "transform") {
        mod.kind = TexModKind::Transform;
        mod.values = {at(0), at(1), at(2), at(3), at(4), at(5)};
    } else {
        mod.kind = TexModKind::Scale; // entityTranslate and unknown ones: no change
        mod.values = {1.0f, 1.0f};
    }
    return mod;
}

struct StageParse {
    EngineStage stage;
    bool ok = true; // false: a map line without an image name (the engine drops the shader from here)
};

void applyColorGen(EngineStage& stage, const std::vector<std::string>& args, bool& rgbGiven) {
    if (args.empty()) return;
    const std::string kind = lowerCase(args[0]);
    rgbGiven = true;
    if (kind == "wave") {
        stage.rgbGen = ColorGen::Wave;
        stage.rgbWave = parseWave(args, 1);
    } else if (kind == "const") {
        const std::vector<float> v = numbers(args, 1);
        stage.rgbGen = ColorGen::Constant;
        stage.constantColor =
            glm::vec3(v.size() > 0 ? v[0] : 0, v.size() > 1 ? v[1] : 0, v.size() > 2 ? v[2] : 0);
    } else if (kind == "identity" || kind == "entity" || kind == "oneminusentity") {
        stage.rgbGen = ColorGen::Identity; // world surfaces: the world entity is white
    } else if (kind == "identitylighting") {
        stage.rgbGen = ColorGen::IdentityLighting;
    } else if (kind == "vertex" || kind == "lightingdiffuse") {
        stage.rgbGen = ColorGen::Vertex;
    } else if (kind == "exactvertex") {
        stage.rgbGen = ColorGen::ExactVertex;
    } else if (kind == "oneminusvertex") {
        stage.rgbGen = ColorGen::OneMinusVertex;
    } else {
        rgbGiven = false;
    }
}

void applyAlphaGen(EngineStage& stage, const std::vector<std::string>& args) {
    if (args.empty()) return;
    const std::string kind = lowerCase(args[0]);
    if (kind == "wave") {
        stage.alphaGen = AlphaGen::Wave;
        stage.alphaWave = parseWave(args, 1);
    } else if (kind == "const") {
        stage.alphaGen = AlphaGen::Constant;
        stage.constantAlpha = args.size() > 1 ? number(args[1]) : 0.0f;
    } else if (kind == "vertex") {
        stage.alphaGen = AlphaGen::Vertex;
    } else if (kind == "oneminusvertex") {
        stage.alphaGen = AlphaGen::OneMinusVertex;
    } else {
        stage.alphaGen = AlphaGen::Identity; // identity, entity, lightingSpecular, portal: opaque here
    }
}

StageParse parseStage(const bsp::ShaderStage& source, SurfaceLighting lighting) {
    StageParse result;
    EngineStage& stage = result.stage;
    bool rgbGiven = false, depthWriteGiven = false, tcGenGiven = false;
    for (const bsp::ShaderDirective& d : source.directives) {
        const std::string& k = d.keyword;
        if ((k == "map" || k == "clampmap") && stage.frames.empty()) {
            if (d.args.empty()) {
                result.ok = false;
                return result;
            }
            stage.frames.push_back(imageNamed(d.args[0], k == "clampmap", lighting));
        } else if (k == "animmap" && stage.frames.empty()) {
            stage.animFrequency = d.args.empty() ? 0.0f : number(d.args[0]);
            for (size_t i = 1; i < d.args.size() && stage.frames.size() < kMaxAnimFrames; ++i)
                stage.frames.push_back(imageNamed(d.args[i], false, lighting));
        } else if (k == "blendfunc") {
            BlendFactor source = BlendFactor::One, destination = BlendFactor::Zero;
            if (parseBlendFunc(d.args, source, destination)) {
                stage.source = source;
                stage.destination = destination;
                stage.blend = true;
                if (!depthWriteGiven) stage.depthWrite = false;
            }
        } else if (k == "rgbgen") {
            applyColorGen(stage, d.args, rgbGiven);
            if (stage.rgbGen == ColorGen::Vertex && !d.args.empty() && lowerCase(d.args[0]) == "vertex" &&
                stage.alphaGen == AlphaGen::Identity)
                stage.alphaGen = AlphaGen::Vertex; // rgbGen vertex brings the vertex alpha along
        } else if (k == "alphagen") {
            applyAlphaGen(stage, d.args);
        } else if (k == "alphafunc" && !d.args.empty()) {
            const std::string f = lowerCase(d.args[0]);
            stage.alphaTest = f == "gt0"     ? AlphaTest::Gt0
                              : f == "lt128" ? AlphaTest::Lt128
                              : f == "ge128" ? AlphaTest::Ge128
                                             : AlphaTest::None;
        } else if (k == "depthfunc" && !d.args.empty()) {
            stage.depthEqual = lowerCase(d.args[0]) == "equal";
        } else if (k == "depthwrite") {
            stage.depthWrite = true;
            depthWriteGiven = true;
        } else if (k == "tcgen" || k == "texgen") {
            const std::string g = d.args.empty() ? "" : lowerCase(d.args[0]);
            tcGenGiven = true;
            if (g == "environment") {
                stage.tcGen = TexCoordGen::Environment;
            } else if (g == "lightmap") {
                stage.tcGen = TexCoordGen::Lightmap;
            } else if (g == "vector") {
                const std::vector<float> v = numbers(d.args, 1);
                if (v.size() >= 6) {
                    stage.tcGen = TexCoordGen::Vector;
                    stage.tcVectors = {glm::vec3(v[0], v[1], v[2]), glm::vec3(v[3], v[4], v[5])};
                }
            } else {
                stage.tcGen = TexCoordGen::Base;
            }
        } else if (k == "tcmod") {
            stage.texMods.push_back(parseTexMod(d.args));
        }
    }
    // The engine's defaults: identityLighting unless the source factor makes it identity; GL_ONE GL_ZERO
    // means no blending (and writes depth).
    if (!rgbGiven)
        stage.rgbGen =
            !stage.blend || stage.source == BlendFactor::One || stage.source == BlendFactor::SrcAlpha
                ? ColorGen::IdentityLighting
                : ColorGen::Identity;
    if (stage.blend && stage.source == BlendFactor::One && stage.destination == BlendFactor::Zero) {
        stage.blend = false;
        stage.depthWrite = true;
    }
    if (!tcGenGiven && source.isLightmap()) stage.tcGen = TexCoordGen::Lightmap;
    return result;
}

float sortNamed(const std::string& value) {
    static const std::pair<const char*, float> kNames[] = {
        {"portal", sort::kPortal},   {"sky", sort::kEnvironment},       {"opaque", sort::kOpaque},
        {"decal", sort::kDecal},     {"seethrough", sort::kSeeThrough}, {"banner", sort::kBanner},
        {"additive", sort::kBlend1}, {"nearest", sort::kNearest},       {"underwater", sort::kUnderwater}};
    return namedIn(kNames, value, number(value));
}

void applyGlobalDirectives(const bsp::ShaderDef& script, EngineShader& material, float& explicitSort) {
    for (const bsp::ShaderDirective& d : script.directives) {
        const std::string& k = d.keyword;
        if (k == "cull" && !d.args.empty()) {
            const std::string c = lowerCase(d.args[0]);
            material.cull = c == "none" || c == "twosided" || c == "disable"     ? CullMode::None
                            : c == "back" || c == "backside" || c == "backsided" ? CullMode::Back
                                                                                 : CullMode::Front;
        } else if (k == "sort" && !d.args.empty()) {
            explicitSort = sortNamed(d.args[0]);
        } else if (k == "polygonoffset") {
            material.polygonOffset = true;
        } else if (k == "skyparms" && !d.args.empty()) {
            material.isSky = true;
            material.sky.farBox = d.args[0] == "-" ? "" : d.args[0];
            const float height = d.args.size() > 1 ? number(d.args[1]) : 0.0f;
            material.sky.cloudHeight = height != 0.0f ? height : 512.0f;
        } else if (k == "fogparms") {
            const std::vector<float> v = numbers(d.args, 0);
            material.isFog = true;
            if (v.size() >= 3) material.fog.color = glm::vec3(v[0], v[1], v[2]);
            if (v.size() >= 4) material.fog.depthForOpaque = v[3];
        }
    }
}

// The engine's sort when the script gives none: sky, decal (polygonOffset), see-through or blend by the first
// blended stage after a blended first stage, else opaque; stage-less shaders are fog.
float derivedSort(const EngineShader& material) {
    if (material.isSky) return sort::kEnvironment;
    if (material.polygonOffset) return sort::kDecal;
    if (material.stages.empty()) return sort::kFog;
    for (const EngineStage& stage : material.stages)
        if (stage.blend && material.stages.front().blend)
            return stage.depthWrite ? sort::kSeeThrough : sort::kBlend0;
    return sort::kOpaque;
}

EngineShader implicitShader(const std::string& name, SurfaceLighting lighting) {
    EngineShader material;
    material.name = name;
    EngineStage image;
    image.frames.push_back(imageNamed(name, false, lighting));
    if (lighting == SurfaceLighting::Lightmap) {
        EngineStage lightmap;
        lightmap.frames.push_back({StageImage::Kind::Lightmap, "", false});
        lightmap.rgbGen = ColorGen::Identity;
        lightmap.tcGen = TexCoordGen::Lightmap;
        material.stages.push_back(lightmap);
        image.rgbGen = ColorGen::Identity;
        image.blend = true;
        image.source = BlendFactor::DstColor;
        image.destination = BlendFactor::Zero;
        image.depthWrite = true; // the engine's default shader keeps the first stage's depth write
    } else {
        image.rgbGen = lighting == SurfaceLighting::Vertex ? ColorGen::ExactVertex : ColorGen::Vertex;
    }
    material.stages.push_back(image);
    return material;
}

} // namespace

float waveTable(WaveFunc func, double cycles) {
    const int index = int(int64_t(cycles * kTableSize) & (kTableSize - 1));
    switch (func) {
    case WaveFunc::Sin:
        return float(std::sin(double(index) * 2.0 * std::numbers::pi / double(kTableSize - 1)));
    case WaveFunc::Square:
        return index < kTableSize / 2 ? 1.0f : -1.0f;
    case WaveFunc::Sawtooth:
        return float(index) / kTableSize;
    case WaveFunc::InverseSawtooth:
        return 1.0f - float(index) / kTableSize;
    case WaveFunc::Triangle: {
        const int quarter = kTableSize / 4;
        const int within = index % (kTableSize / 2);
        const float rising =
            within < quarter ? float(within) / quarter : 1.0f - float(within - quarter) / quarter;
        return index < kTableSize / 2 ? rising : -rising;
    }
    case WaveFunc::Noise:
        // Not the engine's noise table: a smooth sum of incommensurate sines in −1..1.
        return float(0.5 * std::sin(cycles * 2.0 * std::numbers::pi) + 0.5 * std::sin(cycles * 5.3));
    }
    return 0.0f;
}

float evaluateWave(const WaveForm& wave, double seconds) {
    return wave.base + waveTable(wave.func, wave.phase + seconds * wave.frequency) * wave.amplitude;
}

bool parseBlendFunc(const std::vector<std::string>& args, BlendFactor& source, BlendFactor& destination) {
    if (args.empty()) return false;
    const std::string first = lowerCase(args[0]);
    if (first == "add") {
        source = BlendFactor::One, destination = BlendFactor::One;
        return true;
    }
    if (first == "filter") {
        source = BlendFactor::DstColor, destination = BlendFactor::Zero;
        return true;
    }
    if (first == "blend") {
        source = BlendFactor::SrcAlpha, destination = BlendFactor::OneMinusSrcAlpha;
        return true;
    }
    return args.size() >= 2 && blendFactorNamed(args[0], source) && blendFactorNamed(args[1], destination);
}

bool EngineStage::usesLightmap() const {
    return std::any_of(frames.begin(), frames.end(),
                       [](const StageImage& image) { return image.kind == StageImage::Kind::Lightmap; });
}

EngineShader interpretShader(const bsp::ShaderDef* script, const std::string& name,
                             SurfaceLighting lighting) {
    if (script == nullptr) return implicitShader(name, lighting);
    EngineShader material;
    material.name = name;
    material.fromScript = true;
    material.fallbackImage = script->editorImage;
    float explicitSort = 0.0f;
    applyGlobalDirectives(*script, material, explicitSort);
    for (const bsp::ShaderStage& source : script->stages) {
        StageParse parsed = parseStage(source, lighting);
        if (!parsed.ok) break;                     // the engine keeps the stages before a broken one
        if (parsed.stage.frames.empty()) continue; // a stage with no image is dropped
        material.stages.push_back(std::move(parsed.stage));
    }
    material.sort = explicitSort > 0.0f ? explicitSort : derivedSort(material);
    if (material.isSky) material.sort = sort::kEnvironment;
    return material;
}

std::vector<TexModStep> texModSteps(const std::vector<TexMod>& texMods, double seconds) {
    std::vector<TexModStep> steps;
    for (const TexMod& mod : texMods) {
        TexModStep step;
        switch (mod.kind) {
        case TexModKind::Scroll: {
            // The engine keeps only the fractional part of the offset.
            const double s = mod.values[0] * seconds, t = mod.values[1] * seconds;
            step.row0.z = float(s - std::floor(s));
            step.row1.z = float(t - std::floor(t));
            break;
        }
        case TexModKind::Scale:
            step.row0.x = mod.values[0];
            step.row1.y = mod.values[1];
            break;
        case TexModKind::Rotate: {
            const double degrees = -mod.values[0] * seconds;
            const int64_t index = int64_t(degrees * (kTableSize / 360.0));
            const float sine = waveTable(WaveFunc::Sin, double(index) / kTableSize);
            const float cosine = waveTable(WaveFunc::Sin, double(index + kTableSize / 4) / kTableSize);
            step.row0 = {cosine, -sine, 0.5f - 0.5f * cosine + 0.5f * sine};
            step.row1 = {sine, cosine, 0.5f - 0.5f * sine - 0.5f * cosine};
            break;
        }
        case TexModKind::Stretch: {
            const float value = evaluateWave(mod.wave, seconds);
            const float p = value != 0.0f ? 1.0f / value : 1.0f;
            step.row0 = {p, 0.0f, 0.5f - 0.5f * p};
            step.row1 = {0.0f, p, 0.5f - 0.5f * p};
            break;
        }
        case TexModKind::Transform:
            step.row0 = {mod.values[0], mod.values[2], mod.values[4]};
            step.row1 = {mod.values[1], mod.values[3], mod.values[5]};
            break;
        case TexModKind::Turb:
            step.turbulent = true;
            step.amplitude = mod.wave.amplitude;
            step.cycles = float(mod.wave.phase + seconds * mod.wave.frequency);
            break;
        }
        steps.push_back(step);
    }
    return steps;
}

glm::vec3 stageConstantColor(const EngineStage& stage, double seconds, float identityLight) {
    switch (stage.rgbGen) {
    case ColorGen::Identity:
        return glm::vec3(1.0f);
    case ColorGen::IdentityLighting:
        return glm::vec3(identityLight);
    case ColorGen::Constant:
        return stage.constantColor;
    case ColorGen::Wave: {
        const float scale = stage.rgbWave.func == WaveFunc::Noise ? 1.0f : identityLight;
        return glm::vec3(std::clamp(evaluateWave(stage.rgbWave, seconds) * scale, 0.0f, 1.0f));
    }
    default:
        return glm::vec3(1.0f);
    }
}

float stageConstantAlpha(const EngineStage& stage, double seconds) {
    switch (stage.alphaGen) {
    case AlphaGen::Constant:
        return stage.constantAlpha;
    case AlphaGen::Wave:
        return std::clamp(evaluateWave(stage.alphaWave, seconds), 0.0f, 1.0f);
    default:
        return 1.0f;
    }
}

} // namespace q3view
