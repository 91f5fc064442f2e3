// bench_interaction.cpp - `crowdctl bench interaction`: EMD of ~200-edge frames next to POT's
// ot.emd2 on the same problems in the same run, frame-distance cost on real meshes, and a
// top-k query against 100 synthetic clips of 300 frames (lower bounds, cached meshes, threads).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "commands.h"
#include "mocap/butepage.h"
#include "mocap/emd_pot.h"
#include "mocap/interaction_eval.h"
#include "mocap/retrieval.h"

namespace crowdctl {
namespace mi = mocap::interaction;
namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// A synthetic two-person clip (SYNTHETIC: generated here, not recorded): two 8-joint upper
// bodies facing each other, arms swinging with per-clip frequency/phase/amplitude, a slow
// approach; `kind` picks which hand reaches out.
mi::PairMotion synthetic_pair(int frames, double fps, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const int kind = static_cast<int>(seed % 4);
  const double f = 0.3 + 0.7 * u(rng), ph = 6.28 * u(rng), amp = 0.1 + 0.25 * u(rng);
  const double gap = 0.9 + 0.4 * u(rng), heading = 6.28 * u(rng);
  mi::PairMotion m;
  m.skeleton = mi::butepage_skeleton();
  m.fps = fps;
  m.source = "synthetic";
  auto person = [&](double t, double side, double reach) {
    // side = -1 for A (at -x, facing +x), +1 for B.
    mi::Pose p(8);
    const double x0 = side * gap / 2;
    const double fwd = -side;
    p[0] = {x0, 1.2, 0};
    p[1] = {x0, 1.6, 0};
    p[2] = {x0, 1.45, -0.2 * fwd};
    p[3] = {x0, 1.45, 0.2 * fwd};
    const double s = std::sin(6.28 * f * t + ph);
    p[4] = p[2] + mi::Vec3(fwd * 0.1 * (1 + reach), -0.25 + 0.1 * s, 0);
    p[5] = p[3] + mi::Vec3(fwd * 0.05, -0.27, 0);
    p[6] = p[4] + mi::Vec3(fwd * (0.2 + amp * reach * (1 + s)), 0.05 + 0.2 * reach * s, 0);
    p[7] = p[5] + mi::Vec3(fwd * 0.05, -0.25 + (kind == 3 ? 0.2 * s : 0.0), 0);
    return p;
  };
  for (int i = 0; i < frames; ++i) {
    const double t = i / fps;
    const double reach = 0.5 + 0.5 * std::sin(3.14 * t / (frames / fps));
    mi::Pose a = person(t, -1, kind == 0 || kind == 2 ? reach : 0.2);
    mi::Pose b = person(t + 0.1, +1, kind == 1 || kind == 2 ? reach : 0.2);
    const double c = std::cos(heading), s = std::sin(heading);
    for (mi::Pose* p : {&a, &b})
      for (auto& v : *p) v = mi::Vec3(c * v.x() + s * v.z() + 2, v.y(), -s * v.x() + c * v.z() + 3);
    m.a.push_back(a);
    m.b.push_back(b);
  }
  return m;
}

int run_bench(bool json, int problems, int clips, int frames, int threads) {
  nlohmann::json out;
  // [1] EMD of ~200-edge frames vs POT on the same problems.
  std::vector<mi::EmdProblem> probs;
  for (int k = 0; k < problems; ++k) probs.push_back(mi::random_emd_problem(200, 200, 1000 + k));
  std::vector<double> ours(probs.size()), ours_t(probs.size(), 1e9);
  for (size_t k = 0; k < probs.size(); ++k)
    for (int r = 0; r < 5; ++r) {
      const double t0 = now_s();
      ours[k] = mi::emd(probs[k].a, probs[k].b, probs[k].cost);
      ours_t[k] = std::min(ours_t[k], now_s() - t0);
    }
  double ours_sum = 0, pot_sum = 0, worst = 0;
  for (double t : ours_t) ours_sum += t;
  std::vector<double> ref, ref_t;
  const std::string script = mi::find_emd_pot_script();
  mocap::Status s = mi::run_pot(script, probs, 5, ref, ref_t);
  if (s) {
    for (double t : ref_t) pot_sum += t;
    for (size_t k = 0; k < probs.size(); ++k)
      worst = std::max(worst, std::abs(ours[k] - ref[k]) / std::abs(ref[k]));
  } else {
    std::cerr << "bench interaction: POT reference unavailable: " << s.message() << "\n";
  }
  const double ours_ms = 1e3 * ours_sum / probs.size();
  const double pot_ms = s ? 1e3 * pot_sum / probs.size() : NAN;
  out["emd_200x200"] = {{"problems", problems},
                        {"ours_ms", ours_ms},
                        {"pot_ms", pot_ms},
                        {"ratio_ours_over_pot", ours_ms / pot_ms},
                        {"max_rel_diff", worst}};
  if (!json)
    std::printf(
        "EMD 200x200 (random, %d problems, best of 5): ours %.3f ms, POT ot.emd2 %.3f ms, "
        "ratio ours/POT %.2f, max rel diff %.2e\n",
        problems, ours_ms, pot_ms, ours_ms / pot_ms, worst);

  // [2] Real-data frame distance (mesh sizes as used by the evaluation), if available.
  const std::string root = default_real_data_dir();
  if (!root.empty()) {
    std::vector<mi::ButepageSegment> segs;
    std::vector<std::string> w;
    if (mi::load_butepage_dataset(root + "/interaction/butepage_hh", segs, w)) {
      mi::ClipOptions co;
      mi::ClipDistanceOptions cd;
      const mi::Clip a = mi::segment_clip(segs[0], co), b = mi::segment_clip(segs[8], co);
      const mi::PreparedClip pa = mi::prepare_clip(a, cd.frame), pb = mi::prepare_clip(b, cd.frame);
      double edges = 0;
      for (const auto& sg : pa.sig[0]) edges += sg.size();
      edges /= pa.sig[0].size();
      const int n = static_cast<int>(std::min(pa.sig[0].size(), pb.sig[0].size()));
      const double t0 = now_s();
      int count = 0;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; j += 7, ++count)
          mi::frame_distance(pa.sig[0][i], pb.sig[0][j], cd.frame);
      const double us = 1e6 * (now_s() - t0) / count;
      const double t1 = now_s();
      const double mesh_n = 200;
      for (int i = 0; i < mesh_n; ++i)
        mi::build_frame_mesh(a.motion.a[i % a.motion.frames()], a.motion.b[i % a.motion.frames()],
                             a.motion.skeleton, co.mesh);
      const double mesh_us = 1e6 * (now_s() - t1) / mesh_n;
      out["real_frames"] = {
          {"edges_per_frame", edges}, {"frame_distance_us", us}, {"mesh_us", mesh_us}};
      if (!json)
        std::printf(
            "real frames (Butepage, %d samples/bone): %.1f inter-person edges/frame, "
            "frame EMD %.1f us, mesh (Delaunay) %.1f us\n",
            co.mesh.samples_per_bone, edges, us, mesh_us);
    }
  }

