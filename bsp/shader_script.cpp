#include "bsp/shader_script.h"

#include <algorithm>
#include <iterator>
#include <charconv>
#include <cmath>
#include <limits>

#include "bsp/error.h"
#include "bsp/filesystem.h"
#include "bsp/lexer.h"
#include "bsp/text.h"

namespace bsp {

namespace {

// The key shaders are stored and looked up by: lower case, '/' separators, no extension.
std::string shaderKey(std::string_view name) {
    std::string key = toLower(name);
    std::replace(key.begin(), key.end(), '\\', '/');
    const size_t slash = key.rfind('/');
    const size_t dot = key.rfind('.');
    if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) key.erase(dot);
    return key;
}

// Like atof: the leading number of the text, 0 when there is none. "nan", "inf" and values beyond the
// float range read as 0 too: no shader means them, and they would poison every light they reach.
float toFloat(std::string_view text) {
    const char* begin = text.data();
    const char* end = begin + text.size();
    if (begin != end && *begin == '+') ++begin;
    float value = 0.0f;
    const auto result = std::from_chars(begin, end, value);
    return result.ec == std::errc() && std::isfinite(value) ? value : 0.0f;
}

// float → int as atoi would read the same text, saturating instead of the undefined conversion of a
// value beyond the int range (q3map_sunExt … 1e30).
int toInt(float value) {
    if (!(value > -2147483648.0f)) return std::numeric_limits<int>::min();
    if (!(value < 2147483648.0f)) return std::numeric_limits<int>::max();
    return int(value);
}

// The engine's script tokens: braces split from words, quoted strings to the closing quote or the end of
// the line, // and /* */ comments at the start of a token, NUL as whitespace.
constexpr LexerRules kShaderRules{.splitBraces = true,
                                  .quotes = LexerRules::Quotes::ToQuoteOrLineEnd,
                                  .blockComments = true,
                                  .nul = LexerRules::Nul::Space,
                                  .readAhead = true};

bool isWord(const Token& token) {
    return !token.end && !token.isBrace();
}

// The keywords of a stage (the engine's ParseStage): each starts a directive of its own, also on the line
// of another, as the engine and q3map2 read a stage token by token ("{ map $lightmap blendfunc filter }").
bool isStageKeyword(std::string_view word) {
    static constexpr std::string_view kKeywords[] = {
        "map",       "clampmap", "animmap",  "videomap", "alphafunc", "depthfunc", "detail",
        "blendfunc", "rgbgen",   "alphagen", "tcgen",    "texgen",    "tcmod",     "depthwrite"};
    return std::any_of(std::begin(kKeywords), std::end(kKeywords),
                       [&](std::string_view k) { return equalsIgnoreCase(word, k); });
}

// A directive is its keyword and the words after it on the same line (q3map2 ignores the rest of a
// line after a shader's directive, so "q3map_nonplanar q3map_shadeangle 179" sets no shade angle); in a
// stage (`inStage`) a stage keyword on that line starts the next directive.
ShaderDirective parseDirective(Lexer& lexer, bool inStage = false) {
    const Token keyword = lexer.take();
    ShaderDirective directive;
    directive.keyword = toLower(keyword.text);
    directive.line = keyword.line;
    while (isWord(lexer.peek()) && lexer.peek().line == keyword.line &&
           !(inStage && isStageKeyword(lexer.peek().text)))
        directive.args.emplace_back(lexer.take().text);
    return directive;
}

void applyStageDirective(ShaderStage& stage, const ShaderDirective& d) {
    auto mapName = [](const std::string& arg) { return !arg.empty() && arg[0] == '$' ? toLower(arg) : arg; };
    if (stage.map.empty()) {
        if ((d.keyword == "map" || d.keyword == "clampmap") && !d.args.empty())
            stage.map = mapName(d.args[0]);
        if (d.keyword == "animmap" && d.args.size() >= 2)
            stage.map = mapName(d.args[1]); // args[0]: frequency
    }
    if (d.keyword == "blendfunc" && stage.blendFunc.empty()) {
        for (const std::string& arg : d.args)
            stage.blendFunc += (stage.blendFunc.empty() ? "" : " ") + arg;
    }
}

class TypedFieldFiller {
  public:
    TypedFieldFiller(ShaderDef& shader, std::vector<ShaderParseError>& errors)
        : shader_(shader), errors_(errors) {}

