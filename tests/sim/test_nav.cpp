// test_nav.cpp - behaviour of sim::NavMesh: the walkable area keeps the agent radius off every
// wall, routes go round obstacles and through passes, corridor widths match the geometry,
// and bad scenes give clear messages.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "sim/crowd.h"
#include "sim/nav.h"
#include "sim_test_util.h"

using sim::NavBuildReport;
using sim::NavMesh;
using sim::NavMeshDef;
using sim::NavRoute;
using sim::Obstacle;
using sim::Vec2;

using sim_test::rect;
using sim_test::wall_with_gap;

namespace {

bool crosses_wall_outside_gap(const std::vector<Vec2>& pts, double gap) {
  for (size_t k = 0; k + 1 < pts.size(); ++k) {
    const Vec2 a = pts[k], b = pts[k + 1];
    for (double u = 0; u <= 1; u += 0.01) {
      const Vec2 p = a + (b - a) * u;
      if (std::fabs(p.x) < 1 && std::fabs(p.y) > gap / 2) return true;
    }
  }
  return false;
}

}  // namespace

TEST_CASE("nav: an open rectangle is one island whose area excludes the agent radius") {
  NavMesh nav;
  NavBuildReport rep;
  REQUIRE(nav.build({}, {-10, -5}, {10, 5}, NavMeshDef(), &rep));
  CHECK(nav.ready());
  CHECK(rep.islands == 1);
  CHECK(rep.warnings.empty());
  // (20 - 0.6) x (10 - 0.6) within a cell or two of erosion.
  CHECK(rep.walkable_area == Approx(19.4 * 9.4).epsilon(0.03));
}

TEST_CASE(
    "nav: nearest walkable point of a point inside an obstacle lies outside it by the radius") {
  NavMesh nav;
  REQUIRE(nav.build({rect(-2, -2, 2, 2)}, {-10, -10}, {10, 10}));
  Vec2 q;
  REQUIRE(nav.nearest_walkable({1.5, 0.2}, &q));
  CHECK(q.x >= 2 + 0.3 - 0.05);
  CHECK(q.x <= 2 + 0.3 + 0.25);
  CHECK(std::fabs(q.y - 0.2) < 0.3);
  CHECK_FALSE(nav.walkable({0, 0}));
  CHECK(nav.walkable({5, 5}));
}

TEST_CASE("nav: a route goes through the gap of a wall, not through the wall") {
  NavMesh nav;
  REQUIRE(nav.build(wall_with_gap(3), {-20, -10}, {20, 10}));
  NavRoute r;
  REQUIRE(nav.route({-10, 6}, {10, 6}, &r));
  CHECK(r.reachable);
  CHECK_FALSE(r.end_moved);
  REQUIRE(r.points.size() >= 3);  // start, the gap's corners, end
  CHECK(length(r.points.front() - Vec2(-10, 6)) < 0.05);
  CHECK(length(r.points.back() - Vec2(10, 6)) < 0.05);
  CHECK_FALSE(crosses_wall_outside_gap(r.points, 3));
  // Longer than the straight 20 m: down to the gap at y ~ 1.2 and back up.
  CHECK(r.length > 2 * std::hypot(9.0, 6 - 1.2) - 0.5);
  CHECK(r.length < 2 * std::hypot(11.0, 6.0));
  CHECK_FALSE(nav.straight_walkable({-10, 6}, {10, 6}));
  CHECK(nav.straight_walkable({-10, 0}, {10, 0}));
}

TEST_CASE("nav: corridor width through a 4 m gap is 4 m, and wide open elsewhere") {
  NavMesh nav;
  REQUIRE(nav.build(wall_with_gap(4), {-20, -10}, {20, 10}));
  const auto samples = nav.corridor({{-10, 0}, {10, 0}}, 0.5, 30);
  REQUIRE(samples.size() == 41);
  double min_w = 1e9, w_open = 0;
  for (const auto& c : samples) {
    min_w = std::min(min_w, c.width(0.3));
    if (std::fabs(c.p.x + 8) < 1e-9) w_open = c.width(0.3);
  }
  CHECK(min_w == Approx(4.0).margin(0.25));
  CHECK(w_open == Approx(20.0).margin(0.3));  // the world's full height
}

