// test_crowd.cpp - behaviour of sim::CrowdSim: collision avoidance, obstacles, synthesis of
// crowd motions (assignment, affine targets, blending), determinism and bad input.
// Crowd motions are built by hand here (groups of Gaussians), independent of the fitter.
#include <lemon/network_simplex.h>
#include <lemon/smart_graph.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <vector>

#include "../../sim/src/crowd_internal.h"  // white-box: batched vs reference half-planes
#include "content/circle_scenario.h"
#include "sim/crowd.h"
#include "sim_test_util.h"

using sim::CommandParams;
using sim::CrowdMotion;
using sim::CrowdSim;
using sim::CrowdSimDef;
using sim::Gaussian2;
using sim::Mat2;
using sim::Obstacle;
using sim::Vec2;

using sim_test::add_block;

namespace {

// A motion whose group g at normalised time u is gauss[g](u).
CrowdMotion make_motion(const std::vector<std::function<Gaussian2(double)>>& gauss,
                        const std::vector<double>& weights, int steps, double duration) {
  CrowdMotion m;
  m.steps = steps;
  m.duration = duration;
  m.label = "test";
  for (size_t g = 0; g < gauss.size(); ++g) {
    sim::MotionGroup grp;
    grp.weight = weights[g];
    for (int i = 0; i < steps; ++i) grp.steps.push_back(gauss[g](i / double(steps - 1)));
    m.groups.push_back(grp);
  }
  return m;
}

Gaussian2 gauss(Vec2 mean, double var) {
  Gaussian2 g;
  g.mean = mean;
  g.cov = Mat2{var, 0, var};
  return g;
}

Vec2 centroid(const std::vector<Vec2>& p, const std::vector<int>& ids) {
  Vec2 c{0, 0};
  for (int i : ids) c += p[i];
  return c / double(ids.size());
}

double rms_spread(const std::vector<Vec2>& p, const std::vector<int>& ids) {
  const Vec2 c = centroid(p, ids);
  double s = 0;
  for (int i : ids) s += sim::length_sq(p[i] - c);
  return std::sqrt(s / ids.size());
}

bool all_finite(const CrowdSim& sim) {
  for (int i = 0; i < sim.num_agents(); ++i) {
    if (!sim::is_finite(sim.positions()[i]) || !sim::is_finite(sim.velocities()[i]) ||
        !sim::is_finite(sim.targets()[i]))
      return false;
  }
  return true;
}

double dist_to_polygon(const Obstacle& o, Vec2 p) {
  double best = std::numeric_limits<double>::infinity();
  const auto& v = o.vertices;
  for (size_t k = 0; k < v.size(); ++k) {
    const Vec2 a = v[k], b = v[(k + 1) % v.size()], s = b - a;
    const double u = std::clamp(sim::dot(p - a, s) / sim::length_sq(s), 0.0, 1.0);
    best = std::min(best, sim::length(p - (a + s * u)));
  }
  return best;
}

Obstacle box(Vec2 lo, Vec2 hi) {
  return Obstacle{{lo, {hi.x, lo.y}, hi, {lo.x, hi.y}}};
}

}  // namespace

TEST_CASE("CrowdSim collision avoidance", "[crowd]") {
  SECTION("Should keep two agents walking head-on from overlapping") {
    CrowdSimDef def;
    def.radius = 0.3;
    CrowdSim sim(def);
    sim.add_agent({-5, 0});
    sim.add_agent({5, 0.0});
    sim.set_goal(0, {5, 0});
    sim.set_goal(1, {-5, 0});
    double min_d = 1e9;
    for (int s = 0; s < 600; ++s) {
      sim.step(1.0 / 60);
      min_d = std::min(min_d, sim::length(sim.positions()[0] - sim.positions()[1]));
    }
    CHECK(min_d >= 2 * def.radius * 0.99);
    CHECK(sim::length(sim.positions()[0] - Vec2(5, 0)) < 0.3);
    CHECK(sim::length(sim.positions()[1] - Vec2(-5, 0)) < 0.3);
  }

  SECTION("Should keep agents of a small circle scenario apart and get them home") {
    CrowdSimDef def;
    def.radius = 0.3;
    def.max_speed = 1.5;
    def.goal_speed = 1.0;  // headroom above the cruise speed for avoiding, as in RVO2's example
    CrowdSim sim(def);
    const int n = 40;
    std::vector<Vec2> goals;
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * i / n;
      sim.add_agent({6 * std::cos(a), 6 * std::sin(a)});
      goals.push_back({-6 * std::cos(a), -6 * std::sin(a)});
      sim.set_goal(i, goals.back());
    }
    double min_d = 1e9;
    for (int s = 0; s < 3000; ++s) {
      sim.step(1.0 / 30);
      min_d = std::min(min_d, sim::min_pair_distance(sim.positions(), 2.0));
    }
    CHECK(min_d >= 2 * def.radius * 0.95);
    int home = 0;
    for (int i = 0; i < n; ++i) home += sim::length(sim.positions()[i] - goals[i]) < 0.5;
    CHECK(home == n);
  }
}

TEST_CASE("CrowdSim jam: RVO2 circle settings", "[crowd]") {
  // The standard benchmark scenario (content/circle_scenario.h: radius 1.5, max speed 2, cruise
  // 1, neighbour distance 15, 10 neighbours, horizon 10, dt 0.25; neighbours ~5 apart) at 200
  // agents: they all meet in the centre. The jam must never overlap by more than 1 % of the
  // radius and must dissolve.
  content::CircleRun run(200);
  const double radius = run.sim().def().radius;
  double min_d = 1e9;
  while (run.steps() < 6000 && !run.all_arrived()) {
    run.step(content::kCircleDt);
    min_d = std::min(min_d, sim::min_pair_distance(run.sim().positions(), 6.0));
  }
  INFO("steps " << run.steps() << ", min distance " << min_d);
  CHECK(run.all_arrived());
  CHECK(min_d >= 2 * radius - 0.01 * radius);
}

