// test_game.cpp - end-to-end tests of crowdctl-game: recorded touch sessions are replayed
// through the game's real input path (SDL_PushEvent of finger events) in headless mode, and
// the JSON report / screenshot / database are checked.
//
// The example database is the default one (control::build_default_database, the same code
// as `crowdctl db build`), built once per test run into a temporary directory.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "content/library.h"
#include "content/scenes.h"
#include "control/database.h"
#include "control/default_db.h"
#include "control/query.h"
#include "control/synth.h"
#include "game_test_util.h"
#include "touch_util.h"

#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include <stb/stb_image.h>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using game_test::default_db;
using game_test::q;
using game_test::read_report;
using game_test::run_game;
using game_test::slurp;

/// A scratch directory per test process, removed at exit (kept if CROWDCTL_KEEP_TEST_FILES
/// is set, to look at the screenshots, reports and logs).
fs::path tmp_dir() {
  static test_util::ScratchDir dir("crowdctl_game_test_");
  return dir.path;
}

/// A synthetic designer's gesture for library clip `clip` (style by name), saved as JSONL.
std::string synthetic_recording(const std::string& clip_name, const std::string& style,
                                const std::string& file) {
  sim::CrowdClip clip;
  REQUIRE(content::make_clip(clip_name, 60, 3, &clip));
  const control::DesignerStyle* st = control::find_designer_style(style);
  REQUIRE(st != nullptr);
  auto recs = control::synthesize_gestures(clip, clip.label, *st, 1, 11);
  REQUIRE(recs.size() == 1);
  std::string path = (tmp_dir() / file).string();
  REQUIRE(control::save_recording(path, recs[0]));
  return path;
}

/// Three fingers zig-zagging at random far from the crowd for 2.5 s: no command looks so.
std::string scribble_recording(const std::string& file) {
  control::Recording rec = test_util::centred_recording(2);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<sim::Vec2> p = {{1100, 120}, {1140, 160}, {1080, 170}};
  auto add = [&](control::TouchType type, int f, double t) {
    game_test::add_event(&rec, type, f, t, p[f]);
  };
  for (int f = 0; f < 3; ++f) add(control::TouchType::Down, f, 0);
  for (int i = 1; i <= 150; ++i)
    for (int f = 0; f < 3; ++f) {
      p[f].x = std::clamp(p[f].x + u(rng) * 70, 900.0, 1270.0);
      p[f].y = std::clamp(p[f].y + u(rng) * 70, 10.0, 300.0);
      add(control::TouchType::Move, f, i / 60.0);
    }
  for (int f = 0; f < 3; ++f) add(control::TouchType::Up, f, 2.6);
  std::string path = (tmp_dir() / file).string();
  REQUIRE(control::save_recording(path, rec));
  return path;
}

}  // namespace

TEST_CASE("replaying a recorded one-finger drag east moves the crowd east", "[game]") {
  std::string rec = synthetic_recording("move_e_10m", "one_finger", "drag_e.touch.jsonl");
  std::string report = (tmp_dir() / "drag.json").string();
  int rc = run_game("--headless --frames 600 --scene open_field --db " + q(default_db()) +
                        " --replay " + q(rec) + " --report " + q(report),
                    (tmp_dir() / "drag.log").string());
  INFO(slurp((tmp_dir() / "drag.log").string()));
  REQUIRE(rc == 0);
  json r = read_report(report);
  REQUIRE(r["gestures"].size() == 1);
  const json& g = r["gestures"][0];
  INFO(g.dump(2));
  CHECK(g["status"] == "accepted");
  CHECK(g["label"].get<std::string>().rfind("move_", 0) == 0);
  CHECK(g["neighbours"].size() >= 1);
  // The command runs in the sim phase of the frame whose input phase ended the gesture, so
  // the next frame presented already shows the crowd moving (never later than that).
  CHECK(g["frame_command"].get<int>() >= g["frame_end"].get<int>());
  CHECK(g["frame_command"].get<int>() <= g["frame_end"].get<int>() + 1);
  // The first frame drawing positions stepped under the command: the frame after the gesture
  // ended at the latest (the step runs on a worker while the previous state renders).
  CHECK(g["frame_shown"].get<int>() >= g["frame_command"].get<int>());
  CHECK(g["frame_shown"].get<int>() <= g["frame_end"].get<int>() + 1);
  double dx = r["centroid_end"][0].get<double>() - r["centroid_start"][0].get<double>();
  double dy = r["centroid_end"][1].get<double>() - r["centroid_start"][1].get<double>();
  CHECK(dx > 3.0);
  CHECK(std::abs(dy) < 0.5 * dx);
  CHECK(r["positions_finite"] == true);
}

