// Errors raised by the format library: one line, naming the file and the problem.
#pragma once

#include <stdexcept>
#include <string>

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

} // namespace bsp
