// Runs scripts/gallery.sh (sphere series only) with the built q3view and checks the images against the
// Phong equation the script's settings give:
//   one white light with fatt = 1 and Ip = 1, Ia = 1, Od = (0.8, 0.5, 0.3), Os = 1;
//   I = Ka·Od + Kd·Od·(N·L) + Ks·(N·H)^n.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <optional>
#include <set>

#include <glm/geometric.hpp>

#include "camera.h"
#include "headless.h"
#include "lighting.h"
#include "tests/support/test_support.h"

namespace {

using namespace q3view;

constexpr int kWidth = 320;
constexpr int kHeight = 240;
constexpr float kRadius = 64.0f;                 // q3view's synthetic sphere, at the origin
const glm::vec3 kOd{0.8f, 0.5f, 0.3f};           // --object-color in the script
const glm::vec3 kLight{-250.0f, 200.0f, 200.0f}; // --light in the script

// q3view's default camera for synthetic scenes.
Camera syntheticCamera() {
    Camera camera;
    camera.position = {-300.0f, 0.0f, 0.0f};
    camera.fovX = 40.0f;
    return camera;
}

std::optional<glm::vec3> sphereHit(const Camera& camera, int x, int y) {
    const glm::vec3 direction = camera.rayDirection(float(x) + 0.5f, float(y) + 0.5f, kWidth, kHeight);
    const glm::vec3 toCentre = -camera.position;
    const float along = glm::dot(toCentre, direction);
    const float squared = glm::dot(toCentre, toCentre) - along * along;
    if (squared > kRadius * kRadius) return std::nullopt;
    return camera.position + direction * (along - std::sqrt(kRadius * kRadius - squared));
}

// The script's images, read back. ctest runs every TEST in its own process, so one TEST renders the gallery
// once and runs every check on it.
class Gallery {
  public:
    Gallery() {
        const std::filesystem::path out = q3test::tempDir("viewer_gallery");
        std::string output;
        const std::string command = (q3test::sourceDir() / "scripts" / "gallery.sh").string() + " --q3view " +
                                    Q3VIEW_EXECUTABLE + " --out " + out.string() +
                                    " --size 320x240 --no-maps";
        status_ = q3test::run(command, &output);
        output_ = output;
        if (status_ != 0) return;
        for (const char* name : {"ambient_ka025", "ambient_ka050", "ambient_ka075", "diffuse_kd040",
                                 "specular_n003", "specular_n010", "specular_n100", "coarse_flat_n100",
                                 "coarse_gouraud_n100", "coarse_phong_n100"}) {
            const std::filesystem::path path = out / (std::string(name) + ".png");
            if (std::filesystem::exists(path)) images_[name] = readRgbaImage(path.string());
        }
    }
    int status() const { return status_; }
    const std::string& output() const { return output_; }

    const RgbaImage& image(const std::string& name) const {
        const auto found = images_.find(name);
        if (found == images_.end()) {
            ADD_FAILURE() << name << ".png was not written";
            static const RgbaImage empty;
            return empty;
        }
        EXPECT_EQ(found->second.width, kWidth);
        EXPECT_EQ(found->second.height, kHeight);
        return found->second;
    }

  private:
    int status_ = -1;
    std::string output_;
    std::map<std::string, RgbaImage> images_;
};

// Pixels on the sphere and clear of its silhouette (where the 64-segment outline and the sphere differ).
template <typename Visit> void forInteriorPixels(Visit visit) {
    const Camera camera = syntheticCamera();
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x)
            if (const std::optional<glm::vec3> hit = sphereHit(camera, x, y))
                if (glm::dot(*hit / kRadius, glm::normalize(camera.position - *hit)) > 0.2f)
                    visit(x, y, *hit);
}

void checkAmbientBrightnessIsKaTimesOd(const Gallery& gallery) {
    float previous = 0.0f;
    for (const auto& [name, ka] : {std::pair{"ambient_ka025", 0.25f}, std::pair{"ambient_ka050", 0.50f},
                                   std::pair{"ambient_ka075", 0.75f}}) {
        const RgbaImage& picture = gallery.image(name);
        if (picture.pixels.empty()) continue;
        glm::dvec3 sum(0.0);
        int count = 0;
        forInteriorPixels([&](int x, int y, const glm::vec3&) {
            const uint8_t* p = picture.at(x, y);
            sum += glm::dvec3(p[0], p[1], p[2]);
            ++count;
        });
        ASSERT_GT(count, 1000);
        const glm::dvec3 mean = sum / double(count);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(mean[c], ka * kOd[c] * 255.0, 1.0) << name << " channel " << c;
        EXPECT_GT(mean.r, previous + 40.0); // Ka steps of 0.25 × 0.8 × 255 = 51
        previous = float(mean.r);
    }
}

