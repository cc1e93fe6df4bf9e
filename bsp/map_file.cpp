#include "bsp/map_file.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <glm/geometric.hpp>

#include "bsp/error.h"

namespace bsp {

namespace {

bool isSpace(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

bool startsWithIgnoreCase(std::string_view text, std::string_view prefix) {
    return text.size() >= prefix.size() &&
           std::equal(prefix.begin(), prefix.end(), text.begin(), [](char a, char b) {
               return std::tolower(static_cast<unsigned char>(a)) ==
                      std::tolower(static_cast<unsigned char>(b));
           });
}

bool equalsIgnoreCase(std::string_view a, std::string_view b) {
    return a.size() == b.size() && startsWithIgnoreCase(a, b);
}

std::string formatNumber(double value) {
    std::ostringstream out;
    out << value;
    return out.str();
}

struct Token {
    std::string_view text;
    int line = 0;
    bool quoted = false;
    bool end = false;
    bool is(std::string_view s) const { return !end && !quoted && text == s; }
};

// Whitespace-separated tokens and quoted strings, with // comments; one token of look-ahead.
class MapLexer {
  public:
    MapLexer(std::string_view text, const std::string& name) : text_(text), name_(name) { advance(); }

    const Token& peek() const { return next_; }
    Token take() {
        Token token = next_;
        advance();
        return token;
    }

    [[noreturn]] void fail(int line, const std::string& problem) const {
        throw FormatError(name_, "line " + std::to_string(line) + ": " + problem);
    }

    Token expect(std::string_view what) {
        Token token = take();
        if (!token.is(what))
            fail(token.line, "expected '" + std::string(what) + "', found " + describe(token));
        return token;
    }

    Token expectWord(const char* what) {
        Token token = take();
        if (token.end) fail(token.line, std::string("unexpected end of file, expected ") + what);
        return token;
    }

    double number(const char* what) {
        const Token token = take();
        double value = 0.0;
        if (!token.end && !token.quoted && parseNumber(token.text, value)) return value;
        fail(token.line, std::string("expected a number (") + what + "), found " + describe(token));
    }

    // A number stored as float (patch points): beyond the float range is an error, not infinity.
    float floatNumber(const char* what) {
        const int line = next_.line;
        const double value = number(what);
        if (std::abs(value) > double(std::numeric_limits<float>::max()))
            fail(line, std::string("number out of range (") + what + "): " + formatNumber(value));
        return float(value);
    }

    bool nextIsNumber() const {
        double ignored;
        return !next_.end && !next_.quoted && parseNumber(next_.text, ignored);
    }

    // A token as error messages quote it; long ones are cut so that the message stays one line.
    static std::string describe(const Token& token) {
        if (token.end) return "end of file";
        return quotedForMessage(token.text);
    }

  private:
    // A whole token that is a finite number ("nan", "inf" and overflowing values are not numbers here).
    static bool parseNumber(std::string_view text, double& value) {
        const char* begin = text.data();
        const char* end = text.data() + text.size();
        if (begin != end && *begin == '+') ++begin;
        const auto result = std::from_chars(begin, end, value);
        return result.ec == std::errc() && result.ptr == end && std::isfinite(value);
    }

    void advance() {
        for (;;) {
            while (pos_ < text_.size() && isSpace(text_[pos_])) {
                if (text_[pos_] == '\n') ++line_;
                ++pos_;
            }
            if (pos_ + 1 < text_.size() && text_[pos_] == '/' && text_[pos_ + 1] == '/') {
                const size_t eol = text_.find('\n', pos_);
                pos_ = eol == std::string_view::npos ? text_.size() : eol;
                continue;
            }
            break;
        }
        next_ = Token{};
        next_.line = line_;
        if (pos_ >= text_.size()) {
            next_.end = true;
            return;
        }
        if (text_[pos_] == '"') {
            const size_t start = pos_ + 1;
            const size_t close = text_.find('"', start);
            if (close == std::string_view::npos) fail(line_, "unterminated quoted string");
            next_.text = text_.substr(start, close - start);
            next_.quoted = true;
            line_ += int(std::count(next_.text.begin(), next_.text.end(), '\n'));
            pos_ = close + 1;
            return;
        }
        const size_t start = pos_;
        while (pos_ < text_.size() && !isSpace(text_[pos_]))
            ++pos_;
        next_.text = text_.substr(start, pos_ - start);
    }

    std::string_view text_;
    const std::string& name_;
    size_t pos_ = 0;
    int line_ = 1;
    Token next_;
};

glm::dvec3 parsePoint(MapLexer& lexer, const char* what) {
    lexer.expect("(");
    glm::dvec3 p;
    for (int i = 0; i < 3; ++i)
        p[i] = lexer.number(what);
    lexer.expect(")");
    return p;
}

// brushDef / brushDef3 texture matrix: ( ( a b c ) ( d e f ) ).
void parseTextureMatrix(MapLexer& lexer, std::vector<double>& out) {
    lexer.expect("(");
    for (int row = 0; row < 2; ++row) {
        lexer.expect("(");
        for (int i = 0; i < 3; ++i)
            out.push_back(lexer.number("texture matrix"));
        lexer.expect(")");
    }
    lexer.expect(")");
}

// The numbers that end a side's line (content flags, surface flags, value), which are optional.
void parseTrailingNumbers(MapLexer& lexer, int line, std::vector<double>& out) {
    while (lexer.nextIsNumber() && lexer.peek().line == line)
        out.push_back(lexer.number("flags"));
}

std::string textureName(const Token& token, MapLexer& lexer) {
    if (token.end || token.is("(") || token.is(")") || token.is("{") || token.is("}"))
        lexer.fail(token.line, "expected a texture name, found " + MapLexer::describe(token));
    return std::string(token.text);
}

// Brush sides up to the closing '}' (consumed).
void parseQuake3Brush(MapLexer& lexer, MapBrush& brush) {
    while (!lexer.peek().is("}")) {
        if (lexer.peek().end) lexer.fail(brush.line, "unterminated brush (no closing '}')");
        MapBrushSide& side = brush.sides.emplace_back();
        const int line = lexer.peek().line;
        for (glm::dvec3& p : side.points)
            p = parsePoint(lexer, "plane point");
        side.texture = textureName(lexer.take(), lexer);
        for (int i = 0; i < 5; ++i) // shift s, shift t, rotation, scale s, scale t
            side.texParams.push_back(lexer.number("texture shift/rotate/scale"));
        parseTrailingNumbers(lexer, line, side.texParams);
    }
    lexer.take();
}

void parseBrushDef(MapLexer& lexer, MapBrush& brush) {
    lexer.expect("{");
    while (!lexer.peek().is("}")) {
        if (lexer.peek().end) lexer.fail(brush.line, "unterminated brushDef (no closing '}')");
        MapBrushSide& side = brush.sides.emplace_back();
        const int line = lexer.peek().line;
        for (glm::dvec3& p : side.points)
            p = parsePoint(lexer, "plane point");
        parseTextureMatrix(lexer, side.texParams);
        side.texture = textureName(lexer.take(), lexer);
        parseTrailingNumbers(lexer, line, side.texParams);
    }
    lexer.take();
    lexer.expect("}");
}

// Doom 3 sides give the plane as ( a b c d ) with a·x + b·y + c·z + d = 0 and (a, b, c) pointing out of
// the brush. We store three points on it ordered so that (p0 - p1) × (p2 - p1) is that normal, the
// convention of the plane-triple format.
void planeToPoints(const glm::dvec3& normal, double d, glm::dvec3 (&points)[3]) {
    const double length = glm::length(normal);
    const glm::dvec3 n = length > 0.0 ? normal / length : glm::dvec3(0.0, 0.0, 1.0);
    const glm::dvec3 origin = n * (-d / (length > 0.0 ? length : 1.0));
    const glm::dvec3 helper = std::abs(n.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0);
    const glm::dvec3 u = glm::normalize(glm::cross(helper, n)) * 64.0;
    const glm::dvec3 v = glm::cross(n, u); // u × v = |u|² n
    points[0] = origin + u;
    points[1] = origin;
    points[2] = origin + v;
}

void parseBrushDef3(MapLexer& lexer, MapBrush& brush) {
    lexer.expect("{");
    while (!lexer.peek().is("}")) {
        if (lexer.peek().end) lexer.fail(brush.line, "unterminated brushDef3 (no closing '}')");
        MapBrushSide& side = brush.sides.emplace_back();
        const int line = lexer.peek().line;
        lexer.expect("(");
        glm::dvec3 normal;
        for (int i = 0; i < 3; ++i)
            normal[i] = lexer.number("plane normal");
        const double d = lexer.number("plane distance");
        lexer.expect(")");
        planeToPoints(normal, d, side.points);
        for (const glm::dvec3& p : side.points)
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
                lexer.fail(line, "brushDef3 plane is out of range");
        parseTextureMatrix(lexer, side.texParams);
        side.texture = textureName(lexer.take(), lexer);
        parseTrailingNumbers(lexer, line, side.texParams);
    }
    lexer.take();
    lexer.expect("}");
}

// patchDef2 { texture ( w h 0 0 0 ) ( ( (x y z s t) ... ) ... ) }, then the primitive's '}'.
void parsePatchDef2(MapLexer& lexer, MapPatch& patch) {
    lexer.expect("{");
    patch.texture = textureName(lexer.take(), lexer);
    lexer.expect("(");
    const Token sizeToken = lexer.peek();
    const double width = lexer.number("patch width");
    const double height = lexer.number("patch height");
    while (!lexer.peek().is(")")) // contents, flags, value
        lexer.number("patch flags");
    lexer.take();
    // The engine's limit is 129 (MAX_PATCH_SIZE 32 in the BSP stage); stay generous but bounded.
    if (width < 3 || height < 3 || width > 1024 || height > 1024 || width != std::floor(width) ||
        height != std::floor(height) || int(width) % 2 == 0 || int(height) % 2 == 0)
        lexer.fail(sizeToken.line, "bad patch size " + formatNumber(width) + " x " + formatNumber(height) +
                                       " (each must be odd, 3 to 1023)");
    patch.width = int(width);
    patch.height = int(height);
    // Points are appended as they are read: memory follows the input, not the size the header claims.
    const size_t points = size_t(patch.width) * size_t(patch.height);
    patch.xyz.reserve(std::min<size_t>(points, 4096));
    patch.st.reserve(std::min<size_t>(points, 4096) * 2);
    // The file lists `width` rows of `height` points each; we store row-major by that order.
    lexer.expect("(");
    for (int i = 0; i < patch.width; ++i) {
        lexer.expect("(");
        for (int j = 0; j < patch.height; ++j) {
            lexer.expect("(");
            glm::vec3& p = patch.xyz.emplace_back();
            for (int k = 0; k < 3; ++k)
                p[k] = lexer.floatNumber("patch control point");
            patch.st.push_back(lexer.floatNumber("patch texture coordinate"));
            patch.st.push_back(lexer.floatNumber("patch texture coordinate"));
            lexer.expect(")");
        }
        lexer.expect(")");
    }
    lexer.expect(")");
    lexer.expect("}");
    lexer.expect("}");
}

void parseEntity(MapLexer& lexer, MapEntity& entity) {
    for (;;) {
        const Token token = lexer.take();
        if (token.is("}")) return;
        if (token.end) lexer.fail(entity.line, "unterminated entity (no closing '}')");
        if (token.is("{")) {
            const Token kind = lexer.peek();
            if (!kind.quoted && equalsIgnoreCase(kind.text, "patchDef2")) {
                lexer.take();
                MapPatch& patch = entity.patches.emplace_back();
                patch.line = token.line;
                parsePatchDef2(lexer, patch);
            } else if (!kind.quoted && (equalsIgnoreCase(kind.text, "patchDef3") ||
                                        equalsIgnoreCase(kind.text, "terrainDef"))) {
                lexer.fail(kind.line, std::string(kind.text) + " is not supported");
            } else {
                MapBrush& brush = entity.brushes.emplace_back();
                brush.line = token.line;
                if (!kind.quoted && equalsIgnoreCase(kind.text, "brushDef")) {
                    lexer.take();
                    brush.kind = MapBrush::Kind::BrushDef;
                    parseBrushDef(lexer, brush);
                } else if (!kind.quoted && equalsIgnoreCase(kind.text, "brushDef3")) {
                    lexer.take();
                    brush.kind = MapBrush::Kind::BrushDef3;
                    parseBrushDef3(lexer, brush);
                } else {
                    parseQuake3Brush(lexer, brush);
                }
            }
            continue;
        }
        const Token value = lexer.take();
        if (value.end || value.is("{") || value.is("}"))
            lexer.fail(token.line, "key " + quotedForMessage(token.text) + " has no value");
        entity.entity.pairs.emplace_back(std::string(token.text), std::string(value.text));
    }
}

} // namespace

std::vector<const MapEntity*> MapFile::lights() const {
    std::vector<const MapEntity*> result;
    for (const MapEntity& e : entities) {
        const std::string* classname = e.entity.find("classname");
        if (classname && startsWithIgnoreCase(*classname, "light")) result.push_back(&e);
    }
    return result;
}

const MapEntity* MapFile::worldspawn() const {
    for (const MapEntity& e : entities) {
        const std::string* classname = e.entity.find("classname");
        if (classname && equalsIgnoreCase(*classname, "worldspawn")) return &e;
    }
    return nullptr;
}

MapFile parseMap(std::string_view text, const std::string& name) {
    MapLexer lexer(text, name);
    MapFile map;
    while (!lexer.peek().end) {
        const Token open = lexer.take();
        if (!open.is("{"))
            lexer.fail(open.line, "expected '{' to start an entity, found " + MapLexer::describe(open));
        MapEntity& entity = map.entities.emplace_back();
        entity.line = open.line;
        parseEntity(lexer, entity);
    }
    return map;
}

MapFile readMap(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FormatError(path, "cannot open");
    if (std::error_code dirError; std::filesystem::is_directory(path, dirError))
        throw FormatError(path, "is a folder, not a file");
    std::ostringstream buffer;
    buffer << in.rdbuf();
    if (in.bad()) throw FormatError(path, "read error");
    return parseMap(buffer.str(), path);
}

} // namespace bsp
