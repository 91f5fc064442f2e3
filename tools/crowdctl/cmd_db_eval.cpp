// cmd_db_eval.cpp - `crowdctl db eval`: leave-one-designer-out cross-validation of the
// example database: ours (the shipped query: features + FLANN KNN + interpolation) against
// three baselines (Gesture Coder T/R/S only, $P point clouds, DTW on the centroid path).
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <tuple>

#include "commands.h"
#include "content/library.h"
#include "control/baselines.h"
#include "control/database.h"
#include "control/eval.h"
#include "control/query.h"
#include "control/realhands.h"
#include "control/synth.h"

namespace crowdctl {

namespace {

struct EvalOptions {
  std::string db;
  bool synthetic = false;
  int per_style = 3;
  int agents = 40;
  std::uint64_t seed = 1;
  int k = 5;
  bool json = false;
  bool no_baselines = false;
  bool quiet = false;
};

// Examples and the motions they point at (kept alive together).
struct Corpus {
  std::vector<control::EvalExample> examples;
  std::map<std::int64_t, sim::CrowdMotion> motions;
  std::string source;
};

sim::Status load_db(const EvalOptions& o, Corpus* c) {
  control::Database db;
  if (auto s = control::Database::open(o.db, control::OpenMode::ReadOnly, &db); !s) return s;
  // Stored motions (any feature version), else fitted now.
  int skipped = 0;  // play-session recordings without a clip: nothing to evaluate against
  if (auto s = control::load_eval_examples(db, &c->examples, &c->motions, &skipped); !s) return s;
  if (skipped && !o.quiet)
    std::cerr << "db eval: " << skipped << " recordings without a clip skipped\n";
  c->source = o.db;
  return sim::Status::Ok();
}

sim::Status make_synthetic(const EvalOptions& o, Corpus* c) {
  const control::MotionFitter fit = control::standard_motion_fitter();
  std::int64_t cid = 0;
  const auto& lib = content::clip_library();
  for (size_t ci = 0; ci < lib.size(); ++ci) {
    sim::CrowdClip clip;
    if (!content::make_clip(lib[ci].name, o.agents, o.seed + ci, &clip))
      return sim::Status::Error("content::make_clip failed for " + lib[ci].name);
    ++cid;
    sim::CrowdMotion* mp = &c->motions[cid];
    if (auto s = fit(clip, mp); !s) return sim::Status::Error(lib[ci].name + ": " + s.message());
    const auto& styles = control::designer_styles();
    for (size_t si = 0; si < styles.size(); ++si) {
      const std::uint64_t seed = o.seed * 1000003ull + ci * 7919ull + si * 104729ull;
      for (auto& r :
           control::synthesize_gestures(clip, lib[ci].label, styles[si], o.per_style, seed)) {
        control::EvalExample e;
        e.designer = r.meta.designer;
        e.label = lib[ci].label;
        e.recording = std::move(r);
        e.motion = mp;
        e.clip_id = cid;
        c->examples.push_back(std::move(e));
      }
    }
  }
  c->source = "synthetic (in memory: " + std::to_string(lib.size()) + " library clips x " +
              std::to_string(control::designer_styles().size()) + " styles x " +
              std::to_string(o.per_style) + ")";
  return sim::Status::Ok();
}

int run(const EvalOptions& o) {
  Corpus corpus;
  auto t0 = std::chrono::steady_clock::now();
  sim::Status s = o.synthetic ? make_synthetic(o, &corpus) : load_db(o, &corpus);
  if (!s) {
    std::cerr << "db eval: " << s.message() << "\n";
    return 1;
  }
  if (corpus.examples.empty()) {
    std::cerr << "db eval: " << corpus.source << ": no recording with a clip to evaluate\n";
    return 1;
  }
  const double scale = control::motion_scale(corpus.examples);
  control::QueryParams qp;
  qp.k = o.k;
  control::KnnParams kp;  // baselines use the same unknown-gesture rule as ours
  kp.k = o.k;
  kp.reject_quantile = qp.percentile;
  kp.reject_factor = qp.threshold_factor;
  std::vector<std::unique_ptr<control::Recognizer>> recs;
  recs.push_back(control::make_query_recognizer(qp, "ours"));
  if (!o.no_baselines) {
    recs.push_back(control::make_gesture_coder_trs(kp));
    recs.push_back(control::make_dollar_p(kp));
    recs.push_back(control::make_centroid_dtw(kp));
  }
  std::vector<control::EvalMetrics> results;
  for (auto& r : recs) {
    control::EvalMetrics m;
    auto progress = [&](int fold, int folds) {
      if (!o.quiet)
        std::fprintf(stderr, "\rdb eval: %-18s fold %d/%d", r->name().c_str(), fold, folds);
    };
    if (auto st = control::evaluate(corpus.examples, *r, scale, &m, progress); !st) {
      std::cerr << "\ndb eval: " << r->name() << ": " << st.message() << "\n";
      return 1;
    }
    if (!o.quiet) std::fprintf(stderr, "\n");
    results.push_back(m);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::map<std::string, int> designers;
  for (const auto& e : corpus.examples) ++designers[e.designer];
  if (o.json) {
    auto fields = [](const control::EvalMetrics& m) {
      return nlohmann::json{{"accuracy", m.accuracy},
                            {"accuracy_accepted", m.accuracy_accepted},
                            {"crowd_error", m.crowd_error},
                            {"rejection_rate", m.rejection_rate},
                            {"latency_ms", m.latency_ms},
                            {"tested", m.tested},
                            {"folds", m.folds},
                            {"confusion", m.confusion}};
    };
    nlohmann::json j = fields(results[0]);
    j["source"] = corpus.source;
    j["examples"] = corpus.examples.size();
    j["designers"] = designers.size();
    j["motion_scale"] = scale;
    j["k"] = o.k;
    j["protocol"] = "leave-one-designer-out";
    j["crowd_error_definition"] =
        "mean over accepted test gestures of sim::motion_distance(predicted, true) / motion_scale, "
        "motion_scale = mean motion_distance between motions of different labels";
    j["baselines"] = nlohmann::json::object();
    for (size_t i = 1; i < results.size(); ++i)
      j["baselines"][results[i].name] = fields(results[i]);
    j["seconds"] = secs;
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::printf("leave-one-designer-out evaluation of %s\n", corpus.source.c_str());
  std::printf(
      "%zu examples, %zu designers, K = %d, motion scale %.4f (crowd error 1 = a typical other "
      "command)\n\n",
      corpus.examples.size(), designers.size(), o.k, scale);
  std::printf("%-20s %9s %9s %12s %10s %11s\n", "method", "accuracy", "acc(acc.)", "crowd_error",
              "rejected", "latency_ms");
  for (const auto& m : results)
    std::printf("%-20s %9.3f %9.3f %12.3f %10.3f %11.3f\n", m.name.c_str(), m.accuracy,
                m.accuracy_accepted, m.crowd_error, m.rejection_rate, m.latency_ms);
  // Ours' most frequent mistakes: which commands a held-out designer's gesture was taken for.
  std::vector<std::tuple<int, std::string, std::string>> mistakes;
  for (const auto& [truth, row] : results[0].confusion)
    for (const auto& [answer, n] : row)
      if (answer != truth) mistakes.emplace_back(n, truth, answer);
  std::sort(mistakes.begin(), mistakes.end(),
            [](const auto& a, const auto& b) { return std::get<0>(a) > std::get<0>(b); });
  if (!mistakes.empty())
    std::printf("\n%s's most frequent mistakes (true -> answered):\n", results[0].name.c_str());
  for (size_t i = 0; i < mistakes.size() && i < 12; ++i)
    std::printf("  %4d  %s -> %s\n", std::get<0>(mistakes[i]), std::get<1>(mistakes[i]).c_str(),
                std::get<2>(mistakes[i]).c_str());
  std::printf(
      "\naccuracy: top-1 label over all test gestures (unknown = wrong); acc(acc.): among "
      "accepted;\n"
      "crowd_error: over accepted gestures; %.1f s\n",
      secs);
  return 0;
}

}  // namespace

void register_db_eval(CLI::App& db) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* c = db.add_subcommand(
      "eval",
      "Leave-one-designer-out cross-validation: top-1 label accuracy, crowd-motion error, "
      "rejection "
      "rate and latency of ours and of three baselines (Gesture Coder T/R/S, $P, centroid DTW)");
  c->add_option("--db", o->db, "Example database (SQLite) to evaluate")->check(CLI::ExistingFile);
  c->add_flag("--synthetic", o->synthetic,
              "Evaluate in-memory synthetic examples (library clips x designer styles) instead of "
              "a database");
  c->add_option("--per-style", o->per_style,
                "With --synthetic: gestures per style per clip [1, 50]")
      ->check(cli::Integer(1, 50));
  c->add_option("--agents", o->agents, "With --synthetic: characters per clip [2, 2000]")
      ->check(cli::Integer(2, 2000));
  c->add_option("--seed", o->seed, "With --synthetic: seed of clips and gestures")
      ->check(cli::Integer<std::uint64_t>());
  c->add_option("--k", o->k, "Neighbours interpolated [1, 64]")->check(cli::Integer(1, 64));
  c->add_flag("--json", o->json,
              "Print JSON: accuracy, crowd_error, rejection_rate, latency_ms, baselines {...}");
  c->add_flag("--no-baselines", o->no_baselines, "Evaluate ours only");
  c->add_flag("--quiet", o->quiet, "No progress on stderr");
  c->callback([o]() {
    if (o->db.empty() && !o->synthetic)
      throw CLI::ValidationError("--db", "give --db FILE.db or --synthetic");
    const int rc = run(*o);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace crowdctl
