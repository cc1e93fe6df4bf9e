// Errors raised by the format library: one line, naming the file and the problem.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace bsp {

// Thrown for malformed or unreadable input. what() is "FILE: problem", ready to print as is.
class FormatError : public std::runtime_error {
  public:
    FormatError(const std::string& file, const std::string& problem)
        : std::runtime_error(file + ": " + problem), file_(file), problem_(problem) {}
    const std::string& file() const { return file_; }
    const std::string& problem() const { return problem_; }

  private:
    std::string file_;
    std::string problem_;
};

// Text as an error message shows it: up to 64 characters; a longer text is cut and followed by
// "… (N bytes)", so that a 10 MB token still gives a one-line message.
inline std::string cutForMessage(std::string_view text) {
    constexpr size_t kMax = 64;
    if (text.size() <= kMax) return std::string(text);
    return std::string(text.substr(0, kMax)) + "… (" + std::to_string(text.size()) + " bytes)";
}

// The same in double quotes (the cut note after the closing quote).
inline std::string quotedForMessage(std::string_view text) {
    constexpr size_t kMax = 64;
    // Appended piece by piece: GCC 12 warns (-Wrestrict, falsely) on "\"" + std::string(...).
    std::string out(1, '"');
    out.append(text.substr(0, kMax));
    out += '"';
    if (text.size() > kMax) out += "… (" + std::to_string(text.size()) + " bytes)";
    return out;
}

} // namespace bsp
