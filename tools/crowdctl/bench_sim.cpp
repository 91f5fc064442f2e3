// bench_sim.cpp - `crowdctl bench sim` (work in progress: not registered yet).
#include "commands.h"

namespace crowdctl {
void register_bench_sim(CLI::App& bench) { (void)bench; }
}  // namespace crowdctl