TEST_CASE("replaying a two-finger spread splits the crowd into two groups", "[game]") {
  std::string rec = synthetic_recording("split2_x", "two_fingers", "spread.touch.jsonl");
  std::string report = (tmp_dir() / "split.json").string();
  int rc = run_game("--headless --frames 700 --scene open_field --db " + q(default_db()) +
                        " --replay " + q(rec) + " --report " + q(report),
                    (tmp_dir() / "split.log").string());
  INFO(slurp((tmp_dir() / "split.log").string()));
  REQUIRE(rc == 0);
  json r = read_report(report);
  REQUIRE(r["gestures"].size() == 1);
  INFO(r["gestures"][0].dump(2));
  CHECK(r["gestures"][0]["status"] == "accepted");
  CHECK(r["groups_end"] == 2);
  // The two squads stand apart, not just relabelled.
  CHECK(r["spatial_clusters_end"].get<int>() >= 2);
  REQUIRE(r["squads_end"].size() == 2);
  const json& a = r["squads_end"][0]["centroid"];
  const json& b = r["squads_end"][1]["centroid"];
  CHECK(std::hypot(a[0].get<double>() - b[0].get<double>(),
                   a[1].get<double>() - b[1].get<double>()) > 3.0);
}

TEST_CASE("a gesture unlike any example is answered unknown and the crowd does not move",
          "[game]") {
  std::string rec = scribble_recording("scribble.touch.jsonl");
  std::string report = (tmp_dir() / "unknown.json").string();
  int rc = run_game("--headless --frames 400 --scene open_field --db " + q(default_db()) +
                        " --replay " + q(rec) + " --report " + q(report),
                    (tmp_dir() / "unknown.log").string());
  INFO(slurp((tmp_dir() / "unknown.log").string()));
  REQUIRE(rc == 0);
  json r = read_report(report);
  REQUIRE(r["gestures"].size() == 1);
  INFO(r["gestures"][0].dump(2));
  CHECK(r["gestures"][0]["status"] == "unknown");
  CHECK(r["gestures"][0]["frame_command"] == -1);
  double d = std::hypot(r["centroid_end"][0].get<double>() - r["centroid_start"][0].get<double>(),
                        r["centroid_end"][1].get<double>() - r["centroid_start"][1].get<double>());
  CHECK(d < 0.3);
  CHECK(r["groups_end"] == 1);
}

TEST_CASE("the headless screenshot is not blank and shows the crowd", "[game]") {
  std::string png = (tmp_dir() / "shot.png").string();
  int rc = run_game("--headless --frames 5 --scene open_field --agents 300 --screenshot " + q(png),
                    (tmp_dir() / "shot.log").string());
  INFO(slurp((tmp_dir() / "shot.log").string()));
  REQUIRE(rc == 0);
  int w = 0, h = 0, n = 0;
  unsigned char* px = stbi_load(png.c_str(), &w, &h, &n, 3);
  REQUIRE(px != nullptr);
  CHECK(w == 1280);
  CHECK(h == 720);
  // Distinct colours (not one flat fill) and pixels of the crowd's colour (squad 0 is blue,
  // (66, 135, 245), darker at the rim).
  long crowd = 0;
  std::vector<bool> seen(1 << 15, false);
  int distinct = 0;
  for (int i = 0; i < w * h; ++i) {
    int r = px[3 * i], g = px[3 * i + 1], b = px[3 * i + 2];
    int key = (r >> 3) << 10 | (g >> 3) << 5 | (b >> 3);
    if (!seen[key]) {
      seen[key] = true;
      ++distinct;
    }
    if (std::abs(r - 66) < 12 && std::abs(g - 135) < 12 && std::abs(b - 245) < 12) ++crowd;
  }
  stbi_image_free(px);
  CHECK(distinct > 50);
  // 300 agents of ~3-4 px radius: well over a thousand crowd-coloured pixels.
  CHECK(crowd > 1000);
}

namespace {
/// Pixels of a screenshot near the crowd's colour (squad 0, (66, 135, 245)) and near its nose
/// colour (mix(body, white, 0.75) = (207, 225, 252)), with the mean x of each.
struct CrowdPixels {
  long body = 0, nose = 0;
  double body_x = 0, nose_x = 0;
};
CrowdPixels crowd_pixels(const std::string& png) {
  CrowdPixels c;
  int w = 0, h = 0, n = 0;
  unsigned char* px = stbi_load(png.c_str(), &w, &h, &n, 3);
  REQUIRE(px != nullptr);
  for (int i = 0; i < w * h; ++i) {
    const int r = px[3 * i], g = px[3 * i + 1], b = px[3 * i + 2];
    if (std::abs(r - 66) < 12 && std::abs(g - 135) < 12 && std::abs(b - 245) < 12) {
      ++c.body;
      c.body_x += i % w;
    }
    if (std::abs(r - 207) < 14 && std::abs(g - 225) < 14 && std::abs(b - 252) < 14) {
      ++c.nose;
      c.nose_x += i % w;
    }
  }
  stbi_image_free(px);
  if (c.body) c.body_x /= c.body;
  if (c.nose) c.nose_x /= c.nose;
  return c;
}
}  // namespace

