// bench_interaction.cpp - `crowdctl bench interaction`: EMD of ~200-edge frames next to POT's
// ot.emd2 and LEMON on the same problems in the same run, frame-distance cost on real meshes,
// and a top-k query against 100 clips of 300 frames made from the real recordings (lower
// bounds, cached meshes, threads).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>

#include "bench.h"
#include "mocap/adapt.h"
#include "mocap/butepage.h"
#include "mocap/interaction_eval.h"
#include "mocap/retrieval.h"
#include "mocap/synth_bvh.h"
#include "mocap_lab/emd_pot.h"
#include "sim/parallel.h"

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

// Every recording (both people) of a Butepage-layout directory; empty if none loads.
std::vector<mi::PairMotion> real_recordings(const std::string& dir) {
  std::vector<mi::PairMotion> out;
  for (const char* cls : {"waving", "shaking", "rocket", "parachute"})
    for (int pair = 0; pair < 4; ++pair)
      for (int rec = 0; rec < 2; ++rec) {
        const std::string base = dir + "/" + cls + "/pair_" + std::to_string(pair) + "_rec_" +
                                 std::to_string(rec) + "_user_";
        mi::PairMotion m;
        std::vector<std::string> w;
        if (!mi::load_butepage_recording(base + "1.txt", base + "2.txt", &m, &w)) continue;
        if (m.frames() < 30) continue;  // too short to make windows from (none in butepage_hh)
        m.source = cls;
        out.push_back(std::move(m));
      }
  return out;
}

// A clip of `frames` frames at 30 Hz made from a real recording: time-stretched by a random
// factor in [0.8, 1.25] (linear interpolation), played forward and backward (ping-pong) from a
// random offset until long enough, and moved to a random place and heading (rotation about +Y).
mi::PairMotion window_of(const mi::PairMotion& r, int frames, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const double stretch = 0.8 + 0.45 * u(rng);
  const double len = r.frames() - 1;
  const double offset = u(rng) * len;
  const double heading = 6.283 * u(rng), tx = 4 * u(rng) - 2, tz = 4 * u(rng) - 2;
  const double c = std::cos(heading), s = std::sin(heading);
  mi::PairMotion m;
  m.skeleton = r.skeleton;
  m.fps = 30.0;
  m.source = r.source;
  auto place = [&](const mi::Vec3& v) {
    return mi::Vec3(c * v.x() + s * v.z() + tx, v.y(), -s * v.x() + c * v.z() + tz);
  };
  for (int f = 0; f < frames; ++f) {
    double t = std::fmod(offset + f * (r.fps / 30.0) / stretch, 2 * len);
    if (t > len) t = 2 * len - t;  // ping-pong
    const int i0 = std::min(static_cast<int>(t), r.frames() - 2);
    const double w = t - i0;
    mi::Pose a(r.a[i0].size()), b(r.b[i0].size());
    for (size_t j = 0; j < a.size(); ++j) {
      a[j] = place((1 - w) * r.a[i0][j] + w * r.a[i0 + 1][j]);
      b[j] = place((1 - w) * r.b[i0][j] + w * r.b[i0 + 1][j]);
    }
    m.a.push_back(std::move(a));
    m.b.push_back(std::move(b));
  }
  return m;
}

