// The comparison as JSON (the schema is documented in docs/diff.md).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "q3light/diff/lighting_diff.h"

namespace q3l::diff {

// PSNR +infinity (identical) is written as null, since JSON has no infinity.
nlohmann::ordered_json figuresToJson(const DiffFigures& figures);

// `violations` are limitViolations' lines; "pass" is true when there are none.
nlohmann::ordered_json reportToJson(const DiffReport& report, const std::string& oldPath,
                                    const std::string& newPath, const std::vector<std::string>& violations);

} // namespace q3l::diff
