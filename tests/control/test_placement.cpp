// test_placement.cpp - what a gesture says besides its kind: where it ends, how much it
// pinches and turns, whether it is a tap; and the features that must not see any of it.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>

#include "control/features.h"
#include "control/placement.h"

using namespace control;

namespace {
// n fingers sampled at 60 Hz for `dur` s; finger k's local position at normalised time u.
Gesture make_gesture(int n, double dur, const std::function<Vec2(int, double)>& pos,
                     double px_per_local = 50) {
  Gesture g;
  const int samples = std::max(1, static_cast<int>(dur * 60));
  for (int k = 0; k < n; ++k) {
    FingerTrack tr;
    tr.slot = k;
    for (int i = 0; i <= samples; ++i) {
      const double u = static_cast<double>(i) / samples;
      tr.t.push_back(u * dur);
      tr.p.push_back(pos(k, u));
    }
    g.tracks.push_back(tr);
  }
  g.duration = dur;
  g.finished = true;
  g.px_per_local = px_per_local;
  g.px_per_mm = 96 / 25.4;
  return g;
}

GesturePlacement measure(const Gesture& g) {
  GesturePlacement p;
  REQUIRE(measure_placement(g, PlacementParams(), &p));
  return p;
}

// A one-group motion of `steps` steps: centroid from 0 to `travel`, spread x `scale`.
sim::CrowdMotion simple_motion(Vec2 travel, double scale, int steps = 16) {
  sim::CrowdMotion m;
  m.steps = steps;
  m.duration = 8;
  sim::MotionGroup g;
  g.weight = 1;
  for (int i = 0; i < steps; ++i) {
    const double u = double(i) / (steps - 1);
    const double s = 1 + (scale - 1) * u;
    sim::Gaussian2 st;
    st.mean = travel * u;
    st.cov.xx = 0.5 * s * s;
    st.cov.yy = 0.5 * s * s;
    st.cov.xy = 0;
    g.steps.push_back(st);
  }
  m.groups.push_back(g);
  return m;
}

// Distance over the groups the search sees (weight > 0; "travel" is never searched).
double feature_distance(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0;
  for (const auto& g : feature_layout().groups)
    if (g.weight > 0)
      for (int i = g.begin; i < g.end; ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s);
}
}  // namespace

TEST_CASE("placement: a drag ends where the finger lifts", "[placement]") {
  const Vec2 P{9, -4};
  const Gesture g = make_gesture(1, 1.0, [&](int, double u) { return P * u; });
  const GesturePlacement p = measure(g);
  CHECK(p.valid);
  CHECK_FALSE(p.tap);
  CHECK(p.on_crowd);
  CHECK(p.end.x == Approx(P.x).margin(1e-6));
  CHECK(p.end.y == Approx(P.y).margin(1e-6));
  CHECK(p.path_length == Approx(length(P)).epsilon(1e-3));
  CHECK_FALSE(p.has_scale);  // one finger has no spread
}

TEST_CASE("placement: four fingers dragging read as one drag, a late finger moves nothing",
          "[placement]") {
  const Vec2 P{-3, 6};
  Gesture g = make_gesture(4, 1.0, [&](int k, double u) {
    return Vec2(0.3 * std::cos(k * 1.6), 0.3 * std::sin(k * 1.6)) + P * u;
  });
  // Finger 3 lands half-way through, far to the side.
  FingerTrack& late = g.tracks[3];
  const size_t half = late.t.size() / 2;
  late.t.erase(late.t.begin(), late.t.begin() + static_cast<long>(half));
  late.p.erase(late.p.begin(), late.p.begin() + static_cast<long>(half));
  for (Vec2& q : late.p) q += Vec2(2, 0);
  const GesturePlacement p = measure(g);
  CHECK(p.end.x - p.start.x == Approx(P.x).margin(0.02));
  CHECK(p.end.y - p.start.y == Approx(P.y).margin(0.02));
}

