// test_clip.cpp - crowd clips: ETH/UCY and JSON loaders (good and bad input), resampling,
// windows, and every real ETH/UCY file.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "content/library.h"
#include "real_data.h"
#include "sim/clip.h"
#include "sim/clip_eval.h"

using sim::CrowdClip;

namespace {
sim::CrowdClip two_track_clip() {
  CrowdClip c{"two_tracks", "move_e", "move", "test", 2.0, {}, {}};
  sim::Track a;
  a.id = 1;
  a.t = {0, 1, 2};
  a.p = {{0, 0}, {1, 0}, {2, 0}};
  sim::Track b;
  b.id = 2;
  b.t = {0.5, 1.5};
  b.p = {{0, 1}, {0, 3}};
  c.tracks = {a, b};
  c.obstacles.push_back(sim::Obstacle{{{5, 5}, {6, 5}, {6, 6}, {5, 6}}});
  return c;
}

std::string error_of(const std::string& text) {
  CrowdClip c;
  const sim::Status s = sim::parse_eth_ucy(text, "bad.txt", {}, &c, nullptr);
  return s ? "" : s.message();
}
std::string json_error_of(const std::string& text) {
  CrowdClip c;
  const sim::Status s = sim::parse_clip_json(text, "bad.json", &c);
  return s ? "" : s.message();
}
}  // namespace

TEST_CASE("ETH/UCY parser reads frames, ids and positions", "[clip]") {
  const std::string text =
      "0.0\t1.0\t1.5\t2.5\n"
      "0.0\t2.0\t3.0\t4.0\n"
      "10.0\t1.0\t1.9\t2.5\n"
      "20.0\t2.0\t3.4\t4.0\n"  // ped 2 has a gap at frame 10
      "30.0\t3.0\t7.0\t7.0\n";
  CrowdClip c;
  std::vector<std::string> warnings;
  REQUIRE(sim::parse_eth_ucy(text, "x.txt", {}, &c, &warnings));
  REQUIRE(c.tracks.size() == 3);
  CHECK(c.duration == Approx(1.2));
  CHECK(c.tracks[0].id == 1);
  CHECK(c.tracks[0].t == std::vector<double>{0, 0.4});
  CHECK(c.tracks[1].t.size() == 2);
  CHECK(c.tracks[1].t[1] == Approx(0.8));
  CHECK(c.tracks[2].p[0] == sim::Vec2(7, 7));
  CHECK(warnings.size() == 1);  // ped 3 appears once

  SECTION("Should interpolate across a gap, and leave absent steps invalid") {
    const auto r = sim::resample(c, 4);  // t = 0, 0.4, 0.8, 1.2
    CHECK(r.valid[1][1]);
    CHECK(r.pos[1][1].x == Approx(3.2));
    CHECK_FALSE(r.valid[0][2]);
    CHECK(r.valid[2][3]);
    CHECK_FALSE(r.valid[2][0]);
  }
  SECTION("Should swap columns when asked") {
    sim::EthUcyOptions o;
    o.swap_xy = true;
    CrowdClip s;
    REQUIRE(sim::parse_eth_ucy(text, "x.txt", o, &s, nullptr));
    CHECK(s.tracks[0].p[0] == sim::Vec2(2.5, 1.5));
  }
}

