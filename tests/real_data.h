// real_data.h - where the real recordings are (../shared/data), for tests that read them in place.
#pragma once
#include <cstdlib>
#include <filesystem>
#include <string>

namespace testing_support {
/// $CROWDCTL_REAL_DATA if set and a directory; else empty (the test must skip, saying so:
/// `if (dir.empty()) { WARN("..."); return; }`).
inline std::string real_data_dir() {
  const char* env = std::getenv("CROWDCTL_REAL_DATA");
  if (!env || !*env) return "";
  std::error_code ec;
  if (!std::filesystem::is_directory(env, ec)) return "";
  return env;
}
/// Skips the current test case with a message when the real data is absent.
#define REQUIRE_REAL_DATA(dir_var)                                                            \
  const std::string dir_var = testing_support::real_data_dir();                               \
  if (dir_var.empty()) {                                                                      \
    WARN("SKIPPED: CROWDCTL_REAL_DATA is not set to ../shared/data; real-data test skipped"); \
    return;                                                                                   \
  }
}  // namespace testing_support
