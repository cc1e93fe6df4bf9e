#include "scene_file.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace q3view {

namespace {

constexpr float kQ3Map2PointScale = 7500.0f; // q3map2's pointScale: photons per unit of "light"
constexpr float kDefaultEntityLight = 300.0f;

using Json = nlohmann::json;

glm::vec3 toVec3(const Json& value, const std::string& key) {
    if (!value.is_array() || value.size() != 3 || !value[0].is_number() || !value[1].is_number() ||
        !value[2].is_number())
        throw std::runtime_error("\"" + key + "\" must be an array of 3 numbers");
    return {value[0].get<float>(), value[1].get<float>(), value[2].get<float>()};
}

float toFloat(const Json& value, const std::string& key) {
    if (!value.is_number()) throw std::runtime_error("\"" + key + "\" must be a number");
    return value.get<float>();
}

// Reads object[key] into `target` when present.
void readFloat(const Json& object, const char* key, float& target) {
    if (object.contains(key)) target = toFloat(object[key], key);
}
void readVec3(const Json& object, const char* key, glm::vec3& target) {
    if (object.contains(key)) target = toVec3(object[key], key);
}
void readBool(const Json& object, const char* key, bool& target) {
    if (!object.contains(key)) return;
    if (!object[key].is_boolean())
        throw std::runtime_error(std::string("\"") + key + "\" must be true or false");
    target = object[key].get<bool>();
}

void requireObject(const Json& value, const std::string& key) {
    if (!value.is_object()) throw std::runtime_error("\"" + key + "\" must be an object");
}

PointLight lightFromJson(const Json& object) {
    requireObject(object, "lights[]");
    PointLight light;
    if (!object.contains("origin")) throw std::runtime_error("a light needs \"origin\"");
    readVec3(object, "origin", light.position);
    readVec3(object, "color", light.color);
    readFloat(object, "intensity", light.intensity);
    readVec3(object, "attenuation", light.attenuation);
    readBool(object, "followCamera", light.followCamera);
    return light;
}

void checkMaterial(const Material& material) {
    if (!(material.shininess > 0.0f)) throw std::invalid_argument("material n must be > 0");
}

void checkFog(const FogParams& fog) {
    if (!(fog.farDistance > fog.nearDistance)) throw std::invalid_argument("fog needs dB > dA");
}

} // namespace

