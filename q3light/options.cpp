#include "q3light/options.h"

#include "q3light/colour.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <stdexcept>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

namespace q3l {

namespace {

using settings::SettingBase;
using settings::Source;
using settings::Status;

bool isNumber(const char* text) {
    char* end = nullptr;
    std::strtod(text, &end);
    return end != text && *end == '\0';
}

// q3map2 spells long options with one dash. CLI11 wants two: rewrite "-name" to "--name" unless the
// argument is a negative number or a single-letter flag. q3map2's -novertex takes an optional number,
// which CLI11 cannot express: it is read here.
std::vector<std::string> normalizeArguments(int argc, char** argv, LightOptions& options) {
    std::vector<std::string> out;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if ((a == "-novertex" || a == "--novertex") && i + 1 < argc && isNumber(argv[i + 1])) {
            try {
                options.noVertexLight.parse({{argv[i + 1]}}, Source::CommandLine);
            } catch (const std::invalid_argument& e) {
                throw std::runtime_error(std::string("q3light: ") + e.what());
            }
            ++i;
        }
        const bool singleDashWord = a.size() > 2 && a[0] == '-' && a[1] != '-' &&
                                    (std::isalpha(static_cast<unsigned char>(a[1])) || a[1] == '_');
        out.push_back(singleDashWord ? "-" + a : a);
    }
    return out;
}

// The command line as recorded in worldspawn: as given, without the thread count, which changes no byte
// of the output (so that the output does not depend on it either).
std::string recordedCommandLine(int argc, char** argv) {
    std::string line;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "-threads" || a == "--threads") {
            ++i;
            continue;
        }
        if (a.starts_with("--threads=")) continue;
        line += (line.empty() ? "" : " ") + a;
    }
    return line;
}

std::string replaceExtension(const std::string& path, const std::string& extension) {
    return std::filesystem::path(path).replace_extension(extension).string();
}

// CLI11's spelling of a setting's names: "-v" for one letter, "--name" otherwise.
std::string cliNames(const SettingBase& s) {
    std::string spec;
    for (const std::string& n : s.declaration().names) {
        // Appended piece by piece: GCC 12's -Wrestrict misreads the one-expression concatenation.
        if (!spec.empty()) spec += ',';
        spec += n.size() == 1 ? "-" : "--";
        spec += n;
    }
    return spec;
}

// Registers every setting with a command-line name as a CLI11 option whose callback parses the value into
// the setting (the table is the one source: CLI11 only splits the arguments).
void bindSettings(CLI::App& app, LightOptions& options) {
    for (SettingBase* s : options.all()) {
        if (s->declaration().names.empty()) continue;
        auto parse = [s](std::vector<std::string> args) {
            try {
                s->parse(args, Source::CommandLine);
            } catch (const std::invalid_argument& e) {
                throw CLI::ValidationError(e.what());
            }
        };
        const std::string names = cliNames(*s);
        const std::string help(s->declaration().help);
        if (s->arity() == 0) {
            app.add_flag_callback(
                names, [parse] { parse({}); }, help);
        } else if (s->repeatable()) {
            app.add_option_function<std::vector<std::string>>(names, parse, help)
                ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
        } else if (s->arity() == 1) {
            app.add_option_function<std::string>(
                   names, [parse](const std::string& v) { parse({v}); }, help)
                ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
        } else {
            app.add_option_function<std::vector<std::string>>(names, parse, help)->expected(s->arity());
        }
    }
}

