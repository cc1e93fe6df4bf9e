#include "q3light/lights.h"
#include "q3light/colour.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>
#include <glm/trigonometric.hpp>
#include <spdlog/spdlog.h>

#include "bsp/error.h"
#include "q3light/area_lights.h"
#include "q3light/sampling.h"

namespace q3l {

namespace {

bool finite(const glm::vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

glm::vec3 normalizeColor(glm::vec3 c) {
    const float m = std::max({c.x, c.y, c.z});
    return m > 0.0f ? c / m : glm::vec3(1.0f);
}

glm::vec3 sunDirection(float degrees, float elevation) {
    const float az = glm::radians(degrees), el = glm::radians(elevation);
    return glm::normalize(glm::vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)));
}

// `count` directions spread within `deviance` degrees of `axis`, deterministic (golden-angle spiral).
std::vector<glm::vec3> jitteredDirections(const glm::vec3& axis, float devianceDegrees, int count) {
    std::vector<glm::vec3> out;
    if (count <= 1 || devianceDegrees <= 0.0f) return {axis};
    glm::vec3 u, v;
    sampling::upVectorFrame(axis, u, v);
    const float maxAngle = glm::radians(devianceDegrees);
    for (int k = 0; k < count; ++k) {
        const float r = maxAngle * std::sqrt((float(k) + 0.5f) / float(count));
        const float phi = float(k) * 2.39996323f;
        out.push_back(
            glm::normalize(axis * std::cos(r) + (u * std::cos(phi) + v * std::sin(phi)) * std::sin(r)));
    }
    return out;
}

// q3map2's falloff tolerance: with -fast, contributions of point and area lights at or under it are
// dropped.

// More jittered copies than this add shadow rays without a visible change in the penumbra.
constexpr int kMaxSunSamples = 1024;

// `where` names the source in the warning when the sample count is clamped.
void addSun(LightSet& set, const glm::vec3& direction, const glm::vec3& color, float intensity,
            float deviance, int samples, const std::string& where) {
    if (samples > kMaxSunSamples) {
        spdlog::warn("{}: sun with {} samples; using {}", where, samples, kMaxSunSamples);
        samples = kMaxSunSamples;
    }
    const auto dirs = jitteredDirections(direction, deviance, std::max(samples, 1));
    for (const glm::vec3& d : dirs)
        set.suns.push_back({d, color, intensity / float(dirs.size())});
}

} // namespace

std::vector<SunLight> skyDomeSuns(float value, int iterations, const glm::vec3& color,
                                  const SkyProbes* probes) {
    std::vector<SunLight> suns;
    if (value <= 0.0f) return suns;
    iterations = std::max(iterations, 2);
    const int rings = iterations - 1, perRing = 4 * (iterations - 1);
    const int count = rings * perRing + 1;
    const double elevationStep = glm::pi<double>() / 2.0 / double(iterations); // radians
    const double azimuthStep = 2.0 * glm::pi<double>() / double(perRing);
    const float intensity = value / float(count);
    double azimuth = 0.0;
    for (int k = 0; k < rings; ++k) {
        const double elevation = (double(k) + 0.5) * elevationStep;
        for (int j = 0; j < perRing; ++j, azimuth += azimuthStep) {
            const glm::vec3 d(float(std::cos(elevation) * std::cos(azimuth)),
                              float(std::cos(elevation) * std::sin(azimuth)), float(std::sin(elevation)));
            suns.push_back({d, color, intensity});
        }
        azimuth += azimuthStep / double(rings); // each ring turned by a fraction of a step
    }
    // The zenith's sun leans by 0.14° so that its rays are not exactly along an axis: such rays can slip
    // through the T-junction cracks between BSP faces, one way in a packet and the other alone.
    suns.push_back({glm::normalize(glm::vec3(0.0012f, 0.0021f, 1.0f)), color, intensity});
    if (probes) {
        // The dome lies above the horizon: only the probes of the upper half count.
        float largest = 0.0f;
        for (SunLight& sun : suns) {
            sun.color = probes->colour(sun.direction, glm::vec3(0.0f, 0.0f, 1.0f));
            largest = std::max({largest, sun.color.x, sun.color.y, sun.color.z});
        }
        if (largest > 0.0f)
            for (SunLight& sun : suns)
                sun.color /= largest;
    }
    return suns;
}

float angleTerm(float cosTheta, bool halfLambert) {
    if (!halfLambert) return cosTheta;
    if (cosTheta <= 0.001f) return 0.0f;
    const float h = std::min(cosTheta, 1.0f) * 0.5f + 0.5f;
    return h * h;
}