std::vector<float> parseNumbers(std::string_view text, std::string_view what) {
    std::vector<float> numbers;
    size_t position = 0;
    while (position < text.size()) {
        while (position < text.size() &&
               (text[position] == ' ' || text[position] == '\t' || text[position] == ','))
            ++position;
        if (position >= text.size()) break;
        size_t end = position;
        while (end < text.size() && text[end] != ' ' && text[end] != '\t' && text[end] != ',')
            ++end;
        float value = 0.0f;
        const std::string_view token = text.substr(position, end - position);
        // from_chars rejects a leading '+'; accept it as people write it.
        const std::string_view digits = token.starts_with('+') ? token.substr(1) : token;
        const auto [last, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
        if (error != std::errc() || last != digits.data() + digits.size())
            throw std::invalid_argument(std::string(what) + ": '" + std::string(token) + "' is not a number");
        numbers.push_back(value);
        position = end;
    }
    return numbers;
}

PointLight parseLightSpec(std::string_view spec) {
    const std::vector<float> n = parseNumbers(spec, "--light");
    if (n.size() != 3 && n.size() != 6 && n.size() != 7 && n.size() != 10)
        throw std::invalid_argument("--light takes \"x y z [r g b [intensity [c1 c2 c3]]]\", got " +
                                    std::to_string(n.size()) + " numbers");
    PointLight light;
    light.position = {n[0], n[1], n[2]};
    if (n.size() >= 6) light.color = {n[3], n[4], n[5]};
    if (n.size() >= 7) light.intensity = n[6];
    if (n.size() >= 10) light.attenuation = {n[7], n[8], n[9]};
    return light;
}

Material parseMaterialSpec(std::string_view spec, const Material& base) {
    const std::vector<float> n = parseNumbers(spec, "--material");
    if (n.size() != 4) throw std::invalid_argument("--material takes \"Ka Kd Ks n\"");
    Material material = base;
    material.ka = n[0];
    material.kd = n[1];
    material.ks = n[2];
    material.shininess = n[3];
    checkMaterial(material);
    return material;
}

FogParams parseFogSpec(std::string_view spec, const FogParams& base) {
    const std::vector<float> n = parseNumbers(spec, "--fog-params");
    if (n.size() != 4 && n.size() != 7)
        throw std::invalid_argument("--fog-params takes \"SA SB dA dB [r g b]\"");
    FogParams fog = base;
    fog.enabled = true;
    fog.nearScale = n[0];
    fog.farScale = n[1];
    fog.nearDistance = n[2];
    fog.farDistance = n[3];
    if (n.size() == 7) fog.color = {n[4], n[5], n[6]};
    checkFog(fog);
    return fog;
}

SceneDescription parseSceneFile(std::string_view json, const std::string& name,
                                const RenderSettings& defaults) {
    SceneDescription scene{defaults, std::nullopt};
    try {
        const Json root = Json::parse(json.begin(), json.end());
        requireObject(root, "scene");
        RenderSettings& settings = scene.settings;
        if (root.contains("mode")) {
            if (!root["mode"].is_string()) throw std::runtime_error("\"mode\" must be a string");
            settings.mode = parseViewMode(root["mode"].get<std::string>());
        }
        if (root.contains("camera")) {
            const Json& camera = root["camera"];
            requireObject(camera, "camera");
            Camera result;
            if (!camera.contains("origin")) throw std::runtime_error("\"camera\" needs \"origin\"");
            readVec3(camera, "origin", result.position);
            readFloat(camera, "yaw", result.yaw);
            readFloat(camera, "pitch", result.pitch);
            readFloat(camera, "fov", result.fovX);
            scene.camera = result;
        }
        if (root.contains("material")) {
            const Json& material = root["material"];
            requireObject(material, "material");
            readFloat(material, "ka", settings.material.ka);
            readFloat(material, "kd", settings.material.kd);
            readFloat(material, "ks", settings.material.ks);
            readFloat(material, "n", settings.material.shininess);
            readVec3(material, "specularColor", settings.material.specularColor);
            checkMaterial(settings.material);
        }
        readVec3(root, "ambient", settings.ambient);
        readBool(root, "wireframe", settings.wireframe);
        if (root.contains("lights")) {
            if (!root["lights"].is_array()) throw std::runtime_error("\"lights\" must be an array");
            settings.lights.clear();
            for (const Json& light : root["lights"])
                settings.lights.push_back(lightFromJson(light));
        }
        if (root.contains("fog")) {
            const Json& fog = root["fog"];
            requireObject(fog, "fog");
            settings.fog.enabled = true;
            readBool(fog, "enabled", settings.fog.enabled);
            readFloat(fog, "nearScale", settings.fog.nearScale);
            readFloat(fog, "farScale", settings.fog.farScale);
            readFloat(fog, "near", settings.fog.nearDistance);
            readFloat(fog, "far", settings.fog.farDistance);
            readVec3(fog, "color", settings.fog.color);
            checkFog(settings.fog);
        }
    } catch (const Json::exception& error) {
        throw std::runtime_error(name + ": " + error.what());
    } catch (const std::exception& error) {
        throw std::runtime_error(name + ": " + error.what());
    }
    return scene;
}

SceneDescription readSceneFile(const std::string& path, const RenderSettings& defaults) {
    std::ifstream file(path, std::ios::binary);
    if (!file) throw std::runtime_error(path + ": cannot read the scene file");
    std::ostringstream text;
    text << file.rdbuf();
    return parseSceneFile(text.str(), path, defaults);
}

std::vector<PointLight> lightsFromMap(const bsp::MapFile& map) {
    std::vector<PointLight> lights;
    for (const bsp::MapEntity* entity : map.lights()) {
        PointLight light;
        light.position = entity->entity.getVec3("origin").value_or(glm::vec3(0.0f));
        light.color = entity->entity.getColor("_color").value_or(glm::vec3(1.0f));
        // q3map2 normalises the colour so its largest channel is 1.
        const float largest = std::max({light.color.r, light.color.g, light.color.b});
        light.color = largest > 0.0f ? light.color / largest : glm::vec3(1.0f);
        const float value = entity->entity.getFloat("light").value_or(kDefaultEntityLight);
        light.intensity = 1.0f;
        light.attenuation = {0.0f, 0.0f, value > 0.0f ? 255.0f / (kQ3Map2PointScale * value) : 1.0f};
        lights.push_back(light);
    }
    return lights;
}

} // namespace q3view
