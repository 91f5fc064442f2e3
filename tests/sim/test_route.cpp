// test_route.cpp - behaviour of CrowdSim with a navigation mesh: commanded groups follow
// routes round walls and through gaps, the formation fits the gap and keeps its order, bad
// destinations are reported, and a free straight way plays exactly as without a mesh.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <memory>
#include <numeric>
#include <vector>

#include "../../sim/src/route.h"  // white-box: the group route's squeeze and stretch
#include "content/scenes.h"
#include "sim/crowd.h"
#include "sim/nav.h"
#include "sim_test_util.h"

using sim::CommandParams;
using sim::CrowdMotion;
using sim::CrowdSim;
using sim::NavMesh;
using sim::Obstacle;
using sim::Vec2;

using sim_test::add_block;
using sim_test::rect;
using sim_test::wall_with_gap;

namespace {

// A one-group move of the agents' frame to `dest` (world), formation unchanged.
CrowdMotion move_to(const CrowdSim& sim, Vec2 dest, double duration) {
  Vec2 c{0, 0};
  for (const Vec2& p : sim.positions()) c += p;
  c = c / static_cast<double>(sim.num_agents());
  double ss = 0;
  for (const Vec2& p : sim.positions()) ss += length_sq(p - c);
  const double spread = std::max(std::sqrt(ss / sim.num_agents()), sim.def().min_spread);
  CrowdMotion m;
  m.steps = 2;
  m.duration = duration;
  m.label = "move";
  sim::MotionGroup g;
  g.weight = 1;
  g.steps = {sim::Gaussian2{{0, 0}, {0.5, 0, 0.5}},
             sim::Gaussian2{(dest - c) / spread, {0.5, 0, 0.5}}};
  m.groups.push_back(g);
  return m;
}

// move_to ending as a uniform ellipse with semi-axes ax (x) and ay (y), m: the covariances
// in the frame's units (move_to's spread).
CrowdMotion move_to_ellipse(const CrowdSim& sim, Vec2 dest, double duration, double ax, double ay) {
  CrowdMotion m = move_to(sim, dest, duration);
  const int n = sim.num_agents();
  Vec2 c{0, 0};
  for (const Vec2& p : sim.positions()) c += p;
  c = c / static_cast<double>(n);
  double ss = 0;
  for (const Vec2& p : sim.positions()) ss += length_sq(p - c);
  const double s2 = std::max(ss / n, sim.def().min_spread * sim.def().min_spread);
  m.groups[0].steps[1].cov = {ax * ax / 4 / s2, 0, ay * ay / 4 / s2};
  return m;
}

std::shared_ptr<NavMesh> mesh(const std::vector<Obstacle>& obs, Vec2 lo, Vec2 hi) {
  auto nav = std::make_shared<NavMesh>();
  REQUIRE(nav->build(obs, lo, hi));
  return nav;
}

std::vector<int> all_agents(const CrowdSim& sim) {
  std::vector<int> a(sim.num_agents());
  std::iota(a.begin(), a.end(), 0);
  return a;
}

// `sim` among `obs`, with a navigation mesh over the 40 x 20 world, and a `side` x `side`
// block of agents 0.8 m apart centred at `c`.
void block_among(CrowdSim& sim, const std::vector<Obstacle>& obs, int side, Vec2 c) {
  sim.set_obstacles(obs);
  sim.set_navmesh(mesh(obs, {-20, -10}, {20, 10}));
  add_block(sim, side, 0.8, c);
}

// Steps `sim` for `seconds` of simulated time at 60 Hz.
void run_for(CrowdSim& sim, int seconds) {
  for (int k = 0; k < 60 * seconds; ++k) sim.step(1.0 / 60);
}

// Spearman rank correlation of the agents' y (across an eastward way) at `start` and now;
// ties at the start broken by x.
double across_rank_correlation(const std::vector<Vec2>& start, const CrowdSim& sim) {
  auto ranks = [](const std::vector<double>& v) {
    std::vector<int> idx(v.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](int a, int b) { return v[a] < v[b]; });
    std::vector<double> r(v.size());
    for (size_t k = 0; k < idx.size(); ++k) r[idx[k]] = static_cast<double>(k);
    return r;
  };
  std::vector<double> y0, y1;
  for (int i = 0; i < sim.num_agents(); ++i) {
    y0.push_back(start[i].y + 1e-6 * start[i].x);
    y1.push_back(sim.positions()[i].y);
  }
  const std::vector<double> r0 = ranks(y0), r1 = ranks(y1);
  double d2 = 0;
  for (size_t k = 0; k < r0.size(); ++k) d2 += (r0[k] - r1[k]) * (r0[k] - r1[k]);
  const double n = static_cast<double>(r0.size());
  return 1 - 6 * d2 / (n * (n * n - 1));
}