TEST_CASE("ETH/UCY parser rejects malformed files naming file and line", "[clip]") {
  SECTION("Should reject a non-numeric field") {
    const auto e = error_of("0 1 1 2\n10 1 abc 2\n");
    CHECK_THAT(e, Catch::Contains("bad.txt:2:") && Catch::Contains("x"));
  }
  SECTION("Should reject missing columns") {
    CHECK_THAT(error_of("0 1 1 2\n\n10 1 2\n"),
               Catch::Contains("bad.txt:3:") && Catch::Contains("4 columns"));
  }
  SECTION("Should reject NaN and inf") {
    CHECK_THAT(error_of("0 1 nan 2\n"), Catch::Contains("bad.txt:1:") && Catch::Contains("finite"));
    CHECK_THAT(error_of("0 1 1 2\n10 1 1 inf\n"), Catch::Contains("bad.txt:2:"));
    CHECK_THAT(error_of("0 1 1 1e999\n"), Catch::Contains("finite"));
  }
  SECTION("Should reject a duplicate id in one frame") {
    CHECK_THAT(error_of("0 1 1 2\n0 2 1 2\n0 1 3 3\n"),
               Catch::Contains("bad.txt:3:") && Catch::Contains("duplicate"));
  }
  SECTION("Should reject unsorted frames") {
    CHECK_THAT(error_of("10 1 1 2\n0 2 1 2\n"),
               Catch::Contains("bad.txt:2:") && Catch::Contains("not sorted"));
  }
  SECTION("Should reject a non-integer id and an empty file") {
    CHECK_THAT(error_of("0 1.5 1 2\n"), Catch::Contains("integer"));
    CHECK_THAT(error_of("\n\n# only a comment\n"), Catch::Contains("no data"));
  }
  SECTION("Should name the file when it cannot be opened") {
    CrowdClip c;
    const auto s = sim::load_eth_ucy("/nonexistent/x.txt", {}, &c, nullptr);
    CHECK_THAT(s.message(), Catch::Contains("/nonexistent/x.txt"));
  }
}

TEST_CASE("JSON clips round-trip and are validated", "[clip]") {
  const CrowdClip c = two_track_clip();
  CrowdClip back;
  REQUIRE(sim::parse_clip_json(sim::clip_to_json(c), "m.json", &back));
  CHECK(back.name == c.name);
  CHECK(back.label == c.label);
  CHECK(back.motion_type == c.motion_type);
  CHECK(back.duration == c.duration);
  REQUIRE(back.tracks.size() == 2);
  CHECK(back.tracks[1].t == c.tracks[1].t);
  CHECK(back.tracks[1].p == c.tracks[1].p);
  REQUIRE(back.obstacles.size() == 1);
  CHECK(back.obstacles[0].vertices == c.obstacles[0].vertices);

  SECTION("Should save and load through a file") {
    const auto path = std::filesystem::temp_directory_path() / "crowdctl_test_clip.json";
    REQUIRE(sim::save_clip(path.string(), c));
    CrowdClip f;
    REQUIRE(sim::load_clip(path.string(), &f));
    CHECK(f.tracks[0].p == c.tracks[0].p);
    std::filesystem::remove(path);
  }
  SECTION("Should make clockwise obstacles counter-clockwise") {
    CrowdClip cw = c;
    std::reverse(cw.obstacles[0].vertices.begin(), cw.obstacles[0].vertices.end());
    CrowdClip f;
    REQUIRE(sim::parse_clip_json(sim::clip_to_json(cw), "m.json", &f));
    const auto& v = f.obstacles[0].vertices;
    double area = 0;
    for (size_t i = 0; i < v.size(); ++i) area += sim::cross(v[i], v[(i + 1) % v.size()]);
    CHECK(area > 0);
  }
  SECTION("Should reject bad JSON with a line number and bad fields by name") {
    CHECK_THAT(json_error_of("{\n\"format\": \"crowdclip\",\n oops}"),
               Catch::Contains("bad.json:3"));
    CHECK_THAT(json_error_of("{\"format\":\"other\",\"version\":1}"), Catch::Contains("format"));
    CHECK_THAT(json_error_of("{\"format\":\"crowdclip\",\"version\":1,\"duration\":-1,"
                             "\"tracks\":[]}"),
               Catch::Contains("duration"));
    // A well-formed head of a one-second clip; each case spoils the rest.
    const std::string clip1 = "{\"format\":\"crowdclip\",\"version\":1,\"duration\":1,";
    CHECK_THAT(
        json_error_of(clip1 + "\"tracks\":[{\"id\":1,\"t\":[0,0.5],\"p\":[[0,0],[1,null]]}]}"),
        Catch::Contains("tracks[0].p[1]"));
    CHECK_THAT(
        json_error_of(clip1 + "\"tracks\":[{\"id\":1,\"t\":[0.5,0.2],\"p\":[[0,0],[1,1]]}]}"),
        Catch::Contains("increasing"));
    CHECK_THAT(json_error_of(clip1 + "\"tracks\":[{\"id\":1,\"t\":[0],\"p\":[[0,0]]},"
                                     "{\"id\":1,\"t\":[0],\"p\":[[0,0]]}]}"),
               Catch::Contains("duplicate"));
    CHECK_THAT(json_error_of(clip1 + "\"tracks\":[],\"obstacles\":[{\"vertices\":[[0,0],[1,1]]}]}"),
               Catch::Contains("obstacles[0]"));
    CHECK_THAT(json_error_of(clip1 + "\"tracks\":[],\"obstacles\":[{\"vertices\":"
                                     "[[0,0],[2,2],[2,0],[0,1]]}]}"),
               Catch::Contains("self-intersecting"));
  }
}

