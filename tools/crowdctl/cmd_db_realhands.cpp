// cmd_db_realhands.cpp - `crowdctl db realhands`: natural gestures recorded by people on real
// touch devices (evemu files + labels.csv), answered with the crowd placed at the gesture's
// start at several zooms, each answer played on a simulated crowd and its outcome scored
// (control/realhands.h), for ours and for the baselines of `db eval`; plus the rejection rate
// of MMG symbol strokes (not commands).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "control/baselines.h"
#include "control/database.h"
#include "control/query.h"
#include "control/realhands.h"

namespace crowdctl {

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct RealHandsOptions {
  std::string db, dir, mmg;
  bool no_mmg = false, json = false, no_baselines = false, quiet = false, per_file = false;
  int k = 5;
  control::RealHandsParams p;
};

[[noreturn]] void fail(const std::string& m) {
  std::cerr << "crowdctl db realhands: " << m << "\n";
  throw CLI::RuntimeError(1);
}

json tally_json(const control::Tally& t) {
  return {{"n", t.n}, {"correct", t.correct}, {"rate", t.rate()}};
}

std::string zkey(double z) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", z);
  return b;
}

json report_json(const control::RealHandsReport& r, bool per_file) {
  json j = {{"recogniser", r.recogniser}, {"errors", r.errors}};
  json zooms = json::object();
  for (const auto& [z, unused] : r.per_intent) {
    json zj = json::object();
    if (r.command.count(z)) zj["command"] = tally_json(r.command.at(z));
    if (r.none.count(z)) zj["none"] = tally_json(r.none.at(z));
    if (r.robustness.count(z)) zj["robustness"] = tally_json(r.robustness.at(z));
    json pi = json::object(), pd = json::object();
    if (r.per_intent.count(z))
      for (const auto& [k, v] : r.per_intent.at(z)) pi[k] = tally_json(v);
    if (r.per_device.count(z))
      for (const auto& [k, v] : r.per_device.at(z)) pd[k] = tally_json(v);
    zj["per_intent"] = pi;
    zj["per_device"] = pd;
    zooms[zkey(z)] = zj;
  }
  j["per_zoom"] = zooms;
  json pf = json::object();
  for (const auto& [k, v] : r.per_folder) pf[k] = tally_json(v);
  j["per_folder_all_zooms"] = pf;
  if (!r.per_confidence.empty()) {
    json pc = json::object();
    for (const auto& [k, v] : r.per_confidence) {
      pc[k] = tally_json(v);
      if (k != "route") pc[k]["mean_confidence"] = v.n ? r.confidence_sum.at(k) / v.n : 0.0;
    }
    j["per_confidence_all_zooms"] = pc;
  }
  j["mmg"] = {{"files", r.mmg_files},
              {"rejected", r.mmg_rejected},
              {"errors", r.mmg_errors},
              {"rejection_rate", r.mmg_rejection()}};
  if (per_file) {
    json rs = json::array();
    for (const auto& x : r.results) {
      json e = {{"file", x.file},     {"intent", x.intent},     {"zoom", x.zoom},
                {"device", x.device}, {"answered", x.answered}, {"correct", x.correct}};
      if (x.error) e["error"] = x.error_message;
      if (x.answered) {
        e["label"] = x.label;
        e["travel_m"] = x.outcome.travel;
        e["direction_deg"] = x.outcome.direction_deg;
        e["spread_ratio"] = x.outcome.spread_ratio;
        e["rotation_deg"] = x.outcome.rotation_deg;
      }
      rs.push_back(e);
    }
    j["results"] = rs;
  }
  return j;
}

// Goal: >= 0.9 of command and of none gestures right at every zoom, MMG >= 0.9 rejected.
bool goal_met(const control::RealHandsReport& r, bool with_mmg) {
  bool ok = !r.command.empty();
  for (const auto& [z, t] : r.command) ok = ok && t.rate() >= 0.9;
  for (const auto& [z, t] : r.none) ok = ok && t.rate() >= 0.9;
  if (with_mmg) ok = ok && r.mmg_rejection() >= 0.9;
  return ok && r.errors == 0;
}

