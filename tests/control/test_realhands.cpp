// test_realhands.cpp - the real-hands evaluation: labels, outcome measures and scoring (with the
// screen's y flip), the simulated crowd, the whole pipeline on a small generated set with
// oracle and wrong recognisers, and the shared real-hands set.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "control/default_db.h"
#include "control/query.h"
#include "control/realhands.h"
#include "control_test_util.h"
#include "real_data.h"

using namespace control;
namespace fs = std::filesystem;

namespace {

// The query engine as the evaluation's recogniser: its answer to a recording.
auto engine_recogniser(const QueryEngine& engine) {
  return [&engine](const Recording& rec, EvalAnswer* a) {
    QueryAnswer q;
    if (Status s = engine.answer_recording(rec, &q); !s) return s;
    a->rejected = q.status != AnswerStatus::Accepted;
    a->label = q.label;
    a->motion = q.motion;
    return Status::Ok();
  };
}

fs::path temp_dir(const char* name) {
  fs::path d = fs::temp_directory_path() /
               (std::string("crowdctl_rh_") + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d / "dev");
  return d;
}

// An evemu file: one finger from (x0, y0) to (x1, y1) device units in 10 frames (10 units/mm).
std::string drag_events(int x0, int y0, int x1, int y1) {
  std::string s =
      "N: Test Panel\nA: 2f 0 9 0 0 0\nA: 35 0 3000 0 0 10\nA: 36 0 2000 0 0 10\n"
      "A: 39 0 65535 0 0 0\n";
  char b[96];
  for (int i = 0; i <= 10; ++i) {
    const double t = 0.02 * i;
    if (i == 0) {
      std::snprintf(b, sizeof b, "E: %.6f 0003 0039 1\n", t);
      s += b;
    }
    std::snprintf(b, sizeof b, "E: %.6f 0003 0035 %d\nE: %.6f 0003 0036 %d\nE: %.6f 0000 0000 0\n",
                  t, x0 + (x1 - x0) * i / 10, t, y0 + (y1 - y0) * i / 10, t);
    s += b;
  }
  s += "E: 0.220000 0003 0039 -1\nE: 0.220000 0000 0000 0\n";
  return s;
}

// A one-group motion: local translation `d` (crowd spreads) and spread factor `k`.
sim::CrowdMotion translate_motion(Vec2 d, double k = 1) {
  sim::CrowdMotion m;
  m.steps = 2;
  m.duration = 4;
  m.label = "test";
  sim::MotionGroup g;
  g.weight = 1;
  sim::Gaussian2 a, b;
  a.mean = {0, 0};
  a.cov = {0.5, 0, 0.5};
  b.mean = d;
  b.cov = {0.5 * k * k, 0, 0.5 * k * k};
  g.steps = {a, b};
  m.groups = {g};
  return m;
}

// Oracle: a move along the gesture's own world displacement (first Down -> last Up), so the
// scorer must see it as right for every drag direction - the y flip included.
Status oracle(const Recording& rec, EvalAnswer* a) {
  *a = EvalAnswer();
  const TouchEvent& first = rec.events.front();
  const TouchEvent& last = rec.events.back();
  const Vec2 w0 = screen_to_world(rec.meta, first.x, first.y),
             w1 = screen_to_world(rec.meta, last.x, last.y);
  const Vec2 d = (w1 - w0) / rec.meta.crowd.spread;
  if (std::hypot(d.x, d.y) < 0.2) {
    a->rejected = true;
    return Status::Ok();
  }
  a->label = "move";
  a->motion = translate_motion(d);
  return Status::Ok();
}

}  // namespace

