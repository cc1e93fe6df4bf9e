// Headless renders (OSMesa) of synthetic scenes, checked against the shading equations evaluated here:
//   I = Ia·Ka·Od + fatt·Ip·[Kd·Od·(N·L) + Ks·Os·(N·H)^n],  fatt = min(1, 1/(c1 + c2·d + c3·d²)),
//   I' = S·I + (1 − S)·Ifog.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include <glm/geometric.hpp>

#include "bsp_scene.h"
#include "headless.h"
#include "lighting.h"
#include "mesh.h"

namespace {

using namespace q3view;

constexpr int kWidth = 320;
constexpr int kHeight = 240;

// 8-bit value the framebuffer stores for intensity i (GL's conversion rounds to nearest).
float toByte(float intensity) {
    return std::clamp(intensity, 0.0f, 1.0f) * 255.0f;
}

glm::vec3 pixelOf(const RgbaImage& image, int x, int y) {
    const uint8_t* p = image.at(x, y);
    return {float(p[0]), float(p[1]), float(p[2])};
}

float maxChannelDifference(const glm::vec3& a, const glm::vec3& b) {
    const glm::vec3 d = glm::abs(a - b);
    return std::max({d.r, d.g, d.b});
}

// The sphere tests: centre at the origin, radius 64, seen from 300 units down −x with a 40° field of view.
constexpr float kRadius = 64.0f;

Camera sphereCamera() {
    Camera camera;
    camera.position = {-300.0f, 0.0f, 0.0f};
    camera.fovX = 40.0f;
    return camera;
}

PointLight whiteLight(const glm::vec3& position, float intensity) {
    PointLight light;
    light.position = position;
    light.intensity = intensity;
    light.attenuation = {1.0f, 0.0f, 0.0f}; // fatt = 1
    return light;
}

// Where the ray through the pixel centre meets the exact sphere, or nullopt.
std::optional<glm::vec3> sphereHit(const Camera& camera, int x, int y) {
    const glm::vec3 direction = camera.rayDirection(float(x) + 0.5f, float(y) + 0.5f, kWidth, kHeight);
    const glm::vec3 toCentre = -camera.position;
    const float along = glm::dot(toCentre, direction);
    const float squared = glm::dot(toCentre, toCentre) - along * along;
    if (squared > kRadius * kRadius) return std::nullopt;
    return camera.position + direction * (along - std::sqrt(kRadius * kRadius - squared));
}

// Largest angle between the normals at the ends of any mesh edge, radians.
float largestEdgeAngle(const Mesh& mesh) {
    float largest = 0.0f;
    for (size_t t = 0; t < mesh.indices.size(); t += 3)
        for (int e = 0; e < 3; ++e) {
            const glm::vec3 a = mesh.vertices[mesh.indices[t + size_t(e)]].normal;
            const glm::vec3 b = mesh.vertices[mesh.indices[t + size_t((e + 1) % 3)]].normal;
            largest = std::max(largest, std::acos(std::clamp(glm::dot(a, b), -1.0f, 1.0f)));
        }
    return largest;
}

TEST(ViewerRender, SpecularPeakSitsWhereTheNormalBisectsLightAndEye) {
    HeadlessRenderer renderer(kWidth, kHeight);
    Scene scene;
    scene.addMesh(makeUvSphere(glm::vec3(0.0f), kRadius, 128, 64));
    renderer.setScene(scene);
    const Camera camera = sphereCamera();
    RenderSettings settings;
    settings.mode = ViewMode::Phong;
    settings.material = {0.0f, 0.0f, 1.0f, 300.0f, glm::vec3(1.0f)}; // specular only
    const glm::vec3 lightPosition{-200.0f, 150.0f, 150.0f};
    settings.lights = {whiteLight(lightPosition, 0.9f)}; // peak 0.9: no clamping at 255
    const RgbaImage image = renderer.render(camera, settings);

    // The point with N = H = (L + V)/|L + V|: iterate N ← normalize(L(X) + V(X)), X = R·N.
    glm::vec3 normal = glm::normalize(glm::normalize(lightPosition) + glm::normalize(camera.position));
    for (int i = 0; i < 100; ++i) {
        const glm::vec3 point = kRadius * normal;
        normal =
            glm::normalize(glm::normalize(lightPosition - point) + glm::normalize(camera.position - point));
    }
    const glm::vec3 expected = camera.project(kRadius * normal, kWidth, kHeight);

    int peak = 0;
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x)
            peak = std::max(peak, int(image.at(x, y)[0]));
    EXPECT_GE(peak, int(toByte(0.9f * 0.98f))); // (N·H)^300 ≈ 1 somewhere
    EXPECT_LE(peak, int(toByte(0.9f)) + 1);
    glm::vec2 centroid(0.0f);
    int count = 0;
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x)
            if (int(image.at(x, y)[0]) == peak) {
                centroid += glm::vec2(float(x) + 0.5f, float(y) + 0.5f);
                ++count;
            }
    centroid /= float(count);
    EXPECT_LT(glm::distance(centroid, glm::vec2(expected)), 2.0f)
        << "peak at " << centroid.x << "," << centroid.y << ", expected " << expected.x << "," << expected.y;
}

