// bench_gmm.cpp - `crowdctl bench gmm` (work in progress: not registered yet).
#include "commands.h"

namespace crowdctl {
void register_bench_gmm(CLI::App& bench) { (void)bench; }
}  // namespace crowdctl
