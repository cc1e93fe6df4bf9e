// Parity with q3map2 2.5.17n, without q3map2: q3light lights the unlit OACMP maps of maps/parity/ (q3map2's
// own BSP-stage output) with each option set, and its result is compared with q3map2's, recorded as
// fingerprints by scripts/record-parity.sh (tests/diff/data/parity/MAP/SET.json; fingerprint.h). The bounds
// are the parity issue's; where q3light does not meet one yet, the case names its present bound and the
// reason (docs/lighting.md, "Parity with q3map2"), so that it can only get better.
#include <filesystem>
#include <sstream>

#include <gtest/gtest.h>

#include "bsp/bsp.h"
#include "q3light/diff/fingerprint.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

struct Bounds {
    double lightmapMean = 1.0, lightmapPsnr = 32.0;
    double vertexMean = 2.0, vertexPsnr = 30.0;
    double gridMean = 1.5, gridPsnr = 30.0, gridDegrees = 5.0;
    double surfaceMean = 12.0; // no drawn lightmapped surface's mean further off (all channels)
    int extraSurfaces = 0;     // surfaces allowed beyond surfaceMean (each named below where > 0)
    double noiseAbove = 0.5;   // luxel noise (p75) at most q3map2's + this
    double pagesRatio = 1.0;   // pages at most q3map2's × this
};

struct ParityCase {
    std::string map, set;
    Bounds bounds;
};

// Where a bound of the issue is not met yet, the case holds the present figure (measured 2026-12-18, a
// little margin for the thread-independent but platform-dependent last bits) so that it can only get
// better; docs/lighting.md, "Parity with q3map2", names each. The lightmaps are compared where a player can
// see them: points buried in solid are left out (surface_mesh.h, buriedInSolid; q3map2 keeps no luxels
// there). Not met: surfaces off by more than 12 on oacmpdm5 (8 with -fast; 28 and 32 with the bounce and
// -super 2: thin strips, surfaces beside point lights; two 1.2-unit q3j/white strips at the bottom of a
// notch, which q3map2 samples 8 units out of it, through the notch's wall: q3light's samples stay in sight of
// their surface, DirectNumerics.ThinWallDoesNotLeak); vertex colours with the bounce on oacmpdm5 and
// oacmpdm8, of lightmapped surfaces, which take the luxels at their surfaces' corners, where q3map2 samples
// on the wall beside (the vertex-lit ones take q3map2's bounce lights: bounce_lights.h).
struct Present {
    double lightmapPsnr = 32.0, vertexPsnr = 30.0, gridPsnr = 30.0;
    int extraSurfaces = 0;
    double lightmapMean = 1.0, vertexMean = 2.0, noiseAbove = 0.5;
};
Bounds present(const Present& p) {
    Bounds b;
    b.lightmapPsnr = p.lightmapPsnr;
    b.vertexPsnr = p.vertexPsnr;
    b.gridPsnr = p.gridPsnr;
    b.extraSurfaces = p.extraSurfaces;
    b.lightmapMean = p.lightmapMean;
    b.vertexMean = p.vertexMean;
    b.noiseAbove = p.noiseAbove;
    return b;
}

// Cases whose q3map2 fingerprint is recorded (scripts/record-parity.sh MAP SET adds one).
std::vector<ParityCase> cases() {
    return {
        {"oacmpdm5", "fast", present({.extraSurfaces = 8})},
        {"oacmpdm5", "defaults", present({.extraSurfaces = 8})},
        {"oacmpdm5", "bounce", present({.vertexPsnr = 28.5, .extraSurfaces = 28})},
        {"oacmpdm5", "super", present({.extraSurfaces = 32})},
        {"oacmpdm5", "deluxe", present({.extraSurfaces = 8})},
        {"oacmpdm5", "dirty", present({.extraSurfaces = 7})},
        {"oacmpdm8", "fast", present({})},
        {"oacmpdm8", "defaults", present({})},
        {"oacmpdm8", "bounce", present({.vertexPsnr = 29.5, .extraSurfaces = 5})},
        {"oacmpdm8", "deluxe", present({})},
        {"oacmpdm8", "dirty", present({.extraSurfaces = 2})},
        {"oacmpdm8", "super", present({.extraSurfaces = 2})},
        {"oacmpctf1", "fast", present({.extraSurfaces = 2})},
        {"oacmpctf1", "defaults", present({.extraSurfaces = 2})},
        {"oacmpctf1", "bounce", present({.vertexPsnr = 29.9, .extraSurfaces = 2})},
        {"oacmpctf1", "deluxe", present({.extraSurfaces = 2})},
        {"oacmpctf1", "dirty", present({.extraSurfaces = 4})},
        {"oacmpctf1", "super", present({.extraSurfaces = 2})},
        // Not one of the three: the suite's check that the causes found hold beyond them. Its many
        // area lights and sky leave more to find (docs/lighting.md, "Parity with q3map2").
        {"oacmpdm6", "fast",
         present({.lightmapPsnr = 30.3, .vertexPsnr = 22.2, .gridPsnr = 29.0, .extraSurfaces = 63})},
    };
}

