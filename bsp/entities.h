// The entity lump: { "key" "value" ... } blocks. Key order and duplicates are kept.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>

namespace bsp {

struct Entity {
    std::vector<std::pair<std::string, std::string>> pairs;

    // First value of `key` (case-insensitive, as the engine matches keys), or nullptr.
    const std::string* find(std::string_view key) const;
    std::string get(std::string_view key, std::string_view fallback = "") const;
    bool has(std::string_view key) const { return find(key) != nullptr; }
    void set(std::string_view key, std::string_view value); // replaces the first, or appends
    void erase(std::string_view key);

    std::string classname() const { return get("classname"); }
    std::optional<float> getFloat(std::string_view key) const;
    std::optional<int> getInt(std::string_view key) const;
    std::optional<glm::vec3> getVec3(std::string_view key) const; // "x y z"
    // "_color"-style colour; values above 1 are taken as 0..255 and scaled down.
    std::optional<glm::vec3> getColor(std::string_view key) const;
};

// Parses the entity text. Throws FormatError naming `name` and the line of the problem.
std::vector<Entity> parseEntities(std::string_view text, const std::string& name);
// Writes in the q3map2 layout ("{\n\"k\" \"v\"\n}\n" per entity); no trailing NUL.
std::string serializeEntities(const std::vector<Entity>& entities);

// Index of the first entity with the classname, or -1.
int findEntity(const std::vector<Entity>& entities, std::string_view classname);

} // namespace bsp