TEST_CASE("zoomed in every character shows its heading and zoomed out the crowd stays plain",
          "[game]") {
  // Zoomed in (radius > 6 px): discs with a light nose towards the walking direction, none
  // while standing. Zoomed out (2-3 px): point sprites, the crowd's colour still plain.
  const std::string rec = synthetic_recording("move_e_10m", "one_finger", "drag_e.touch.jsonl");
  auto shot = [&](const std::string& name, const std::string& args) {
    const std::string png = (tmp_dir() / (name + ".png")).string();
    const int rc = run_game("--headless --scene open_field --agents 300 --db " + q(default_db()) +
                                " --screenshot " + q(png) + " " + args,
                            (tmp_dir() / (name + ".log")).string());
    INFO(slurp((tmp_dir() / (name + ".log")).string()));
    REQUIRE(rc == 0);
    return crowd_pixels(png);
  };
  const CrowdPixels standing = shot("zoom_standing", "--frames 5 --zoom 4");
  const CrowdPixels walking = shot("zoom_walking", "--frames 330 --zoom 4 --replay " + q(rec));
  const CrowdPixels far = shot("zoom_far", "--frames 330 --replay " + q(rec));
  INFO("standing body " << standing.body << " nose " << standing.nose << "; walking body "
                        << walking.body << " nose " << walking.nose << " at x " << walking.nose_x
                        << " body at x " << walking.body_x << "; far body " << far.body << " nose "
                        << far.nose);
  CHECK(standing.body > 5000);
  CHECK(standing.nose < 50);
  CHECK(walking.body > 5000);
  CHECK(walking.nose > 2000);
  // Walking east: the noses sit on the east side of the discs.
  CHECK(walking.nose_x > walking.body_x + 1.0);
  CHECK(far.body > 1000);
  CHECK(far.nose < 50);
}

TEST_CASE("designer mode saves a drawn gesture to the database and the index uses it", "[game]") {
  std::string db = (tmp_dir() / "designer.db").string();
  fs::copy_file(default_db(), db, fs::copy_options::overwrite_existing);
  std::int64_t before = 0;
  {
    control::Database d;
    REQUIRE(control::Database::open(db, control::OpenMode::ReadOnly, &d));
    std::vector<control::RecordingRow> rows;
    REQUIRE(d.list_recordings(&rows));
    before = static_cast<std::int64_t>(rows.size());
  }
  std::string rec = synthetic_recording("move_n_10m", "whole_hand", "designer.touch.jsonl");
  std::string report = (tmp_dir() / "designer.json").string();
  int rc = run_game(
      "--headless --frames 300 --designer test_designer --clip move_n_10m --autosave --db " +
          q(db) + " --replay " + q(rec) + " --report " + q(report),
      (tmp_dir() / "designer.log").string());
  INFO(slurp((tmp_dir() / "designer.log").string()));
  REQUIRE(rc == 0);
  json r = read_report(report);
  INFO(r["designer"].dump(2));
  REQUIRE(r["designer"]["saved_recordings"].size() == 1);
  std::int64_t id = r["designer"]["saved_recordings"][0].get<std::int64_t>();
  control::Database d;
  REQUIRE(control::Database::open(db, control::OpenMode::ReadOnly, &d));
  REQUIRE(d.integrity_check());
  std::vector<control::RecordingRow> rows;
  REQUIRE(d.list_recordings(&rows));
  CHECK(static_cast<std::int64_t>(rows.size()) == before + 1);
  control::Recording saved;
  REQUIRE(d.get_recording(id, &saved));
  CHECK(saved.meta.designer == "test_designer");
  CHECK(saved.meta.clip == "move_n_10m");
  CHECK(saved.meta.source == "game");
  CHECK(saved.events.size() > 10);
  std::vector<control::DesignerRow> designers;
  REQUIRE(d.list_designers(&designers));
  bool found = false;
  for (const auto& dr : designers) found |= dr.name == "test_designer" && !dr.synthetic;
  CHECK(found);
  // The query engine over the updated database holds the new example.
  control::QueryEngine engine;
  REQUIRE(engine.load(d));
  bool in_index = false;
  for (const auto& e : engine.examples().examples) in_index |= e.recording_id == id;
  CHECK(in_index);
}

TEST_CASE("a damaged replay file is refused with a message naming the file", "[game]") {
  std::string bad = (tmp_dir() / "bad.touch.jsonl").string();
  {
    std::ofstream f(bad);
    f << "{\"type\":\"session\"}\n{\"type\":\"down\",\"f\":1,\"t\":\"soon\",\"x\":1,\"y\":2}\n";
  }
  std::string log = (tmp_dir() / "bad.log").string();
  int rc = run_game("--headless --frames 10 --replay " + q(bad), log);
  std::string out = slurp(log);
  INFO(out);
  CHECK(rc == 1);
  CHECK(out.find("bad.touch.jsonl") != std::string::npos);
}

