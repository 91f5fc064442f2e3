// game_test_util.h - what the game's end-to-end tests share: a scratch directory, the default
// database (built once per process), running the game binary, reading its report, and
// recordings aimed with the camera mapping the report gives.
#pragma once
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "control/database.h"
#include "control/default_db.h"
#include "control/query.h"
#include "control/touch.h"
#include "program_run.h"
#include "scratch_dir.h"

namespace game_test {

namespace fs = std::filesystem;
using nlohmann::json;

inline const std::string& game_binary() {
  static const std::string path = CROWDCTL_BINARY_DIR "/game/crowdctl-game";
  return path;
}

/// A scratch directory per test process, removed at exit (kept with CROWDCTL_KEEP_TEST_FILES).
inline fs::path tmp_dir() {
  static test_util::ScratchDir dir("crowdctl_game_view_test_");
  return dir.path;
}

/// The default database (control::build_default_database), built once per process.
inline const std::string& default_db() {
  static std::string path = [] {
    std::string p = (tmp_dir() / "default.db").string();
    control::Database db;
    REQUIRE(control::Database::open(p, control::OpenMode::Create, &db));
    sim::Status s = control::build_default_database(db, control::DefaultBuildParams());
    INFO(s.message());
    REQUIRE(s);
    return p;
  }();
  return path;
}

using test_util::q;

inline std::string slurp(const std::string& path) {
  return test_util::read_file(path);
}

/// Runs shell command `cmd` with stdout and stderr in `log`; returns its exit code. The
/// programs here are GUI programs, in whose Mesa/libdbus LeakSanitizer reports leaks, so
/// leaks are not checked.
inline int run_logged(const std::string& cmd, const std::string& log) {
  const std::string full = "ASAN_OPTIONS=detect_leaks=0 " + cmd + " > '" + log + "' 2>&1";
  return test_util::exit_code(std::system(full.c_str()));
}

/// Runs the game with `args`; returns its exit code (output in `log`).
inline int run_game(const std::string& args, const std::string& log) {
  return run_logged(q(game_binary()) + " " + args, log);
}

inline json read_report(const std::string& path) {
  std::ifstream f(path);
  REQUIRE(f.good());
  return json::parse(f);
}

inline sim::Vec2 vec(const json& a) {
  return {a[0].get<double>(), a[1].get<double>()};
}

/// A recording whose pixels mean what they mean on the screen the report describes: the
/// report's start camera and whole-crowd frame (the game's replay retargeting is then the
/// identity, so the events land exactly where they are aimed).
inline control::Recording aimed_recording(const json& report) {
  control::Recording rec;
  const json& cam = report["start"]["camera"];
  rec.meta.designer = "test";
  rec.meta.source = "test";
  rec.meta.screen_w = cam["width"].get<int>();
  rec.meta.screen_h = cam["height"].get<int>();
  rec.meta.world_per_px = cam["world_per_px"].get<double>();
  rec.meta.world_origin = vec(cam["world_origin"]);
  // The whole crowd's frame (one squad at the start of a scene).
  const json& sq = report["start"]["squads"][0];
  rec.meta.crowd.centroid = vec(sq["centroid"]["world"]);
  rec.meta.crowd.spread = sq["spread"].get<double>();
  return rec;
}

inline void add_event(control::Recording* rec, control::TouchType type, int finger, double t,
                      sim::Vec2 px) {
  rec->events.push_back(control::TouchEvent{type, finger, t, px.x, px.y});
}

/// Fingers moving from a[i] to b[i] (window pixels) over `dur` s at 60 Hz, eased in and out
/// like a hand, starting at t0.
inline void add_strokes(control::Recording* rec, const std::vector<sim::Vec2>& a,
                        const std::vector<sim::Vec2>& b, double t0, double dur, int finger0 = 1) {
  const int n = std::max(2, static_cast<int>(dur * 60));
  for (size_t f = 0; f < a.size(); ++f)
    add_event(rec, control::TouchType::Down, finger0 + int(f), t0 + 0.01 * f, a[f]);
  for (int i = 1; i <= n; ++i) {
    const double u = double(i) / n, s = u * u * (3 - 2 * u);
    for (size_t f = 0; f < a.size(); ++f)
      add_event(rec, control::TouchType::Move, finger0 + int(f), t0 + 0.01 * a.size() + dur * u,
                a[f] + (b[f] - a[f]) * s);
  }
  for (size_t f = 0; f < a.size(); ++f)
    add_event(rec, control::TouchType::Up, finger0 + int(f), t0 + 0.01 * a.size() + dur + 0.01 * f,
              b[f]);
}

}  // namespace game_test