struct GouraudPhongComparison {
    float peakGap = 0.0f;          // brightest Phong pixel − brightest Gouraud pixel (red, 8-bit)
    float maxSmoothDifference = 0; // max |Phong − Gouraud| over pixels well inside the lit area
    float vertexPeak = 0.0f;       // max over vertices of Ks·Ip·(N·H)^n (what Gouraud can reach)
};

GouraudPhongComparison compareGouraudPhong(HeadlessRenderer& renderer, const Mesh& mesh, float shininess,
                                           float smoothMargin) {
    const Camera camera = sphereCamera();
    // Chosen so the bisector point falls between vertices of the 32 × 16 sphere (vertexPeak is checked).
    const glm::vec3 lightPosition{-250.0f, 50.0f, 50.0f};
    RenderSettings settings;
    settings.material = {0.0f, 0.0f, 0.5f, shininess, glm::vec3(1.0f)};
    settings.lights = {whiteLight(lightPosition, 0.9f)};
    settings.mode = ViewMode::Phong;
    const RgbaImage phong = renderer.render(camera, settings);
    settings.mode = ViewMode::Gouraud;
    const RgbaImage gouraud = renderer.render(camera, settings);

    GouraudPhongComparison result;
    for (const Vertex& vertex : mesh.vertices) {
        const glm::vec3 l = glm::normalize(lightPosition - vertex.position);
        const glm::vec3 v = glm::normalize(camera.position - vertex.position);
        if (glm::dot(vertex.normal, l) <= 0.0f) continue;
        const float nDotH = std::max(glm::dot(vertex.normal, glm::normalize(l + v)), 0.0f);
        result.vertexPeak = std::max(result.vertexPeak, 0.5f * 0.9f * std::pow(nDotH, shininess));
    }
    float phongPeak = 0.0f, gouraudPeak = 0.0f;
    for (int y = 0; y < kHeight; ++y) {
        for (int x = 0; x < kWidth; ++x) {
            phongPeak = std::max(phongPeak, float(phong.at(x, y)[0]));
            gouraudPeak = std::max(gouraudPeak, float(gouraud.at(x, y)[0]));
            // Pixels whose whole triangle is lit (N·L clear of 0 by the mesh spacing) and not at the
            // silhouette, where the polygon outline differs from the sphere.
            const std::optional<glm::vec3> hit = sphereHit(camera, x, y);
            if (!hit) continue;
            const glm::vec3 n = *hit / kRadius;
            if (glm::dot(n, glm::normalize(lightPosition - *hit)) < smoothMargin ||
                glm::dot(n, glm::normalize(camera.position - *hit)) < 0.4f)
                continue;
            result.maxSmoothDifference = std::max(
                result.maxSmoothDifference, std::abs(float(phong.at(x, y)[0]) - float(gouraud.at(x, y)[0])));
        }
    }
    result.peakGap = phongPeak - gouraudPeak;
    return result;
}

