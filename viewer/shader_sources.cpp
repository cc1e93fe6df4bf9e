#include "shader_sources.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace q3view {

namespace {

constexpr std::string_view kIncludeDirective = "#pragma include \"";

std::string includeFiles(const ShaderSources& sources, const std::string& name, int depth) {
    if (depth > 8) throw std::runtime_error("shader includes nested too deeply at " + name);
    const auto found = sources.find(name);
    if (found == sources.end()) throw std::runtime_error("no shader source named " + name);
    std::istringstream lines(found->second);
    std::string result, line;
    int lineNumber = 0;
    while (std::getline(lines, line)) {
        ++lineNumber;
        if (line.starts_with(kIncludeDirective)) {
            const size_t end = line.find('"', kIncludeDirective.size());
            if (end == std::string::npos)
                throw std::runtime_error(name + ":" + std::to_string(lineNumber) + ": unterminated include");
            result += includeFiles(
                sources, line.substr(kIncludeDirective.size(), end - kIncludeDirective.size()), depth + 1);
            continue;
        }
        result += line;
        result += '\n';
    }
    return result;
}

} // namespace

ShaderSources loadShaderSources(const std::string& folder) {
    ShaderSources sources;
    for (const char* name : kShaderFileNames) {
        const std::string path = folder + "/" + name;
        std::ifstream file(path, std::ios::binary);
        if (!file) throw std::runtime_error(path + ": cannot read shader source");
        std::ostringstream text;
        text << file.rdbuf();
        sources[name] = text.str();
    }
    return sources;
}

std::string expandShader(const ShaderSources& sources, const std::string& name, const std::string& defines) {
    std::string text = includeFiles(sources, name, 0);
    // The #version line must stay first; the defines go right after it.
    const size_t version = text.find("#version");
    if (version == std::string::npos) throw std::runtime_error(name + ": no #version line");
    const size_t lineEnd = text.find('\n', version);
    const size_t insertAt = lineEnd == std::string::npos ? text.size() : lineEnd + 1;
    text.insert(insertAt, defines);
    return text;
}

} // namespace q3view
