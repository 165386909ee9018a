// `fdof validate`: the analysis' predictions against measurements on a reference image
// (the paper's Figs. 6 and 7, plus partial occlusion), written to a directory as
// validation.json, side-by-side PNGs and an EXR of every map.
#pragma once
#include <string>
#include <vector>

#include "app/cli/options.h"

namespace fdof::cli {

const std::vector<FlagSpec>& validate_flags();

// Returns the exit code; InputError (bad flags or files, naming them) propagates to the caller.
int run_validate(const std::vector<std::string>& args);

}  // namespace fdof::cli