TEST(ViewerRender, GouraudAndPhongDifferAtHighShininessOnly) {
    HeadlessRenderer renderer(kWidth, kHeight);
    Scene scene;
    const Mesh mesh = makeUvSphere(glm::vec3(0.0f), kRadius, 32, 16);
    scene.addMesh(mesh);
    renderer.setScene(scene);
    const float h = largestEdgeAngle(mesh); // radians between neighbouring vertex normals
    const float margin = std::sin(1.5f * h);

    // n = 100: Phong reaches N = H somewhere on the sphere (normalised interpolated normals cover every
    // direction), so its peak is ≥ 0.9·Ks·Ip; Gouraud only blends vertex values, so it never exceeds the
    // largest vertex value. The gap follows.
    const GouraudPhongComparison sharp = compareGouraudPhong(renderer, mesh, 100.0f, margin);
    const float expectedGap = toByte(0.9f * 0.5f * 0.9f) - toByte(sharp.vertexPeak) - 2.0f;
    EXPECT_GT(expectedGap, 40.0f) << "mesh too fine for the test to mean anything";
    EXPECT_GE(sharp.peakGap, expectedGap);

    // n = 3: Gouraud is linear interpolation of the smooth f = Ks·Ip·cos³θ, whose error over a triangle is
    // at most ½·h²·max|f''|, with max|d²cos³θ/dθ²| = 3 (at θ = 0) and up to (1.3)² for H and L turning as
    // the point moves (R/d ≈ 0.3 here); +2 for rounding.
    float secondDerivative = 0.0f;
    for (float theta = 0.0f; theta < 1.5708f; theta += 0.001f) {
        const float c = std::cos(theta);
        secondDerivative = std::max(secondDerivative, std::abs(6.0f * c * (1.0f - c * c) - 3.0f * c * c * c));
    }
    const float bound = toByte(0.5f * h * h * 1.69f * 0.5f * 0.9f * secondDerivative) + 2.0f;
    const GouraudPhongComparison soft = compareGouraudPhong(renderer, mesh, 3.0f, margin);
    EXPECT_LE(soft.maxSmoothDifference, bound);
    EXPECT_LT(bound, expectedGap); // the two statements are about clearly different sizes
    EXPECT_LE(std::abs(soft.peakGap), bound);
    EXPECT_GT(sharp.maxSmoothDifference, soft.maxSmoothDifference);
}

TEST(ViewerRender, FlatShadingShowsFacetsAndPhongDoesNot) {
    HeadlessRenderer renderer(kWidth, kHeight);
    Scene scene;
    const Mesh mesh = makeUvSphere(glm::vec3(0.0f), kRadius, 16, 8);
    const glm::vec3 od{0.9f, 0.6f, 0.3f};
    scene.addMesh(mesh, -1, od);
    renderer.setScene(scene);
    const Camera camera = sphereCamera();
    RenderSettings settings;
    settings.material = {0.1f, 0.8f, 0.0f, 10.0f, glm::vec3(1.0f)};
    const glm::vec3 lightPosition{-250.0f, 100.0f, 120.0f};
    settings.lights = {whiteLight(lightPosition, 0.9f)};
    settings.mode = ViewMode::Flat;
    const RgbaImage flat = renderer.render(camera, settings);
    settings.mode = ViewMode::Phong;
    const RgbaImage phong = renderer.render(camera, settings);

    // Every clearly visible face has one colour: the equation at its centroid with its face normal.
    int facesChecked = 0;
    for (size_t t = 0; t < mesh.indices.size(); t += 3) {
        const glm::vec3 a = mesh.vertices[mesh.indices[t]].position;
        const glm::vec3 b = mesh.vertices[mesh.indices[t + 1]].position;
        const glm::vec3 c = mesh.vertices[mesh.indices[t + 2]].position;
        const glm::vec3 centroid = (a + b + c) / 3.0f;
        glm::vec3 normal = glm::normalize(glm::cross(b - a, c - a));
        if (glm::dot(normal, centroid) < 0.0f) normal = -normal;
        if (glm::dot(normal, glm::normalize(camera.position - centroid)) < 0.5f) continue;
        const glm::vec3 pa = camera.project(a, kWidth, kHeight), pb = camera.project(b, kWidth, kHeight);
        const glm::vec3 pc = camera.project(c, kWidth, kHeight);
        const float area = 0.5f * std::abs((pb.x - pa.x) * (pc.y - pa.y) - (pc.x - pa.x) * (pb.y - pa.y));
        if (area < 60.0f) continue;
        const glm::vec3 at = camera.project(centroid, kWidth, kHeight);
        const int x = int(at.x), y = int(at.y);
        const glm::vec3 expected = shadePoint(settings.lights, settings.material, centroid, normal,
                                              camera.position, od, glm::vec3(1.0f)) *
                                   255.0f;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
                EXPECT_LE(maxChannelDifference(pixelOf(flat, x + dx, y + dy), expected), 2.0f)
                    << "face " << t / 3 << " at " << x + dx << "," << y + dy;
        ++facesChecked;
    }
    EXPECT_GT(facesChecked, 20);

    // Neighbouring pixels inside the disc: Phong changes by at most Kd·Ip·255 × (normal turn per pixel) + 2;
    // flat jumps by about Kd·Ip·255·sin(22.5°) across edges.
    const float radiusPixels =
        camera.project({0.0f, 0.0f, kRadius}, kWidth, kHeight).y - float(kHeight) / 2.0f;
    const float minFacing = 0.6f;
    const float phongStep = 0.8f * 0.9f * 255.0f / (std::abs(radiusPixels) * minFacing) + 2.0f;
    float phongLargest = 0.0f;
    int flatJumps = 0;
    for (int y = 0; y < kHeight; ++y) {
        for (int x = 0; x + 1 < kWidth; ++x) {
            const std::optional<glm::vec3> hit = sphereHit(camera, x, y);
            const std::optional<glm::vec3> next = sphereHit(camera, x + 1, y);
            if (!hit || !next) continue;
            if (glm::dot(*hit / kRadius, glm::normalize(camera.position - *hit)) < minFacing) continue;
            phongLargest =
                std::max(phongLargest, maxChannelDifference(pixelOf(phong, x, y), pixelOf(phong, x + 1, y)));
            if (maxChannelDifference(pixelOf(flat, x, y), pixelOf(flat, x + 1, y)) > phongStep) ++flatJumps;
        }
    }
    EXPECT_LE(phongLargest, phongStep);
    EXPECT_GT(flatJumps, 50);
}

