// commands.cpp - the whole command line of crowdctl (see commands.h), shared by main.cpp and
// the option-parsing fuzz target.
#include "commands.h"

#include "bench.h"  // register_bench (bench/src)

namespace crowdctl {

void register_all(CLI::App& app) {
  app.require_subcommand(1);
  app.set_version_flag("--version", "crowdctl 0.1");
  register_clip(app);
  register_bench(app);
  register_db(app);
  register_boxing(app);
  register_interaction(app);
}

}  // namespace crowdctl
