// bench_control.cpp - `crowdctl bench control`: gesture features, KNN (exact at 10,000
// examples, approximate at 1,000,000 generated ones, each next to brute-force exact search on
// the same data in the same run), gesture end -> crowd motion ready (+ sim assignment and
// command for 5,000 agents), and `db build` of 10,000 recordings. All data is synthetic
// (content library clips x synthetic designer styles) and the output says so.
//
// [SECTION] Timing helpers
// [SECTION] Stages
// [SECTION] Registration
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>

#include "bench.h"
#include "content/library.h"
#include "control/database.h"
#include "control/default_db.h"
#include "control/knn.h"
#include "control/query.h"
#include "control/synth.h"
#include "sim/crowd.h"

namespace crowdctl {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using clock_type = std::chrono::steady_clock;

// [SECTION] Timing helpers

double ms_since(clock_type::time_point t0) {
  return std::chrono::duration<double, std::milli>(clock_type::now() - t0).count();
}

struct Timing {
  double median_ms = 0, mean_ms = 0, p95_ms = 0;
};
Timing summarize(std::vector<double> v) {
  Timing t;
  if (v.empty()) return t;
  std::sort(v.begin(), v.end());
  t.median_ms = v[v.size() / 2];
  t.p95_ms = v[std::min(v.size() - 1, static_cast<std::size_t>(0.95 * v.size()))];
  double s = 0;
  for (double x : v) s += x;
  t.mean_ms = s / v.size();
  return t;
}
json to_json(const Timing& t) {
  return {{"median_ms", t.median_ms}, {"mean_ms", t.mean_ms}, {"p95_ms", t.p95_ms}};
}

struct Opts {
  bool json = false;
  bool quiet = false;
  int large = 1000000;
  int queries = 200;
  int large_queries = 200;  ///< queries against the large set (each also brute-forced)
  bool sweep = false;       ///< also measure a grid of approximate-index settings
  int builds = 1;           ///< independent builds of the chosen approximate setting
  int build_recordings = 10000;
  control::KnnIndexParams approx;  ///< approximate index settings (method forced)
};

void note(const Opts& o, const char* fmt, const std::string& s = "") {
  if (!o.quiet) std::fprintf(stderr, fmt, s.c_str());
}

// A 5-finger, 2-second gesture sampled at 120 Hz (a whole hand turning and spreading).
control::Gesture five_finger_gesture() {
  control::Gesture g;
  for (int f = 0; f < 5; ++f) {
    control::FingerTrack tr;
    tr.slot = f;
    double a0 = f * 2 * M_PI / 5;
    for (int i = 0; i <= 240; ++i) {
      double t = i / 120.0, u = t / 2;
      double r = 0.8 + 0.6 * u, a = a0 + 0.8 * u;
      tr.t.push_back(t);
      tr.p.push_back({1.5 * u + r * std::cos(a), 0.5 * u + r * std::sin(a)});
    }
    g.tracks.push_back(tr);
  }
  g.duration = 2;
  g.finished = true;
  return g;
}

// [SECTION] Stages

void run(const Opts& o) {
  json out = {{"synthetic", true},
              {"note",
               "all figures on synthetic data: content library clips x synthetic designer "
               "styles; the 1,000,000 set is generated from those examples"}};
  // --- 1. features ---
  {
    control::Gesture g = five_finger_gesture();
    std::vector<float> f;
    control::FeatureParams fp;
    std::vector<double> t;
    for (int i = 0; i < 2000; ++i) {
      auto t0 = clock_type::now();
      control::Status s = control::extract_features(g, fp, &f);
      t.push_back(ms_since(t0));
      if (!s) throw std::runtime_error(s.message());
    }
    Timing tm = summarize(t);
    out["features"] = {{"what", "extract_features, 5 fingers x 2 s x 120 Hz"},
                       {"dim", f.size()},
                       {"time", to_json(tm)},
                       {"target_us", 50},
                       {"median_us", tm.median_ms * 1000}};
  }
  // --- 2. db build of N recordings (also the 10,000 examples of the next stages) ---
  fs::path dir =
      fs::temp_directory_path() / ("crowdctl_bench_control_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::string dbpath = (dir / "bench.db").string();
  for (const char* s : {"", "-wal", "-shm"}) fs::remove(dbpath + s);
  control::Database db;
  if (auto s = control::Database::open(dbpath, control::OpenMode::Create, &db); !s)
    throw std::runtime_error(s.message());
  control::DefaultBuildParams bp;
  const int per_clip =
      static_cast<int>(content::clip_library().size() * control::designer_styles().size());
  bp.gestures_per_style = std::max(1, (o.build_recordings + per_clip - 1) / per_clip);
  bp.max_recordings = o.build_recordings;
  bp.bulk_load = true;  // as `crowdctl db build` does
  control::DefaultBuildStats bst;
  note(o, "bench control: db build ...\n");
  auto tb = clock_type::now();
  std::clock_t cpu0 = std::clock();
  if (auto s = control::build_default_database(db, bp, nullptr, &bst); !s)
    throw std::runtime_error(s.message());
  double build_s = ms_since(tb) / 1000;
  double build_cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  out["db_build"] = {{"recordings", bst.recordings},
                     {"clips", bst.clips},
                     {"styles", bst.styles},
                     {"seconds", build_s},
                     {"cpu_seconds", build_cpu_s},
                     {"seconds_clips_and_fits", bst.seconds_clips},
                     {"seconds_gestures_and_features", bst.seconds_gestures},
                     {"target_s", 10}};
  control::QueryEngine engine;
  control::QueryParams qp;
  qp.knn.method = control::KnnMethod::Exact;
  if (auto s = engine.load(db, qp); !s) throw std::runtime_error(s.message());
  control::QueryEngine engine_bf;
  qp.knn.method = control::KnnMethod::BruteForce;
  if (auto s = engine_bf.load(db, qp); !s) throw std::runtime_error(s.message());
  const int n = engine.size(), dim = engine.index().dim();
  // Queries: held-out gestures (another seed) of random clips and styles.
  std::vector<control::Recording> qrecs;
  std::vector<std::vector<float>> qfeat;
  {
    std::mt19937_64 rng(99);
    const auto& lib = content::clip_library();
    const auto& styles = control::designer_styles();
    while (static_cast<int>(qrecs.size()) < o.queries) {
      const auto& spec = lib[rng() % lib.size()];
      sim::CrowdClip clip;
      content::make_clip(spec.name, 40, rng() % 1000, &clip);
      auto recs =
          control::synthesize_gestures(clip, clip.label, styles[rng() % styles.size()], 1, rng());
      for (auto& r : recs) {
        std::vector<float> f;
        if (!control::recording_features(r, control::FeatureParams(), &f)) continue;
        engine.normalizer().apply(&f);
        qfeat.push_back(f);
        qrecs.push_back(std::move(r));
      }
    }
  }
  // --- 3. KNN at 10,000: exact kd-tree vs brute force ---
  {
    const int k = 5;
    std::vector<double> te, tbf;
    double agree = 0;
    std::vector<control::KnnHit> a, b;
    for (int rep = 0; rep < 3; ++rep)
      for (const auto& q : qfeat) {
        auto t0 = clock_type::now();
        engine.index().search(q.data(), k, &a);
        te.push_back(ms_since(t0));
        t0 = clock_type::now();
        engine_bf.index().search(q.data(), k, &b);
        tbf.push_back(ms_since(t0));
        if (rep == 0) agree += control::recall_at_k(b, a);
      }
    Timing e = summarize(te), f = summarize(tbf);
    out["knn_exact"] = {{"examples", n},
                        {"dim", dim},
                        {"k", k},
                        {"method", "FLANN KDTreeSingleIndex"},
                        {"time", to_json(e)},
                        {"brute_force", to_json(f)},
                        {"recall_vs_brute_force", agree / qfeat.size()},
                        {"speedup_vs_brute_force", f.median_ms / std::max(1e-9, e.median_ms)},
                        {"memory_bytes", engine.index().memory_bytes()},
                        {"target_ms", 0.2}};
  }
  // --- 4. gesture end -> crowd motion ready, 10,000 examples; + sim for 5,000 agents ---
  {
    std::vector<double> tq, tqbf, tassign, tcmd, tall;
    sim::CrowdSim crowd;
    std::vector<int> agents;
    std::vector<sim::Vec2> pts;
    std::mt19937_64 rng(5);
    std::normal_distribution<double> g(0, 10);
    for (int i = 0; i < 5000; ++i) {
      sim::Vec2 p{g(rng), g(rng)};
      pts.push_back(p);
      agents.push_back(crowd.add_agent(p));
    }
    int accepted = 0;
    for (std::size_t i = 0; i < qrecs.size(); ++i) {
      control::Gesture gest;
      control::recording_to_gesture(qrecs[i], &gest);
      control::QueryAnswer ans, ans2;
      auto t0 = clock_type::now();
      auto s = engine.answer(gest, &ans);
      double q_ms = ms_since(t0);
      t0 = clock_type::now();
      engine_bf.answer(gest, &ans2);
      tqbf.push_back(ms_since(t0));
      if (!s || ans.status != control::AnswerStatus::Accepted) continue;
      ++accepted;
      tq.push_back(q_ms);
      // assignment alone (the transport problem), group start positions in world frame
      sim::CrowdFrame fr;
      {
        sim::Vec2 c;
        for (auto p : pts) c += p;
        c = c / pts.size();
        double ss = 0;
        for (auto p : pts) ss += sim::length_sq(p - c);
        fr.centroid = c;
        fr.spread = std::sqrt(ss / pts.size());
      }
      std::vector<sim::Vec2> gpos;
      std::vector<double> w;
      for (const auto& gr : ans.motion.groups) {
        gpos.push_back(fr.to_world(gr.steps.front().mean));
        w.push_back(gr.weight);
      }
      t0 = clock_type::now();
      auto asg = sim::assign_to_groups(pts, gpos, w);
      tassign.push_back(ms_since(t0));
      t0 = clock_type::now();
      crowd.command(agents, ans.motion, sim::CommandParams());
      double c_ms = ms_since(t0);
      tcmd.push_back(c_ms);
      tall.push_back(q_ms + c_ms);
      (void)asg;
    }
    out["gesture_to_motion"] = {
        {"examples", n},
        {"queries", qrecs.size()},
        {"accepted", accepted},
        {"what", "features + exact KNN + weights + sim::interpolate_motions"},
        {"time", to_json(summarize(tq))},
        {"brute_force_pipeline", to_json(summarize(tqbf))},
        {"target_ms", 1.0},
        {"assign_to_groups_5000", to_json(summarize(tassign))},
        {"crowdsim_command_5000", to_json(summarize(tcmd))},
        {"total_with_command", to_json(summarize(tall))},
        {"target_total_ms", 2.0}};
  }
  // --- 5. approximate at 1,000,000 generated examples ---
  {
    note(o, "bench control: generating %s examples ...\n", std::to_string(o.large));
    // Generated around the 10,000 normalised examples: a random example moved part of the way
    // toward another example of the same clip, plus small noise.
    std::vector<std::vector<int>> by_clip_rows;
    std::map<std::int64_t, int> clip_slot;
    const auto& ex = engine.examples().examples;
    for (int i = 0; i < n; ++i) {
      auto [it, fresh] = clip_slot.emplace(ex[static_cast<std::size_t>(i)].clip_id,
                                           static_cast<int>(by_clip_rows.size()));
      if (fresh) by_clip_rows.emplace_back();
      by_clip_rows[static_cast<std::size_t>(it->second)].push_back(i);
    }
    std::vector<float> big(static_cast<std::size_t>(o.large) * dim);
    std::mt19937_64 rng(7);
    std::normal_distribution<float> g(0, 1);
    for (int i = 0; i < o.large; ++i) {
      int a = static_cast<int>(rng() % n);
      const auto& rows = by_clip_rows[static_cast<std::size_t>(
          clip_slot[ex[static_cast<std::size_t>(a)].clip_id])];
      int b = rows[rng() % rows.size()];
      float t = std::uniform_real_distribution<float>(0, 1)(rng);
      const float* pa = engine.index().row(a);
      const float* pb = engine.index().row(b);
      float* dst = big.data() + static_cast<std::size_t>(i) * dim;
      for (int j = 0; j < dim; ++j) dst[j] = pa[j] + t * (pb[j] - pa[j]) + 0.05f * g(rng);
    }
    // Brute-force reference once per query (the same queries for every index setting).
    int nq = std::min<int>(static_cast<int>(qfeat.size()), o.large_queries);
    note(o, "bench control: brute-force reference, %s queries ...\n", std::to_string(nq));
    std::vector<std::vector<control::KnnHit>> truth(static_cast<std::size_t>(nq));
    std::vector<double> tbf;
    for (int i = 0; i < nq; ++i) {
      auto t0 = clock_type::now();
      control::brute_force_knn(big.data(), o.large, dim, qfeat[static_cast<std::size_t>(i)].data(),
                               5, &truth[static_cast<std::size_t>(i)]);
      tbf.push_back(ms_since(t0));
    }
    Timing bt = summarize(tbf);
    // One index setting: build, then every (checks, rerank) search setting on it.
    auto measure = [&](const control::KnnIndexParams& bparams,
                       const std::vector<std::pair<int, int>>& searches) {
      control::KnnIndexParams kp = bparams;
      kp.method = control::KnnMethod::Approximate;
      note(o, "bench control: building the approximate index (%s) ...\n",
           "PCA " + std::to_string(kp.pca_dims) + ", " + std::to_string(kp.trees) + " trees");
      control::KnnIndex approx;
      auto t0 = clock_type::now();
      approx.build(big.data(), o.large, dim, kp);
      double build_ms = ms_since(t0);
      json rows = json::array();
      for (auto [checks, rerank] : searches) {
        approx.set_search_params(checks, rerank);
        std::vector<double> ta;
        double recall = 0;
        std::vector<control::KnnHit> a;
        for (int rep = 0; rep < 2; ++rep)
          for (int i = 0; i < nq; ++i) {
            auto t1 = clock_type::now();
            approx.search(qfeat[static_cast<std::size_t>(i)].data(), 5, &a);
            ta.push_back(ms_since(t1));
            if (rep == 0) recall += control::recall_at_k(truth[static_cast<std::size_t>(i)], a);
          }
        Timing at = summarize(ta);
        rows.push_back({{"examples", o.large},
                        {"generated", true},
                        {"dim", dim},
                        {"k", 5},
                        {"method", "PCA + FLANN randomised kd-trees + exact re-rank"},
                        {"pca_dims", kp.pca_dims},
                        {"trees", kp.trees},
                        {"checks", checks},
                        {"rerank_factor", rerank},
                        {"build_seconds", build_ms / 1000},
                        {"memory_bytes", approx.memory_bytes()},
                        {"queries", nq},
                        {"time", to_json(at)},
                        {"brute_force", to_json(bt)},
                        {"recall_at_5", recall / nq},
                        {"speedup_vs_brute_force", bt.median_ms / std::max(1e-9, at.median_ms)},
                        {"target_ms", 1.0},
                        {"target_recall", 0.95}});
        note(o, "%s\n",
             "  PCA " + std::to_string(kp.pca_dims) + " trees " + std::to_string(kp.trees) +
                 " checks " + std::to_string(checks) + " rerank " + std::to_string(rerank) +
                 ": median " + std::to_string(at.median_ms) + " ms, recall@5 " +
                 std::to_string(recall / nq));
      }
      return rows;
    };
    // FLANN's randomised trees differ from build to build (std::random_device inside Debian's
    // FLANN): measure the chosen setting on `builds` independent builds, report the worst.
    json builds = json::array();
    for (int b = 0; b < o.builds; ++b)
      builds.push_back(measure(o.approx, {{o.approx.checks, o.approx.rerank_factor}})[0]);
    out["knn_approximate"] = builds[0];
    if (o.builds > 1) {
      double rmin = 1, rmax = 0, tmax = 0;
      for (const auto& r : builds) {
        rmin = std::min(rmin, r["recall_at_5"].get<double>());
        rmax = std::max(rmax, r["recall_at_5"].get<double>());
        tmax = std::max(tmax, r["time"]["median_ms"].get<double>());
      }
      out["knn_approximate_builds"] = {{"builds", o.builds},
                                       {"recall_at_5_min", rmin},
                                       {"recall_at_5_max", rmax},
                                       {"median_ms_max", tmax},
                                       {"rows", builds}};
    }
    if (o.sweep) {
      json sweep = json::array();
      const std::vector<std::pair<int, int>> searches = {
          {256, 8}, {512, 8}, {768, 8}, {256, 16}, {384, 16}, {512, 16}, {1024, 16}, {512, 24}};
      for (auto [pca, trees] :
           std::vector<std::pair<int, int>>{{32, 4}, {48, 4}, {64, 4}, {64, 8}, {80, 4}}) {
        control::KnnIndexParams kp = o.approx;
        kp.pca_dims = pca;
        kp.trees = trees;
        for (auto& r : measure(kp, searches)) sweep.push_back(r);
      }
      out["knn_approximate_sweep"] = sweep;
    }
  }
  db.close();
  std::error_code ec;
  fs::remove_all(dir, ec);
  if (o.json) {
    std::cout << out.dump(1) << "\n";
    return;
  }
  auto& f = out["features"];
  auto& kb = out["db_build"];
  auto& ke = out["knn_exact"];
  auto& gm = out["gesture_to_motion"];
  auto& ka = out["knn_approximate"];
  std::printf(
      "crowdctl bench control  (SYNTHETIC data: library clips x synthetic designer styles)\n");
  std::printf("  features (5 fingers, 2 s, 120 Hz, dim %d): median %.1f us  (target < 50 us)\n",
              f["dim"].get<int>(), f["median_us"].get<double>());
  std::printf(
      "  db build, %lld recordings: %.2f s wall, %.2f s CPU  (clips+fits %.2f s)  (target < 10 "
      "s)\n",
      kb["recordings"].get<long long>(), kb["seconds"].get<double>(),
      kb["cpu_seconds"].get<double>(), kb["seconds_clips_and_fits"].get<double>());
  std::printf(
      "  KNN k=5, %d examples, exact kd-tree: median %.4f ms, p95 %.4f | brute force %.4f ms "
      "(x%.2f), agreement %.3f  (target < 0.2 ms)\n",
      ke["examples"].get<int>(), ke["time"]["median_ms"].get<double>(),
      ke["time"]["p95_ms"].get<double>(), ke["brute_force"]["median_ms"].get<double>(),
      ke["speedup_vs_brute_force"].get<double>(), ke["recall_vs_brute_force"].get<double>());
  std::printf(
      "  gesture end -> crowd motion, %d examples: median %.4f ms (brute-force pipeline %.4f ms) "
      "(target < 1 ms); %d/%d accepted\n",
      gm["examples"].get<int>(), gm["time"]["median_ms"].get<double>(),
      gm["brute_force_pipeline"]["median_ms"].get<double>(), gm["accepted"].get<int>(),
      static_cast<int>(gm["queries"].get<std::size_t>()));
  std::printf(
      "    + sim::assign_to_groups 5,000 agents: median %.4f ms; CrowdSim::command 5,000 agents: "
      "median %.4f ms; total gesture->command %.4f ms (target < 2 ms)\n",
      gm["assign_to_groups_5000"]["median_ms"].get<double>(),
      gm["crowdsim_command_5000"]["median_ms"].get<double>(),
      gm["total_with_command"]["median_ms"].get<double>());
  std::printf(
      "  KNN k=5, %d generated examples, approximate: median %.4f ms, p95 %.4f, recall@5 %.3f | "
      "brute force %.2f ms (x%.0f); build %.2f s, memory %.0f MB  (target < 1 ms at recall >= "
      "0.95)\n",
      ka["examples"].get<int>(), ka["time"]["median_ms"].get<double>(),
      ka["time"]["p95_ms"].get<double>(), ka["recall_at_5"].get<double>(),
      ka["brute_force"]["median_ms"].get<double>(), ka["speedup_vs_brute_force"].get<double>(),
      ka["build_seconds"].get<double>(), ka["memory_bytes"].get<double>() / 1e6);
  std::printf("    settings: PCA %d, %d trees, %d checks, rerank %d; %d queries\n",
              ka["pca_dims"].get<int>(), ka["trees"].get<int>(), ka["checks"].get<int>(),
              ka["rerank_factor"].get<int>(), ka["queries"].get<int>());
  if (out.contains("knn_approximate_builds")) {
    const auto& b = out["knn_approximate_builds"];
    std::printf("    over %d independent builds: recall@5 %.3f .. %.3f, worst median %.4f ms\n",
                b["builds"].get<int>(), b["recall_at_5_min"].get<double>(),
                b["recall_at_5_max"].get<double>(), b["median_ms_max"].get<double>());
  }
  if (out.contains("knn_approximate_sweep")) {
    std::printf(
        "  sweep (same %d examples, same queries):\n   pca trees checks rerank  median_ms  p95_ms  "
        "recall@5  build_s  memory_MB\n",
        ka["examples"].get<int>());
    for (const auto& r : out["knn_approximate_sweep"])
      std::printf("   %3d %5d %6d %6d  %9.4f %7.3f  %8.3f  %7.1f  %9.0f\n",
                  r["pca_dims"].get<int>(), r["trees"].get<int>(), r["checks"].get<int>(),
                  r["rerank_factor"].get<int>(), r["time"]["median_ms"].get<double>(),
                  r["time"]["p95_ms"].get<double>(), r["recall_at_5"].get<double>(),
                  r["build_seconds"].get<double>(), r["memory_bytes"].get<double>() / 1e6);
  }
}

}  // namespace

// [SECTION] Registration

void register_bench_control(CLI::App& bench) {
  auto o = std::make_shared<Opts>();
  CLI::App* cmd = bench.add_subcommand(
      "control",
      "Gesture features, KNN (exact 10k, approximate 1M, vs brute force), gesture -> crowd "
      "motion, db build (synthetic data)");
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr");
  cmd->add_option("--large", o->large,
                  "Generated examples for the approximate index [1000, 5000000]")
      ->check(cli::Integer(1000, 5000000));
  cmd->add_option("--queries", o->queries, "Query gestures [10, 10000]")
      ->check(cli::Integer(10, 10000));
  cmd->add_option("--build-recordings", o->build_recordings,
                  "Recordings in the benchmark database build [100, 100000]")
      ->check(cli::Integer(100, 100000));
  cmd->add_option(
         "--large-queries", o->large_queries,
         "Queries against the large set, each also brute-forced [10, 10000] (capped by --queries)")
      ->check(cli::Integer(10, 10000));
  cmd->add_flag(
      "--sweep", o->sweep,
      "Also measure a grid of approximate-index settings (PCA dims, trees, checks, rerank) "
      "on the same large set");
  cmd->add_option("--builds", o->builds,
                  "Independent builds of the chosen approximate index (FLANN's trees vary) [1, 10]")
      ->check(cli::Integer(1, 10));
  cmd->add_option("--pca-dims", o->approx.pca_dims, "Approximate index: PCA dimensions [1, dim]")
      ->check(cli::Integer(1, 1024));
  cmd->add_option("--trees", o->approx.trees, "Approximate index: randomised kd-trees [1, 16]")
      ->check(cli::Integer(1, 16));
  cmd->add_option("--checks", o->approx.checks,
                  "Approximate index: leaves checked per query [1, 100000]")
      ->check(cli::Integer(1, 100000));
  cmd->add_option("--rerank", o->approx.rerank_factor,
                  "Approximate index: candidates per neighbour [1, 100]")
      ->check(cli::Integer(1, 100));
  cmd->callback([o] {
    try {
      run(*o);
    } catch (const std::exception& e) {
      std::cerr << "crowdctl bench control: " << e.what() << "\n";
      throw CLI::RuntimeError(1);
    }
  });
}
}  // namespace crowdctl