void PrintTo(const ParityCase& c, std::ostream* os) {
    *os << c.map << " " << c.set;
}

std::string optionsOf(const q3l::diff::Fingerprint& f) {
    const std::string marker = "-light";
    const size_t at = f.source.find(marker);
    return at == std::string::npos ? std::string() : f.source.substr(at + marker.size());
}

class Parity : public testing::TestWithParam<ParityCase> {};

TEST_P(Parity, MatchesQ3map2WithinTheBounds) {
    const ParityCase& c = GetParam();
    const fs::path data = q3test::sourceDir() / "tests/diff/data/parity" / c.map / (c.set + ".json");
    const q3l::diff::Fingerprint reference = q3l::diff::readFingerprint(data.string());

    const std::string tag = "parity_" + c.map + "_" + c.set;
    const bsp::Bsp lit = q3test::lightParityMap(c.map, optionsOf(reference), tag);
    ASSERT_FALSE(testing::Test::HasFailure());
    const q3l::diff::FingerprintComparison r = q3l::diff::compareWithFingerprint(reference, lit, tag);
    const Bounds& b = c.bounds;
    int offSurfaces = 0;
    std::ostringstream worst;
    for (const q3l::diff::SurfaceMeanDifference& s : r.surfaces)
        if (s.maxAbs() > b.surfaceMean) {
            ++offSurfaces;
            worst << " " << s.surface << " " << s.shader << " " << s.maxAbs() << ";";
        }
    std::printf("[parity] %s %s: lightmaps %+.2f / %.1f dB, vertex %+.2f / %.1f dB, grid ambient %+.2f / "
                "%.1f dB, directed %+.2f / %.1f dB, direction %.2f deg, surfaces off by > %.0f: %d, pages "
                "%d / %d, noise %.2f / %.2f\n",
                c.map.c_str(), c.set.c_str(), r.lightmapMean, r.lightmap.psnr, r.vertex.mean, r.vertex.psnr,
                r.gridAmbient.mean, r.gridAmbient.psnr, r.gridDirected.mean, r.gridDirected.psnr,
                r.gridDirection.meanDegrees, b.surfaceMean, offSurfaces, r.newPages, r.oldPages,
                r.newNoise.p75, r.oldNoise.p75);

    EXPECT_TRUE(r.lightingMismatches.empty()) << r.lightingMismatches.size() << " surfaces lit differently";
    EXPECT_LE(std::abs(r.lightmapMean), b.lightmapMean);
    EXPECT_GE(r.lightmap.psnr, b.lightmapPsnr);
    EXPECT_LE(std::abs(r.vertex.mean), b.vertexMean);
    EXPECT_GE(r.vertex.psnr, b.vertexPsnr);
    EXPECT_LE(std::abs(r.gridAmbient.mean), b.gridMean);
    EXPECT_GE(r.gridAmbient.psnr, b.gridPsnr);
    EXPECT_LE(std::abs(r.gridDirected.mean), b.gridMean);
    EXPECT_GE(r.gridDirected.psnr, b.gridPsnr);
    EXPECT_LE(r.gridDirection.meanDegrees, b.gridDegrees);
    EXPECT_LE(offSurfaces, b.extraSurfaces)
        << "surfaces off by more than " << b.surfaceMean << ":" << worst.str();
    EXPECT_LE(r.newNoise.p75, r.oldNoise.p75 + b.noiseAbove);
    EXPECT_LE(double(r.newPages), double(r.oldPages) * b.pagesRatio);
}

INSTANTIATE_TEST_SUITE_P(OacmpMaps, Parity, testing::ValuesIn(cases()),
                         [](const testing::TestParamInfo<ParityCase>& info) {
                             return info.param.map + "_" + info.param.set;
                         });

} // namespace
