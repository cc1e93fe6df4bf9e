#include "bsp/srf.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bsp/error.h"

namespace bsp {

namespace {

// q3map2 never writes more surfaces than its MAX_MAP_DRAW_SURFS (0x20000); this bound, twice that,
// guards the allocation: one short line "262143 { }" costs 2^18 SurfaceExtra records (~30 MB), no more.
constexpr int kMaxSurfaceNumber = 1 << 18;

bool isSpace(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

bool equalsIgnoreCase(std::string_view a, std::string_view b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
               return std::tolower(static_cast<unsigned char>(x)) ==
                      std::tolower(static_cast<unsigned char>(y));
           });
}

struct Token {
    std::string_view text;
    int line = 0;
    bool end = false;
    bool is(std::string_view s) const { return !end && text == s; }
};

class SrfLexer {
  public:
    SrfLexer(std::string_view text, const std::string& name) : text_(text), name_(name) { advance(); }

    const Token& peek() const { return next_; }
    Token take() {
        Token token = next_;
        advance();
        return token;
    }

    [[noreturn]] void fail(int line, const std::string& problem) const {
        throw FormatError(name_, "line " + std::to_string(line) + ": " + problem);
    }

    void expect(std::string_view what) {
        const Token token = take();
        if (!token.is(what))
            fail(token.line, "expected '" + std::string(what) + "', found " + describe(token));
    }

    template <typename T> T number(std::string_view key) {
        const Token token = take();
        T value{};
        if (!token.end) {
            const char* begin = token.text.data();
            const char* end = begin + token.text.size();
            if (begin != end && *begin == '+') ++begin;
            const auto result = std::from_chars(begin, end, value);
            bool finite = true;
            if constexpr (std::is_floating_point_v<T>) finite = std::isfinite(value); // no "nan", "inf"
            if (result.ec == std::errc() && result.ptr == end && finite) return value;
        }
        fail(token.line, "bad number for " + std::string(key) + ": " + describe(token));
    }

    // A token as error messages quote it; long ones are cut so that the message stays one line.
    static std::string describe(const Token& token) {
        if (token.end) return "end of file";
        return quotedForMessage(token.text);
    }

  private:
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
        if (pos_ >= text_.size() || text_[pos_] == '\0') {
            next_.end = true;
            return;
        }
        const size_t start = pos_;
        while (pos_ < text_.size() && !isSpace(text_[pos_]) && text_[pos_] != '\0')
            ++pos_;
        next_.text = text_.substr(start, pos_ - start);
    }

    std::string_view text_;
    const std::string& name_;
    size_t pos_ = 0;
    int line_ = 1;
    Token next_;
};

glm::vec3 parseVector(SrfLexer& lexer, std::string_view key) {
    lexer.expect("(");
    glm::vec3 v;
    for (int i = 0; i < 3; ++i)
        v[i] = lexer.number<float>(key);
    lexer.expect(")");
    return v;
}

// One { key value ... } block, the opening brace included.
void parseBlock(SrfLexer& lexer, SurfaceExtra& extra) {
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
            extra.parentSurfaceNum = lexer.number<int>(k);
        } else if (equalsIgnoreCase(k, "entity")) {
            extra.entityNum = lexer.number<int>(k);
        } else if (equalsIgnoreCase(k, "castShadows")) {
            extra.castShadows = lexer.number<int>(k) != 0;
        } else if (equalsIgnoreCase(k, "receiveShadows")) {
            extra.receiveShadows = lexer.number<int>(k) != 0;
        } else if (equalsIgnoreCase(k, "recvShadows")) {
            extra.recvShadows = lexer.number<int>(k);
        } else if (equalsIgnoreCase(k, "sampleSize")) {
            extra.sampleSize = lexer.number<int>(k);
        } else if (equalsIgnoreCase(k, "longestCurve")) {
            extra.longestCurve = lexer.number<float>(k);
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
    SrfLexer lexer(text, name);
    SrfFile srf;
    while (!lexer.peek().end) {
        const Token head = lexer.take();
        if (equalsIgnoreCase(head.text, "default")) {
            parseBlock(lexer, srf.defaults);
            continue;
        }
        int surfaceNum = -1;
        const char* begin = head.text.data();
        const char* end = begin + head.text.size();
        const auto result = std::from_chars(begin, end, surfaceNum);
        if (result.ec != std::errc() || result.ptr != end)
            lexer.fail(head.line, "expected a surface number or \"default\", found " + SrfLexer::describe(head));
        if (surfaceNum < 0 || surfaceNum >= kMaxSurfaceNumber)
            lexer.fail(head.line, "surface number " + std::to_string(surfaceNum) + " out of range");
        if (size_t(surfaceNum) >= srf.surfaces.size()) srf.surfaces.resize(size_t(surfaceNum) + 1);
        parseBlock(lexer, srf.surfaces[size_t(surfaceNum)]);
    }
    return srf;
}

std::optional<SrfFile> readSrfIfPresent(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return std::nullopt;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FormatError(path, "cannot open");
    if (std::error_code dirError; std::filesystem::is_directory(path, dirError))
        throw FormatError(path, "is a folder, not a file");
    std::ostringstream buffer;
    buffer << in.rdbuf();
    if (in.bad()) throw FormatError(path, "read error");
    return parseSrf(buffer.str(), path);
}

} // namespace bsp
