#include "bsp/entities.h"

#include <algorithm>
#include <charconv>

#include "bsp/error.h"
#include "bsp/lexer.h"
#include "bsp/text.h"

namespace bsp {

namespace {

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

// The engine's entity text: braces split from words, quoted strings that may span lines and must be
// closed, // comments; the lump is read as a C string, so a NUL ends it.
constexpr LexerRules kEntityRules{.splitBraces = true,
                                  .quotes = LexerRules::Quotes::ToQuote,
                                  .quoteEndsWord = true,
                                  .nul = LexerRules::Nul::EndsText};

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
    Lexer lexer(text, name, kEntityRules);
    std::vector<Entity> entities;
    for (;;) {
        const Token open = lexer.take();
        if (open.end) break;
        if (!open.is("{"))
            lexer.fail(open.line, "expected '{' to start an entity, found " + Lexer::describe(open));
        Entity& entity = entities.emplace_back();
        for (;;) {
            const Token key = lexer.take();
            if (key.is("}")) break;
            if (key.end)
                lexer.fail(open.line, "unterminated entity (no closing '}' for the '{' on this line)");
            if (key.is("{")) lexer.fail(key.line, "unexpected '{' inside an entity");
            const Token value = lexer.take();
            if (value.end || value.isBrace())
                lexer.fail(key.line, "key " + quotedForMessage(key.text) + " has no value");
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