    void apply(const ShaderDirective& d) {
        const std::string& k = d.keyword;
        if (k == "surfaceparm") {
            if (need(d, 1)) shader_.surfaceParms.push_back(toLower(d.args[0]));
        } else if (k == "q3map_surfacelight") {
            if (need(d, 1)) shader_.surfaceLight = number(d, 0);
        } else if (k == "q3map_lightrgb") {
            if (need(d, 3)) shader_.lightRGB = glm::vec3(number(d, 0), number(d, 1), number(d, 2));
        } else if (k == "q3map_lightstyle") {
            // q3map2 clamps to 0..255 and takes 255 (no style) as steady.
            if (need(d, 1)) {
                const float v = number(d, 0);
                const int style = std::isfinite(v) ? int(std::clamp(v, 0.0f, 255.0f)) : 0;
                shader_.lightStyle = style == 255 ? 0 : style;
            }
        } else if (k == "q3map_stylemarker") {
            shader_.styleMarker = 1;
        } else if (k == "q3map_stylemarker2") {
            shader_.styleMarker = 2;
        } else if (k == "q3map_lightimage") {
            if (need(d, 1)) shader_.lightImage = d.args[0];
        } else if (k == "qer_editorimage") {
            if (need(d, 1)) shader_.editorImage = d.args[0];
        } else if (k == "q3map_lightsubdivide") {
            if (need(d, 1)) shader_.lightSubdivide = number(d, 0);
        } else if (k == "q3map_sun" || k == "q3map_sunext") {
            const bool extended = k == "q3map_sunext";
            if (!need(d, 6)) return;
            SunParams sun;
            const glm::vec3 color(number(d, 0), number(d, 1), number(d, 2));
            const float largest = std::max({color.r, color.g, color.b});
            sun.color = largest > 0.0f ? color / largest : glm::vec3(1.0f);
            sun.intensity = number(d, 3);
            sun.degrees = number(d, 4);
            sun.elevation = number(d, 5);
            // q3map_sunExt's deviance and sample count are optional, as in q3map2.
            float ignored;
            if (extended && d.args.size() >= 7 && parseWholeNumber(d.args[6], ignored))
                sun.deviance = number(d, 6);
            if (extended && d.args.size() >= 8 && parseWholeNumber(d.args[7], ignored))
                sun.samples = std::max(1, toInt(number(d, 7)));
            sun.style = shader_.lightStyle;
            shader_.suns.push_back(sun);
        } else if (k == "q3map_skylight") {
            if (need(d, 2)) shader_.skyLight = SkyLightParams{number(d, 0), toInt(number(d, 1))};
        } else if (k == "q3map_backsplash") {
            if (need(d, 2)) {
                shader_.backsplashFraction = number(d, 0) / 100.0f;
                shader_.backsplashDistance = number(d, 1);
            }
        } else if (k == "q3map_bouncescale") {
            if (need(d, 1)) shader_.bounceScale = number(d, 0);
        } else if (k == "q3map_lightmapsamplesize") {
            if (need(d, 1)) shader_.lightmapSampleSize = toInt(number(d, 0)); // atoi, as q3map2
        } else if (k == "q3map_shadeangle") {
            if (need(d, 1)) shader_.shadeAngle = number(d, 0);
        } else if (k == "q3map_vertexscale") {
            if (need(d, 1)) shader_.vertexScale = number(d, 0);
        } else if (k == "q3map_lightmapbrightness") {
            if (need(d, 1)) shader_.lightmapBrightness = number(d, 0);
        } else if (k == "q3map_novertexshadows") {
            shader_.noVertexShadows = true;
        } else if (k == "q3map_novertexlight") {
            shader_.noVertexLight = true;
        } else if (k == "cull") {
            // As q3map2 reads it: any of these makes the surface lit from both sides.
            if (need(d, 1)) {
                const std::string mode = toLower(d.args[0]);
                if (mode == "none" || mode == "disable" || mode == "twosided") shader_.twoSided = true;
            }
        } else if (k == "q3map_nodirty") {
            shader_.noDirty = true;
        }
    }

  private:
    bool need(const ShaderDirective& d, size_t count) {
        if (d.args.size() >= count) return true;
        errors_.push_back({shader_.sourceFile, d.line,
                           cutForMessage(d.keyword) + " needs " + std::to_string(count) +
                               " argument(s) in shader " + cutForMessage(shader_.name)});
        return false;
    }

    // atof semantics, as q3map2: a word where a number belongs reads as 0 (real scripts have such lines,
    // e.g. "q3map_surfacelight textures/…" followed by the intended value on the next line).
    static float number(const ShaderDirective& d, size_t index) { return toFloat(d.args[index]); }

