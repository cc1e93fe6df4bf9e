// Small text helpers shared by the parsers of the format library (and the option table): ASCII only, as
// the game's own parsers are.
#pragma once

#include <string>
#include <string_view>

namespace bsp {

// The whitespace of the game's tokenizers (space and the C control whitespace).
constexpr bool isSpace(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

bool equalsIgnoreCase(std::string_view a, std::string_view b);
bool startsWithIgnoreCase(std::string_view text, std::string_view prefix);
std::string toLower(std::string_view text);

// The whole file as text (the .map and .srf readers). Throws FormatError(path, "cannot open" /
// "is a folder, not a file" / "read error").
std::string readTextFile(const std::string& path);

} // namespace bsp
