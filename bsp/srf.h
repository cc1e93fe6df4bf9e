// q3map2's surface extra file (foo.srf) written by the BSP stage: per-surface light settings.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

namespace bsp {

struct SurfaceExtra {
    std::string shader;                 // empty: none given
    std::optional<int> parentSurfaceNum;
    std::optional<int> entityNum;
    std::optional<bool> castShadows;
    std::optional<bool> receiveShadows;
    std::optional<int> sampleSize;      // map units per luxel
    std::optional<float> longestCurve;
    std::optional<glm::vec3> ambientColor;
    std::optional<glm::vec3> lightmapAxis;
    std::optional<int> recvShadows;
};

struct SrfFile {
    SurfaceExtra defaults;              // the "default" block
    std::vector<SurfaceExtra> surfaces; // indexed by BSP surface number; missing entries copy defaults
    // The settings of a surface with the defaults filled in.
    SurfaceExtra resolved(int surfaceNum) const;
};

// Throws FormatError("name: line N: problem").
SrfFile parseSrf(std::string_view text, const std::string& name);
// nullopt when the file does not exist (not an error).
std::optional<SrfFile> readSrfIfPresent(const std::string& path);

} // namespace bsp
