// cmd_boxing.cpp - `crowdctl boxing` (work in progress: not registered yet).
#include "commands.h"

namespace crowdctl {
void register_boxing(CLI::App& app) { (void)app; }
}  // namespace crowdctl
