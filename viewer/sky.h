// The engine's sky (skyParms): a box around the eye, each face a 9 × 9 grid, textured with the far box images
// and, for the cloud layers, with coordinates from where the view ray meets a dome of the cloud height.
#pragma once

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "mesh.h"

namespace q3view {

// The far box faces in the engine's drawing order and the image suffix each one shows.
inline constexpr const char* kSkyFaceSuffixes[6] = {"rt", "lf", "bk", "ft", "up", "dn"};

// Face `face` (0..5, the order of kSkyFaceSuffixes) at face coordinates s, t in −1..1: the direction from the
// eye (not unit; its largest component is 1) and the far box image coordinate ((s+1)/2, 1 − (t+1)/2).
glm::vec3 skyFaceDirection(int face, float s, float t);
glm::vec2 skyBoxSt(float s, float t);
// Cloud coordinates for a view direction: the ray from the eye meets a sphere of radius 4096 + height centred
// 4096 units below the eye; (acos x, acos y) of the unit vector from that centre.
glm::vec2 cloudSt(const glm::vec3& direction, float cloudHeight);

// The box (positions relative to the eye, `distance` map units to each face) with box and cloud faces.
SkyGeometry makeSkyGeometry(float cloudHeight, float distance = 2048.0f);

} // namespace q3view