TEST_CASE("realhands: labels.csv is read, bad rows name the line", "[realhands_unit]") {
  fs::path d = temp_dir("labels");
  std::ofstream(d / "labels.csv") << "file,intent,direction_deg,fingers,duration_s,source\n"
                                  << "dev/a.events,move,-88,1,0.5,x\n"
                                  << "dev/b.events,none,,2,0.1,y\n"
                                  << "dev/c.events,exclude,,2,0.1,y\n";
  std::vector<RealHandsCase> cases;
  REQUIRE(load_real_hands_labels(d.string(), &cases));
  REQUIRE(cases.size() == 3);
  CHECK(cases[0].has_direction);
  CHECK(cases[0].direction_deg == -88);
  CHECK(cases[1].intent == "none");
  CHECK_FALSE(cases[1].has_direction);
  std::ofstream(d / "labels.csv") << "file,intent,direction_deg\n"
                                  << "dev/a.events,move,-88\n"
                                  << "dev/b.events,wiggle,\n";
  Status s = load_real_hands_labels(d.string(), &cases);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("labels.csv:3:") != std::string::npos);
  std::ofstream(d / "labels.csv") << "file,intent,direction_deg\ndev/a.events,move,\n";
  s = load_real_hands_labels(d.string(), &cases);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("labels.csv:2:") != std::string::npos);
  std::ofstream(d / "labels.csv") << "file,intent,direction_deg\n../x.events,none,\n";
  CHECK_FALSE(load_real_hands_labels(d.string(), &cases));
  fs::remove_all(d);
}

TEST_CASE("realhands: outcome measures - travel, direction, spread ratio, signed rotation",
          "[realhands_unit]") {
  std::vector<Vec2> a = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  // Turned 30 degrees counter-clockwise (world y up), scaled 1.5, moved by (0, 3).
  const double th = 30 * M_PI / 180;
  std::vector<Vec2> b;
  for (Vec2 p : a)
    b.push_back(Vec2{1.5 * (p.x * std::cos(th) - p.y * std::sin(th)),
                     1.5 * (p.x * std::sin(th) + p.y * std::cos(th))} +
                Vec2{0, 3});
  CrowdOutcome o = measure_outcome(a, b);
  CHECK(o.travel == Approx(3));
  CHECK(o.direction_deg == Approx(90));
  CHECK(o.spread_ratio == Approx(1.5));
  CHECK(o.rotation_deg == Approx(30));
  RealHandsParams p;
  CHECK(outcome_matches("move", 90, true, o, p));
  CHECK(outcome_matches("move", 65, true, o, p));  // within 30 degrees
  CHECK_FALSE(outcome_matches("move", 50, true, o, p));
  CHECK_FALSE(outcome_matches("move", 90, false, o, p));  // unknown: the crowd stays
  CHECK(outcome_matches("expand", 0, true, o, p));
  CHECK_FALSE(outcome_matches("contract", 0, true, o, p));
  CHECK(outcome_matches("rotate_ccw", 0, true, o, p));
  CHECK_FALSE(outcome_matches("rotate_cw", 0, true, o, p));
  CHECK_FALSE(outcome_matches("none", 0, true, o, p));  // it travelled
  CHECK(outcome_matches("none", 0, false, o, p));       // unknown
  // Direction wraps around +-180.
  CrowdOutcome w;
  w.travel = 2;
  w.direction_deg = -175;
  CHECK(outcome_matches("move", 177, true, w, p));
  // Standing still (a no-op answer) satisfies none, not move.
  CrowdOutcome still = measure_outcome(a, a);
  CHECK(still.travel == 0);
  CHECK(outcome_matches("none", 0, true, still, p));
  CHECK_FALSE(outcome_matches("move", 0, true, still, p));
  CHECK(outcome_matches("robustness", 0, true, still, p));
}

TEST_CASE("realhands: the simulated crowd starts at the frame and follows the motion",
          "[realhands_unit]") {
  RealHandsParams p;
  sim::CrowdFrame f;
  f.centroid = {10, -5};
  f.spread = 2.5;
  std::vector<Vec2> start, end;
  REQUIRE(simulate_motion(translate_motion({0, -2}), f, p, &start, &end));
  REQUIRE(start.size() == 40);
  CrowdOutcome none = measure_outcome(start, start);
  CHECK(none.travel == 0);
  Vec2 c{0, 0};
  double rms = 0;
  for (Vec2 q : start) c = c + q / 40.0;
  for (Vec2 q : start) rms += ((q.x - c.x) * (q.x - c.x) + (q.y - c.y) * (q.y - c.y)) / 40;
  CHECK(c.x == Approx(10).margin(0.2));
  CHECK(c.y == Approx(-5).margin(0.2));
  CHECK(std::sqrt(rms) == Approx(2.5).epsilon(0.05));
  CrowdOutcome o = measure_outcome(start, end);
  CHECK(o.travel == Approx(5).epsilon(0.15));  // 2 spreads of 2.5 m
  CHECK(o.direction_deg == Approx(-90).margin(5));
  REQUIRE(simulate_motion(translate_motion({0, 0}, 1.6), f, p, &start, &end));
  o = measure_outcome(start, end);
  CHECK(o.spread_ratio > 1.3);
  CHECK(o.travel < 0.5);
}

