// A sky box's colour by direction, as q3map2 takes it for the suns of q3map_skyLight (its default: the
// colour sampled from the sky's own images, not the shader's q3map_lightRGB).
//
// The six images of `skyparms <farbox>` (_lf _rt _ft _bk _up _dn) are each cut into 64 × 64 blocks; a
// block is a probe with the direction of its corner on the unit cube, (1, 1 − 2u/64, 1 − 2v/64) on the
// +x face (u the column, v the row), turned onto the face's side of the cube, and the block's mean colour
// (0..1) times that direction's cosine to the face's axis. The colour toward a direction d is the mean of
// the probes within 90° of d weighted by their cosine to d, over the probes on the allowed side of
// `limit` (q3map2 keeps the upper half for a dome above the horizon).
#pragma once

#include <array>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "bsp/image.h"

namespace q3l {

class SkyProbes {
  public:
    // The faces in q3map2's order: _lf, _rt, _ft, _bk, _up, _dn. nullopt when an image is missing.
    static std::optional<SkyProbes> fromImages(const std::array<std::optional<bsp::Image>, 6>& faces);

    // Cosine-weighted mean colour of the probes facing `direction` (unit) with normal·limit ≥ 0;
    // (0, 0, 0) when none does.
    glm::vec3 colour(const glm::vec3& direction, const glm::vec3& limit) const;

    static constexpr int kResolution = 64; // blocks per face side

  private:
    struct Probe {
        glm::vec3 normal;
        glm::vec3 colour;
    };
    std::vector<Probe> probes_;
};

} // namespace q3l
