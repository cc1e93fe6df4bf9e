// Deluxe maps (-deluxe): per luxel, the dominant direction the light arrives from, stored as a second page
// after each lightmap page (page 2k light, 2k + 1 its directions; surfaces' lightmapNum doubles), as q3map2
// stores them for engines with deluxe (normal-mapped) lighting.
//
// Dominant direction: every light reaching the luxel's sample point (DirectLighting::lightArrivals, 64 luxels
// a call so that the shadow rays go in packets: points, spots, suns, area lights, sky) contributes its unit
// direction l weighted by its brightness on the surface,
//
//   D = Σ_lights  lum(c_l) · max(n · l, 0) · l,     lum(c) = (c.r + c.g + c.b) / 3,     d = D / |D|
//
// and d = n where no light arrives. Mode 0 stores d in world space; mode 1 in the surface's tangent frame
// (x along the texture's s direction, y along t, z the normal; s and t from the surface's texture
// coordinates, made orthonormal to the luxel normal). Each component is stored as round((d·0.5 + 0.5)·255).
// Bounced light does not add to the direction.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "q3light/direct.h"
#include "q3light/lightmap_alloc.h"

namespace q3l {

// Unit directions per luxel of every grid (layout order); `tangentSpace`: mode 1.
std::vector<std::vector<glm::vec3>> computeDeluxeDirections(const DirectLighting& lighting,
                                                            const LightmapLayout& layout, bool tangentSpace);

// The stored bytes of a unit direction.
std::array<uint8_t, 3> encodeDirection(const glm::vec3& direction);
// The direction back from its bytes (not normalised).
glm::vec3 decodeDirection(const uint8_t* bytes);

// The surface's mean texture-space tangent (along s) and bitangent (along t), world space, not normalised;
// zero when the texture coordinates are degenerate.
void surfaceTextureAxes(const bsp::Bsp& bsp, int surface, glm::vec3& sAxis, glm::vec3& tAxis);

} // namespace q3l
