#include "bsp/text.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bsp/error.h"

namespace bsp {

namespace {

char lower(char c) {
    return char(std::tolower(static_cast<unsigned char>(c)));
}

} // namespace

bool startsWithIgnoreCase(std::string_view text, std::string_view prefix) {
    return text.size() >= prefix.size() && std::equal(prefix.begin(), prefix.end(), text.begin(),
                                                      [](char a, char b) { return lower(a) == lower(b); });
}

bool equalsIgnoreCase(std::string_view a, std::string_view b) {
    return a.size() == b.size() && startsWithIgnoreCase(a, b);
}

std::string toLower(std::string_view text) {
    std::string out(text);
    for (char& c : out)
        c = lower(c);
    return out;
}

std::string readTextFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FormatError(path, "cannot open");
    // Opening a folder succeeds on Linux; reading it would then fail without saying why.
    if (std::error_code dirError; std::filesystem::is_directory(path, dirError))
        throw FormatError(path, "is a folder, not a file");
    std::ostringstream buffer;
    buffer << in.rdbuf();
    if (in.bad()) throw FormatError(path, "read error");
    return std::move(buffer).str();
}

} // namespace bsp
