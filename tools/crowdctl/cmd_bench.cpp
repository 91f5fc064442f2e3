// cmd_bench.cpp - `crowdctl bench` (work in progress: not registered yet).
#include "commands.h"

namespace crowdctl {
void register_bench(CLI::App& app) { (void)app; }
}  // namespace crowdctl