int count_past_wall(const CrowdSim& sim) {
  int n = 0;
  for (const Vec2& p : sim.positions()) n += p.x > 1.5;
  return n;
}

}  // namespace

TEST_CASE("route: with a mesh, a block commanded across a wall goes round through its gap") {
  // The gap is 16 m off the straight way: sliding along the wall does not find it.
  const std::vector<Obstacle> obs = {rect(-1, -15, 1, -11.5), rect(-1, -8.5, 1, 15)};
  auto run = [&](bool with_mesh) {
    CrowdSim sim;
    sim.set_obstacles(obs);
    if (with_mesh) sim.set_navmesh(mesh(obs, {-20, -15}, {20, 15}));
    add_block(sim, 6, 0.8, {-10, 6});
    REQUIRE(sim.command(all_agents(sim), move_to(sim, {10, 6}, 10), CommandParams()));
    run_for(sim, 60);
    return count_past_wall(sim);
  };
  CHECK(run(true) >= 34);  // of 36
  CHECK(run(false) < 6);
}

TEST_CASE("route: the latest command reports its route, longer than the straight way") {
  const auto obs = wall_with_gap(3);
  CrowdSim sim;
  block_among(sim, obs, 6, {-10, 5});
  REQUIRE(sim.command(all_agents(sim), move_to(sim, {10, 5}, 10), CommandParams()));
  REQUIRE(sim.last_routes().size() == 1);
  const sim::GroupRouteInfo& r = sim.last_routes()[0];
  CHECK(r.routed);
  CHECK(r.route.reachable);
  CHECK(r.route.length > 20.5);
  CHECK(r.min_width == Approx(3.0).margin(0.4));
  CHECK(r.duration >= r.route.length / (sim.def().route_speed * sim.def().max_speed) - 1e-9);
}

TEST_CASE("route: no agent's target ever lies inside the wall while the block squeezes through") {
  const auto obs = wall_with_gap(3);
  CrowdSim sim;
  block_among(sim, obs, 6, {-10, 5});
  REQUIRE(sim.command(all_agents(sim), move_to(sim, {10, 5}, 10), CommandParams()));
  int inside = 0, in_gap = 0;
  for (int k = 0; k < 60 * 40; ++k) {
    sim.step(1.0 / 60);
    for (const Vec2& t : sim.targets()) {
      for (const Obstacle& o : obs) inside += sim::point_in_obstacle(o, t);
      in_gap += std::fabs(t.x) < 1;
    }
  }
  CHECK(in_gap > 0);  // targets did pass through the gap
  CHECK(inside == 0);
}

TEST_CASE("route: agents keep their order across the formation through the gap") {
  const auto obs = wall_with_gap(4);
  CrowdSim sim;
  block_among(sim, obs, 6, {-10, 5});
  const std::vector<Vec2> start = sim.positions();
  REQUIRE(sim.command(all_agents(sim), move_to(sim, {10, 5}, 10), CommandParams()));
  run_for(sim, 50);
  // The across order before and after.
  const double rho = across_rank_correlation(start, sim);
  CHECK(rho > 0.8);
}

TEST_CASE("route: a destination inside an obstacle goes next to it, and the route says so") {
  const std::vector<Obstacle> obs = {rect(5, -3, 9, 3)};
  CrowdSim sim;
  block_among(sim, obs, 4, {-10, 0});
  REQUIRE(sim.command(all_agents(sim), move_to(sim, {7, 0}, 10), CommandParams()));
  const sim::GroupRouteInfo& r = sim.last_routes()[0];
  CHECK(r.route.end_moved);
  CHECK(r.note.find("not walkable") != std::string::npos);
  run_for(sim, 30);
  for (const Vec2& p : sim.positions()) {
    CHECK(is_finite(p));
    CHECK_FALSE(sim::point_in_obstacle(obs[0], p));
  }
  Vec2 c{0, 0};
  for (const Vec2& p : sim.positions()) c += p;
  c = c / 16.0;
  CHECK(c.x > 0);  // went there (west face of the box at x = 5)
  CHECK(c.x < 5);
}

