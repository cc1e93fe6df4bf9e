// `q3light diff OLD.bsp NEW.bsp [--json FILE] [--report DIR] [--max-rmse X] [--min-psnr DB] ...`
// `q3light diff REFERENCE.json NEW.bsp`: against a lighting fingerprint (fingerprint.h).
// `q3light fingerprint LIT.bsp OUT.json [--source TEXT]`: records one.
#pragma once

#include <string>
#include <vector>

#include "q3light/diff/lighting_diff.h"

namespace q3l::diff {

// argv[0] is "diff". Returns the exit status: 0 within the limits, 1 not, 2 bad input (unreadable or
// corrupt file, different geometry, bad arguments, unwritable output).
int runDiff(int argc, char** argv);

// argv[0] is "fingerprint". Returns 0, or 2 on bad input.
int runFingerprint(int argc, char** argv);

// The human-readable summary printed on stdout: overall figures, grid, the `worstCount` worst surfaces,
// mismatches and the verdict.
std::string summaryText(const DiffReport& report, const std::string& oldPath, const std::string& newPath,
                        const std::vector<std::string>& violations, int worstCount);

} // namespace q3l::diff
