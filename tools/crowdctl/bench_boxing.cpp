// bench_boxing.cpp - `crowdctl bench boxing` (work in progress: not registered yet).
#include "commands.h"

namespace crowdctl {
void register_bench_boxing(CLI::App& bench) { (void)bench; }
}  // namespace crowdctl
