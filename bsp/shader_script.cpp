#include "bsp/shader_script.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>

#include "bsp/error.h"
#include "bsp/filesystem.h"

namespace bsp {

namespace {

std::string toLower(std::string_view text) {
    std::string out(text);
    for (char& c : out)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

bool equalsIgnoreCase(std::string_view a, std::string_view b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
               return std::tolower(static_cast<unsigned char>(x)) ==
                      std::tolower(static_cast<unsigned char>(y));
           });
}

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

bool isNumber(std::string_view text) {
    const char* begin = text.data();
    const char* end = begin + text.size();
    if (begin != end && *begin == '+') ++begin;
    float value;
    const auto result = std::from_chars(begin, end, value);
    return result.ec == std::errc() && result.ptr == end && std::isfinite(value);
}

// float → int as atoi would read the same text, saturating instead of the undefined conversion of a
// value beyond the int range (q3map_sunExt … 1e30).
int toInt(float value) {
    if (!(value > -2147483648.0f)) return std::numeric_limits<int>::min();
    if (!(value < 2147483648.0f)) return std::numeric_limits<int>::max();
    return int(value);
}

struct Token {
    enum class Kind { End, Word, OpenBrace, CloseBrace } kind = Kind::End;
    std::string_view text;
    int line = 0;
};

// Shader-script tokens: words, "quoted strings", braces (split out even when glued to a word), and
// // or /* */ comments (at the start of a token) skipped.
class ShaderLexer {
  public:
    explicit ShaderLexer(std::string_view text) : text_(text) { advance(); }

    const Token& peek() const { return next_; }
    Token take() {
        Token token = next_;
        advance();
        return token;
    }
    // Comment that was never closed: reported once by the caller.
    int unterminatedCommentLine() const { return unterminatedCommentLine_; }

  private:
    static bool isSpace(char c) {
        return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v' || c == '\0';
    }

    void advance() {
        skipSpaceAndComments();
        next_ = Token{};
        next_.line = line_;
        if (pos_ >= text_.size()) return;
        const char c = text_[pos_];
        if (c == '{' || c == '}') {
            next_.kind = c == '{' ? Token::Kind::OpenBrace : Token::Kind::CloseBrace;
            next_.text = text_.substr(pos_++, 1);
            return;
        }
        next_.kind = Token::Kind::Word;
        if (c == '"') {
            // The engine ends a quoted token at the closing quote or the end of the line.
            const size_t start = ++pos_;
            while (pos_ < text_.size() && text_[pos_] != '"' && text_[pos_] != '\n')
                ++pos_;
            next_.text = text_.substr(start, pos_ - start);
            if (pos_ < text_.size() && text_[pos_] == '"') ++pos_;
            return;
        }
        const size_t start = pos_;
        // As in the engine, "//" only starts a comment at the start of a token.
        while (pos_ < text_.size() && !isSpace(text_[pos_]) && text_[pos_] != '{' && text_[pos_] != '}')
            ++pos_;
        next_.text = text_.substr(start, pos_ - start);
    }

    bool startsComment(size_t at) const {
        return at + 1 < text_.size() && text_[at] == '/' && (text_[at + 1] == '/' || text_[at + 1] == '*');
    }

    void skipSpaceAndComments() {
        while (pos_ < text_.size()) {
            const char c = text_[pos_];
            if (c == '\n') {
                ++line_;
                ++pos_;
            } else if (isSpace(c)) {
                ++pos_;
            } else if (startsComment(pos_) && text_[pos_ + 1] == '/') {
                const size_t eol = text_.find('\n', pos_);
                pos_ = eol == std::string_view::npos ? text_.size() : eol;
            } else if (startsComment(pos_)) {
                const int startLine = line_;
                const size_t close = text_.find("*/", pos_ + 2);
                const size_t stop = close == std::string_view::npos ? text_.size() : close + 2;
                line_ += int(std::count(text_.begin() + pos_, text_.begin() + stop, '\n'));
                pos_ = stop;
                if (close == std::string_view::npos) unterminatedCommentLine_ = startLine;
            } else {
                break;
            }
        }
    }