// A plane facing the camera: camera and light at the origin looking down +x, plane x = distance.
Scene facingPlane(float distance, const glm::vec3& od) {
    Scene scene;
    scene.addMesh(
        makePlane({distance, 0.0f, 0.0f}, {0, 0, 1}, {0, 1, 0}, 20.0f * distance, 20.0f * distance, 1), -1,
        od);
    return scene;
}

Camera originCamera() {
    Camera camera;
    camera.fovX = 90.0f;
    camera.nearPlane = 1.0f;
    return camera;
}

TEST(ViewerRender, AttenuatedLightMatchesTheFormulaPerPixel) {
    HeadlessRenderer renderer(kWidth, kHeight);
    const Camera camera = originCamera();
    const glm::vec3 od{1.0f, 0.5f, 0.25f};
    RenderSettings settings;
    settings.mode = ViewMode::Phong;
    settings.material = {0.2f, 0.5f, 0.25f, 10.0f, glm::vec3(1.0f)};
    PointLight light;
    light.intensity = 0.8f;
    light.attenuation = {1.0f, 0.01f, 0.0001f};
    for (const glm::vec3 attenuation : {glm::vec3(1.0f, 0.01f, 0.0001f), glm::vec3(0.5f, 0.0f, 0.0f)}) {
        light.attenuation = attenuation;
        settings.lights = {light};
        for (float distance : {50.0f, 100.0f, 200.0f}) {
            renderer.setScene(facingPlane(distance, od));
            const RgbaImage image = renderer.render(camera, settings);
            for (const auto& [x, y] : {std::pair{160, 120}, std::pair{20, 20}, std::pair{300, 200}}) {
                // Light and eye coincide: L = V = H, so N·L = N·H = cos of the ray's angle off the axis.
                const glm::vec3 ray = camera.rayDirection(float(x) + 0.5f, float(y) + 0.5f, kWidth, kHeight);
                const float d = distance / ray.x;
                const float cosine = ray.x;
                const float fatt =
                    std::min(1.0f, 1.0f / (attenuation.x + attenuation.y * d + attenuation.z * d * d));
                for (int c = 0; c < 3; ++c) {
                    const float expected =
                        0.2f * od[c] +
                        fatt * 0.8f * (0.5f * od[c] * cosine + 0.25f * std::pow(cosine, 10.0f));
                    EXPECT_NEAR(float(image.at(x, y)[c]), toByte(expected), 2.0f)
                        << "distance " << distance << " pixel " << x << "," << y << " channel " << c << " c1 "
                        << attenuation.x;
                }
            }
        }
    }
}

