// bench_sim.cpp - `crowdctl bench sim`: RVO2's "circle" scenario on sim::CrowdSim (ORCA over a
// hashed grid), and DetourCrowd (Recast/Detour, Debian librecast-dev) on the same scenario
// side by side, with per-step timing statistics, the minimum distance between agents over
// the run, peak memory, and each run's position hash checked against the pinned ones.
//
// The scenario (placement, goals, settings, hash, pinned results) is defined once in
// content/circle_scenario.h, shared with the tests.
#include <DetourCrowd.h>
#include <DetourNavMeshBuilder.h>

#include <algorithm>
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

#include "bench.h"
#include "bench_scene.h"
#include "content/circle_scenario.h"
#include "crowd_bench.h"
#include "sim/crowd.h"

namespace crowdctl {
namespace {

// One engine's run of the circle scenario: the figures of both crowd benchmarks (EngineRun)
// and those of this one.
struct RunStats : EngineRun {
  int steps_until_arrived = -1;  // -1: not all arrived within the steps run
  double max_ms = 0, worst_window_ms = 0;
  double cpu_median_ms = 0, cpu_p95_ms = 0, cpu_worst_window_ms = 0;
  double radius = 1.5;
  double vmhwm_mb = 0;
  double rss_delta_mb = 0;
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

// The circle scenario on one engine: steps it until every agent arrived or max_steps, timing
// each step (wall and this thread's CPU); outside the timed region, the closest two agents
// (grid) and arrival. Engine: step(dt), positions(), all_arrived().
template <class Engine>
void run_circle(Engine& engine, int max_steps, double dt, bool progress, RunStats* r) {
  StepTimes times;
  times.reserve(max_steps);
  double min_d = std::numeric_limits<double>::infinity();
  for (int s = 0; s < max_steps; ++s) {
    times.time([&] { engine.step(dt); });
    min_d = std::min(min_d, sim::min_pair_distance(engine.positions(), 4 * r->radius));
    if (progress && (s + 1) % 500 == 0) {
      std::fprintf(
          stderr, "  %s %d agents: step %d, mean %.3f ms\n", r->engine.c_str(), r->agents, s + 1,
          std::accumulate(times.wall_ms.begin(), times.wall_ms.end(), 0.0) / times.wall_ms.size());
    }
    if (engine.all_arrived()) {
      r->steps_until_arrived = s + 1;
      break;
    }
  }
  r->set_times(times);
  const TimeSummary wall = summarize(times.wall_ms), cpu = summarize(times.cpu_ms);
  r->max_ms = wall.max;
  r->worst_window_ms = wall.worst_window;
  r->cpu_median_ms = cpu.median;
  r->cpu_p95_ms = cpu.p95;
  r->cpu_worst_window_ms = cpu.worst_window;
  r->set_min_distance(min_d, r->radius);
  r->vmhwm_mb = proc_status_mb("VmHWM");
}

// content::CircleRun as an engine of run_circle.
struct OursCircle {
  content::CircleRun run;
  void step(double dt) { run.step(dt); }
  const std::vector<sim::Vec2>& positions() const { return run.sim().positions(); }
  bool all_arrived() const { return run.all_arrived(); }
};

RunStats run_ours(int n, int max_steps, double dt, bool progress) {
  RunStats r;
  r.engine = "crowdsim";
  r.agents = n;
  r.dt = dt;
  const double rss0 = proc_status_mb("VmRSS");
  OursCircle ours{content::CircleRun(n)};
  r.radius = ours.run.sim().def().radius;
  run_circle(ours, max_steps, dt, progress, &r);
  r.rss_delta_mb = proc_status_mb("VmRSS") - rss0;
  r.position_hash = content::position_hash(ours.positions());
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

// DetourCrowd on the circle scenario's flat mesh, as an engine of run_circle: each agent
// heads for the antipode of its start and has arrived within one radius of it.
struct DetourCircle {
  DetourRun crowd;
  std::vector<sim::Vec2> goals, pos;
  bool arrived = false;
  void step(double dt) {
    crowd.step(dt);
    arrived = true;
    for (size_t i = 0; i < pos.size(); ++i) {
      pos[i] = crowd.position(static_cast<int>(i));
      arrived = arrived && sim::length_sq(pos[i] - goals[i]) <= 1.5 * 1.5;
    }
  }
  const std::vector<sim::Vec2>& positions() const { return pos; }
  bool all_arrived() const { return arrived; }
};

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
  DetourCircle det;
  // Like RVO2: effectively no acceleration limit, neighbours within 15 m.
  if (std::string e = det.crowd.init(data, size, n, DetourRun::Agent{1.5, 2, 1e6, 15});
      !e.empty()) {
    r.note = e;
    return r;
  }
  int added = 0;
  for (int i = 0; i < n; ++i) {
    const sim::Vec2 start = content::circle_start(n, i);
    const float x = static_cast<float>(start.x), y = static_cast<float>(start.y);
    det.goals.push_back({-x, -y});
    if (det.crowd.add({x, y}, det.goals.back()) >= 0) ++added;
  }
  det.pos.resize(n);
  if (added != n) r.note = "only " + std::to_string(added) + " agents added";
  run_circle(det, max_steps, dt, false, &r);
  if (r.note.empty())
    r.note = "DetourCrowd: sampled velocity-obstacle avoidance (adaptive, type 3), at most " +
             std::to_string(DT_CROWDAGENT_MAX_NEIGHBOURS) +
             " neighbours, cruises at maxSpeed 2 (no preferred speed 1), separation on";
  return r;
}

nlohmann::json to_json(const RunStats& r) {
  nlohmann::json j = to_json(static_cast<const EngineRun&>(r));
  j["max_ms"] = r.max_ms;
  j["worst_window_ms"] = r.worst_window_ms;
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
  j["cpu_median_ms"] = r.cpu_median_ms;
  j["cpu_p95_ms"] = r.cpu_p95_ms;
  j["cpu_worst_window_ms"] = r.cpu_worst_window_ms;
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
  j["radius"] = r.radius;
  j["vmhwm_mb"] = r.vmhwm_mb;
  j["rss_delta_mb"] = r.rss_delta_mb;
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
  cmd->add_option("--route-speed", o->scene.route_speed,
                  "scene mode: CrowdSimDef::route_speed, the fraction of max_speed a routed "
                  "group's frame travels at most, also the command's pace")
      ->capture_default_str()
      ->check(cli::Real(0.05, 1.0));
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
