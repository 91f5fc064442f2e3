// bench_sim.cpp - `crowdctl bench sim`: RVO2's "circle" scenario on sim::CrowdSim (ORCA over a
// hashed grid), and DetourCrowd (Recast/Detour, Debian librecast-dev) on the same scenario
// side by side, with per-step timing statistics, the minimum distance between agents over
// the run, peak memory, and each run's position hash checked against the pinned ones.
//
// The scenario (placement, goals, settings, hash, pinned results) is defined once in
// content/circle_scenario.h, shared with the tests.
#include <DetourCrowd.h>
#include <DetourNavMesh.h>
#include <DetourNavMeshBuilder.h>
#include <DetourNavMeshQuery.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <string>
#include <vector>

#include "bench_scene.h"
#include "commands.h"
#include "content/circle_scenario.h"
#include "sim/crowd.h"

namespace crowdctl {
namespace {

using Clock = std::chrono::steady_clock;

// CPU time of this thread, ms: robust when the machine is shared (wall time is also reported).
double thread_cpu_ms() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

struct RunStats {
  std::string engine;
  int agents = 0;
  int steps = 0;
  int steps_until_arrived = -1;  // -1: not all arrived within the steps run
  double mean_ms = 0, median_ms = 0, p95_ms = 0, max_ms = 0, worst_window_ms = 0;
  double cpu_mean_ms = 0, cpu_median_ms = 0, cpu_p95_ms = 0, cpu_worst_window_ms = 0;
  double min_distance = 0;
  double radius = 1.5;
  bool overlap_failure = false;
  double vmhwm_mb = 0;
  double rss_delta_mb = 0;
  std::string note;
  // Repeats of the same (deterministic) run: each one's wall / cpu mean; the figures above are
  // those of the repeat with the median wall mean.
  std::vector<double> repeat_mean_ms, repeat_cpu_mean_ms;
  bool repeats_identical = true;  // same steps and final positions in every repeat
  std::uint64_t position_hash = 0;
  // The pinned run with these agents and steps (content::pinned_circles), or nullptr; dt must
  // be content::kCircleDt for the comparison to mean anything.
  const content::PinnedCircle* pinned = nullptr;
  double dt = content::kCircleDt;
};

double proc_status_mb(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  const std::string k = std::string(key) + ":";
  while (std::getline(f, line)) {
    if (line.rfind(k, 0) == 0) return std::stod(line.substr(k.size())) / 1024.0;  // kB
  }
  return 0;
}

void fill_timing(std::vector<double>& ms, RunStats* r);
void fill_cpu(std::vector<double>& cpu, RunStats* r) {
  RunStats t;
  fill_timing(cpu, &t);
  r->cpu_mean_ms = t.mean_ms;
  r->cpu_median_ms = t.median_ms;
  r->cpu_p95_ms = t.p95_ms;
  r->cpu_worst_window_ms = t.worst_window_ms;
}
void fill_timing(std::vector<double>& ms, RunStats* r) {
  r->steps = static_cast<int>(ms.size());
  if (ms.empty()) return;
  r->mean_ms = std::accumulate(ms.begin(), ms.end(), 0.0) / ms.size();
  // Worst 100-step window (mean); whole run if shorter.
  const size_t w = std::min<size_t>(100, ms.size());
  double sum = std::accumulate(ms.begin(), ms.begin() + w, 0.0), worst = sum;
  for (size_t i = w; i < ms.size(); ++i) {
    sum += ms[i] - ms[i - w];
    worst = std::max(worst, sum);
  }
  r->worst_window_ms = worst / w;
  std::vector<double> s = ms;
  std::sort(s.begin(), s.end());
  r->median_ms = s[s.size() / 2];
  r->p95_ms = s[std::min(s.size() - 1, static_cast<size_t>(0.95 * s.size()))];
  r->max_ms = s.back();
}

RunStats run_ours(int n, int max_steps, double dt, bool progress) {
  RunStats r;
  r.engine = "crowdsim";
  r.agents = n;
  r.dt = dt;
  const double rss0 = proc_status_mb("VmRSS");
  content::CircleRun run(n);
  const sim::CrowdSim& sim = run.sim();
  r.radius = sim.def().radius;
  std::vector<double> ms, cpu;
  ms.reserve(max_steps);
  cpu.reserve(max_steps);
  double min_d = std::numeric_limits<double>::infinity();
  for (int s = 0; s < max_steps; ++s) {
    const double c0 = thread_cpu_ms();
    const auto t0 = Clock::now();
    run.step(dt);
    const auto t1 = Clock::now();
    cpu.push_back(thread_cpu_ms() - c0);
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    // Outside the timed region: minimum distance (grid) and arrival.
    min_d = std::min(min_d, sim::min_pair_distance(sim.positions(), 4 * r.radius));
    const bool all = run.all_arrived();
    if (progress && (s + 1) % 500 == 0) {
      std::fprintf(stderr, "  crowdsim %d agents: step %d, mean %.3f ms\n", n, s + 1,
                   std::accumulate(ms.begin(), ms.end(), 0.0) / ms.size());
    }
    if (all) {
      r.steps_until_arrived = s + 1;
      break;
    }
  }
  fill_timing(ms, &r);
  fill_cpu(cpu, &r);
  r.min_distance = min_d;
  r.overlap_failure = min_d < 2 * r.radius - 0.01 * r.radius;  // overlap > 1 % of the radius
  r.vmhwm_mb = proc_status_mb("VmHWM");
  r.rss_delta_mb = proc_status_mb("VmRSS") - rss0;
  r.position_hash = content::position_hash(sim.positions());
  if (dt == content::kCircleDt)
    r.pinned = content::find_pinned_circle(n, r.steps, r.steps_until_arrived >= 0);
  return r;
}

// A single square polygon navmesh covering [-half, half]^2 (Detour y-up: our y -> Detour z).
unsigned char* build_flat_navmesh(float half, int* size) {
  const float cs = std::max(0.05f, 2 * half / 60000.0f);
  const unsigned short q = static_cast<unsigned short>(std::round(2 * half / cs));
  const unsigned short verts[] = {0, 0, 0, 0, 0, q, q, 0, q, q, 0, 0};  // CCW seen from +y
  const int nvp = 6;
  unsigned short polys[2 * nvp];
  std::fill(polys, polys + 2 * nvp, static_cast<unsigned short>(0xffff));
  polys[0] = 0;
  polys[1] = 1;
  polys[2] = 2;
  polys[3] = 3;
  for (int j = 0; j < 4; ++j) polys[nvp + j] = 0x800f;  // border edges
  const unsigned short flags[] = {1};
  const unsigned char areas[] = {0};
  dtNavMeshCreateParams p{};
  p.verts = verts;
  p.vertCount = 4;
  p.polys = polys;
  p.polyFlags = flags;
  p.polyAreas = areas;
  p.polyCount = 1;
  p.nvp = nvp;
  p.bmin[0] = -half;
  p.bmin[1] = -1;
  p.bmin[2] = -half;
  p.bmax[0] = -half + q * cs;
  p.bmax[1] = 1;
  p.bmax[2] = -half + q * cs;
  p.walkableHeight = 2;
  p.walkableRadius = 0;
  p.walkableClimb = 0.5f;
  p.cs = cs;
  p.ch = 0.2f;
  p.buildBvTree = true;
  unsigned char* data = nullptr;
  if (!dtCreateNavMeshData(&p, &data, size)) return nullptr;
  return data;
}

RunStats run_detour(int n, int max_steps, double dt) {
  RunStats r;
  r.engine = "detourcrowd";
  r.agents = n;
  const float circle_r = static_cast<float>(content::circle_radius(n));
  int size = 0;
  unsigned char* data = build_flat_navmesh(circle_r + 50, &size);
  if (!data) {
    r.note = "dtCreateNavMeshData failed";
    return r;
  }
  dtNavMesh* nav = dtAllocNavMesh();
  if (dtStatusFailed(nav->init(data, size, DT_TILE_FREE_DATA))) {
    r.note = "dtNavMesh::init failed";
    dtFreeNavMesh(nav);
    return r;
  }
  dtCrowd* crowd = dtAllocCrowd();
  crowd->init(n, 1.5f, nav);
  dtCrowdAgentParams ap{};
  ap.radius = 1.5f;
  ap.height = 2.0f;
  ap.maxAcceleration = 1e6f;  // effectively none, like RVO2
  ap.maxSpeed = 2.0f;
  ap.collisionQueryRange = 15.0f;
  ap.pathOptimizationRange = 30.0f;
  ap.separationWeight = 2.0f;
  ap.updateFlags = DT_CROWD_ANTICIPATE_TURNS | DT_CROWD_OBSTACLE_AVOIDANCE | DT_CROWD_SEPARATION |
                   DT_CROWD_OPTIMIZE_VIS | DT_CROWD_OPTIMIZE_TOPO;
  ap.obstacleAvoidanceType = 3;  // the demo's "high quality" adaptive sampling
  ap.queryFilterType = 0;
  // The Recast demo's settings for type 3.
  dtObstacleAvoidanceParams oap = *crowd->getObstacleAvoidanceParams(0);
  oap.velBias = 0.5f;
  oap.adaptiveDivs = 7;
  oap.adaptiveRings = 3;
  oap.adaptiveDepth = 3;
  crowd->setObstacleAvoidanceParams(3, &oap);
  const dtNavMeshQuery* navq = crowd->getNavMeshQuery();
  const float ext[3] = {2, 4, 2};
  std::vector<sim::Vec2> goals(n);
  int added = 0;
  for (int i = 0; i < n; ++i) {
    const sim::Vec2 start = content::circle_start(n, i);
    const float pos[3] = {static_cast<float>(start.x), 0, static_cast<float>(start.y)};
    goals[i] = {-pos[0], -pos[2]};
    const int idx = crowd->addAgent(pos, &ap);
    if (idx < 0) continue;
    ++added;
    const float tgt[3] = {-pos[0], 0, -pos[2]};
    dtPolyRef ref = 0;
    float nearest[3];
    navq->findNearestPoly(tgt, ext, crowd->getFilter(0), &ref, nearest);
    crowd->requestMoveTarget(idx, ref, nearest);
  }
  if (added != n) r.note = "only " + std::to_string(added) + " agents added";
  std::vector<double> ms, cpu;
  std::vector<sim::Vec2> pos(n);
  double min_d = std::numeric_limits<double>::infinity();
  for (int s = 0; s < max_steps; ++s) {
    const double c0 = thread_cpu_ms();
    const auto t0 = Clock::now();
    crowd->update(static_cast<float>(dt), nullptr);
    const auto t1 = Clock::now();
    cpu.push_back(thread_cpu_ms() - c0);
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    bool all = true;
    for (int i = 0; i < n; ++i) {
      const dtCrowdAgent* ag = crowd->getAgent(i);
      pos[i] = {ag->npos[0], ag->npos[2]};
      all = all && sim::length_sq(pos[i] - goals[i]) <= 1.5 * 1.5;
    }
    min_d = std::min(min_d, sim::min_pair_distance(pos, 6.0));
    if (all) {
      r.steps_until_arrived = s + 1;
      break;
    }
  }
  fill_timing(ms, &r);
  fill_cpu(cpu, &r);
  r.min_distance = min_d;
  r.overlap_failure = min_d < 2 * r.radius - 0.01 * r.radius;  // overlap > 1 % of the radius
  r.vmhwm_mb = proc_status_mb("VmHWM");
  if (r.note.empty())
    r.note = "DetourCrowd: sampled velocity-obstacle avoidance (adaptive, type 3), at most " +
             std::to_string(DT_CROWDAGENT_MAX_NEIGHBOURS) +
             " neighbours, cruises at maxSpeed 2 (no preferred speed 1), separation on";
  dtFreeCrowd(crowd);
  dtFreeNavMesh(nav);
  return r;
}

nlohmann::json to_json(const RunStats& r) {
  nlohmann::json j = {{"engine", r.engine},
                      {"agents", r.agents},
                      {"steps", r.steps},
                      {"mean_ms", r.mean_ms},
                      {"median_ms", r.median_ms},
                      {"p95_ms", r.p95_ms},
                      {"max_ms", r.max_ms},
                      {"worst_window_ms", r.worst_window_ms},
                      {"cpu_mean_ms", r.cpu_mean_ms},
                      {"cpu_median_ms", r.cpu_median_ms},
                      {"cpu_p95_ms", r.cpu_p95_ms},
                      {"cpu_worst_window_ms", r.cpu_worst_window_ms},
                      {"min_distance", r.min_distance},
                      {"radius", r.radius},
                      {"overlap_failure", r.overlap_failure},
                      {"vmhwm_mb", r.vmhwm_mb},
                      {"rss_delta_mb", r.rss_delta_mb}};
  if (r.engine == "crowdsim") {
    j["position_hash"] = content::hash_hex(r.position_hash);  // FNV-1a over the final positions
    // Whether the run is a pinned one (content::pinned_circles) and has its bits.
    if (r.pinned) {
      j["pinned_hash"] = content::hash_hex(r.pinned->hash);
      j["hash_matches_pinned"] = r.position_hash == r.pinned->hash;
    } else {
      j["pinned_hash"] = nullptr;
    }
  }
  if (!r.repeat_mean_ms.empty()) {
    j["repeats"] = r.repeat_mean_ms.size();
    j["repeat_mean_ms"] = r.repeat_mean_ms;
    j["repeat_cpu_mean_ms"] = r.repeat_cpu_mean_ms;
    j["repeats_identical"] = r.repeats_identical;
  }
  if (r.steps_until_arrived >= 0) {
    j["steps_until_arrived"] = r.steps_until_arrived;
  } else {
    j["steps_until_arrived"] = nullptr;
  }
  if (!r.note.empty()) j["note"] = r.note;
  return j;
}

void print_run(const RunStats& r) {
  std::printf(
      "%-11s agents %6d  steps %5d  arrived %s  wall: mean %.4f ms median %.4f p95 %.4f "
      "worst100 %.4f | cpu: mean %.4f median %.4f p95 %.4f worst100 %.4f | min_dist %.3f "
      "(2r=%.1f)%s  VmHWM %.1f MB\n",
      r.engine.c_str(), r.agents, r.steps,
      r.steps_until_arrived >= 0 ? ("at " + std::to_string(r.steps_until_arrived)).c_str() : "no",
      r.mean_ms, r.median_ms, r.p95_ms, r.worst_window_ms, r.cpu_mean_ms, r.cpu_median_ms,
      r.cpu_p95_ms, r.cpu_worst_window_ms, r.min_distance, 2 * r.radius,
      r.overlap_failure ? " OVERLAP-FAIL" : "", r.vmhwm_mb);
  if (r.engine == "crowdsim") {
    std::printf("            position hash %s (%s)\n", content::hash_hex(r.position_hash).c_str(),
                !r.pinned                           ? "not a pinned run"
                : r.position_hash == r.pinned->hash ? "the pinned one"
                                                    : "DIFFERS from the pinned one");
  }
  if (r.repeat_mean_ms.size() > 1) {
    std::printf("            %zu repeats (identical runs: %s), wall means:",
                r.repeat_mean_ms.size(), r.repeats_identical ? "yes" : "NO");
    for (double m : r.repeat_mean_ms) std::printf(" %.4f", m);
    std::printf(" ms (the median one is shown)\n");
  }
  if (!r.note.empty()) std::printf("            note: %s\n", r.note.c_str());
}

// The same run `repeats` times (the simulation is deterministic, so each repeat does exactly the
// same work; only the machine's speed varies). Reports the repeat with the median wall mean and
// keeps every repeat's means.
RunStats run_ours_repeated(int n, int max_steps, double dt, int repeats, bool progress) {
  std::vector<RunStats> rs;
  for (int k = 0; k < repeats; ++k) {
    if (progress && repeats > 1)
      std::fprintf(stderr, "  crowdsim %d agents: repeat %d of %d\n", n, k + 1, repeats);
    rs.push_back(run_ours(n, max_steps, dt, progress && k == 0));
  }
  std::vector<int> order(rs.size());
  for (size_t k = 0; k < rs.size(); ++k) order[k] = static_cast<int>(k);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return rs[a].mean_ms < rs[b].mean_ms; });
  RunStats r = rs[order[order.size() / 2]];
  r.vmhwm_mb = rs.back().vmhwm_mb;
  for (const RunStats& x : rs) {
    r.repeat_mean_ms.push_back(x.mean_ms);
    r.repeat_cpu_mean_ms.push_back(x.cpu_mean_ms);
    r.repeats_identical = r.repeats_identical && x.steps == rs[0].steps &&
                          x.position_hash == rs[0].position_hash &&
                          x.min_distance == rs[0].min_distance;
  }
  return r;
}

