// program_run.h - running the real programs from a test through the shell: quoting, the exit
// code, stdout and stderr kept in files and read back, a full disk simulated with a file-size
// limit, and the names in an output directory. Header-only; shared by the CLI and game tests.
#pragma once
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "scratch_dir.h"

namespace test_util {

/// The crowdctl program of this build.
inline const std::string kCrowdctl = CROWDCTL_BINARY_DIR "/tools/crowdctl";

/// `s` in single quotes, for a shell command line (paths here hold no single quote).
inline std::string q(const std::string& s) {
  return "'" + s + "'";
}

/// The exit code of a std::system() result; -1 when the program did not exit normally.
inline int exit_code(int system_result) {
  return WIFEXITED(system_result) ? WEXITSTATUS(system_result) : -1;
}

/// What a program run left: its exit code, stdout, stderr and wall-clock time.
struct Run {
  int code = -1;
  std::string out, err;
  double seconds = 0;
};

/// Runs shell command `cmd` with stdout in `<base>.out` and stderr in `<base>.err`.
inline Run run_captured(const std::string& cmd, const std::string& base) {
  const std::string full = cmd + " > '" + base + ".out' 2> '" + base + ".err'";
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = std::system(full.c_str());
  Run r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.code = exit_code(rc);
  r.out = read_file(base + ".out");
  r.err = read_file(base + ".err");
  return r;
}

/// Runs `cmd` (run_captured) with its output in numbered files `run<n>.out`, `run<n>.err` of
/// the scratch directory.
inline Run run_in_scratch(const std::string& cmd) {
  static int n = 0;
  return run_captured(cmd, scratch("run" + std::to_string(++n)));
}

/// `cmd` (which must hold no double quote) under a file-size limit of `kib` KiB with SIGXFSZ
/// ignored: a full disk, on which a write past the limit fails with EFBIG.
inline std::string on_full_disk(const std::string& cmd, int kib) {
  return "sh -c \"trap '' XFSZ; ulimit -f " + std::to_string(kib) + "; exec " + cmd + "\"";
}

/// The names of the files in `dir`, sorted (a temporary file left behind shows up here).
inline std::vector<std::string> files_in(const std::string& dir) {
  std::vector<std::string> v;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    v.push_back(e.path().filename().string());
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace test_util
