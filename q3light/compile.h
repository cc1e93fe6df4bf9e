// The light stage end to end: load → scene → lights → lightmaps → direct → bounce → grid → write.
#pragma once

#include "q3light/options.h"

namespace q3l {

// `q3light [-light] [options] maps/foo.map`. Returns the process exit status (0 ok, 2 bad input).
int runLight(int argc, char** argv);

// `q3light options [--markdown]`: the option table (names, defaults, ranges, status), as text or as the
// Markdown of docs/light-options.md.
int runOptions(int argc, char** argv);

// Runs the whole compile with parsed options; throws bsp::FormatError / std::runtime_error on failure.
// The output is written atomically; the input is untouched on any failure.
void compileLighting(const LightOptions& options);

} // namespace q3l