    ShaderDef& shader_;
    std::vector<ShaderParseError>& errors_;
};

// Where one script's problems go: the library's list, naming the script.
struct ScriptErrors {
    const std::string& file;
    std::vector<ShaderParseError>& list;
    void add(int line, std::string message) const { list.push_back({file, line, std::move(message)}); }
};

// Skips a { ... } block with nesting; the opening brace has been taken. Used to resynchronise.
void skipBlock(Lexer& lexer) {
    int depth = 1;
    while (depth > 0 && !lexer.peek().end) {
        const Token token = lexer.take();
        if (token.is("{")) ++depth;
        if (token.is("}")) --depth;
    }
}

// Takes a shader's name and the '{' after it. Anything else is reported and skipped: nullopt.
std::optional<Token> takeShaderName(Lexer& lexer, const ScriptErrors& errors) {
    const Token name = lexer.take();
    if (name.is("{")) {
        errors.add(name.line, "'{' without a shader name");
        skipBlock(lexer);
        return std::nullopt;
    }
    if (name.is("}")) {
        errors.add(name.line, "unmatched '}'");
        return std::nullopt;
    }
    if (!lexer.peek().is("{")) {
        // Most likely the body's '{' is missing: skip to the '}' that closes it.
        errors.add(name.line, "shader \"" + cutForMessage(name.text) + "\" is not followed by '{'");
        while (!lexer.peek().end) {
            const Token token = lexer.take();
            if (token.is("}")) break;
            if (token.is("{")) skipBlock(lexer);
        }
        return std::nullopt;
    }
    lexer.take();
    return name;
}

// A stage whose '{' (on `openLine`) has been taken, up to its '}' (taken).
void parseStage(Lexer& lexer, ShaderDef& shader, int openLine, const ScriptErrors& errors) {
    ShaderStage& stage = shader.stages.emplace_back();
    while (!lexer.peek().end) {
        if (lexer.peek().is("}")) {
            lexer.take();
            return;
        }
        if (lexer.peek().is("{")) {
            errors.add(lexer.take().line,
                       "nested '{' inside a stage of shader " + cutForMessage(shader.name));
            skipBlock(lexer);
            continue;
        }
        stage.directives.push_back(parseDirective(lexer, true));
        applyStageDirective(stage, stage.directives.back());
    }
    errors.add(openLine, "unterminated stage in shader " + cutForMessage(shader.name));
}

// A shader body whose '{' has been taken, up to its '}' (taken): directives and stages.
void parseShaderBody(Lexer& lexer, ShaderDef& shader, const ScriptErrors& errors) {
    while (!lexer.peek().end) {
        if (lexer.peek().is("}")) {
            lexer.take();
            return;
        }
        if (lexer.peek().is("{")) {
            const int openLine = lexer.take().line;
            parseStage(lexer, shader, openLine, errors);
            continue;
        }
        shader.directives.push_back(parseDirective(lexer));
    }
    errors.add(shader.line, "unterminated shader " + cutForMessage(shader.name) + " (missing '}')");
}

} // namespace

bool ShaderDef::hasSurfaceParm(std::string_view parm) const {
    return std::any_of(surfaceParms.begin(), surfaceParms.end(),
                       [&](const std::string& p) { return equalsIgnoreCase(p, parm); });
}

bool ShaderDef::hasLightmapStage() const {
    return std::any_of(stages.begin(), stages.end(), [](const ShaderStage& s) { return s.isLightmap(); });
}

std::string ShaderDef::colorImage() const {
    if (!lightImage.empty()) return lightImage;
    if (!editorImage.empty()) return editorImage;
    for (const ShaderStage& stage : stages)
        if (!stage.map.empty() && !stage.isLightmap()) return stage.map;
    return name;
}

const ShaderDirective* ShaderDef::find(std::string_view keyword) const {
    for (const ShaderDirective& d : directives)
        if (equalsIgnoreCase(d.keyword, keyword)) return &d;
    return nullptr;
}

void ShaderLibrary::addScript(std::string_view text, const std::string& sourceFile) {
    Lexer lexer(text, sourceFile, kShaderRules);
    const ScriptErrors errors{sourceFile, errors_};
    while (!lexer.peek().end) {
        const std::optional<Token> nameToken = takeShaderName(lexer, errors);
        if (!nameToken) continue;
        ShaderDef shader;
        shader.name = toLower(nameToken->text);
        std::replace(shader.name.begin(), shader.name.end(), '\\', '/');
        shader.sourceFile = sourceFile;
        shader.line = nameToken->line;
        parseShaderBody(lexer, shader, errors);

        TypedFieldFiller filler(shader, errors_);
        for (const ShaderDirective& d : shader.directives)
            filler.apply(d);
        shaders_.try_emplace(shaderKey(shader.name), std::move(shader)); // the first definition wins
    }
    if (lexer.unterminatedCommentLine() > 0)
        errors.add(lexer.unterminatedCommentLine(), "unterminated /* comment");
}

ShaderLibrary ShaderLibrary::loadAll(const FileSystem& fs) {
    ShaderLibrary library;
    for (const std::string& path : fs.list("scripts", ".shader")) {
        const std::optional<std::vector<uint8_t>> bytes = fs.read(path);
        if (!bytes) continue;
        library.addScript(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()),
                          path);
    }
    return library;
}

const ShaderDef* ShaderLibrary::find(std::string_view name) const {
    const auto it = shaders_.find(shaderKey(name));
    return it == shaders_.end() ? nullptr : &it->second;
}

} // namespace bsp
