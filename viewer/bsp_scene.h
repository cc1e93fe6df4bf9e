// Turns a BSP into a Scene: planar surfaces and triangle soups as stored, patches tessellated with the
// viewer's own Bezier code, textures from the game's pk3s, lightmap pages and vertex light after the engine's
// overbright shift, and the player spawn as the camera.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "bsp/bsp.h"
#include "bsp/entities.h"
#include "camera.h"
#include "mesh.h"

namespace bsp {
class FileSystem;
class ShaderLibrary;
} // namespace bsp

namespace q3view {

struct BspSceneOptions {
    // Bits the baked light is shifted left by at load, with the engine's colour-preserving clamp:
    // mapOverBrightBits (2) − the overbright bits the display applies (0 in a window; see overbrightShift()).
    int overbrightShift = 2;
    int patchSegments = 8; // per 3×3 subpatch edge (about the engine's r_subdivisions 4 on typical patches)
    int picmip = 0;        // mode engine's images halved this many times, as r_picmip (not nopicmip shaders)
};

// The texture the viewer shows for a shader: its first non-$lightmap stage map, or (no shader, or no such
// stage) the shader name itself; the loader then tries the engine's extension fallback. "$whiteimage" and
// "*white" come back as they are (they mean white).
std::string surfaceTextureName(const bsp::ShaderLibrary* shaders, const std::string& shaderName);

// The camera at the first info_player_deathmatch, else info_player_start, else nullopt: its origin raised by
// 9 (the spawn lift) + 26 (the view height) units, its yaw from "angle" (or "angles" "pitch yaw roll").
std::optional<Camera> spawnCamera(const std::vector<bsp::Entity>& entities);

// The engine's load shift: mapOverBrightBits − overbrightBits, never negative.
int overbrightShift(int mapOverBrightBits, int overbrightBits);

// Builds the scene. `fileSystem` and `shaders` may be null: then every surface gets the checker texture.
// Textures go through bsp::loadTexture (extension fallback), trying surfaceTextureName, then the shader
// name, then the shader's qer_editorimage (what skies have); none loading gives the checker and a warning.
// Surfaces skipped: flares, foliage, and shaders with surfaceparm nodraw.
Scene buildBspScene(const bsp::Bsp& map, const bsp::FileSystem* fileSystem, const bsp::ShaderLibrary* shaders,
                    const BspSceneOptions& options = {});

// The engine's default image (16 × 16 dark grey, white border): what a shader with a missing image shows.
TextureImage engineDefaultTexture();

// An 8 × 8-cell magenta/black checker, 64 × 64 texels: the stand-in for missing textures.
TextureImage checkerTexture(const std::string& name);

} // namespace q3view
