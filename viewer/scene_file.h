// Dynamic lights, materials and fog from text: the --light / --material / --fog-params strings, JSON scene
// files (--scene; format in docs/viewer.md) and the light entities of a Radiant .map (--map-lights).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "bsp/map_file.h"
#include "camera.h"
#include "lighting.h"

namespace q3view {

// "x y z [r g b [intensity [c1 c2 c3]]]"; colour defaults to white, intensity to 1, c to (1, 0, 0).
// Throws std::invalid_argument on a count other than 3, 6, 7 or 10, or a non-number.
PointLight parseLightSpec(std::string_view spec);
// "Ka Kd Ks n" into `base` (its specular colour is kept). Throws std::invalid_argument.
Material parseMaterialSpec(std::string_view spec, const Material& base = {});
// "SA SB dA dB [r g b]" into `base`, enabling it. Throws std::invalid_argument (also for dB ≤ dA).
FogParams parseFogSpec(std::string_view spec, const FogParams& base = {});
// Whitespace-separated numbers. Throws std::invalid_argument naming `what`.
std::vector<float> parseNumbers(std::string_view text, std::string_view what);

struct SceneDescription {
    RenderSettings settings;
    std::optional<Camera> camera;
};

// A JSON scene: every field optional; present ones replace those of `defaults`. Throws std::runtime_error
// "name: problem" for malformed JSON or values of the wrong type or range.
SceneDescription parseSceneFile(std::string_view json, const std::string& name,
                                const RenderSettings& defaults);
SceneDescription readSceneFile(const std::string& path, const RenderSettings& defaults);

// The map's light entities as dynamic point lights: origin, "_color" (white if absent), and the "light" key
// (300 if absent) as q3map2's inverse-square point light, fatt·Ip = min(1, 7500·light / (255·d²)):
// intensity 1, c = (0, 0, 255 / (7500·light)). Spot and sun parameters are ignored.
std::vector<PointLight> lightsFromMap(const bsp::MapFile& map);

} // namespace q3view
