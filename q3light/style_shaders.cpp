#include "q3light/style_shaders.h"

#include <cctype>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>

#include <spdlog/spdlog.h>

#include "bsp/error.h"
#include "bsp/image.h"

namespace q3l {

namespace fs = std::filesystem;

namespace {

constexpr const char* kDefaultRgbGen = "wave noise 0.5 1 0 5.37"; // q3map2's flicker

std::string lowerCase(std::string text) {
    for (char& c : text)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return text;
}

bool isStyleMarker(const std::string& keyword) {
    return keyword == "q3map_stylemarker" || keyword == "q3map_stylemarker2";
}

bool readsLightmap(const bsp::ShaderStage& stage) {
    for (const bsp::ShaderDirective& d : stage.directives)
        if ((d.keyword == "map" || d.keyword == "clampmap") && !d.args.empty() &&
            lowerCase(d.args[0]) == "$lightmap")
            return true;
    return false;
}

std::string stageText(const bsp::ShaderStage& stage) {
    std::string out = "\t{\n";
    for (const bsp::ShaderDirective& d : stage.directives)
        out += "\t\t" + shaderDirectiveText(d.keyword, d.args) + "\n";
    return out + "\t}\n";
}

void setName(char (&field)[64], const std::string& name) {
    std::memset(field, 0, sizeof(field));
    std::memcpy(field, name.data(), std::min(name.size(), sizeof(field) - 1));
}

} // namespace

std::string StyleWaves::rgbGenOf(int style) const {
    const auto it = rgbGen.find(style);
    return it == rgbGen.end() || it->second.empty() ? kDefaultRgbGen : it->second;
}

std::string StyleWaves::alphaGenOf(int style) const {
    const auto it = alphaGen.find(style);
    return it == alphaGen.end() ? "" : it->second;
}

StyleWaves styleWaves(const std::vector<bsp::Entity>& entities) {
    StyleWaves waves;
    for (const bsp::Entity& e : entities) {
        if (e.classname() != "worldspawn") continue;
        for (int style = 1; style <= 254; ++style) {
            const std::string key = "_style" + std::to_string(style);
            if (e.has(key + "rgbgen")) waves.rgbGen[style] = e.get(key + "rgbgen");
            if (e.has(key + "alphagen")) waves.alphaGen[style] = e.get(key + "alphagen");
        }
        break;
    }
    return waves;
}

std::string styleStagesText(std::span<const SurfaceStyleLayer> layers, int pageSize, bool depthEqual,
                            const StyleWaves& waves, const std::vector<std::string>& pageImage) {
    std::string out = "\n\t// Q3Map2 custom lightstyle stage(s)\n";
    for (const SurfaceStyleLayer& l : layers) {
        const std::string image =
            l.layer.page == l.steady.page ? std::string("$lightmap") : pageImage[size_t(l.layer.page)];
        out += "\t{\n\t\tmap " + image + "\n\t\tblendFunc GL_SRC_ALPHA GL_ONE\n";
        if (depthEqual) out += "\t\tdepthFunc equal\n";
        out += "\t\trgbGen " + waves.rgbGenOf(l.style) + " // style " + std::to_string(l.style) + "\n";
        if (const std::string alpha = waves.alphaGenOf(l.style); !alpha.empty())
            out += "\t\talphaGen " + alpha + " // style " + std::to_string(l.style) + "\n";
        out += "\t\ttcGen lightmap\n";
        // The surface's lightmap coordinates address the steady lightmap: shift them onto the layer.
        if (l.layer.x != l.steady.x || l.layer.y != l.steady.y) {
            char shift[96];
            std::snprintf(shift, sizeof shift, "\t\ttcMod transform 1 0 0 1 %1.5f %1.5f\n",
                          double(l.layer.x - l.steady.x) / pageSize,
                          double(l.layer.y - l.steady.y) / pageSize);
            out += shift;
        }
        out += "\t}\n";
    }
    return out;
}

std::optional<std::string> styledShaderBody(const bsp::ShaderDef* shader, const std::string& shaderName,
                                            const std::string& stages) {
    std::string body = "{\n\t" + shaderDirectiveText("q3map_baseShader", {shaderName}) + "\n";
    if (!shader) {
        // The engine's implicit shader, with q3map2's marker after the lightmap stage.
        body += "\t{\n\t\tmap $lightmap\n\t\trgbGen identity\n\t}\n" + stages + "\t{\n\t\tmap " +
                implicitImageName(shaderName) +
                "\n\t\tblendFunc GL_DST_COLOR GL_ZERO\n\t\trgbGen identity\n\t}\n";
        return body + "}\n";
    }
    if (!shader->find("q3map_stylemarker") && !shader->find("q3map_stylemarker2")) return std::nullopt;
    for (const bsp::ShaderDirective& d : shader->directives)
        if (!isStyleMarker(d.keyword) && d.keyword != "q3map_baseshader")
            body += "\t" + shaderDirectiveText(d.keyword, d.args) + "\n";
    // The parsed shader keeps no place for a global directive among the stages: the marker is taken to
    // follow the last stage that reads $lightmap (where q3map2's documentation puts it), else the end.
    size_t after = shader->stages.size();
    for (size_t k = 0; k < shader->stages.size(); ++k)
        if (readsLightmap(shader->stages[k])) after = k + 1;
    for (size_t k = 0; k < shader->stages.size(); ++k) {
        body += stageText(shader->stages[k]);
        if (k + 1 == after) body += stages;
    }
    if (after == 0) body += stages;
    return body + "}\n";
}

StyleStoreStats storeStyleShaders(bsp::Bsp& bsp, const Scene& scene, int side,
                                  const std::vector<std::vector<uint8_t>>& pages,
                                  const std::vector<int>& stylePages,
                                  const std::map<int, std::vector<SurfaceStyleLayer>>& layersOfSurface,
                                  const StyleWaves& waves, const ExternalLightmapPaths& paths) {
    StyleStoreStats stats;
    std::vector<std::string> pageImage(pages.size());
    std::error_code ec;
    const fs::path imageFolder = paths.gameFolder / paths.lightmapFolder;
    if (!stylePages.empty()) {
        fs::create_directories(imageFolder, ec);
        if (ec) throw bsp::FormatError(imageFolder.string(), "cannot create the folder: " + ec.message());
    }
    for (size_t n = 0; n < stylePages.size(); ++n) {
        const int page = stylePages[n];
        pageImage[size_t(page)] = paths.imageName(int(n));
        const fs::path file = paths.gameFolder / pageImage[size_t(page)];
        const fs::path temporary = file.string() + ".tmp.tga";
        bsp::writeImage(temporary.string(), side, side, 3, pages[size_t(page)]);
        fs::rename(temporary, file, ec);
        if (ec) throw bsp::FormatError(file.string(), "cannot write: " + ec.message());
        ++stats.images;
    }

    std::string script = "// Custom shaders for " + paths.mapName +
                         ".bsp: its light styles\n"
                         "// Generated by q3light " Q3LIGHT_VERSION "; overwritten on every compile.\n\n";
    std::map<std::string, int> entryOfName; // generated shader name → its shader lump entry
    for (const auto& [surface, layers] : layersOfSurface) {
        bsp::Surface& s = bsp.surfaces[size_t(surface)];
        const bsp::Shader original = bsp.shaders[size_t(s.shaderNum)];
        const bsp::ShaderDef* def = scene.materials[size_t(surface)].shader;
        const bool depthEqual = def && def->find("q3map_stylemarker2");
        const std::string stages = styleStagesText(layers, side, depthEqual, waves, pageImage);
        const std::optional<std::string> body = styledShaderBody(def, original.nameString(), stages);
        if (!body) continue;
        const std::string name = paths.mapName + "/" + shaderTextHash(*body);
        if (name.size() >= sizeof(original.name))
            throw bsp::FormatError(paths.scriptPath.string(), "generated shader name too long: " + name);
        auto found = entryOfName.find(name);
        if (found == entryOfName.end()) {
            script += name + "\n" + *body + "\n";
            bsp::Shader record = original;
            setName(record.name, name);
            found = entryOfName.emplace(name, int(bsp.shaders.size())).first;
            bsp.shaders.push_back(record);
            ++stats.shaders;
        }
        s.shaderNum = found->second;
        ++stats.surfaces;
    }
    if (stats.shaders == 0) return stats;
    fs::create_directories(paths.scriptPath.parent_path(), ec);
    if (ec) throw bsp::FormatError(paths.scriptPath.string(), "cannot create the folder: " + ec.message());
    bsp::writeFileAtomic(
        paths.scriptPath.string(),
        std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(script.data()), script.size()));
    return stats;
}

} // namespace q3l
