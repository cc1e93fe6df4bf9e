#include "q3light/scene.h"
#include "q3light/colour.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>
#include <span>

#include <tbb/parallel_for.h>

#include <glm/geometric.hpp>
#include <spdlog/spdlog.h>

#include "bsp/error.h"
#include "bsp/image.h"
#include "bsp/vec_math.h"
#include "q3light/patch.h"

namespace q3l {

namespace {

// Colour of a material: the average of its colour image (lightimage, editor image or first stage), as
// the texture stores it, in 0..1.
struct ImageColor {
    glm::vec3 average{0.5f};       // of the texels as stored
    glm::vec3 linearAverage{0.5f}; // of the texels decoded from sRGB (-sRGBtex)
    bool found = false;
};

ImageColor averageImageColor(const bsp::FileSystem& fs, const std::string& imageName,
                             std::map<std::string, ImageColor>& cache) {
    auto it = cache.find(imageName);
    if (it != cache.end()) return it->second;
    ImageColor color;
    try {
        if (auto image = bsp::loadTexture(fs, imageName)) {
            const auto avg = image->average();
            color.average = glm::vec3(avg[0], avg[1], avg[2]);
            const auto linear = image->linearAverage();
            color.linearAverage = glm::vec3(linear[0], linear[1], linear[2]);
            color.found = true;
        }
    } catch (const bsp::FormatError& e) {
        spdlog::warn("{}", e.what());
        color.found = true; // it exists: the warning says what is wrong with it (50 % grey stands in)
    }
    cache.emplace(imageName, color);
    return color;
}

glm::vec3 normalizedColor(glm::vec3 c) {
    const float m = std::max({c.x, c.y, c.z});
    return m > 0.0f ? c / m : glm::vec3(1.0f);
}

void appendTriangle(OccluderMesh& mesh, const glm::vec3& a, const glm::vec3& b, const glm::vec3& c,
                    glm::vec2 sta, glm::vec2 stb, glm::vec2 stc, int surface, int shader) {
    const uint32_t base = uint32_t(mesh.positions.size());
    mesh.positions.insert(mesh.positions.end(), {a, b, c});
    mesh.st.insert(mesh.st.end(), {sta, stb, stc});
    mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2});
    mesh.triangleSurface.push_back(surface);
    mesh.triangleShader.push_back(shader);
}

} // namespace

std::vector<std::vector<glm::dvec3>> brushFaceWindings(const bsp::Bsp& bsp, int brushIndex) {
    const bsp::Brush& brush = bsp.brushes[size_t(brushIndex)];
    std::vector<std::vector<glm::dvec3>> faces(size_t(brush.numSides));
    for (int s = 0; s < brush.numSides; ++s) {
        const bsp::Plane& p = bsp.planes[size_t(bsp.brushSides[size_t(brush.firstSide + s)].planeNum)];
        const glm::dvec3 n(p.normal[0], p.normal[1], p.normal[2]);
        // A square of side 2^18 on the plane, then clipped by every other plane of the brush.
        const glm::dvec3 up = std::abs(n.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0);
        const glm::dvec3 u = glm::normalize(glm::cross(up, n)) * 262144.0;
        const glm::dvec3 v = glm::normalize(glm::cross(n, u)) * 262144.0;
        const glm::dvec3 centre = n * double(p.dist);
        std::vector<glm::dvec3> w = {centre - u - v, centre + u - v, centre + u + v, centre - u + v};
        for (int o = 0; o < brush.numSides && !w.empty(); ++o) {
            if (o == s) continue;
            const bsp::Plane& q = bsp.planes[size_t(bsp.brushSides[size_t(brush.firstSide + o)].planeNum)];
            const glm::dvec3 qn(q.normal[0], q.normal[1], q.normal[2]);
            if (glm::dot(qn, n) > 0.999999 && std::abs(double(q.dist) - double(p.dist)) < 1e-6) continue;
            std::vector<glm::dvec3> clipped;
            for (size_t k = 0; k < w.size(); ++k) {
                const glm::dvec3& a = w[k];
                const glm::dvec3& b = w[(k + 1) % w.size()];
                const double da = glm::dot(qn, a) - q.dist;
                const double db = glm::dot(qn, b) - q.dist;
                if (da <= 0.01) clipped.push_back(a);
                if ((da > 0.01 && db < -0.01) || (da < -0.01 && db > 0.01))
                    clipped.push_back(a + (b - a) * (da / (da - db)));
            }
            w = std::move(clipped);
        }
        if (w.size() >= 3) faces[size_t(s)] = std::move(w);
    }
    return faces;
}

