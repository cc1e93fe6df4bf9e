// `q3light info FILE.bsp [--json]`: the structure of a BSP (lumps, surfaces, lightmaps, light grid,
// entities), as text or as the JSON documented in docs/formats.md.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include <nlohmann/json.hpp>

namespace q3l {

// The info report of a BSP file's bytes (the JSON that --json prints). Throws bsp::FormatError naming `name`.
nlohmann::ordered_json bspInfo(std::span<const uint8_t> bytes, const std::string& name);

// argv[0] is "info". Returns the exit status: 0, or 2 after a one-line error on stderr.
int runInfo(int argc, char** argv);

} // namespace q3l