TEST_CASE("route: a destination on another island is reported and the crowd waits at the wall") {
  const std::vector<Obstacle> obs = {rect(-1, -10, 1, 10)};
  CrowdSim sim;
  block_among(sim, obs, 4, {-10, 0});
  REQUIRE(sim.command(all_agents(sim), move_to(sim, {10, 0}, 10), CommandParams()));
  const sim::GroupRouteInfo& r = sim.last_routes()[0];
  CHECK_FALSE(r.route.reachable);
  CHECK(r.note.find("cannot reach") != std::string::npos);
  run_for(sim, 30);
  for (const Vec2& p : sim.positions()) {
    CHECK(is_finite(p));
    CHECK(p.x < -1);
  }
}

TEST_CASE("route: a free straight way plays exactly as without a mesh") {
  auto run = [](bool with_mesh) {
    CrowdSim sim;
    const std::vector<Obstacle> obs = {rect(0, 8, 2, 9)};  // out of the way
    sim.set_obstacles(obs);
    if (with_mesh) sim.set_navmesh(mesh(obs, {-20, -10}, {20, 10}));
    add_block(sim, 4, 0.8, {-10, 0});
    REQUIRE(sim.command(all_agents(sim), move_to(sim, {10, 0}, 10), CommandParams()));
    if (with_mesh) CHECK_FALSE(sim.last_routes()[0].routed);
    run_for(sim, 12);
    return sim.positions();
  };
  CHECK(run(true) == run(false));
}

TEST_CASE("route: an agent stuck in a pocket facing its target re-plans and gets out") {
  // A 4 x 4 block, plus one agent of the same command inside a pocket that opens away from
  // the way (west): walking at its target it only presses on the pocket's back wall.
  std::vector<Obstacle> obs = wall_with_gap(3);
  obs.push_back(rect(-12, 6, -8, 6.5));  // pocket top
  obs.push_back(rect(-12, 2.5, -8, 3));  // pocket bottom
  obs.push_back(rect(-8.5, 3, -8, 6));   // pocket back wall (east)
  sim::CrowdSimDef def;
  def.stuck_time = 1.0;
  CrowdSim sim(def);
  block_among(sim, obs, 4, {-10, -3});
  const int trapped = sim.add_agent({-9.2, 4.5});
  REQUIRE(sim.command(all_agents(sim), move_to(sim, {10, -2}, 10), CommandParams()));
  REQUIRE(sim.last_routes()[0].routed);
  run_for(sim, 60);
  CHECK(sim.replans() > 0);
  CHECK(sim.positions()[trapped].x > 1.5);  // out of the pocket, through the gap
}

TEST_CASE("route: a routed crowd of 500 in the U of u_wall all leave the U") {
  // The scene's crowd inside the U (open west, closed east), one move to an ellipse filling
  // the goal east of the closed end (as bench sim --scene u_wall does): the group's route leads
  // out west and round an arm (about 57 m). Agents pressed against the inner face of the
  // closed end, sliding along it, must count as making no progress, re-plan, and keep their
  // own way out until the straight way to their target is open, not fall back to the wall.
  const content::Scene* scene = content::find_scene("u_wall");
  REQUIRE(scene != nullptr);
  const std::vector<Obstacle>& obs = scene->obstacles;
  sim::CrowdSimDef def;
  CrowdSim sim(def);
  sim.set_obstacles(obs);
  sim.set_navmesh(mesh(obs, scene->world_min, scene->world_max));
  for (const Vec2& p : content::spawn_positions(*scene, 500, 1)) sim.add_agent(p);
  // The end formation: a uniform ellipse of 250 m^2 (2 agents per m^2) in the 18 x 22 m goal.
  const CrowdMotion m = move_to_ellipse(sim, {25, 0}, 40, 8.07, 9.87);
  REQUIRE(sim.command(all_agents(sim), m, CommandParams()));
  REQUIRE(sim.last_routes()[0].routed);
  // The route plays in about 48 s; 150 s is ample for the last of them.
  run_for(sim, 150);
  int in_u = 0, in_goal = 0;
  for (const Vec2& p : sim.positions()) {
    in_u += p.x > -12 && p.x < 6 && std::fabs(p.y) < 10;
    in_goal += p.x > 16 && p.x < 34 && std::fabs(p.y) < 11;
  }
  INFO(in_u << " agents in the U, " << in_goal << " in the goal");
  CHECK(in_u == 0);
  CHECK(in_goal >= 490);
}

