// test_reorder.cpp - the crowd's spatial reordering (CrowdSimDef::reorder_min_agents): agents
// move in memory, their public ids and everything read through them do not.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <vector>

#include "sim/crowd.h"

using sim::CrowdSim;
using sim::CrowdSimDef;
using sim::Vec2;

namespace {

// n agents added in an order that scatters space over the ids (a sunflower spiral, as the
// scenes spawn), each sent to the point mirrored through the origin and rotated a little.
struct Crowd {
  std::vector<Vec2> start, goal;
};
Crowd spiral(int n) {
  Crowd c;
  for (int i = 0; i < n; ++i) {
    const double r = 1.1 * std::sqrt(i + 0.5), a = i * 2.399963229728653;
    const Vec2 p{r * std::cos(a), r * std::sin(a)};
    c.start.push_back(p);
    c.goal.push_back({-p.y * 0.3 - p.x, p.x * 0.3 - p.y});
  }
  return c;
}

std::vector<Vec2> run(const Crowd& c, int min_agents, int steps, CrowdSim* keep = nullptr) {
  CrowdSimDef def;
  def.reorder_min_agents = min_agents;
  CrowdSim local(def);
  CrowdSim& sim = keep ? *keep : local;
  for (const Vec2& p : c.start) sim.add_agent(p);
  for (int i = 0; i < static_cast<int>(c.goal.size()); ++i) sim.set_goal(i, c.goal[i]);
  for (int s = 0; s < steps; ++s) sim.step(1.0 / 60);
  return sim.positions();
}

}  // namespace

TEST_CASE("CrowdSim spatial reorder keeps public ids", "[crowd][reorder]") {
  const int n = 2500;
  const Crowd c = spiral(n);
  CrowdSimDef def;
  def.reorder_min_agents = 2;  // reorder from the first period on
  CrowdSim sim(def);
  for (const Vec2& p : c.start) REQUIRE(sim.add_agent(p) == static_cast<int>(&p - c.start.data()));
  for (int i = 0; i < n; ++i) {
    sim.set_goal(i, c.goal[i]);
    sim.set_squad(i, 1000 + i);
  }
  // Step past several reorders; every public agent keeps its own goal and squad, and moves
  // continuously (no agent jumps to another's place when the arrays are permuted).
  std::vector<Vec2> prev = sim.positions();
  double worst_jump = 0;
  for (int s = 0; s < 200; ++s) {
    sim.step(1.0 / 60);
    const std::vector<Vec2>& p = sim.positions();
    REQUIRE(static_cast<int>(p.size()) == n);
    for (int i = 0; i < n; ++i) worst_jump = std::max(worst_jump, sim::length(p[i] - prev[i]));
    prev = p;
  }
  // max_speed 1.6 m/s over 1/60 s, plus the separation pushes: far below the agents' spacing.
  CHECK(worst_jump < 0.2);
  for (int i = 0; i < n; ++i) {
    REQUIRE(sim.squads()[i] == 1000 + i);
    REQUIRE(sim.targets()[i] == c.goal[i]);
  }
  // Neighbours are reported by public id: each is within neighbour range of the agent.
  int checked = 0;
  for (int i = 0; i < n; i += 97) {
    for (int j : sim.last_neighbors(i)) {
      REQUIRE(j >= 0);
      REQUIRE(j < n);
      REQUIRE(j != i);
      // (the neighbours of the last sub-step's start, which is at most one step away)
      CHECK(sim::length(sim.positions()[j] - sim.positions()[i]) < def.neighbor_dist + 0.1);
      ++checked;
    }
  }
  CHECK(checked > 50);
  // Agents added after a reorder get the next public id and their own state.
  const int extra = sim.add_agent({500, 500});
  CHECK(extra == n);
  sim.set_goal(extra, {505, 500});
  for (int s = 0; s < 400; ++s) sim.step(1.0 / 60);
  CHECK(sim::length(sim.positions()[extra] - Vec2(505, 500)) < 0.3);
  CHECK(sim.targets()[0] == c.goal[0]);
}

TEST_CASE("CrowdSim spatial reorder: same input, same bits", "[crowd][reorder]") {
  const Crowd c = spiral(2500);
  const std::vector<Vec2> a = run(c, 2, 150), b = run(c, 2, 150);
  REQUIRE(a.size() == b.size());
  CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec2)) == 0);
  // And the crowd gets where it was sent whether it is reordered or not (the order of ties
  // differs, so not the same bits): the mean distance to the goals matches within 5 %.
  const std::vector<Vec2> r = run(c, 2, 1500), u = run(c, 1 << 30, 1500);
  double dr = 0, du = 0;
  for (size_t i = 0; i < r.size(); ++i) {
    dr += sim::length(r[i] - c.goal[i]);
    du += sim::length(u[i] - c.goal[i]);
  }
  dr /= r.size();
  du /= u.size();
  INFO("mean distance to goal: reordered " << dr << " m, not " << du << " m");
  CHECK(std::fabs(dr - du) <= 0.05 * du + 0.05);
}
