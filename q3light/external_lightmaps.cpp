#include "q3light/external_lightmaps.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <map>
#include <regex>
#include <set>

#include <spdlog/spdlog.h>

#include "bsp/error.h"
#include "bsp/image.h"
#include "q3light/sampling.h"

namespace q3l {

namespace fs = std::filesystem;

namespace {

constexpr const char* kBaseShaderKeyword = "q3map_baseshader";
constexpr const char* kScriptPrefix = "scripts/q3map2_";

std::string lowerCase(std::string text) {
    for (char& c : text)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return text;
}

// An argument as the shader lexer reads it back: quoted when it holds a space or a brace.
std::string quoted(const std::string& arg) {
    if (arg.empty() || arg.find_first_of(" \t{}") != std::string::npos) return "\"" + arg + "\"";
    return arg;
}

std::string directiveLine(const std::string& keyword, const std::vector<std::string>& args) {
    std::string line = keyword;
    for (const std::string& a : args)
        line += " " + quoted(a);
    return line;
}

bool isLightmapMap(const bsp::ShaderDirective& d) {
    return (d.keyword == "map" || d.keyword == "clampmap") && !d.args.empty() &&
           lowerCase(d.args[0]) == "$lightmap";
}

// The implicit image of a shader without a script: its name, with .tga when it has no extension (the
// engine falls back to .jpg when the .tga is missing).
std::string implicitImage(const std::string& shaderName) {
    const size_t slash = shaderName.rfind('/');
    const size_t dot = shaderName.rfind('.');
    if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) return shaderName;
    return shaderName + ".tga";
}

void setName(char (&field)[64], const std::string& name) {
    std::memset(field, 0, sizeof(field));
    std::memcpy(field, name.data(), std::min(name.size(), sizeof(field) - 1));
}

} // namespace

std::string shaderDirectiveText(const std::string& keyword, const std::vector<std::string>& args) {
    return directiveLine(keyword, args);
}

std::string implicitImageName(const std::string& shaderName) {
    return implicitImage(shaderName);
}

std::string ExternalLightmapPaths::imageName(int page) const {
    char file[32];
    std::snprintf(file, sizeof(file), "lm_%04d.tga", page);
    return lightmapFolder + "/" + file;
}

ExternalLightmapPaths externalLightmapPaths(const std::string& outputPath, const std::string& lightmapDir) {
    ExternalLightmapPaths p;
    const fs::path output = fs::absolute(outputPath);
    p.mapName = output.stem().string();
    const fs::path folder = output.parent_path();
    p.gameFolder = folder.filename() == "maps" ? folder.parent_path() : folder;
    std::string dir = lightmapDir.empty() ? "maps/" + p.mapName : lightmapDir;
    std::replace(dir.begin(), dir.end(), '\\', '/');
    while (!dir.empty() && dir.back() == '/')
        dir.pop_back();
    while (!dir.empty() && dir.front() == '/')
        dir.erase(dir.begin());
    p.lightmapFolder = dir;
    p.scriptPath = p.gameFolder / "scripts" / ("q3map2_" + p.mapName + ".shader");
    return p;
}

std::string shaderTextHash(const std::string& text) {
    // Two 64-bit FNV-1a passes with different offsets, each finished by a 64-bit mix.
    auto pass = [&](uint64_t h) { return sampling::fmix64(sampling::fnv1a64(h, text.data(), text.size())); };
    char out[33];
    std::snprintf(out, sizeof(out), "%016llX%016llX", (unsigned long long)pass(sampling::kFnvOffset),
                  (unsigned long long)pass(0x84222325cbf29ce4ull));
    return out;
}

