// bench_interaction.cpp - `crowdctl bench interaction` (work in progress: not registered yet).
#include "commands.h"

namespace crowdctl {
void register_bench_interaction(CLI::App& bench) { (void)bench; }
}  // namespace crowdctl
