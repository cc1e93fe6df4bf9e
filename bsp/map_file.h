// Radiant .map source files: entities with brushes (Quake 3 plane-triple format, brushDef, brushDef3)
// and patchDef2 meshes. The light compiler reads the light entities and worldspawn keys from it.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "bsp/entities.h"

namespace bsp {

struct MapBrushSide {
    glm::dvec3 points[3];   // plane through three points, map units
    std::string texture;    // as written ("common/caulk")
    std::vector<double> texParams; // shift/rotate/scale (+flags) or brushDef's matrix, as written
};

struct MapBrush {
    enum class Kind { Quake3, BrushDef, BrushDef3 } kind = Kind::Quake3;
    std::vector<MapBrushSide> sides;
    int line = 0;
};

struct MapPatch {
    std::string texture;
    int width = 0, height = 0;
    std::vector<glm::vec3> xyz; // width × height control points, row-major as written
    std::vector<float> st;      // 2 per control point
    int line = 0;
    // The file lists `width` parenthesised groups of `height` points each: point j of group i is at
    // xyz[controlIndex(i, j)] (i < width, j < height).
    size_t controlIndex(int i, int j) const { return size_t(i) * size_t(height) + size_t(j); }
};

struct MapEntity {
    Entity entity;
    std::vector<MapBrush> brushes;
    std::vector<MapPatch> patches;
    int line = 0;
};

struct MapFile {
    std::vector<MapEntity> entities;
    // Entities whose classname starts with "light" (light, lightJunior, light_*), in file order.
    std::vector<const MapEntity*> lights() const;
    const MapEntity* worldspawn() const;
};

// Throws FormatError("name: line N: problem").
MapFile parseMap(std::string_view text, const std::string& name);
MapFile readMap(const std::string& path);

} // namespace bsp
