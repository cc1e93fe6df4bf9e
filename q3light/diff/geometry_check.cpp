#include "q3light/diff/geometry_check.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "bsp/error.h"

namespace q3l::diff {

namespace {

std::string formatPosition(const float xyz[3]) {
    char text[96];
    std::snprintf(text, sizeof text, "(%.2f %.2f %.2f)", double(xyz[0]), double(xyz[1]), double(xyz[2]));
    return text;
}

bool sameShaderName(const std::string& a, const std::string& b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
        if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i])))
            return false;
    return true;
}

bool finite3(const float v[3]) {
    return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

std::string shaderOf(const bsp::Bsp& bsp, size_t surface) {
    return bsp.shaderName(int(surface));
}

// Where two surfaces with the same index differ, or an empty string when they agree.
std::string surfaceDifference(const bsp::Bsp& oldBsp, const std::string& oldName, const bsp::Bsp& newBsp,
                              const std::string& newName, size_t index, float tolerance) {
    const bsp::Surface& a = oldBsp.surfaces[index];
    const bsp::Surface& b = newBsp.surfaces[index];
    const std::string oldShader = shaderOf(oldBsp, index);
    const std::string newShader = shaderOf(newBsp, index);
    const auto both = [&](const std::string& what, long long oldValue, long long newValue) {
        return what + " " + std::to_string(oldValue) + " in " + oldName + " but " + std::to_string(newValue) +
               " in " + newName;
    };
    if (!sameShaderName(oldShader, newShader))
        return "shader " + oldShader + " in " + oldName + " but " + newShader + " in " + newName;
    if (a.surfaceType != b.surfaceType) return both("surface type", a.surfaceType, b.surfaceType);
    if (a.numVerts != b.numVerts) return both("vertex count", a.numVerts, b.numVerts);
    if (a.surfaceType == bsp::SurfacePatch &&
        (a.patchWidth != b.patchWidth || a.patchHeight != b.patchHeight))
        return "patch size " + std::to_string(a.patchWidth) + "x" + std::to_string(a.patchHeight) + " in " +
               oldName + " but " + std::to_string(b.patchWidth) + "x" + std::to_string(b.patchHeight) +
               " in " + newName;
    if (a.numIndexes != b.numIndexes) return both("index count", a.numIndexes, b.numIndexes);
    for (int i = 0; i < a.numIndexes; ++i) {
        const int32_t oldIndex = oldBsp.drawIndexes[size_t(a.firstIndex + i)];
        const int32_t newIndex = newBsp.drawIndexes[size_t(b.firstIndex + i)];
        if (oldIndex != newIndex) return both("index " + std::to_string(i) + " is", oldIndex, newIndex);
    }
    for (int i = 0; i < a.numVerts; ++i) {
        const bsp::DrawVert& oldVert = oldBsp.drawVerts[size_t(a.firstVert + i)];
        const bsp::DrawVert& newVert = newBsp.drawVerts[size_t(b.firstVert + i)];
        const double dx = double(oldVert.xyz[0]) - newVert.xyz[0];
        const double dy = double(oldVert.xyz[1]) - newVert.xyz[1];
        const double dz = double(oldVert.xyz[2]) - newVert.xyz[2];
        const double distance = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (distance > double(tolerance)) {
            char apart[96];
            std::snprintf(apart, sizeof apart, "%.3g units apart (tolerance %.3g)", distance,
                          double(tolerance));
            return "vertex " + std::to_string(i) + " is at " + formatPosition(oldVert.xyz) + " in " +
                   oldName + " but " + formatPosition(newVert.xyz) + " in " + newName + ", " + apart;
        }
    }
    return {};
}

std::string describeSurface(const bsp::Bsp& bsp, size_t index) {
    const bsp::Surface& surface = bsp.surfaces[index];
    std::string text = "surface " + std::to_string(index) + " (" + shaderOf(bsp, index) + ", " +
                       std::to_string(surface.numVerts) + " vertices";
    if (surface.numVerts > 0)
        text += ", first at " + formatPosition(bsp.drawVerts[size_t(surface.firstVert)].xyz);
    return text + ")";
}

} // namespace

