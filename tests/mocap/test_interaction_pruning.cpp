// test_interaction_pruning.cpp - the search shortcuts are exact: the frame lower bound and the
// relaxed bound never exceed the frame EMD, bounded DTW equals DTW within its threshold, and the
// clip index returns the same top-k (ids and distances) with and without pruning.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "mocap/retrieval.h"

namespace mi = mocap::interaction;

namespace {
// A random two-person motion: 8-joint bodies facing each other, joints on smooth random paths.
mi::PairMotion random_pair(int frames, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  mi::PairMotion m;
  m.skeleton = mi::butepage_skeleton();
  m.fps = 10;
  const mi::Pose base = {{0, 1.2, 0},      {0, 1.6, 0},       {0, 1.45, 0.2},  {0, 1.45, -0.2},
                         {0.1, 1.2, 0.25}, {0.1, 1.2, -0.25}, {0.3, 1.2, 0.2}, {0.3, 1.2, -0.2}};
  std::vector<mi::Vec3> amp(16), freq(16);
  for (int k = 0; k < 16; ++k) {
    amp[k] = mi::Vec3(u(rng), u(rng), u(rng)) * (k % 8 >= 4 ? 0.2 : 0.03);
    freq[k] = mi::Vec3(u(rng), u(rng), u(rng)) * 2.0;
  }
  const double gap = 0.9 + 0.2 * u(rng);
  for (int f = 0; f < frames; ++f) {
    const double t = f / 10.0;
    mi::Pose a(8), b(8);
    for (int j = 0; j < 8; ++j) {
      auto wob = [&](int k) {
        return mi::Vec3(amp[k].x() * std::sin(freq[k].x() * t + k),
                        amp[k].y() * std::sin(freq[k].y() * t + 2 * k),
                        amp[k].z() * std::sin(freq[k].z() * t + 3 * k));
      };
      a[j] = mi::Vec3(-gap / 2 + base[j].x(), base[j].y(), base[j].z()) + wob(j);
      b[j] = mi::Vec3(gap / 2 - base[j].x(), base[j].y(), -base[j].z()) + wob(8 + j);
    }
    m.a.push_back(a);
    m.b.push_back(b);
  }
  return m;
}
}  // namespace

TEST_CASE("Frame lower bounds never exceed the frame EMD", "[interaction][pruning]") {
  mi::ClipOptions co;
  co.fps = 10;
  const mi::Clip x = mi::make_clip(random_pair(12, 1), "x", "", -1, co);
  const mi::Clip y = mi::make_clip(random_pair(12, 2), "y", "", -1, co);
  for (int variant = 0; variant < 3; ++variant) {
    mi::FrameDistanceOptions o;
    if (variant == 1) o.weights = mi::FrameDistanceOptions::Weights::Uniform;
    if (variant == 2) o.direction_weight = 3.0, o.position_weight = 0.5;
    const mi::PreparedClip px = mi::prepare_clip(x, o), py = mi::prepare_clip(y, o);
    for (int i = 0; i < 12; ++i)
      for (int j = 0; j < 12; ++j) {
        const auto &fx = px.sig[0][i], &fy = py.sig[j % 2][j];
        const double d = mi::frame_distance(fx, fy, o);
        CHECK(mi::frame_distance_lower_bound(fx, fy, o) <= d * (1 + 1e-9) + 1e-15);
        // Bounded: exact at or below the budget, else a value above it that is <= d.
        for (double budget : {0.0, 0.5 * d, d, 2 * d}) {
          bool solved = false;
          const double v = mi::frame_distance_bounded(fx, fy, o, budget, &solved);
          if (v <= budget) {
            CHECK(solved);
            CHECK(v == d);
          } else {
            CHECK(v <= d * (1 + 1e-12));
          }
        }
        CHECK(mi::frame_distance_bounded(fx, fy, o, 2 * d + 1) == d);
      }
  }
}

TEST_CASE("Bounded DTW equals DTW within its threshold", "[interaction][pruning]") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 13, m = 1 + (trial * 7) % 17;
    std::vector<double> c(static_cast<size_t>(n) * m), l(c.size());
    for (size_t k = 0; k < c.size(); ++k) {
      c[k] = u(rng);
      l[k] = c[k] * u(rng);  // any lower bound
    }
    mi::DtwOptions o;
    o.band = trial % 3 == 0 ? 1.0 : 0.2;
    const double ref = mi::dtw_matrix(n, m, c, o);
    for (double f : {0.5, 0.99, 1.0, 1.01, 2.0}) {
      int evaluated = 0;
      const double v = mi::dtw_bounded(
          n, m,
          [&](int i, int j, double budget) {
            ++evaluated;
            const double x = c[static_cast<size_t>(i) * m + j];
            // Stand in with the lower bound when it already exceeds the budget.
            const double lb = l[static_cast<size_t>(i) * m + j];
            return lb > budget ? lb : x;
          },
          [&](int i, int j) { return l[static_cast<size_t>(i) * m + j]; }, ref * f, o);
      INFO("trial " << trial << " n " << n << " m " << m << " factor " << f);
      if (ref <= ref * f)
        CHECK(v == ref);
      else
        CHECK((v > ref * f || std::isinf(v)));
    }
  }
}

TEST_CASE("Clip index: same top-k with and without pruning", "[interaction][pruning]") {
  mi::ClipOptions co;
  co.fps = 5;
  mi::ClipIndex index;
  for (int c = 0; c < 30; ++c)
    index.add(mi::make_clip(random_pair(20 + c % 7, 100 + c), std::string("c") + std::to_string(c),
                            c % 3 == 0 ? "three" : "other", c % 2, co));
  for (unsigned qs : {7u, 8u}) {
    const mi::Clip q = mi::make_clip(random_pair(24, qs), "q", "", 0, co);
    for (int k : {1, 3, 10}) {
      for (int threads : {1, 2}) {
        for (auto order : {mi::PersonOrder::MinOverOrder, mi::PersonOrder::MatchLeader}) {
          mi::ClipIndex::Query qo;
          qo.k = k;
          qo.threads = threads;
          qo.distance.order = order;
          mi::ClipIndex::Query brute = qo;
          brute.use_lower_bounds = false;
          mi::ClipIndex::Stats sp, sb;
          const auto hp = index.query(q, qo, &sp);
          const auto hb = index.query(q, brute, &sb);
          INFO("query " << qs << " k " << k << " threads " << threads);
          REQUIRE(hp.size() == hb.size());
          REQUIRE(static_cast<int>(hp.size()) == k);
          for (size_t i = 0; i < hp.size(); ++i) {
            CHECK(hp[i].index == hb[i].index);
            CHECK(hp[i].distance == hb[i].distance);
            CHECK(hp[i].swapped == hb[i].swapped);
          }
          CHECK(sb.frame_emds <= sb.frame_emds_unpruned);  // (the 2nd order stops above the 1st)
          if (k < 10) CHECK(sp.frame_emds < sb.frame_emds);
        }
      }
    }
  }
}
