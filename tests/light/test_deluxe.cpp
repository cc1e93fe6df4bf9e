// Deluxe maps (-deluxe, -deluxemode): a direction page after each light page, pointing at the lights. On
// the pointlights map: a 300-light at (-256, -256, 256), a 500-light coloured (1, 0.5, 0.2) at
// (256, -256, 256); the linear light and the spot do not reach the points used here.
#include <cmath>
#include <cstring>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "q3light/deluxe.h"
#include "support/test_support.h"

namespace {

const glm::vec3 kMainLight(-256.0f, -256.0f, 256.0f);
const glm::vec3 kColouredLight(256.0f, -256.0f, 256.0f);

// The planar surface through `point` with normal `normal`, and the texel of its grid that holds the point
// (lightmapOrigin/Vecs give the offset in luxels from luxel (0, 0)).
struct Texel {
    int surface = -1;
    int page = -1;
    int x = 0, y = 0;
};

Texel texelAt(const bsp::Bsp& b, const glm::vec3& point, const glm::vec3& normal) {
    for (size_t i = 0; i < b.surfaces.size(); ++i) {
        const bsp::Surface& s = b.surfaces[i];
        if (s.surfaceType != bsp::SurfacePlanar || s.lightmapNum < 0) continue;
        const glm::vec3 n(s.lightmapVecs[2][0], s.lightmapVecs[2][1], s.lightmapVecs[2][2]);
        if (glm::dot(n, normal) < 0.999f) continue;
        const glm::vec3 origin(s.lightmapOrigin[0], s.lightmapOrigin[1], s.lightmapOrigin[2]);
        if (std::abs(glm::dot(point - origin, n)) > 0.5f) continue;
        const glm::vec3 sv(s.lightmapVecs[0][0], s.lightmapVecs[0][1], s.lightmapVecs[0][2]);
        const glm::vec3 tv(s.lightmapVecs[1][0], s.lightmapVecs[1][1], s.lightmapVecs[1][2]);
        const int u = int(std::lround(glm::dot(point - origin, sv)));
        const int v = int(std::lround(glm::dot(point - origin, tv)));
        if (u < 0 || v < 0 || u >= s.lightmapWidth || v >= s.lightmapHeight) continue;
        return {int(i), s.lightmapNum, s.lightmapX + u, s.lightmapY + v};
    }
    ADD_FAILURE() << "no lightmapped surface at " << point.x << " " << point.y << " " << point.z;
    return {};
}

const uint8_t* pageTexel(const bsp::Bsp& b, int page, int x, int y) {
    return b.lightmaps.data() + size_t(page) * bsp::kLightmapBytes +
           (size_t(y) * bsp::kLightmapSize + size_t(x)) * 3;
}

// The direction the test expects: the two lights' unit directions weighted by (mean colour) · I · cosθ, with
// the point light's intensity at the point I = light · 7500 / d² (docs/light-options.md).
glm::vec3 expectedDirection(const glm::vec3& p, const glm::vec3& n) {
    glm::vec3 sum(0.0f);
    auto add = [&](const glm::vec3& origin, float light, const glm::vec3& colour) {
        const glm::vec3 d = origin - p;
        const float distance = glm::length(d);
        const glm::vec3 l = d / distance;
        const float cosTheta = glm::dot(n, l);
        if (cosTheta <= 0.0f) return;
        const float intensity = light * 7500.0f / (distance * distance);
        sum += l * intensity * (colour.x + colour.y + colour.z) / 3.0f * cosTheta;
    };
    add(kMainLight, 300.0f, glm::vec3(1.0f));
    add(kColouredLight, 500.0f, glm::vec3(1.0f, 0.5f, 0.2f));
    return glm::normalize(sum);
}

TEST(Deluxe, DirectionsPointAtTheLight) {
    const bsp::Bsp plain = q3test::compileTestMap("pointlights", "");
    const bsp::Bsp deluxe = q3test::compileTestMap("pointlights", "-deluxe");
    ASSERT_EQ(deluxe.numLightmaps(), 2 * plain.numLightmaps());
    for (const bsp::Surface& s : deluxe.surfaces) {
        if (s.lightmapNum >= 0) {
            EXPECT_EQ(s.lightmapNum % 2, 0);
        }
    }
    // Light pages are the plain compile's pages.
    for (int k = 0; k < plain.numLightmaps(); ++k)
        EXPECT_EQ(std::memcmp(plain.lightmaps.data() + size_t(k) * bsp::kLightmapBytes,
                              deluxe.lightmaps.data() + size_t(2 * k) * bsp::kLightmapBytes,
                              bsp::kLightmapBytes),
                  0)
            << "page " << k;
    EXPECT_NE(deluxe.entities.find("\"deluxeMapping\" \"1\""), std::string::npos);

    // Under the main light: straight up.
    const glm::vec3 up(0.0f, 0.0f, 1.0f);
    const Texel floor = texelAt(deluxe, glm::vec3(-256.0f, -256.0f, 0.0f), up);
    const glm::vec3 below = q3l::decodeDirection(pageTexel(deluxe, floor.page + 1, floor.x, floor.y));
    std::printf("[measured] floor under the light: %.3f %.3f %.3f\n", below.x, below.y, below.z);
    EXPECT_GT(glm::dot(glm::normalize(below), up), 0.99f);
    EXPECT_GT(glm::dot(glm::normalize(below), expectedDirection(glm::vec3(-256, -256, 0.5f), up)), 0.998f);

    // On the wall x = -512, below and beside the main light: toward it, tilted by the coloured light.
    const glm::vec3 wallPoint(-512.0f, -256.0f, 128.0f), wallNormal(1.0f, 0.0f, 0.0f);
    const Texel wall = texelAt(deluxe, wallPoint, wallNormal);
    const glm::vec3 side =
        glm::normalize(q3l::decodeDirection(pageTexel(deluxe, wall.page + 1, wall.x, wall.y)));
    const glm::vec3 expected = expectedDirection(wallPoint + wallNormal * 0.5f, wallNormal);
    std::printf("[measured] wall: %.3f %.3f %.3f, expected %.3f %.3f %.3f\n", side.x, side.y, side.z,
                expected.x, expected.y, expected.z);
    EXPECT_GT(glm::dot(side, expected), 0.995f);
}

TEST(Deluxe, TangentSpaceIsRelativeToTheSurface) {
    const bsp::Bsp world = q3test::compileTestMap("pointlights", "-deluxe -deluxemode 0");
    const bsp::Bsp tangent = q3test::compileTestMap("pointlights", "-deluxe -deluxemode 1");
    const glm::vec3 wallPoint(-512.0f, -256.0f, 128.0f), wallNormal(1.0f, 0.0f, 0.0f);
    const Texel wt = texelAt(world, wallPoint, wallNormal);
    const Texel tt = texelAt(tangent, wallPoint, wallNormal);
    const glm::vec3 w = glm::normalize(q3l::decodeDirection(pageTexel(world, wt.page + 1, wt.x, wt.y)));
    const glm::vec3 t = glm::normalize(q3l::decodeDirection(pageTexel(tangent, tt.page + 1, tt.x, tt.y)));
    // z is the component along the normal; the rest lies along the texture axes of the wall (y and z).
    EXPECT_NEAR(t.z, glm::dot(w, wallNormal), 0.02f);
    EXPECT_NEAR(std::hypot(t.x, t.y), std::hypot(w.y, w.z), 0.02f);
    // The wall's texture t axis is vertical: the light above shows in the tangent frame's y component.
    glm::vec3 sAxis, tAxis;
    q3l::surfaceTextureAxes(tangent, tt.surface, sAxis, tAxis);
    EXPECT_NEAR(std::abs(glm::normalize(tAxis).z), 1.0f, 1e-3f);
    EXPECT_NEAR(std::abs(t.y), std::abs(w.z), 0.02f);
}

TEST(Deluxe, Encoding) {
    const auto up = q3l::encodeDirection(glm::vec3(0.0f, 0.0f, 1.0f));
    EXPECT_EQ(up[0], 128);
    EXPECT_EQ(up[1], 128);
    EXPECT_EQ(up[2], 255);
    const auto down = q3l::encodeDirection(glm::vec3(0.0f, -1.0f, 0.0f));
    EXPECT_EQ(down[1], 0);
    const glm::vec3 d = glm::normalize(glm::vec3(0.3f, -0.5f, 0.8f));
    const auto bytes = q3l::encodeDirection(d);
    EXPECT_GT(glm::dot(glm::normalize(q3l::decodeDirection(bytes.data())), d), 0.9999f);
}

} // namespace
