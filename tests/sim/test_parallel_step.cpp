// test_parallel_step.cpp - the crowd step on several threads (CrowdSimDef::threads) gives the
// same bits as on one: the circle benchmark's pinned hashes, and a routed crowd with spatial
// reordering and re-planning agents.
#include <catch2/catch.hpp>
#include <cstring>
#include <memory>
#include <numeric>
#include <vector>

#include "content/circle_scenario.h"
#include "sim/crowd.h"
#include "sim/nav.h"
#include "sim_test_util.h"

using sim::CrowdSim;
using sim::CrowdSimDef;
using sim::Obstacle;
using sim::Vec2;

using sim_test::rect;

namespace {

std::uint64_t circle_hash(int agents, int steps, int threads) {
  CrowdSimDef def = content::circle_def();
  def.threads = threads;
  CrowdSim sim(def);
  for (int i = 0; i < agents; ++i) {
    const Vec2 p = content::circle_start(agents, i);
    sim.add_agent(p);
    sim.set_goal(i, p * -1.0);
  }
  for (int k = 0; k < steps; ++k) sim.step(content::kCircleDt);
  return content::position_hash(sim.positions());
}

struct RoutedRun {
  std::vector<Vec2> pos, vel;
  std::vector<std::vector<Vec2>> routes;  // each group's route
  long replans = 0;
};

// 1,600 agents in a 40 x 40 block sent in three groups (routed at once) through a 4 m gap in a
// wall, plus one agent of the command trapped in a pocket that opens away from its target (it
// has to re-plan); reordered in memory from 512 agents on.
RoutedRun routed_run(int threads, const std::shared_ptr<const sim::NavMesh>& nav,
                     const std::vector<Obstacle>& obs) {
  CrowdSimDef def;
  def.threads = threads;
  def.stuck_time = 1.0;
  def.reorder_min_agents = 512;
  CrowdSim sim(def);
  sim.set_obstacles(obs);
  sim.set_navmesh(nav);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) sim.add_agent({-25 + (x - 19.5) * 0.8, (y - 19.5) * 0.8});
  sim.add_agent({-49.2, 4.5});
  std::vector<int> all(sim.num_agents());
  std::iota(all.begin(), all.end(), 0);
  sim::CrowdMotion m;
  m.steps = 2;
  m.duration = 20;
  for (int k = 0; k < 3; ++k) {
    sim::MotionGroup g;
    g.weight = 1.0 / 3;
    g.steps = {sim::Gaussian2{{0, (k - 1) * 0.8}, {0.2, 0, 0.2}},
               sim::Gaussian2{{3, (k - 1) * 0.8}, {0.2, 0, 0.2}}};
    m.groups.push_back(g);
  }
  REQUIRE(sim.command(all, m, sim::CommandParams()));
  RoutedRun out;
  for (const sim::GroupRouteInfo& r : sim.last_routes()) {
    REQUIRE(r.routed);
    out.routes.push_back(r.route.points);
  }
  for (int k = 0; k < 900; ++k) sim.step(1.0 / 60);
  out.pos = sim.positions();
  out.vel = sim.velocities();
  out.replans = sim.replans();
  return out;
}

int differing(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  int n = 0;
  for (size_t i = 0; i < a.size(); ++i) n += std::memcmp(&a[i], &b[i], sizeof(Vec2)) != 0;
  return n;
}

}  // namespace

TEST_CASE("CrowdSim on several threads gives the same bits as on one", "[crowd][threads]") {
  SECTION("Should give the pinned circle hashes on 2 and 3 threads") {
    for (int threads : {2, 3}) {
      for (const auto& [agents, steps] : {std::pair{250, 3653}, std::pair{10000, 500}}) {
        const content::PinnedCircle* pin =
            content::find_pinned_circle(agents, steps, agents < 1000);
        REQUIRE(pin != nullptr);
        INFO(agents << " agents, " << threads << " threads");
        CHECK(circle_hash(agents, steps, threads) == pin->hash);
      }
    }
  }
  SECTION("Should give the same routes, positions, velocities and re-plans for a routed crowd") {
    std::vector<Obstacle> obs = {rect(-1, 2, 1, 30), rect(-1, -30, 1, -2)};
    obs.push_back(rect(-52, 6, -48, 6.5));  // pocket top
    obs.push_back(rect(-52, 2.5, -48, 3));  // pocket bottom
    obs.push_back(rect(-48.5, 3, -48, 6));  // pocket back wall (east)
    auto nav = std::make_shared<sim::NavMesh>();
    REQUIRE(nav->build(obs, {-60, -30}, {60, 30}));
    const RoutedRun one = routed_run(1, nav, obs);
    CHECK(one.replans > 0);
    for (int threads : {2, 4}) {
      INFO(threads << " threads");
      const RoutedRun many = routed_run(threads, nav, obs);
      REQUIRE(many.pos.size() == one.pos.size());
      CHECK(differing(many.pos, one.pos) == 0);
      CHECK(differing(many.vel, one.vel) == 0);
      CHECK(many.replans == one.replans);
      REQUIRE(many.routes.size() == one.routes.size());
      for (size_t g = 0; g < one.routes.size(); ++g) {
        REQUIRE(many.routes[g].size() == one.routes[g].size());
        CHECK(differing(many.routes[g], one.routes[g]) == 0);
      }
    }
  }
  SECTION("Should read 0 threads as one per core and clamp the count to [1, 64]") {
    CrowdSimDef def;
    def.threads = 0;
    CHECK(CrowdSim(def).def().threads >= 1);
    def.threads = 1000;
    CHECK(CrowdSim(def).def().threads == 64);
  }
}