// One row per key (intent, device) of tallies by zoom: "correct/n" at each zoom; the key in a
// column `width` wide.
void print_per_zoom(const char* what,
                    const std::map<double, std::map<std::string, control::Tally>>& by_zoom,
                    int width) {
  std::printf("  per %s (correct/n at each zoom):\n", what);
  std::map<std::string, std::string> rows;
  for (const auto& [z, m] : by_zoom)
    for (const auto& [k, v] : m) {
      char b[48];
      std::snprintf(b, sizeof b, "  %5s: %2d/%-2d", zkey(z).c_str(), v.correct, v.n);
      rows[k] += b;
    }
  for (const auto& [k, v] : rows) std::printf("    %-*s%s\n", width, k.c_str(), v.c_str());
}

void print_table(const control::RealHandsReport& r, bool with_mmg) {
  std::printf("\n%s\n", r.recogniser.c_str());
  std::printf("  %-6s %14s %14s %14s\n", "zoom", "commands", "none", "robustness");
  for (const auto& [z, t] : r.command) {
    auto cell = [](const std::map<double, control::Tally>& m, double z) {
      char b[32];
      if (!m.count(z)) return std::string("-");
      const auto& x = m.at(z);
      std::snprintf(b, sizeof b, "%d/%d %.2f", x.correct, x.n, x.rate());
      return std::string(b);
    };
    std::printf("  %-6s %14s %14s %14s\n", zkey(z).c_str(), cell(r.command, z).c_str(),
                cell(r.none, z).c_str(), cell(r.robustness, z).c_str());
  }
  print_per_zoom("intent", r.per_intent, 12);
  print_per_zoom("device", r.per_device, 44);
  if (!r.per_confidence.empty()) {
    std::printf("  what the player is told, answered command and none gestures, all zooms:\n");
    for (const auto& [k, v] : r.per_confidence) {
      if (k == "route")
        std::printf("    %-10s %3d answers, %3d right (%.2f)  (walked as drawn, no confidence)\n",
                    k.c_str(), v.n, v.correct, v.rate());
      else
        std::printf("    %-10s %3d answers, %3d right (%.2f), mean confidence %.2f\n", k.c_str(),
                    v.n, v.correct, v.rate(), v.n ? r.confidence_sum.at(k) / v.n : 0.0);
    }
  }
  if (with_mmg)
    std::printf("  MMG symbols rejected as unknown: %d/%d = %.3f (%d errors)\n", r.mmg_rejected,
                r.mmg_files - r.mmg_errors, r.mmg_rejection(), r.mmg_errors);
  if (r.errors) std::printf("  %d errors (see --json --per-file)\n", r.errors);
  std::printf("  goal (>= 0.9 commands and none at every zoom%s): %s\n",
              with_mmg ? ", MMG >= 0.9 rejected" : "", goal_met(r, with_mmg) ? "MET" : "not met");
}