int Scene::leafAt(const glm::vec3& point) const {
    return bsp::leafContaining(*bsp, point);
}

int Scene::clusterAt(const glm::vec3& point) const {
    const int leaf = leafAt(point);
    return leaf < 0 ? -1 : bsp->leafs[size_t(leaf)].cluster;
}

bool Scene::outsideClusters(const glm::vec3& point) const {
    return hasClusters && clusterAt(point) < 0;
}

int Scene::openCluster(const glm::vec3& point, float epsilon) const {
    const int leaf = leafAt(point);
    if (leaf < 0) return -1;
    const int cluster = bsp->leafs[size_t(leaf)].cluster;
    return cluster < 0 || bsp::insideLeafSolidBrush(*bsp, leaf, point, bsp::BrushKind::OpaqueSolid, epsilon)
               ? -1
               : cluster;
}

bool Scene::insideSolid(const glm::vec3& point) const {
    return bsp::insideSolidBrush(*bsp, point);
}

SceneSettings sceneSettings(const LightOptions& options) {
    SceneSettings s;
    s.bspPath = options.bspPath;
    s.sampleSize = options.sampleSize;
    s.minSampleSize = options.minSampleSize;
    s.patchShadows = options.patchShadows;
    s.noLightmaps = options.noLightmaps;
    s.decodeReflectance = options.bounce > 0;
    s.backsplashFraction = options.backsplash.value()[0];
    s.backsplashDistance = options.backsplash.value()[1];
    s.srgbColours = srgbModes(options).colours;
    s.srgbTextures = srgbModes(options).textures;
    s.patchSubdivisions = options.subdivisions;
    return s;
}

