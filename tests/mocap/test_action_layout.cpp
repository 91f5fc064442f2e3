// test_action_layout.cpp - the action graph's optimised layout (stress majorisation) and the
// arcs' sequence colouring (mocap/graph_layout.h).
#include <Eigen/Geometry>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "mocap/boxing.h"
#include "mocap/graph_layout.h"

namespace {

double dist(mocap::Point2 a, mocap::Point2 b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

// Groups 0..n-1 of one action each, taken in the order `seq` (group ids of consecutive
// actions); T from the consecutive pairs.
mocap::BoxingAnalysis analysis_of_sequence(int n, const std::vector<int>& seq) {
  mocap::BoxingAnalysis a;
  a.groups.resize(n);
  for (size_t k = 0; k < seq.size(); ++k) {
    mocap::Action ac;
    ac.start = static_cast<int>(10 * k);
    ac.end = ac.start + 5;
    ac.group = seq[k];
    a.actions.push_back(ac);
    a.groups[seq[k]].actions.push_back(static_cast<int>(k));
  }
  a.strategy.transitions = Eigen::MatrixXd::Zero(n, n);
  for (size_t k = 0; k + 1 < seq.size(); ++k) a.strategy.transitions(seq[k], seq[k + 1]) += 1;
  a.strategy.transitions /= a.strategy.transitions.sum();
  return a;
}

}  // namespace

TEST_CASE("Stress layout: the stress never rises and a path is laid out straight",
          "[boxing][layout]") {
  // A path 0 - 1 - 2 - 3 with unit edges: shortest-path distances are |i - j|.
  std::vector<std::vector<double>> d(4, std::vector<double>(4, 0));
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) d[i][j] = std::abs(i - j);
  std::vector<mocap::Point2> x = {{0, 0}, {1, 1}, {-1, 1}, {0.5, -1}};  // scrambled start
  double prev = mocap::layout_stress(d, x);
  for (int it = 0; it < 300; ++it) {
    x = mocap::stress_layout(d, x, 1);
    const double s = mocap::layout_stress(d, x);
    CHECK(s <= prev + 1e-12);
    prev = s;
  }
  CHECK(prev < 1e-4);
  CHECK(dist(x[0], x[3]) == Approx(3).epsilon(0.01));
  CHECK(dist(x[0], x[2]) == Approx(2).epsilon(0.01));
}

TEST_CASE("Action graph layout: frequent transitions lie closer, arcs know when they came first",
          "[boxing][layout]") {
  // 0 <-> 1 taken six times, 1 -> 2 and 2 -> 0 once each, 3 reached once from 0 at the end.
  const std::vector<int> seq = {0, 1, 0, 1, 0, 1, 0, 1, 2, 0, 3};
  const mocap::BoxingAnalysis a = analysis_of_sequence(4, seq);
  const mocap::ActionGraphLayout g = mocap::action_graph_layout(a, 900, 800);
  REQUIRE(g.node_px.size() == 4);
  CHECK(dist(g.node_px[0], g.node_px[1]) < dist(g.node_px[1], g.node_px[2]));
  CHECK(dist(g.node_px[0], g.node_px[1]) < dist(g.node_px[0], g.node_px[3]));
  for (size_t i = 0; i < 4; ++i)
    for (size_t j = i + 1; j < 4; ++j)
      CHECK(dist(g.node_px[i], g.node_px[j]) >= g.radius[i] + g.radius[j]);
  // Sequence: (0,1) first at pair 0, (1,0) at 1, (1,2) at 7, (2,0) at 8, (0,3) at 9 (last).
  const std::map<std::pair<int, int>, int> want = {
      {{0, 1}, 0}, {{1, 0}, 1}, {{1, 2}, 7}, {{2, 0}, 8}, {{0, 3}, 9}};
  REQUIRE(g.arcs.size() == want.size());
  for (const auto& arc : g.arcs) {
    INFO(arc.from << " -> " << arc.to);
    REQUIRE(want.count({arc.from, arc.to}) == 1);
    CHECK(arc.first == want.at({arc.from, arc.to}));
    CHECK(arc.sequence == Approx(arc.first / 9.0));
  }
  // Deterministic.
  const mocap::ActionGraphLayout g2 = mocap::action_graph_layout(a, 900, 800);
  for (size_t i = 0; i < 4; ++i) {
    CHECK(g2.node_px[i].x == g.node_px[i].x);
    CHECK(g2.node_px[i].y == g.node_px[i].y);
  }
}

TEST_CASE("Landmarks: one global axis in [-1, 1], an edge's landmarks follow it along the curve",
          "[boxing][layout]") {
  // Seven actions whose peak postures differ only in one joint's rotation about one axis, by
  // angles 0..60 degrees: the global first axis orders them by angle.
  mocap::BoxingAnalysis a;
  const double deg[7] = {0, 10, 20, 30, 40, 50, 60};
  for (int k = 0; k < 7; ++k) {
    mocap::Posture p(3, Eigen::Quaterniond::Identity());
    p[1] = Eigen::Quaterniond(
        Eigen::AngleAxisd(deg[k] * 3.14159265358979 / 180, Eigen::Vector3d::UnitX()));
    a.postures.push_back(p);
    mocap::Action ac;
    ac.start = k;
    ac.end = k;
    ac.peak_frame = k;
    a.actions.push_back(ac);
  }
  const std::vector<double> c = mocap::landmark_coordinates(a);
  REQUIRE(c.size() == 7);
  double mx = 0;
  for (int k = 0; k < 7; ++k) {
    CHECK(c[k] >= -1.0);
    CHECK(c[k] <= 1.0);
    mx = std::max(mx, std::abs(c[k]));
    if (k > 0) CHECK(c[k] > c[k - 1]);  // monotone in the angle (sign fixed: first < 0)
  }
  CHECK(mx == Approx(1.0));
  // An edge of all seven: five landmarks at distinct slots in coordinate order, the extremes
  // at the curve's ends of the stretch.
  mocap::FatEdge e;
  e.actions = {6, 0, 3, 1, 5, 2, 4};
  a.edges.push_back(e);
  const auto l = mocap::edge_landmarks(a, c, 0);
  REQUIRE(l.size() == 5);
  for (size_t i = 0; i < l.size(); ++i) {
    CHECK(l[i].slot == static_cast<int>(i));
    if (i > 0) CHECK(l[i].coord > l[i - 1].coord);
  }
  CHECK(l.front().action == 0);
  CHECK(l.back().action == 6);
  // An edge of one action sits where its coordinate says: the smallest at the first slot.
  mocap::FatEdge one;
  one.actions = {0};
  a.edges.push_back(one);
  const auto l1 = mocap::edge_landmarks(a, c, 1);
  REQUIRE(l1.size() == 1);
  CHECK(l1[0].slot == 0);
  CHECK(mocap::edge_landmarks(a, c, 7).empty());  // no such edge
}
