#include "q3light/options.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include <CLI/CLI.hpp>

namespace q3l {

namespace {

// q3map2 spells long options with one dash. CLI11 wants two: rewrite "-name" to "--name" unless the
// argument is a negative number or a single-letter flag.
std::vector<std::string> normalizeArguments(int argc, char** argv) {
    std::vector<std::string> out;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        const bool singleDashWord = a.size() > 2 && a[0] == '-' && a[1] != '-' &&
                                    (std::isalpha(static_cast<unsigned char>(a[1])) || a[1] == '_');
        out.push_back(singleDashWord ? "-" + a : a);
    }
    return out;
}

std::string replaceExtension(const std::string& path, const std::string& extension) {
    return std::filesystem::path(path).replace_extension(extension).string();
}

struct Parser {
    CLI::App app{"q3light: the Quake 3 light compiler (drop-in for q3map2 -light)", "q3light"};
    LightOptions o;
    std::vector<float> backsplash;
    // Factors on q3map2's defaults (LightOptions holds the products).
    float pointFactor = 1.0f, areaFactor = 1.0f, skyFactor = 1.0f, scaleFactor = 1.0f, bounceFactor = 1.0f;
    std::string gameName;
    bool modeLight = false;
    bool keepLights = false;
    // Accepted q3map2 options whose effect this version does not implement.