// EMD timing of one problem set: ours (transport simplex), LEMON, POT; best of 5 each.
nlohmann::json emd_section(bool json, const std::vector<mi::EmdProblem>& probs,
                           const std::string& label) {
  const int problems = static_cast<int>(probs.size());
  double n = 0, m = 0;
  for (const auto& p : probs) n += p.a.size(), m += p.b.size();
  n /= problems;
  m /= problems;
  std::vector<double> ours(probs.size()), ours_t(probs.size(), 1e9), lem(probs.size()),
      lem_t(probs.size(), 1e9);
  double pivots = 0;
  int fallbacks = 0;
  for (size_t k = 0; k < probs.size(); ++k) {
    for (int r = 0; r < 5; ++r) {
      mi::EmdStats st;
      const double t0 = now_s();
      ours[k] = mi::emd_transport(probs[k].a, probs[k].b, probs[k].cost, nullptr, &st);
      ours_t[k] = std::min(ours_t[k], now_s() - t0);
      if (r == 0) pivots += st.pivots, fallbacks += st.fallback;
    }
    for (int r = 0; r < 5; ++r) {
      const double t0 = now_s();
      lem[k] = mi::emd_lemon(probs[k].a, probs[k].b, probs[k].cost);
      lem_t[k] = std::min(lem_t[k], now_s() - t0);
    }
  }
  double ours_sum = 0, lem_sum = 0, pot_sum = 0, worst = 0, worst_lemon = 0;
  for (size_t k = 0; k < probs.size(); ++k) {
    ours_sum += ours_t[k];
    lem_sum += lem_t[k];
    worst_lemon = std::max(worst_lemon, std::abs(ours[k] - lem[k]) / std::abs(lem[k]));
  }
  std::vector<double> ref, ref_t;
  const std::string script = mi::find_emd_pot_script();
  sim::Status s = mi::run_pot(script, probs, 5, &ref, &ref_t);
  if (s) {
    for (double t : ref_t) pot_sum += t;
    for (size_t k = 0; k < probs.size(); ++k)
      worst = std::max(worst, std::abs(ours[k] - ref[k]) / std::abs(ref[k]));
  } else {
    std::cerr << "bench interaction: POT reference unavailable: " << s.message() << "\n";
  }
  const double ours_ms = 1e3 * ours_sum / probs.size();
  const double lem_ms = 1e3 * lem_sum / probs.size();
  const double pot_ms = s ? 1e3 * pot_sum / probs.size() : NAN;
  if (!json)
    std::printf(
        "EMD %s (mean %.0fx%.0f, %d problems, best of 5 each): ours %.4f ms, POT ot.emd2 %.4f "
        "ms, LEMON %.4f ms; ratio ours/POT %.2f, ours/LEMON %.2f; max rel diff vs POT %.1e, vs "
        "LEMON %.1e; %.0f pivots/problem, %d fallbacks\n",
        label.c_str(), n, m, problems, ours_ms, pot_ms, lem_ms, ours_ms / pot_ms, ours_ms / lem_ms,
        worst, worst_lemon, pivots / problems, fallbacks);
  return {{"problems_from", label},
          {"n", n},
          {"m", m},
          {"problems", problems},
          {"ours_ms", ours_ms},
          {"pot_ms", pot_ms},
          {"lemon_ms", lem_ms},
          {"ratio_ours_over_pot", ours_ms / pot_ms},
          {"ratio_ours_over_lemon", ours_ms / lem_ms},
          {"max_rel_diff", worst},
          {"max_rel_diff_lemon", worst_lemon},
          {"pivots_per_problem", pivots / problems},
          {"fallbacks", fallbacks}};
}

// Interaction adaptation (mocap/adapt.h) of a 300-frame pair of 16-joint skeletons: two
// SYNTHETIC boxing takes (mocap/synth_bvh.h) facing each other 1.2 m apart, person A scaled by
// 0.8; best of 3 solves.
nlohmann::json adapt_section(bool json) {
  // One round is about 100 frames at 30 Hz; three rounds (pushed one by one: GCC 12 warns
  // falsely, -Wstringop-overflow, on inserting an initializer list).
  const mocap::SynthKind round[] = {mocap::SynthKind::kJabLeft, mocap::SynthKind::kCrossRight,
                                    mocap::SynthKind::kCombo, mocap::SynthKind::kHook};
  std::vector<mocap::SynthKind> script;
  for (int k = 0; k < 3; ++k)
    for (mocap::SynthKind kind : round) script.push_back(kind);
  mocap::SynthOptions so;
  so.fps = 30;
  mocap::Motion a = mocap::make_synthetic_take(script, so).motion;
  so.seed = 5;
  mocap::Motion b = mocap::make_synthetic_take(script, so).motion;
  mocap::make_facing_pair(&a, &b, 300);
  a.source = "synthetic_a";
  b.source = "synthetic_b";
  mi::BvhPairInput in;
  std::vector<std::string> warnings;
  sim::Status s = mi::bvh_pair_for_adapt(a, b, &in, &warnings);
  if (!s) {
    std::cerr << "bench interaction: adapt: " << s.message() << "\n";
    return {{"error", s.message()}};
  }
  mi::AdaptOptions o;
  o.a.scale = 0.8;
  o.rigid_pairs = mi::bvh_rigid_pairs(in.a.skeleton, in.pair.skeleton, in.joints_a);
  mi::AdaptResult r;
  double best = 1e9, best_cpu = 1e9, iters = 0;
  for (int rep = 0; rep < 3; ++rep) {
    const std::clock_t c0 = std::clock();
    s = mi::adapt_interaction(in.pair, o, &r);
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    if (!s) return {{"error", s.message()}};
    best = std::min(best, r.seconds);
    best_cpu = std::min(best_cpu, cpu);
  }
  for (int it : r.iterations) iters += it;
  iters /= std::max(1, in.pair.frames());
  const int joints = static_cast<int>(in.pair.skeleton.joints.size());
  if (!json)
    std::printf(
        "adapt: %d frames x 2 x %d joints (synthetic boxing takes, person A x0.8): %.3f s "
        "(goal < 1 s; CPU %.3f s), %.3f ms/frame, %.1f Gauss-Newton iterations/frame, %d "
        "Delaunay rebuilds, %zu non-converged frames\n",
        in.pair.frames(), joints, best, best_cpu, 1e3 * best / in.pair.frames(), iters, r.remeshes,
        r.non_converged.size());
  return {{"frames", in.pair.frames()},
          {"joints_per_person", joints},
          {"seconds", best},
          {"cpu_seconds", best_cpu},
          {"ms_per_frame", 1e3 * best / in.pair.frames()},
          {"iterations_per_frame", iters},
          {"remeshes", r.remeshes},
          {"non_converged_frames", r.non_converged.size()},
          {"goal_s", 1.0}};
}

