// The one shape of a refusal the CLI promises for bad input, asserted in one place.
#pragma once

#include <string>
#include <vector>

#include "tests/support/temp_dir.h"

namespace trowel::testing {

// Runs `trowel args...` with outputs in `dir` and expects a refusal within `bound_s` seconds
// (kTimeScale applied; a hang fails): exit status 1, one line on stderr that contains `message`,
// and no file written in `dir`, not even a temporary.
void ExpectRefused(const TempDir& dir, const std::vector<std::string>& args,
                   const std::string& message, double bound_s);

}  // namespace trowel::testing