TEST_CASE("nav: a destination inside an obstacle goes to the nearest walkable point, and says so") {
  NavMesh nav;
  REQUIRE(nav.build({rect(5, -3, 9, 3)}, {-20, -10}, {20, 10}));
  NavRoute r;
  REQUIRE(nav.route({-10, 0}, {7, 0.5}, &r));
  CHECK(r.end_moved);
  CHECK(r.reachable);
  CHECK(r.note.find("not walkable") != std::string::npos);
  CHECK_FALSE(sim::point_in_obstacle(rect(5, -3, 9, 3), r.points.back()));
}

TEST_CASE("nav: a destination off the map goes to the nearest walkable point at the edge") {
  NavMesh nav;
  REQUIRE(nav.build({}, {-10, -10}, {10, 10}));
  NavRoute r;
  REQUIRE(nav.route({0, 0}, {50, 0}, &r));
  CHECK(r.end_moved);
  CHECK(r.points.back().x == Approx(10 - 0.3).margin(0.15));
}

TEST_CASE(
    "nav: islands are reported, and a route to another island ends at the nearest reachable "
    "point") {
  NavMesh nav;
  NavBuildReport rep;
  // A wall right across the world: two islands.
  REQUIRE(nav.build({rect(-1, -10, 1, 10)}, {-20, -10}, {20, 10}, NavMeshDef(), &rep));
  CHECK(rep.islands == 2);
  REQUIRE_FALSE(rep.warnings.empty());
  CHECK(rep.warnings[0].find("2 islands") != std::string::npos);
  NavRoute r;
  REQUIRE(nav.route({-10, 2}, {10, 2}, &r));
  CHECK_FALSE(r.reachable);
  CHECK(r.note.find("cannot reach") != std::string::npos);
  CHECK(r.points.back().x < -1);
  CHECK(r.points.back().x > -1.6);  // against the wall, the radius off it
}

TEST_CASE("nav: a world covered by obstacles has no walkable area") {
  NavMesh nav;
  const sim::Status st = nav.build({rect(-11, -11, 11, 11)}, {-10, -10}, {10, 10});
  CHECK_FALSE(st);
  CHECK(st.message().find("no walkable area") != std::string::npos);
  CHECK_FALSE(nav.ready());
  Vec2 q;
  CHECK_FALSE(nav.nearest_walkable({0, 0}, &q));
}

TEST_CASE("nav: a self-intersecting obstacle is rejected with its index") {
  NavMesh nav;
  const Obstacle bowtie{{{0, 0}, {4, 4}, {4, 0}, {0, 2}}};
  const sim::Status st = nav.build({rect(5, 5, 6, 6), bowtie}, {-10, -10}, {10, 10});
  CHECK_FALSE(st);
  CHECK(st.message().find("obstacle 1") != std::string::npos);
  CHECK(st.message().find("self-intersecting") != std::string::npos);
}

TEST_CASE("nav: overlapping obstacles build, with a warning naming both") {
  NavMesh nav;
  NavBuildReport rep;
  REQUIRE(nav.build({rect(0, 0, 3, 3), rect(2, 2, 5, 5), rect(8, 8, 9, 9)}, {-10, -10}, {10, 10},
                    NavMeshDef(), &rep));
  REQUIRE(rep.warnings.size() == 1);
  CHECK(rep.warnings[0].find("obstacles 0 and 1 overlap") != std::string::npos);
}

