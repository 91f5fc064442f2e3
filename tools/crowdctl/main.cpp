// crowdctl - the project's command-line program: git-style subcommands over the libraries.
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "commands.h"

namespace crowdctl {
std::string default_real_data_dir() {
  if (const char* env = std::getenv("CROWDCTL_REAL_DATA"); env && *env) return env;
  std::error_code ec;
  if (std::filesystem::is_directory("../shared/data", ec)) return "../shared/data";
  return "";
}
}  // namespace crowdctl

int main(int argc, char** argv) {
  CLI::App app{
      "crowdctl - gesture-driven crowd control: clips, example database, benchmarks, "
      "boxing and interaction analysis"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "crowdctl 0.1");
  crowdctl::register_clip(app);
  crowdctl::register_bench(app);
  crowdctl::register_db(app);
  crowdctl::register_boxing(app);
  crowdctl::register_interaction(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return 0;
}