LightSettings lightSettings(const LightOptions& options) {
    LightSettings s;
    s.mapPath = options.mapPath;
    s.photonsPerLightUnit = photonsPerLightUnit(options);
    s.sphericalScale = options.sphericalScale;
    s.extraDistance = std::max(options.extraDist.value(), 0.0f);
    s.spotScale = options.spotScale;
    s.areaLightScale = areaLightScale(options);
    s.skyScale = options.skyScale;
    s.scale = options.scale;
    const QualityTier tier = qualityTier(options);
    s.fast = tier.fast;
    s.areaCutoff = tier.cutoff;
    s.pointCutoff = options.noFastPoint ? s.areaCutoff : falloffTolerance(options);
    s.srgbColours = srgbModes(options).colours;
    s.styles = lightStyles(options);
    s.worldColor = options.worldColor;
    if (srgbModes(options).colours) s.worldColor = linearFromSrgb(s.worldColor);
    s.ambient = options.ambient;
    s.minLight = options.minLight;
    s.minVertexLight = options.minVertexLight.isSet() ? options.minVertexLight : options.minLight;
    s.minGridLight = options.minGridLight.isSet() ? options.minGridLight : options.minLight;
    s.oneSky = options.oneSky;
    s.sunOnly = options.sunOnly;
    s.noShadows = options.noTrace;
    s.wolfFalloff = options.wolfFalloff && !options.q3Falloff;
    s.halfLambert = options.lightAngleHl != 0;
    return s;
}

int lightCluster(const Scene& scene, glm::vec3& origin) {
    auto clusterOf = [&](const glm::vec3& p) { return scene.insideSolid(p) ? -1 : scene.clusterAt(p); };
    int cluster = clusterOf(origin);
    if (cluster >= 0 || !scene.hasClusters) return scene.hasClusters ? cluster : -1;
    constexpr float kOffsets[4] = {0.0f, 0.0f, 1.0f, -1.0f}; // q3map2's "two's complement" sequence
    for (float x : kOffsets)
        for (float y : kOffsets)
            for (float z : kOffsets) {
                const glm::vec3 moved = origin + glm::vec3(x, y, z) * 2.0f;
                cluster = clusterOf(moved);
                if (cluster >= 0) origin = moved;
            }
    return cluster;
}

