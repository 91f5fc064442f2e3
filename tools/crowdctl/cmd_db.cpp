// cmd_db.cpp - `crowdctl db` (work in progress: not registered yet).
#include "commands.h"

namespace crowdctl {
void register_db(CLI::App& app) { (void)app; }
}  // namespace crowdctl