TEST_CASE("an evemu recording replays through SDL as finger events, protocol A is refused",
          "[game]") {
  // Two fingers dragging east on a 10 units/mm touch screen, 20 frames of 16 ms.
  std::string ev =
      "N: Test Touchscreen\nA: 2f 0 9 0 0 0\nA: 35 0 2999 0 0 10\nA: 36 0 1999 0 0 10\n"
      "A: 39 0 65535 0 0 0\n";
  char line[128];
  for (int i = 0; i <= 20; ++i) {
    const double t = 1350644061.0 + 0.016 * i;  // absolute times, as evemu-record writes them
    for (int f = 0; f < 2; ++f) {
      std::snprintf(line, sizeof line, "E: %.6f 0003 002f %d\n", t, f);
      ev += line;
      if (i == 0) {
        std::snprintf(line, sizeof line, "E: %.6f 0003 0039 %d\n", t, 40 + f);
        ev += line;
      }
      std::snprintf(line, sizeof line, "E: %.6f 0003 0035 %d\nE: %.6f 0003 0036 %d\n", t,
                    1000 + 40 * i, t, 900 + 200 * f);
      ev += line;
    }
    std::snprintf(line, sizeof line, "E: %.6f 0000 0000 0\n", t);
    ev += line;
  }
  ev +=
      "E: 1350644061.400000 0003 002f 0\nE: 1350644061.400000 0003 0039 -1\n"
      "E: 1350644061.400000 0003 002f 1\nE: 1350644061.400000 0003 0039 -1\n"
      "E: 1350644061.400000 0000 0000 0\n";
  const std::string file = (tmp_dir() / "two_finger_drag.events").string();
  std::ofstream(file) << ev;
  const std::string session = (tmp_dir() / "evemu_session.touch.jsonl").string();
  const std::string report = (tmp_dir() / "evemu_report.json").string();
  REQUIRE(run_game("--headless --frames 200 --db " + q(default_db()) + " --replay " + q(file) +
                       " --record " + q(session) + " --report " + q(report),
                   (tmp_dir() / "evemu.log").string()) == 0);
  // The game saw two fingers down and up through its SDL input path, as one gesture.
  control::Recording rec;
  REQUIRE(control::load_recording(session, &rec));
  int downs = 0, ups = 0;
  for (const auto& e : rec.events) {
    downs += e.type == control::TouchType::Down;
    ups += e.type == control::TouchType::Up;
  }
  CHECK(downs == 2);
  CHECK(ups == 2);
  json r = read_report(report);
  CHECK(r["gestures"].size() == 1);

  const std::string bad = (tmp_dir() / "protocol_a.events").string();
  std::ofstream(bad) << "A: 35 0 100 0 0 0\nA: 36 0 100 0 0 0\nE: 0.0 0003 0035 5\n"
                        "E: 0.0 0003 0036 5\nE: 0.0 0000 0002 0\nE: 0.0 0000 0000 0\n";
  const std::string log = (tmp_dir() / "protocol_a.log").string();
  CHECK(run_game("--headless --frames 10 --replay " + q(bad), log) == 1);
  const std::string out = slurp(log);
  INFO(out);
  CHECK(out.find("protocol_a.events:5:") != std::string::npos);
}

TEST_CASE("a recorded session replays to the same outcome", "[game]") {
  // Record: replay a synthetic drag while recording the session; then replay the recording.
  std::string syn = synthetic_recording("move_w_10m", "two_fingers", "drag_w.touch.jsonl");
  std::string session = (tmp_dir() / "session.touch.jsonl").string();
  std::string r1 = (tmp_dir() / "rec1.json").string(), r2 = (tmp_dir() / "rec2.json").string();
  REQUIRE(run_game("--headless --frames 400 --db " + q(default_db()) + " --replay " + q(syn) +
                       " --record " + q(session) + " --report " + q(r1),
                   (tmp_dir() / "rec1.log").string()) == 0);
  control::Recording rec;
  REQUIRE(control::load_recording(session, &rec));
  CHECK(rec.meta.source == "game");
  CHECK(rec.events.size() > 10);
  REQUIRE(run_game("--headless --frames 400 --replay-delay 0 --db " + q(default_db()) +
                       " --replay " + q(session) + " --report " + q(r2),
                   (tmp_dir() / "rec2.log").string()) == 0);
  json a = read_report(r1), b = read_report(r2);
  REQUIRE(a["gestures"].size() == 1);
  REQUIRE(b["gestures"].size() == 1);
  CHECK(a["gestures"][0]["label"] == b["gestures"][0]["label"]);
  CHECK(a["gestures"][0]["status"] == b["gestures"][0]["status"]);
  CHECK(b["centroid_end"][0].get<double>() ==
        Approx(a["centroid_end"][0].get<double>()).margin(0.5));
}