std::string externalShaderText(const bsp::ShaderDef* shader, const std::string& shaderName,
                               const std::string& generatedName, const std::string& lightmapImage,
                               bool& usesLightmap) {
    usesLightmap = false;
    std::string body;
    body += "{ // q3light: " + shaderName + " with its lightmap in " + lightmapImage + "\n";
    body += "\t" + directiveLine(kBaseShaderKeyword, {shaderName}) + "\n";
    auto lightmapStage = [&](std::string& out) {
        out += "\t{\n\t\tmap " + lightmapImage + "\n\t\trgbGen identity\n\t\ttcGen lightmap\n\t}\n";
    };
    if (!shader) {
        usesLightmap = true;
        lightmapStage(body);
        body += "\t{\n\t\tmap " + implicitImage(shaderName) +
                "\n\t\tblendFunc GL_DST_COLOR GL_ZERO\n\t\trgbGen identity\n\t}\n";
    } else {
        for (const bsp::ShaderDirective& d : shader->directives)
            if (d.keyword != kBaseShaderKeyword) body += "\t" + directiveLine(d.keyword, d.args) + "\n";
        for (const bsp::ShaderStage& stage : shader->stages) {
            body += "\t{\n";
            bool replaced = false, hasTcGen = false;
            for (const bsp::ShaderDirective& d : stage.directives) {
                if (isLightmapMap(d)) {
                    std::vector<std::string> args = d.args;
                    args[0] = lightmapImage;
                    body += "\t\t" + directiveLine(d.keyword, args) + "\n";
                    replaced = true;
                    continue;
                }
                if (d.keyword == "tcgen" || d.keyword == "texgen") hasTcGen = true;
                body += "\t\t" + directiveLine(d.keyword, d.args) + "\n";
            }
            if (replaced && !hasTcGen) body += "\t\ttcGen lightmap\n";
            usesLightmap = usesLightmap || replaced;
            body += "\t}\n";
        }
    }
    body += "}\n";
    return generatedName + "\n" + body;
}

ExternalLightmapStats storeExternalLightmaps(bsp::Bsp& bsp, const Scene& scene, int side,
                                             const std::vector<std::vector<uint8_t>>& pages,
                                             const std::vector<int>& lightPageOfSurface,
                                             const ExternalLightmapPaths& paths) {
    ExternalLightmapStats stats;
    const fs::path imageFolder = paths.gameFolder / paths.lightmapFolder;
    std::error_code ec;
    fs::create_directories(imageFolder, ec);
    if (ec)
        throw bsp::FormatError(imageFolder.string(), "cannot create the lightmap folder: " + ec.message());
    for (size_t n = 0; n < pages.size(); ++n) {
        const fs::path file = paths.gameFolder / paths.imageName(int(n));
        // Through a temporary name, so a reader never sees half an image.
        const fs::path temporary = file.string() + ".tmp.tga";
        bsp::writeImage(temporary.string(), side, side, 3, pages[n]);
        fs::rename(temporary, file, ec);
        if (ec) throw bsp::FormatError(file.string(), "cannot write: " + ec.message());
        ++stats.images;
    }
    // Pages left over from an earlier, larger compile would only confuse: remove lm_NNNN.tga beyond the last.
    const std::regex pagePattern("lm_([0-9]{4})\\.tga");
    for (const fs::directory_entry& entry : fs::directory_iterator(imageFolder, ec)) {
        std::smatch match;
        const std::string name = entry.path().filename().string();
        if (std::regex_match(name, match, pagePattern) && std::stoul(match[1].str()) >= pages.size())
            fs::remove(entry.path(), ec);
    }

    // One generated shader per (shader lump entry, light page).
    std::map<std::pair<int, int>, int> generatedEntry; // (shaderNum, page) → new shader lump index, -1: keep
    std::string script = "// Custom shaders for " + paths.mapName +
                         ".bsp: its external lightmaps\n"
                         "// Generated by q3light " Q3LIGHT_VERSION "; overwritten on every compile.\n\n";
    std::set<std::string> written;
    for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
        const int page = i < lightPageOfSurface.size() ? lightPageOfSurface[i] : -1;
        bsp::Surface& s = bsp.surfaces[i];
        if (page < 0) continue;
        const auto key = std::make_pair(int(s.shaderNum), page);
        auto found = generatedEntry.find(key);
        if (found == generatedEntry.end()) {
            const bsp::Shader original = bsp.shaders[size_t(s.shaderNum)];
            const std::string originalName = original.nameString();
            bool usesLightmap = false;
            const std::string probe = externalShaderText(scene.materials[i].shader, originalName, "",
                                                         paths.imageName(page), usesLightmap);
            int entry = -1;
            if (usesLightmap) {
                const std::string name = paths.mapName + "/" + shaderTextHash(probe);
                if (name.size() >= sizeof(original.name))
                    throw bsp::FormatError(paths.scriptPath.string(),
                                           "generated shader name too long: " + name);
                bool unused = false;
                const std::string text = externalShaderText(scene.materials[i].shader, originalName, name,
                                                            paths.imageName(page), unused);
                if (written.insert(name).second) {
                    script += text + "\n";
                    ++stats.shaders;
                }
                bsp::Shader record = original;
                setName(record.name, name);
                entry = int(bsp.shaders.size());
                bsp.shaders.push_back(record);
            }
            found = generatedEntry.emplace(key, entry).first;
        }
        if (found->second >= 0) s.shaderNum = found->second;
        s.lightmapNum = bsp::kLightmapByVertex;
    }
    fs::create_directories(paths.scriptPath.parent_path(), ec);
    if (ec) throw bsp::FormatError(paths.scriptPath.string(), "cannot create the folder: " + ec.message());
    bsp::writeFileAtomic(
        paths.scriptPath.string(),
        std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(script.data()), script.size()));
    bsp.lightmaps.clear();
    return stats;
}