TEST_CASE("ETH/UCY save and load round-trip", "[clip]") {
  CrowdClip c;
  c.duration = 0.8;
  c.tracks.push_back(sim::Track{3, {0, 0.4, 0.8}, {{1, 2}, {1.5, 2}, {2, 2.25}}});
  c.tracks.push_back(sim::Track{7, {0.4}, {{-1, 0.5}}});
  const auto path = std::filesystem::temp_directory_path() / "crowdctl_test_clip.txt";
  REQUIRE(sim::save_eth_ucy(path.string(), c, {}));
  CrowdClip b;
  REQUIRE(sim::load_eth_ucy(path.string(), {}, &b, nullptr));
  REQUIRE(b.tracks.size() == 2);
  CHECK(b.tracks[0].id == 3);
  CHECK(b.tracks[0].t[2] == Approx(0.8));
  CHECK(b.tracks[0].p[2].y == Approx(2.25));
  CHECK(b.tracks[1].t[0] == Approx(0.4));
  std::filesystem::remove(path);
}

TEST_CASE("resample and window", "[clip]") {
  const CrowdClip c = two_track_clip();
  SECTION("Should interpolate linearly at normalised times") {
    const auto r = sim::resample(c, 5);  // t = 0, 0.5, 1, 1.5, 2
    REQUIRE(r.pos.size() == 2);
    CHECK(r.pos[0][1].x == Approx(0.5));
    CHECK(r.valid[0][4]);
    CHECK_FALSE(r.valid[1][0]);
    CHECK(r.valid[1][1]);
    CHECK(r.pos[1][2].y == Approx(2));
    CHECK_FALSE(r.valid[1][4]);
  }
  SECTION("Should cut a window with boundary samples and shifted times") {
    const CrowdClip w = sim::window(c, 0.75, 1.25);
    CHECK(w.duration == Approx(0.5));
    REQUIRE(w.tracks.size() == 2);
    CHECK(w.tracks[0].t.front() == 0);
    CHECK(w.tracks[0].p.front().x == Approx(0.75));
    CHECK(w.tracks[0].t.back() == Approx(0.5));
    CHECK(w.tracks[0].p.back().x == Approx(1.25));
    const auto r = sim::resample(w, 3);
    CHECK(r.valid[1][0]);
    CHECK(r.valid[1][2]);
    CHECK(w.obstacles.size() == 1);
  }
  SECTION("Should drop characters absent from the window") {
    const CrowdClip w = sim::window(c, 1.8, 2.0);
    REQUIRE(w.tracks.size() == 1);
    CHECK(w.tracks[0].id == 1);
  }
}

TEST_CASE("Every real ETH/UCY file loads", "[clip][real]") {
  REQUIRE_REAL_DATA(data);
  const std::filesystem::path dir = std::filesystem::path(data) / "crowd" / "eth_ucy";
  REQUIRE_REAL_FILE(dir);
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".txt") continue;
    CrowdClip c;
    std::vector<std::string> warnings;
    const sim::Status s = sim::load_eth_ucy(e.path().string(), {}, &c, &warnings);
    INFO(e.path().string() << ": " << s.message());
    REQUIRE(s);
    CHECK(c.tracks.size() > 50);
    CHECK(c.duration > 60);
    for (const auto& tr : c.tracks) {
      REQUIRE(tr.t.size() == tr.p.size());
      for (size_t i = 1; i < tr.t.size(); ++i) REQUIRE(tr.t[i] > tr.t[i - 1]);
      for (const auto& p : tr.p) REQUIRE(sim::is_finite(p));
    }
    ++files;
  }
  CHECK(files == 6);
}