// The neighbour tests' crowd: a dense pack (many candidates, overlaps), a coincident pair, a
// ring ~3.1 apart and stragglers. Goals: everyone circles the origin, or (`cross`) heads for
// the antipode, so the pack crosses itself.
void add_mixed_crowd(CrowdSim& sim, unsigned seed, bool cross) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 300; ++i) sim.add_agent({4 * u(rng), 4 * u(rng)});
  sim.add_agent({1, 1});
  sim.add_agent({1, 1});
  for (int i = 0; i < 60; ++i) {
    const double a = 2 * M_PI * i / 60;
    sim.add_agent({30 * std::cos(a), 30 * std::sin(a)});
  }
  for (int i = 0; i < 20; ++i) sim.add_agent({60 * u(rng), 60 * u(rng)});
  for (int i = 0; i < sim.num_agents(); ++i) {
    const Vec2 q = sim.positions()[i];
    sim.set_goal(i, cross ? q * -1.0 : Vec2(-q.y, q.x));
  }
}

// Steps `sim` and, after every sub-step, compares each agent's neighbours with all pairs: the
// max_neighbors nearest within neighbor_dist, by distance, equal distances by id (the order
// of the pairs). Returns the agents whose list differs; counts the lists checked and full.
int neighbour_mismatches(CrowdSim& sim, const CrowdSimDef& def, int steps, int* checked,
                         int* full) {
  const int n = sim.num_agents();
  const double range_sq = def.neighbor_dist * def.neighbor_dist;
  int mismatches = 0;
  for (int step = 0; step < steps; ++step) {
    const std::vector<Vec2> p = sim.positions();  // the sub-step starts here
    sim.step(def.max_step);
    for (int i = 0; i < n; ++i) {
      std::vector<std::pair<double, int>> all;
      for (int j = 0; j < n; ++j) {
        const double d = sim::length_sq(p[j] - p[i]);
        if (j != i && d < range_sq) all.push_back({d, j});
      }
      std::sort(all.begin(), all.end());
      const size_t k = std::min<size_t>(all.size(), static_cast<size_t>(def.max_neighbors));
      const std::vector<int> got = sim.last_neighbors(i);
      ++*checked;
      *full += k == static_cast<size_t>(def.max_neighbors);
      bool ok = got.size() == k;
      for (size_t q = 0; ok && q < k; ++q) ok = got[q] == all[q].second;
      if (!sim::is_finite(sim.positions()[i])) ok = false;
      if (!ok) {
        ++mismatches;
        UNSCOPED_INFO("max_nb " << def.max_neighbors << " step " << step << " agent " << i
                                << ": got " << got.size() << " neighbours, expected " << k);
      }
    }
  }
  return mismatches;
}

TEST_CASE("CrowdSim neighbour search equals brute force", "[crowd][neighbors]") {
  // The search (candidate blocks of the sorted grid, the previous neighbours' distances as a
  // bound, rank or partial sort) must give exactly the max_neighbors nearest within
  // neighbor_dist, nearest first: checked against all pairs at every step, on a crowd with a
  // dense pack (many candidates, overlaps, coincident agents), a sparse ring and stragglers.
  // Agents also keep candidate lists over several sub-steps: the fast setting (6 m/s, the
  // pack crossing itself) moves agents close to the lists' validity limit between rebuilds.
  // max_neighbors 0: no neighbours at all (contacts and separation still run).
  for (const auto& [max_nb, speed] :
       {std::pair{10, 1.5}, {3, 1.5}, {40, 1.5}, {10, 6.0}, {0, 1.5}}) {
    CrowdSimDef def;
    def.radius = 0.5;
    def.max_speed = speed;
    def.neighbor_dist = 6;
    def.max_neighbors = max_nb;
    def.max_step = 0.1;
    def.seed = 11;
    CrowdSim sim(def);
    add_mixed_crowd(sim, static_cast<unsigned>(max_nb), speed > 2);
    int checked = 0, full = 0;
    const int mismatches = neighbour_mismatches(sim, def, 40, &checked, &full);
    INFO("max_nb " << max_nb << ", speed " << speed << ": " << checked << " lists checked, " << full
                   << " full");
    CHECK(mismatches == 0);
    CHECK(full > checked / 2);  // the bound path (full previous lists) is exercised
  }
  CrowdSim empty(CrowdSimDef{});
  CHECK(empty.last_neighbors(0).empty());
}

TEST_CASE("CrowdSim: standing agents' kept lists see fast runners", "[crowd][neighbors]") {
  // A lattice of agents standing still (exact equal distances: ties at every ring of it) while
  // three runners at 6 m/s cross it. The standing agents keep their lists longest (only their
  // own move and the largest move since the lists were built count against them), and they
  // must still see every runner that comes into range, in the order of the ties.
  CrowdSimDef def;
  def.radius = 0.5;
  def.max_speed = 6;
  def.goal_speed = 6;
  def.neighbor_dist = 6;
  def.max_step = 0.1;
  def.jitter = 0;
  CrowdSim sim(def);
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 12; ++x) {
      const Vec2 q{2.0 * x, 2.0 * y};
      sim.set_goal(sim.add_agent(q), q);
    }
  for (int r = 0; r < 3; ++r) {
    const int a = sim.add_agent({-15, 3.0 + 7 * r});
    sim.set_goal(a, {45, 3.0 + 7 * r});
  }
  int checked = 0, full = 0;
  CHECK(neighbour_mismatches(sim, def, 60, &checked, &full) == 0);
  CHECK(full > checked / 2);
  CHECK(sim.positions()[144].x > 15);  // the runners went through
}

TEST_CASE("CrowdSim results do not depend on the kept candidate lists", "[crowd][neighbors]") {
  // list_skin only trades list length against rebuilds: with any skin (0 = a block search at
  // every sub-step) every position must come out the same bits. This holds only if the
  // neighbour order (ties by id) and the separation pass's contact order do not depend on
  // which search found them, and if no list ever misses an agent it should hold.
  for (const double speed : {1.5, 6.0}) {
    auto run = [speed](double skin) {
      CrowdSimDef def;
      def.radius = 0.5;
      def.max_speed = speed;
      def.neighbor_dist = 6;
      def.max_step = 0.1;
      def.seed = 5;
      def.list_skin = skin;
      CrowdSim sim(def);
      sim.set_obstacles({box({10, -3}, {12, 3})});
      add_mixed_crowd(sim, 3, speed > 2);
      std::vector<std::vector<Vec2>> frames;
      for (int step = 0; step < 80; ++step) {
        sim.step(def.max_step);
        if (step % 10 == 9) frames.push_back(sim.positions());
      }
      return frames;
    };
    const auto ref = run(-1);  // the default: the largest skin, 0.3 * neighbor_dist
    for (const double skin : {0.0, 0.4, 1.0}) {
      const auto got = run(skin);
      REQUIRE(got.size() == ref.size());
      int differ = 0;
      for (size_t f = 0; f < ref.size(); ++f)
        for (size_t i = 0; i < ref[f].size(); ++i)
          differ += std::memcmp(&got[f][i], &ref[f][i], sizeof(Vec2)) != 0;
      INFO("speed " << speed << ", list_skin " << skin);
      CHECK(differ == 0);
    }
  }
}