TEST_CASE("nav: a non-finite vertex and a bad world rectangle are rejected") {
  NavMesh nav;
  CHECK_FALSE(nav.build({Obstacle{{{0, 0}, {NAN, 1}, {1, 1}}}}, {-10, -10}, {10, 10}));
  const sim::Status st = nav.build({}, {10, -10}, {-10, 10});
  CHECK_FALSE(st);
  CHECK(st.message().find("world rectangle") != std::string::npos);
  CHECK_FALSE(nav.build({}, {-10, -10}, {10, 10}, NavMeshDef{0.0}));
}

TEST_CASE("nav: rebuilding with new obstacles replaces the mesh") {
  NavMesh nav;
  REQUIRE(nav.build({}, {-20, -10}, {20, 10}));
  CHECK(nav.straight_walkable({-10, 0}, {10, 0}));
  REQUIRE(nav.build({rect(-1, -5, 1, 5)}, {-20, -10}, {20, 10}));
  CHECK_FALSE(nav.straight_walkable({-10, 0}, {10, 0}));
  NavRoute r;
  REQUIRE(nav.route({-10, 0}, {10, 0}, &r));
  CHECK(r.points.size() >= 3);
}

TEST_CASE("nav: a concave obstacle (a U) is blocked inside, open in its mouth") {
  NavMesh nav;
  // A U opening to +x: walls 1 m thick round a 6 x 6 pocket.
  const Obstacle u{{{0, 0}, {8, 0}, {8, 1}, {1, 1}, {1, 7}, {8, 7}, {8, 8}, {0, 8}}};
  REQUIRE(nav.build({u}, {-10, -10}, {20, 20}));
  CHECK(nav.walkable({4, 4}));          // in the pocket
  CHECK_FALSE(nav.walkable({0.5, 4}));  // in the U's back wall
  NavRoute r;
  REQUIRE(nav.route({4, 4}, {-5, 4}, &r));  // out through the mouth and round
  CHECK(r.reachable);
  CHECK(r.length > 9 + 2 * 3);
}

TEST_CASE("nav: small obstacles are posts: the wall corridor looks past them, corridor stops") {
  // A post of radius 1 on the route, a long wall to its north.
  std::vector<Obstacle> obs = {rect(-10, 6, 10, 8)};
  Obstacle post;
  for (int k = 0; k < 8; ++k)
    post.vertices.push_back({std::cos(k * 0.785398) + 2, std::sin(k * 0.785398) + 2});
  obs.push_back(post);
  NavMesh nav;
  REQUIRE(nav.build(obs, {-20, -10}, {20, 10}));
  REQUIRE(nav.posts().size() == 1);
  CHECK(nav.posts()[0].centre.x == Approx(2));
  CHECK(nav.posts()[0].centre.y == Approx(2));
  CHECK(nav.posts()[0].radius == Approx(1));
  // Across x = 2, from y = 0 northward: the post at y = 1 .. 3 (centres stop 0.3 m before
  // it), the wall at y = 6.
  const auto full = nav.corridor({{2, 0}, {2.5, 0}}, 0.5, 30);
  const auto walls = nav.wall_corridor({{2, 0}, {2.5, 0}}, 0.5, 30);
  REQUIRE(full.size() == walls.size());
  CHECK(full[0].left == Approx(0.7).margin(0.2));
  CHECK(walls[0].left == Approx(5.7).margin(0.2));
  CHECK(walls[0].right == Approx(full[0].right).margin(1e-6));  // nothing south but the edge

  sim::NavMeshDef no_posts;
  no_posts.post_size = 0;
  REQUIRE(nav.build(obs, {-20, -10}, {20, 10}, no_posts));
  CHECK(nav.posts().empty());
  CHECK(nav.wall_corridor({{2, 0}, {2.5, 0}}, 0.5, 30)[0].left == Approx(0.7).margin(0.2));
  no_posts.post_size = -1;
  const sim::Status bad = nav.build(obs, {-20, -10}, {20, 10}, no_posts);
  CHECK_FALSE(bad);
  CHECK(bad.message().find("post_size") != std::string::npos);
}