TEST_CASE("after a split, a gesture starting on one squad commands that squad alone", "[game]") {
  // Run 1: split, recording the session (its mapping and crowd frame are the game's own).
  std::string syn = synthetic_recording("split2_x", "two_fingers", "spread2.touch.jsonl");
  std::string session = (tmp_dir() / "split_session.touch.jsonl").string();
  std::string r1 = (tmp_dir() / "squad1.json").string(), r2 = (tmp_dir() / "squad2.json").string();
  const int frames1 = 700;
  REQUIRE(run_game("--headless --frames " + std::to_string(frames1) + " --db " + q(default_db()) +
                       " --replay " + q(syn) + " --record " + q(session) + " --report " + q(r1),
                   (tmp_dir() / "squad1.log").string()) == 0);
  json a = read_report(r1);
  REQUIRE(a["groups_end"] == 2);
  control::Recording rec;
  REQUIRE(control::load_recording(session, &rec));
  // Run 2: the same session plus a one-finger drag north that starts on squad A's centroid.
  const json& sa = a["squads_end"][0];
  sim::Vec2 ca{sa["centroid"][0].get<double>(), sa["centroid"][1].get<double>()};
  sim::Vec2 start = control::world_to_screen(rec.meta, ca);
  const double t0 = frames1 / 60.0;
  const double px = 12.0 / rec.meta.world_per_px;  // 12 m north, in pixels
  auto add = [&](control::TouchType type, double t, sim::Vec2 p) {
    game_test::add_event(&rec, type, 77, t, p);
  };
  add(control::TouchType::Down, t0, start);
  for (int i = 1; i <= 48; ++i) {
    double u = i / 48.0, s = u * u * (3 - 2 * u);
    add(control::TouchType::Move, t0 + 0.8 * u, start + sim::Vec2(0, -px * s));
  }
  add(control::TouchType::Up, t0 + 0.8, start + sim::Vec2(0, -px));
  std::string two = (tmp_dir() / "split_then_drag.touch.jsonl").string();
  REQUIRE(control::save_recording(two, rec));
  REQUIRE(run_game("--headless --frames " + std::to_string(frames1 + 600) +
                       " --replay-delay 0 --db " + q(default_db()) + " --replay " + q(two) +
                       " --report " + q(r2),
                   (tmp_dir() / "squad2.log").string()) == 0);
  json b = read_report(r2);
  REQUIRE(b["gestures"].size() == 2);
  const json& g = b["gestures"][1];
  INFO(g.dump(2));
  REQUIRE(g["status"] == "accepted");
  REQUIRE(g["squads"].size() == 1);
  CHECK(g["squads"][0] == sa["squad"]);
  CHECK(g["agents"] == sa["agents"]);
  // Squad A walked north; squad B stayed where it was.
  json end_a, end_b;
  for (const json& s : b["squads_end"]) (s["squad"] == sa["squad"] ? end_a : end_b) = s;
  const json& sb = a["squads_end"][1];
  REQUIRE(!end_a.is_null());
  REQUIRE(!end_b.is_null());
  CHECK(end_a["centroid"][1].get<double>() - ca.y > 2.0);
  CHECK(std::hypot(end_b["centroid"][0].get<double>() - sb["centroid"][0].get<double>(),
                   end_b["centroid"][1].get<double>() - sb["centroid"][1].get<double>()) < 0.5);
}

TEST_CASE("mouse emulation: left drag is one finger, right drag two mirrored fingers", "[game]") {
  SECTION("Should move the crowd east with a left-button drag") {
    std::string rec = synthetic_recording("move_e_10m", "one_finger", "mouse_drag.touch.jsonl");
    std::string report = (tmp_dir() / "mouse_left.json").string();
    REQUIRE(run_game("--headless --frames 500 --db " + q(default_db()) + " --replay " + q(rec) +
                         " --replay-mouse left --report " + q(report),
                     (tmp_dir() / "mouse_left.log").string()) == 0);
    json r = read_report(report);
    REQUIRE(r["gestures"].size() == 1);
    INFO(r["gestures"][0].dump(2));
    CHECK(r["gestures"][0]["fingers"] == 1);
    CHECK(r["gestures"][0]["status"] == "accepted");
    CHECK(r["centroid_end"][0].get<double>() - r["centroid_start"][0].get<double>() > 3.0);
  }
  SECTION("Should make two mirrored fingers with a right-button drag") {
    // The mouse goes right from the crowd's centre by 1.5 spreads: the emulated pair starts
    // 48 px apart about the press point and moves apart mirrored.
    const double kDragPx = 60;
    control::Recording m;
    m.meta.source = "test";
    m.meta.world_per_px = 0.05;
    m.meta.world_origin = {-32, 18};  // world (0, 0) at pixel (640, 360)
    m.meta.crowd.centroid = {0, 0};
    m.meta.crowd.spread = 2;
    for (int i = 0; i <= 50; ++i) {
      control::TouchEvent e;
      e.type = i == 0 ? control::TouchType::Down : control::TouchType::Move;
      double u = i / 50.0;
      e.t = 0.9 * u;
      e.x = 640 + kDragPx * u * u * (3 - 2 * u);
      e.y = 360;
      m.events.push_back(e);
    }
    m.events.push_back(m.events.back());
    m.events.back().type = control::TouchType::Up;
    std::string rec = (tmp_dir() / "mouse_split.touch.jsonl").string();
    REQUIRE(control::save_recording(rec, m));
    std::string report = (tmp_dir() / "mouse_right.json").string();
    REQUIRE(run_game("--headless --frames 700 --db " + q(default_db()) + " --replay " + q(rec) +
                         " --replay-mouse right --report " + q(report),
                     (tmp_dir() / "mouse_right.log").string()) == 0);
    json r = read_report(report);
    REQUIRE(r["gestures"].size() == 1);
    INFO(r["gestures"][0].dump(2));
    CHECK(r["gestures"][0]["fingers"] == 2);
    CHECK(r["gestures"][0]["status"] == "accepted");
    // Two fingers drawn apart: the database reads a split or an expansion (which one depends
    // on its examples and the drag length); either way the crowd was commanded.
    const std::string label = r["gestures"][0]["label"].get<std::string>();
    CHECK((label.rfind("split", 0) == 0 || label == "expand"));
    CHECK(r["gestures"][0]["frame_command"].get<int>() >= 0);
  }
}