TEST_CASE("Four-lane 2-D linear program equals the scalar one bit for bit", "[crowd][orca]") {
  // Random half-plane sets as ORCA makes them (unit directions, points around the speed disc),
  // with parallel and anti-parallel pairs, repeated lines and sets that miss the disc, so every
  // exit of linear_program1 is taken; each lane must give linear_program2's result bits and
  // returned index.
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> ang(-3.14159, 3.14159), off(-3, 3), u(0, 1);
  const double radius = 2;
  int outcomes[3] = {0, 0, 0};  // start kept, moved, infeasible
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<sim::detail::OrcaLine> sets[4];
    int n[4];
    Vec2 pref[4], start[4];
    for (int k = 0; k < 4; ++k) {
      // Mostly ORCA's few lines; sometimes empty lanes or up to the lane limit.
      n[k] = trial % 13 == 0
                 ? 0
                 : (trial % 17 == 0 ? sim::detail::kLp2x4MaxLines : static_cast<int>(u(rng) * 12));
      for (int i = 0; i < n[k]; ++i) {
        sim::detail::OrcaLine ln;
        const double a = ang(rng);
        ln.direction = {std::cos(a), std::sin(a)};
        ln.point = {off(rng), off(rng)};
        if (i > 0 && u(rng) < 0.1) {  // parallel or anti-parallel to an earlier line
          const auto& e = sets[k][static_cast<size_t>(u(rng) * i)];
          ln.direction = u(rng) < 0.5 ? e.direction : e.direction * -1.0;
          if (u(rng) < 0.5) ln.point = e.point;
        }
        if (u(rng) < 0.03) ln.point = ln.point * 4.0;  // likely to miss the disc
        sets[k].push_back(ln);
      }
      sets[k].resize(std::max(n[k], 1));  // (a valid pointer for empty lanes)
      pref[k] = {off(rng), off(rng)};
      start[k] = sim::detail::lp2_start(pref[k], radius);
    }
    const sim::detail::OrcaLine* lines[4] = {sets[0].data(), sets[1].data(), sets[2].data(),
                                             sets[3].data()};
    Vec2 res[4];
    int fail[4];
    sim::detail::linear_program2_x4(lines, n, radius, pref, start, res, fail);
    for (int k = 0; k < 4; ++k) {
      Vec2 ref{-99, -99};
      const int ref_fail =
          n[k] == 0 ? 0
                    : sim::detail::linear_program2(lines[k], n[k], radius, pref[k], false, &ref);
      if (n[k] == 0) ref = start[k];
      INFO("trial " << trial << " lane " << k << " n " << n[k]);
      REQUIRE(fail[k] == ref_fail);
      CHECK(std::memcmp(&res[k], &ref, sizeof(Vec2)) == 0);
      ++outcomes[ref_fail < n[k] ? 2 : (std::memcmp(&ref, &start[k], sizeof(Vec2)) == 0 ? 0 : 1)];
    }
  }
  CHECK(outcomes[0] > 500);
  CHECK(outcomes[1] > 500);
  CHECK(outcomes[2] > 500);
}

TEST_CASE("Batched ORCA half-planes equal the scalar reference", "[crowd][orca]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-6, 6), vel(-2.5, 2.5);
  const double R = 1.2, inv_th = 1 / 2.0, inv_dt = 1 / 0.25;
  int cases[3] = {0, 0, 0};  // overlap, cut-off circle, legs
  int flags[2] = {0, 0};     // start satisfies / violates the line
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + trial % 40;  // crosses the internal batch size
    std::vector<double> rpx(n), rpy(n), rvx(n), rvy(n);
    const Vec2 v{vel(rng), vel(rng)};
    const std::vector<double> ovx(n, v.x), ovy(n, v.y);
    for (int k = 0; k < n; ++k) {
      rpx[k] = pos(rng);
      rpy[k] = pos(rng);
      if (k % 7 == 3) rpx[k] = rpy[k] = 0.0;  // coincident (overlap with |w| possibly 0)
      rvx[k] = vel(rng);
      rvy[k] = vel(rng);
      if (k % 11 == 5) rvx[k] = rpx[k] * inv_dt, rvy[k] = rpy[k] * inv_dt;  // w == 0 exactly
    }
    // An LP start per line: some inside the speed disc, some clamped to it.
    const Vec2 pref{3 * vel(rng), 3 * vel(rng)};
    const Vec2 start = sim::detail::lp2_start(pref, 2.0);
    const std::vector<double> sx(n, start.x), sy(n, start.y);
    std::vector<sim::detail::OrcaLine> got(n);
    std::vector<double> viol(n, -1.0);
    sim::detail::agent_orca_lines(rpx.data(), rpy.data(), rvx.data(), rvy.data(), ovx.data(),
                                  ovy.data(), sx.data(), sy.data(), n, R, inv_th, inv_dt,
                                  got.data(), viol.data());
    for (int k = 0; k < n; ++k) {
      const Vec2 rp{rpx[k], rpy[k]}, rv{rvx[k], rvy[k]};
      const auto ref = sim::detail::agent_orca_line(v, rp, rv, R, inv_th, inv_dt);
      const double d2 = sim::length_sq(rp);
      const Vec2 w = rv - rp * inv_th;
      const double dot1 = sim::dot(w, rp);
      ++cases[d2 <= R * R ? 0 : (dot1 < 0 && dot1 * dot1 > R * R * sim::length_sq(w) ? 1 : 2)];
      INFO("trial " << trial << " k " << k);
      CHECK(got[k].direction.x == Approx(ref.direction.x).margin(1e-12));
      CHECK(got[k].direction.y == Approx(ref.direction.y).margin(1e-12));
      CHECK(got[k].point.x == Approx(ref.point.x).margin(1e-12));
      CHECK(got[k].point.y == Approx(ref.point.y).margin(1e-12));
      // The violation flag is linear_program2's own test on the kernel's line, bit for bit.
      const double det = sim::cross(got[k].direction, got[k].point - start);
      CHECK(viol[k] == (det > 0 ? 1.0 : 0.0));
      ++flags[viol[k] == 1.0];
      // The simulator skips linear_program2 when no line is flagged: on this line alone it must
      // then return the start unchanged; a flagged line moves it onto the line, or fails (the
      // line misses the speed disc; the 3-D program takes over).
      Vec2 res{-9, -9};
      const int lp = sim::detail::linear_program2(&got[k], 1, 2.0, pref, false, &res);
      if (viol[k] == 0.0) {
        CHECK(lp == 1);
        CHECK(res == start);
      } else {
        CHECK((lp == 1) == (res != start));
      }
    }
  }
  // Every branch of the reference was exercised.
  CHECK(cases[0] > 50);
  CHECK(cases[1] > 50);
  CHECK(cases[2] > 50);
  CHECK(flags[0] > 200);
  CHECK(flags[1] > 200);
}

