// test_features.cpp - Gesture Coder features: fixed length, invariances, no jumps.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>

#include "control/features.h"

using namespace control;

namespace {
// A gesture of n fingers sampled at `hz` for `dur` seconds; finger k's local position at
// normalised time u is pos(k, u). present(k, u) says whether it is down.
Gesture make_gesture(int n, double dur, double hz, const std::function<Vec2(int, double)>& pos,
                     const std::function<bool(int, double)>& present = nullptr) {
  Gesture g;
  const int samples = std::max(1, static_cast<int>(dur * hz));
  for (int k = 0; k < n; ++k) {
    FingerTrack tr;
    tr.slot = k;
    for (int i = 0; i <= samples; ++i) {
      const double u = static_cast<double>(i) / samples;
      if (present && !present(k, u)) continue;
      tr.t.push_back(u * dur);
      tr.p.push_back(pos(k, u));
    }
    if (!tr.t.empty()) g.tracks.push_back(tr);
  }
  g.duration = dur;
  g.finished = true;
  return g;
}

std::vector<float> feats(const Gesture& g, const FeatureParams& p = FeatureParams()) {
  std::vector<float> f;
  REQUIRE(extract_features(g, p, &f));
  return f;
}

double dist(const std::vector<float>& a, const std::vector<float>& b, int begin = 0, int end = -1) {
  if (end < 0) end = static_cast<int>(a.size());
  double s = 0;
  for (int i = begin; i < end; ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s);
}

const FeatureLayout::Group& group(const FeatureLayout& L, const std::string& name) {
  for (const auto& g : L.groups)
    if (g.name == name) return g;
  FAIL("no group " << name);
  return L.groups[0];
}

Vec2 hand(int k, int n, double r = 0.4) {
  const double a = 2 * M_PI * k / n + 0.3;
  return {r * std::cos(a), r * std::sin(a)};
}
}  // namespace

TEST_CASE("features: fixed length whatever the number of fingers", "[features]") {
  const FeatureLayout L = feature_layout();
  for (int n : {1, 2, 5, 12}) {
    Gesture g =
        make_gesture(n, 1.0, 60, [&](int k, double u) { return hand(k, n) + Vec2(2 * u, 0); });
    CHECK(feats(g).size() == static_cast<size_t>(L.dim));
  }
  FeatureParams p;
  p.steps = 8;
  CHECK(feats(make_gesture(1, 1, 60, [](int, double u) { return Vec2(u, 0); }), p).size() ==
        static_cast<size_t>(feature_layout(p).dim));
}

TEST_CASE("features: translation, rotation, scaling measure the finger set's motion",
          "[features]") {
  const FeatureLayout L = feature_layout();
  const int T = FeatureParams().steps;
  SECTION("Should measure a drag as the centroid displacement, in units of its own size") {
    auto f =
        feats(make_gesture(3, 1, 60, [](int k, double u) { return hand(k, 3) + Vec2(2 * u, -u); }));
    const auto& g = group(L, "translation");
    // The gesture's size is its travel, sqrt(5) (larger than the hand's 0.4 radius).
    CHECK(f[g.begin + 2 * (T - 1)] == Approx(2 / std::sqrt(5.0)).margin(1e-3));
    CHECK(f[g.begin + 2 * (T - 1) + 1] == Approx(-1 / std::sqrt(5.0)).margin(1e-3));
    CHECK(f[group(L, "rotation").begin + T - 1] == Approx(0).margin(1e-3));
    CHECK(f[group(L, "scaling").begin + T - 1] == Approx(0).margin(1e-3));
  }
  SECTION("Should measure a twist as the rotation about the centroid, unwrapped past pi") {
    auto f = feats(make_gesture(4, 1, 60, [](int k, double u) {
      const double a = 2 * M_PI * k / 4 + 1.5 * M_PI * u;  // 270 degrees
      return Vec2(0.5 * std::cos(a), 0.5 * std::sin(a));
    }));
    CHECK(f[group(L, "rotation").begin + T - 1] == Approx(1.5 * M_PI).epsilon(0.01));
    CHECK(f[group(L, "scaling").begin + T - 1] == Approx(0).margin(1e-3));
  }
  SECTION("Should measure a spread as the log ratio of the spread") {
    auto f = feats(make_gesture(5, 1, 60, [](int k, double u) { return hand(k, 5) * (1 + u); }));
    CHECK(f[group(L, "scaling").begin + T - 1] == Approx(std::log(2.0)).epsilon(0.01));
  }
  SECTION("Should give a one-finger gesture zero rotation and scaling") {
    auto f = feats(make_gesture(
        1, 1, 60, [](int, double u) { return Vec2(std::cos(u * 6), std::sin(u * 6)); }));
    CHECK(f[group(L, "rotation").begin + T - 1] == 0);
    CHECK(f[group(L, "scaling").begin + T - 1] == 0);
    // Swept area of a ~full unit circle (3), in units of the gesture's size squared (2^2).
    CHECK(f[group(L, "orbit").begin + T - 1] == Approx(0.75).epsilon(0.02));
  }
}