TEST_CASE("Real-data check: feature + simulator vs constant velocity on students001",
          "[clip][real]") {
  REQUIRE_REAL_DATA(data);
  const std::string path = data + "/crowd/eth_ucy/students001.txt";
  REQUIRE_REAL_FILE(path);
  sim::CrowdClip clip;
  REQUIRE(sim::load_eth_ucy(path, {}, &clip, nullptr));
  sim::RealEvalParams p = sim::default_real_eval_params();
  p.window = 8;
  p.max_windows = 3;
  sim::RealEvalResult r;
  const sim::Status s = sim::evaluate_real(clip, p, &r);
  INFO(s.message());
  REQUIRE(s);
  REQUIRE(r.windows.size() == 3);
  for (const auto& w : r.windows) {
    CHECK(w.agents >= p.min_agents);
    CHECK(std::isfinite(w.representation_error));
    CHECK(std::isfinite(w.constant_velocity_error));
    CHECK(w.representation_error >= 0);
    CHECK(w.constant_velocity_error > 0);  // real people do not walk exactly straight
    CHECK(w.spread_end > 0);
  }
  CHECK(std::isfinite(r.representation_error));
  CHECK(std::isfinite(r.constant_velocity_error));
  // Whether ours beats the baseline is asserted over all windows of every scene (next test):
  // three windows are too few (the first window is one ours loses narrowly).
}

TEST_CASE("Real-data check: reconstruction beats constant velocity on every ETH/UCY scene",
          "[clip][real]") {
  REQUIRE_REAL_DATA(data);
  // The trajectory grouping's figures (mean error / spread) on the sparse scenes: the
  // phase-space grouping must not be worse by more than 10 % (docs/sim-clips.md).
  // biwi_eth has no 8-s window with 5 people present throughout: it is evaluated on 4-s windows
  // (fallback_window) and has no trajectory-grouping figure.
  const std::vector<std::pair<std::string, double>> files = {
      {"students001", -1},      {"biwi_eth", -1},      {"crowds_zara01", 0.035},
      {"crowds_zara02", 0.044}, {"biwi_hotel", 0.005}, {"uni_examples", 0.010}};
  for (const auto& [name, before] : files) {
    const std::string path = data + "/crowd/eth_ucy/" + name + ".txt";
    REQUIRE_REAL_FILE(path);
    sim::CrowdClip clip;
    REQUIRE(sim::load_eth_ucy(path, {}, &clip, nullptr));
    sim::RealEvalParams p = sim::default_real_eval_params();
    sim::RealEvalResult r;
    const sim::Status s = sim::evaluate_real(clip, p, &r);
    INFO(name << ": " << s.message() << " ours " << r.representation_error << ", constant velocity "
              << r.constant_velocity_error << ", wins " << r.wins << "/" << r.windows.size());
    REQUIRE(s);
    CHECK(r.window == (name == "biwi_eth" ? 4.0 : 8.0));
    CHECK(r.fallback == (name == "biwi_eth"));
    CHECK(r.windows.size() >= 1);
    CHECK(r.representation_error < r.constant_velocity_error);
    if (before > 0) CHECK(r.representation_error <= 1.1 * before);
    // Forecast mode runs on every window and gives finite figures for all three predictors.
    p.mode = sim::RealEvalMode::kForecast;
    sim::RealEvalResult f;
    REQUIRE(sim::evaluate_real(clip, p, &f));
    CHECK(std::isfinite(f.representation_error));
    CHECK(f.constant_velocity_error > 0);
    CHECK(f.orca_error >= 0);
    for (const auto& w : f.windows) CHECK(std::isfinite(w.orca_error));
    // Continuing each group at its velocity at the middle frame forecasts better than playing
    // the first half again, except on biwi_hotel's two windows (docs/sim-clips.md).
    p.forecast = sim::ForecastRule::kReplay;
    sim::RealEvalResult replay;
    REQUIRE(sim::evaluate_real(clip, p, &replay));
    INFO("forecast: continue " << f.representation_error << ", replay "
                               << replay.representation_error);
    if (name != "biwi_hotel") CHECK(f.representation_error < replay.representation_error);
  }
}

