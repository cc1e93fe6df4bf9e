#include "q3light/sky_probes.h"

#include <algorithm>

#include <glm/geometric.hpp>

namespace q3l {

namespace {

// A direction given on the +x face (the _rt image) turned onto face `face` of the cube, faces in q3map2's
// order _lf, _rt, _ft, _bk, _up, _dn: _lf faces −x, _ft −y, _bk +y, _up +z, _dn −z.
glm::vec3 onFace(int face, const glm::vec3& d) {
    switch (face) {
    case 0:
        return {-d.x, -d.y, d.z};
    case 1:
        return d;
    case 2:
        return {d.y, -d.x, d.z};
    case 3:
        return {-d.y, d.x, d.z};
    case 4:
        return {-d.z, d.y, d.x};
    default:
        return {d.z, d.y, -d.x};
    }
}

} // namespace

std::optional<SkyProbes> SkyProbes::fromImages(const std::array<std::optional<bsp::Image>, 6>& faces) {
    for (const auto& image : faces)
        if (!image || image->width <= 0 || image->height <= 0) return std::nullopt;
    SkyProbes out;
    constexpr int n = kResolution;
    out.probes_.reserve(size_t(6 * n * n));
    for (int face = 0; face < 6; ++face) {
        const bsp::Image& image = *faces[size_t(face)];
        for (int u = 0; u < n; ++u)
            for (int v = 0; v < n; ++v) {
                // The block's corner direction (not its centre, as in q3map2) and its mean colour.
                const glm::vec3 local =
                    glm::normalize(glm::vec3(1.0f, 1.0f - float(u) * 2.0f / n, 1.0f - float(v) * 2.0f / n));
                const int x0 = image.width * u / n, x1 = std::max(x0 + 1, image.width * (u + 1) / n);
                const int y0 = image.height * v / n, y1 = std::max(y0 + 1, image.height * (v + 1) / n);
                glm::vec3 sum(0.0f);
                for (int x = x0; x < x1; ++x)
                    for (int y = y0; y < y1; ++y) {
                        const uint8_t* t = image.texel(x, y);
                        sum += glm::vec3(t[0], t[1], t[2]);
                    }
                const glm::vec3 mean = sum / float((x1 - x0) * (y1 - y0));
                out.probes_.push_back({onFace(face, local), mean * local.x / 255.0f});
            }
    }
    return out;
}

glm::vec3 SkyProbes::colour(const glm::vec3& direction, const glm::vec3& limit) const {
    glm::vec3 sum(0.0f);
    float weight = 0.0f;
    for (const Probe& p : probes_) {
        const float d = glm::dot(p.normal, direction);
        if (d > 0.0f && glm::dot(p.normal, limit) >= 0.0f) {
            sum += p.colour * d;
            weight += d;
        }
    }
    return weight > 0.0f ? sum / weight : sum;
}

} // namespace q3l
