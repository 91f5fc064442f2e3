// test_figures_atomic.cpp - mocap's figure writers follow the one rule for output files: a
// figure that cannot be completed (a full disk, injected here as a file-size limit in a
// child process) is an error naming the file, and the previous file is left as it was, with
// no temporary file beside it.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "mocap_lab/interaction_plot.h"

namespace fs = std::filesystem;
namespace mi = mocap::interaction;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// Runs write_matrix_png(path) in a child limited to `limit_bytes` per file; its exit code:
/// 0 written, 1 refused with a message naming `path`, 2 refused without naming it.
int write_limited(const std::string& path, rlim_t limit_bytes) {
  pid_t pid = fork();
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);  // the write fails with EFBIG instead of killing
    rlimit r{limit_bytes, limit_bytes};
    setrlimit(RLIMIT_FSIZE, &r);
    std::vector<std::vector<double>> d(30, std::vector<double>(30));
    for (int i = 0; i < 30; ++i)
      for (int j = 0; j < 30; ++j) d[i][j] = (i * 7 + j * 13) % 17;
    sim::Status s = mi::write_matrix_png(path, d, std::vector<std::string>(30, "x"), "test");
    _exit(s ? 0 : (s.message().find(path) != std::string::npos ? 1 : 2));
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_CASE("an interaction figure that cannot be completed keeps the previous file", "[mocap]") {
  const fs::path dir =
      fs::temp_directory_path() / ("crowdctl_fig_atomic_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string png = (dir / "matrix.png").string();
  REQUIRE(write_limited(png, RLIM_INFINITY) == 0);
  const std::string full = slurp(png);
  REQUIRE(full.compare(1, 3, "PNG") == 0);
  REQUIRE(full.size() > 512);
  {
    std::ofstream f(png);
    f << "previous\n";
  }
  CHECK(write_limited(png, full.size() / 2) == 1);  // the limit cuts the write halfway
  CHECK(slurp(png) == "previous\n");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  CHECK(names == std::vector<std::string>{"matrix.png"});
  fs::remove_all(dir);
}