TEST_CASE(
    "route: a command between steps starts its blend from the targets the last sub-step placed, "
    "the same bits as placing them anew") {
  // Both runs command the same block twice; in the second the current targets at the second
  // command are placed anew (an agent added just before it drops the ones placed ahead), in
  // the first they are the last sub-step's. A far agent standing still is in both.
  const std::vector<Obstacle> obs = wall_with_gap(3);
  const auto nav = mesh(obs, {-20, -10}, {20, 10});
  CrowdSim ref;
  add_block(ref, 5, 0.8, {-10, 0});
  const CrowdMotion m1 = move_to(ref, {10, 0}, 10), m2 = move_to(ref, {8, 5}, 8);
  auto run = [&](bool far_agent_first) {
    CrowdSim sim;
    sim.set_obstacles(obs);
    sim.set_navmesh(nav);
    const std::vector<int> block = add_block(sim, 5, 0.8, {-10, 0});
    if (far_agent_first) sim.add_agent({-19, 9});
    REQUIRE(sim.command(block, m1, CommandParams()));
    for (int k = 0; k < 240; ++k) sim.step(1.0 / 60);
    if (!far_agent_first) sim.add_agent({-19, 9});
    REQUIRE(sim.command(block, m2, CommandParams()));
    REQUIRE(sim.last_routes()[0].routed);
    for (int k = 0; k < 300; ++k) sim.step(1.0 / 60);
    return sim.positions();
  };
  const std::vector<Vec2> a = run(true), b = run(false);
  REQUIRE(a.size() == b.size());
  int differ = 0;
  for (size_t i = 0; i < a.size(); ++i) differ += std::memcmp(&a[i], &b[i], sizeof(Vec2)) != 0;
  CHECK(differ == 0);
}

namespace {
// A grove: four columns of posts (8-gons of radius 0.6 to 0.9), 6 m apart along x and 5 m
// across, every other column shifted by 2.5 m; open ground on both sides of it.
std::vector<Obstacle> grove() {
  std::vector<Obstacle> obs;
  for (int cx = 0; cx < 4; ++cx)
    for (int cy = -3; cy <= 3; ++cy) {
      const Vec2 c{-6.0 + 6 * cx, 5.0 * cy + (cx % 2) * 2.5};
      const double r = 0.6 + 0.1 * ((cx + cy + 3) % 4);
      Obstacle o;
      for (int k = 0; k < 8; ++k)
        o.vertices.push_back(c + Vec2(std::cos(k * 0.785398), std::sin(k * 0.785398)) * r);
      obs.push_back(o);
    }
  return obs;
}
}  // namespace

TEST_CASE(
    "route: a block spreads round posts in lanes: no agent in a post, order kept, "
    "sooner than filing between them") {
  const std::vector<Obstacle> obs = grove();
  struct Run {
    double min_width = 0, t80 = 1e9;
    int target_in_post = 0, body_in_post = 0, past = 0;
    double rho = 0;
  };
  auto run = [&](double post_size) {
    sim::NavMeshDef nd;
    nd.post_size = post_size;
    auto nav = std::make_shared<NavMesh>();
    REQUIRE(nav->build(obs, {-30, -20}, {30, 20}, nd));
    CHECK(nav->posts().size() == (post_size > 0 ? obs.size() : 0u));
    CrowdSim sim;
    sim.set_obstacles(obs);
    sim.set_navmesh(nav);
    add_block(sim, 10, 0.8, {-18, 0});
    const std::vector<Vec2> start = sim.positions();
    REQUIRE(sim.command(all_agents(sim), move_to(sim, {20, 0}, 10), CommandParams()));
    REQUIRE(sim.last_routes().size() == 1);
    Run out;
    out.min_width = sim.last_routes()[0].min_width;
    for (int k = 0; k < 60 * 60; ++k) {
      sim.step(1.0 / 60);
      for (int i = 0; i < sim.num_agents(); ++i)
        for (const Obstacle& o : obs) {
          out.target_in_post += sim::point_in_obstacle(o, sim.targets()[i]);
          out.body_in_post += sim::point_in_obstacle(o, sim.positions()[i]);
        }
      int past = 0;
      for (const Vec2& p : sim.positions()) past += p.x > 14;
      if (past >= 80 && out.t80 > 1e8) out.t80 = (k + 1) / 60.0;
    }
    for (const Vec2& p : sim.positions()) out.past += p.x > 14;
    out.rho = across_rank_correlation(start, sim);  // the block keeps its order
    return out;
  };
  const Run lanes = run(3.0), walls = run(0.0);
  INFO("lanes: min width " << lanes.min_width << " m, 80 % past at " << lanes.t80
                           << " s, targets in posts " << lanes.target_in_post
                           << " (agent-steps), bodies in posts " << lanes.body_in_post
                           << ", rank corr " << lanes.rho);
  INFO("posts as walls: min width " << walls.min_width << " m, 80 % past at " << walls.t80 << " s");
  // Where the lanes regroup (a post's band appears or the free length changes) a target can
  // cross a post between two samples; the body goes round it.
  CHECK(lanes.body_in_post == 0);
  CHECK(lanes.target_in_post < 0.01 * 100 * 3600);
  CHECK(lanes.past >= 98);
  CHECK(lanes.rho > 0.8);
  // The lanes together are wider than the gap between two posts the column files through.
  CHECK(lanes.min_width > 2 * walls.min_width);
  CHECK(lanes.t80 < walls.t80 - 2);
}