    Parser() {
        app.set_help_flag("--help,-h", "Print this help and exit");
        app.add_option("input", o.input, "The map: maps/foo.map or maps/foo.bsp")->required();
        app.add_flag("--light", modeLight, "Light stage (accepted for q3map2 compatibility; always on)");
        app.add_option("--output", o.outputPath, "Write the lit BSP here instead of over the input");
        app.add_option("--fs_basepath", o.basePaths, "Game base path (repeatable)")
            ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
        app.add_option("--fs_basegame", o.baseGame, "Base game folder (baseq3, baseoa)");
        app.add_option("--fs_game", o.game, "Mod folder searched before the base game");
        app.add_option("--game", gameName, "quake3 (baseq3) or openarena (baseoa)");
        app.add_flag("--fast", o.fast, "Tighter light envelopes: faster, slightly darker far away");
        app.add_flag("--faster", o.faster, "As -fast, and coarser area-light sampling");
        app.add_option("--super", o.super, "N×N supersamples per luxel")->check(CLI::Range(1, 16));
        app.add_option("--samples", o.samples, "N×N adaptive subsamples at shadow edges")->check(CLI::Range(1, 16));
        app.add_flag("--filter", o.filter, "3×3 Gaussian blur of the lightmaps");
        app.add_flag("--patchshadows", o.patchShadows, "Curved patches cast shadows");
        app.add_option("--samplesize", o.sampleSize, "Default luxel size, map units")
            ->check(CLI::Range(1.0f, 1024.0f));
        app.add_option("--minsamplesize", o.minSampleSize, "Smallest luxel size, map units")
            ->check(CLI::Range(0.125f, 1024.0f));
        app.add_option("--samplescale", o.sampleScale, "Multiply every surface's luxel size")
            ->check(CLI::Range(0.01f, 1024.0f));
        app.add_option("--lightmapsize", o.lightmapSize,
                       "Lightmap page size, a power of two >= 128 (128; larger pages are stored externally)")
            ->check(CLI::Validator(
                [](const std::string& text) -> std::string {
                    const long size = std::strtol(text.c_str(), nullptr, 10);
                    if (size < 128 || size > 8192 || (size & (size - 1)) != 0)
                        return "lightmap size must be a power of two from 128 to 8192";
                    return "";
                },
                "POW2"));
        app.add_flag("--nocollapse", o.noCollapse, "Never share identical lightmaps (q3light never does)");
        app.add_option("--approx", o.approx,
                       "Vertex light planar surfaces whose lightmap it matches within N")
            ->check(CLI::Range(0, 255));
        app.add_flag("--dirty", o.dirty, "Dirt mapping: darken light in corners and crevices");
        app.add_option("--dirtdepth", o.dirtDepth, "Dirt ray length, map units (128)")
            ->check(CLI::Range(1.0f, 1e5f));
        app.add_option("--dirtscale", o.dirtScale, "Dirt amount scale (1)")->check(CLI::Range(0.0f, 100.0f));
        app.add_option("--dirtgain", o.dirtGain, "Dirt exponent; lower is stronger (1)")
            ->check(CLI::Range(0.01f, 100.0f));
        app.add_option("--dirtmode", o.dirtMode, "Dirt rays: 0 ordered, 1 jittered")->check(CLI::Range(0, 1));
        app.add_flag("--floodlight", o.floodlight, "Floodlight: occluded uniform light from all directions");
        app.add_flag("--external", o.external,
                     "Store lightmaps as maps/<map>/lm_NNNN.tga with a generated shader");
        app.add_option("--lightmapdir", o.lightmapDir,
                       "External lightmap folder, relative to the game folder");
        app.add_flag("!--no-seams", o.seams,
                     "Do not stitch the luxels that surfaces share along their edges");
        app.add_flag("--deluxe", o.deluxe,
                     "Deluxe maps: the dominant light direction after each lightmap page");
        app.add_option("--deluxemode", o.deluxeMode, "Deluxe directions: 0 world space, 1 tangent space")
            ->check(CLI::Range(0, 1));
        // As in q3map2, the scales multiply the defaults (-pointscale 2: 15000 photons per unit of "light").
        app.add_option("--pointscale,--point", pointFactor, "Multiply point lights' photons (7500 per 'light' unit)");
        app.add_option("--areascale,--area", areaFactor, "Multiply area lights' scale (0.25)");
        app.add_option("--skyscale,--sky", skyFactor, "Multiply sun and sky light");
        app.add_option("--scale", scaleFactor, "Multiply all light: point, area, sky and bounce");
        app.add_option("--backsplash", backsplash, "Area-light backsplash fraction and distance")->expected(2);
        app.add_option("--bounce", o.bounce, "Radiosity bounces (0: none)")->check(CLI::Range(0, 1000));
        app.add_option("--bouncescale", bounceFactor, "Multiply the bounce scale (0.25; 1.81333 makes r = rho)");
        app.add_option("--bouncerays", o.bounceRays, "First-bounce rays per patch (64; 32 with -fast)")->check(CLI::Range(1, 1 << 20));
        app.add_option("--bouncepatch", o.bouncePatch, "Radiosity patch size, map units (16)")
            ->check(CLI::Range(1.0f, 4096.0f));
        app.add_flag("--bouncegrid", o.bounceGrid, "Add bounced light to the light grid");
        app.add_flag_callback("--shade", [this] { if (o.shadeAngle == 0.0f) o.shadeAngle = 179.0f; },
                              "Smooth the normals of every surface (as -shadeangle 179)");
        app.add_option("--shadeangle", o.shadeAngle, "Smooth normals across edges under this angle, degrees")
            ->check(CLI::Range(0.0f, 180.0f));
        app.add_option("--gamma", o.gamma, "Lightmap gamma")->check(CLI::PositiveNumber);
        app.add_option("--compensate", o.compensate, "Divide lightmaps by this after gamma")
            ->check(CLI::PositiveNumber);
        app.add_option("--exposure", o.exposure, "Exposure curve instead of clamping (0: off)");
        app.add_flag("--nogrid", o.noGrid, "Do not compute the light grid");
        app.add_flag("--novertex", o.noVertex, "Do not compute vertex light");
        app.add_flag("--nolm", o.noLightmaps, "Do not compute lightmaps");
        app.add_flag("!--no-backup", o.backup, "Do not keep the overwritten BSP as FILE.bsp.bak");
        app.add_flag("--keeplights", keepLights, "Keep light entities in the BSP (as worldspawn _keepLights)");
        app.add_option("--threads", o.threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
        app.add_flag("--v,-v", o.verbose, "Verbose: counts of skipped work, per-phase details");

        // CLI::Range lets NaN through (every comparison with it is false); no float option takes one.
        const CLI::Validator finite(
            [](std::string& text) -> std::string {
                char* end = nullptr;
                const double value = std::strtod(text.c_str(), &end);
                if (end != text.c_str() && !std::isfinite(value)) return "'" + text + "' is not a finite number";
                return "";
            },
            "FINITE");
        for (const char* name : {"--samplesize", "--minsamplesize", "--samplescale", "--dirtdepth", "--dirtscale",
                                 "--dirtgain", "--pointscale", "--areascale", "--skyscale", "--scale",
                                 "--backsplash", "--bouncescale", "--bouncepatch", "--shadeangle", "--gamma",
                                 "--compensate", "--exposure"})
            app.get_option(name)->check(finite);

        // Accepted so Radiant build menus keep working; each is named in a warning when used.
        for (const char* flag : {"--cheap", "--cheapgrid", "--nostyles",
                                 "--randomsamples", "--sunonly", "--lomem", "--smooth", "--fastbounce",
                                 "--fastgrid", "--nofastpoint", "--normalmap", "--trisoup", "--debug"}) {
            app.add_flag_callback(
                flag, [this, flag] { o.unimplemented.push_back(std::string(flag + 1)); },
                "(accepted; not implemented yet)");
        }
        for (const char* option : {"--lightanglehl", "--debugsamplesize"}) {
            app.add_option_function<std::string>(
                option, [this, option](const std::string& v) {
                    o.unimplemented.push_back(std::string(option + 1) + " " + v);
                },
                "(accepted; not implemented yet)");
        }
    }
};

} // namespace

std::string lightUsage() {
    Parser p;
    return p.app.help();
}

std::optional<LightOptions> parseLightOptions(int argc, char** argv) {
    Parser p;
    std::vector<std::string> args = normalizeArguments(argc, argv);
    std::string commandLine;
    for (int i = 1; i < argc; ++i)
        commandLine += (i > 1 ? " " : "") + std::string(argv[i]);
    std::reverse(args.begin(), args.end()); // CLI11 takes them in reverse
    try {
        p.app.parse(args);
    } catch (const CLI::CallForHelp&) {
        std::fputs(p.app.help().c_str(), stdout);
        return std::nullopt;
    } catch (const CLI::ParseError& e) {
        throw std::runtime_error(std::string("q3light: ") + e.what() + " (see q3light --help)");
    }
    LightOptions o = p.o;
    o.commandLine = commandLine;
    o.pointScale *= p.pointFactor;
    o.areaScale *= p.areaFactor;
    o.skyScale *= p.skyFactor;
    o.scale *= p.scaleFactor;
    o.bounceScale *= p.bounceFactor * p.scaleFactor; // q3map2's -scale scales bounced light too
    if (p.backsplash.size() == 2) {
        o.backsplashFraction = p.backsplash[0];
        o.backsplashDistance = p.backsplash[1];
    }
    o.keepLights = p.keepLights;
    if (!p.gameName.empty()) {
        if (p.gameName == "quake3")
            o.baseGame = "baseq3";
        else if (p.gameName == "openarena" || p.gameName == "oa")
            o.baseGame = "baseoa";
        else
            throw std::runtime_error("q3light: unknown -game '" + p.gameName + "' (quake3 or openarena)");
    }
    namespace fs = std::filesystem;
    const std::string ext = fs::path(o.input).extension().string();
    o.bspPath = replaceExtension(o.input, ".bsp");
    o.mapPath = replaceExtension(o.input, ".map");
    if (ext != ".bsp" && ext != ".map" && !ext.empty())
        throw std::runtime_error("q3light: " + o.input + ": expected a .map or .bsp file");
    if (o.outputPath.empty()) o.outputPath = o.bspPath;
    // Pages larger than the BSP's 128 only exist as external images (as in q3map2).
    if (o.lightmapSize != 128) o.external = true;
    // Without -fs_basepath, the game root is two folders above the map (…/baseq3/maps/foo.bsp), as q3map2
    // derives it; the game folder's name becomes the base game unless -fs_basegame says otherwise.
    if (o.basePaths.empty()) {
        const fs::path mapsFolder = fs::absolute(o.bspPath).parent_path();
        if (mapsFolder.filename() == "maps") {
            const fs::path gameFolder = mapsFolder.parent_path();
            o.basePaths.push_back(gameFolder.parent_path().string());
            if (p.app.count("--fs_basegame") == 0 && p.gameName.empty()) o.baseGame = gameFolder.filename().string();
        }
    }
    return o;
}

} // namespace q3l
