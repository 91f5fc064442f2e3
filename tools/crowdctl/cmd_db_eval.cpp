// cmd_db_eval.cpp - `crowdctl db eval` (work in progress: not registered yet).
#include "commands.h"

namespace crowdctl {
void register_db_eval(CLI::App& db) { (void)db; }
}  // namespace crowdctl