namespace {

// The origin of the entity (of the BSP or the .map) named `name`: a spotlight's or a sun's target.
std::optional<glm::vec3> targetOrigin(const Scene& scene, const std::string& name) {
    for (const auto* list : {&scene.entities, &scene.lightEntities})
        for (const bsp::Entity& e : *list)
            if (e.get("targetname") == name)
                if (auto o = e.getVec3("origin")) return o;
    return std::nullopt;
}

// What every light entity gives, read and checked: false (warned) when it is skipped.
struct EntityLight {
    glm::vec3 origin{0.0f};
    float intensity = 0.0f; // _light × scale
    glm::vec3 color{1.0f};  // largest channel 1
    int spawnflags = 0;
    std::string target;
};
bool readLightEntity(const bsp::Entity& e, const LightSettings& settings, EntityLight& out) {
    out.origin = e.getVec3("origin").value_or(glm::vec3(0.0f));
    out.intensity = e.getFloat("_light").value_or(e.getFloat("light").value_or(300.0f));
    const glm::vec3 rawColor = e.getColor("_color").value_or(glm::vec3(1.0f));
    const float entityScale = e.getFloat("scale").value_or(1.0f);
    if (!finite(out.origin) || !std::isfinite(out.intensity) || !finite(rawColor) ||
        !std::isfinite(entityScale)) {
        spdlog::warn("{}: light at ({}) has a non-finite origin, value or colour; skipped", settings.mapPath,
                     e.get("origin"));
        return false;
    }
    if (rawColor.x < 0 || rawColor.y < 0 || rawColor.z < 0) {
        spdlog::warn("{}: light at ({}) has a negative colour; skipped", settings.mapPath, e.get("origin"));
        return false;
    }
    out.color = normalizeColor(settings.srgbColours ? linearFromSrgb(rawColor) : rawColor);
    out.intensity *= entityScale;
    out.spawnflags = e.getInt("spawnflags").value_or(0);
    out.target = e.get("target");
    return true;
}

// The point or spot light of a light entity, before its envelope and cluster: q3map2's flags, falloff
// keys, spotlight cone and -spotscale / -sphericalscale.
PointLight pointLightOf(const bsp::Entity& e, const EntityLight& in, const Scene& scene,
                        const LightSettings& settings) {
    PointLight light;
    light.origin = in.origin;
    light.color = in.color;
    light.photons = in.intensity * settings.photonsPerLightUnit * settings.scale;
    // q3map2's flags: Quake 3's lights take the angle term unless linear (spawnflags 1) or spawnflags 2;
    // -wolf's are linear without it unless spawnflags 1 (1/d², angle) or 2 (angle).
    if (settings.wolfFalloff) {
        light.linear = !(in.spawnflags & 1);
        light.noAngle = !(in.spawnflags & 3);
    } else {
        light.linear = in.spawnflags & 1;
        light.noAngle = in.spawnflags & 3;
    }
    light.angleScale = e.getFloat("_anglescale").value_or(0.0f);
    if (!std::isfinite(light.angleScale)) light.angleScale = 0.0f;
    if (light.angleScale != 0.0f) light.noAngle = false;
    light.halfLambert = settings.halfLambert;
    light.grid = !(in.spawnflags & 16);
    light.fade = std::max(e.getFloat("fade").value_or(1.0f), 0.001f);
    light.extraDistance = e.getFloat("_extradist").value_or(settings.extraDistance);
    if (!std::isfinite(light.extraDistance) || light.extraDistance < 0.0f) light.extraDistance = 0.0f;
    if (!in.target.empty()) {
        if (auto t = targetOrigin(scene, in.target)) {
            const glm::vec3 axis = *t - in.origin;
            const float distance = glm::length(axis);
            float radius = e.getFloat("radius").value_or(64.0f);
            if (!std::isfinite(radius) || radius < 0.0f) {
                spdlog::warn("{}: spotlight at ({}) has a negative or non-finite radius; using 64",
                             settings.mapPath, e.get("origin"));
                radius = 64.0f;
            }
            if (distance > 0.0f) {
                light.spot = true;
                light.spotDirection = axis / distance;
                light.spotRadiusByDistance = (radius + 16.0f) / distance;
            }
        }
    }
    // q3map2's -spotscale and -sphericalscale (a target that is missing leaves a point light).
    light.photons *= light.spot ? settings.spotScale : settings.sphericalScale;
    return light;
}

// The .map's light entities: suns (_sun 1), point lights and spotlights.
// A light entity's _style or style key (q3map2 reads _style first): 0 without one.
int lightStyleOf(const bsp::Entity& e, size_t entityIndex, const LightSettings& settings) {
    const std::string_view key = e.has("_style") ? "_style" : "style";
    if (!e.has(key)) return 0;
    const std::optional<int> style = e.getInt(key);
    if (!style || *style < 0 || *style > kMaxLightStyle)
        throw bsp::FormatError(settings.mapPath,
                               "entity " + std::to_string(entityIndex) + " (" + e.classname() + " at " +
                                   e.get("origin") + "): " + std::string(key) + " \"" + e.get(key) +
                                   "\" is not a light style 0.." + std::to_string(kMaxLightStyle));
    return *style;
}

void addEntityLights(LightSet& set, const Scene& scene, const LightSettings& settings) {
    int droppedInSolid = 0;
    for (size_t entityIndex = 0; entityIndex < scene.lightEntities.size(); ++entityIndex) {
        const bsp::Entity& e = scene.lightEntities[entityIndex];
        if (e.classname().rfind("light", 0) != 0) continue;
        const int style = lightStyleOf(e, entityIndex, settings);
        EntityLight in;
        if (!readLightEntity(e, settings, in) || in.intensity == 0.0f) continue;

        // Sun entity: a light with _sun 1 shines along light → target, from infinitely far.
        if (e.getInt("_sun").value_or(0) != 0) {
            glm::vec3 dir(0.0f, 0.0f, 1.0f);
            if (auto t = targetOrigin(scene, in.target); t && glm::length(in.origin - *t) > 0.0f)
                dir = glm::normalize(in.origin - *t);
            const size_t firstSun = set.suns.size();
            addSun(set, dir, in.color, in.intensity * settings.skyScale * settings.scale,
                   e.getFloat("_deviance").value_or(0.0f), e.getInt("_samples").value_or(1),
                   settings.mapPath + ": _sun light at (" + e.get("origin") + ") _samples");
            for (size_t k = firstSun; k < set.suns.size(); ++k)
                set.suns[k].style = settings.styles ? style : 0;
            continue;
        }

        PointLight light = pointLightOf(e, in, scene, settings);
        if (light.photons < 0.0f) {
            spdlog::warn("{}: light at ({}) has a negative value; skipped", settings.mapPath,
                         e.get("origin"));
            continue;
        }
        light.envelope =
            light.linear ? light.photons / 8000.0f / light.fade : std::sqrt(light.photons / set.pointCutoff);
        // As q3map2 (SetupEnvelopes): an origin in solid moves out, else the light is dropped.
        light.cluster = lightCluster(scene, light.origin);
        if (scene.hasClusters && light.cluster < 0) {
            ++droppedInSolid;
            spdlog::debug("{}: light at ({}) is in solid: dropped", settings.mapPath, e.get("origin"));
            continue;
        }
        light.style = settings.styles ? style : 0;
        set.points.push_back(light);
    }
    if (droppedInSolid > 0)
        spdlog::info("{}: {} point lights in solid dropped, as q3map2 culls them", settings.mapPath,
                     droppedInSolid);
}

// Sky shaders used by the map give suns and sky light, once per shader. A sky dome takes the shader's
// colour, as a surface light does: q3map_lightRGB, else the average of its image.
void addSkyLights(LightSet& set, const Scene& scene, const LightSettings& settings) {
    std::map<const bsp::ShaderDef*, glm::vec3> skyShaders;
    std::map<const bsp::ShaderDef*, int32_t> skyShaderRecord; // its BSP shader, for multisky
    for (size_t i = 0; i < scene.materials.size(); ++i) {
        const SurfaceMaterial& m = scene.materials[i];
        if (!m.sky || !m.shader) continue;
        skyShaders.emplace(m.shader, m.imageAverage);
        skyShaderRecord.emplace(m.shader, scene.bsp->surfaces[i].shaderNum);
    }
    for (const auto& [shader, average] : skyShaders) {
        const size_t firstSun = set.suns.size();
        for (const bsp::SunParams& sun : shader->suns) {
            const size_t firstOfThis = set.suns.size();
            addSun(set, sunDirection(sun.degrees, sun.elevation),
                   normalizeColor(settings.srgbColours ? linearFromSrgb(sun.color) : sun.color),
                   sun.intensity * settings.skyScale * settings.scale, sun.deviance, sun.samples,
                   "shader " + shader->name + ": q3map_sun(Ext) samples");
            for (size_t k = firstOfThis; k < set.suns.size(); ++k)
                set.suns[k].style = settings.styles ? sun.style : 0;
        }
        const size_t firstDomeSun = set.suns.size();
        if (shader->skyLight && shader->skyLight->value > 0.0f) {
            glm::vec3 raw = shader->lightRGB ? *shader->lightRGB : average;
            if (shader->lightRGB && settings.srgbColours) raw = linearFromSrgb(raw);
            const glm::vec3 color = normalizeColor(raw);
            const auto probes = scene.skyProbes.find(shader);
            for (const SunLight& sun :
                 skyDomeSuns(shader->skyLight->value * settings.skyScale * settings.scale,
                             shader->skyLight->iterations, color,
                             probes == scene.skyProbes.end() ? nullptr : &probes->second))
                set.suns.push_back(sun);
        }
        if (!settings.oneSky)
            for (size_t k = firstSun; k < set.suns.size(); ++k)
                set.suns[k].skyShader = skyShaderRecord.at(shader);
        // A dome takes the shader's style whichever line comes first (q3map2 makes it after the parse).
        for (size_t k = firstDomeSun; k < set.suns.size(); ++k)
            set.suns[k].style = settings.styles ? shader->lightStyle : 0;
    }
}

} // namespace

LightSet createLights(const Scene& scene, const LightSettings& settings) {
    LightSet set;
    set.pointCutoff = settings.pointCutoff;
    set.areaCutoff = settings.areaCutoff;
    set.sunOnly = settings.sunOnly;
    set.noShadows = settings.noShadows;
    set.halfLambert = settings.halfLambert;

    // Worldspawn ambient and minimum light (the option table reads the keys), as q3map2's LightWorld takes
    // them: _color as written, not normalised (black: white); _minvertexlight and _mingridlight default to
    // _minlight (lightSettings).
    glm::vec3 color = settings.worldColor;
    if (color == glm::vec3(0.0f)) color = glm::vec3(1.0f);
    set.ambient = color * settings.ambient;
    set.minLight = color * settings.minLight;
    set.minVertexLight = color * settings.minVertexLight;
    set.minGridLight = color * settings.minGridLight;

    addEntityLights(set, scene, settings);
    addSkyLights(set, scene, settings);
    // Emitting surfaces become q3map2's area lights (area_lights.cpp).
    addAreaLights(set, scene, settings);
    return set;
}

} // namespace q3l