TEST_CASE("route: the squeeze starts 4.5 m before a gap and the stretch changes gradually") {
  // White-box: the group route of a 10 x 10 block (7.2 m wide) through the 3 m gap.
  NavMesh nav;
  REQUIRE(nav.build(wall_with_gap(3), {-20, -10}, {20, 10}));
  sim::detail::RouteInput in;
  in.start = {-12, 0};
  in.end = {12, 0};
  in.mean_track = {in.start, in.end};
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) in.offsets.push_back({(i - 4.5) * 0.8, (j - 4.5) * 0.8});
  sim::NavRoute route;
  std::string note;
  const auto r = sim::detail::plan_group_route(nav, in, &route, &note);
  REQUIRE(r != nullptr);
  // The wall's west face is at x = -1 (the route runs along y = 0): the formation narrows from
  // 4.5 m before it (the windowed minimum), less the 1.5 m of the smoothing mean after it.
  double first_squeezed_x = 1e9, max_stretch = 0, max_step = 0;
  const double along = 4.5 * 0.8;  // the block's along half-extent, m
  for (size_t k = 0; k < r->p.size(); ++k) {
    if (r->squeeze[k] < 0.99) first_squeezed_x = std::min(first_squeezed_x, r->p[k].x);
    max_stretch = std::max(max_stretch, r->stretch[k]);
    if (k > 0) max_step = std::max(max_step, std::fabs(r->stretch[k] - r->stretch[k - 1]));
  }
  INFO("first squeezed sample at x = " << first_squeezed_x << ", max stretch " << max_stretch
                                       << ", largest stretch change per sample " << max_step);
  CHECK(first_squeezed_x < -1 - 4.5 + 1.5 + 0.1);
  CHECK(max_stretch > 2);  // a column forms
  // At most 0.8 per along half-extent of travel: a tail agent keeps at least 20 % of the pace.
  CHECK(max_step <= 0.8 * r->ds / along + 1e-9);
}

