// scratch_dir.h - a per-process scratch directory for tests that run the real programs, and
// reading a file whole. Header-only; shared by the CLI and game tests.
#pragma once
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>

namespace test_util {

/// A directory under the system temp dir named `<tag><pid>`, created at construction and
/// removed with everything in it at destruction (kept if CROWDCTL_KEEP_TEST_FILES is set).
struct ScratchDir {
  std::filesystem::path path;
  explicit ScratchDir(const std::string& tag) {
    path = std::filesystem::temp_directory_path() / (tag + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
  }
  ~ScratchDir() {
    std::error_code ec;
    if (!std::getenv("CROWDCTL_KEEP_TEST_FILES")) std::filesystem::remove_all(path, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
};

/// The path of `name` in the test process's scratch directory (`crowdctl_test_<pid>`, one a
/// process, shared by the test files of a binary).
inline std::string scratch(const std::string& name) {
  static ScratchDir dir("crowdctl_test_");
  return (dir.path / name).string();
}

/// The whole file as bytes ("" if it cannot be read).
inline std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace test_util