TEST_CASE("mouse emulation: a right drag down splits the crowd north and south", "[game]") {
  // Two gates: the crowd at (-25, 0); the mouse goes down from its centre by 8 m.
  control::Recording m;
  m.meta.source = "test";
  m.meta.world_per_px = 0.05;
  m.meta.world_origin = {-57, 18};  // world (-25, 0) at pixel (640, 360)
  m.meta.crowd.centroid = {-25, 0};
  m.meta.crowd.spread = 2;
  for (int i = 0; i <= 60; ++i) {
    control::TouchEvent e;
    e.type = i == 0 ? control::TouchType::Down : control::TouchType::Move;
    const double u = i / 60.0;
    e.t = 1.0 * u;
    e.x = 640;
    e.y = 360 + 160 * u * u * (3 - 2 * u);
    m.events.push_back(e);
  }
  m.events.push_back(m.events.back());
  m.events.back().type = control::TouchType::Up;
  const std::string rec = (tmp_dir() / "mouse_split_ns.touch.jsonl").string();
  REQUIRE(control::save_recording(rec, m));
  const std::string report = (tmp_dir() / "mouse_split_ns.json").string();
  REQUIRE(run_game("--headless --frames 700 --scene two_gates --db " + q(default_db()) +
                       " --replay " + q(rec) + " --replay-mouse right --report " + q(report),
                   (tmp_dir() / "mouse_split_ns.log").string()) == 0);
  const json r = read_report(report);
  REQUIRE(r["gestures"].size() == 1);
  INFO(r["gestures"][0].dump(2));
  CHECK(r["gestures"][0]["fingers"] == 2);
  CHECK(r["gestures"][0]["status"] == "accepted");
  CHECK(r["gestures"][0]["label"] == "split2_y");
  REQUIRE(r["squads_end"].size() == 2);
  const json& a = r["squads_end"][0]["centroid"];
  const json& b = r["squads_end"][1]["centroid"];
  const double dx = a[0].get<double>() - b[0].get<double>();
  const double dy = a[1].get<double>() - b[1].get<double>();
  CHECK(std::fabs(dy) > 6);
  CHECK(std::fabs(dy) > 2 * std::fabs(dx));
}

TEST_CASE("designer mode: a scene's crowd performs a clip and the gesture is saved for it",
          "[game]") {
  std::string db = (tmp_dir() / "scene_crowd.db").string();
  fs::copy_file(default_db(), db, fs::copy_options::overwrite_existing);
  std::string rec = synthetic_recording("move_e_10m", "one_finger", "scene_crowd.touch.jsonl");
  std::string report = (tmp_dir() / "scene_crowd.json").string();
  int rc = run_game(
      "--headless --frames 300 --designer scene_designer --scene canyon --agents 120 "
      "--scene-crowd --clip move_e_10m --autosave --db " +
          q(db) + " --replay " + q(rec) + " --report " + q(report),
      (tmp_dir() / "scene_crowd.log").string());
  INFO(slurp((tmp_dir() / "scene_crowd.log").string()));
  REQUIRE(rc == 0);
  json r = read_report(report);
  INFO(r["designer"].dump(2));
  const content::Scene* canyon = content::find_scene("canyon");
  REQUIRE(canyon != nullptr);
  CHECK(r["designer"]["scene_crowd"] == "canyon");
  CHECK(r["designer"]["clip"] == "canyon_crowd_move_e_10m");
  CHECK(r["designer"]["clip_characters"] == 120);
  CHECK(r["designer"]["clip_obstacles"] == canyon->obstacles.size());
  REQUIRE(r["designer"]["saved_recordings"].size() == 1);
  const std::int64_t id = r["designer"]["saved_recordings"][0].get<std::int64_t>();
  control::Database d;
  REQUIRE(control::Database::open(db, control::OpenMode::ReadOnly, &d));
  REQUIRE(d.integrity_check());
  control::Recording saved;
  REQUIRE(d.get_recording(id, &saved));
  CHECK(saved.meta.designer == "scene_designer");
  CHECK(saved.meta.clip == "canyon_crowd_move_e_10m");
  // The clip stored is the scene's crowd: its characters, the scene's walls, the library label.
  std::int64_t cid = 0;
  REQUIRE(d.find_clip("canyon_crowd_move_e_10m", &cid));
  REQUIRE(cid > 0);
  sim::CrowdClip clip;
  REQUIRE(d.get_clip(cid, &clip));
  CHECK(clip.tracks.size() == 120);
  CHECK(clip.obstacles.size() == canyon->obstacles.size());
  sim::CrowdClip lib;
  REQUIRE(content::make_clip("move_e_10m", 60, 1, &lib));
  CHECK(clip.label == lib.label);
  // The crowd really moved east in the clip (it follows the library clip's motion).
  double dx = 0;
  for (const auto& tr : clip.tracks) dx += tr.p.back().x - tr.p.front().x;
  CHECK(dx / clip.tracks.size() > 3.0);
  // ... and the query engine over the database uses the new example.
  control::QueryEngine engine;
  REQUIRE(engine.load(d));
  bool in_index = false;
  for (const auto& e : engine.examples().examples) in_index |= e.recording_id == id;
  CHECK(in_index);
}