    std::string_view text_;
    size_t pos_ = 0;
    int line_ = 1;
    int unterminatedCommentLine_ = 0;
    Token next_;
};

// A directive is its keyword and the words after it on the same line (q3map2 ignores the rest of a
// line after a directive's arguments, so "q3map_nonplanar q3map_shadeangle 179" sets no shade angle).
ShaderDirective parseDirective(ShaderLexer& lexer) {
    const Token keyword = lexer.take();
    ShaderDirective directive;
    directive.keyword = toLower(keyword.text);
    directive.line = keyword.line;
    while (lexer.peek().kind == Token::Kind::Word && lexer.peek().line == keyword.line)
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
            if (extended && d.args.size() >= 7 && isNumber(d.args[6])) sun.deviance = number(d, 6);
            if (extended && d.args.size() >= 8 && isNumber(d.args[7]))
                sun.samples = std::max(1, toInt(number(d, 7)));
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
        errors_.push_back(
            {shader_.sourceFile, d.line,
             cutForMessage(d.keyword) + " needs " + std::to_string(count) + " argument(s) in shader " +
                 cutForMessage(shader_.name)});
        return false;
    }

    // atof semantics, as q3map2: a word where a number belongs reads as 0 (real scripts have such lines,
    // e.g. "q3map_surfacelight textures/…" followed by the intended value on the next line).
    static float number(const ShaderDirective& d, size_t index) { return toFloat(d.args[index]); }

    ShaderDef& shader_;
    std::vector<ShaderParseError>& errors_;
};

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
    ShaderLexer lexer(text);
    auto error = [&](int line, std::string message) {
        errors_.push_back({sourceFile, line, std::move(message)});
    };
    // Skips a { ... } block with nesting; the opening brace has been taken. Used to resynchronise.
    auto skipBlock = [&]() {
        int depth = 1;
        while (depth > 0 && lexer.peek().kind != Token::Kind::End) {
            const Token t = lexer.take();
            if (t.kind == Token::Kind::OpenBrace) ++depth;
            if (t.kind == Token::Kind::CloseBrace) --depth;
        }
    };

    while (lexer.peek().kind != Token::Kind::End) {
        const Token nameToken = lexer.take();
        if (nameToken.kind == Token::Kind::OpenBrace) {
            error(nameToken.line, "'{' without a shader name");
            skipBlock();
            continue;
        }
        if (nameToken.kind == Token::Kind::CloseBrace) {
            error(nameToken.line, "unmatched '}'");
            continue;
        }
        if (lexer.peek().kind != Token::Kind::OpenBrace) {
            // Most likely the body's '{' is missing: skip to the '}' that closes it.
            error(nameToken.line, "shader \"" + cutForMessage(nameToken.text) + "\" is not followed by '{'");
            while (lexer.peek().kind != Token::Kind::End) {
                const Token t = lexer.take();
                if (t.kind == Token::Kind::CloseBrace) break;
                if (t.kind == Token::Kind::OpenBrace) skipBlock();
            }
            continue;
        }
        lexer.take();

        ShaderDef shader;
        shader.name = toLower(nameToken.text);
        std::replace(shader.name.begin(), shader.name.end(), '\\', '/');
        shader.sourceFile = sourceFile;
        shader.line = nameToken.line;
        bool closed = false;
        while (lexer.peek().kind != Token::Kind::End) {
            if (lexer.peek().kind == Token::Kind::CloseBrace) {
                lexer.take();
                closed = true;
                break;
            }
            if (lexer.peek().kind == Token::Kind::OpenBrace) {
                const Token open = lexer.take();
                ShaderStage& stage = shader.stages.emplace_back();
                bool stageClosed = false;
                while (lexer.peek().kind != Token::Kind::End) {
                    if (lexer.peek().kind == Token::Kind::CloseBrace) {
                        lexer.take();
                        stageClosed = true;
                        break;
                    }
                    if (lexer.peek().kind == Token::Kind::OpenBrace) {
                        error(lexer.take().line, "nested '{' inside a stage of shader " + cutForMessage(shader.name));
                        skipBlock();
                        continue;
                    }
                    stage.directives.push_back(parseDirective(lexer));
                    applyStageDirective(stage, stage.directives.back());
                }
                if (!stageClosed) error(open.line, "unterminated stage in shader " + cutForMessage(shader.name));
                continue;
            }
            shader.directives.push_back(parseDirective(lexer));
        }
        if (!closed) error(shader.line, "unterminated shader " + cutForMessage(shader.name) + " (missing '}')");

        TypedFieldFiller filler(shader, errors_);
        for (const ShaderDirective& d : shader.directives)
            filler.apply(d);
        shaders_.try_emplace(shaderKey(shader.name), std::move(shader)); // the first definition wins
    }
    if (lexer.unterminatedCommentLine() > 0)
        error(lexer.unterminatedCommentLine(), "unterminated /* comment");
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