TEST_CASE("features: rotation and scaling are invariant to rotating the whole gesture",
          "[features]") {
  const FeatureLayout L = feature_layout();
  auto twist_spread = [](double phi) {
    return make_gesture(3, 1, 60, [phi](int k, double u) {
      const double a = 2 * M_PI * k / 3 + 0.8 * u + phi;
      return Vec2(std::cos(a), std::sin(a)) * (0.4 + 0.3 * u);
    });
  };
  auto a = feats(twist_spread(0)), b = feats(twist_spread(1.1));
  for (const char* name : {"rotation", "scaling"}) {
    const auto& g = group(L, name);
    CHECK(dist(a, b, g.begin, g.end) < 1e-4);
  }
  // Box extents do not depend on orientation; the orientation entries do.
  const auto& obb = group(L, "obb");
  const int T = FeatureParams().steps;
  const int last = obb.begin + 8 * (T - 1);
  CHECK(a[last + 4] == Approx(b[last + 4]).epsilon(1e-3));  // finger box major
  CHECK(a[last + 5] == Approx(b[last + 5]).epsilon(1e-3));  // finger box minor
}

TEST_CASE("features: a finger lifting mid-gesture does not make the features jump", "[features]") {
  const FeatureLayout L = feature_layout();
  auto drag = [](Vec2 d) { return [d](int k, double u) { return hand(k, 3) + d * u; }; };
  const Gesture all3 = make_gesture(3, 1, 60, drag({2, 0}));
  const Gesture lift =
      make_gesture(3, 1, 60, drag({2, 0}), [](int k, double u) { return k != 2 || u < 0.5; });
  const Gesture land =
      make_gesture(3, 1, 60, drag({2, 0}), [](int k, double u) { return k != 1 || u > 0.3; });
  const Gesture north = make_gesture(3, 1, 60, drag({0, 2}));
  const auto fa = feats(all3), fl = feats(lift), fn = feats(land), fno = feats(north);
  const auto& tr = group(L, "translation");
  SECTION("Should keep translation identical when the motion is shared") {
    CHECK(dist(fa, fl, tr.begin, tr.end) < 1e-3);
    CHECK(dist(fa, fn, tr.begin, tr.end) < 1e-3);
  }
  SECTION("Should differ far less than a different command does") {
    CHECK(dist(fa, fl) < 0.2 * dist(fa, fno));
    CHECK(dist(fa, fn) < 0.2 * dist(fa, fno));
  }
  SECTION("Should change no step's rotation/scaling by a jump") {
    for (const char* name : {"rotation", "scaling"}) {
      const auto& g = group(L, name);
      for (int i = g.begin + 1; i < g.end; ++i) CHECK(std::abs(fl[i] - fl[i - 1]) < 0.05);
    }
  }
}

TEST_CASE("features: one-finger and five-finger drags of the same motion are close", "[features]") {
  const FeatureLayout L = feature_layout();
  auto one = feats(make_gesture(1, 1, 60, [](int, double u) { return Vec2(2 * u, 0); }));
  auto five = feats(
      make_gesture(5, 1, 60, [](int k, double u) { return hand(k, 5, 0.3) + Vec2(2 * u, 0); }));
  auto one_n = feats(make_gesture(1, 1, 60, [](int, double u) { return Vec2(0, 2 * u); }));
  // Normalise with the statistics of the three (as the database would) and compare.
  FeatureNormalizer norm;
  norm.fit({one, five, one_n}, FeatureParams());
  norm.apply(&one);
  norm.apply(&five);
  norm.apply(&one_n);
  CHECK(dist(one, five) < 0.6 * dist(one, one_n));
  const auto& tr = group(L, "translation");
  CHECK(dist(one, five, tr.begin, tr.end) < 1e-3);
}

