// The scene's materials from the shader scripts: what q3map2's light stage reads from a shader that its
// BSP stage does not write into the BSP.
#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "bsp/filesystem.h"
#include "bsp/shader_script.h"
#include "q3light/options.h"
#include "q3light/scene.h"
#include "support/test_support.h"

namespace {

// The sun court (6 planar surfaces) with surface 0's shader renamed to `shader`, defined by `script`.
q3l::Scene courtWithShader(const std::string& shader, const std::string& script, bsp::Bsp& court,
                           bsp::ShaderLibrary& library) {
    court = bsp::readBsp(q3test::testMapsBase() + "/baseq3/maps/sun.bsp");
    const int renamed = int(court.shaders.size());
    bsp::Shader record = court.shaders[size_t(court.surfaces[0].shaderNum)];
    std::snprintf(record.name, sizeof record.name, "%s", shader.c_str());
    court.shaders.push_back(record);
    court.surfaces[0].shaderNum = renamed;
    library.addScript(script, "scripts/test.shader");
    const bsp::FileSystem fs(bsp::FileSystemOptions{{q3test::testMapsBase()}, "baseq3", ""});
    q3l::LightOptions options;
    return q3l::buildScene(court, library, fs, std::nullopt, {}, q3l::sceneSettings(options));
}

bool occludes(const q3l::OccluderMesh& mesh, int surface) {
    for (int32_t s : mesh.triangleSurface)
        if (s == surface) return true;
    return false;
}

// surfaceparm alphashadow, lightfilter and trans are compile-time flags (q3map2's BSP stage writes no game
// flag for them): the light stage must take them from the script. An alphashadow surface attenuates by its
// texture's alpha instead of blocking; a trans one lets light through.
TEST(Scene, CompileTimeSurfaceParmsComeFromTheScript) {
    bsp::Bsp court;
    bsp::ShaderLibrary library;
    const q3l::Scene grate =
        courtWithShader("textures/test/grate",
                        "textures/test/grate\n{\n\tsurfaceparm alphashadow\n\t{\n\t\tmap "
                        "textures/q3light_test/gray50.tga\n\t}\n}\n",
                        court, library);
    EXPECT_EQ(court.shaders[size_t(court.surfaces[0].shaderNum)].surfaceFlags & q3l::flags::SurfAlphaShadow,
              0);
    EXPECT_TRUE(grate.materials[0].alphaShadow);
    EXPECT_TRUE(occludes(grate.filtered, 0));
    EXPECT_FALSE(occludes(grate.opaque, 0));
    EXPECT_TRUE(occludes(grate.opaque, 1));

    bsp::Bsp court2;
    bsp::ShaderLibrary library2;
    const q3l::Scene glass = courtWithShader(
        "textures/test/glass", "textures/test/glass\n{\n\tsurfaceparm trans\n}\n", court2, library2);
    EXPECT_TRUE(glass.materials[0].translucent);
    EXPECT_FALSE(occludes(glass.opaque, 0));
    EXPECT_FALSE(occludes(glass.filtered, 0));
}

} // namespace
