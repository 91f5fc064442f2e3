// cmd_interaction.cpp - `crowdctl interaction` (work in progress: not registered yet).
#include "commands.h"

namespace crowdctl {
void register_interaction(CLI::App& app) { (void)app; }
}  // namespace crowdctl
