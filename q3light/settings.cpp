#include "q3light/settings.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include <fmt/format.h>

#include "bsp/text.h"

namespace q3l::settings {

std::string_view sourceName(Source source) {
    switch (source) {
    case Source::Default:
        return "default";
    case Source::Derived:
        return "derived";
    case Source::Worldspawn:
        return "worldspawn";
    case Source::CommandLine:
        return "command line";
    }
    return "?";
}

SettingBase::SettingBase(Container& owner, Declaration declaration) : declaration_(std::move(declaration)) {
    owner.settings_.push_back(this);
}

const std::string& SettingBase::name() const {
    static const std::string unnamed = "(value)";
    if (!declaration_.names.empty()) return declaration_.names.front();
    return declaration_.worldspawnKeys.empty() ? unnamed : declaration_.worldspawnKeys.front();
}

void SettingBase::fail(const std::string& problem) const {
    const bool commandLine = !declaration_.names.empty();
    throw std::invalid_argument((commandLine ? "-" : "") + name() + ": " + problem);
}

SettingBase* Container::find(std::string_view name) const {
    for (SettingBase* s : settings_)
        for (const std::string& n : s->declaration().names)
            if (bsp::equalsIgnoreCase(n, name)) return s;
    return nullptr;
}

void Container::assignAll(const Container& other) {
    for (size_t i = 0; i < settings_.size(); ++i)
        settings_[i]->assign(*other.settings_[i]);
}

std::vector<std::string> splitWords(std::string_view text) {
    std::vector<std::string> words;
    size_t i = 0;
    while (i < text.size()) {
        while (i < text.size() && bsp::isSpace(text[i]))
            ++i;
        const size_t start = i;
        while (i < text.size() && !bsp::isSpace(text[i]))
            ++i;
        if (i > start) words.emplace_back(text.substr(start, i - start));
    }
    return words;
}

namespace {

// Lenient (worldspawn): a leading number, the rest ignored, as atof reads it; else the whole text.
std::optional<float> parseFloat(const std::string& text, bool lenient) {
    if (text.empty()) return std::nullopt;
    char* end = nullptr;
    errno = 0;
    const float v = std::strtof(text.c_str(), &end);
    if (end == text.c_str() || (!lenient && end != text.c_str() + text.size()) || !std::isfinite(v))
        return std::nullopt;
    return v;
}

template <size_t N>
std::optional<std::array<float, N>> parseFloats(std::span<const std::string> args, bool lenient) {
    if (args.size() != N) return std::nullopt;
    std::array<float, N> out{};
    for (size_t k = 0; k < N; ++k) {
        const std::optional<float> v = parseFloat(args[k], lenient);
        if (!v) return std::nullopt;
        out[k] = *v;
    }
    return out;
}

template <size_t N> std::string formatFloats(const float* v) {
    std::string out;
    for (size_t k = 0; k < N; ++k) {
        if (k) out += ' '; // piece by piece: GCC 12's -Wrestrict misreads "a" + string
        out += ValueTraits<float>::format(v[k]);
    }
    return out;
}

} // namespace

std::optional<bool> ValueTraits<bool>::parse(std::span<const std::string> args, bool lenient) {
    if (args.empty()) return true;
    if (args.size() != 1) return std::nullopt;
    const std::optional<float> v = parseFloat(args[0], lenient);
    if (!v) return std::nullopt;
    return *v != 0.0f;
}

std::optional<int> ValueTraits<int>::parse(std::span<const std::string> args, bool lenient) {
    if (args.size() != 1 || args[0].empty()) return std::nullopt;
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(args[0].c_str(), &end, 10);
    if (end == args[0].c_str() || (!lenient && end != args[0].c_str() + args[0].size()) || errno == ERANGE ||
        v < INT32_MIN || v > INT32_MAX)
        return std::nullopt;
    return int(v);
}

std::optional<float> ValueTraits<float>::parse(std::span<const std::string> args, bool lenient) {
    if (args.size() != 1) return std::nullopt;
    return parseFloat(args[0], lenient);
}

std::string ValueTraits<float>::format(float v) {
    return fmt::format("{}", v);
}

std::optional<std::string> ValueTraits<std::string>::parse(std::span<const std::string> args, bool) {
    if (args.size() != 1) return std::nullopt;
    return args[0];
}

std::optional<std::vector<std::string>>
ValueTraits<std::vector<std::string>>::parse(std::span<const std::string> args, bool) {
    return std::vector<std::string>(args.begin(), args.end());
}

std::string ValueTraits<std::vector<std::string>>::format(const std::vector<std::string>& v) {
    std::string out;
    for (const std::string& s : v)
        out += (out.empty() ? "" : ", ") + s;
    return out.empty() ? "none" : out;
}

std::optional<std::array<float, 2>>
ValueTraits<std::array<float, 2>>::parse(std::span<const std::string> args, bool lenient) {
    return parseFloats<2>(args, lenient);
}

std::string ValueTraits<std::array<float, 2>>::format(const std::array<float, 2>& v) {
    return formatFloats<2>(v.data());
}

std::optional<glm::vec3> ValueTraits<glm::vec3>::parse(std::span<const std::string> args, bool lenient) {
    const auto v = parseFloats<3>(args, lenient);
    if (!v) return std::nullopt;
    return glm::vec3((*v)[0], (*v)[1], (*v)[2]);
}

std::string ValueTraits<glm::vec3>::format(const glm::vec3& v) {
    const float f[3] = {v.x, v.y, v.z};
    return formatFloats<3>(f);
}

bool ValueTraits<glm::vec3>::within(const glm::vec3& v, const glm::vec3& lo, const glm::vec3& hi) {
    for (int k = 0; k < 3; ++k)
        if (!(v[k] >= lo[k] && v[k] <= hi[k])) return false;
    return true;
}

std::optional<std::array<float, 5>>
ValueTraits<std::array<float, 5>>::parse(std::span<const std::string> args, bool lenient) {
    return parseFloats<5>(args, lenient);
}

std::string ValueTraits<std::array<float, 5>>::format(const std::array<float, 5>& v) {
    return formatFloats<5>(v.data());
}

bool ValueTraits<std::array<float, 5>>::within(const std::array<float, 5>& v, const std::array<float, 5>& lo,
                                               const std::array<float, 5>& hi) {
    for (size_t k = 0; k < 5; ++k)
        if (!(v[k] >= lo[k] && v[k] <= hi[k])) return false;
    return true;
}

} // namespace q3l::settings