TEST(ViewerRender, DepthCueMatchesTheFormulaAtEyeDistances) {
    HeadlessRenderer renderer(kWidth, kHeight);
    const Camera camera = originCamera();
    const glm::vec3 od{0.8f, 0.6f, 0.4f};
    RenderSettings settings;
    settings.mode = ViewMode::Phong;
    settings.material = {1.0f, 0.0f, 0.0f, 10.0f, glm::vec3(1.0f)}; // I = Ia·Ka·Od = Od
    settings.fog.enabled = true;
    settings.fog.nearScale = 1.0f;
    settings.fog.farScale = 0.2f;
    settings.fog.nearDistance = 100.0f;
    settings.fog.farDistance = 400.0f;
    settings.fog.color = {0.1f, 0.2f, 0.9f};
    for (float distance : {50.0f, 250.0f, 350.0f, 600.0f}) {
        renderer.setScene(facingPlane(distance, od));
        const RgbaImage image = renderer.render(camera, settings);
        for (const auto& [x, y] : {std::pair{160, 120}, std::pair{10, 10}, std::pair{250, 60}}) {
            const glm::vec3 ray = camera.rayDirection(float(x) + 0.5f, float(y) + 0.5f, kWidth, kHeight);
            const float d = distance / ray.x; // Euclidean eye distance, not depth
            float s = 1.0f + (0.2f - 1.0f) * (d - 100.0f) / 300.0f;
            s = d <= 100.0f ? 1.0f : d >= 400.0f ? 0.2f : s;
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(float(image.at(x, y)[c]), toByte(s * od[c] + (1.0f - s) * settings.fog.color[c]),
                            2.0f)
                    << "distance " << distance << " pixel " << x << "," << y << " channel " << c;
        }
    }
    settings.fog.enabled = false;
    const RgbaImage clear = renderer.render(camera, settings);
    EXPECT_NEAR(float(clear.at(160, 120)[2]), toByte(od.b), 1.0f);
}