TEST_CASE("placement: a tap or a hold says nothing, the same small move on a zoomed-in view does",
          "[placement]") {
  // 3 px of jitter over 1.5 s at 50 px per local unit: 0.8 mm.
  const Gesture hold =
      make_gesture(1, 1.5, [](int, double u) { return Vec2(0.06 * std::sin(20 * u), 0.04 * u); });
  CHECK(measure(hold).tap);
  // Two fingers touching and releasing together.
  const Gesture two = make_gesture(2, 0.1, [](int k, double) { return Vec2(k ? 1.0 : -1.0, 0); });
  CHECK(measure(two).tap);
  // The same 0.5 local-unit drag is 25 px at 50 px/unit (6.6 mm: a drag) ...
  const Gesture drag = make_gesture(1, 0.5, [](int, double u) { return Vec2(0.5 * u, 0); });
  CHECK_FALSE(measure(drag).tap);
  // ... and 5 px on a zoomed-out view (1.3 mm: a tap).
  const Gesture tiny = make_gesture(
      1, 0.5, [](int, double u) { return Vec2(0.5 * u, 0); }, 10);
  CHECK(measure(tiny).tap);
}

TEST_CASE("placement: a pinch reads its ratio, a twist its angle", "[placement]") {
  const Gesture pinch = make_gesture(2, 0.8, [](int k, double u) {
    const double r = 0.5 * (1 + 2 * u);  // 3x apart
    return Vec2(k ? r : -r, 0.1);
  });
  const GesturePlacement p = measure(pinch);
  REQUIRE(p.has_scale);
  CHECK(p.scale_ratio == Approx(3).epsilon(0.01));
  CHECK_FALSE(p.tap);
  const Gesture twist = make_gesture(2, 1.0, [](int k, double u) {
    const double a = -M_PI / 2 * u + (k ? M_PI : 0);  // a quarter turn clockwise
    return Vec2(std::cos(a), std::sin(a));
  });
  const GesturePlacement q = measure(twist);
  REQUIRE(q.has_rotation);
  CHECK(q.rotation == Approx(-M_PI / 2).epsilon(0.01));
  CHECK(q.scale_ratio == Approx(1).epsilon(0.01));
}

TEST_CASE("placement: a drag starting beside the crowd still ends at its lift point",
          "[placement]") {
  PlacementParams params;
  // Starts 1.6 spreads from the centre (outside the disc, within 60 px of it at 50 px/unit).
  const Vec2 s{1.6, 0.5}, P{12, 3};
  const Gesture g = make_gesture(1, 1.0, [&](int, double u) { return s + (P - s) * u; });
  const GesturePlacement p = measure(g);
  CHECK(p.on_crowd);
  sim::CrowdMotion m = simple_motion({4, 0}, 1.0);
  PlacementApplied info;
  apply_placement(p, params, &m, &info);
  REQUIRE(info.moved);
  const MotionShape sh = motion_shape(m);
  CHECK(sh.centroid.back().x == Approx(P.x).margin(1e-6));
  CHECK(sh.centroid.back().y == Approx(P.y).margin(1e-6));
  CHECK(sh.centroid.front().x == Approx(0).margin(1e-9));
  // The formation is kept and the pace too: 3x the distance takes about 3x the time.
  CHECK(m.groups[0].steps.back().cov.xx == Approx(0.5));
  CHECK(m.duration == Approx(8 * length(P) / 4).epsilon(0.02));
  CHECK(m.valid());
  // Far from the crowd, the drag moves the crowd by its displacement instead.
  const Vec2 far{8, 8};
  const Gesture g2 = make_gesture(1, 1.0, [&](int, double u) { return far + Vec2(6, 0) * u; });
  const GesturePlacement p2 = measure(g2);
  CHECK_FALSE(p2.on_crowd);
  sim::CrowdMotion m2 = simple_motion({4, 0}, 1.0);
  apply_placement(p2, params, &m2, &info);
  CHECK(motion_shape(m2).centroid.back().x == Approx(6).margin(1e-6));
  CHECK(motion_shape(m2).centroid.back().y == Approx(0).margin(1e-6));
}

