// bench_control.cpp - `crowdctl bench control` (work in progress: not registered yet).
#include "commands.h"

namespace crowdctl {
void register_bench_control(CLI::App& bench) { (void)bench; }
}  // namespace crowdctl