namespace {
/// Appends `src`'s events (drawn on its meta.crowd) to `dst`, re-drawn on the crowd frame
/// (centroid c, spread s) in dst's pixels, starting at time t0 with finger ids + 100.
void append_on_frame(const control::Recording& src, sim::Vec2 c, double s, double t0,
                     control::Recording* dst) {
  for (control::TouchEvent e : src.events) {
    sim::Vec2 w = control::screen_to_world(src.meta, e.x, e.y);
    sim::Vec2 local = (w - src.meta.crowd.centroid) / src.meta.crowd.spread;
    sim::Vec2 p = control::world_to_screen(dst->meta, c + local * s);
    e.x = p.x;
    e.y = p.y;
    e.t = t0 + (e.t - src.events.front().t);
    e.finger += 100;
    dst->events.push_back(e);
  }
}
sim::Vec2 centroid_of(const json& squad) {
  return {squad["centroid"][0].get<double>(), squad["centroid"][1].get<double>()};
}
}  // namespace

TEST_CASE("after two splits, a gesture enclosing two squads commands those two together",
          "[game]") {
  // Run 1: a spread splits the crowd in two squads (session recorded: the game's own mapping).
  std::string syn = synthetic_recording("split2_x", "two_fingers", "enc_spread.touch.jsonl");
  std::string session = (tmp_dir() / "enc_session.touch.jsonl").string();
  std::string r1 = (tmp_dir() / "enc1.json").string(), r2 = (tmp_dir() / "enc2.json").string(),
              r3 = (tmp_dir() / "enc3.json").string();
  const int f1 = 700, f2 = 1400, f3 = 2100;
  REQUIRE(run_game("--headless --frames " + std::to_string(f1) + " --db " + q(default_db()) +
                       " --replay " + q(syn) + " --record " + q(session) + " --report " + q(r1),
                   (tmp_dir() / "enc1.log").string()) == 0);
  json a = read_report(r1);
  REQUIRE(a["groups_end"] == 2);
  control::Recording rec, spread;
  REQUIRE(control::load_recording(session, &rec));
  REQUIRE(control::load_recording(syn, &spread));
  // Run 2: + the same spread drawn on squad A (the one farther east): A splits again.
  const json& s0 = a["squads_end"][0];
  const json& s1 = a["squads_end"][1];
  const json& sa = centroid_of(s0).x > centroid_of(s1).x ? s0 : s1;
  append_on_frame(spread, centroid_of(sa), sa["spread"].get<double>(), f1 / 60.0, &rec);
  std::string two = (tmp_dir() / "enc_two.touch.jsonl").string();
  REQUIRE(control::save_recording(two, rec));
  REQUIRE(run_game("--headless --frames " + std::to_string(f2) + " --replay-delay 0 --db " +
                       q(default_db()) + " --replay " + q(two) + " --report " + q(r2),
                   (tmp_dir() / "enc2.log").string()) == 0);
  json b = read_report(r2);
  INFO(b["gestures"].dump(2));
  REQUIRE(b["gestures"].size() == 2);
  REQUIRE(b["gestures"][1]["squads"].size() == 1);
  REQUIRE(b["groups_end"] == 3);
  // Sort the three squads west to east: W (the untouched half), M, E (A's two halves).
  std::vector<json> sq(b["squads_end"].begin(), b["squads_end"].end());
  std::sort(sq.begin(), sq.end(),
            [](const json& x, const json& y) { return centroid_of(x).x < centroid_of(y).x; });
  const sim::Vec2 cw = centroid_of(sq[0]), cm = centroid_of(sq[1]), ce = centroid_of(sq[2]);
  REQUIRE(ce.x - cm.x > 3.0);  // E stands clear of the box drawn around W and M
  // Run 3: two fingers side by side, starting south of W and M (on no squad), dragged north
  // past them: the drag's convex hull holds W's and M's centroids, not E's.
  double h = 1.5;
  for (const json& s : sq) h = std::max(h, 2.5 * s["spread"].get<double>() + 1.0);
  const double ymid = 0.5 * (cw.y + cm.y);
  const sim::Vec2 fa{cw.x - 1.0, ymid - h}, fb{cm.x + std::min(1.0, 0.3 * (ce.x - cm.x)), ymid - h};
  const double t0 = f2 / 60.0;
  auto add = [&](control::TouchType type, int finger, double t, sim::Vec2 w) {
    game_test::add_event(&rec, type, finger, t, control::world_to_screen(rec.meta, w));
  };
  add(control::TouchType::Down, 201, t0, fa);
  add(control::TouchType::Down, 202, t0 + 0.02, fb);
  for (int i = 1; i <= 60; ++i) {
    const double u = i / 60.0, s = u * u * (3 - 2 * u);
    add(control::TouchType::Move, 201, t0 + 0.02 + u, fa + sim::Vec2(0, 2 * h * s));
    add(control::TouchType::Move, 202, t0 + 0.02 + u, fb + sim::Vec2(0, 2 * h * s));
  }
  add(control::TouchType::Up, 201, t0 + 1.04, fa + sim::Vec2(0, 2 * h));
  add(control::TouchType::Up, 202, t0 + 1.04, fb + sim::Vec2(0, 2 * h));
  std::string three = (tmp_dir() / "enc_three.touch.jsonl").string();
  REQUIRE(control::save_recording(three, rec));
  REQUIRE(run_game("--headless --frames " + std::to_string(f3) + " --replay-delay 0 --db " +
                       q(default_db()) + " --replay " + q(three) + " --report " + q(r3),
                   (tmp_dir() / "enc3.log").string()) == 0);
  json c = read_report(r3);
  REQUIRE(c["gestures"].size() == 3);
  const json& g = c["gestures"][2];
  INFO(g.dump(2));
  REQUIRE(g["status"] == "accepted");
  std::vector<int> got = g["squads"].get<std::vector<int>>();
  std::sort(got.begin(), got.end());
  std::vector<int> want = {sq[0]["squad"].get<int>(), sq[1]["squad"].get<int>()};
  std::sort(want.begin(), want.end());
  CHECK(got == want);
  CHECK(g["agents"] == sq[0]["agents"].get<int>() + sq[1]["agents"].get<int>());
  // W and M moved (together, north); E stayed where it was.
  json end_w, end_m, end_e;
  for (const json& s : c["squads_end"]) {
    if (s["squad"] == sq[0]["squad"]) end_w = s;
    if (s["squad"] == sq[1]["squad"]) end_m = s;
    if (s["squad"] == sq[2]["squad"]) end_e = s;
  }
  REQUIRE(!end_w.is_null());
  REQUIRE(!end_m.is_null());
  REQUIRE(!end_e.is_null());
  CHECK(sim::length(centroid_of(end_w) - cw) > 2.0);
  CHECK(sim::length(centroid_of(end_m) - cm) > 2.0);
  CHECK(sim::length(centroid_of(end_e) - ce) < 0.5);
}

