// cmd_clip.cpp - `crowdctl clip` (work in progress: not registered yet).
#include "commands.h"

namespace crowdctl {
void register_clip(CLI::App& app) { (void)app; }
}  // namespace crowdctl
