// test_scenes.cpp - the game's scenes: well-formed, spawns outside obstacles, zones count, the
// objective zones have room for the crowd, the long wall needs a route round it.
#include <catch2/catch.hpp>
#include <set>

#include "content/scenes.h"
#include "polygon_util.h"
#include "sim/nav.h"

using test_util::inside;
using test_util::signed_area;

TEST_CASE("The six scenes exist and are well formed", "[scenes]") {
  std::set<std::string> names;
  for (const auto& s : content::scenes()) names.insert(s.name);
  for (const char* n : {"open_field", "canyon", "forest", "two_gates", "u_wall", "far_bank"}) {
    INFO(n);
    CHECK(names.count(n) == 1);
    REQUIRE(content::find_scene(n) != nullptr);
  }
  CHECK(content::find_scene("nowhere") == nullptr);
  for (const auto& s : content::scenes()) {
    INFO(s.name);
    CHECK_FALSE(s.title.empty());
    CHECK_FALSE(s.tutorial.empty());
    CHECK(s.world_min.x < s.world_max.x);
    CHECK(s.world_min.y < s.world_max.y);
    CHECK_FALSE(s.obstacles.empty());
    CHECK_FALSE(s.zones.empty());
    REQUIRE_FALSE(s.objectives.empty());
    for (const auto& o : s.obstacles) CHECK(signed_area(o.vertices) > 0);  // CCW
    for (const auto& z : s.zones) {
      CHECK(signed_area(z.polygon) > 0);
      // Zones are reachable: their centre is not inside an obstacle.
      sim::Vec2 c;
      for (const auto& p : z.polygon) c += p;
      c = c / static_cast<double>(z.polygon.size());
      for (const auto& o : s.obstacles) CHECK_FALSE(inside(c, o.vertices));
    }
    for (const auto& ob : s.objectives) {
      CHECK(ob.time_limit > 0);
      CHECK(ob.fraction > 0);
      CHECK(ob.fraction <= 1);
      for (int z : ob.zones) CHECK((z >= 0 && z < static_cast<int>(s.zones.size())));
    }
    CHECK(s.default_agents >= 20);
    CHECK(s.default_agents <= 5000);
  }
  SECTION("Should make two_gates need a split: two zones held at once") {
    const auto* s = content::find_scene("two_gates");
    CHECK(s->objectives[0].each_zone);
    CHECK(s->objectives[0].zones.size() == 2);
  }
}

TEST_CASE("Spawn positions are outside obstacles, inside the world and spaced", "[scenes]") {
  for (const auto& s : content::scenes()) {
    for (int n : {1, 50, s.default_agents, 2000}) {
      INFO(s.name << " " << n);
      const auto p = content::spawn_positions(s, n, 7);
      REQUIRE(p.size() == static_cast<size_t>(n));
      for (const auto& q : p) {
        CHECK(q.x > s.world_min.x);
        CHECK(q.x < s.world_max.x);
        CHECK(q.y > s.world_min.y);
        CHECK(q.y < s.world_max.y);
        for (const auto& o : s.obstacles) REQUIRE_FALSE(inside(q, o.vertices));
      }
      if (n <= 200) {
        double m = 1e9;
        for (size_t i = 0; i < p.size(); ++i)
          for (size_t j = i + 1; j < p.size(); ++j) m = std::min(m, sim::length(p[i] - p[j]));
        if (n > 1) CHECK(m > 0.6);
      }
    }
    CHECK(content::spawn_positions(s, 30, 1) == content::spawn_positions(s, 30, 1));
  }
}

TEST_CASE("fraction_in_zone counts positions inside a zone", "[scenes]") {
  const auto* s = content::find_scene("open_field");
  REQUIRE(s);
  const auto& z = s->zones[0].polygon;
  sim::Vec2 c;
  for (const auto& p : z) c += p;
  c = c / static_cast<double>(z.size());
  CHECK(content::fraction_in_zone(*s, 0, {c, c, {1000, 1000}, c}) == Approx(0.75));
  CHECK(content::fraction_in_zone(*s, 0, {}) == 0);
  const auto spawn = content::spawn_positions(*s, 40, 1);
  CHECK(content::fraction_in_zone(*s, 0, spawn) == 0);  // the crowd starts outside the goal
}

TEST_CASE("Objective zones have room for the default crowd and for 500 people", "[scenes]") {
  // 2 people per m^2 (the benchmark's end formation) plus 20 % for the ones at the edges.
  constexpr double kPerM2 = 2.0, kHeadroom = 1.2;
  for (const auto& s : content::scenes()) {
    const int n = std::max(500, s.default_agents);
    for (const auto& ob : s.objectives) {
      INFO(s.name << ": " << ob.text);
      if (ob.each_zone) {
        for (int z : ob.zones) {
          const double need = kHeadroom * n / static_cast<double>(ob.zones.size()) / kPerM2;
          INFO(s.zones[z].name);
          CHECK(signed_area(s.zones[z].polygon) >= need);
        }
      } else {
        double area = 0;
        for (int z : ob.zones) area += signed_area(s.zones[z].polygon);
        CHECK(area >= kHeadroom * n / kPerM2);
      }
    }
  }
}

TEST_CASE("The long wall: the straight way is blocked and the route goes round the U", "[scenes]") {
  const auto* s = content::find_scene("u_wall");
  REQUIRE(s);
  sim::NavMesh nav;
  sim::NavMeshDef def;
  def.agent_radius = 0.3;
  REQUIRE(nav.build(s->obstacles, s->world_min, s->world_max, def));
  const auto& z = s->zones[0].polygon;
  sim::Vec2 goal;
  for (const auto& p : z) goal += p;
  goal = goal / static_cast<double>(z.size());
  const sim::Vec2 from = s->spawn_center;
  CHECK_FALSE(nav.straight_walkable(from, goal));
  sim::NavRoute r;
  REQUIRE(nav.route(from, goal, &r));
  CHECK(r.reachable);
  CHECK_FALSE(r.end_moved);
  const double straight = sim::length(goal - from);
  INFO("route " << r.length << " m, straight " << straight << " m");
  CHECK(r.length > 1.8 * straight);
  // It leaves the U through its open (west) end: some corner lies west of the arms' ends.
  double west = 1e9;
  for (const auto& p : r.points) west = std::min(west, p.x);
  CHECK(west < -11.5);
}