int restoreBaseShaders(bsp::Bsp& bsp, const bsp::ShaderLibrary& shaders) {
    auto baseOf = [&](int shaderNum) -> std::string {
        const bsp::ShaderDef* def = shaders.find(bsp.shaders[size_t(shaderNum)].nameString());
        if (!def || def->sourceFile.rfind(kScriptPrefix, 0) != 0) return "";
        const bsp::ShaderDirective* base = def->find(kBaseShaderKeyword);
        return base && !base->args.empty() ? base->args[0] : "";
    };
    std::vector<std::string> baseName(bsp.shaders.size());
    bool any = false;
    for (size_t n = 0; n < bsp.shaders.size(); ++n) {
        baseName[n] = baseOf(int(n));
        any = any || !baseName[n].empty();
    }
    if (!any) return 0;

    // Repoint the surfaces: to an existing entry of the base shader with the same flags, else a new one.
    int restored = 0;
    for (bsp::Surface& s : bsp.surfaces) {
        const std::string& base = baseName[size_t(s.shaderNum)];
        if (base.empty()) continue;
        const bsp::Shader generated = bsp.shaders[size_t(s.shaderNum)];
        int target = -1;
        for (size_t n = 0; n < bsp.shaders.size() && target < 0; ++n)
            if (baseName[n].empty() && lowerCase(bsp.shaders[n].nameString()) == lowerCase(base) &&
                bsp.shaders[n].surfaceFlags == generated.surfaceFlags &&
                bsp.shaders[n].contentFlags == generated.contentFlags)
                target = int(n);
        if (target < 0) {
            bsp::Shader record = generated;
            setName(record.name, base);
            target = int(bsp.shaders.size());
            bsp.shaders.push_back(record);
            baseName.push_back("");
        }
        s.shaderNum = target;
        ++restored;
    }

    // Drop generated entries nothing refers to, renumbering the references.
    std::vector<uint8_t> used(bsp.shaders.size(), 0);
    for (const bsp::Surface& s : bsp.surfaces)
        used[size_t(s.shaderNum)] = 1;
    for (const bsp::Brush& b : bsp.brushes)
        used[size_t(b.shaderNum)] = 1;
    for (const bsp::BrushSide& s : bsp.brushSides)
        if (s.shaderNum >= 0) used[size_t(s.shaderNum)] = 1;
    std::vector<int32_t> newIndex(bsp.shaders.size(), -1);
    std::vector<bsp::Shader> kept;
    for (size_t n = 0; n < bsp.shaders.size(); ++n) {
        if (!baseName[n].empty() && !used[n]) continue;
        newIndex[n] = int32_t(kept.size());
        kept.push_back(bsp.shaders[n]);
    }
    bsp.shaders = std::move(kept);
    for (bsp::Surface& s : bsp.surfaces)
        s.shaderNum = newIndex[size_t(s.shaderNum)];
    for (bsp::Brush& b : bsp.brushes)
        b.shaderNum = newIndex[size_t(b.shaderNum)];
    for (bsp::BrushSide& s : bsp.brushSides)
        if (s.shaderNum >= 0) s.shaderNum = newIndex[size_t(s.shaderNum)];
    spdlog::info("{} surfaces went back from generated external-lightmap shaders to their own", restored);
    return restored;
}

} // namespace q3l