// Derived values and the -fast tiers; input paths.
void resolve(LightOptions& o) {
    if (qualityTier(o).fast) {
        o.bounceRays.setDerivedDefault(32);
        // q3map2's -fast bounce comes from pieces of up to 256 units at their mean colour, cut where they
        // add little (fast_bounce.h): it varies slowly, and 32-unit patches match it as closely as 16-unit
        // ones with a quarter of the rays (docs/performance.md).
        o.bouncePatch.setDerivedDefault(32.0f);
    }
    if (o.lightmapSize < 128 || (o.lightmapSize & (o.lightmapSize - 1)) != 0)
        throw std::runtime_error("q3light: -lightmapsize " + std::to_string(o.lightmapSize.value()) +
                                 ": expected a power of two from 128 to 8192");
    const std::string& g = o.gameName.value();
    if (!g.empty()) {
        if (g == "quake3")
            o.baseGame.setDerivedDefault("baseq3");
        else if (g == "openarena" || g == "oa")
            o.baseGame.setDerivedDefault("baseoa");
        else
            throw std::runtime_error("q3light: unknown -game '" + g + "' (quake3 or openarena)");
    }
    namespace fs = std::filesystem;
    const std::string ext = fs::path(o.input).extension().string();
    if (ext != ".bsp" && ext != ".map" && !ext.empty())
        throw std::runtime_error("q3light: " + o.input + ": expected a .map or .bsp file");
    o.bspPath = replaceExtension(o.input, ".bsp");
    o.mapPath = replaceExtension(o.input, ".map");
    o.outputPath = o.output.value().empty() ? o.bspPath : o.output.value();
    // Without -fs_basepath, the game root is two folders above the map (…/baseq3/maps/foo.bsp), as q3map2
    // derives it; the game folder's name becomes the base game unless -fs_basegame or -game says otherwise.
    if (o.basePaths.value().empty()) {
        const fs::path mapsFolder = fs::absolute(o.bspPath).parent_path();
        if (mapsFolder.filename() == "maps") {
            const fs::path gameFolder = mapsFolder.parent_path();
            o.basePaths.set({gameFolder.parent_path().string()}, Source::Derived);
            if (g.empty()) o.baseGame.setDerivedDefault(gameFolder.filename().string());
        }
    }
}

std::string argumentText(const SettingBase& s) {
    return s.declaration().argument.empty() ? "" : " " + std::string(s.declaration().argument);
}

// The help of an option that is not implemented: what it would do and why it does nothing.
std::string statusText(const SettingBase& s) {
    switch (s.declaration().status) {
    case Status::Implemented:
        return std::string(s.declaration().help);
    case Status::NoEffect:
        return "accepted, no effect: " + std::string(s.declaration().note);
    case Status::Pending:
        return std::string(s.declaration().help) + " (accepted; not implemented yet: no effect)";
    }
    return "";
}

// Settings in table order, grouped (groups in order of first appearance).
std::vector<std::pair<std::string_view, std::vector<const SettingBase*>>>
groupedSettings(const LightOptions& o) {
    std::vector<std::pair<std::string_view, std::vector<const SettingBase*>>> groups;
    for (const SettingBase* s : o.all()) {
        auto it = std::find_if(groups.begin(), groups.end(),
                               [&](const auto& g) { return g.first == s->declaration().group; });
        if (it == groups.end()) it = groups.insert(groups.end(), {s->declaration().group, {}});
        it->second.push_back(s);
    }
    return groups;
}

} // namespace

LightOptions::LightOptions(const LightOptions& other) : settings::Container() {
    *this = other;
}

LightOptions& LightOptions::operator=(const LightOptions& other) {
    if (this == &other) return *this;
    assignAll(other);
    input = other.input;
    bspPath = other.bspPath;
    mapPath = other.mapPath;
    outputPath = other.outputPath;
    commandLine = other.commandLine;
    return *this;
}

SrgbModes srgbModes(const LightOptions& o) {
    auto mode = [&](bool on, bool off) { return (o.srgb || (on && !off)) && !o.noSrgb; };
    return {mode(o.srgbLight, o.noSrgbLight), mode(o.srgbTex, o.noSrgbTex), mode(o.srgbColor, o.noSrgbColor)};
}

float falloffTolerance(const LightOptions& o) {
    return srgbModes(o).lightmaps ? linearFromSrgb(1.0f / 255.0f) * 255.0f : 1.0f;
}

QualityTier qualityTier(const LightOptions& o) {
    QualityTier t;
    t.fast = o.fast || o.faster;
    if (t.fast) {
        t.cutoff = falloffTolerance(o);
        t.gatherRays = 32;
    }
    return t;
}

