#include "bsp/text.h"

#include <algorithm>
#include <cctype>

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

} // namespace bsp