TEST_CASE("features: speed does not matter, only normalised time", "[features]") {
  auto slow =
      feats(make_gesture(2, 2.0, 60, [](int k, double u) { return hand(k, 2) + Vec2(u, u); }));
  auto fast =
      feats(make_gesture(2, 0.5, 120, [](int k, double u) { return hand(k, 2) + Vec2(u, u); }));
  CHECK(dist(slow, fast) < 0.05);
}

TEST_CASE("features: partial gestures and degenerate input", "[features]") {
  SECTION("Should work on the first part of a gesture") {
    Gesture g = make_gesture(2, 1, 60, [](int k, double u) { return hand(k, 2) + Vec2(u, 0); });
    for (auto& tr : g.tracks) {
      tr.t.resize(10);
      tr.p.resize(10);
    }
    g.finished = false;
    auto f = feats(g);
    for (float v : f) REQUIRE(std::isfinite(v));
  }
  SECTION("Should give finite features when all fingers sit on one point") {
    auto f = feats(make_gesture(4, 1, 60, [](int, double) { return Vec2(0.5, 0.5); }));
    for (float v : f) REQUIRE(std::isfinite(v));
  }
  SECTION("Should refuse a gesture with no sample") {
    Gesture g;
    std::vector<float> f;
    CHECK_FALSE(extract_features(g, FeatureParams(), &f));
  }
  SECTION("Should skip a malformed track") {
    Gesture g = make_gesture(1, 1, 60, [](int, double u) { return Vec2(u, 0); });
    FingerTrack bad;
    bad.t = {0, 1};
    bad.p = {Vec2(NAN, 0), Vec2(1, 1)};
    g.tracks.push_back(bad);
    auto f = feats(g);
    for (float v : f) REQUIRE(std::isfinite(v));
  }
}

TEST_CASE("features: minimum-area oriented box (rotating calipers)", "[features]") {
  const double a = 0.6;
  const Vec2 ax(std::cos(a), std::sin(a)), ay(-std::sin(a), std::cos(a));
  std::vector<Vec2> pts;
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 4; ++j) pts.push_back(Vec2(3, 1) + ax * (i * 0.4) + ay * (j * 0.25));
  OrientedBox b = min_area_box(pts);
  CHECK(b.major == Approx(4.0).epsilon(1e-6));
  CHECK(b.minor == Approx(1.0).epsilon(1e-6));
  CHECK(std::abs(dot(b.axis, ax)) == Approx(1.0).epsilon(1e-6));
  std::vector<Vec2> grid;
  for (int i = 0; i <= 5; ++i)
    for (int j = 0; j <= 3; ++j) grid.push_back(Vec2(i, j));
  CHECK(convex_hull(grid).size() == 4);
  CHECK(min_area_box({}).major == 0);
  CHECK(min_area_box({Vec2(1, 1), Vec2(4, 5)}).major == Approx(5));
  CHECK(min_area_box({Vec2(0, 0), Vec2(1, 1), Vec2(2, 2)}).minor == Approx(0).margin(1e-12));
}

TEST_CASE("FeatureNormalizer: fit, apply, JSON round trip", "[features]") {
  FeatureParams p;
  std::vector<std::vector<float>> rows;
  for (int i = 0; i < 20; ++i)
    rows.push_back(feats(make_gesture(1 + i % 3, 1, 60, [i](int k, double u) {
      return hand(k, 3) + Vec2(std::cos(i) * u, std::sin(i) * u);
    })));
  FeatureNormalizer n;
  n.fit(rows, p);
  const FeatureLayout L = feature_layout(p);
  REQUIRE(n.mean.size() == static_cast<size_t>(L.dim));
  // Translation group: pooled unit variance after normalisation.
  const auto& tr = group(L, "translation");
  double ss = 0;
  for (auto r : rows) {
    n.apply(&r);
    for (int i = tr.begin; i < tr.end; ++i) ss += r[i] * r[i];
  }
  CHECK(ss / (rows.size() * (tr.end - tr.begin)) ==
        Approx(p.w_translation * p.w_translation).epsilon(1e-3));
  FeatureNormalizer m;
  REQUIRE(m.from_json(n.to_json()));
  CHECK(m.mean == n.mean);
  CHECK(m.inv_std == n.inv_std);
  CHECK(m.weight == n.weight);
  CHECK_FALSE(m.from_json("{\"mean\":[1],\"inv_std\":[1,2],\"weight\":[1]}"));
  CHECK_FALSE(m.from_json("not json"));
  CHECK_FALSE(m.from_json("{\"feature_version\":999,\"mean\":[],\"inv_std\":[],\"weight\":[]}"));
}