TEST_CASE("Vector neighbour filters equal the scalar reference", "[crowd][neighbors]") {
  using sim::detail::FilterCounts;
  const auto& k = sim::detail::filter_kernels();
  if (!sim::detail::filter_kernels_vectorised())
    WARN("this CPU has no AVX2: the scalar filters are compared with themselves");
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> coord(-8, 8);
  constexpr std::uint32_t kAgents = 200, kSlack = 4;
  std::vector<Vec2> pos(kAgents);
  int in_counts[3] = {0, 0, 0};  // candidates in contact range, in keep range, outside both
  for (int trial = 0; trial < 300; ++trial) {
    for (auto& q : pos) q = {coord(rng), coord(rng)};
    // Ties and boundary values: some agents exactly on the contact or keep distance, some
    // coincident with the agent itself.
    const Vec2 p = pos[trial % kAgents];
    const double contact_sq = 9, keep_sq = trial % 5 == 0 ? 0.0 : 25.0, list_sq = 49;
    pos[(trial + 1) % kAgents] = p + Vec2(3, 0);
    pos[(trial + 2) % kAgents] = p + Vec2(0, -5);
    pos[(trial + 3) % kAgents] = p;
    const std::uint32_t self = static_cast<std::uint32_t>(trial % kAgents);
    const std::uint32_t len = static_cast<std::uint32_t>(trial % 70);  // crosses the 4-lane steps
    std::vector<std::uint32_t> list(len);
    for (auto& j : list) j = static_cast<std::uint32_t>(rng() % kAgents);
    if (len > 0) list[trial % len] = self;
    // Kept list.
    std::vector<std::uint32_t> ct0(len + kSlack), cj0(len + kSlack), out0(len + kSlack);
    std::vector<std::uint32_t> ct1 = ct0, cj1 = cj0, out1 = out0;
    std::vector<double> cd0(len + kSlack), cd1(len + kSlack);
    const FilterCounts r0 =
        sim::detail::filter_list_scalar(list.data(), len, pos.data(), p, contact_sq, keep_sq, self,
                                        ct0.data(), cj0.data(), cd0.data(), out0.data());
    const FilterCounts r1 = k.list(list.data(), len, pos.data(), p, contact_sq, keep_sq, self,
                                   ct1.data(), cj1.data(), cd1.data(), out1.data());
    INFO("trial " << trial << " len " << len);
    REQUIRE(r1.a == r0.a);
    REQUIRE(r1.b == r0.b);
    REQUIRE(r1.c == r0.c);
    CHECK(r0.b + r0.c == len);
    for (std::uint32_t t = 0; t < r0.a; ++t) CHECK(ct1[t] == ct0[t]);
    for (std::uint32_t t = 0; t < r0.b; ++t) {
      CHECK(cj1[t] == cj0[t]);
      CHECK(std::memcmp(&cd1[t], &cd0[t], sizeof(double)) == 0);  // the same bits
    }
    for (std::uint32_t t = 0; t < r0.c; ++t) CHECK(out1[t] == out0[t]);
    // The same split in two halves (distances first, then the split by them), scalar and
    // vector: the same outputs, and the distances the same bits as the filter's.
    for (const bool vec : {false, true}) {
      std::vector<double> dd(len + kSlack, -1.0);
      std::vector<std::uint32_t> ct2 = ct0, cj2 = cj0, out2 = out0;
      std::fill(ct2.begin(), ct2.end(), ~0u);
      std::fill(cj2.begin(), cj2.end(), ~0u);
      std::fill(out2.begin(), out2.end(), ~0u);
      std::vector<double> cd2(len + kSlack, -1.0);
      (vec ? k.list_dist : sim::detail::list_dist_scalar)(list.data(), len, pos.data(), p,
                                                          dd.data());
      const FilterCounts r2 = (vec ? k.split_list : sim::detail::split_list_scalar)(
          list.data(), dd.data(), len, contact_sq, keep_sq, self, ct2.data(), cj2.data(),
          cd2.data(), out2.data());
      INFO("split, vector " << vec);
      REQUIRE(r2.a == r0.a);
      REQUIRE(r2.b == r0.b);
      REQUIRE(r2.c == r0.c);
      for (std::uint32_t t = 0; t < len; ++t) {
        const double ex = pos[list[t]].x - p.x, ey = pos[list[t]].y - p.y;
        const double d = ex * ex + ey * ey;
        CHECK(std::memcmp(&dd[t], &d, sizeof(double)) == 0);
      }
      for (std::uint32_t t = 0; t < r0.a; ++t) CHECK(ct2[t] == ct0[t]);
      for (std::uint32_t t = 0; t < r0.b; ++t) {
        CHECK(cj2[t] == cj0[t]);
        CHECK(std::memcmp(&cd2[t], &cd0[t], sizeof(double)) == 0);
      }
      for (std::uint32_t t = 0; t < r0.c; ++t) CHECK(out2[t] == out0[t]);
    }
    // The reference itself: every id lands where its exact distance says.
    for (std::uint32_t t = 0; t < r0.b; ++t) CHECK(cd0[t] < keep_sq);
    for (std::uint32_t t = 0; t < r0.c; ++t) CHECK(sim::length_sq(pos[out0[t]] - p) >= keep_sq);
    for (std::uint32_t t = 0; t < r0.a; ++t) {
      CHECK(ct0[t] > self);
      CHECK(sim::length_sq(pos[ct0[t]] - p) < contact_sq);
    }
    in_counts[0] += static_cast<int>(r0.a);
    in_counts[1] += static_cast<int>(r0.b);
    in_counts[2] += static_cast<int>(r0.c);
    // Candidate block (structure of arrays, ids in any order).
    std::vector<double> bx(len), by(len);
    for (std::uint32_t t = 0; t < len; ++t) {
      bx[t] = pos[list[t]].x;
      by[t] = pos[list[t]].y;
    }
    std::vector<std::uint32_t> vl0(len + kSlack), vl1(len + kSlack);
    std::fill(ct0.begin(), ct0.end(), 0u);
    std::fill(ct1.begin(), ct1.end(), 0u);
    const FilterCounts b0 = sim::detail::filter_block_scalar(
        bx.data(), by.data(), list.data(), len, p, contact_sq, keep_sq, list_sq, self, ct0.data(),
        cj0.data(), cd0.data(), vl0.data());
    const FilterCounts b1 = k.block(bx.data(), by.data(), list.data(), len, p, contact_sq, keep_sq,
                                    list_sq, self, ct1.data(), cj1.data(), cd1.data(), vl1.data());
    REQUIRE(b1.a == b0.a);
    REQUIRE(b1.b == b0.b);
    REQUIRE(b1.c == b0.c);
    CHECK(b0.a == r0.a);
    for (std::uint32_t t = 0; t < b0.a; ++t) CHECK(ct1[t] == ct0[t]);
    for (std::uint32_t t = 0; t < b0.b; ++t) {
      CHECK(cj1[t] == cj0[t]);
      CHECK(cj0[t] != self);
      CHECK(std::memcmp(&cd1[t], &cd0[t], sizeof(double)) == 0);
    }
    for (std::uint32_t t = 0; t < b0.c; ++t) {
      CHECK(vl1[t] == vl0[t]);
      CHECK(vl0[t] != self);
      CHECK(sim::length_sq(pos[vl0[t]] - p) < list_sq);
      CHECK(!(sim::length_sq(pos[vl0[t]] - p) < keep_sq));
    }
  }
  CHECK(in_counts[0] > 100);
  CHECK(in_counts[1] > 100);
  CHECK(in_counts[2] > 100);
}