int run(RealHandsOptions& o) {
  auto t0 = std::chrono::steady_clock::now();
  std::vector<control::RealHandsCase> cases;
  if (auto s = control::load_real_hands_labels(o.dir, &cases); !s) fail(s.message());
  std::string mmg = o.mmg;
  if (mmg.empty() && !o.no_mmg) {
    const fs::path guess = fs::path(o.dir).parent_path() / "mmg" / "Finger" / "75";
    std::error_code ec;
    if (fs::is_directory(guess, ec)) mmg = guess.string();
  }
  if (o.no_mmg) mmg.clear();
  control::Database db;
  if (auto s = control::Database::open(o.db, control::OpenMode::ReadOnly, &db); !s)
    fail(s.message());
  control::QueryParams qp;
  qp.k = o.k;
  control::QueryEngine engine;
  if (auto s = engine.load(db, qp); !s) fail(s.message());
  if (engine.size() == 0) fail(o.db + ": the database holds no examples");

  struct Entry {
    std::string name;
    control::RealHandsAnswerer answer;
  };
  std::vector<Entry> entries;
  entries.push_back({"ours", [&](const control::Recording& rec, control::EvalAnswer* a) {
                       control::QueryAnswer q;
                       if (auto s = engine.answer_recording(rec, &q); !s) return s;
                       *a = control::EvalAnswer();
                       a->rejected = q.status != control::AnswerStatus::Accepted;
                       a->label = q.label;
                       a->motion = std::move(q.motion);
                       a->confidence = q.confidence;
                       a->route = q.route;
                       return control::Status::Ok();
                     }});
  std::vector<control::EvalExample> examples;
  std::map<std::int64_t, sim::CrowdMotion> motions;
  std::vector<std::unique_ptr<control::Recognizer>> baselines;
  if (!o.no_baselines) {
    if (auto s = control::load_eval_examples(db, &examples, &motions); !s) fail(s.message());
    control::KnnParams kp;  // as `db eval`: the same unknown-gesture rule as ours
    kp.k = o.k;
    kp.reject_quantile = qp.percentile;
    kp.reject_factor = qp.threshold_factor;
    baselines.push_back(control::make_gesture_coder_trs(kp));
    baselines.push_back(control::make_dollar_p(kp));
    baselines.push_back(control::make_centroid_dtw(kp));
    std::vector<const control::EvalExample*> train;
    for (const auto& e : examples) train.push_back(&e);
    for (auto& b : baselines) {
      if (!o.quiet) std::fprintf(stderr, "db realhands: training %s\n", b->name().c_str());
      if (auto s = b->train(train); !s) fail(b->name() + ": " + s.message());
      control::Recognizer* rp = b.get();
      entries.push_back({b->name(), [rp](const control::Recording& rec, control::EvalAnswer* a) {
                           return rp->answer(rec, a);
                         }});
    }
  }
  std::vector<control::RealHandsReport> reports;
  for (const auto& e : entries) {
    control::RealHandsReport r;
    r.recogniser = e.name;
    auto progress = [&](int done, int total) {
      if (o.quiet || (done % 25 != 0 && done < total)) return;
      std::fprintf(stderr, "\rdb realhands: %-18s %d / %d", e.name.c_str(), done, total);
      if (done >= total) std::fprintf(stderr, "\n");
    };
    if (auto s = control::evaluate_real_hands(o.dir, cases, mmg, e.answer, o.p, &r, progress); !s)
      fail(s.message());
    reports.push_back(std::move(r));
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const bool with_mmg = !mmg.empty();
  if (o.json) {
    json j = report_json(reports[0], o.per_file);
    j["goal_met"] = goal_met(reports[0], with_mmg);
    j["goal"] =
        ">= 0.9 of command gestures and >= 0.9 of none gestures right at every zoom, MMG symbol "
        "strokes >= 0.9 rejected as unknown, no errors";
    j["set"] = o.dir;
    j["mmg_dir"] = mmg;
    j["db"] = o.db;
    j["examples"] = engine.size();
    j["k"] = o.k;
    j["placement"] = {{"crowd_spread_m", o.p.crowd_spread},
                      {"px_per_metre_at_zoom_1", o.p.px_per_metre},
                      {"zooms", o.p.zooms},
                      {"agents", o.p.agents},
                      {"screen_dpi", o.p.evemu.screen_dpi},
                      {"device_width_mm", o.p.evemu.device_width_mm}};
    j["scoring"] = {{"move", "centroid travels >= 0.5 m within 30 degrees of direction_deg"},
                    {"expand", "spread ratio > 1.15"},
                    {"contract", "spread ratio < 0.87"},
                    {"rotate", "Procrustes rotation of that sign (as seen on screen) > 20 degrees"},
                    {"none", "unknown, or centroid travel < 0.5 m and spread change < 10 %"},
                    {"robustness", "answered or rejected without error"}};
    j["baselines"] = json::object();
    for (size_t i = 1; i < reports.size(); ++i)
      j["baselines"][reports[i].recogniser] = report_json(reports[i], o.per_file);
    j["seconds"] = secs;
    std::cout << j.dump(1) << "\n";
    return 0;
  }
  int used = 0;
  for (const auto& c : cases) used += c.intent != "exclude";
  std::printf(
      "real hands: %s (%d gestures, %zu excluded), database %s (%d examples), K = %d\n"
      "crowd of %d agents, spread %.2f m, placed at the gesture's start; %.0f px/m at zoom 1; "
      "%.0f dpi, %.0f mm device width when no resolution\n",
      o.dir.c_str(), used, cases.size() - used, o.db.c_str(), engine.size(), o.k, o.p.agents,
      o.p.crowd_spread, o.p.px_per_metre, o.p.evemu.screen_dpi, o.p.evemu.device_width_mm);
  for (const auto& r : reports) print_table(r, with_mmg);
  std::printf("\n%.1f s\n", secs);
  return 0;
}

}  // namespace