TEST_CASE("placement: a motion in place keeps its place, a pinch sets the spread ratio",
          "[placement]") {
  PlacementParams params;
  // An expand (spread x2) answered to a two-finger spread of ratio 3 ending off-centre.
  const Gesture pinch = make_gesture(2, 0.8, [](int k, double u) {
    const double r = 0.5 * (1 + 2 * u);
    return Vec2(k ? r : -r, 0) + Vec2(0.8, 0) * u;
  });
  const GesturePlacement p = measure(pinch);
  sim::CrowdMotion m = simple_motion({0, 0}, 2.0);
  PlacementApplied info;
  apply_placement(p, params, &m, &info);
  CHECK_FALSE(info.moved);  // an expand does not travel: the slight drift does not move it
  REQUIRE(info.scaled);
  const MotionShape sh = motion_shape(m);
  CHECK(sh.spread.back() == Approx(3).epsilon(1e-6));
  CHECK(sh.centroid.back().x == Approx(0).margin(1e-9));
  // A contraction answered to a spreading hand: the signs disagree, the motion is kept.
  sim::CrowdMotion c = simple_motion({0, 0}, 0.5);
  apply_placement(p, params, &c, &info);
  CHECK_FALSE(info.scaled);
  CHECK(motion_shape(c).spread.back() == Approx(0.5).epsilon(1e-6));
  // A drag sideways to the answer's travel (a chevron for a wedge) does not move it.
  const Gesture side = make_gesture(1, 1.0, [](int, double u) { return Vec2(0, 5 * u); });
  sim::CrowdMotion w = simple_motion({4, 0}, 1.0);
  apply_placement(measure(side), params, &w, &info);
  CHECK_FALSE(info.moved);
  CHECK(motion_shape(w).centroid.back().x == Approx(4));
}

TEST_CASE("features: a drag is a drag at any length, zoom and start offset", "[placement]") {
  FeatureParams fp;
  auto drag = [&](double len, Vec2 start, double zoom) {
    Gesture g = make_gesture(1, 0.8, [&](int, double u) {
      const double e = u * u * (3 - 2 * u);
      return start + Vec2(len * e, 0.1 * len * e * (1 - e));
    });
    g.px_per_local *= zoom;
    std::vector<float> f;
    REQUIRE(extract_features(g, fp, &f));
    return f;
  };
  const std::vector<float> ref = drag(4, {0, 0}, 1);
  const std::vector<float> longer = drag(30, {0, 0}, 1);
  const std::vector<float> beside = drag(30, {1.8, 0.4}, 1);
  const std::vector<float> zoomed = drag(4, {0, 0}, 2);
  // A pinch at the crowd for comparison.
  const Gesture pinch = make_gesture(2, 0.8, [](int k, double u) {
    const double r = 0.5 * (1 + 2 * u);
    return Vec2(k ? r : -r, 0);
  });
  std::vector<float> fpinch;
  REQUIRE(extract_features(pinch, fp, &fpinch));
  const double d_other = feature_distance(ref, fpinch);
  CHECK(feature_distance(ref, longer) < 1e-4);
  CHECK(feature_distance(ref, zoomed) < 1e-4);
  CHECK(feature_distance(ref, beside) < 0.1 * d_other);
}

TEST_CASE("placement: the examples say how much the crowd does per unit of the hand",
          "[placement]") {
  auto am = [](Vec2 t, double ls = 0, double turn = 0) {
    Amounts a;
    a.travel = t;
    a.log_scale = ls;
    a.turn = turn;
    return a;
  };
  // Move examples go where they are dragged; a cut across a split goes nowhere.
  CHECK(placement_gains({am({4, 0}), am({0, 3})}, {am({4, 0}), am({0, 3})}, {1, 1}).travel ==
        Approx(1));
  CHECK(placement_gains({am({3, 0})}, {am({0, 0.1})}, {1}).travel == Approx(0).margin(1e-9));
  CHECK(placement_gains({am({2, 0}), am({2, 0})}, {am({1, 0}), am({3, 0})}, {3, 1}).travel ==
        Approx((3 * 2.0 + 1 * 6.0) / (4 * 4.0)).epsilon(1e-9));
  CHECK(placement_gains({am({0, 0})}, {am({5, 0})}, {1}).travel == 0);  // no example dragged
  // Pinches that spread the crowd as far as the fingers; twists that turn it as far.
  const PlacementGains g2 =
      placement_gains({am({}, std::log(2.0), 1.0)}, {am({}, std::log(2.0), 1.0)}, {1});
  CHECK(g2.scale == Approx(1));
  CHECK(g2.turn == Approx(1));
  // Examples that go where they are dragged: the drag decides (8 units, not the 2 learned).
  const Gesture g = make_gesture(1, 1.0, [](int, double u) { return Vec2(8 * u, 0); });
  sim::CrowdMotion m = simple_motion({2, 0}, 1.0);
  PlacementApplied info;
  apply_placement(measure(g), PlacementParams(), &m, &info, {1.1, 0, 0});
  REQUIRE(info.moved);
  CHECK(motion_shape(m).centroid.back().x == Approx(8).margin(1e-6));
  // A wedge whose examples travel twice as far as their fingers, or a cut across a split that
  // goes nowhere: the motion keeps its own travel.
  for (double gain : {2.0, 0.1}) {
    sim::CrowdMotion m2 = simple_motion({2, 0}, 1.0);
    apply_placement(measure(g), PlacementParams(), &m2, &info, {gain, 1, 1});
    CHECK_FALSE(info.moved);
    CHECK(motion_shape(m2).centroid.back().x == Approx(2));
  }
  // The same for a pinch whose examples part their fingers far more than the crowd spreads.
  const Gesture pinch = make_gesture(2, 0.8, [](int k, double u) {
    const double r = 0.5 * (1 + 2 * u);
    return Vec2(k ? r : -r, 0);
  });
  sim::CrowdMotion e = simple_motion({0, 0}, 2.0);
  apply_placement(measure(pinch), PlacementParams(), &e, &info, {1, 0.4, 1});
  CHECK_FALSE(info.scaled);
  CHECK(motion_shape(e).spread.back() == Approx(2).epsilon(1e-6));
}

