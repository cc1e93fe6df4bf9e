// Preconditions of a lighting comparison: each file's surface records are safe to follow, and the two
// files hold the same geometry (same surfaces in the same order, same shaders, vertex and index counts,
// positions within a tolerance).
#pragma once

#include <optional>
#include <string>

#include "bsp/bsp.h"

namespace q3l::diff {

// Throws bsp::FormatError("name: problem") when a surface's vertex, index, shader or lightmap references
// fall outside the file's lumps, a patch has impossible dimensions, or a vertex position is not finite.
void checkSurfaceRecords(const bsp::Bsp& bsp, const std::string& name);

// nullopt when both files hold the same geometry; otherwise one line saying where they first differ
// (surface index and shader, and the vertex with both positions when a vertex moved).
// `tolerance` is in map units (largest allowed distance between corresponding vertices).
std::optional<std::string> findGeometryDifference(const bsp::Bsp& oldBsp, const std::string& oldName,
                                                  const bsp::Bsp& newBsp, const std::string& newName,
                                                  float tolerance);

} // namespace q3l::diff
