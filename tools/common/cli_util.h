// cli_util.h - what crowdctl's commands and benchmarks (tools/crowdctl, bench/src) share
// beyond the numeric option checks (cli_numbers.h): where the real recordings are.
#pragma once
#include <string>

namespace crowdctl {

/// The real-data directory: $CROWDCTL_REAL_DATA, else ../shared/data relative to the current
/// directory if it exists; empty if none (a command's --data option comes first).
std::string default_real_data_dir();

}  // namespace crowdctl