TEST_CASE(
    "route: in the forest swapping places and turning before trunks keep agents from standing "
    "pressed against a trunk for 5 s, where ORCA alone jams") {
  // The scene's crowd of 500 (spawn seeds 1 to 3), one move to an ellipse filling the clearing
  // east of the trees (as bench sim --scene forest does). Agents that the flow put on the other
  // side of a trunk than their place, or that lag behind it, head for their place through the
  // trunk: with neither swapping places nor turning before the trunk, some press against it
  // with their neighbours for more than 5 s (moved < 0.5 m while short of the clearing, the
  // benchmark's rule). One run is chaotic (a stuck agent more or less from seed to seed), so
  // the check is on the three together.
  const content::Scene* scene = content::find_scene("forest");
  REQUIRE(scene != nullptr);
  const std::vector<Obstacle>& obs = scene->obstacles;
  const auto nav = mesh(obs, scene->world_min, scene->world_max);
  REQUIRE(!nav->posts().empty());
  auto stuck_agents = [&](bool helped, unsigned seed, long* swaps) {
    sim::CrowdSimDef def;
    def.swap_places = helped;
    def.post_look = helped ? 2.5 : 0;
    CrowdSim sim(def);
    sim.set_obstacles(obs);
    sim.set_navmesh(nav);
    for (const Vec2& p : content::spawn_positions(*scene, 500, seed)) sim.add_agent(p);
    // A uniform ellipse of 250 m^2 in the 16 x 26 m clearing.
    const CrowdMotion m = move_to_ellipse(sim, {40, 0}, 40, 7.0, 11.4);
    REQUIRE(sim.command(all_agents(sim), m, CommandParams()));
    REQUIRE(sim.last_routes()[0].routed);
    std::vector<Vec2> anchor = sim.positions();
    std::vector<double> anchor_t(500, 0);
    std::vector<char> stuck(500, 0);
    for (int k = 0; k < 60 * 90; ++k) {
      sim.step(1.0 / 60);
      const double t = sim.time();
      for (int i = 0; i < 500; ++i) {
        const Vec2 p = sim.positions()[i];
        if (length_sq(p - anchor[i]) > 0.25 || p.x > 30) {
          anchor[i] = p;
          anchor_t[i] = t;
        } else if (t - anchor_t[i] > 5) {
          stuck[i] = 1;
        }
      }
    }
    *swaps += sim.swaps();
    int n = 0, arrived = 0;
    for (int i = 0; i < 500; ++i) {
      n += stuck[i];
      arrived += sim.positions()[i].x > 30;
    }
    INFO((helped ? "helped" : "ORCA alone")
         << ", seed " << seed << ": " << arrived << " of 500 past the trees");
    CHECK(arrived >= 495);
    return n;
  };
  long swaps_on = 0, swaps_off = 0;
  int on = 0, off = 0;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    on += stuck_agents(true, seed, &swaps_on);
    off += stuck_agents(false, seed, &swaps_off);
  }
  INFO("stuck > 5 s over seeds 1-3: " << on << " with swaps (" << swaps_on << " swaps) and turns, "
                                      << off << " without");
  CHECK(swaps_off == 0);
  CHECK(swaps_on > 0);
  CHECK(2 * on < off);
}

TEST_CASE(
    "route: an end formation reaching past the map's edge moves inside it whole, and says so") {
  // A 5 x 5 block sent 17 m east in a 40 x 20 m world, ending as a column 16 m long (a
  // column_e-like end): centred on the destination it would reach 8 m past the east edge,
  // where nothing stops an agent. It moves west until it fits; its shape is unchanged.
  auto run = [](bool with_mesh, std::string* note) {
    CrowdSim sim;
    if (with_mesh) sim.set_navmesh(mesh({}, {-20, -10}, {20, 10}));
    add_block(sim, 5, 0.8, {0, 0});
    CrowdMotion m = move_to(sim, {17, 0}, 10);
    Vec2 c{0, 0};
    for (const Vec2& p : sim.positions()) c += p;
    c = c / 25.0;
    double ss = 0;
    for (const Vec2& p : sim.positions()) ss += length_sq(p - c);
    const double s2 = std::max(ss / 25, 1.0);
    m.groups[0].steps[1].cov = {8.0 * 8.0 / 3 / s2, 0, 0.8 * 0.8 / 3 / s2};
    REQUIRE(sim.command(all_agents(sim), m, CommandParams()));
    *note = sim.last_routes().empty() ? "" : sim.last_routes()[0].note;
    run_for(sim, 30);
    double lo = 1e9, hi = -1e9;
    for (const Vec2& p : sim.positions()) {
      lo = std::min(lo, p.x);
      hi = std::max(hi, p.x);
    }
    return std::make_pair(lo, hi);
  };
  std::string note_mesh, note_none;
  const auto [lo, hi] = run(true, &note_mesh);
  const auto [lo0, hi0] = run(false, &note_none);
  INFO("with the mesh x = " << lo << " .. " << hi << " (" << note_mesh << "); without " << lo0
                            << " .. " << hi0);
  CHECK(hi0 > 22);                     // without a mesh the map's edge is unknown: off it
  CHECK(hi < 20);                      // every centre on the map
  CHECK(hi - lo > 0.8 * (hi0 - lo0));  // the column's length is kept
  CHECK(note_mesh.find("inside the map") != std::string::npos);
}
