// cmd_db.cpp - `crowdctl db ...`: the example database (control/). `db eval` is in cmd_db_eval.cpp.
#include "commands.h"

namespace crowdctl {
void register_db_eval(CLI::App& db);  // cmd_db_eval.cpp

void register_db(CLI::App& app) {
  CLI::App* db = app.add_subcommand("db", "The example database: build, info, export, import, rebuild, query, eval");
  db->require_subcommand(1);
  register_db_eval(*db);
}
}  // namespace crowdctl
