#include "bsp/entities.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdlib>

#include "bsp/error.h"

namespace bsp {

namespace {

bool equalsIgnoreCase(std::string_view a, std::string_view b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
               return std::tolower(static_cast<unsigned char>(x)) ==
                      std::tolower(static_cast<unsigned char>(y));
           });
}

bool isSpace(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

// Parses leading whitespace and a number the way atof/atoi would, but reports when there is none.
// As with atof, "nan" and "inf" (and so "info_null") read as NaN and infinity: callers check.
template <typename T> std::optional<T> parseLeadingNumber(std::string_view text, size_t& pos) {
    while (pos < text.size() && isSpace(text[pos]))
        ++pos;
    if (pos < text.size() && text[pos] == '+') ++pos; // from_chars rejects a leading '+'
    T value{};
    const char* begin = text.data() + pos;
    const char* end = text.data() + text.size();
    std::from_chars_result result;
    if constexpr (std::is_floating_point_v<T>) {
        result = std::from_chars(begin, end, value, std::chars_format::general);
    } else {
        result = std::from_chars(begin, end, value);
    }
    if (result.ec != std::errc()) return std::nullopt;
    pos = size_t(result.ptr - text.data());
    return value;
}

// Tokens of the entity text: braces and (usually quoted) strings.
class EntityLexer {
  public:
    EntityLexer(std::string_view text, const std::string& name) : text_(text), name_(name) {
        // The engine reads the lump as a C string: anything after a NUL is not part of it.
        if (const size_t nul = text_.find('\0'); nul != std::string_view::npos) text_ = text_.substr(0, nul);
    }

    struct Token {
        enum class Kind { End, OpenBrace, CloseBrace, String } kind = Kind::End;
        std::string_view text;
        int line = 0;
    };

    Token next() {
        skipSpaceAndComments();
        Token token;
        token.line = line_;
        if (pos_ >= text_.size()) return token;
        const char c = text_[pos_];
        if (c == '{' || c == '}') {
            token.kind = c == '{' ? Token::Kind::OpenBrace : Token::Kind::CloseBrace;
            token.text = text_.substr(pos_, 1);
            ++pos_;
            return token;
        }
        token.kind = Token::Kind::String;
        if (c == '"') {
            const size_t start = ++pos_;
            const size_t close = text_.find('"', start);
            if (close == std::string_view::npos)
                throw FormatError(name_,
                                  "line " + std::to_string(token.line) + ": unterminated quoted string");
            token.text = text_.substr(start, close - start);
            line_ += int(std::count(token.text.begin(), token.text.end(), '\n'));
            pos_ = close + 1;
            return token;
        }
        const size_t start = pos_;
        while (pos_ < text_.size() && !isSpace(text_[pos_]) && text_[pos_] != '"' && text_[pos_] != '{' &&
               text_[pos_] != '}')
            ++pos_;
        token.text = text_.substr(start, pos_ - start);
        return token;
    }

    int line() const { return line_; }

  private:
    void skipSpaceAndComments() {
        while (pos_ < text_.size()) {
            const char c = text_[pos_];
            if (c == '\n') {
                ++line_;
                ++pos_;
            } else if (isSpace(c)) {
                ++pos_;
            } else if (c == '/' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '/') {
                const size_t eol = text_.find('\n', pos_);
                pos_ = eol == std::string_view::npos ? text_.size() : eol;
            } else {
                break;
            }
        }
    }

    std::string_view text_;
    const std::string& name_;
    size_t pos_ = 0;
    int line_ = 1;
};

} // namespace

const std::string* Entity::find(std::string_view key) const {
    for (const auto& [k, v] : pairs)
        if (equalsIgnoreCase(k, key)) return &v;
    return nullptr;
}

std::string Entity::get(std::string_view key, std::string_view fallback) const {
    const std::string* value = find(key);
    return value ? *value : std::string(fallback);
}

void Entity::set(std::string_view key, std::string_view value) {
    for (auto& [k, v] : pairs) {
        if (equalsIgnoreCase(k, key)) {
            v = std::string(value);
            return;
        }
    }
    pairs.emplace_back(std::string(key), std::string(value));
}

void Entity::erase(std::string_view key) {
    std::erase_if(pairs, [&](const auto& pair) { return equalsIgnoreCase(pair.first, key); });
}

std::optional<float> Entity::getFloat(std::string_view key) const {
    const std::string* value = find(key);
    if (!value) return std::nullopt;
    size_t pos = 0;
    return parseLeadingNumber<float>(*value, pos);
}

std::optional<int> Entity::getInt(std::string_view key) const {
    const std::string* value = find(key);
    if (!value) return std::nullopt;
    size_t pos = 0;
    return parseLeadingNumber<int>(*value, pos); // like atoi: "1.5" reads as 1
}

std::optional<glm::vec3> Entity::getVec3(std::string_view key) const {
    const std::string* value = find(key);
    if (!value) return std::nullopt;
    glm::vec3 v;
    size_t pos = 0;
    for (int i = 0; i < 3; ++i) {
        const std::optional<float> component = parseLeadingNumber<float>(*value, pos);
        if (!component) return std::nullopt;
        v[i] = *component;
    }
    return v;
}

std::optional<glm::vec3> Entity::getColor(std::string_view key) const {
    std::optional<glm::vec3> color = getVec3(key);
    if (color && std::max({color->x, color->y, color->z}) > 1.0f) *color /= 255.0f;
    return color;
}

std::vector<Entity> parseEntities(std::string_view text, const std::string& name) {
    using Kind = EntityLexer::Token::Kind;
    EntityLexer lexer(text, name);
    std::vector<Entity> entities;
    auto fail = [&](int line, const std::string& problem) {
        throw FormatError(name, "line " + std::to_string(line) + ": " + problem);
    };
    for (;;) {
        const EntityLexer::Token open = lexer.next();
        if (open.kind == Kind::End) break;
        if (open.kind != Kind::OpenBrace)
            fail(open.line, "expected '{' to start an entity, found " + quotedForMessage(open.text));
        Entity& entity = entities.emplace_back();
        for (;;) {
            const EntityLexer::Token key = lexer.next();
            if (key.kind == Kind::CloseBrace) break;
            if (key.kind == Kind::End)
                fail(open.line, "unterminated entity (no closing '}' for the '{' on this line)");
            if (key.kind == Kind::OpenBrace) fail(key.line, "unexpected '{' inside an entity");
            const EntityLexer::Token value = lexer.next();
            if (value.kind != Kind::String)
                fail(key.line, "key " + quotedForMessage(key.text) + " has no value");
            entity.pairs.emplace_back(std::string(key.text), std::string(value.text));
        }
    }
    return entities;
}

std::string serializeEntities(const std::vector<Entity>& entities) {
    std::string out;
    for (const Entity& entity : entities) {
        out += "{\n";
        for (const auto& [key, value] : entity.pairs) {
            out += '"';
            out += key;
            out += "\" \"";
            out += value;
            out += "\"\n";
        }
        out += "}\n";
    }
    return out;
}

int findEntity(const std::vector<Entity>& entities, std::string_view classname) {
    for (size_t i = 0; i < entities.size(); ++i) {
        const std::string* value = entities[i].find("classname");
        if (value && equalsIgnoreCase(*value, classname)) return int(i);
    }
    return -1;
}

} // namespace bsp