int run_bench(bool json, int problems, int clips, int frames, int threads) {
  nlohmann::json out;
  // [1] EMD of ~200-edge frames vs POT (and LEMON) on the same problems; 40x40 is the size of
  // the real frames' meshes.
  auto random_set = [](int count, int n, int m, unsigned seed) {
    std::vector<mi::EmdProblem> v;
    for (int k = 0; k < count; ++k) v.push_back(mi::random_emd_problem(n, m, seed + k));
    return v;
  };
  out["emd_200x200"] = emd_section(json, random_set(problems, 200, 200, 1000), "200x200 random");
  out["emd_40x40"] = emd_section(json, random_set(problems * 5, 40, 40, 5000), "40x40 random");
  out["adapt"] = adapt_section(json);

  // [2] Real-data frame distance (mesh sizes as used by the evaluation), if available.
  const std::string root = default_real_data_dir();
  if (!root.empty()) {
    std::vector<mi::ButepageSegment> segs;
    std::vector<std::string> w;
    if (mi::load_butepage_dataset(root + "/interaction/butepage_hh", &segs, &w)) {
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
      // The same frame pairs' transport problems, solved by ours, LEMON and POT.
      std::vector<mi::EmdProblem> real;
      for (int i = 0; i < n && static_cast<int>(real.size()) < problems * 5; i += 3)
        for (int j = 0; j < n && static_cast<int>(real.size()) < problems * 5; j += 11) {
          const mi::FrameSignature &x = pa.sig[0][i], &y = pb.sig[0][j];
          mi::EmdProblem p{x.w, y.w, {}};
          for (int u = 0; u < x.size(); ++u)
            for (int v = 0; v < y.size(); ++v)
              p.cost.push_back(mi::edge_ground_distance(x, u, y, v, cd.frame));
          real.push_back(std::move(p));
        }
      out["emd_real_frames"] = emd_section(json, real, "real Butepage frame pairs");
      out["real_frames"] = {
          {"edges_per_frame", edges}, {"frame_distance_us", us}, {"mesh_us", mesh_us}};
      if (!json)
        std::printf(
            "real frames (Butepage, %d samples/bone): %.1f inter-person edges/frame, "
            "frame EMD %.1f us, mesh (Delaunay) %.1f us\n",
            co.mesh.samples_per_bone, edges, us, mesh_us);
    }
  }

  // [3] Query against `clips` clips of `frames` frames at 30 Hz.
  std::vector<mi::PairMotion> recs;
  if (!root.empty()) recs = real_recordings(root + "/interaction/butepage_hh");
  const bool from_real = !recs.empty();
  mi::ClipOptions co;
  mi::ClipIndex index;
  std::mt19937 rng(42);
  auto make = [&](int c) {
    return from_real ? window_of(recs[c % recs.size()], frames, rng)
                     : synthetic_pair(frames, 30.0, 7 + c);
  };
  const double tb = now_s();
  for (int c = 0; c < clips; ++c) {
    const size_t r = c % std::max<size_t>(recs.size(), 1);
    index.add(mi::make_clip(make(c), "clip" + std::to_string(c),
                            from_real ? recs[r].source : "k" + std::to_string((7 + c) % 4), -1, co,
                            threads));
  }
  const double build_s = now_s() - tb;
  // The query: another window (own time stretch, offset, placement) of recording 5.
  const double tqm = now_s();
  const mi::PairMotion qm = from_real ? window_of(recs[5 % recs.size()], frames, rng)
                                      : synthetic_pair(frames, 30.0, 5000);
  const mi::Clip q = mi::make_clip(qm, "query", "", -1, co, threads);
  const double query_mesh_s = now_s() - tqm;
  mi::ClipIndex::Query qo;
  qo.k = 5;
  qo.threads = threads;
  // Warm the per-options signature cache (part of index building), then time queries.
  const double tw = now_s();
  index.query(q, qo);
  const double warm_s = now_s() - tw;
  mi::ClipIndex::Stats st, sb;
  double best_q = 1e9;
  std::vector<mi::ClipIndex::Hit> hl;
  for (int r = 0; r < 3; ++r) {
    mi::ClipIndex::Stats s1;
    const double t0 = now_s();
    hl = index.query(q, qo, &s1);
    const double t = now_s() - t0;
    if (t < best_q) best_q = t, st = s1;
  }
  mi::ClipIndex::Query brute = qo;
  brute.use_lower_bounds = false;
  const double t2 = now_s();
  const auto hb = index.query(q, brute, &sb);
  const double brute_s = now_s() - t2;
  bool same = hb.size() == hl.size();
  for (size_t i = 0; same && i < hb.size(); ++i)
    same = hb[i].index == hl[i].index && hb[i].distance == hl[i].distance;
  const std::string what = from_real
                               ? "windows of the " + std::to_string(recs.size()) +
                                     " real Butepage recordings (time-stretched 0.8-1.25x, "
                                     "ping-pong looped to length, random offset and placement)"
                               : "SYNTHETIC generated pairs (no real data found)";
  out["query"] = {{"clips_from", what},
                  {"synthetic", !from_real},
                  {"clips", clips},
                  {"frames_per_clip", frames},
                  {"clip_fps", 30},
                  {"processing_fps", co.fps},
                  {"threads", threads},
                  {"index_build_s", build_s},
                  {"first_query_with_signature_cache_s", warm_s},
                  {"query_mesh_s", query_mesh_s},
                  {"query_s", best_q},
                  {"total_s", query_mesh_s + best_q},
                  {"prepare_s", st.prepare_s},
                  {"lower_bound_s", st.lower_bound_s},
                  {"exact_s", st.exact_s},
                  {"evaluated", st.evaluated},
                  {"pruned", st.pruned},
                  {"frame_emds", st.frame_emds},
                  {"frame_cost_matrices", st.frame_cost_matrices},
                  {"frame_emds_unpruned", st.frame_emds_unpruned},
                  {"brute_force_s", brute_s},
                  {"same_results_as_brute_force", same},
                  {"goal_s", 2.0}};
  if (!json) {
    std::printf(
        "query: %d clips x %d frames @30 Hz (%s), processed at %.0f Hz, %d threads, top-5:\n"
        "  total %.3f s (goal < 2 s) = query meshes %.3f s + search %.3f s [signatures %.3f s, "
        "lower bounds %.3f s, exact DTW+EMD %.3f s]\n"
        "  %d clips: %d pruned whole (clip lower bound or abandoned DTW); frame EMDs solved "
        "%lld of %lld without pruning (%.1f%% pruned; %lld cost matrices, the relaxed bound "
        "rejected %lld of them)\n"
        "  brute force (no pruning) %.3f s; same top-5 (ids and distances) as brute force: %s; "
        "index build (meshes) %.2f s, first query (builds the signature cache) %.2f s\n",
        clips, frames, what.c_str(), co.fps, threads, query_mesh_s + best_q, query_mesh_s, best_q,
        st.prepare_s, st.lower_bound_s, st.exact_s, st.candidates, st.pruned,
        static_cast<long long>(st.frame_emds), static_cast<long long>(st.frame_emds_unpruned),
        100.0 * (1.0 -
                 static_cast<double>(st.frame_emds) / std::max<int64_t>(st.frame_emds_unpruned, 1)),
        static_cast<long long>(st.frame_cost_matrices),
        static_cast<long long>(st.frame_cost_matrices - st.frame_emds), brute_s,
        same ? "yes" : "NO", build_s, warm_s);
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
      "interaction",
      "EMD vs POT/LEMON (200x200, 40x40), real frame EMD cost, query vs 100 clips of 300 frames");
  c->add_flag("--json", json, "print JSON");
  c->add_option("--problems", problems, "random 200x200 EMD problems [1, 1000]")
      ->check(cli::Integer(1, 1000));
  c->add_option("--clips", clips, "clips in the index (windows of real recordings) [1, 10000]")
      ->check(cli::Integer(1, 10000));
  c->add_option("--frames", frames, "frames per clip at 30 Hz [2, 100000]")
      ->check(cli::Integer(2, 100000));
  c->add_option("--threads", threads, "worker threads (0 = all cores)")
      ->check(cli::Integer(0, 256));
  c->callback([] {
    const int t = threads > 0 ? threads : static_cast<int>(sim::hardware_threads());
    std::exit(run_bench(json, problems, clips, frames, t));
  });
}

}  // namespace crowdctl
