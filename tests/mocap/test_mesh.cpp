// test_mesh.cpp - Delaunay edges, interaction meshes, canonical placement.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "mocap/emd.h"
#include "mocap/mesh.h"

namespace mi = mocap::interaction;

namespace {
mi::Pose random_pose(std::mt19937& rng, double x0) {
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  mi::Pose p(8);
  for (auto& v : p) v = mi::Vec3(x0 + u(rng), 1.3 + u(rng), u(rng));
  return p;
}
mi::Vec3 rot_y(const mi::Vec3& v, double a) {
  return {std::cos(a) * v.x() + std::sin(a) * v.z(), v.y(),
          -std::sin(a) * v.x() + std::cos(a) * v.z()};
}
}  // namespace

TEST_CASE("Delaunay edges of a tetrahedron and of degenerate point sets", "[mesh]") {
  std::vector<mi::Vec3> tet = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  int dim = 0;
  CHECK(mi::delaunay_edges(tet, &dim).size() == 6);
  CHECK(dim == 3);
  SECTION("Should give the 2-D triangulation for coplanar points") {
    std::vector<mi::Vec3> sq = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1.1, 0}};
    const auto e = mi::delaunay_edges(sq, &dim);
    CHECK(dim == 2);
    CHECK(e.size() == 5);  // 4 sides + 1 diagonal
  }
  SECTION("Should give the chain for collinear points") {
    std::vector<mi::Vec3> line = {{0, 0, 0}, {2, 0, 0}, {1, 0, 0}};
    const auto e = mi::delaunay_edges(line, &dim);
    CHECK(dim == 1);
    CHECK(e.size() == 2);
  }
  SECTION("Should merge duplicates") {
    std::vector<mi::Vec3> dup = {{0, 0, 0}, {0, 0, 0}, {1, 0, 0}};
    const auto e = mi::delaunay_edges(dup, &dim);
    REQUIRE(e.size() == 1);
    CHECK(e[0] == std::array<int, 2>{0, 2});
  }
}

TEST_CASE("Interaction meshes keep only A-B edges and are placement invariant", "[mesh]") {
  std::mt19937 rng(4);
  const mi::Skeleton& sk = mi::butepage_skeleton();
  const mi::Pose a = random_pose(rng, -0.5), b = random_pose(rng, 0.5);
  mi::MeshOptions o;
  const mi::FrameMesh m = mi::build_frame_mesh(a, b, sk, o);
  REQUIRE(!m.edges.empty());
  CHECK(m.delaunay_dimension == 3);
  for (const auto& e : m.edges) CHECK(e.pa.x() < e.pb.x() + 0.6);  // A side to B side
  // The same pair moved and turned about the vertical axis gives the same mesh.
  mi::Pose a2 = a, b2 = b;
  for (mi::Pose* p : {&a2, &b2})
    for (auto& v : *p) v = rot_y(v, 1.1) + mi::Vec3(3, 0.0, -2);
  const mi::FrameMesh m2 = mi::build_frame_mesh(a2, b2, sk, o);
  REQUIRE(m2.edges.size() == m.edges.size());
  for (size_t i = 0; i < m.edges.size(); ++i) {
    CHECK((m.edges[i].pa - m2.edges[i].pa).norm() < 1e-9);
    CHECK((m.edges[i].pb - m2.edges[i].pb).norm() < 1e-9);
  }
  // Swapping the people gives the mirrored (180 degree) mesh: frame distance 0.
  const mi::FrameMesh ms = mi::build_frame_mesh(b, a, sk, o);
  mi::FrameDistanceOptions fo;
  const auto s1 = mi::make_signature(mi::swap_mesh(m), fo), s2 = mi::make_signature(ms, fo);
  CHECK(mi::frame_distance(s1, s2, fo) == Approx(0).margin(1e-9));
}

TEST_CASE("Degenerate frames still give a mesh", "[mesh]") {
  const mi::Skeleton& sk = mi::butepage_skeleton();
  mi::Pose a(8), b(8);
  for (int j = 0; j < 8; ++j) {  // everything in the plane z = 0
    a[j] = mi::Vec3(-0.5 + 0.01 * j, 1.0 + 0.1 * j, 0);
    b[j] = mi::Vec3(0.5 - 0.01 * j, 1.0 + 0.1 * j, 0);
  }
  mi::FrameMesh m = mi::build_frame_mesh(a, b, sk, {});
  CHECK(m.delaunay_dimension == 2);
  CHECK(!m.edges.empty());
  // All points at one place: one fallback edge.
  mi::Pose z(8, mi::Vec3(1, 1, 1));
  m = mi::build_frame_mesh(z, z, sk, {});
  CHECK(m.edges.size() == 1);
}

TEST_CASE("Points are sampled along bones with their body parts", "[mesh]") {
  const mi::Skeleton& sk = mi::butepage_skeleton();
  mi::Pose p(8, mi::Vec3::Zero());
  p[6] = mi::Vec3(1, 0, 0);  // right hand
  std::vector<mi::Vec3> pts;
  std::vector<mi::BodyPart> parts;
  mi::MeshOptions o;
  o.samples_per_bone = 2;
  mi::sample_points(p, sk, o, &pts, &parts);
  CHECK(pts.size() == 8 + 2 * sk.bones.size());
  // Bone 5 is r_elbow -> r_hand; its samples are at 1/3 and 2/3 and labelled right hand.
  CHECK(pts[8 + 2 * 5].x() == Approx(1.0 / 3));
  CHECK(parts[8 + 2 * 5] == mi::BodyPart::RightHand);
}