void checkSurfaceRecords(const bsp::Bsp& bsp, const std::string& name) {
    const auto fail = [&](size_t surface, const std::string& problem) {
        throw bsp::FormatError(name, "surface " + std::to_string(surface) + ": " + problem);
    };
    if (bsp.lightmaps.size() % size_t(bsp::kLightmapBytes) != 0)
        throw bsp::FormatError(name, "lightmap lump of " + std::to_string(bsp.lightmaps.size()) +
                                         " bytes is not a whole number of 128x128 RGB pages");
    for (size_t i = 0; i < bsp.surfaces.size(); ++i) {
        const bsp::Surface& surface = bsp.surfaces[i];
        if (surface.shaderNum < 0 || size_t(surface.shaderNum) >= bsp.shaders.size())
            fail(i, "shader " + std::to_string(surface.shaderNum) + " out of range");
        if (surface.numVerts < 0 || surface.firstVert < 0 ||
            size_t(surface.firstVert) + size_t(surface.numVerts) > bsp.drawVerts.size())
            fail(i, "vertices out of range");
        if (surface.numIndexes < 0 || surface.firstIndex < 0 ||
            size_t(surface.firstIndex) + size_t(surface.numIndexes) > bsp.drawIndexes.size())
            fail(i, "indexes out of range");
        for (int k = 0; k < surface.numIndexes; ++k) {
            const int32_t index = bsp.drawIndexes[size_t(surface.firstIndex + k)];
            if (index < 0 || index >= surface.numVerts)
                fail(i, "index " + std::to_string(k) + " (" + std::to_string(index) + ") out of range");
        }
        if (surface.surfaceType == bsp::SurfacePatch) {
            const bool odd = surface.patchWidth >= 3 && surface.patchHeight >= 3 &&
                             surface.patchWidth % 2 == 1 && surface.patchHeight % 2 == 1;
            if (!odd || int64_t(surface.patchWidth) * surface.patchHeight != surface.numVerts)
                fail(i, "patch size " + std::to_string(surface.patchWidth) + "x" +
                            std::to_string(surface.patchHeight) + " does not fit its " +
                            std::to_string(surface.numVerts) + " vertices");
        }
        if (surface.lightmapNum >= bsp.numLightmaps())
            fail(i, "lightmap page " + std::to_string(surface.lightmapNum) + " but the file has " +
                        std::to_string(bsp.numLightmaps()));
        // Lightmap coordinates may be NaN in real files (q3map2 leaves them so on vertex-lit patches); the
        // sampler copes with that, positions have to be finite.
        for (int k = 0; k < surface.numVerts; ++k)
            if (!finite3(bsp.drawVerts[size_t(surface.firstVert + k)].xyz))
                fail(i, "vertex " + std::to_string(k) + " has a non-finite position");
    }
}

std::optional<std::string> findGeometryDifference(const bsp::Bsp& oldBsp, const std::string& oldName,
                                                  const bsp::Bsp& newBsp, const std::string& newName,
                                                  float tolerance) {
    const size_t common = std::min(oldBsp.surfaces.size(), newBsp.surfaces.size());
    std::string countNote;
    if (oldBsp.surfaces.size() != newBsp.surfaces.size())
        countNote = "surface count differs (" + std::to_string(oldBsp.surfaces.size()) + " in " + oldName +
                    ", " + std::to_string(newBsp.surfaces.size()) + " in " + newName + "); ";
    for (size_t i = 0; i < common; ++i) {
        const std::string difference = surfaceDifference(oldBsp, oldName, newBsp, newName, i, tolerance);
        if (!difference.empty())
            return countNote + "geometry differs first at surface " + std::to_string(i) + " (" +
                   shaderOf(oldBsp, i) + "): " + difference;
    }
    if (oldBsp.surfaces.size() > common)
        return countNote + "the first extra one is " + describeSurface(oldBsp, common) + " in " + oldName;
    if (newBsp.surfaces.size() > common)
        return countNote + "the first extra one is " + describeSurface(newBsp, common) + " in " + newName;
    return std::nullopt;
}

} // namespace q3l::diff