namespace {

// Entity keys that apply per model: _castShadows / _receiveShadows, _lightmapscale.
struct ModelKeys {
    std::optional<bool> cast, receive;
    std::optional<float> lightmapScale;
};

// The keys of each model (index 0 the world, from worldspawn; *N from the entity with "model" "*N").
std::vector<ModelKeys> modelKeysOf(const std::vector<bsp::Entity>& entities, size_t modelCount) {
    std::vector<ModelKeys> modelKeys(modelCount);
    for (const bsp::Entity& e : entities) {
        int model = -1;
        if (e.classname() == "worldspawn")
            model = 0;
        else if (const std::string* m = e.find("model"); m && m->size() > 1 && (*m)[0] == '*')
            model = std::atoi(m->c_str() + 1);
        if (model < 0 || model >= int(modelKeys.size())) continue;
        auto boolKey = [&](const char* a, const char* b) -> std::optional<bool> {
            if (auto v = e.getInt(a)) return *v != 0;
            if (auto v = e.getInt(b)) return *v != 0;
            return std::nullopt;
        };
        modelKeys[size_t(model)].cast = boolKey("_castShadows", "_cs");
        modelKeys[size_t(model)].receive = boolKey("_receiveShadows", "_rs");
        if (auto s = e.getFloat("_lightmapscale")) modelKeys[size_t(model)].lightmapScale = *s;
        if (auto s = e.getFloat("_ls")) modelKeys[size_t(model)].lightmapScale = *s;
    }
    return modelKeys;
}

// The model that owns each surface.
std::vector<int> surfaceModels(const bsp::Bsp& bsp) {
    std::vector<int> surfaceModel(bsp.surfaces.size(), 0);
    for (size_t m = 0; m < bsp.models.size(); ++m)
        for (int k = 0; k < bsp.models[m].numSurfaces; ++k)
            surfaceModel[size_t(bsp.models[m].firstSurface + k)] = int(m);
    return surfaceModel;
}

// Average colours of the distinct colour images that are used, decoded in parallel (the slow part of
// this phase): every surface's for bounce (its reflectance), else only emitters' and sky domes' without
// q3map_lightRGB. The others' headers are only probed, for the missing- and broken-image warnings.
std::map<std::string, ImageColor> surfaceImageColors(const bsp::Bsp& bsp, const bsp::ShaderLibrary& shaders,
                                                     const bsp::FileSystem& fs, bool decodeReflectance) {
    std::map<std::string, ImageColor> colorCache;
    std::vector<std::string> names, lookedUp;
    for (const bsp::Surface& surface : bsp.surfaces) {
        const std::string shaderName = bsp.shaders[size_t(surface.shaderNum)].nameString();
        const bsp::ShaderDef* def = shaders.find(shaderName);
        const bool colorsLight =
            def && ((def->surfaceLight && *def->surfaceLight > 0.0f) || def->skyLight) && !def->lightRGB;
        (decodeReflectance || colorsLight ? names : lookedUp).push_back(def ? def->colorImage() : shaderName);
    }
    for (std::vector<std::string>* list : {&names, &lookedUp}) {
        std::sort(list->begin(), list->end());
        list->erase(std::unique(list->begin(), list->end()), list->end());
    }
    std::vector<ImageColor> colors(names.size());
    tbb::parallel_for(size_t(0), names.size(), [&](size_t k) {
        std::map<std::string, ImageColor> local;
        colors[k] = averageImageColor(fs, names[k], local);
    });
    for (size_t k = 0; k < names.size(); ++k)
        colorCache.emplace(names[k], colors[k]);
    std::vector<char> found(lookedUp.size(), 0);
    tbb::parallel_for(size_t(0), lookedUp.size(), [&](size_t k) {
        try {
            found[k] = bsp::probeTexture(fs, lookedUp[k]);
        } catch (const bsp::FormatError& e) {
            spdlog::warn("{}", e.what());
            found[k] = 1; // it exists: the warning above says what is wrong with it
        }
    });
    for (size_t k = 0; k < lookedUp.size(); ++k)
        colorCache.emplace(lookedUp[k], ImageColor{glm::vec3(0.5f), glm::vec3(0.5f), found[k] != 0});
    return colorCache;
}

// What a surface's flags and shader say about how it is lit and whether it occludes.
void resolveFlagsAndMode(SurfaceMaterial& m, const bsp::Surface& surface, bool noLightmaps) {
    const int sf = m.surfaceFlags;
    m.sky = sf & flags::SurfSky;
    // alphashadow, lightfilter and trans are compile-time surfaceparms: q3map2's BSP stage writes no
    // game flag for them, so the light stage reads them from the shader script, as q3map2's does.
    auto parm = [&](std::string_view name) { return m.shader && m.shader->hasSurfaceParm(name); };
    m.alphaShadow = (sf & flags::SurfAlphaShadow) || parm("alphashadow");
    m.lightFilter = (sf & flags::SurfLightFilter) || parm("lightfilter");
    m.translucent =
        (m.contentFlags & flags::ContentsTranslucent) || parm("trans") || m.alphaShadow || m.lightFilter ||
        (m.contentFlags &
         (flags::ContentsWater | flags::ContentsFog | flags::ContentsSlime | flags::ContentsLava));
    const bool drawable = surface.surfaceType == bsp::SurfacePlanar ||
                          surface.surfaceType == bsp::SurfacePatch ||
                          surface.surfaceType == bsp::SurfaceTriangles;
    if (!drawable || m.sky || (sf & flags::SurfNoDraw))
        m.mode = LightingMode::None;
    else if ((sf & (flags::SurfNoLightmap | flags::SurfPointLight)) ||
             surface.surfaceType == bsp::SurfaceTriangles) // q3map2 vertex-lights every triangle soup
        m.mode = LightingMode::Vertex;
    else
        m.mode = LightingMode::Lightmap;
    if (noLightmaps && m.mode == LightingMode::Lightmap) m.mode = LightingMode::Vertex;
}

// Sample size, lightmap axis, ambient and shadow flags: -samplesize, then _lightmapscale of the entity,
// then the shader, then the .srf.
void resolveSampling(SurfaceMaterial& m, const ModelKeys& keys, const std::optional<bsp::SurfaceExtra>& extra,
                     const SceneSettings& settings) {
    float sampleSize = settings.sampleSize;
    if (auto s = keys.lightmapScale; s && *s > 0.0f) sampleSize *= *s;
    if (m.shader && m.shader->lightmapSampleSize) sampleSize = float(*m.shader->lightmapSampleSize);
    if (extra && extra->sampleSize && *extra->sampleSize > 0) sampleSize = float(*extra->sampleSize);
    m.sampleSize = std::max(sampleSize, settings.minSampleSize);
    if (extra && extra->lightmapAxis && glm::length(*extra->lightmapAxis) > 0.5f)
        m.lightmapAxis = *extra->lightmapAxis;
    if (extra && extra->ambientColor) m.ambient = *extra->ambientColor;

    m.castShadows = keys.cast.value_or(m.model == 0);
    m.receiveShadows = keys.receive.value_or(true);
    if (extra && extra->castShadows) m.castShadows = *extra->castShadows;
    if (extra && extra->receiveShadows) m.receiveShadows = *extra->receiveShadows;
}

// The shader's light directives: bounce scale, emission (colour from q3map_lightRGB or the image
// average), subdivision, sample offset, two-sidedness, backsplash.
void resolveShaderLighting(SurfaceMaterial& m, const ImageColor& color, const SceneSettings& settings) {
    if (m.shader) {
        if (m.shader->bounceScale) m.bounceScale = *m.shader->bounceScale;
        if (m.shader->surfaceLight && *m.shader->surfaceLight > 0.0f) {
            m.surfaceLight = *m.shader->surfaceLight;
            m.emitColor = m.shader->lightRGB
                              ? normalizedColor(settings.srgbColours ? linearFromSrgb(*m.shader->lightRGB)
                                                                     : *m.shader->lightRGB)
                              : normalizedColor(color.average);
        }
        if (m.shader->lightSubdivide && *m.shader->lightSubdivide > 0.0f)
            m.lightSubdivide = *m.shader->lightSubdivide;
        if (const bsp::ShaderDirective* offset = m.shader->find("q3map_lightmapsampleoffset");
            offset && !offset->args.empty())
            m.sampleOffset = std::strtof(offset->args[0].c_str(), nullptr);
        if (const bsp::ShaderDirective* cull = m.shader->find("cull"); cull && !cull->args.empty()) {
            std::string mode = cull->args[0];
            std::transform(mode.begin(), mode.end(), mode.begin(),
                           [](unsigned char c) { return std::tolower(c); });
            m.twoSided = mode == "none" || mode == "disable" || mode == "twosided";
        }
    }
    m.twoSided =
        m.twoSided || (m.contentFlags & flags::ContentsFog) || (m.shader && m.shader->hasSurfaceParm("fog"));
    m.backsplashFraction = settings.backsplashFraction;
    m.backsplashDistance = settings.backsplashDistance;
    if (m.shader && m.shader->backsplashFraction) {
        m.backsplashFraction = *m.shader->backsplashFraction;
        m.backsplashDistance = m.shader->backsplashDistance.value_or(m.backsplashDistance);
    }
}

// q3map2 tessellates a patch 2^(k+1) segments per subpatch, k = 0..3 by its longest curve over
// 16 N, 32 N, 64 N units (IterationsForCurve with its N patch subdivisions, -subdivisions, 8 by default).
int patchIterations(const bsp::Bsp& bsp, const bsp::Surface& surface,
                    const std::optional<bsp::SurfaceExtra>& extra, int subdivisions) {
    float longest = extra && extra->longestCurve ? *extra->longestCurve : 0.0f;
    if (longest <= 0.0f && surface.patchWidth >= 3 && surface.patchHeight >= 3) {
        const glm::vec2 arcs =
            patchArcLengths(std::span(bsp.drawVerts.data() + surface.firstVert, size_t(surface.numVerts)),
                            surface.patchWidth, surface.patchHeight);
        longest = std::max(arcs.x, arcs.y);
    }
    int iterations = 0;
    while (iterations < 3 && 16.0f * float(subdivisions) * float(1 << iterations) < longest)
        ++iterations;
    return iterations;
}

// The index in scene.filterTextures of a filtering occluder's texture, loaded on first use (-1: none).
int filterTextureOf(Scene& scene, const bsp::FileSystem& fs, const std::string& colorImage,
                    const SurfaceMaterial& m, const SceneSettings& settings,
                    std::map<std::string, int>& filterTextureIndex) {
    auto it = filterTextureIndex.find(colorImage);
    if (it == filterTextureIndex.end()) {
        int index = -1;
        try {
            if (auto image = bsp::loadTexture(fs, colorImage)) {
                scene.filterTextures.push_back({image->width, image->height, std::move(image->rgba)});
                index = int(scene.filterTextures.size()) - 1;
            } else {
                spdlog::warn("{}: texture {} of filtering shader {} not found; it casts no shadow",
                             settings.bspPath, colorImage, m.shaderName);
            }
        } catch (const bsp::FormatError& e) {
            spdlog::warn("{}", e.what());
        }
        it = filterTextureIndex.emplace(colorImage, index).first;
    }
    return it->second;
}

// scene.materials and the filtering occluders' textures, one surface after the other.
void resolveMaterials(Scene& scene, const bsp::ShaderLibrary& shaders, const bsp::FileSystem& fs,
                      const std::optional<bsp::SrfFile>& srf, const SceneSettings& settings) {
    const bsp::Bsp& bsp = *scene.bsp;
    const std::vector<ModelKeys> modelKeys = modelKeysOf(scene.entities, bsp.models.size());
    // Brush-model entities' surfaces cast shadows only with _castShadows (q3map2: world casts, models don't).
    const std::vector<int> surfaceModel = surfaceModels(bsp);
    std::map<std::string, ImageColor> colorCache =
        surfaceImageColors(bsp, shaders, fs, settings.decodeReflectance);
    std::set<std::string> warnedImages;
    std::map<std::string, int> filterTextureIndex;
    scene.materials.resize(bsp.surfaces.size());
    scene.filterTextureOfSurface.assign(bsp.surfaces.size(), -1);
    for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
        const bsp::Surface& surface = bsp.surfaces[i];
        const bsp::Shader& shaderRecord = bsp.shaders[size_t(surface.shaderNum)];
        SurfaceMaterial& m = scene.materials[i];
        m.shaderName = shaderRecord.nameString();
        m.shader = shaders.find(m.shaderName);
        m.surfaceFlags = shaderRecord.surfaceFlags;
        m.contentFlags = shaderRecord.contentFlags;
        m.model = surfaceModel[i];
        resolveFlagsAndMode(m, surface, settings.noLightmaps);
        std::optional<bsp::SurfaceExtra> extra;
        if (srf) extra = srf->resolved(int(i));
        resolveSampling(m, modelKeys[size_t(m.model)], extra, settings);

        // Colour for reflection and emission.
        const std::string colorImage = m.shader ? m.shader->colorImage() : m.shaderName;
        const bool firstLook = warnedImages.insert(colorImage).second;
        const ImageColor color = averageImageColor(fs, colorImage, colorCache);
        m.imageAverage = color.average;
        // q3map2 decodes a texel for the bounce's colour only (-sRGBtex), not for an emitter's or a sky's.
        m.reflectance = settings.srgbTextures ? color.linearAverage : color.average;
        if (!color.found && firstLook && m.mode != LightingMode::None &&
            !(m.surfaceFlags & flags::SurfNoDraw))
            spdlog::warn("{}: shader {}: image {} not found in the game's files; using 50 % grey for its "
                         "reflectance{}",
                         settings.bspPath, m.shaderName, colorImage,
                         m.shader && m.shader->surfaceLight ? " and white for its light" : "");
        resolveShaderLighting(m, color, settings);
        if (surface.surfaceType == bsp::SurfacePatch)
            m.patchIterations = patchIterations(bsp, surface, extra, settings.patchSubdivisions);

        // Filtering occluders need their texture.
        if ((m.alphaShadow || m.lightFilter) && m.castShadows)
            scene.filterTextureOfSurface[i] =
                filterTextureOf(scene, fs, colorImage, m, settings, filterTextureIndex);
    }
}

