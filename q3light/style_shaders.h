// The shaders that draw light styles' layers (light_styles.h), as q3map2 writes them for IBSP, whose surfaces
// carry one lightmap: every page that holds a style layer is also written as an image,
// maps/<map>/lm_NNNN.tga (NNNN counting those pages in page order), and every surface with styled layers
// gets a generated shader `<map>/<32 hex digits>` (scripts/q3map2_<map>.shader), its own shader with one
// stage per layer where its q3map_styleMarker is:
//
//     {
//         map $lightmap                        (the layer on the surface's page; else the page's image)
//         blendFunc GL_SRC_ALPHA GL_ONE         (added to the steady light)
//         depthFunc equal                      (q3map_styleMarker2 only)
//         rgbGen <worldspawn _style<N>rgbgen, default wave noise 0.5 1 0 5.37>
//         alphaGen <worldspawn _style<N>alphagen, when set>
//         tcGen lightmap
//         tcMod transform 1 0 0 1 ds dt         (where the layer is not at the steady lightmap's place)
//     }
//
// A shader without a script (the engine's implicit lightmapped shader) has the marker after its lightmap
// stage; a scripted shader without q3map_styleMarker keeps its own shader: its layers are stored, not drawn
// (as q3map2). The generated shader names its base with q3map_baseShader, so a relight finds its way back.
#pragma once

#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "bsp/bsp.h"
#include "bsp/entities.h"
#include "bsp/shader_script.h"
#include "q3light/external_lightmaps.h"
#include "q3light/lightmap_pack.h"
#include "q3light/scene.h"

namespace q3l {

// The waveforms of the styles (worldspawn keys).
struct StyleWaves {
    std::map<int, std::string> rgbGen, alphaGen; // per style; a missing rgbGen: q3map2's default
    std::string rgbGenOf(int style) const;
    std::string alphaGenOf(int style) const; // empty: none
};
StyleWaves styleWaves(const std::vector<bsp::Entity>& entities);

// One styled layer of a surface: its style, and where it and the steady lightmap were placed.
struct SurfaceStyleLayer {
    int style = 0;
    PagePlacement layer, steady;
};

// The stages for a surface's layers (q3map2's text). `pageImage(page)`: the image of a page.
std::string styleStagesText(std::span<const SurfaceStyleLayer> layers, int pageSize, bool depthEqual,
                            const StyleWaves& waves, const std::vector<std::string>& pageImage);

// The shader body ("{" to "}") of `shader` (nullptr: the implicit shader of `shaderName`) with `stages`
// where its style marker is; nullopt when it has none.
std::optional<std::string> styledShaderBody(const bsp::ShaderDef* shader, const std::string& shaderName,
                                            const std::string& stages);

struct StyleStoreStats {
    int images = 0;   // page images written
    int shaders = 0;  // generated shaders
    int surfaces = 0; // surfaces pointed at one
};

// Writes the images of `stylePages` (page indices holding style layers, ascending) from `pages` (RGB,
// side × side), generates the shaders of the surfaces in `layersOfSurface` (surface index → its layers),
// repoints those surfaces and writes the script. `pages` are light pages (no direction pages).
StyleStoreStats storeStyleShaders(bsp::Bsp& bsp, const Scene& scene, int side,
                                  const std::vector<std::vector<uint8_t>>& pages,
                                  const std::vector<int>& stylePages,
                                  const std::map<int, std::vector<SurfaceStyleLayer>>& layersOfSurface,
                                  const StyleWaves& waves, const ExternalLightmapPaths& paths);

} // namespace q3l