TEST(ViewerRender, BakedLightModesShowTheShiftedLightmapAndVertexColours) {
    // A 64-unit quad at x = 0 (lightmap page 0 = 200 100 50) and a vertex-lit triangle (100 60 20).
    bsp::Bsp map;
    bsp::Shader shader{};
    std::strncpy(shader.name, "textures/test/none", sizeof shader.name - 1);
    map.shaders.push_back(shader);
    const float corners[7][3] = {{0, -32, -32}, {0, 32, -32}, {0, 32, 32}, {0, -32, 32},
                                 {0, 40, -20},  {0, 90, -20}, {0, 65, 20}};
    for (int i = 0; i < 7; ++i) {
        bsp::DrawVert vertex{};
        std::memcpy(vertex.xyz, corners[i], sizeof vertex.xyz);
        vertex.normal[0] = -1.0f;
        vertex.lightmap[0] = vertex.lightmap[1] = 0.1f;
        vertex.st[0] = vertex.st[1] = 0.1f; // in the checker's first cell, inside the default image
        if (i >= 4) {
            vertex.color[0] = 100;
            vertex.color[1] = 60;
            vertex.color[2] = 20;
        }
        map.drawVerts.push_back(vertex);
    }
    map.drawIndexes = {0, 1, 2, 0, 2, 3, 0, 1, 2};
    bsp::Surface quad{};
    quad.surfaceType = bsp::SurfacePlanar;
    quad.numVerts = 4;
    quad.numIndexes = 6;
    bsp::Surface triangle = quad;
    triangle.surfaceType = bsp::SurfaceTriangles;
    triangle.firstVert = 4;
    triangle.numVerts = 3;
    triangle.firstIndex = 6;
    triangle.numIndexes = 3;
    triangle.lightmapNum = bsp::kLightmapByVertex;
    map.surfaces = {quad, triangle};
    for (int i = 0; i < bsp::kLightmapSize * bsp::kLightmapSize; ++i)
        map.lightmaps.insert(map.lightmaps.end(), {200, 100, 50});
    BspSceneOptions options;
    options.overbrightShift = 1;
    const Scene scene = buildBspScene(map, nullptr, nullptr, options);

    HeadlessRenderer renderer(kWidth, kHeight);
    renderer.setScene(scene);
    Camera camera = originCamera();
    camera.position = {-100.0f, 0.0f, 0.0f};
    RenderSettings settings;
    settings.mode = ViewMode::Lightmap;
    const RgbaImage baked = renderer.render(camera, settings);
    const glm::ivec2 quadPixel{160, 120};
    const glm::vec3 trianglePoint{0.0f, 65.0f, -5.0f};
    const glm::vec3 at = camera.project(trianglePoint, kWidth, kHeight);
    const glm::ivec2 trianglePixel{int(at.x), int(at.y)};
    // (200, 100, 50) << 1 = (400, 200, 100): clamped keeping the hue to (255, 127, 63).
    EXPECT_LE(maxChannelDifference(pixelOf(baked, quadPixel.x, quadPixel.y), {255, 127, 63}), 1.0f);
    EXPECT_LE(maxChannelDifference(pixelOf(baked, trianglePixel.x, trianglePixel.y), {200, 120, 40}), 1.0f);

    // No file system: the checker; all texture coordinates are in its first (magenta) cell.
    settings.mode = ViewMode::Texture;
    const RgbaImage texture = renderer.render(camera, settings);
    EXPECT_LE(maxChannelDifference(pixelOf(texture, quadPixel.x, quadPixel.y), {255, 0, 255}), 1.0f);
    // The engine replaces a shader whose image is missing by its default shader: the dark grey default
    // image, unlit, on both the lightmapped and the vertex-lit surface.
    settings.mode = ViewMode::Engine;
    const RgbaImage engine = renderer.render(camera, settings);
    const glm::vec3 seen = pixelOf(engine, quadPixel.x, quadPixel.y);
    EXPECT_LE(maxChannelDifference(seen, {32, 32, 32}), 1.0f) << seen.r << " " << seen.g << " " << seen.b;
    EXPECT_LE(maxChannelDifference(pixelOf(engine, trianglePixel.x, trianglePixel.y), {32, 32, 32}), 1.0f);
    // Outside the geometry: the clear colour.
    EXPECT_EQ(pixelOf(engine, 5, 5), glm::vec3(0.0f));
}

TEST(ViewerRender, WireframeOverlaysEdgesInTheWireColour) {
    HeadlessRenderer renderer(kWidth, kHeight);
    renderer.setScene(facingPlane(100.0f, glm::vec3(0.2f)));
    RenderSettings settings;
    settings.mode = ViewMode::Texture; // Od = 0.2 everywhere
    settings.wireColor = {1.0f, 1.0f, 0.0f};
    const auto countWire = [](const RgbaImage& image) {
        int count = 0;
        for (int y = 0; y < kHeight; ++y)
            for (int x = 0; x < kWidth; ++x)
                if (pixelOf(image, x, y) == glm::vec3(255, 255, 0)) ++count;
        return count;
    };
    EXPECT_EQ(countWire(renderer.render(originCamera(), settings)), 0);
    settings.wireframe = true;
    // The plane's one quad seen from its centre: its diagonal crosses the whole view.
    EXPECT_GT(countWire(renderer.render(originCamera(), settings)), kHeight / 2);
    settings.mode = ViewMode::Flat; // the overlay also works over the geometry-shader program
    EXPECT_GT(countWire(renderer.render(originCamera(), settings)), kHeight / 2);
}

TEST(ViewerRender, BrokenShaderSourcesReportTheCompilerLog) {
    ShaderSources sources = embeddedShaderSources();
    sources["scene.frag.glsl"] += "\nthis is not glsl\n";
    try {
        HeadlessRenderer renderer(16, 16, sources);
        FAIL() << "a broken shader compiled";
    } catch (const std::runtime_error& error) {
        EXPECT_NE(std::string(error.what()).find("scene.frag.glsl"), std::string::npos) << error.what();
    }
}

} // namespace