TEST_CASE(
    "realhands: the pipeline places the crowd at the start and scores outcomes, y flip "
    "included",
    "[realhands_unit]") {
  fs::path d = temp_dir("pipeline");
  // Device y grows down: a drag to smaller y goes north (90 degrees).
  std::ofstream(d / "dev" / "north.events") << drag_events(1500, 1500, 1500, 500);
  std::ofstream(d / "dev" / "east.events") << drag_events(500, 1000, 2000, 1000);
  std::ofstream(d / "dev" / "sw.events") << drag_events(2000, 500, 1000, 1500);
  std::ofstream(d / "dev" / "tap.events") << drag_events(1000, 1000, 1003, 1000);
  std::ofstream(d / "dev" / "broken.events") << "E: 0.0 0003 0035 5\nE: 0.0 0000 0002 0\n";
  std::ofstream(d / "labels.csv") << "file,intent,direction_deg,fingers\n"
                                  << "dev/north.events,move,90,1\n"
                                  << "dev/east.events,move,0,1\n"
                                  << "dev/sw.events,move,-135,1\n"
                                  << "dev/tap.events,none,,1\n"
                                  << "dev/broken.events,robustness,,1\n"
                                  << "dev/missing.events,exclude,,1\n";
  std::vector<RealHandsCase> cases;
  REQUIRE(load_real_hands_labels(d.string(), &cases));
  RealHandsParams p;
  RealHandsReport rep;
  int calls = 0;
  REQUIRE(evaluate_real_hands(d.string(), cases, "", oracle, p, &rep, [&](int, int) { ++calls; }));
  CHECK(calls == 15);  // 5 cases x 3 zooms (excluded one skipped)
  for (double z : {0.5, 1.0, 2.0}) {
    CHECK(rep.command[z].n == 3);
    CHECK(rep.command[z].correct == 3);
    CHECK(rep.none[z].correct == 1);
    CHECK(rep.robustness[z].n == 1);
    CHECK(rep.robustness[z].correct == 0);  // the protocol-A file is an error
    CHECK(rep.per_device[z]["dev/Test Panel"].n == 4);
    CHECK(rep.per_device[z]["dev/broken"].n == 1);
    CHECK(real_hands_device("evemu/Wacom_Bamboo_16FG_4x5_Finger_double-tap.events", "") ==
          "evemu/Wacom_Bamboo_16FG_4x5_Finger");
    CHECK(real_hands_device("evemu/QUANTA_OpticalTouchScreen.touch-on-left.events", "") ==
          "evemu/QUANTA_OpticalTouchScreen");
    CHECK(real_hands_device("flutter/drag_phone_12.events", "Flutter phone drag phone_12.csv") ==
          "flutter/Flutter phone");
    CHECK(real_hands_device("evemu/x.events", "Wacom DTH2242 Finger") ==
          "evemu/Wacom DTH2242 Finger");
  }
  CHECK(rep.errors == 3);
  // The crowd moves further in world metres at a smaller zoom (more metres per pixel).
  double t05 = 0, t2 = 0;
  for (const auto& r : rep.results) {
    if (r.file != "dev/east.events") continue;
    if (r.zoom == 0.5) t05 = r.outcome.travel;
    if (r.zoom == 2) t2 = r.outcome.travel;
  }
  CHECK(t05 > 2 * t2);
  // A recogniser that moves the crowd the wrong way (screen y not flipped) fails the
  // north and south-west drags but not the east one.
  auto flipped = [](const Recording& rec, EvalAnswer* a) {
    Status s = oracle(rec, a);
    for (auto& g : a->motion.groups)
      for (auto& st : g.steps) st.mean.y = -st.mean.y;
    return s;
  };
  REQUIRE(evaluate_real_hands(d.string(), cases, "", flipped, p, &rep));
  CHECK(rep.command[1.0].correct == 1);
  CHECK(rep.per_intent[1.0]["move"].n == 3);
  fs::remove_all(d);
}