TEST_CASE("Vector half-plane inputs equal the scalar reference", "[crowd][neighbors]") {
  const auto& k = sim::detail::filter_kernels();
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> coord(-50, 50), speed(-2, 2);
  constexpr int kAgents = 300, kPad = 4;
  std::vector<Vec2> pos(kAgents), vel(kAgents);
  int coincident_seen = 0;
  for (int trial = 0; trial < 200; ++trial) {
    for (int i = 0; i < kAgents; ++i) {
      pos[i] = {coord(rng), coord(rng)};
      vel[i] = {speed(rng), speed(rng)};
    }
    const int n = trial % 65;  // 0..64 neighbours
    const Vec2 p = pos[trial % kAgents], v = vel[trial % kAgents];
    std::vector<int> j(n + kPad, trial % kAgents);  // padding: a valid id
    std::vector<double> d(n + kPad, 1.0);
    for (int q = 0; q < n; ++q) {
      j[q] = static_cast<int>(rng() % kAgents);
      d[q] = q % 9 == 4 ? 0.0 : (q % 13 == 7 ? 1e-18 : sim::length_sq(pos[j[q]] - p));
    }
    std::vector<double> a0(8 * (n + kPad), -1.0), a1(8 * (n + kPad), -1.0);
    auto out = [n](std::vector<double>& a, int c) { return a.data() + c * (n + kPad); };
    const Vec2 s{speed(rng), speed(rng)};
    const std::uint64_t m0 = sim::detail::neighbor_rel_scalar(
        j.data(), d.data(), n, pos.data(), vel.data(), p, v, s, out(a0, 0), out(a0, 1), out(a0, 2),
        out(a0, 3), out(a0, 4), out(a0, 5), out(a0, 6), out(a0, 7));
    const std::uint64_t m1 =
        k.rel(j.data(), d.data(), n, pos.data(), vel.data(), p, v, s, out(a1, 0), out(a1, 1),
              out(a1, 2), out(a1, 3), out(a1, 4), out(a1, 5), out(a1, 6), out(a1, 7));
    INFO("trial " << trial << " n " << n);
    REQUIRE(m1 == m0);
    // The search bound: the farthest of the n agents (padding lanes must not count: the padding
    // id is an agent too, often the farthest one).
    double far = 0;
    for (int q = 0; q < n; ++q) far = std::max(far, sim::length_sq(pos[j[q]] - p));
    const Vec2 off = p + Vec2{500, 0};  // every padding agent is farther from here than any
    double far_off = 0;
    for (int q = 0; q < n; ++q) far_off = std::max(far_off, sim::length_sq(pos[j[q]] - off));
    CHECK(sim::detail::max_dist_sq_scalar(j.data(), n, pos.data(), p) == far);
    CHECK(k.bound(j.data(), n, pos.data(), p) == far);
    CHECK(k.bound(j.data(), n, pos.data(), off) == far_off);
    for (int q = 0; q < n; ++q) {
      CHECK(((m0 >> q) & 1) == (d[q] < 1e-18 ? 1u : 0u));
      coincident_seen += static_cast<int>((m0 >> q) & 1);
      for (int c = 0; c < 8; ++c) CHECK(std::memcmp(out(a1, c) + q, out(a0, c) + q, 8) == 0);
      CHECK(out(a0, 0)[q] == pos[j[q]].x - p.x);
      CHECK(out(a0, 3)[q] == v.y - vel[j[q]].y);
      CHECK(out(a0, 4)[q] == v.x);
      CHECK(out(a0, 7)[q] == s.y);
    }
  }
  CHECK(coincident_seen > 50);
}

