// test_graph_layout.cpp - the shared geometry of the boxing skill-graph pictures (used by the
// cairo figures and the boxing viewer): curve helpers, PCA layout, spreading.
#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "mocap/graph_layout.h"

using mocap::Point2;

TEST_CASE("graph_layout curve helpers", "[boxing][layout]") {
  const Point2 a{0, 0}, c{1, 2}, b{2, 0};
  SECTION("Should interpolate the end points and the quadratic midpoint") {
    CHECK(mocap::bezier2(a, c, b, 0).x == Approx(0));
    CHECK(mocap::bezier2(a, c, b, 1).x == Approx(2));
    CHECK(mocap::bezier2(a, c, b, 0.5).y == Approx(1));  // 0.25*0 + 0.5*2 + 0.25*0
    CHECK(mocap::bezier3(a, c, c, b, 0.5).y == Approx(1.5));
  }
  SECTION("Should measure the distance to a segment, clamped at its ends") {
    CHECK(mocap::seg_dist({1, 1}, a, b) == Approx(1));
    CHECK(mocap::seg_dist({3, 0}, a, b) == Approx(1));
    CHECK(mocap::seg_dist({-3, 4}, a, b) == Approx(5));
    CHECK(mocap::seg_dist({1, 1}, a, a) == Approx(std::sqrt(2.0)));  // degenerate segment
  }
}

TEST_CASE("graph_layout PCA and spreading", "[boxing][layout]") {
  SECTION("Should put the main direction of variation on x, normalised to [-1, 1]") {
    std::vector<Eigen::VectorXd> v;
    for (int i = 0; i < 9; ++i) {
      Eigen::VectorXd x(3);
      x << 10.0 * (i - 4), 0.5 * ((i % 3) - 1), 7.0;  // wide along axis 0, narrow along axis 1
      v.push_back(x);
    }
    const auto p = mocap::pca2(v);
    REQUIRE(p.size() == v.size());
    double mx = 0, my = 0;
    for (const auto& q : p) {
      mx = std::max(mx, std::fabs(q.x));
      my = std::max(my, std::fabs(q.y));
    }
    CHECK(mx == Approx(1.0));
    CHECK(my < 0.05);
    CHECK(std::fabs(p[0].x - p[8].x) == Approx(2.0));
  }
  SECTION("Should leave no two points closer than the minimum distance") {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.2, 0.2);
    std::vector<Point2> pts(12);
    for (auto& q : pts) q = {u(rng), u(rng)};
    pts[5] = pts[4];  // coincident points must separate too
    mocap::spread(&pts, 0.3);
    double best = 1e9;
    for (size_t i = 0; i < pts.size(); ++i)
      for (size_t j = i + 1; j < pts.size(); ++j)
        best = std::min(best, std::hypot(pts[i].x - pts[j].x, pts[i].y - pts[j].y));
    CHECK(best >= 0.3 * 0.98);
    for (const auto& q : pts) CHECK(std::isfinite(q.x + q.y));
  }
  SECTION("Should handle empty and one-point inputs") {
    CHECK(mocap::pca2({}).empty());
    std::vector<Eigen::VectorXd> one{Eigen::VectorXd::Ones(4)};
    const auto p = mocap::pca2(one);
    REQUIRE(p.size() == 1);
    CHECK(std::isfinite(p[0].x + p[0].y));
  }
}
