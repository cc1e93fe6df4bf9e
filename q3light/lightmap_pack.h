// Lightmap pages: where each raw lightmap's texels go (docs/lightmaps.md, "Pages").
//
// A raw lightmap (lightmap_alloc.h) is a rectangle of luxels of which only some are used: those its surfaces
// map and the ring around them that bilinear filtering reads. Packing places such stamps so that no two used
// luxels share a texel; the unused parts of one may hold another (a floor inside the hole of a ceiling). Once
// the light is known, a raw lightmap whose used texels all hold one colour is stored as that single texel,
// and one whose texels match another's within q3map2's tolerance shares the other's texels.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace q3l {

struct Stamp {
    int width = 0, height = 0;
    std::vector<uint8_t> used; // width × height, row-major: 1 where the texel is needed; empty: all
    // A light style's layer of an earlier stamp (its index): placed where that one is if it can (packStamps).
    int follows = -1;
};

struct StampPlacement {
    int page = -1, x = 0, y = 0; // page index and the stamp's top-left texel
    bool transposed = false;     // stamp texel (i, j) is page texel (x + j, y + i); else (x + i, y + j)
};

struct StampPacking {
    int numPages = 0;
    std::vector<StampPlacement> placements; // one per stamp
};

// Places the stamps in the given order, each on the first page (in page order) that has room, at the first
// position in raster order (rows top to bottom, in each row left to right) where none of its used texels
// meets a used texel of the page, as it is or (transposing allowed, not square) transposed, whichever
// position comes first (as it is on a tie); a stamp that fits nowhere opens a new page. Deterministic.
// A stamp that follows another (a style layer) keeps that one's orientation and is placed as q3map2 places
// style lightmaps: at the other's position on the first page where it fits there, else at that position
// moved by half a page in x and/or y (offsets -1, 0, 1, y outer) on the first page where that fits, else
// by the raster search, else on a new page at the other's position.
// Throws std::invalid_argument for a stamp larger than the page, with a used mask of the wrong size, or
// without used texels, or pageSize < 1.
StampPacking packStamps(std::span<const Stamp> stamps, int pageSize, bool allowTranspose = true);

using Texel = std::array<uint8_t, 3>;

// A raw lightmap with its light as stored: the bytes of each of its luxels (only the used ones matter).
struct LitRawLightmap {
    Stamp stamp;
    std::vector<Texel> texels; // stamp.width × stamp.height
    std::string shaderName;    // packing order (surfaces of one shader share pages)
    int follows = -1;          // a style layer of this earlier raw lightmap (packed right after it)
};

struct LitPackingOptions {
    bool collapseSolid = true;  // one-colour raw lightmaps (and those of 2 × 2 luxels or fewer) as one texel
    bool shareIdentical = true; // raw lightmaps that match within q3map2's tolerance share their texels
};

struct PagePlacement {
    int page = -1, x = 0, y = 0; // the raw lightmap's luxel (0, 0) (solid: its one texel)
    bool solid = false;          // stored as one texel
    bool transposed = false;     // luxel (i, j) is texel (x + j, y + i); else (x + i, y + j)
};

struct LitPacking {
    int numPages = 0;
    std::vector<PagePlacement> placements; // one per raw lightmap
    std::vector<int> sharesWith;           // per raw lightmap: the one whose texels it uses, or -1
    int solid = 0;                         // raw lightmaps stored as one texel
    int shared = 0;                        // raw lightmaps stored as another's texels
    int64_t usedTexels = 0;                // texels the packed stamps use
};

// The store-time packing (q3map2's StoreSurfaceLightmaps model):
//  - solid: every used texel holds the same bytes, or the raw lightmap is at most 2 × 2 luxels; it is stored
//    as one texel of the per-channel minimum of its used texels;
//  - identical: two raw lightmaps of the same size (or two solid ones of the same colour) whose texels used
//    by both differ by less than 3 per channel, with (|Δr| + |Δg| + |Δb|) / 768 at most 0.0025 on average
//    over all their texels, share the first one's place; the shared texels become the mean of the group,
//    and the group's stamp is the union of their used texels;
//  - the rest is packed with packStamps, ordered by shader name, then by area (largest first), then index;
//    a style layer (follows ≥ 0, which needs both options off) right after its raw lightmap.
// Rewrites `raws[k].texels` where collapsing or sharing changed them (a solid one's texel 0 holds its
// colour). Deterministic.
LitPacking packLitLightmaps(std::vector<LitRawLightmap>& raws, int pageSize,
                            const LitPackingOptions& options);

} // namespace q3l
