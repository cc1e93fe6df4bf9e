// Luxel-scale noise of a lit map's lightmaps: the figure ../shared/peer/noise.py defines, so that q3light's
// own tests and pair.sh report the same number. For every lightmapped surface whose lightmap rectangle
// (from its vertices' lightmap coordinates) is at least 5 × 5 texels, over the texels one ring inside it
// that have all 8 neighbours inside it, the high-pass h = luxel − mean of its 8 neighbours, per channel.
// Smooth lighting gives a 75th percentile of |h| of about 0–2 units; salt-and-pepper sampling noise, several.
#pragma once

#include <cstdint>

#include "bsp/bsp.h"

namespace q3l::diff {

struct LuxelNoise {
    uint64_t values = 0; // luxel channels measured
    double p50 = 0;      // median of |h|, to a quarter unit (0–255 units)
    double p75 = 0;      // 75th percentile of |h|, to a quarter unit
    double rms = 0;      // RMS of h
};

// 128 × 128 pages in the lightmaps lump only (external pages are not read).
LuxelNoise luxelNoise(const bsp::Bsp& bsp);

// The same high-pass, over the texels that lie inside one surface with their 8 neighbours: a texel belongs
// to a surface when its centre lies in one of the surface's triangles in lightmap space (a patch's control
// grid quads), and to none where two surfaces claim it. luxelNoise's rectangles also take in whatever a
// packer put inside a surface's rectangle: q3light packs small surfaces into the corners that large ones
// leave free, so that its rectangles hold other surfaces' texels and their edges count as noise.
LuxelNoise luxelNoiseWithinSurfaces(const bsp::Bsp& bsp);

} // namespace q3l::diff