  // [3] Query against `clips` synthetic clips of `frames` frames at 30 Hz.
  mi::ClipOptions co;
  mi::ClipIndex index;
  const double tb = now_s();
  for (int c = 0; c < clips; ++c)
    index.add(mi::make_clip(synthetic_pair(frames, 30.0, 7 + c), "syn" + std::to_string(c),
                            "k" + std::to_string((7 + c) % 4), -1, co, threads));
  const double build_s = now_s() - tb;
  const mi::Clip q =
      mi::make_clip(synthetic_pair(frames, 30.0, 5000), "query", "", -1, co, threads);
  mi::ClipIndex::Query qo;
  qo.k = 5;
  qo.threads = threads;
  // Warm the per-options signature cache (part of index building), then time queries.
  index.query(q, qo);
  mi::ClipIndex::Stats st;
  double best_q = 1e9;
  for (int r = 0; r < 3; ++r) {
    const double t0 = now_s();
    index.query(q, qo, &st);
    best_q = std::min(best_q, now_s() - t0);
  }
  mi::ClipIndex::Query brute = qo;
  brute.use_lower_bounds = false;
  const double t2 = now_s();
  auto hb = index.query(q, brute);
  const double brute_s = now_s() - t2;
  auto hl = index.query(q, qo);
  const bool same = hb.size() == hl.size() && (hb.empty() || hb[0].index == hl[0].index);
  out["query"] = {{"synthetic", true},
                  {"clips", clips},
                  {"frames_per_clip", frames},
                  {"clip_fps", 30},
                  {"processing_fps", co.fps},
                  {"threads", threads},
                  {"index_build_s", build_s},
                  {"query_s", best_q},
                  {"brute_force_s", brute_s},
                  {"evaluated", st.evaluated},
                  {"pruned", st.pruned},
                  {"same_top1_as_brute_force", same},
                  {"goal_s", 2.0}};
  if (!json) {
    std::printf(
        "query (SYNTHETIC clips): %d clips x %d frames @30 Hz, processed at %.0f Hz, %d "
        "threads: %.3f s per top-5 query (goal < 2 s); %d evaluated exactly, %d pruned "
        "by lower bounds; brute force %.3f s; same top-1: %s; index build %.2f s\n",
        clips, frames, co.fps, threads, best_q, st.evaluated, st.pruned, brute_s,
        same ? "yes" : "NO", build_s);
  } else {
    std::cout << out.dump(2) << "\n";
  }
  return 0;
}
}  // namespace

void register_bench_interaction(CLI::App& bench) {
  static bool json = false;
  static int problems = 20, clips = 100, frames = 300, threads = 0;
  CLI::App* c = bench.add_subcommand(
      "interaction", "EMD vs POT (200x200), real frame EMD cost, query vs 100 synthetic clips");
  c->add_flag("--json", json, "print JSON");
  c->add_option("--problems", problems, "random 200x200 EMD problems [1, 1000]")
      ->check(CLI::Range(1, 1000));
  c->add_option("--clips", clips, "synthetic clips in the index [1, 10000]")
      ->check(CLI::Range(1, 10000));
  c->add_option("--frames", frames, "frames per synthetic clip at 30 Hz [2, 100000]")
      ->check(CLI::Range(2, 100000));
  c->add_option("--threads", threads, "worker threads (0 = all cores)")->check(CLI::Range(0, 256));
  c->callback([] {
    const int t = threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
    std::exit(run_bench(json, problems, clips, frames, t));
  });
}

}  // namespace crowdctl