// Sky domes take their suns' colours from the sky box's images, as q3map2 does by default.
void probeSkyBoxes(Scene& scene, const bsp::FileSystem& fs, const std::string& bspPath) {
    for (const SurfaceMaterial& m : scene.materials) {
        if (!m.sky || !m.shader || !m.shader->skyLight || scene.skyProbes.count(m.shader)) continue;
        const bsp::ShaderDirective* parms = m.shader->find("skyparms");
        if (!parms || parms->args.empty() || parms->args[0] == "-" || parms->args[0] == "full") continue;
        // The six faces decoded in parallel (a sky box is often 6 × 1024², the scene phase's largest cost).
        std::array<std::optional<bsp::Image>, 6> faces;
        const char* suffixes[6] = {"_lf", "_rt", "_ft", "_bk", "_up", "_dn"};
        std::array<std::string, 6> errors;
        tbb::parallel_for(size_t(0), size_t(6), [&](size_t f) {
            try {
                faces[f] = bsp::loadTexture(fs, parms->args[0] + suffixes[f]);
            } catch (const bsp::FormatError& e) {
                errors[f] = e.what();
            }
        });
        for (size_t f = 0; f < 6; ++f) {
            if (!errors[f].empty()) spdlog::warn("{}", errors[f]);
            if (!faces[f]) {
                spdlog::warn(
                    "{}: sky shader {}: image {}{} not found; its sky light takes the shader's colour",
                    bspPath, m.shaderName, parms->args[0], suffixes[f]);
                break;
            }
        }
        if (auto probes = SkyProbes::fromImages(faces)) scene.skyProbes.emplace(m.shader, std::move(*probes));
    }
}

