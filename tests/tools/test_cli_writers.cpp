// test_cli_writers.cpp - the figure writers `crowdctl clip play` (PNG frames) and `crowdctl
// bench sim --scene` (--figure PNG, --out-dir JSON), run as the real program: on a full disk
// (a file-size limit with SIGXFSZ ignored, so a write fails with EFBIG) they exit 1 naming the
// file and leave every previous file as it was and no temporary file behind; an output
// directory that cannot be created, or a file path that is a directory, is refused with the
// reason before anything is written. Neither command reads an input file (a library clip, a
// built-in scene), so "an output that is an input" is here an output that is another file the
// user has: an existing regular file in place of the output directory is kept.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "program_run.h"
#include "scratch_dir.h"

namespace fs = std::filesystem;

namespace {

using namespace test_util;

void put(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

/// Runs crowdctl with `args` (shell-quoted); with `limit_kib` > 0 under that file-size limit
/// with SIGXFSZ ignored (a full disk: writes past the limit fail with EFBIG).
Run crowdctl(const std::string& args, int limit_kib = 0) {
  const std::string cmd = q(kCrowdctl) + " " + args;
  return run_in_scratch(limit_kib > 0 ? on_full_disk(cmd, limit_kib) : cmd);
}

bool is_png(const std::string& path) {
  const std::string s = read_file(path);
  return s.size() > 8 && s.compare(1, 3, "PNG") == 0;
}

// Small and quick runs of each command (well under a second each in Release).
const std::string kPlay = "clip play split2_x --agents 30 --frames 3";
const std::string kScene =
    "bench sim --scene two_gates --agents 60 --no-detour --max-time 5 --quiet";

}  // namespace

TEST_CASE("clip play writes complete frames or keeps the previous ones", "[cli][writers]") {
  const std::string dir = scratch("play");
  fs::create_directories(dir);
  Run ok = crowdctl(kPlay + " --out " + q(dir));
  INFO(ok.err);
  REQUIRE(ok.code == 0);
  const std::vector<std::string> names = {"frame_0000.png", "frame_0001.png", "frame_0002.png"};
  REQUIRE(files_in(dir) == names);
  for (const auto& n : names) CHECK(is_png(dir + "/" + n));

  SECTION("Should keep every previous frame when the disk fills up") {
    for (const auto& n : names) put(dir + "/" + n, "previous " + n);
    Run r = crowdctl(kPlay + " --out " + q(dir), 16);  // a frame is ~50 KB
    INFO(r.err);
    CHECK(r.code == 1);
    CHECK(r.err.find("frame_0000.png: cannot write PNG") != std::string::npos);
    for (const auto& n : names) CHECK(read_file(dir + "/" + n) == "previous " + n);
    CHECK(files_in(dir) == names);  // no temporary file left behind
  }
  SECTION("Should refuse an output directory that is an existing file, keeping the file") {
    const std::string file = scratch("play_is_a_file");
    put(file, "the user's file\n");
    Run r = crowdctl(kPlay + " --out " + q(file));
    INFO(r.err);
    CHECK(r.code == 1);
    CHECK(r.err.find("play_is_a_file: cannot create directory") != std::string::npos);
    CHECK(read_file(file) == "the user's file\n");
  }
  SECTION("Should refuse a directory that cannot be created, before writing anything") {
    const std::string file = scratch("play_parent_file");
    put(file, "x");
    for (const std::string& bad : {file + "/frames", std::string("/proc/self/crowdctl_frames")}) {
      Run r = crowdctl(kPlay + " --out " + q(bad));
      INFO(bad << ": " << r.err);
      CHECK(r.code == 1);
      CHECK(r.err.find(bad + ": cannot create directory") != std::string::npos);
    }
    CHECK(read_file(file) == "x");
  }
  SECTION("Should refuse a frame path that is a directory, leaving it as it was") {
    const std::string other = scratch("play_dir_frame");
    fs::create_directories(other + "/frame_0000.png/inside");
    Run r = crowdctl(kPlay + " --out " + q(other));
    INFO(r.err);
    CHECK(r.code == 1);
    CHECK(r.err.find("frame_0000.png") != std::string::npos);
    CHECK(fs::is_directory(other + "/frame_0000.png/inside"));
    CHECK(files_in(other) == std::vector<std::string>{"frame_0000.png"});
  }
  SECTION("Should refuse a directory it may not write in (unless run as root)") {
    if (::geteuid() == 0) {
      WARN("running as root: a mode-0555 directory is writable; the case is left out");
      return;
    }
    const std::string ro = scratch("play_readonly");
    fs::create_directories(ro);
    put(ro + "/frame_0000.png", "previous");
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    Run r = crowdctl(kPlay + " --out " + q(ro));
    fs::permissions(ro, fs::perms::owner_all);
    INFO(r.err);
    CHECK(r.code == 1);
    CHECK(r.err.find("play_readonly") != std::string::npos);
    CHECK(read_file(ro + "/frame_0000.png") == "previous");
  }
}

TEST_CASE("bench sim --scene runs and records the route pace it is given", "[cli][writers]") {
  auto run = [](const std::string& extra) {
    const std::string dir = scratch("scene_pace");
    fs::remove_all(dir);
    Run r = crowdctl(kScene + " --out-dir " + q(dir) + extra);
    INFO(r.err);
    REQUIRE(r.code == 0);
    const std::vector<std::string> written = files_in(dir);
    REQUIRE(written.size() == 1);
    return nlohmann::json::parse(read_file(dir + "/" + written[0]));
  };
  const nlohmann::json def = run("");
  const nlohmann::json fast = run(" --route-speed 0.95");
  CHECK(def["route_speed"].get<double>() == 0.75);  // CrowdSimDef's default
  CHECK(fast["route_speed"].get<double>() == 0.95);
  // The command is timed at that pace, so the bound (route length / cruise + the pass's
  // throughput) is shorter.
  CHECK(fast["bound_s"].get<double>() < def["bound_s"].get<double>());
  for (const char* bad : {"0", "1.5", "nan", "-0.5"}) {
    Run r = crowdctl(kScene + " --out-dir '' --route-speed " + bad);
    INFO(bad << ": " << r.err);
    CHECK(r.code != 0);
    CHECK(r.err.find("--route-speed") != std::string::npos);
  }
}

TEST_CASE("bench sim --scene writes a complete figure and JSON or keeps the previous files",
          "[cli][writers]") {
  const std::string fig = scratch("scene_fig.png");
  const std::string dir = scratch("scene_json");
  fs::remove_all(dir);  // (each section runs this part again; the JSON names carry the time)
  Run ok = crowdctl(kScene + " --figure " + q(fig) + " --out-dir " + q(dir));
  INFO(ok.err);
  REQUIRE(ok.code == 0);
  CHECK(is_png(fig));  // ~140 KB
  const std::vector<std::string> written = files_in(dir);
  REQUIRE(written.size() == 1);
  CHECK(read_file(dir + "/" + written[0]).find("\"scenario\": \"scene\"") != std::string::npos);

  SECTION("Should keep the previous figure when the disk fills up") {
    put(fig, "previous figure");
    Run r = crowdctl(kScene + " --figure " + q(fig) + " --out-dir ''", 64);  // no JSON
    INFO(r.err);
    CHECK(r.code == 1);
    CHECK(r.err.find("scene_fig.png: cannot write PNG") != std::string::npos);
    CHECK(read_file(fig) == "previous figure");
    for (const std::string& n : files_in(scratch("")))  // no temporary file beside it
      CHECK((n == "scene_fig.png" || n.find("scene_fig.png") == std::string::npos));
  }
  SECTION("Should leave no cut JSON when the disk fills up") {
    const std::string full = scratch("scene_json_full");
    fs::create_directories(full);
    put(full + "/previous.json", "{}\n");
    Run r = crowdctl(kScene + " --out-dir " + q(full), 4);  // the JSON is ~7 KB
    INFO(r.err);
    CHECK(r.code == 1);
    CHECK(r.err.find("write failed") != std::string::npos);
    CHECK(files_in(full) == std::vector<std::string>{"previous.json"});
    CHECK(read_file(full + "/previous.json") == "{}\n");
  }
  SECTION("Should refuse outputs it cannot write before the run, keeping the user's file") {
    const std::string file = scratch("scene_user_file");
    put(file, "the user's file\n");
    struct Case {
      std::string args, expected;
    };
    for (const Case& c :
         {Case{"--out-dir " + q(file), "--out-dir " + file + ": cannot create the directory"},
          Case{"--out-dir " + q(file + "/sub"), "cannot create the directory"},
          Case{"--out-dir /proc/self/crowdctl_json", "cannot create the directory"},
          Case{"--figure " + q(file + "/f.png") + " --out-dir ''", "its directory does not exist"},
          Case{"--figure " + q(dir) + " --out-dir ''", "is a directory"},
          Case{"--figure " + q(file) + " --out-dir " + q(file), "cannot create the directory"}}) {
      Run r = crowdctl(kScene + " " + c.args);
      INFO(c.args << ": " << r.err);
      CHECK(r.code == 1);
      CHECK(r.err.find(c.expected) != std::string::npos);
      CHECK(r.out.empty());  // refused before the run, which prints its figures
      CHECK(read_file(file) == "the user's file\n");
    }
    CHECK(files_in(dir) == written);
  }
}
