// bounced_light: how much light each tool's bounce adds, on the same points. Given four lit BSPs of one map
// (a reference tool without and with its bounce, then q3light without and with), it prints the mean bounced
// light of each (with bounce − without, 0–255 units, the mean of the three channels) over the points the
// lighting fingerprints fix by the geometry (q3light/diff/fingerprint.h: 8 units apart on every lightmapped
// surface, buried points left out, each surface weighted by its points), the ratio, and the surfaces that
// differ most. The points are the same in all four files, whatever their lightmap packing or luxel sizes.
//
//   build/bench/bounced_light REF.bsp REF-bounce.bsp NEW.bsp NEW-bounce.bsp [--worst N]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "bsp/bsp.h"
#include "q3light/diff/fingerprint.h"

namespace {

double grey(const glm::vec3& v) {
    return (double(v.x) + double(v.y) + double(v.z)) / 3.0;
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 5) {
        std::fprintf(stderr,
                     "usage: bounced_light REF.bsp REF-bounce.bsp NEW.bsp NEW-bounce.bsp [--worst N]\n");
        return 2;
    }
    const size_t worst = argc >= 7 && std::strcmp(argv[5], "--worst") == 0 ? size_t(std::atoi(argv[6])) : 10;
    try {
        std::vector<q3l::diff::Fingerprint> f;
        for (int i = 1; i <= 4; ++i)
            f.push_back(q3l::diff::fingerprintOf(bsp::readBsp(argv[i]), argv[i], argv[i]));
        for (int i = 1; i < 4; ++i)
            if (f[size_t(i)].geometryHash != f[0].geometryHash) {
                std::fprintf(stderr, "bounced_light: %s: not the geometry of %s\n", argv[i + 1], argv[1]);
                return 2;
            }
        struct Row {
            size_t surface;
            double reference, q3light, points;
        };
        std::vector<Row> rows;
        double reference = 0.0, q3light = 0.0, points = 0.0;
        for (size_t s = 0; s < f[0].surfaces.size(); ++s) {
            if (!std::all_of(f.begin(), f.end(), [&](const auto& p) { return p.surfaces[s].lightmapped; }))
                continue;
            const Row row{s, grey(f[1].surfaces[s].mean) - grey(f[0].surfaces[s].mean),
                          grey(f[3].surfaces[s].mean) - grey(f[2].surfaces[s].mean),
                          double(f[0].surfaces[s].samples)};
            rows.push_back(row);
            reference += row.reference * row.points;
            q3light += row.q3light * row.points;
            points += row.points;
        }
        if (!(points > 0.0) || reference == 0.0) {
            std::fprintf(stderr, "bounced_light: no bounced light to compare\n");
            return 2;
        }
        std::printf(
            "bounced light, mean over %.0f points of %zu surfaces: reference %.3f, q3light %.3f (%+.1f %%)\n",
            points, rows.size(), reference / points, q3light / points, 100.0 * (q3light / reference - 1.0));
        std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
            return std::abs(a.q3light - a.reference) * a.points >
                   std::abs(b.q3light - b.reference) * b.points;
        });
        std::printf("surfaces that differ most (bounced light per point, their share of the difference):\n");
        for (size_t k = 0; k < std::min(worst, rows.size()); ++k) {
            const Row& r = rows[k];
            std::printf("  %5zu %-44s %6.0f points: reference %+7.2f, q3light %+7.2f, %+6.1f %%\n", r.surface,
                        f[0].surfaces[r.surface].shader.c_str(), r.points, r.reference, r.q3light,
                        100.0 * (r.q3light - r.reference) * r.points / (q3light - reference));
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bounced_light: %s\n", e.what());
        return 2;
    }
    return 0;
}