TEST_CASE(
    "placement: a drag from beside the crowd that leaves it is a drag away, a line drawn "
    "across the crowd is not",
    "[placement]") {
  // 40 px below the crowd's edge (50 px per unit: 0.8 units), then 6 units east, parallel.
  const Vec2 s{0, -2.3};
  const Gesture away = make_gesture(1, 0.8, [&](int, double u) { return s + Vec2(6, 0) * u; });
  const GesturePlacement p = measure(away);
  CHECK(p.on_crowd);
  CHECK(p.drag_away);
  // The same stroke drawn across the crowd (centred on it): a line, not a drag away.
  const Gesture across =
      make_gesture(1, 0.8, [&](int, double u) { return Vec2(-3, -0.3) + Vec2(6, 0) * u; });
  const GesturePlacement q = measure(across);
  CHECK_FALSE(q.drag_away);
  // A drag that comes back (a zigzag or a hook) is not straight: not a drag away.
  const Gesture hook = make_gesture(1, 1.0, [&](int, double u) {
    return u < 0.5 ? Vec2(8 * u, 0) : Vec2(4 - 6 * (u - 0.5), 3 * (u - 0.5));
  });
  CHECK_FALSE(measure(hook).drag_away);
  // Far from the crowd (more than 60 px beyond its edge): not on the crowd, not a drag away.
  const Gesture far =
      make_gesture(1, 0.8, [&](int, double u) { return Vec2(0, -5) + Vec2(6, 0) * u; });
  CHECK_FALSE(measure(far).drag_away);
  // Two fingers pulled apart (a split) are not a rigid drag.
  const Gesture apart = make_gesture(2, 0.8, [&](int k, double u) {
    return Vec2(k ? 0.5 + 3 * u : -0.5 - 3 * u, 0.1) + Vec2(0, 0.5 * u);
  });
  CHECK_FALSE(measure(apart).drag_away);
}

TEST_CASE("placement: fingers that land close together and open out pinch by their whole ratio",
          "[placement]") {
  // Three fingers 3 mm from their centroid opening out to 6 mm (the crowd small on screen):
  // ratio 2, counted from where they landed, not from where they passed the angle threshold.
  const double px_per_mm = 96 / 25.4, ppl = 50;
  const double r0 = 3 * px_per_mm / ppl, r1 = 6 * px_per_mm / ppl;  // local units
  const Gesture g = make_gesture(3, 0.8, [&](int k, double u) {
    const double a = 0.3 + 2 * M_PI * k / 3, r = r0 + (r1 - r0) * u;
    return Vec2(std::cos(a), std::sin(a)) * r;
  });
  const GesturePlacement p = measure(g);
  REQUIRE(p.has_scale);
  CHECK(p.scale_ratio == Approx(2).epsilon(0.02));
  CHECK_FALSE(p.tap);
}
