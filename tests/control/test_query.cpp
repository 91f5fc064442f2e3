// test_query.cpp - the query answer over a small synthetic database: held-out gestures are
// recognised, gestures unlike any example are "unknown", weights/confidence are well formed,
// real designers take precedence; plus the real-data MMG report.
#include <sqlite3.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <map>

#include "content/library.h"
#include "control/default_db.h"
#include "control/mmg.h"
#include "control/placement.h"
#include "control/query.h"
#include "control/synth.h"
#include "control_test_util.h"
#include "real_data.h"
#include "touch_util.h"

namespace fs = std::filesystem;
using namespace control;

namespace {

// Eight library clips of different motion types, four styles, four gestures per style.
const std::vector<std::string> kStyles = {"one_finger", "two_fingers", "whole_hand", "sloppy"};

std::vector<std::string> some_clips() {
  std::vector<std::string> names;
  std::map<std::string, bool> seen;
  for (const auto& s : content::clip_library()) {
    if (seen[s.motion_type]) continue;
    seen[s.motion_type] = true;
    names.push_back(s.name);
    if (names.size() == 8) break;
  }
  return names;
}

struct Fixture {
  std::string path;
  Database db;
  QueryEngine engine;
  Fixture() {
    path = control_test::fresh_db_path("crowdctl_test_query_", "small.db");
    REQUIRE(Database::open(path, OpenMode::Create, &db));
    DefaultBuildParams p;
    p.styles = kStyles;
    p.clips = some_clips();
    p.gestures_per_style = 4;
    p.agents = 30;
    DefaultBuildStats st;
    Status s = build_default_database(db, p, nullptr, &st);
    INFO(s.message());
    REQUIRE(s);
    REQUIRE(st.recordings == 8 * 4 * 4);
    s = engine.load(db);
    INFO(s.message());
    REQUIRE(s);
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

/// A gesture nobody draws for a crowd command: a fast zigzag scribble far from the crowd.
Recording scribble() {
  Recording r = test_util::centred_recording(2);
  double t = 0;
  r.events.push_back({TouchType::Down, 0, t, 1200, 50});
  for (int i = 1; i < 120; ++i) {
    t += 1.0 / 60;
    r.events.push_back({TouchType::Move, 0, t, 1200 - 9.0 * i, 50 + (i % 2 ? 500.0 : 0.0)});
  }
  r.events.push_back({TouchType::Up, 0, t + 0.01, 100, 50});
  return r;
}

}  // namespace

TEST_CASE("The unknown threshold is calibrated from leave-one-out distances", "[query]") {
  Fixture& f = fixture();
  const auto& loo = f.engine.loo_distances();
  REQUIRE(loo.size() == static_cast<std::size_t>(f.engine.size()));
  std::vector<double> s = loo;
  std::sort(s.begin(), s.end());
  double pos = 0.95 * (s.size() - 1);
  std::size_t lo = static_cast<std::size_t>(pos);
  double q = s[lo] + (s[std::min(lo + 1, s.size() - 1)] - s[lo]) * (pos - lo);
  CHECK(f.engine.threshold() == Approx(QueryParams().threshold_factor * q));
  CHECK(f.engine.base_distance() == Approx(q));
  CHECK(f.engine.threshold() > 0);
}

TEST_CASE("Held-out synthetic gestures are recognised with their clip's label", "[query]") {
  Fixture& f = fixture();
  int total = 0, accepted = 0, correct = 0, routes = 0;
  for (const auto& name : some_clips()) {
    sim::CrowdClip clip;
    REQUIRE(content::make_clip(name, 30, 77, &clip));
    for (const auto& style : kStyles) {
      auto recs = synthesize_gestures(clip, clip.label, *find_designer_style(style), 2, 424242);
      for (const auto& r : recs) {
        QueryAnswer a;
        Status s = f.engine.answer_recording(r, &a);
        INFO(s.message());
        REQUIRE(s);
        ++total;
        CHECK(a.confidence >= 0);
        CHECK(a.confidence <= 1);
        double wsum = 0;
        for (const auto& n : a.neighbours) wsum += n.weight;
        CHECK(wsum == Approx(1));
        if (a.status == AnswerStatus::Accepted) {
          ++accepted;
          CHECK(a.motion.valid());
          CHECK(a.motion.label == a.label);
          if (a.route) {  // walked as drawn, not recognised: no confidence claimed
            CHECK(a.confidence == 0);
            CHECK(a.nearest_distance > a.threshold);
            ++routes;
          } else if (a.label == clip.label) {
            ++correct;
          }
        } else {
          CHECK(a.label.empty());
          CHECK(a.nearest_distance > a.threshold);
        }
      }
    }
  }
  INFO("accepted " << accepted << " / " << total << ", correct " << correct << ", routes "
                   << routes);
  CHECK(accepted >= 0.7 * total);
  // What is recognised is right 9 times in 10 (db eval on the default database: 0.908).
  CHECK(correct >= 0.9 * (accepted - routes));
}

TEST_CASE("Calibration on synthetic data separates commands from doodles", "[query]") {
  Fixture& f = fixture();
  std::vector<Recording> pos;
  std::vector<std::string> labels;
  for (const auto& name : some_clips()) {
    sim::CrowdClip clip;
    REQUIRE(content::make_clip(name, 30, 91, &clip));
    for (const auto& style : kStyles)
      for (auto& r : synthesize_gestures(clip, clip.label, *find_designer_style(style), 2, 5150)) {
        pos.push_back(std::move(r));
        labels.push_back(clip.label);
      }
  }
  auto neg = synthetic_doodles(200, 3);
  REQUIRE(neg.size() == 200);
  Calibration cal;
  REQUIRE(calibrate_unknown_rule(f.engine, pos, labels, neg, &cal));
  CHECK(cal.positives == static_cast<int>(pos.size()));
  REQUIRE_FALSE(cal.rows.empty());
  for (std::size_t i = 1; i < cal.rows.size(); ++i) {
    CHECK(cal.rows[i].accept_positive >= cal.rows[i - 1].accept_positive);
    CHECK(cal.rows[i].reject_negative <= cal.rows[i - 1].reject_negative);
  }
  REQUIRE(cal.best_factor > 0);
  const CalibrationRow* chosen = nullptr;
  for (const auto& r : cal.rows)
    if (r.factor == cal.best_factor) chosen = &r;
  REQUIRE(chosen);
  INFO("factor " << chosen->factor << " accepts " << chosen->accept_positive << " rejects "
                 << chosen->reject_negative);
  CHECK(chosen->accept_positive >= 0.9);
  CHECK(chosen->reject_negative >= 0.8);
}

TEST_CASE("A gesture far from every example is answered unknown", "[query]") {
  Fixture& f = fixture();
  QueryAnswer a;
  REQUIRE(f.engine.answer_recording(scribble(), &a));
  INFO("d1 " << a.nearest_distance << " T " << a.threshold);
  CHECK(a.status == AnswerStatus::Unknown);
  CHECK(a.label.empty());
  CHECK(a.confidence == 0);
  CHECK(a.motion.groups.empty());
  CHECK_FALSE(a.guess.empty());
  CHECK(a.neighbours.size() == 5);
}

TEST_CASE(
    "A one-finger drag from beside the crowd ends the crowd at its lift point, in every "
    "direction",
    "[query][placement]") {
  // The crowd at world (0, 0) with spread 2.5 m at 20 px/m: its edge disc (1.5 spreads) is
  // 75 px round screen (640, 360). Each drag lands 40 px beyond that edge and goes 15 m
  // (300 px) parallel to the edge's tangent or straight out, whatever the examples call it.
  Fixture& f = fixture();
  for (int dir = 0; dir < 8; ++dir) {
    const double a = dir * M_PI / 4;
    const Vec2 out_dir(std::cos(a), -std::sin(a));  // screen: y down
    for (int kind = 0; kind < 2; ++kind) {
      Recording r = test_util::centred_recording(2.5);
      const Vec2 side = Vec2(-out_dir.y, out_dir.x);
      const Vec2 start = Vec2(640, 360) + (kind == 0 ? side : out_dir) * 115.0;
      const Vec2 end = start + out_dir * 300.0;
      double t = 0;
      r.events.push_back({TouchType::Down, 0, t, start.x, start.y});
      for (int i = 1; i <= 40; ++i) {
        t += 1.0 / 60;
        const Vec2 q = start + (end - start) * (i / 40.0);
        r.events.push_back({TouchType::Move, 0, t, q.x, q.y});
      }
      r.events.push_back({TouchType::Up, 0, t + 0.01, end.x, end.y});
      QueryAnswer ans;
      REQUIRE(f.engine.answer_recording(r, &ans));
      const Vec2 P = r.meta.crowd.to_local(
          {r.meta.world_origin.x + end.x * 0.05, r.meta.world_origin.y - end.y * 0.05});
      INFO("direction " << dir * 45 << " deg, " << (kind ? "straight out" : "along the edge")
                        << ": " << (ans.status == AnswerStatus::Accepted ? "accepted " : "unknown ")
                        << ans.label << (ans.route ? " (route)" : "") << ", runner-up "
                        << ans.runner_up);
      REQUIRE(ans.status == AnswerStatus::Accepted);
      REQUIRE(ans.applied.moved);
      const MotionShape sh = motion_shape(ans.motion);
      // Within max(1.5 m, 10 % of 15 m) = 1.5 m = 0.6 spreads.
      CHECK(length(sh.centroid.back() - P) <= 0.6);
    }
  }
}

TEST_CASE("Bad feature vectors are refused with a message", "[query]") {
  Fixture& f = fixture();
  QueryAnswer a;
  CHECK_FALSE(f.engine.answer_features({1, 2, 3}, &a));
  std::vector<float> v(static_cast<std::size_t>(f.engine.index().dim()), 0.f);
  v[3] = NAN;
  CHECK_FALSE(f.engine.answer_features(v, &a));
}

TEST_CASE("Real designers' recordings take precedence over synthetic ones", "[query]") {
  Fixture& f = fixture();
  ExampleSet set = f.engine.examples();
  // A real designer drew exactly the gesture of synthetic example 0, but for another clip.
  const Example e0 = set.examples[0];  // a copy: set is modified and moved below
  std::int64_t other_clip = 0;
  for (const auto& e : set.examples)
    if (e.label != e0.label) {
      other_clip = e.clip_id;
      break;
    }
  REQUIRE(other_clip != 0);
  Example real = e0;
  real.recording_id = 999999;
  real.synthetic = false;
  real.priority = kRealDesignerPriority;
  real.clip_id = other_clip;
  for (const auto& e : set.examples)
    if (e.clip_id == other_clip) real.label = e.label;
  set.examples.push_back(real);
  QueryEngine eng;
  REQUIRE(eng.build(std::move(set)));
  QueryAnswer a;
  Status s = eng.answer_features(e0.features, &a);
  INFO(s.message());
  REQUIRE(s);
  REQUIRE(a.neighbours.size() >= 2);
  CHECK(a.neighbours[0].recording_id == 999999);  // ranked first at equal distance
  CHECK_FALSE(a.neighbours[0].synthetic);
  CHECK(a.neighbours[0].weight == Approx(a.neighbours[1].weight * 4).epsilon(0.05));
}

TEST_CASE("An empty database answers unknown, not an arbitrary motion", "[query]") {
  QueryEngine eng;
  REQUIRE(eng.build(ExampleSet()));
  QueryAnswer a;
  REQUIRE(eng.answer_features({1, 2}, &a));
  CHECK(a.status == AnswerStatus::Unknown);
}

TEST_CASE("Real MMG symbols are queried against the synthetic database and reported",
          "[query][real]") {
  REQUIRE_REAL_DATA(dir);
  fs::path mmg = fs::path(dir) / "touch" / "mmg";
  REQUIRE_REAL_FILE(mmg);
  // The default database (as `crowdctl db build` makes it) and the default rule, which was
  // tuned on synthetic data only (`crowdctl db calibrate`).
  fs::path p =
      fs::temp_directory_path() / ("crowdctl_test_mmg_" + std::to_string(::getpid()) + ".db");
  Database db;
  control_test::build_fresh_default_database(p.string(), DefaultBuildParams(), &db);
  QueryEngine engine;
  REQUIRE(engine.load(db));
  int files = 0, unknown = 0, errors = 0;
  std::map<std::string, int> taken_as;
  for (const auto& it : fs::recursive_directory_iterator(mmg)) {
    if (!it.is_regular_file() || it.path().extension() != ".json") continue;
    Recording rec;
    std::string label;
    QueryAnswer a;
    Status s = load_any_recording(it.path().string(), &rec, &label);
    if (s) s = engine.answer_recording(rec, &a);
    ++files;
    if (!s) {
      ++errors;
      continue;
    }
    CHECK(a.confidence >= 0);
    CHECK(a.confidence <= 1);
    if (a.status == AnswerStatus::Unknown)
      ++unknown;
    else
      taken_as[a.label]++;
  }
  std::string report;
  for (const auto& [l, n] : taken_as) report += l + " " + std::to_string(n) + ", ";
  WARN("MMG vs the default synthetic db: " << files << " files, " << unknown << " unknown, "
                                           << errors << " errors; accepted as: " << report);
  CHECK(files == 480);
  CHECK(errors == 0);
  // None of these symbols is a crowd command; with the rule tuned on synthetic data most are
  // rejected (see docs/control-database.md for the measured figure).
  CHECK(unknown > files / 2);
}

TEST_CASE("A bulk-loaded default build equals a normal one and ends in WAL mode",
          "[query][database]") {
  fs::path dir = fs::temp_directory_path() / ("crowdctl_test_bulk_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  DefaultBuildParams p;
  p.styles = {"one_finger", "whole_hand"};
  p.clips = {some_clips()[0], some_clips()[1]};
  p.gestures_per_style = 2;
  p.agents = 12;
  std::vector<std::vector<RecordingRow>> rows(2);
  for (int bulk = 0; bulk < 2; ++bulk) {
    std::string path = (dir / (bulk ? "bulk.db" : "normal.db")).string();
    control_test::remove_database_files(path);
    {
      Database db;
      REQUIRE(Database::open(path, OpenMode::Create, &db));
      p.bulk_load = bulk == 1;
      Status s = build_default_database(db, p);
      INFO(s.message());
      REQUIRE(s);
      // Back to the durable settings: a designer's save after the build is a WAL transaction.
      Recording r = scribble();
      r.meta.designer = "ana";
      std::int64_t rid = 0;
      REQUIRE(db.add_recording(r, &rid));
      REQUIRE(db.integrity_check());
      REQUIRE(db.list_recordings(&rows[static_cast<std::size_t>(bulk)], true));
    }
    sqlite3* raw = nullptr;
    REQUIRE(sqlite3_open(path.c_str(), &raw) == SQLITE_OK);
    sqlite3_stmt* st = nullptr;
    REQUIRE(sqlite3_prepare_v2(raw, "PRAGMA journal_mode", -1, &st, nullptr) == SQLITE_OK);
    REQUIRE(sqlite3_step(st) == SQLITE_ROW);
    CHECK(std::string(reinterpret_cast<const char*>(sqlite3_column_text(st, 0))) == "wal");
    sqlite3_finalize(st);
    sqlite3_close(raw);
  }
  REQUIRE(rows[0].size() == 2 * 2 * 2 + 1);
  REQUIRE(rows[1].size() == rows[0].size());
  for (std::size_t i = 0; i < rows[0].size(); ++i) CHECK(rows[1][i].jsonl == rows[0][i].jsonl);
  // Bulk mode is refused inside a transaction and on a read-only database.
  Database db;
  REQUIRE(Database::open((dir / "bulk.db").string(), OpenMode::ReadWrite, &db));
  Status inside = db.transaction([&] { return db.set_bulk_load(true); });
  REQUIRE_FALSE(inside);
  CHECK(inside.message().find("transaction") != std::string::npos);
  db.close();
  REQUIRE(Database::open((dir / "bulk.db").string(), OpenMode::ReadOnly, &db));
  CHECK_FALSE(db.set_bulk_load(true));
  db.close();
  fs::remove_all(dir);
}