TEST_CASE(
    "realhands: ours on the shared set with the default database - no errors, figures "
    "reported",
    "[realhands_unit][real]") {
  REQUIRE_REAL_DATA(data);
  const fs::path set = fs::path(data) / "touch" / "real_hands";
  REQUIRE_REAL_FILE(set);
  std::vector<RealHandsCase> cases;
  REQUIRE(load_real_hands_labels(set.string(), &cases));
  CHECK(cases.size() == 58);
  // A small default build (two designer styles): enough for a smoke run of the pipeline.
  fs::path dbp = fs::temp_directory_path() / ("crowdctl_rh_" + std::to_string(::getpid()) + ".db");
  Database db;
  DefaultBuildParams bp;
  bp.styles = {"one_finger", "two_fingers"};
  bp.gestures_per_style = 1;
  control_test::build_fresh_default_database(dbp.string(), bp, &db);
  QueryEngine engine;
  REQUIRE(engine.load(db));
  RealHandsReport rep;
  const auto ours = engine_recogniser(engine);
  REQUIRE(evaluate_real_hands(set.string(), cases, "", ours, RealHandsParams(), &rep));
  CHECK(rep.errors == 0);
  for (double z : {0.5, 1.0, 2.0}) {
    CHECK(rep.command[z].n == 30);
    CHECK(rep.robustness[z].rate() == 1.0);
    WARN("small db, zoom " << z << ": commands " << rep.command[z].correct << "/"
                           << rep.command[z].n << ", none " << rep.none[z].correct << "/"
                           << rep.none[z].n);
  }
  db.close();
  control_test::remove_database_files(dbp.string());
}

// The goal of the real-hands evaluation, on the default database (needs CROWDCTL_REAL_DATA).
TEST_CASE(
    "realhands: goal - >= 0.9 of commands and of none gestures right at every zoom, MMG "
    ">= 0.9 rejected",
    "[realhands][real]") {
  REQUIRE_REAL_DATA(data);
  const fs::path set = fs::path(data) / "touch" / "real_hands";
  const fs::path mmg = fs::path(data) / "touch" / "mmg" / "Finger" / "75";
  REQUIRE_REAL_FILE(set);
  REQUIRE_REAL_FILE(mmg);
  std::vector<RealHandsCase> cases;
  REQUIRE(load_real_hands_labels(set.string(), &cases));
  fs::path dbp =
      fs::temp_directory_path() / ("crowdctl_rh_goal_" + std::to_string(::getpid()) + ".db");
  Database db;
  control_test::build_fresh_default_database(dbp.string(), DefaultBuildParams(), &db);
  QueryEngine engine;
  REQUIRE(engine.load(db));
  const auto ours = engine_recogniser(engine);
  RealHandsReport rep;
  REQUIRE(evaluate_real_hands(set.string(), cases, mmg.string(), ours, RealHandsParams(), &rep));
  CHECK(rep.errors == 0);
  for (double z : {0.5, 1.0, 2.0}) {
    INFO("zoom " << z << ": commands " << rep.command[z].correct << "/" << rep.command[z].n
                 << ", none " << rep.none[z].correct << "/" << rep.none[z].n);
    CHECK(rep.command[z].rate() >= 0.9);
    CHECK(rep.none[z].rate() >= 0.9);
    CHECK(rep.robustness[z].rate() == 1.0);
  }
  INFO("MMG: " << rep.mmg_rejected << "/" << rep.mmg_files << " rejected");
  CHECK(rep.mmg_files == 480);
  CHECK(rep.mmg_rejection() >= 0.9);
  db.close();
  control_test::remove_database_files(dbp.string());
}