void checkDiffuseImageFollowsLambert(const Gallery& gallery) {
    const RgbaImage& ambient = gallery.image("ambient_ka025");
    const RgbaImage& diffuse = gallery.image("diffuse_kd040");
    if (ambient.pixels.empty() || diffuse.pixels.empty()) return;
    double errorSum = 0.0;
    float largestError = 0.0f;
    int count = 0, brighter = 0;
    forInteriorPixels([&](int x, int y, const glm::vec3& hit) {
        const glm::vec3 n = hit / kRadius;
        const float nDotL = std::max(0.0f, glm::dot(n, glm::normalize(kLight - hit)));
        for (int c = 0; c < 3; ++c) {
            const float expected = std::min(1.0f, 0.25f * kOd[c] + 0.40f * kOd[c] * nDotL) * 255.0f;
            const float error = std::abs(float(diffuse.at(x, y)[c]) - expected);
            errorSum += error;
            largestError = std::max(largestError, error);
        }
        if (diffuse.at(x, y)[0] > ambient.at(x, y)[0] + 1) ++brighter;
        ++count;
    });
    ASSERT_GT(count, 1000);
    // The 64 × 32 mesh's interpolated normals are within a fraction of a degree of the sphere's.
    EXPECT_LT(errorSum / (3.0 * count), 1.5);
    EXPECT_LT(largestError, 6.0f);
    EXPECT_GT(brighter, count / 2); // the lit half gains Kd·Od·(N·L)
}

void checkHighlightAreaShrinksWithShininessAsTheEquationPredicts(const Gallery& gallery) {
    // Highlight: where the specular term Ks·(N·H)^n adds ≥ 12/255 to the blue channel (blue does not clip:
    // 0.25·0.3 + 0.4·0.3 + 1 > 1 only at the very peak, which is inside the highlight either way).
    const RgbaImage& base = gallery.image("diffuse_kd040");
    if (base.pixels.empty()) return;
    const Camera camera = syntheticCamera();
    constexpr float kThreshold = 12.0f / 255.0f;
    std::vector<int> measured, predicted;
    for (const auto& [name, n] : {std::pair{"specular_n003", 3.0f}, std::pair{"specular_n010", 10.0f},
                                  std::pair{"specular_n100", 100.0f}}) {
        const RgbaImage& picture = gallery.image(name);
        if (picture.pixels.empty()) return;
        int area = 0, expectedArea = 0;
        forInteriorPixels([&](int x, int y, const glm::vec3& hit) {
            if (int(picture.at(x, y)[2]) - int(base.at(x, y)[2]) >= 12) ++area;
            const glm::vec3 normal = hit / kRadius;
            const glm::vec3 l = glm::normalize(kLight - hit);
            const glm::vec3 v = glm::normalize(camera.position - hit);
            if (glm::dot(normal, l) > 0.0f &&
                std::pow(std::max(0.0f, glm::dot(normal, glm::normalize(l + v))), n) >= kThreshold)
                ++expectedArea;
        });
        measured.push_back(area);
        predicted.push_back(expectedArea);
        // Within 5% (+ a rim of rounding pixels) of the area the equation gives on the exact sphere.
        EXPECT_NEAR(area, expectedArea, 0.05 * expectedArea + 20) << name;
    }
    ASSERT_EQ(measured.size(), size_t(3));
    EXPECT_GT(measured[0], measured[1]);
    EXPECT_GT(measured[1], measured[2]);
    EXPECT_GT(measured[2], 0);
}

void checkCoarseSphereShowsFacetsBlendedAndSharpHighlights(const Gallery& gallery) {
    const RgbaImage& flat = gallery.image("coarse_flat_n100");
    const RgbaImage& gouraud = gallery.image("coarse_gouraud_n100");
    const RgbaImage& phong = gallery.image("coarse_phong_n100");
    if (flat.pixels.empty() || gouraud.pixels.empty() || phong.pixels.empty()) return;
    const auto peak = [](const RgbaImage& picture) {
        int best = 0;
        for (int y = 0; y < kHeight; ++y)
            for (int x = 0; x < kWidth; ++x)
                best = std::max(best, int(picture.at(x, y)[2]));
        return best;
    };
    // Phong reaches N = H: blue = min(1, 0.25·0.3 + 0.4·0.3·(N·L) + 1) = 255 at the peak.
    EXPECT_EQ(peak(phong), 255);
    EXPECT_LT(peak(gouraud), peak(phong));
    // Flat: few distinct colours (one per visible face), Phong: many.
    const auto distinct = [](const RgbaImage& picture) {
        std::set<uint32_t> colours;
        for (size_t i = 0; i < picture.pixels.size(); i += 4)
            colours.insert(uint32_t(picture.pixels[i]) << 16 | uint32_t(picture.pixels[i + 1]) << 8 |
                           picture.pixels[i + 2]);
        return colours.size();
    };
    EXPECT_LT(distinct(flat), size_t(16 * 8 + 2));
    EXPECT_GT(distinct(phong), size_t(1000));
}

TEST(ViewerGallery, ImagesFollowThePhongEquation) {
    const Gallery gallery;
    ASSERT_EQ(gallery.status(), 0) << gallery.output();
    {
        SCOPED_TRACE("ambient series");
        checkAmbientBrightnessIsKaTimesOd(gallery);
    }
    {
        SCOPED_TRACE("diffuse");
        checkDiffuseImageFollowsLambert(gallery);
    }
    {
        SCOPED_TRACE("specular series");
        checkHighlightAreaShrinksWithShininessAsTheEquationPredicts(gallery);
    }
    {
        SCOPED_TRACE("coarse sphere");
        checkCoarseSphereShowsFacetsBlendedAndSharpHighlights(gallery);
    }
}

} // namespace