TEST_CASE("CrowdSim obstacles", "[crowd]") {
  SECTION("Should never let an agent enter an obstacle (random configurations)") {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(-1, 1);
    for (int trial = 0; trial < 12; ++trial) {
      CrowdSimDef def;
      def.seed = trial;
      CrowdSim sim(def);
      std::vector<Obstacle> obs;
      // A random convex polygon (regular-ish) and a random box in the middle.
      Obstacle tri;
      const double r = 1.0 + 1.5 * std::abs(U(rng));
      const int m = 3 + trial % 4;
      const Vec2 c{2 * U(rng), 2 * U(rng)};
      for (int k = 0; k < m; ++k) {
        const double a = 2 * M_PI * k / m + 0.3 * U(rng);
        tri.vertices.push_back(c + Vec2(std::cos(a), std::sin(a)) * r);
      }
      if (trial % 2) std::reverse(tri.vertices.begin(), tri.vertices.end());  // clockwise ok
      obs.push_back(tri);
      obs.push_back(box({4 + U(rng), -3}, {5 + U(rng), 3 + U(rng)}));
      sim.set_obstacles(obs);
      const int n = 30;
      std::vector<Vec2> goals;
      for (int i = 0; i < n; ++i) {
        const double a = 2 * M_PI * i / n;
        sim.add_agent({8 * std::cos(a), 8 * std::sin(a)});
        sim.set_goal(i, {-8 * std::cos(a) + U(rng), -8 * std::sin(a) + U(rng)});
      }
      bool inside = false;
      double min_clear = 1e9;
      for (int s = 0; s < 900 && !inside; ++s) {
        sim.step(1.0 / 30);
        for (const Vec2& p : sim.positions()) {
          for (const Obstacle& o : sim.obstacles()) {
            inside = inside || sim::point_in_obstacle(o, p);
            min_clear = std::min(min_clear, dist_to_polygon(o, p));
          }
        }
      }
      CHECK_FALSE(inside);
      CHECK(min_clear > 0.5 * def.radius);
      CHECK(all_finite(sim));
    }
  }

  SECTION("Should hold a wall against a crowd pushed into it (hard constraint)") {
    CrowdSimDef def;
    CrowdSim sim(def);
    const Obstacle wall = box({-40, -0.2}, {40, 0.2});
    sim.set_obstacles({wall});
    auto ids = add_block(sim, 8, 0.7, {0, -4});
    for (int i : ids) sim.set_goal(i, {sim.positions()[i].x * 0.3, 5});  // behind the wall
    bool inside = false;
    double min_clear = 1e9;
    for (int s = 0; s < 900; ++s) {
      sim.step(1.0 / 60);
      for (const Vec2& p : sim.positions()) {
        inside = inside || sim::point_in_obstacle(sim.obstacles()[0], p) || p.y > 0;
        min_clear = std::min(min_clear, dist_to_polygon(sim.obstacles()[0], p));
      }
    }
    CHECK_FALSE(inside);
    CHECK(min_clear > 0.5 * def.radius);
  }

  SECTION("Should move an agent added inside an obstacle out of it") {
    CrowdSim sim;
    sim.set_obstacles({box({-1, -1}, {1, 1})});
    sim.add_agent({0.2, 0.1});
    CHECK_FALSE(sim::point_in_obstacle(sim.obstacles()[0], sim.positions()[0]));
  }
}

TEST_CASE("assign_to_groups", "[crowd][assign]") {
  SECTION("Should be optimal against brute force on small cases") {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> U(-5, 5);
    for (int trial = 0; trial < 300; ++trial) {
      const int n = 2 + trial % 7;
      const int g = 2 + trial % 3;
      std::vector<Vec2> pts(n), gp(g);
      std::vector<double> w(g);
      for (auto& p : pts) p = {U(rng), U(rng)};
      for (auto& p : gp) p = {U(rng), U(rng)};
      for (auto& x : w) x = 0.1 + std::abs(U(rng));
      if (trial % 5 == 0) gp[1] = gp[0];  // coincident groups
      const auto a = sim::assign_to_groups(pts, gp, w);
      std::vector<int> counts(g, 0);
      double cost = 0;
      for (int i = 0; i < n; ++i) {
        REQUIRE(a[i] >= 0);
        REQUIRE(a[i] < g);
        ++counts[a[i]];
        cost += sim::length(pts[i] - gp[a[i]]);
      }
      // Brute force over all assignments with the same counts.
      double best = 1e300;
      std::vector<int> cur(n, 0);
      long total = 1;
      for (int i = 0; i < n; ++i) total *= g;
      for (long code = 0; code < total; ++code) {
        long c = code;
        std::vector<int> cc(g, 0);
        double cst = 0;
        for (int i = 0; i < n; ++i) {
          cur[i] = c % g;
          c /= g;
          ++cc[cur[i]];
          cst += sim::length(pts[i] - gp[cur[i]]);
        }
        if (cc == counts) best = std::min(best, cst);
      }
      CHECK(cost == Approx(best).margin(1e-9));
    }
  }

  SECTION("Should match LEMON's network simplex on a large case (warm-started path)") {
    std::mt19937 rng(11);
    std::normal_distribution<double> N(0, 10);
    const int n = 3000, g = 5;
    std::vector<Vec2> pts(n), gp(g);
    std::vector<double> w(g);
    for (auto& p : pts) p = {N(rng), N(rng)};
    for (int k = 0; k < g; ++k) {
      gp[k] = {0.5 * N(rng), 0.5 * N(rng)};
      w[k] = 1.0 + k;
    }
    const auto a = sim::assign_to_groups(pts, gp, w);
    std::vector<int> counts(g, 0);
    double ours = 0;
    for (int i = 0; i < n; ++i) {
      ++counts[a[i]];
      ours += sim::length(pts[i] - gp[a[i]]);
    }
    lemon::SmartDigraph graph;
    std::vector<lemon::SmartDigraph::Node> src(n), dst(g);
    for (auto& v : src) v = graph.addNode();
    for (auto& v : dst) v = graph.addNode();
    lemon::SmartDigraph::ArcMap<double> cost(graph);
    lemon::SmartDigraph::NodeMap<int> supply(graph);
    for (int i = 0; i < n; ++i) {
      supply[src[i]] = 1;
      for (int k = 0; k < g; ++k) cost[graph.addArc(src[i], dst[k])] = sim::length(pts[i] - gp[k]);
    }
    for (int k = 0; k < g; ++k) supply[dst[k]] = -counts[k];
    lemon::NetworkSimplex<lemon::SmartDigraph, int, double> ns(graph);
    ns.costMap(cost).supplyMap(supply);
    REQUIRE(ns.run() == lemon::NetworkSimplex<lemon::SmartDigraph, int, double>::OPTIMAL);
    CHECK(ours == Approx(ns.totalCost()).epsilon(1e-9));
  }

  SECTION("Should give counts proportional to the weights") {
    std::vector<Vec2> pts;
    for (int i = 0; i < 1000; ++i) pts.push_back({double(i % 37), double(i / 37)});
    const auto a = sim::assign_to_groups(pts, {{0, 0}, {30, 0}, {0, 30}}, {0.5, 0.3, 0.2});
    std::vector<int> c(3, 0);
    for (int x : a) ++c[x];
    CHECK(c == std::vector<int>{500, 300, 200});
    // Largest remainder with 10 points and thirds: 4, 3, 3.
    std::vector<Vec2> few(10, Vec2(1, 1));
    const auto b = sim::assign_to_groups(few, {{0, 0}, {1, 0}, {2, 0}}, {1, 1, 1});
    std::vector<int> cb(3, 0);
    for (int x : b) ++cb[x];
    CHECK(cb == std::vector<int>{4, 3, 3});
  }

  SECTION("Should send each agent to the side it is on when groups are far apart") {
    std::vector<Vec2> pts;
    for (int i = 0; i < 200; ++i) pts.push_back({i < 100 ? -10.0 - i * 0.01 : 10.0 + i * 0.01, 0});
    const auto a = sim::assign_to_groups(pts, {{10, 0}, {-10, 0}}, {0.5, 0.5});
    for (int i = 0; i < 200; ++i) CHECK(a[i] == (i < 100 ? 1 : 0));
  }
}