TEST_CASE("Real-data check rejects bad settings and short clips", "[clip]") {
  sim::CrowdClip c;
  c.duration = 2;
  c.tracks.push_back(sim::Track{1, {0, 2}, {{0, 0}, {1, 0}}});
  sim::RealEvalResult r;
  sim::RealEvalParams p = sim::default_real_eval_params();
  CHECK_THAT(sim::evaluate_real(c, p, &r).message(), Catch::Contains("shorter than one window"));
  p.window = 1;
  p.cv_fit_time = 2;
  CHECK_THAT(sim::evaluate_real(c, p, &r).message(), Catch::Contains("cv_fit_time"));
  p.cv_fit_time = 0.4;
  CHECK_THAT(sim::evaluate_real(c, p, &r).message(), Catch::Contains("no window"));
  p.window = 1.5;
  p.fallback_window = 0.3;  // shorter than cv_fit_time
  CHECK_THAT(sim::evaluate_real(c, p, &r).message(), Catch::Contains("fallback_window"));
}

TEST_CASE("Real-data check falls back to shorter windows only when no window qualifies", "[clip]") {
  // Synthetic: 6 walkers each in view for 6.5 s (from 2 + 0.1 k s), in a 12-s clip: no 8-s
  // window has anyone present throughout, the 4-s window [4, 8] has all six.
  sim::CrowdClip c;
  c.duration = 12;
  for (int k = 0; k < 6; ++k) {
    sim::Track tr;
    tr.id = k;
    for (double t = 2 + 0.1 * k; t <= 8.5 + 0.1 * k + 1e-9; t += 0.4) {
      tr.t.push_back(t);
      tr.p.push_back({1.3 * t - 2, 0.8 * k});
    }
    c.tracks.push_back(tr);
  }
  sim::RealEvalParams p = sim::default_real_eval_params();
  REQUIRE(p.fallback_window == 4.0);
  sim::RealEvalResult r;
  const sim::Status s = sim::evaluate_real(c, p, &r);
  INFO(s.message());
  REQUIRE(s);
  CHECK(r.fallback);
  CHECK(r.window == 4.0);
  CHECK(r.windows_skipped_requested == 1);
  REQUIRE(r.windows.size() == 1);
  CHECK(r.windows[0].t0 == 4.0);
  CHECK(r.windows[0].agents == 6);
  // Without the fallback the same clip has no window.
  p.fallback_window = 0;
  CHECK_THAT(sim::evaluate_real(c, p, &r).message(), Catch::Contains("no window"));
  // A clip whose 8-s windows qualify never falls back.
  sim::CrowdClip d;
  REQUIRE(content::make_clip("turn_left", 10, 1, &d));
  p = sim::default_real_eval_params();
  p.window = std::floor(d.duration);
  REQUIRE(sim::evaluate_real(d, p, &r));
  CHECK_FALSE(r.fallback);
  CHECK(r.window == p.window);
}

TEST_CASE("Real-data check on a synthetic turn: the feature beats constant velocity", "[clip]") {
  // Synthetic (content library): a crowd that walks east then turns left. Constant velocity
  // keeps walking east; the fitted motion turns.
  sim::CrowdClip c;
  REQUIRE(content::make_clip("turn_left", 30, 1, &c));
  sim::RealEvalParams p = sim::default_real_eval_params();
  p.window = std::floor(c.duration);
  sim::RealEvalResult r;
  const sim::Status s = sim::evaluate_real(c, p, &r);
  INFO(s.message());
  REQUIRE(s);
  REQUIRE(r.windows.size() == 1);
  CHECK(r.windows[0].agents == 30);
  CHECK(r.representation_error < r.constant_velocity_error);
}
