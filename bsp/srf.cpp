#include "bsp/srf.h"

#include <filesystem>

#include "bsp/lexer.h"
#include "bsp/text.h"

namespace bsp {

namespace {

// q3map2 never writes more surfaces than its MAX_MAP_DRAW_SURFS (0x20000); this bound, twice that,
// guards the allocation: one short line "262143 { }" costs 2^18 SurfaceExtra records (~30 MB), no more.
constexpr int kMaxSurfaceNumber = 1 << 18;

// q3map2 writes words split at whitespace, // comments and no quotes; a NUL outside a comment ends the
// text, as the C string q3map2 would read.
constexpr LexerRules kSrfRules{.nul = LexerRules::Nul::EndsTextOutsideComments, .readAhead = true};

// A whole number of type T (floats finite).
template <typename T> T number(Lexer& lexer, std::string_view key) {
    const Token token = lexer.take();
    T value;
    if (token.number(value)) return value;
    lexer.fail(token.line, "bad number for " + std::string(key) + ": " + Lexer::describe(token));
}

glm::vec3 parseVector(Lexer& lexer, std::string_view key) {
    lexer.expect("(");
    glm::vec3 v;
    for (int i = 0; i < 3; ++i)
        v[i] = number<float>(lexer, key);
    lexer.expect(")");
    return v;
}

// One { key value ... } block, the opening brace included.
void parseBlock(Lexer& lexer, SurfaceExtra& extra) {
    lexer.expect("{");
    for (;;) {
        const Token key = lexer.take();
        if (key.is("}")) return;
        if (key.end) lexer.fail(key.line, "unexpected end of file inside a block");
        const std::string_view k = key.text;
        if (equalsIgnoreCase(k, "shader")) {
            const Token value = lexer.take();
            if (value.end || value.is("}")) lexer.fail(key.line, "shader has no name");
            extra.shader = std::string(value.text);
        } else if (equalsIgnoreCase(k, "parent")) {
            extra.parentSurfaceNum = number<int>(lexer, k);
        } else if (equalsIgnoreCase(k, "entity")) {
            extra.entityNum = number<int>(lexer, k);
        } else if (equalsIgnoreCase(k, "castShadows")) {
            extra.castShadows = number<int>(lexer, k) != 0;
        } else if (equalsIgnoreCase(k, "receiveShadows")) {
            extra.receiveShadows = number<int>(lexer, k) != 0;
        } else if (equalsIgnoreCase(k, "recvShadows")) {
            extra.recvShadows = number<int>(lexer, k);
        } else if (equalsIgnoreCase(k, "sampleSize")) {
            extra.sampleSize = number<int>(lexer, k);
        } else if (equalsIgnoreCase(k, "longestCurve")) {
            extra.longestCurve = number<float>(lexer, k);
        } else if (equalsIgnoreCase(k, "ambientColor")) {
            extra.ambientColor = parseVector(lexer, k);
        } else if (equalsIgnoreCase(k, "lightmapAxis")) {
            extra.lightmapAxis = parseVector(lexer, k);
        } else {
            // Unknown keys (other q3map2 versions) are skipped with the rest of their line.
            while (!lexer.peek().end && lexer.peek().line == key.line && !lexer.peek().is("}"))
                lexer.take();
        }
    }
}

template <typename T> void fillFrom(std::optional<T>& value, const std::optional<T>& fallback) {
    if (!value) value = fallback;
}

} // namespace

SurfaceExtra SrfFile::resolved(int surfaceNum) const {
    if (surfaceNum < 0 || size_t(surfaceNum) >= surfaces.size()) return defaults;
    SurfaceExtra result = surfaces[size_t(surfaceNum)];
    if (result.shader.empty()) result.shader = defaults.shader;
    fillFrom(result.parentSurfaceNum, defaults.parentSurfaceNum);
    fillFrom(result.entityNum, defaults.entityNum);
    fillFrom(result.castShadows, defaults.castShadows);
    fillFrom(result.receiveShadows, defaults.receiveShadows);
    fillFrom(result.sampleSize, defaults.sampleSize);
    fillFrom(result.longestCurve, defaults.longestCurve);
    fillFrom(result.ambientColor, defaults.ambientColor);
    fillFrom(result.lightmapAxis, defaults.lightmapAxis);
    fillFrom(result.recvShadows, defaults.recvShadows);
    return result;
}

SrfFile parseSrf(std::string_view text, const std::string& name) {
    Lexer lexer(text, name, kSrfRules);
    SrfFile srf;
    while (!lexer.peek().end) {
        const Token head = lexer.take();
        if (equalsIgnoreCase(head.text, "default")) {
            parseBlock(lexer, srf.defaults);
            continue;
        }
        // A surface number is written without a '+' sign (a value may have one).
        int surfaceNum = 0;
        if (head.text.starts_with('+') || !parseWholeNumber(head.text, surfaceNum))
            lexer.fail(head.line, "expected a surface number or \"default\", found " + Lexer::describe(head));
        if (surfaceNum < 0 || surfaceNum >= kMaxSurfaceNumber)
            lexer.fail(head.line, "surface number " + std::to_string(surfaceNum) + " out of range");
        const size_t index = size_t(surfaceNum);
        if (index >= srf.surfaces.size()) srf.surfaces.resize(index + 1);
        parseBlock(lexer, srf.surfaces[index]);
    }
    return srf;
}

std::optional<SrfFile> readSrfIfPresent(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return std::nullopt;
    return parseSrf(readTextFile(path), path);
}

} // namespace bsp
