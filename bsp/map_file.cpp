#include "bsp/map_file.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <glm/geometric.hpp>

#include "bsp/error.h"
#include "bsp/lexer.h"
#include "bsp/text.h"

namespace bsp {

namespace {

std::string formatNumber(double value) {
    std::ostringstream out;
    out << value;
    return out.str();
}

// Radiant's tokens: words split at whitespace only (braces and parentheses are words), quoted strings
// that may span lines and must be closed, // comments. The next token is read as soon as one is taken.
constexpr LexerRules kMapRules{.quotes = LexerRules::Quotes::ToQuote, .readAhead = true};

// A whole finite number ("nan", "inf" and overflowing values are not numbers here).
double number(Lexer& lexer, const char* what) {
    const Token token = lexer.take();
    double value;
    if (token.number(value)) return value;
    lexer.fail(token.line, std::string("expected a number (") + what + "), found " + Lexer::describe(token));
}

// A number stored as float (patch points): beyond the float range is an error, not infinity.
float floatNumber(Lexer& lexer, const char* what) {
    const int line = lexer.peek().line;
    const double value = number(lexer, what);
    if (std::abs(value) > double(std::numeric_limits<float>::max()))
        lexer.fail(line, std::string("number out of range (") + what + "): " + formatNumber(value));
    return float(value);
}

glm::dvec3 parsePoint(Lexer& lexer, const char* what) {
    lexer.expect("(");
    glm::dvec3 p;
    for (int i = 0; i < 3; ++i)
        p[i] = number(lexer, what);
    lexer.expect(")");
    return p;
}

// brushDef / brushDef3 texture matrix: ( ( a b c ) ( d e f ) ).
void parseTextureMatrix(Lexer& lexer, std::vector<double>& out) {
    lexer.expect("(");
    for (int row = 0; row < 2; ++row) {
        lexer.expect("(");
        for (int i = 0; i < 3; ++i)
            out.push_back(number(lexer, "texture matrix"));
        lexer.expect(")");
    }
    lexer.expect(")");
}

// The numbers that end a side's line (content flags, surface flags, value), which are optional.
void parseTrailingNumbers(Lexer& lexer, int line, std::vector<double>& out) {
    double ignored;
    while (lexer.peek().number(ignored) && lexer.peek().line == line)
        out.push_back(number(lexer, "flags"));
}

std::string textureName(const Token& token, Lexer& lexer) {
    if (token.end || token.is("(") || token.is(")") || token.is("{") || token.is("}"))
        lexer.fail(token.line, "expected a texture name, found " + Lexer::describe(token));
    return std::string(token.text);
}

// Brush sides up to the closing '}' (consumed).
void parseQuake3Brush(Lexer& lexer, MapBrush& brush) {
    while (!lexer.peek().is("}")) {
        if (lexer.peek().end) lexer.fail(brush.line, "unterminated brush (no closing '}')");
        MapBrushSide& side = brush.sides.emplace_back();
        const int line = lexer.peek().line;
        for (glm::dvec3& p : side.points)
            p = parsePoint(lexer, "plane point");
        side.texture = textureName(lexer.take(), lexer);
        for (int i = 0; i < 5; ++i) // shift s, shift t, rotation, scale s, scale t
            side.texParams.push_back(number(lexer, "texture shift/rotate/scale"));
        parseTrailingNumbers(lexer, line, side.texParams);
    }
    lexer.take();
}

void parseBrushDef(Lexer& lexer, MapBrush& brush) {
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

void parseBrushDef3(Lexer& lexer, MapBrush& brush) {
    lexer.expect("{");
    while (!lexer.peek().is("}")) {
        if (lexer.peek().end) lexer.fail(brush.line, "unterminated brushDef3 (no closing '}')");
        MapBrushSide& side = brush.sides.emplace_back();
        const int line = lexer.peek().line;
        lexer.expect("(");
        glm::dvec3 normal;
        for (int i = 0; i < 3; ++i)
            normal[i] = number(lexer, "plane normal");
        const double d = number(lexer, "plane distance");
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
void parsePatchDef2(Lexer& lexer, MapPatch& patch) {
    lexer.expect("{");
    patch.texture = textureName(lexer.take(), lexer);
    lexer.expect("(");
    const Token sizeToken = lexer.peek();
    const double width = number(lexer, "patch width");
    const double height = number(lexer, "patch height");
    while (!lexer.peek().is(")")) // contents, flags, value
        number(lexer, "patch flags");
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
                p[k] = floatNumber(lexer, "patch control point");
            patch.st.push_back(floatNumber(lexer, "patch texture coordinate"));
            patch.st.push_back(floatNumber(lexer, "patch texture coordinate"));
            lexer.expect(")");
        }
        lexer.expect(")");
    }
    lexer.expect(")");
    lexer.expect("}");
    lexer.expect("}");
}

void parseEntity(Lexer& lexer, MapEntity& entity) {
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
    Lexer lexer(text, name, kMapRules);
    MapFile map;
    while (!lexer.peek().end) {
        const Token open = lexer.take();
        if (!open.is("{"))
            lexer.fail(open.line, "expected '{' to start an entity, found " + Lexer::describe(open));
        MapEntity& entity = map.entities.emplace_back();
        entity.line = open.line;
        parseEntity(lexer, entity);
    }
    return map;
}

MapFile readMap(const std::string& path) {
    return parseMap(readTextFile(path), path);
}

} // namespace bsp
