// bench_scene.cpp - see bench_scene.h. One command sends the crowd to the objective's zones
// (one group per zone); measured: the share of agents in the zones, time until the objective's
// fraction is met against a bound (route length / cruise speed + the pass's throughput time
// from its width), the closest two agents came, agents stuck (moved < 0.5 m in 5 s while
// outside the zones and away from their end target, unless waiting in a queue at a pass that
// their group is flowing through; see Passes), per-step time, and the time route planning adds
// to a 10-group command.
// DetourCrowd runs the same scene, agents, targets and speeds on the same mesh (its own path
// following and avoidance).
//
// Throughput: a pass of width w lets at most J * w people through per second; J = 1.3 / (m s)
// is the maximum specific flow of the SFPE engineering tables (Nelson and Mowrer, "Emergency
// movement", SFPE Handbook of Fire Protection Engineering, 3rd ed., 2002).
#include "bench_scene.h"

#include <DetourAlloc.h>
#include <cairo.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <string>
#include <vector>

#include "content/scenes.h"
#include "crowd_bench.h"
#include "sim/crowd.h"
#include "sim/file_io.h"
#include "sim/nav.h"

namespace crowdctl {
namespace {

using Clock = std::chrono::steady_clock;
using sim::Vec2;
constexpr double kSpecificFlow = 1.3;  // persons / (m s), see the file comment
constexpr double kStuckTime = 5;       // s
constexpr double kStuckMove = 0.5;     // m
constexpr double kRestDist = 3.0;      // m from its end target: at rest, not stuck

content::Scene scaled(const content::Scene& s, double k) {
  content::Scene o = s;
  auto sc = [k](Vec2& p) { p = p * k; };
  sc(o.world_min);
  sc(o.world_max);
  sc(o.spawn_center);
  o.spawn_radius *= k;
  for (auto& ob : o.obstacles)
    for (auto& v : ob.vertices) sc(v);
  for (auto& z : o.zones)
    for (auto& v : z.polygon) sc(v);
  return o;
}

Vec2 zone_centre(const content::Zone& z) {
  Vec2 c{0, 0};
  for (const Vec2& p : z.polygon) c += p;
  return c / static_cast<double>(z.polygon.size());
}
void zone_box(const content::Zone& z, Vec2* lo, Vec2* hi) {
  *lo = *hi = z.polygon[0];
  for (const Vec2& p : z.polygon) {
    *lo = {std::min(lo->x, p.x), std::min(lo->y, p.y)};
    *hi = {std::max(hi->x, p.x), std::max(hi->y, p.y)};
  }
}

// The objective's progress, as the game computes it (game/world.cpp): >= 1 when met.
double objective_progress(const content::Scene& s, const content::Objective& o,
                          const std::vector<Vec2>& pos) {
  const double need = std::max(o.fraction, 1e-6);
  if (o.each_zone) {
    const double per = need / o.zones.size();
    double worst = 1e9;
    for (int z : o.zones) worst = std::min(worst, content::fraction_in_zone(s, z, pos) / per);
    return worst;
  }
  double f = 0;
  for (int z : o.zones) f += content::fraction_in_zone(s, z, pos);
  return f / need;
}
double in_zones(const content::Scene& s, const content::Objective& o,
                const std::vector<Vec2>& pos) {
  double f = 0;
  for (int z : o.zones) f += content::fraction_in_zone(s, z, pos);
  return f;
}

// The command: one group per objective zone, from the crowd's frame to a formation that fits
// the zone (an ellipse inside its box, about 2 agents per m^2).
struct Plan {
  sim::CrowdMotion motion;
  sim::CrowdFrame frame;
  std::vector<Vec2> start_w, end_w;  // group means, world
  std::vector<double> sx, sy;        // end/start scale of each group's formation
};

Plan make_plan(const content::Scene& s, const content::Objective& o, const std::vector<Vec2>& pos,
               double min_spread, double cruise) {
  Plan p;
  const int n = static_cast<int>(pos.size());
  Vec2 c{0, 0};
  for (const Vec2& q : pos) c += q;
  c = c / n;
  double ss = 0;
  for (const Vec2& q : pos) ss += length_sq(q - c);
  p.frame.centroid = c;
  p.frame.spread = std::max(std::sqrt(ss / n), min_spread);
  const int ng = static_cast<int>(o.zones.size());
  Vec2 zmean{0, 0};
  for (int z : o.zones) zmean += zone_centre(s.zones[z]);
  zmean = zmean / ng;
  p.motion.steps = 2;
  p.motion.label = "bench_move";
  double far = 0;
  for (int g = 0; g < ng; ++g) {
    const content::Zone& z = s.zones[o.zones[g]];
    const Vec2 zc = zone_centre(z);
    Vec2 lo, hi;
    zone_box(z, &lo, &hi);
    const double ng_agents = static_cast<double>(n) / ng;
    const double w = hi.x - lo.x, h = hi.y - lo.y;
    const double need = ng_agents / 2.0;  // m^2 at 2 agents per m^2
    const double k = std::min(1.0, std::sqrt(need / (0.25 * M_PI * w * h)));
    const double ax = 0.5 * w * k, ay = 0.5 * h * k;
    // Start: the whole crowd, or (a split) the part of it on the side of this zone.
    Vec2 m0{0, 0};
    double c0 = 0.5;  // local variance of a uniform disc with RMS radius 1
    if (ng > 1) {
      const Vec2 d = zc - zmean;
      const double l = length(d);
      if (l > 1e-9) m0 = d * (0.6 / l);
      c0 = 0.25;
    }
    const double c0w = c0 * p.frame.spread * p.frame.spread;
    sim::MotionGroup grp;
    grp.weight = 1.0 / ng;
    sim::Gaussian2 a, b;
    a.mean = m0;
    a.cov = sim::Mat2{c0, 0, c0};
    b.mean = p.frame.to_local(zc);
    const double ex = ax * ax / 4, ey = ay * ay / 4;  // uniform ellipse, world m^2
    b.cov = sim::Mat2{ex / (p.frame.spread * p.frame.spread), 0,
                      ey / (p.frame.spread * p.frame.spread)};
    grp.steps = {a, b};
    p.motion.groups.push_back(grp);
    p.start_w.push_back(p.frame.to_world(m0));
    p.end_w.push_back(zc);
    p.sx.push_back(std::sqrt(ex / c0w));
    p.sy.push_back(std::sqrt(ey / c0w));
    far = std::max(far, length(zc - p.frame.to_world(m0)));
  }
  p.motion.duration = std::max(1.0, far / cruise);
  return p;
}

// One engine's run of the scene: the figures of both crowd benchmarks (EngineRun) and those of
// this one.
struct Metrics : EngineRun {
  Metrics() { min_distance = std::numeric_limits<double>::infinity(); }
  double sim_time = 0;
  double time_to_objective = -1;  // s; -1 = not met
  double final_in_zones = 0;      // fraction of agents in the objective's zones at the end
  int stuck_agents = 0;           // agents that were stuck for > 5 s at some point (not queued)
  double stuck_max_s = 0;
  // The same without the queue rule (every agent still for > 5 s outside the zones and away
  // from its target counts, waiting in a flowing queue or not).
  int still_agents = 0;
  double still_max_s = 0;
  double process_cpu_mean_ms = -1;  // every thread's CPU time per step (crowdsim only)
  int threads = 1;                  // CrowdSimDef::threads (crowdsim only)
  long replans = 0;
  long swaps = 0;             // pairs of agents that swapped places (crowdsim only)
  std::vector<Vec2> outside;  // final positions of the agents outside the zones
  std::vector<std::array<double, 3>> stuck_at;  // x, y, t where each stuck agent was first seen
};

// The narrowest point of each group's route (its pass), and who has gone through it: an agent
// that stands still before a pass that its group is flowing through is waiting its turn in a
// queue, not stuck. "Flowing": in the last kStuckTime seconds at least half of what the pass
// can carry (kQueueFlowShare * J * w * kStuckTime agents of the group) went through it.
constexpr double kQueueFlowShare = 0.5;
struct Passes {
  struct Pass {
    std::vector<Vec2> route;         // the group's route (empty: not routed, no queue rule)
    std::vector<double> arc;         // arc length at each route point, m
    double s_pass = 0;               // arc length of the narrowest corridor sample, m
    double width = 0;                // its width for bodies, m
    std::vector<double> crossed_at;  // times its agents went through, s (in order)
  };
  std::vector<Pass> pass;     // per group
  std::vector<int> group;     // per agent (-1: none)
  std::vector<char> through;  // per agent: went through its group's pass
  // Arc length of the point of p's group route nearest p.
  static double project(const Pass& q, Vec2 p) {
    double best = std::numeric_limits<double>::infinity(), s = 0;
    for (size_t k = 0; k + 1 < q.route.size(); ++k) {
      const Vec2 a = q.route[k], d = q.route[k + 1] - a;
      const double l2 = sim::length_sq(d);
      const double u = l2 > 0 ? std::clamp(sim::dot(p - a, d) / l2, 0.0, 1.0) : 0;
      const double e = sim::length_sq(a + d * u - p);
      if (e < best) {
        best = e;
        s = q.arc[k] + u * std::sqrt(l2);
      }
    }
    return s;
  }
  void update(const std::vector<Vec2>& pos, double t) {
    if (through.size() != pos.size()) through.assign(pos.size(), 0);
    for (size_t i = 0; i < pos.size() && i < group.size(); ++i) {
      if (through[i] || group[i] < 0) continue;
      Pass& q = pass[group[i]];
      if (q.route.size() < 2 || project(q, pos[i]) <= q.s_pass) continue;
      through[i] = 1;
      q.crossed_at.push_back(t);
    }
  }
  // Agent i waits in a flowing queue at time t.
  bool queued(int i, double t) const {
    if (i >= static_cast<int>(group.size()) || group[i] < 0 || through[i]) return false;
    const Pass& q = pass[group[i]];
    if (q.route.size() < 2 || !(q.width > 0)) return false;
    const auto from = std::lower_bound(q.crossed_at.begin(), q.crossed_at.end(), t - kStuckTime);
    const double flow = static_cast<double>(q.crossed_at.end() - from);
    return flow >= kQueueFlowShare * kSpecificFlow * q.width * kStuckTime;
  }
};

// Per-step bookkeeping shared by both engines.
struct Tracker {
  const content::Scene& scene;
  const content::Objective& obj;
  const SceneBenchOpts& o;
  double radius;
  const std::vector<Vec2>& targets;  // each agent's end target (resting near it is not stuck)
  std::vector<Vec2> anchor;
  std::vector<double> anchor_t;
  std::vector<char> stuck;
  Metrics* m;
  Passes passes;             // copied per engine (the crossings are the engine's own)
  std::vector<char> still_;  // stuck by the rule without the queue exception
  double met_at = -1;
  // Returns true when the run should stop.
  bool update(const std::vector<Vec2>& pos, double t, int step) {
    const int n = static_cast<int>(pos.size());
    if (anchor.empty()) {
      anchor = pos;
      anchor_t.assign(n, t);
      stuck.assign(n, 0);
      still_.assign(n, 0);
    }
    const bool check_zones = step % 6 == 0;
    if (check_zones) passes.update(pos, t);
    for (int i = 0; i < n; ++i) {
      if (length_sq(pos[i] - anchor[i]) > kStuckMove * kStuckMove) {
        anchor[i] = pos[i];
        anchor_t[i] = t;
        continue;
      }
      if (!check_zones) continue;
      const double still_s = t - anchor_t[i];
      if (still_s > kStuckTime) {
        bool home = false;
        for (int z : obj.zones) {
          const std::vector<Vec2> one{pos[i]};
          home = home || content::fraction_in_zone(scene, z, one) > 0;
        }
        home = home || length_sq(pos[i] - targets[i]) < kRestDist * kRestDist;
        if (home) {
          anchor_t[i] = t;  // resting in a zone is not being stuck
          continue;
        }
        still_[i] = 1;
        m->still_max_s = std::max(m->still_max_s, still_s);
        if (passes.queued(i, t)) continue;  // waiting its turn at a flowing pass
        if (!stuck[i]) m->stuck_at.push_back({pos[i].x, pos[i].y, t});
        stuck[i] = 1;
        m->stuck_max_s = std::max(m->stuck_max_s, still_s);
      }
    }
    if (step % 10 == 0)
      m->min_distance = std::min(m->min_distance, sim::min_pair_distance(pos, 4 * radius));
    if (!check_zones) return false;
    const double prog = objective_progress(scene, obj, pos);
    if (prog >= 1 && m->time_to_objective < 0) m->time_to_objective = t;
    if (m->time_to_objective >= 0 && met_at < 0) met_at = t;
    m->final_in_zones = in_zones(scene, obj, pos);
    if (!o.stop_when_done) return false;
    return m->final_in_zones >= 0.99 || (met_at >= 0 && t > met_at + 60);
  }
  void done(const std::vector<Vec2>& pos) {
    std::vector<Vec2> outside;  // agents not in the objective's zones
    for (const Vec2& p : pos) {
      bool in = false;
      for (int z : obj.zones) in = in || content::fraction_in_zone(scene, z, {p}) > 0;
      if (!in) outside.push_back(p);
    }
    m->outside = outside;
    m->stuck_agents = static_cast<int>(std::count(stuck.begin(), stuck.end(), 1));
    m->still_agents = static_cast<int>(std::count(still_.begin(), still_.end(), 1));
    m->set_min_distance(m->min_distance, radius);
  }
};

nlohmann::json to_json(const Metrics& m) {
  nlohmann::json j = to_json(static_cast<const EngineRun&>(m));
  j["sim_time_s"] = m.sim_time;
  j["final_in_zones"] = m.final_in_zones;
  j["time_to_objective_s"] =
      m.time_to_objective >= 0 ? nlohmann::json(m.time_to_objective) : nlohmann::json(nullptr);
  j["stuck_agents_over_5s"] = m.stuck_agents;
  j["longest_stuck_s"] = m.stuck_max_s;
  j["still_agents_over_5s_incl_queued"] = m.still_agents;
  j["longest_still_s_incl_queued"] = m.still_max_s;
  if (m.engine == "crowdsim") {
    j["replans"] = m.replans;
    j["place_swaps"] = m.swaps;
    j["threads"] = m.threads;
    j["process_cpu_mean_ms"] = m.process_cpu_mean_ms;
  }
  nlohmann::json out = nlohmann::json::array();
  for (const Vec2& p : m.outside) out.push_back({p.x, p.y});
  j["outside_final_positions"] = out;
  j["stuck_first_seen_xyt"] = m.stuck_at;
  return j;
}

void print(const Metrics& m, double bound) {
  std::printf(
      "%-11s agents %6d  in zones %5.1f %%  objective %s (bound %.1f s%s)  min_dist %.3f%s  "
      "stuck>5s %d (longest %.1f s; with the queued %d, %.1f s)  step: mean %.3f ms median "
      "%.3f p95 %.3f cpu %.3f  (%d steps, %.1f s)\n",
      m.engine.c_str(), m.agents, 100 * m.final_in_zones,
      m.time_to_objective >= 0
          ? ("at " + std::to_string(m.time_to_objective).substr(0, 6) + " s").c_str()
          : "NOT met",
      bound,
      m.time_to_objective >= 0
          ? (m.time_to_objective <= 1.5 * bound ? ", within 1.5x" : ", OVER 1.5x")
          : "",
      m.min_distance, m.overlap_failure ? " OVERLAP" : "", m.stuck_agents, m.stuck_max_s,
      m.still_agents, m.still_max_s, m.mean_ms, m.median_ms, m.p95_ms, m.cpu_mean_ms, m.steps,
      m.sim_time);
  if (m.process_cpu_mean_ms >= 0)
    std::printf("            %d thread(s): all threads' cpu %.3f ms per step\n", m.threads,
                m.process_cpu_mean_ms);
  if (!m.note.empty()) std::printf("            note: %s\n", m.note.c_str());
}

Metrics run_ours(const content::Scene& s, const content::Objective& obj,
                 const std::shared_ptr<const sim::NavMesh>& nav, const std::vector<Vec2>& spawn,
                 const std::vector<Vec2>& targets, const SceneBenchOpts& o,
                 const sim::CrowdSimDef& def, const Passes& passes, nlohmann::json* cmd_info,
                 std::vector<std::vector<Vec2>>* snaps) {
  Metrics m;
  m.engine = "crowdsim";
  sim::CrowdSim cs(def);
  cs.set_obstacles(s.obstacles);
  if (o.nav) cs.set_navmesh(nav);
  for (const Vec2& p : spawn) cs.add_agent(p);
  m.agents = cs.num_agents();
  if (!o.nav) m.note = "without the navigation mesh (--no-nav): local avoidance only";
  const Plan plan =
      make_plan(s, obj, cs.positions(), def.min_spread, def.route_speed * def.max_speed);
  std::vector<int> all(m.agents);
  std::iota(all.begin(), all.end(), 0);
  const auto c0 = Clock::now();
  const sim::Status st = cs.command(all, plan.motion, sim::CommandParams());
  const double cmd_ms = std::chrono::duration<double, std::milli>(Clock::now() - c0).count();
  if (!st) {
    m.note = "command failed: " + st.message();
    return m;
  }
  nlohmann::json groups = nlohmann::json::array();
  for (const sim::GroupRouteInfo& r : cs.last_routes()) {
    nlohmann::json pts = nlohmann::json::array();
    for (const Vec2& p : r.route.points) pts.push_back({p.x, p.y});
    groups.push_back({{"routed", r.routed},
                      {"route_length_m", r.route.length},
                      {"min_width_m", r.min_width},
                      {"duration_s", r.duration},
                      {"reachable", r.route.reachable},
                      {"end_moved", r.route.end_moved},
                      {"note", r.note},
                      {"points", pts}});
  }
  *cmd_info = {{"command_ms", cmd_ms}, {"groups", groups}};
  Tracker tr{s, obj, o, def.radius, targets, {}, {}, {}, &m, passes, {}};
  StepTimes times;
  double process_cpu = 0;
  const int max_steps = static_cast<int>(std::ceil(o.max_time / o.dt));
  times.reserve(max_steps);
  m.threads = cs.def().threads;
  double play = 0;
  for (const sim::GroupRouteInfo& r : cs.last_routes()) play = std::max(play, r.duration);
  int next_snap = 0;
  for (int k = 0; k < max_steps; ++k) {
    if (snaps && next_snap < 5 && cs.time() >= next_snap * 0.25 * play) {
      snaps->push_back(cs.positions());
      ++next_snap;
    }
    const double pq0 = process_cpu_ms();
    times.time([&] { cs.step(o.dt); });
    process_cpu += process_cpu_ms() - pq0;
    if (!o.quiet && (k + 1) % 3000 == 0)
      std::fprintf(stderr, "  crowdsim: %.0f s simulated, %.1f %% in zones\n", cs.time(),
                   100 * m.final_in_zones);
    if (tr.update(cs.positions(), cs.time(), k)) break;
  }
  tr.done(cs.positions());
  m.sim_time = cs.time();
  m.replans = cs.replans();
  m.swaps = cs.swaps();
  m.set_times(times);
  if (m.steps > 0) m.process_cpu_mean_ms = process_cpu / m.steps;
  return m;
}

Metrics run_detour(const content::Scene& s, const content::Objective& obj, const sim::NavMesh& mesh,
                   const std::vector<Vec2>& spawn, const std::vector<Vec2>& targets,
                   const SceneBenchOpts& o, const sim::CrowdSimDef& def, const Passes& passes) {
  Metrics m;
  m.engine = "detourcrowd";
  const int n = static_cast<int>(spawn.size());
  m.agents = n;
  std::vector<unsigned char> tile = mesh.detour_tile_data();
  unsigned char* data = static_cast<unsigned char*>(dtAlloc(tile.size(), DT_ALLOC_PERM));
  std::copy(tile.begin(), tile.end(), data);
  DetourRun crowd;
  const DetourRun::Agent agent{def.radius, def.max_speed,
                               std::isfinite(def.max_accel) ? def.max_accel : 1e6,
                               def.neighbor_dist};
  if (std::string e = crowd.init(data, static_cast<int>(tile.size()), n, agent); !e.empty()) {
    m.note = e;
    return m;
  }
  int added = 0;
  std::vector<int> idx(n, -1);
  for (int i = 0; i < n; ++i) {
    idx[i] = crowd.add(spawn[i], targets[i]);
    if (idx[i] >= 0) ++added;
  }
  m.note = "DetourCrowd " + std::to_string(added) + " agents: its own corridor following, " +
           "adaptive sampled avoidance (type 3), cruises at maxSpeed " +
           std::to_string(def.max_speed).substr(0, 4) +
           " m/s, the same per-agent end targets as crowdsim";
  Tracker tr{s, obj, o, def.radius, targets, {}, {}, {}, &m, passes, {}};
  StepTimes times;
  std::vector<Vec2> pos(n);
  const int max_steps = static_cast<int>(std::ceil(o.max_time / o.dt));
  double t = 0;
  for (int k = 0; k < max_steps; ++k) {
    times.time([&] { crowd.step(o.dt); });
    t += o.dt;
    for (int i = 0; i < n; ++i)
      if (idx[i] >= 0) pos[i] = crowd.position(idx[i]);
    if (!o.quiet && (k + 1) % 3000 == 0)
      std::fprintf(stderr, "  detourcrowd: %.0f s simulated, %.1f %% in zones\n", t,
                   100 * m.final_in_zones);
    if (tr.update(pos, t, k)) break;
  }
  tr.done(pos);
  m.sim_time = t;
  m.set_times(times);
  return m;
}

// CPU time of a 10-group command with and without the mesh (median of 7, each after one
// step of the crowd, as commands come in play): the difference is what route planning adds.
nlohmann::json time_ten_groups(const content::Scene& s, const content::Objective& obj,
                               const std::shared_ptr<const sim::NavMesh>& nav,
                               const std::vector<Vec2>& spawn, const sim::CrowdSimDef& def) {
  sim::CrowdSim cs(def);
  cs.set_obstacles(s.obstacles);
  for (const Vec2& p : spawn) cs.add_agent(p);
  const Plan base = make_plan(s, obj, cs.positions(), def.min_spread, 1.2);
  sim::CrowdMotion m;
  m.steps = 2;
  m.duration = base.motion.duration;
  const int ng = 10;
  const content::Zone& z = s.zones[obj.zones[0]];
  Vec2 lo, hi;
  zone_box(z, &lo, &hi);
  for (int g = 0; g < ng; ++g) {
    const double a = 2 * M_PI * g / ng;
    sim::MotionGroup grp;
    grp.weight = 1.0 / ng;
    sim::Gaussian2 g0, g1;
    g0.mean = {0.7 * std::cos(a), 0.7 * std::sin(a)};
    g0.cov = sim::Mat2{0.05, 0, 0.05};
    const Vec2 e{lo.x + (hi.x - lo.x) * (0.5 + 0.35 * std::cos(a)),
                 lo.y + (hi.y - lo.y) * (0.5 + 0.35 * std::sin(a))};
    g1.mean = base.frame.to_local(e);
    g1.cov = g0.cov;
    grp.steps = {g0, g1};
    m.groups.push_back(grp);
  }
  std::vector<int> all(cs.num_agents());
  std::iota(all.begin(), all.end(), 0);
  // Medians of 7: the calling thread's CPU time (robust on a shared machine), every thread's
  // CPU time and the wall time (with def.threads > 1 the routes and the blend starts are
  // spread over the threads: the caller's CPU time is then its share).
  struct Med {
    double cpu, all_cpu, wall;
  };
  auto med = [&](bool with_nav) {
    cs.set_navmesh(with_nav ? nav : nullptr);
    std::vector<double> t, pt, wt;
    for (int k = 0; k < 7; ++k) {
      // As in play, the command comes between steps (the step is not timed).
      cs.step(1.0 / 60);
      const double t0 = thread_cpu_ms(), p0 = process_cpu_ms();
      const auto w0 = Clock::now();
      cs.command(all, m, sim::CommandParams());
      t.push_back(thread_cpu_ms() - t0);
      pt.push_back(process_cpu_ms() - p0);
      wt.push_back(std::chrono::duration<double, std::milli>(Clock::now() - w0).count());
    }
    for (auto* v : {&t, &pt, &wt}) std::sort(v->begin(), v->end());
    return Med{t[3], pt[3], wt[3]};
  };
  const Med without_m = med(false), with_m = med(true);
  const double without = without_m.cpu, with = with_m.cpu;
  int routed = 0;
  for (const auto& r : cs.last_routes()) routed += r.routed;
  return {{"groups", ng},
          {"agents", cs.num_agents()},
          {"routed_groups", routed},
          {"command_ms_without_mesh", without},
          {"command_ms_with_mesh", with},
          {"route_planning_ms", with - without},
          {"threads", cs.def().threads},
          {"all_threads_cpu_ms_without_mesh", without_m.all_cpu},
          {"all_threads_cpu_ms_with_mesh", with_m.all_cpu},
          {"route_planning_all_threads_cpu_ms", with_m.all_cpu - without_m.all_cpu},
          {"wall_ms_without_mesh", without_m.wall},
          {"wall_ms_with_mesh", with_m.wall},
          {"route_planning_wall_ms", with_m.wall - without_m.wall},
          {"target_ms", 1.0},
          {"met", with - without < 1.0}};
}

// The mesh (light polygons), the obstacles, each group's route (red) and the crowd at 0, 1/4,
// 1/2, 3/4 and all of the longest group's playing time (dark to light blue).
sim::Status draw_figure(const std::string& path, const content::Scene& s, const sim::NavMesh& nav,
                        const nlohmann::json& cmd, const std::vector<std::vector<Vec2>>& snaps) {
  const double ppm = std::clamp(1400.0 / (s.world_max.x - s.world_min.x), 1.0, 40.0);
  const int w = static_cast<int>((s.world_max.x - s.world_min.x) * ppm);
  const int h = static_cast<int>((s.world_max.y - s.world_min.y) * ppm);
  cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
  cairo_t* cr = cairo_create(surf);
  auto px = [&](Vec2 p) {
    return std::pair<double, double>{(p.x - s.world_min.x) * ppm, (s.world_max.y - p.y) * ppm};
  };
  auto poly = [&](const std::vector<Vec2>& v) {
    cairo_new_path(cr);
    for (const Vec2& p : v) {
      const auto [x, y] = px(p);
      cairo_line_to(cr, x, y);
    }
    cairo_close_path(cr);
  };
  cairo_set_source_rgb(cr, 0.97, 0.97, 0.95);
  cairo_paint(cr);
  for (const auto& z : s.zones) {
    poly(z.polygon);
    cairo_set_source_rgba(cr, 0.2, 0.7, 0.3, 0.25);
    cairo_fill(cr);
  }
  cairo_set_line_width(cr, 0.6);
  for (const auto& p : nav.polygons()) {
    poly(p);
    cairo_set_source_rgba(cr, 0.55, 0.65, 0.85, 0.25);
    cairo_fill_preserve(cr);
    cairo_set_source_rgba(cr, 0.35, 0.45, 0.75, 0.6);
    cairo_stroke(cr);
  }
  for (const auto& o : s.obstacles) {
    poly(o.vertices);
    cairo_set_source_rgb(cr, 0.55, 0.53, 0.50);
    cairo_fill(cr);
  }
  for (size_t k = 0; k < snaps.size(); ++k) {
    const double f = snaps.size() > 1 ? static_cast<double>(k) / (snaps.size() - 1) : 0;
    cairo_set_source_rgba(cr, 0.1 + 0.5 * f, 0.2 + 0.5 * f, 0.6 + 0.3 * f, 0.9);
    for (const Vec2& p : snaps[k]) {
      const auto [x, y] = px(p);
      cairo_new_sub_path(cr);
      cairo_arc(cr, x, y, std::max(1.0, 0.3 * ppm), 0, 2 * M_PI);
    }
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
  cairo_set_line_width(cr, 2.5);
  for (const auto& g : cmd["groups"]) {
    cairo_new_path(cr);
    for (const auto& p : g["points"]) {
      const auto [x, y] = px({p[0].get<double>(), p[1].get<double>()});
      cairo_line_to(cr, x, y);
    }
    cairo_stroke(cr);
  }
  cairo_destroy(cr);
  sim::AtomicFile out;  // complete or absent, never a cut PNG
  sim::Status st = out.open(path);
  if (st) {
    const cairo_status_t w = cairo_surface_write_to_png(surf, out.temp_path().c_str());
    st = w == CAIRO_STATUS_SUCCESS
             ? out.commit()
             : sim::Status::Error(path + ": cannot write PNG (" + cairo_status_to_string(w) +
                                  "; the previous file, if any, is unchanged)");
  }
  cairo_surface_destroy(surf);
  return st;
}

std::string utc_stamp() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y%m%dT%H%M%SZ", &tm);
  return b;
}

}  // namespace

int run_scene_bench(const SceneBenchOpts& o) {
  const content::Scene* base = content::find_scene(o.scene);
  if (!base) {
    std::string names;
    for (const auto& s : content::scenes()) names += " " + s.name;
    std::fprintf(stderr, "bench sim --scene: unknown scene '%s' (known:%s)\n", o.scene.c_str(),
                 names.c_str());
    return 1;
  }
  if (base->objectives.empty() || base->objectives[0].zones.empty()) {
    std::fprintf(stderr, "bench sim --scene: scene '%s' has no objective with zones\n",
                 o.scene.c_str());
    return 1;
  }
  // The outputs are checked before the run (minutes at large sizes), not after it: the
  // directory for the JSON exists or is created, the figure goes to an existing directory and
  // is not one (so not the JSON's directory either).
  if (!o.out_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.out_dir, ec);
    if (ec || !std::filesystem::is_directory(o.out_dir)) {
      std::fprintf(stderr, "bench sim --scene: --out-dir %s: cannot create the directory (%s)\n",
                   o.out_dir.c_str(), ec ? ec.message().c_str() : "not a directory");
      return 1;
    }
  }
  if (!o.figure.empty()) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path parent = fs::path(o.figure).parent_path();
    const char* why = nullptr;
    if (fs::is_directory(o.figure, ec))
      why = "is a directory (expected a PNG file path)";
    else if (!parent.empty() && !fs::is_directory(parent, ec))
      why = "its directory does not exist";
    if (why) {
      std::fprintf(stderr, "bench sim --scene: --figure %s: %s\n", o.figure.c_str(), why);
      return 1;
    }
  }
  const content::Scene s = scaled(*base, o.scale);
  // The scene's far objective: the last one with zones that is not a split of the first.
  const content::Objective& obj = s.objectives[0];
  sim::CrowdSimDef def;
  def.seed = o.seed;
  def.route_speed = o.route_speed;
  auto nav = std::make_shared<sim::NavMesh>();
  sim::NavMeshDef nd;
  nd.agent_radius = def.radius;
  sim::NavBuildReport rep;
  if (sim::Status st = nav->build(s.obstacles, s.world_min, s.world_max, nd, &rep); !st) {
    std::fprintf(stderr, "bench sim --scene %s: %s\n", o.scene.c_str(), st.message().c_str());
    return 1;
  }
  const std::vector<Vec2> spawn = content::spawn_positions(s, o.agents, o.seed);
  if (!o.quiet)
    std::fprintf(stderr, "scene %s x%.2f: mesh %d polygons, %d island(s), %.1f ms; %zu agents\n",
                 s.name.c_str(), o.scale, rep.polygons, rep.islands, rep.build_ms, spawn.size());
  for (const auto& w : rep.warnings) std::fprintf(stderr, "  mesh: %s\n", w.c_str());

  // Each agent's end target under the command (its group's end formation), for DetourCrowd
  // and for telling resting agents from stuck ones. Agents are projected out of obstacles as
  // CrowdSim::add_agent does.
  const double cruise = def.route_speed * def.max_speed;
  // The groups' routes on the mesh and their passes (the queue rule of the stuck count; the
  // same for every engine, with or without --no-nav).
  std::vector<Vec2> start, targets;
  Passes passes;
  {
    sim::CrowdSim cs(def);
    cs.set_obstacles(s.obstacles);
    cs.set_navmesh(nav);
    for (const Vec2& p : spawn) cs.add_agent(p);
    const Plan plan = make_plan(s, obj, cs.positions(), def.min_spread, cruise);
    std::vector<int> all(cs.num_agents());
    std::iota(all.begin(), all.end(), 0);
    cs.command(all, plan.motion, sim::CommandParams());
    start = cs.positions();
    targets.resize(start.size());
    passes.group = cs.agent_groups();
    for (int i = 0; i < cs.num_agents(); ++i) {
      const int g = std::max(0, cs.agent_groups()[i]);
      const Vec2 d = start[i] - plan.start_w[g];
      targets[i] = plan.end_w[g] + Vec2(d.x * plan.sx[g], d.y * plan.sy[g]);
    }
    for (const sim::GroupRouteInfo& r : cs.last_routes()) {
      Passes::Pass q;
      if (r.routed && r.route.points.size() >= 2) {
        q.route = r.route.points;
        q.arc.push_back(0);
        for (size_t k = 1; k < q.route.size(); ++k)
          q.arc.push_back(q.arc.back() + sim::length(q.route[k] - q.route[k - 1]));
        // The narrowest sample, away from the route's ends (the crowd's start and end
        // formations are not a pass).
        const double cap = 20;
        double w_min = std::numeric_limits<double>::infinity();
        for (const sim::CorridorSample& c : nav->corridor(q.route, 0.5, cap)) {
          if (c.s < 2 || c.s > q.arc.back() - 2) continue;
          const double w = c.width(def.radius);
          if (w < w_min) {
            w_min = w;
            q.s_pass = c.s;
          }
        }
        q.width = std::isfinite(w_min) ? w_min : 0;
      }
      passes.pass.push_back(q);
    }
  }
  nlohmann::json cmd;
  std::vector<std::vector<Vec2>> snaps;
  sim::CrowdSimDef ours_def = def;
  ours_def.threads = o.threads;
  Metrics ours = run_ours(s, obj, nav, spawn, targets, o, ours_def, passes, &cmd, &snaps);
  if (!o.figure.empty()) {
    if (sim::Status w = draw_figure(o.figure, s, *nav, cmd, snaps); !w) {
      std::fprintf(stderr, "bench sim --scene: the figure: %s\n", w.message().c_str());
      return 1;
    }
    std::printf("figure: %s\n", o.figure.c_str());
  }
  // Bound: the longest group's route / cruise speed + the narrowest pass's throughput time.
  double bound = 0;
  const int ng = static_cast<int>(obj.zones.size());
  if (cmd.contains("groups")) {
    for (const auto& g : cmd["groups"]) {
      const double len = g["route_length_m"].get<double>();
      const double w = g["min_width_m"].get<double>();
      const double need = obj.fraction * ours.agents / ng;
      const double through = w > 0 && w < 1e9 ? need / (kSpecificFlow * w) : 0;
      bound = std::max(bound, len / cruise + through);
    }
  }
  nlohmann::json side = nullptr;
  Metrics det;
  if (o.detour) {
    if (!o.quiet) std::fprintf(stderr, "detourcrowd on the same mesh...\n");
    det = run_detour(s, obj, *nav, start, targets, o, def, passes);
    side = to_json(det);
  }
  const nlohmann::json ten = time_ten_groups(s, obj, nav, spawn, ours_def);

  print(ours, bound);
  if (o.detour) print(det, bound);
  std::printf(
      "command: %.3f ms wall; 10-group command (cpu): %.3f ms with the mesh, %.3f ms without "
      "(route planning %.3f ms, target < 1 ms, %d groups routed)\n",
      cmd.value("command_ms", 0.0), ten["command_ms_with_mesh"].get<double>(),
      ten["command_ms_without_mesh"].get<double>(), ten["route_planning_ms"].get<double>(),
      ten["routed_groups"].get<int>());
  std::printf(
      "  (%d thread(s): all threads' cpu %.3f ms with the mesh, %.3f without: %.3f ms; wall "
      "%.3f ms with, %.3f without: %.3f ms)\n",
      ten["threads"].get<int>(), ten["all_threads_cpu_ms_with_mesh"].get<double>(),
      ten["all_threads_cpu_ms_without_mesh"].get<double>(),
      ten["route_planning_all_threads_cpu_ms"].get<double>(),
      ten["wall_ms_with_mesh"].get<double>(), ten["wall_ms_without_mesh"].get<double>(),
      ten["route_planning_wall_ms"].get<double>());
  for (const auto& g : cmd["groups"])
    std::printf("  group: routed %s, route %.1f m, narrowest %.2f m, plays %.1f s%s%s\n",
                g["routed"].get<bool>() ? "yes" : "no", g["route_length_m"].get<double>(),
                g["min_width_m"].get<double>(), g["duration_s"].get<double>(),
                g["note"].get<std::string>().empty() ? "" : "; ",
                g["note"].get<std::string>().c_str());

  nlohmann::json j;
  j["scenario"] = "scene";
  j["scene"] = s.name;
  j["scale"] = o.scale;
  j["seed"] = o.seed;
  j["route_speed"] = def.route_speed;
  j["navigation"] = o.nav;
  j["objective"] = obj.text;
  j["dt"] = o.dt;
  j["max_time_s"] = o.max_time;
  j["sim_step_build"] = sim::step_build();
  j["mesh"] = {{"polygons", rep.polygons},
               {"islands", rep.islands},
               {"walkable_area_m2", rep.walkable_area},
               {"cell_size_m", rep.cell_size},
               {"build_ms", rep.build_ms},
               {"warnings", rep.warnings}};
  j["bound_s"] = bound;
  j["stuck_rule"] =
      "moved < 0.5 m in 5 s while outside the zones and > 3 m from the end target, and not "
      "queued: an agent before its group's pass (the narrowest corridor of its route) is "
      "queued while at least 0.5 * 1.3 / (m s) * pass width * 5 s agents of its group went "
      "through the pass in the last 5 s; still_agents_over_5s_incl_queued counts without the "
      "queue exception";
  nlohmann::json pj = nlohmann::json::array();
  for (const Passes::Pass& q : passes.pass) pj.push_back({{"s_m", q.s_pass}, {"width_m", q.width}});
  j["passes"] = pj;
  j["bound_rule"] =
      "longest group route / (route_speed * max_speed) + fraction * agents per group / (1.3 "
      "/ (m s) * narrowest width)";
  j["crowdsim"] = to_json(ours);
  j["crowdsim"]["within_1_5_bound"] =
      ours.time_to_objective >= 0 && ours.time_to_objective <= 1.5 * bound;
  j["command"] = cmd;
  j["detourcrowd"] = side;
  j["ten_group_command"] = ten;
  if (!o.out_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.out_dir, ec);
    char name[160];
    const std::string tag =
        (o.scale != 1 ? "_x" + std::to_string(o.scale).substr(0, 4) : "") + (o.nav ? "" : "_nonav");
    std::snprintf(name, sizeof name, "scene_%s_%d%s_%s.json", s.name.c_str(), ours.agents,
                  tag.c_str(), utc_stamp().c_str());
    const std::string path = o.out_dir + "/" + name;
    if (sim::Status w = sim::write_file_atomic(path, j.dump(2) + "\n"); !w) {
      std::fprintf(stderr, "bench sim --scene: %s\n", w.message().c_str());
      return 1;
    }
    std::printf("wrote %s\n", path.c_str());
  }
  if (o.json) std::cout << j.dump(2) << "\n";
  return ours.note.rfind("command failed", 0) == 0 ? 1 : 0;
}

}  // namespace crowdctl
