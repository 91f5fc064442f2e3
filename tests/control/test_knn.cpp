// test_knn.cpp - exact KNN against brute force, approximate recall, edge cases.
#include <catch2/catch.hpp>
#include <random>

#include "control/knn.h"

using namespace control;

namespace {
std::vector<float> random_rows(int n, int dim, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0, 1);
  std::vector<float> v(static_cast<std::size_t>(n) * dim);
  for (auto& x : v) x = g(rng);
  return v;
}
// Points near a low-dimensional manifold embedded in `dim` dimensions (like gesture features:
// smooth trajectories sampled at fixed steps), in clusters.
std::vector<float> manifold_rows(int n, int dim, int latent, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0, 1);
  std::vector<float> mix(static_cast<std::size_t>(latent) * dim);
  for (auto& x : mix) x = g(rng);
  std::vector<float> centres(static_cast<std::size_t>(50) * latent);
  for (auto& x : centres) x = 3 * g(rng);
  std::vector<float> v(static_cast<std::size_t>(n) * dim);
  std::uniform_int_distribution<int> pick(0, 49);
  std::vector<float> z(static_cast<std::size_t>(latent));
  for (int i = 0; i < n; ++i) {
    int c = pick(rng);
    for (int a = 0; a < latent; ++a)
      z[a] = centres[static_cast<std::size_t>(c) * latent + a] + g(rng);
    for (int j = 0; j < dim; ++j) {
      float s = 0.02f * g(rng);
      for (int a = 0; a < latent; ++a) s += z[a] * mix[static_cast<std::size_t>(a) * dim + j];
      v[static_cast<std::size_t>(i) * dim + j] = s;
    }
  }
  return v;
}
}  // namespace

TEST_CASE("Exact kd-tree search equals brute force", "[knn]") {
  const int n = 3000, dim = 24, k = 7;
  auto data = random_rows(n, dim, 1);
  auto queries = random_rows(50, dim, 2);
  KnnIndex idx;
  KnnIndexParams p;
  p.method = KnnMethod::Exact;
  idx.build(data.data(), n, dim, p);
  CHECK(idx.method() == KnnMethod::Exact);
  for (int q = 0; q < 50; ++q) {
    std::vector<KnnHit> a, b;
    idx.search(queries.data() + q * dim, k, &a);
    brute_force_knn(data.data(), n, dim, queries.data() + q * dim, k, &b);
    REQUIRE(a.size() == static_cast<std::size_t>(k));
    REQUIRE(b.size() == static_cast<std::size_t>(k));
    for (int i = 0; i < k; ++i) {
      CHECK(a[i].index == b[i].index);
      CHECK(a[i].distance == Approx(b[i].distance).epsilon(1e-4));
    }
    for (int i = 1; i < k; ++i) CHECK(b[i - 1].distance <= b[i].distance);
  }
  SECTION("Should return Euclidean (not squared) distances") {
    std::vector<float> two = {0, 0, 3, 4};
    KnnIndex t;
    t.build(two.data(), 2, 2, p);
    std::vector<float> q = {0, 0};
    std::vector<KnnHit> h;
    t.search(q.data(), 2, &h);
    REQUIRE(h.size() == 2);
    CHECK(h[1].distance == Approx(5));
  }
}

TEST_CASE("Leave-one-out search excludes the row itself", "[knn]") {
  const int n = 500, dim = 8;
  auto data = random_rows(n, dim, 3);
  for (KnnMethod m : {KnnMethod::BruteForce, KnnMethod::Exact, KnnMethod::Approximate}) {
    KnnIndex idx;
    KnnIndexParams p;
    p.method = m;
    p.pca_dims = 8;
    idx.build(data.data(), n, dim, p);
    std::vector<KnnHit> h;
    idx.search(data.data() + 17 * dim, 3, &h, 17);
    REQUIRE(h.size() == 3);
    for (auto& x : h) CHECK(x.index != 17);
    CHECK(h[0].distance > 0);
  }
}

TEST_CASE("Approximate search reaches high recall on structured data", "[knn]") {
  const int n = 30000, dim = 64, k = 5;
  auto data = manifold_rows(n, dim, 8, 5);
  KnnIndex idx;
  KnnIndexParams p;
  p.method = KnnMethod::Approximate;
  p.pca_dims = 16;
  idx.build(data.data(), n, dim, p);
  CHECK(idx.method() == KnnMethod::Approximate);
  CHECK(idx.memory_bytes() >= static_cast<std::size_t>(n) * dim * sizeof(float));
  double recall = 0;
  const int queries = 100;
  for (int q = 0; q < queries; ++q) {
    std::vector<float> v(data.begin() + q * 97 * dim, data.begin() + (q * 97 + 1) * dim);
    for (auto& x : v) x += 0.05f;
    std::vector<KnnHit> a, b;
    idx.search(v.data(), k, &a);
    brute_force_knn(data.data(), n, dim, v.data(), k, &b);
    recall += recall_at_k(b, a);
  }
  recall /= queries;
  INFO("recall@5 = " << recall);
  CHECK(recall >= 0.9);
}

TEST_CASE("Auto picks exact for small sets and approximate for large ones", "[knn]") {
  auto data = random_rows(200, 4, 9);
  KnnIndexParams p;
  p.approx_threshold = 100;
  KnnIndex a, b;
  a.build(data.data(), 50, 4, p);
  b.build(data.data(), 200, 4, p);
  CHECK(a.method() == KnnMethod::Exact);
  CHECK(b.method() == KnnMethod::Approximate);
}

TEST_CASE("Empty and tiny sets answer with what there is", "[knn]") {
  KnnIndex idx;
  idx.build(nullptr, 0, 0);
  std::vector<KnnHit> h;
  float q[3] = {0, 0, 0};
  idx.search(q, 5, &h);
  CHECK(h.empty());
  std::vector<std::vector<float>> rows = {{1, 0, 0}, {0, 2, 0}};
  idx.build(rows);
  idx.search(q, 5, &h);
  REQUIRE(h.size() == 2);
  CHECK(h[0].index == 0);
  CHECK(recall_at_k(h, h) == 1.0);
}