TEST_CASE("min_pair_distance", "[crowd]") {
  SECTION("Should match brute force") {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> U(0, 20);
    std::vector<Vec2> p(400);
    for (auto& v : p) v = {U(rng), U(rng)};
    double best = 3.0;
    for (size_t i = 0; i < p.size(); ++i)
      for (size_t j = i + 1; j < p.size(); ++j) best = std::min(best, sim::length(p[i] - p[j]));
    CHECK(sim::min_pair_distance(p, 3.0) == Approx(best));
  }
}

TEST_CASE("CrowdSim synthesis", "[crowd]") {
  const double dt = 1.0 / 30;

  SECTION("Should move the centroid by the translation of a move motion") {
    CrowdSim sim;
    auto ids = add_block(sim, 6, 1.0, {3, 2});
    const double spread = rms_spread(sim.positions(), ids);
    const Vec2 c0 = centroid(sim.positions(), ids);
    const auto m = make_motion({[](double u) {
                                 return gauss({2.0 * u, -1.0 * u}, 0.5);
                               }},
                               {1.0}, 9, 6.0);
    REQUIRE(sim.command(ids, m, CommandParams{}).ok());
    for (int s = 0; s < 12 * 30; ++s) sim.step(dt);
    const Vec2 shift = centroid(sim.positions(), ids) - c0;
    CHECK(shift.x == Approx(2.0 * spread).epsilon(0.05));
    CHECK(shift.y == Approx(-1.0 * spread).epsilon(0.05));
    CHECK_FALSE(sim.busy());
  }

  SECTION("Should end a split motion with two separated clusters") {
    CrowdSim sim;
    auto ids = add_block(sim, 8, 0.8, {0, 0});
    const auto m = make_motion({[](double u) {
                                  return gauss({-3.0 * u, 0}, 0.5 - 0.3 * u);
                                },
                                [](double u) {
                                  return gauss({3.0 * u, 0}, 0.5 - 0.3 * u);
                                }},
                               {0.5, 0.5}, 11, 8.0);
    REQUIRE(sim.command(ids, m, CommandParams{}).ok());
    std::vector<int> a, b;
    for (int i : ids) (sim.agent_groups()[i] == 0 ? a : b).push_back(i);
    CHECK(a.size() == 32);
    CHECK(b.size() == 32);
    for (int s = 0; s < 14 * 30; ++s) sim.step(dt);
    const Vec2 ca = centroid(sim.positions(), a), cb = centroid(sim.positions(), b);
    const double sep = sim::length(ca - cb);
    CHECK(ca.x < cb.x);
    CHECK(sep > 3 * std::max(rms_spread(sim.positions(), a), rms_spread(sim.positions(), b)));
    // Every agent is nearer its own cluster.
    for (int i : a)
      CHECK(sim::length(sim.positions()[i] - ca) < sim::length(sim.positions()[i] - cb));
    for (int i : b)
      CHECK(sim::length(sim.positions()[i] - cb) < sim::length(sim.positions()[i] - ca));
    // Squads from the split.
    CHECK(sim.squads_from_groups(ids) == 2);
    CHECK(sim.squads()[a[0]] != sim.squads()[b[0]]);
    for (int i : a) CHECK(sim.squads()[i] == sim.squads()[a[0]]);
  }

  SECTION("Should not jump when a new command arrives mid-motion") {
    CrowdSimDef def;
    auto run = [&](double blend_time, double* max_dp, double* max_dv, double* max_dtgt) {
      CrowdSim sim(def);
      auto ids = add_block(sim, 6, 1.0, {0, 0});
      const auto east = make_motion({[](double u) {
                                      return gauss({4.0 * u, 0}, 0.5);
                                    }},
                                    {1.0}, 5, 4.0);
      const auto north = make_motion({[](double u) {
                                       return gauss({0, 4.0 * u}, 0.5);
                                     }},
                                     {1.0}, 5, 4.0);
      CommandParams cp;
      cp.blend_time = blend_time;
      REQUIRE(sim.command(ids, east, cp).ok());
      for (int s = 0; s < 60; ++s) sim.step(dt);  // mid-motion: agents lag behind targets
      std::vector<Vec2> p_prev = sim.positions(), v_prev = sim.velocities(), t_prev = sim.targets();
      REQUIRE(sim.command(ids, north, cp).ok());
      *max_dp = *max_dv = *max_dtgt = 0;
      for (int s = 0; s < 30; ++s) {
        sim.step(dt);
        for (int i : ids) {
          *max_dp = std::max(*max_dp, sim::length(sim.positions()[i] - p_prev[i]));
          *max_dv = std::max(*max_dv, sim::length(sim.velocities()[i] - v_prev[i]));
          *max_dtgt = std::max(*max_dtgt, sim::length(sim.targets()[i] - t_prev[i]));
        }
        p_prev = sim.positions();
        v_prev = sim.velocities();
        t_prev = sim.targets();
      }
    };
    double dp, dv, dtgt, dp0, dv0, dtgt0;
    run(0.5, &dp, &dv, &dtgt);
    run(0.0, &dp0, &dv0, &dtgt0);
    CHECK(dp <= def.max_speed * dt * 1.05);  // no position jump (separation may add a little)
    CHECK(dv <= def.max_accel * dt * 1.0001);
    // The blended targets move continuously; without blending they jump by the lag.
    CHECK(dtgt < 0.35);
    CHECK(dtgt0 > 2 * dtgt);
  }

  SECTION("Should be deterministic for a seed") {
    auto run = [](std::uint64_t seed) {
      CrowdSimDef def;
      def.seed = seed;
      CrowdSim sim(def);
      auto ids = add_block(sim, 7, 0.7, {0, 0});
      for (int k = 0; k < 5; ++k) sim.add_agent({0, 0});  // coincident with each other
      ids.resize(sim.num_agents());
      for (int i = 0; i < sim.num_agents(); ++i) ids[i] = i;
      sim.set_obstacles({box({5, -1}, {6, 1})});
      const auto m = make_motion({[](double u) {
                                    return gauss({6.0 * u, 1.0 * u}, 0.5);
                                  },
                                  [](double u) {
                                    return gauss({-2.0 * u, 3.0 * u}, 0.4);
                                  }},
                                 {0.6, 0.4}, 7, 5.0);
      sim.command(ids, m, CommandParams{});
      for (int s = 0; s < 300; ++s) sim.step(1.0 / 60);
      return content::position_hash(sim.positions());
    };
    CHECK(run(1) == run(1));
    CHECK(run(2) == run(2));
  }
}

