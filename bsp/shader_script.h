// Quake 3 shader scripts (scripts/*.shader): every shader with every directive, lossless, plus the
// typed light-compiler properties (q3map_* keywords and surfaceparms) that later stages query.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

namespace bsp {

class FileSystem;

// One line of a shader body: the keyword (lower case) and its arguments as written.
struct ShaderDirective {
    std::string keyword;
    std::vector<std::string> args;
    int line = 0;
};

struct ShaderStage {
    std::vector<ShaderDirective> directives;
    std::string map;           // "map"/"clampmap"/first "animmap" frame; "$lightmap" for lightmap stages
    std::string blendFunc;     // as written, joined by spaces; empty if none
    bool isLightmap() const { return map == "$lightmap"; }
};

struct SunParams {
    glm::vec3 color{1.0f};  // normalised so the largest channel is 1
    float intensity = 0.0f; // 0..255 lightmap units for a surface facing the sun
    float degrees = 0.0f;   // azimuth, degrees
    float elevation = 0.0f; // degrees above the horizon
    float deviance = 0.0f;  // q3map_sunExt: degrees of jitter (soft shadows)
    int samples = 1;        // q3map_sunExt: number of jittered suns
    int style = 0;          // the q3map_lightStyle read before it (q3map2 takes the style then)
};

struct SkyLightParams {
    float value = 0.0f;
    int iterations = 0;
};

struct ShaderDef {
    std::string name;       // lower case, as looked up
    std::string sourceFile; // virtual path of the script
    int line = 0;
    std::vector<ShaderDirective> directives; // global section, in order
    std::vector<ShaderStage> stages;

    // Queried properties, filled by the parser from the directives above.
    std::vector<std::string> surfaceParms;   // lower case
    bool hasSurfaceParm(std::string_view parm) const;
    std::optional<float> surfaceLight;        // q3map_surfacelight
    std::optional<glm::vec3> lightRGB;        // q3map_lightRGB
    std::string lightImage;                   // q3map_lightimage
    std::string editorImage;                  // qer_editorimage
    std::optional<float> lightSubdivide;      // q3map_lightSubdivide
    std::vector<SunParams> suns;              // q3map_sun / q3map_sunExt
    std::optional<SkyLightParams> skyLight;   // q3map_skylight
    std::optional<float> backsplashFraction;  // q3map_backsplash percent / 100
    std::optional<float> backsplashDistance;  //   and its distance, map units
    std::optional<float> bounceScale;         // q3map_bounceScale
    std::optional<int> lightmapSampleSize;    // q3map_lightmapSampleSize
    std::optional<float> shadeAngle;          // q3map_shadeAngle, degrees
    std::optional<float> vertexScale;         // q3map_vertexScale
    std::optional<float> lightmapBrightness;  // q3map_lightmapBrightness
    bool noVertexShadows = false;             // q3map_noVertexShadows
    bool noVertexLight = false;               // q3map_noVertexLight: the light stage leaves vertex colours alone
    bool twoSided = false;                    // cull none / disable / twosided: lit from both sides
    bool noDirty = false;                     // q3map_noDirty
    int lightStyle = 0;                       // q3map_lightStyle: its area lights' style (0: steady)
    int styleMarker = 0;                      // q3map_styleMarker 1, q3map_styleMarker2 2 (else 0)
    bool hasLightmapStage() const;
    // The image the light compiler averages for reflectance/emission colour: lightImage, else the
    // editor image, else the first stage map that is not $lightmap, else the shader name itself.
    std::string colorImage() const;

    // Values of the first directive with this keyword (lower case), or nullptr.
    const ShaderDirective* find(std::string_view keyword) const;
};

struct ShaderParseError {
    std::string file;
    int line = 0;
    std::string message;
};

class ShaderLibrary {
  public:
    // Parses one script's text and adds its shaders (the first definition of a name wins, as in q3map2).
    // Syntax problems are recorded in errors() (file, line) and the parser resynchronises.
    void addScript(std::string_view text, const std::string& sourceFile);
    // Loads every scripts/*.shader the file system lists.
    static ShaderLibrary loadAll(const FileSystem& fs);

    const ShaderDef* find(std::string_view name) const; // case-insensitive, extension-insensitive
    size_t size() const { return shaders_.size(); }
    const std::map<std::string, ShaderDef>& all() const { return shaders_; }
    const std::vector<ShaderParseError>& errors() const { return errors_; }

  private:
    std::map<std::string, ShaderDef> shaders_;
    std::vector<ShaderParseError> errors_;
};

} // namespace bsp