// How far a patch occluder's facets may lie from its curved surface, map units.
constexpr float kOccluderDeviation = 0.25f;

// Occluders from the drawn surfaces (patches tessellated with -patchshadows, and always for the sky).
void addSurfaceOccluders(Scene& scene, bool patchShadows) {
    const bsp::Bsp& bsp = *scene.bsp;
    for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
        const bsp::Surface& surface = bsp.surfaces[i];
        const SurfaceMaterial& m = scene.materials[i];
        if (!m.castShadows && !m.sky) continue;
        if (m.translucent && !((m.alphaShadow || m.lightFilter) && scene.filterTextureOfSurface[i] >= 0))
            continue;
        if ((m.surfaceFlags & flags::SurfNoDraw) && !m.sky) continue;
        OccluderMesh& target = m.sky ? scene.sky : (m.translucent ? scene.filtered : scene.opaque);
        std::span<const bsp::DrawVert> verts(bsp.drawVerts.data() + surface.firstVert,
                                             size_t(surface.numVerts));
        if (surface.surfaceType == bsp::SurfacePlanar || surface.surfaceType == bsp::SurfaceTriangles) {
            for (int k = 0; k + 2 < surface.numIndexes; k += 3) {
                const int* idx = &bsp.drawIndexes[size_t(surface.firstIndex + k)];
                const bsp::DrawVert &a = verts[size_t(idx[0])], &b = verts[size_t(idx[1])],
                                    &c = verts[size_t(idx[2])];
                appendTriangle(target, bsp::toVec3(a.xyz), bsp::toVec3(b.xyz), bsp::toVec3(c.xyz),
                               {a.st[0], a.st[1]}, {b.st[0], b.st[1]}, {c.st[0], c.st[1]}, int(i),
                               surface.shaderNum);
            }
        } else if (surface.surfaceType == bsp::SurfacePatch && (patchShadows || m.sky) &&
                   surface.patchWidth >= 3 && surface.patchHeight >= 3) {
            // Fine enough that the facets stay within a quarter unit of the curved surface its luxels are
            // sampled 1 unit off (at 8 segments a wide curved band lay up to 2.5 units inside its own arc
            // and shadowed all of it).
            const int subdivisions = subdivisionsWithin(verts, surface.patchWidth, surface.patchHeight,
                                                        kOccluderDeviation, scene.patchSubdivisions);
            const PatchMesh mesh =
                tessellatePatch(verts, surface.patchWidth, surface.patchHeight, subdivisions);
            for (size_t k = 0; k + 2 < mesh.indices.size(); k += 3) {
                const PatchPoint &a = mesh.vertices[mesh.indices[k]], &b = mesh.vertices[mesh.indices[k + 1]],
                                 &c = mesh.vertices[mesh.indices[k + 2]];
                appendTriangle(target, a.position, b.position, c.position, a.st, b.st, c.st, int(i),
                               surface.shaderNum);
            }
        }
    }
}