std::optional<LightOptions> parseLightOptions(int argc, char** argv) {
    LightOptions o;
    CLI::App app{"q3light: the Quake 3 light compiler (drop-in for q3map2 -light)", "q3light"};
    app.set_help_flag("--help,-h", "Print this help and exit");
    app.option_defaults()->ignore_case();
    app.add_option("input", o.input, "The map: maps/foo.map or maps/foo.bsp")->required();
    bindSettings(app, o);
    std::vector<std::string> args = normalizeArguments(argc, argv, o);
    std::reverse(args.begin(), args.end()); // CLI11 takes them in reverse
    try {
        app.parse(args);
    } catch (const CLI::CallForHelp&) {
        std::fputs(lightUsage().c_str(), stdout);
        return std::nullopt;
    } catch (const CLI::ParseError& e) {
        throw std::runtime_error(std::string("q3light: ") + e.what() + " (see q3light --help)");
    }
    o.commandLine = recordedCommandLine(argc, argv);
    resolve(o);
    return o;
}

std::vector<std::string> applyWorldspawnKeys(LightOptions& options, const bsp::Entity& worldspawn,
                                             const std::string& where) {
    std::vector<std::string> problems = settings::applyWorldspawn(
        options, [&](const std::string& key) { return worldspawn.find(key); }, where);
    // A floodlight of no colour lights nothing: the key is ignored (it would enable the floodlight).
    const std::array<float, 5>& flood = options.floodlightParameters.value();
    if (options.floodlightParameters.source() == Source::Worldspawn &&
        flood[0] + flood[1] + flood[2] <= 0.0f) {
        problems.push_back(where + ": worldspawn _floodlight: the colour is black; ignored");
        options.floodlightParameters.set(options.floodlightParameters.defaultValue(), Source::Default);
    }
    return problems;
}

std::string lightUsage() {
    const LightOptions o;
    std::string out = "q3light: the Quake 3 light compiler (drop-in for q3map2 -light)\n\n"
                      "Usage: q3light [-light] [OPTIONS] maps/foo.map\n"
                      "       q3light info FILE.bsp [--json]\n"
                      "       q3light diff OLD.bsp NEW.bsp [OPTIONS]\n"
                      "       q3light options [--markdown]    every option with its default and status\n\n"
                      "Options take one dash or two (-fast, --fast). Scales multiply q3map2's defaults.\n";
    for (const auto& [group, list] : groupedSettings(o)) {
        out += "\n" + std::string(group) + ":\n";
        for (const SettingBase* s : list) {
            std::string names;
            for (const std::string& n : s->declaration().names)
                names += (names.empty() ? "-" : ", -") + n;
            if (names.empty()) {
                for (const std::string& k : s->declaration().worldspawnKeys)
                    names += (names.empty() ? "worldspawn " : ", ") + k;
            } else if (!s->declaration().worldspawnKeys.empty()) {
                // named in the help text below
            }
            names += argumentText(*s);
            std::string help = statusText(*s);
            if (s->declaration().status == Status::Implemented && s->arity() > 0) {
                help += " [" + s->defaultText();
                if (!s->rangeText().empty()) help += "; " + s->rangeText();
                help += "]";
            }
            if (!s->declaration().names.empty() && !s->declaration().worldspawnKeys.empty())
                help += " (worldspawn " + s->declaration().worldspawnKeys.front() + ")";
            out += fmt::format("  {:<30} {}\n", names, help);
        }
    }
    return out;
}

std::string lightOptionsMarkdown() {
    const LightOptions o;
    std::string out;
    for (const auto& [group, list] : groupedSettings(o)) {
        out += "\n### " + std::string(group) +
               "\n\n| option | worldspawn | default | range | what it does |\n"
               "|---|---|---|---|---|\n";
        for (const SettingBase* s : list) {
            std::string names, keys;
            for (const std::string& n : s->declaration().names)
                names += (names.empty() ? "`-" : ", `-") + n + argumentText(*s) + "`";
            for (const std::string& k : s->declaration().worldspawnKeys)
                keys += (keys.empty() ? "`" : ", `") + k + "`";
            const std::string help = statusText(*s);
            out += fmt::format("| {} | {} | {} | {} | {} |\n", names, keys,
                               s->arity() > 0 ? s->defaultText() : "", s->rangeText(), help);
        }
    }
    return out;
}

std::vector<std::string> describeNonDefaultSettings(const LightOptions& options) {
    std::vector<std::string> lines;
    for (const SettingBase* s : options.all())
        if (s->source() != Source::Default)
            lines.push_back(
                fmt::format("{} {} ({})", s->name(), s->valueText(), settings::sourceName(s->source())));
    return lines;
}

} // namespace q3l