void register_db_realhands(CLI::App& db) {
  auto o = std::make_shared<RealHandsOptions>();
  CLI::App* c = db.add_subcommand(
      "realhands",
      "Real-hands evaluation: every gesture of DIR/labels.csv (evemu files) answered with the "
      "crowd placed at its start, at each zoom, played on a simulated crowd and the OUTCOME "
      "scored (move direction, spread ratio, rotation, no travel); ours and the `db eval` "
      "baselines; MMG symbol strokes' rejection rate");
  c->add_option("--db", o->db, "Example database (SQLite)")->required()->check(CLI::ExistingFile);
  c->add_option("dir", o->dir, "Folder with labels.csv and the .events files it lists")
      ->required()
      ->check(CLI::ExistingDirectory);
  c->add_option("--mmg", o->mmg,
                "Folder of MMG symbol .json files counted for rejection (default: "
                "DIR/../mmg/Finger/75 if it exists)")
      ->check(CLI::ExistingDirectory);
  c->add_flag("--no-mmg", o->no_mmg, "Skip the MMG rejection count");
  c->add_option("--zooms", o->p.zooms, "Zoom factors (px per metre x zoom) [> 0]")
      ->delimiter(',')
      ->check(cli::Real(0, 1e9, "", true))
      ->capture_default_str();
  c->add_option("--px-per-metre", o->p.px_per_metre, "Screen pixels per metre at zoom 1 [> 0]")
      ->check(cli::Real(0, 1e9, "", true))
      ->capture_default_str();
  c->add_option("--spread", o->p.crowd_spread, "Controlled crowd's RMS spread, m [> 0]")
      ->check(cli::Real(0, 1e9, "", true))
      ->capture_default_str();
  c->add_option("--agents", o->p.agents, "Simulated crowd size [2, 2000]")
      ->check(cli::Integer(2, 2000))
      ->capture_default_str();
  c->add_option("--dpi", o->p.evemu.screen_dpi, "Screen pixels per inch [1, 2000]")
      ->check(cli::Real(1.0, 2000.0))
      ->capture_default_str();
  c->add_option("--device-width-mm", o->p.evemu.device_width_mm,
                "Touch area width in mm for devices without a resolution [1, 5000]")
      ->check(cli::Real(1.0, 5000.0, "mm"))
      ->capture_default_str();
  c->add_option("--k", o->k, "Neighbours interpolated [1, 64]")->check(cli::Integer(1, 64));
  c->add_flag("--json", o->json, "JSON output: ours, then baselines {...}, all figures");
  c->add_flag("--per-file", o->per_file, "With --json: every file's outcome at every zoom");
  c->add_flag("--no-baselines", o->no_baselines, "Evaluate ours only");
  c->add_flag("--quiet", o->quiet, "No progress on stderr");
  c->callback([o]() {
    const int rc = run(*o);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace crowdctl