struct Target {
  int agents;
  double ms;
  double rvo2_ms;
  const char* what;
};

}  // namespace

void register_bench_sim(CLI::App& bench) {
  auto* cmd = bench.add_subcommand(
      "sim",
      "RVO2 circle scenario: sim::CrowdSim per-step time, min distance, memory, position hash "
      "(exit status 1 if a pinned run's hash differs: content/circle_scenario.cpp); DetourCrowd "
      "side by side");
  struct Opts {
    std::vector<int> agents{1000, 10000, 100000};
    int max_steps = -1;
    int detour_agents = 500;
    int repeats = 3;
    double dt = 0.25;
    bool json = false;
    bool quiet = false;
    bool no_detour = false;
    bool run_full = false;
    bool no_nav = false;
    SceneBenchOpts scene;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--agents", o->agents, "agent counts to run (default 1000 10000 100000)")
      ->check(cli::Integer(1, 2000000));
  cmd->add_option("--max-steps", o->max_steps,
                  "steps per run (default: until all arrived for <= 2000 agents, capped at "
                  "20000; else 500)")
      ->check(cli::Integer(1, 1000000));
  cmd->add_option("--detour-agents", o->detour_agents,
                  "agents for the DetourCrowd side-by-side run (0 = skip; default 500)")
      ->check(cli::Integer(0, 100000));
  cmd->add_option(
         "--repeats", o->repeats,
         "runs of each count up to 20000 agents; the run with the median mean (the slower "
         "middle one for an even count) is reported, with every run's mean (default 3; larger "
         "counts run once)")
      ->check(cli::Integer(1, 25));
  cmd->add_option("--dt", o->dt, "time step, s (default 0.25 as RVO2)")
      ->check(cli::Real(1e-4, 1.0));
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->add_option("--scene", o->scene.scene,
                  "scene mode: one command to this content scene's objective zones with the "
                  "navigation mesh, DetourCrowd side by side (canyon, forest, two_gates, ...); "
                  "--agents takes one count (default 500)");
  cmd->add_option("--scale", o->scene.scale,
                  "scene mode: scene geometry scaled by this (room for "
                  "big crowds; default 1)")
      ->check(CLI::Range(0.25, 10.0));
  cmd->add_option("--max-time", o->scene.max_time,
                  "scene mode: simulated seconds at most (default 300)")
      ->check(CLI::Range(1.0, 3600.0));
  cmd->add_flag("--no-detour", o->no_detour, "scene mode: skip the DetourCrowd run");
  cmd->add_flag("--no-nav", o->no_nav,
                "scene mode: crowdsim without the navigation mesh (local avoidance only)");
  cmd->add_flag("--run-full", o->run_full, "scene mode: run max-time even after the crowd arrived");
  cmd->add_option("--figure", o->scene.figure,
                  "scene mode: PNG of the mesh, the routes and the crowd at 5 times");
  cmd->add_option("--out-dir", o->scene.out_dir,
                  "scene mode: directory for the run's JSON file (default bench/results; '' = "
                  "none)");
  cmd->add_option("--threads", o->scene.threads,
                  "scene mode: threads of the crowdsim step (CrowdSimDef::threads; 0 = one per "
                  "core; default 1); the same results for every count")
      ->check(cli::Integer(0, 64));
  cmd->add_option("--seed", o->scene.seed,
                  "scene mode: seed of the spawn positions and of the crowdsim run "
                  "(CrowdSimDef::seed; default 1)");
  cmd->add_flag("--quiet", o->quiet, "no progress on stderr");
  cmd->callback([o, cmd]() {
    if (!o->scene.scene.empty()) {
      SceneBenchOpts so = o->scene;
      if (cmd->count("--agents") > 0) {
        if (o->agents.size() != 1)
          throw CLI::ValidationError("--agents", "scene mode takes one count");
        so.agents = o->agents[0];
      }
      so.detour = !o->no_detour;
      so.stop_when_done = !o->run_full;
      so.nav = !o->no_nav;
      if (cmd->count("--dt") > 0) so.dt = o->dt;
      if (!(so.dt <= 0.25)) throw CLI::ValidationError("--dt", "scene mode needs dt <= 0.25 s");
      so.json = o->json;
      so.quiet = o->quiet;
      const int rc = run_scene_bench(so);
      if (rc != 0) throw CLI::RuntimeError(rc);
      return;
    }
    auto steps_for = [&](int n) {
      if (o->max_steps > 0) return o->max_steps;
      return n <= 2000 ? 20000 : 500;
    };
    std::vector<RunStats> runs;
    std::vector<int> ns = o->agents;
    std::sort(ns.begin(), ns.end());  // ascending, so VmHWM after a run is that run's peak
    if (!o->json) std::printf("crowd step build: %s\n", sim::step_build());
    for (int n : ns) {
      if (!o->quiet) std::fprintf(stderr, "crowdsim: %d agents...\n", n);
      const int reps = n <= 20000 ? o->repeats : 1;
      runs.push_back(run_ours_repeated(n, steps_for(n), o->dt, reps, !o->quiet));
      if (!o->json) print_run(runs.back());
    }
    nlohmann::json side = nullptr;
    if (o->detour_agents > 0) {
      const int n = o->detour_agents;
      if (!o->quiet) std::fprintf(stderr, "side by side at %d agents...\n", n);
      const int steps = o->max_steps > 0 ? o->max_steps : 20000;
      RunStats ours = run_ours(n, steps, o->dt, false);
      RunStats det = run_detour(n, steps, o->dt);
      // Each run goes until all its agents arrived; the ratio compares mean per-step times.
      const double ratio = det.mean_ms > 0 ? ours.mean_ms / det.mean_ms : 0;
      const double cpu_ratio = det.cpu_mean_ms > 0 ? ours.cpu_mean_ms / det.cpu_mean_ms : 0;
      if (!o->json) {
        std::printf("\nside by side, %d agents, same scenario:\n", n);
        print_run(ours);
        print_run(det);
        std::printf(
            "per-step time ratio crowdsim / detourcrowd: wall %.3f, cpu %.3f (lower is "
            "better)\n",
            ratio, cpu_ratio);
      }
      side = {{"agents", n},
              {"ours", to_json(ours)},
              {"detourcrowd", to_json(det)},
              {"ratio", ratio},
              {"cpu_ratio", cpu_ratio}};
    }
    const Target targets[] = {{1000, 0.27, 0.54, "mean over the whole run"},
                              {10000, 1.6, 3.3, "mean over the first 500 steps"}};
    nlohmann::json tj = nlohmann::json::array();
    for (const auto& t : targets) {
      for (const auto& r : runs) {
        if (r.agents != t.agents) continue;
        const bool ok = r.mean_ms <= t.ms;
        const bool ok_cpu = r.cpu_mean_ms <= t.ms;
        tj.push_back({{"agents", t.agents},
                      {"target_ms", t.ms},
                      {"rvo2_ms", t.rvo2_ms},
                      {"mean_ms", r.mean_ms},
                      {"cpu_mean_ms", r.cpu_mean_ms},
                      {"steps", r.steps},
                      {"met", ok},
                      {"met_cpu", ok_cpu},
                      {"ratio_to_rvo2", r.mean_ms / t.rvo2_ms},
                      {"cpu_ratio_to_rvo2", r.cpu_mean_ms / t.rvo2_ms},
                      {"repeat_mean_ms", r.repeat_mean_ms},
                      {"measure", "the median of the repeats' means"}});
        if (!o->json)
          std::printf(
              "target %d agents %s (median of %zu runs): wall %.4f ms, cpu %.4f ms (target "
              "<= %.2f, RVO2 %.2f ms) -> wall %s, cpu %s\n",
              t.agents, t.what, r.repeat_mean_ms.size(), r.mean_ms, r.cpu_mean_ms, t.ms, t.rvo2_ms,
              ok ? "met" : "MISSED", ok_cpu ? "met" : "MISSED");
      }
    }
    for (const auto& r : runs) {
      if (r.agents == 100000 && !o->json)
        std::printf("memory 100000 agents: VmHWM %.1f MB (target < 100 MB) -> %s\n", r.vmhwm_mb,
                    r.vmhwm_mb < 100 ? "met" : "MISSED");
    }
    if (o->json) {
      nlohmann::json j;
      j["scenario"] = "rvo2_circle";
      j["sim_step_build"] = sim::step_build();
      j["dt"] = o->dt;
      j["runs"] = nlohmann::json::array();
      for (const auto& r : runs) j["runs"].push_back(to_json(r));
      j["side_by_side"] = side;
      j["targets"] = tj;
      std::cout << j.dump(2) << "\n";
    }
    for (const auto& r : runs) {
      if (r.pinned && r.position_hash != r.pinned->hash) {
        std::fprintf(stderr,
                     "bench sim: %d agents, %d steps: position hash %s, pinned %s: the crowd "
                     "step no longer gives the same bits\n",
                     r.agents, r.steps, content::hash_hex(r.position_hash).c_str(),
                     content::hash_hex(r.pinned->hash).c_str());
        throw CLI::RuntimeError(1);
      }
    }
  });
}

}  // namespace crowdctl