TEST_CASE("the threaded frame pipeline gives the same outcome as the serial one", "[game]") {
  // The crowd step on the worker thread (overlapped with rendering) and on the main thread
  // run the same operations in the same order: identical reports, except that the serial
  // pipeline shows the command's first step in the same frame and the threaded one a frame
  // later (still the frame after the gesture ended).
  std::string rec = synthetic_recording("move_e_10m", "one_finger", "pipeline.touch.jsonl");
  json r[2];
  for (int threaded = 0; threaded < 2; ++threaded) {
    std::string report = (tmp_dir() / ("pipeline" + std::to_string(threaded) + ".json")).string();
    REQUIRE(run_game("--headless --frames 400 --scene forest --db " + q(default_db()) +
                         " --replay " + q(rec) + " --sim-thread " + (threaded ? "on" : "off") +
                         " --report " + q(report),
                     (tmp_dir() / "pipeline.log").string()) == 0);
    r[threaded] = read_report(report);
    REQUIRE(r[threaded]["gestures"].size() == 1);
  }
  const json &gs = r[0]["gestures"][0], &gt = r[1]["gestures"][0];
  INFO(gs.dump(2) << "\n" << gt.dump(2));
  CHECK(gs["status"] == "accepted");
  CHECK(gs["label"] == gt["label"]);
  CHECK(gs["frame_end"] == gt["frame_end"]);
  CHECK(gs["frame_command"] == gt["frame_command"]);
  CHECK(gs["frame_shown"] == gs["frame_command"]);
  CHECK(gt["frame_shown"].get<int>() == gt["frame_command"].get<int>() + 1);
  CHECK(r[0]["centroid_end"] == r[1]["centroid_end"]);  // bit for bit: same steps
  CHECK(r[0]["objective"] == r[1]["objective"]);
}

TEST_CASE("the headless demo plays every scene, meets the routed objectives, splits two gates",
          "[game][demo][release]") {
  // The README's main command without a display runs this demo: one replayed gesture per scene
  // and a screenshot while drawing and after. Each gesture must be understood, the drags to
  // the canyon's, forest's and u_wall's goals must get the crowd there, and the two gates'
  // split must leave one squad in front of each gate as the scene's text asks. (Release only:
  // minutes of game time rendered frame by frame; the sanitizer build runs the same replay,
  // routing and objective code in the scene tests.)
  const fs::path dir = tmp_dir() / "demo";
  fs::remove_all(dir);
  const std::string log = (tmp_dir() / "demo.log").string();
  const int rc = run_game("--db " + q(default_db()) + " --demo " + q(dir.string()), log);
  INFO(slurp(log));
  REQUIRE(rc == 0);
  int pngs = 0;
  for (const auto& e : fs::directory_iterator(dir)) pngs += e.path().extension() == ".png";
  CHECK(pngs == 11);
  for (const std::string scene : {"open_field", "canyon", "forest", "two_gates", "u_wall"}) {
    INFO(scene);
    const json r = read_report((dir / ("demo_" + scene + ".json")).string());
    CHECK(r["positions_finite"].get<bool>());
    REQUIRE(!r["gestures"].empty());
    CHECK(r["gestures"].back()["status"] == "accepted");
  }
  for (const std::string scene : {"canyon", "forest", "u_wall"}) {
    INFO(scene);
    CHECK(
        read_report((dir / ("demo_" + scene + ".json")).string())["objective"]["won"].get<bool>());
  }
  const json gates = read_report((dir / "demo_two_gates.json").string());
  const json& squads = gates["squads_end"];
  REQUIRE(squads.size() == 2);
  const double y0 = squads[0]["centroid"][1].get<double>(),
               y1 = squads[1]["centroid"][1].get<double>();
  CHECK(std::min(y0, y1) < -5.0);  // the gates are at y = -15 and 15 m, the crowd starts at 0
  CHECK(std::max(y0, y1) > 5.0);
  CHECK(std::abs(squads[0]["agents"].get<int>() - squads[1]["agents"].get<int>()) <=
        gates["agents"].get<int>() / 5);
}
