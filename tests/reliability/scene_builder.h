// Purpose-built BSPs for the numerical robustness tests: drawn quads and patches, solid box brushes that
// occlude, and light entities, written as an unlit BSP (what the BSP stage leaves) plus a .map holding
// the same entities, in a copy of maps/testmaps so that the q3light_test shaders and textures resolve.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "bsp/bsp.h"
#include "bsp/entities.h"

namespace q3rel {

class SceneBuilder {
  public:
    SceneBuilder();

    // A planar surface: the parallelogram corner, corner + u, corner + u + v, corner + v, facing `normal`.
    // `surfaceFlags`: the shader record's (what the BSP stage writes from the surfaceparms).
    int quad(const glm::vec3& corner, const glm::vec3& u, const glm::vec3& v, const glm::vec3& normal,
             const std::string& shader = "textures/q3light_test/gray50", int surfaceFlags = 0);
    // A flat 3×3 patch over the same parallelogram (control points on it), facing `normal`.
    int flatPatch(const glm::vec3& corner, const glm::vec3& u, const glm::vec3& v, const glm::vec3& normal,
                  const std::string& shader = "textures/q3light_test/gray50");
    // A 3×3 patch of the given control points (row-major, 3 a row) and their normals.
    int patch(const std::array<glm::vec3, 9>& controls, const std::array<glm::vec3, 9>& normals,
              const std::string& shader = "textures/q3light_test/gray50");
    // An axis-aligned solid brush (blocks light; not drawn). Returns the brush index.
    int solidBox(const glm::vec3& mins, const glm::vec3& maxs);
    // A solid box with its six faces drawn as quads facing out.
    void drawnBox(const glm::vec3& mins, const glm::vec3& maxs,
                  const std::string& shader = "textures/q3light_test/gray50");
    // A closed room: solid walls `thickness` thick around the inside box [mins, maxs], their inner faces
    // drawn facing in.
    void room(const glm::vec3& mins, const glm::vec3& maxs, float thickness = 16.0f,
              const std::string& shader = "textures/q3light_test/gray50");

    // A point light entity ("light" key = intensity; colour as written, may be "nan nan nan").
    void light(const glm::vec3& origin, float intensity, const std::string& color = "");
    // Any entity (worldspawn is made automatically).
    void entity(const bsp::Entity& e) { entities_.push_back(e); }
    void worldspawnKey(const std::string& key, const std::string& value);

    // Finishes the BSP (model 0 bounds, one leaf holding every brush, the entity lump).
    bsp::Bsp build() const;
    // Copies maps/testmaps to `root` (once) and writes root/baseq3/maps/NAME.bsp and NAME.map; returns the
    // .map path to hand to q3light.
    std::filesystem::path write(const std::filesystem::path& root, const std::string& name) const;
    // The entity text of the .map written beside the BSP.
    std::string mapText() const;

  private:
    int shaderIndex(const std::string& name, int surfaceFlags, int contentFlags);
    int plane(const glm::vec3& normal, float dist);

    bsp::Bsp bsp_;
    std::vector<bsp::Entity> entities_;
    bsp::Entity worldspawn_;
};

// The lightmap value (0–255 per channel, bilinear) of surface `surface` at the world point, or nullopt
// when the point is outside the surface. Planar/soup surfaces: barycentric over its triangles; patches
// (flat ones, as SceneBuilder makes): bilinear over the control grid.
std::optional<glm::vec3> lightmapOfSurfaceAt(const bsp::Bsp& bsp, int surface, const glm::vec3& point);

// Runs q3light -light ARGS on a .map; returns the lit BSP; fails the test (ADD_FAILURE) on a non-zero exit.
bsp::Bsp compile(const std::filesystem::path& map, const std::string& args, std::string* output = nullptr);

} // namespace q3rel