// Occluders from the world's solid brushes: caulked faces are not drawn surfaces but still block light.
// A sky brush's faces block too: q3map2 stops a ray where it enters the brush's solid leaf, so only a drawn
// sky surface met before that lets the sky in (from a point on a sky face, whose surface lies inside the
// inhibit radius, the sky behind is solid).
void addBrushOccluders(Scene& scene) {
    const bsp::Bsp& bsp = *scene.bsp;
    if (bsp.models.empty()) return;
    const bsp::Model& world = bsp.models[0];
    for (int b = world.firstBrush; b < world.firstBrush + world.numBrushes; ++b) {
        const bsp::Brush& brush = bsp.brushes[size_t(b)];
        const int32_t contents = bsp.shaders[size_t(brush.shaderNum)].contentFlags;
        if (!(contents & flags::ContentsSolid) || (contents & flags::ContentsTranslucent)) continue;
        const auto faces = brushFaceWindings(bsp, b);
        for (int s = 0; s < brush.numSides; ++s) {
            const auto& w = faces[size_t(s)];
            if (w.size() < 3) continue;
            const int32_t sideShader = bsp.brushSides[size_t(brush.firstSide + s)].shaderNum;
            for (size_t k = 1; k + 1 < w.size(); ++k)
                appendTriangle(scene.opaque, glm::vec3(w[0]), glm::vec3(w[k]), glm::vec3(w[k + 1]), {}, {},
                               {}, -1, sideShader);
        }
    }
}

} // namespace

Scene buildScene(const bsp::Bsp& bsp, const bsp::ShaderLibrary& shaders, const bsp::FileSystem& fs,
                 const std::optional<bsp::SrfFile>& srf, std::vector<bsp::Entity> lightEntities,
                 const SceneSettings& settings) {
    Scene scene;
    scene.bsp = &bsp;
    scene.entities = bsp::parseEntities(bsp.entities, settings.bspPath + " (entity lump)");
    scene.lightEntities = std::move(lightEntities);
    if (!bsp.models.empty()) {
        scene.worldMins = bsp::toVec3(bsp.models[0].mins);
        scene.worldMaxs = bsp::toVec3(bsp.models[0].maxs);
    }
    scene.hasClusters = std::any_of(bsp.leafs.begin(), bsp.leafs.end(),
                                    [](const bsp::Leaf& leaf) { return leaf.cluster >= 0; });
    resolveMaterials(scene, shaders, fs, srf, settings);
    probeSkyBoxes(scene, fs, settings.bspPath);
    addSurfaceOccluders(scene, settings.patchShadows);
    addBrushOccluders(scene);
    return scene;
}

} // namespace q3l
