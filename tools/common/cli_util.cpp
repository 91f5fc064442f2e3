// cli_util.cpp - see cli_util.h.
#include "cli_util.h"

#include <cstdlib>
#include <filesystem>

namespace crowdctl {

std::string default_real_data_dir() {
  if (const char* env = std::getenv("CROWDCTL_REAL_DATA"); env && *env) return env;
  std::error_code ec;
  if (std::filesystem::is_directory("../shared/data", ec)) return "../shared/data";
  return "";
}

}  // namespace crowdctl