TEST_CASE("CrowdSim: a command between two steps steers from the next step on", "[crowd]") {
  // The step places each target once and starts the next step from it: a new command must
  // replace those targets. An agent lagging behind a fast motion is told to stay where it is
  // (no blend, no acceleration limit): at the next step it stops, whereas the old command's
  // target ahead of it would send it on at full speed.
  CrowdSimDef def;
  def.max_accel = std::numeric_limits<double>::infinity();
  def.jitter = 0;
  CrowdSim sim(def);
  const int a = sim.add_agent({0, 0});
  const auto run = make_motion({[](double u) { return gauss({10.0 * u, 0}, 0.5); }}, {1.0}, 5, 2.0);
  const auto stay = make_motion({[](double) { return gauss({0, 0}, 0.5); }}, {1.0}, 1, 2.0);
  CommandParams cp;
  cp.blend_time = 0;
  REQUIRE(sim.command({a}, run, cp).ok());
  for (int s = 0; s < 30; ++s) sim.step(1.0 / 60);
  REQUIRE(sim::length(sim.targets()[a] - sim.positions()[a]) > 1.0);  // it lags behind
  REQUIRE(sim::length(sim.velocities()[a]) > 0.9 * def.max_speed);
  REQUIRE(sim.command({a}, stay, cp).ok());
  const Vec2 p0 = sim.positions()[a];
  sim.step(1.0 / 60);
  CHECK(sim::length(sim.velocities()[a]) < 1e-9);
  CHECK(sim::length(sim.positions()[a] - p0) < 1e-9);
  CHECK(sim::length(sim.targets()[a] - p0) < 1e-9);
}

TEST_CASE("CrowdSim bad input", "[crowd]") {
  SECTION("Should reject a motion with NaN and leave the agents alone") {
    CrowdSim sim;
    auto ids = add_block(sim, 3, 1.0, {0, 0});
    auto bad = make_motion({[](double u) { return gauss({u, 0}, 0.5); }}, {1.0}, 4, 2.0);
    bad.groups[0].steps[2].mean.x = std::nan("");
    const auto before = sim.targets();
    CHECK_FALSE(sim.command(ids, bad, CommandParams{}).ok());
    auto bad2 = make_motion({[](double u) { return gauss({u, 0}, 0.5); }}, {1.0}, 4, 2.0);
    bad2.groups[0].steps[1].cov.xy = std::numeric_limits<double>::infinity();
    CHECK_FALSE(sim.command(ids, bad2, CommandParams{}).ok());
    auto bad3 = make_motion({[](double u) { return gauss({u, 0}, 0.5); }}, {1.0}, 4, 2.0);
    bad3.groups[0].steps[1].cov = Mat2{1, 2, 1};  // not positive definite
    CHECK_FALSE(sim.command(ids, bad3, CommandParams{}).ok());
    auto bad4 = make_motion({[](double u) { return gauss({u, 0}, 0.5); }}, {0.5}, 4, 2.0);
    CHECK_FALSE(sim.command(ids, bad4, CommandParams{}).ok());  // weights do not sum to 1
    auto bad5 = make_motion({[](double u) { return gauss({u, 0}, 0.5); }}, {1.0}, 4, 0.0);
    CHECK_FALSE(sim.command(ids, bad5, CommandParams{}).ok());  // zero duration
    const auto good = make_motion({[](double u) { return gauss({u, 0}, 0.5); }}, {1.0}, 4, 2.0);
    CHECK_FALSE(sim.command({0, 0}, good, CommandParams{}).ok());   // duplicate agent
    CHECK_FALSE(sim.command({0, 99}, good, CommandParams{}).ok());  // out of range
    for (int s = 0; s < 30; ++s) sim.step(1.0 / 30);
    for (int i : ids) CHECK(sim.targets()[i] == before[i]);
    CHECK(sim.agent_groups()[0] == -1);
  }

  SECTION("Should keep one agent and coincident agents finite") {
    CrowdSim one;
    one.add_agent({1, 1});
    const auto m = make_motion({[](double u) {
                                 return gauss({3.0 * u, 0}, 1e-9 + 0.5 * u);
                               }},
                               {1.0}, 4, 2.0);
    REQUIRE(one.command({0}, m, CommandParams{}).ok());
    for (int s = 0; s < 200; ++s) one.step(1.0 / 60);
    CHECK(all_finite(one));

    CrowdSim pile;
    std::vector<int> ids;
    for (int i = 0; i < 100; ++i) ids.push_back(pile.add_agent({2, 2}));
    const auto grow = make_motion({[](double u) {
                                    return gauss({0, 0}, 0.01 + 2.0 * u);
                                  }},
                                  {1.0}, 4, 2.0);
    REQUIRE(pile.command(ids, grow, CommandParams{}).ok());
    for (int s = 0; s < 600; ++s) pile.step(1.0 / 60);
    CHECK(all_finite(pile));
    // ORCA pushes them apart.
    CHECK(sim::min_pair_distance(pile.positions(), 1.0) > 0.3);
  }

  SECTION("Should ignore zero/negative/NaN dt and clamp a huge dt") {
    CrowdSimDef def;
    CrowdSim sim(def);
    sim.add_agent({0, 0});
    sim.add_agent({0.1, 0});
    sim.set_goal(0, {10, 0});
    sim.step(0.0);
    sim.step(-1.0);
    sim.step(std::nan(""));
    CHECK(sim.time() == 0.0);
    sim.step(1e9);
    CHECK(sim.time() <= def.max_frame + 1e-9);
    CHECK(all_finite(sim));
    sim.add_agent({std::nan(""), 1});  // NaN position never enters
    CHECK(all_finite(sim));
  }
}
