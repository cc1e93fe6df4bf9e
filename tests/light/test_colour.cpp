// The byte conversion (colour.cpp) as q3map2's ColorToBytes does it.
#include <cmath>

#include <gtest/gtest.h>

#include "q3light/colour.h"

namespace {

TEST(Colour, BytesAreTruncatedAsQ3map2StoresThem) {
    const q3l::ColourPipeline plain;
    EXPECT_EQ(plain.toBytes({37.9f, 0.99f, 254.5f}), (std::array<uint8_t, 3>{37, 0, 254}));
    EXPECT_EQ(plain.toBytes({-3.0f, 300.0f, 150.0f}), (std::array<uint8_t, 3>{0, 255, 127}));
}

TEST(Colour, CompensateComesBeforeTheClamp) {
    // q3map2 divides by compensate, then clamps at 255: 400 with -compensate 2 is 200, not 127.
    const q3l::ColourPipeline halved{1.0f, 0.0f, 2.0f};
    EXPECT_EQ(halved.toBytes({400.0f, 100.0f, 0.0f}), (std::array<uint8_t, 3>{200, 50, 0}));
    EXPECT_EQ(halved.toBytes({1020.0f, 510.0f, 0.0f}), (std::array<uint8_t, 3>{255, 127, 0}));
}

TEST(Colour, ExposureKeepsTheHue) {
    // The largest channel through 255 · (1 − e^(−m/E)), the others scaled by the same factor.
    const q3l::ColourPipeline exposed{1.0f, 100.0f, 1.0f};
    const auto b = exposed.toBytes({200.0f, 100.0f, 50.0f});
    const float top = 255.0f * (1.0f - std::exp(-2.0f));
    EXPECT_EQ(b[0], uint8_t(top));
    EXPECT_EQ(b[1], uint8_t(top * 0.5f));
    EXPECT_EQ(b[2], uint8_t(top * 0.25f));
}

TEST(Colour, ContrastAndSaturationAsQ3map2s) {
    // -contrast 0 is no change; -contrast 100 pulls values away from 128 by k = 259·355 / (255·159).
    EXPECT_FLOAT_EQ(q3l::contrastFactor(0.0f), 1.0f);
    q3l::ColourPipeline contrasted;
    contrasted.contrastFactor = q3l::contrastFactor(100.0f);
    const float k = 259.0f * 355.0f / (255.0f * 159.0f);
    const auto b = contrasted.toBytes({150.0f, 128.0f, 100.0f});
    EXPECT_EQ(b[0], uint8_t(k * 22.0f + 128.0f));
    EXPECT_EQ(b[1], 128);
    EXPECT_EQ(b[2], uint8_t(128.0f - k * 28.0f));
    // Saturation 0: every channel the linear luminance 0.3086 r + 0.6094 g + 0.0820 b.
    q3l::ColourPipeline grey;
    grey.saturation = 0.0f;
    const auto g = grey.toBytes({200.0f, 100.0f, 0.0f});
    const uint8_t want = uint8_t(0.3086f * 200.0f + 0.6094f * 100.0f);
    EXPECT_EQ(g, (std::array<uint8_t, 3>{want, want, want}));
}

} // namespace
