// test_params.cpp - the out-of-range rule for control's parameter structs: validate() accepts
// the defaults and rejects each documented range with a message naming struct, field, value and
// range; the entry points that return a Status reject instead of clamping.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>

#include "control/features.h"
#include "control/knn.h"
#include "control/query.h"
#include "control/realhands.h"
#include "control/touch.h"

using namespace control;

namespace {

// The status must be an error whose message contains every piece.
void check_rejects(const Status& s, const std::string& field, const std::string& range) {
  INFO(s.message());
  REQUIRE_FALSE(s);
  CHECK(s.message().find(field) != std::string::npos);
  CHECK(s.message().find(range) != std::string::npos);
}

Gesture one_finger_drag() {
  Gesture g;
  FingerTrack tr;
  for (int i = 0; i <= 30; ++i) {
    tr.t.push_back(i / 30.0);
    tr.p.push_back({2.0 * i / 30.0, 0.0});
  }
  g.tracks.push_back(tr);
  g.duration = 1;
  g.finished = true;
  return g;
}

}  // namespace

TEST_CASE("Parameter defaults are in range", "[params]") {
  CHECK(validate(FeatureParams()));
  CHECK(validate(KnnIndexParams()));
  CHECK(validate(TouchStreamParams()));
  CHECK(validate(QueryParams()));
}

TEST_CASE("FeatureParams: each range is rejected with the field named", "[params]") {
  FeatureParams p;
  p.steps = 1;
  check_rejects(validate(p), "FeatureParams.steps = 1", "[2, 128]");
  p.steps = 129;
  check_rejects(validate(p), "FeatureParams.steps = 129", "[2, 128]");
  p = FeatureParams();
  p.steps = 128;
  CHECK(validate(p));  // the bounds themselves are valid
  p.substeps = 0;
  check_rejects(validate(p), "FeatureParams.substeps = 0", "[1, 16]");
  p = FeatureParams();
  p.w_orbit = -0.5;
  check_rejects(validate(p), "FeatureParams.w_orbit = -0.5", "[>= 0]");
  p.w_orbit = std::nan("");
  check_rejects(validate(p), "FeatureParams.w_orbit", "[>= 0]");
}

TEST_CASE("extract_features rejects out-of-range params instead of clamping", "[params]") {
  const Gesture g = one_finger_drag();
  std::vector<float> f;
  FeatureParams p;
  REQUIRE(extract_features(g, p, &f));
  p.steps = 200;  // once silently read as 128
  f.clear();
  check_rejects(extract_features(g, p, &f), "FeatureParams.steps = 200", "[2, 128]");
  CHECK(f.empty());
}

TEST_CASE("KnnIndexParams and TouchStreamParams: ranges rejected with the field named",
          "[params]") {
  KnnIndexParams k;
  k.trees = 17;
  check_rejects(validate(k), "KnnIndexParams.trees = 17", "[1, 16]");
  k = KnnIndexParams();
  k.checks = 0;
  check_rejects(validate(k), "KnnIndexParams.checks = 0", "[>= 1]");
  k = KnnIndexParams();
  k.pca_dims = -1;
  check_rejects(validate(k), "KnnIndexParams.pca_dims = -1", "0 = no PCA");

  TouchStreamParams t;
  t.grace = std::numeric_limits<double>::infinity();  // "the gesture ends at finish()"
  CHECK(validate(t));
  t.grace = -0.1;
  check_rejects(validate(t), "TouchStreamParams.grace = -0.1", "[>= 0] s");
  t.grace = std::nan("");
  check_rejects(validate(t), "TouchStreamParams.grace", "[>= 0] s");
  t = TouchStreamParams();
  t.max_active_fingers = 65;
  check_rejects(validate(t), "TouchStreamParams.max_active_fingers = 65", "[1, 64]");
  t = TouchStreamParams();
  t.max_points_per_track = 15;
  check_rejects(validate(t), "TouchStreamParams.max_points_per_track = 15", "[16, 1e6]");
}

TEST_CASE("QueryEngine::build rejects out-of-range QueryParams, nested ones included", "[params]") {
  QueryParams p;
  p.k = 0;
  check_rejects(validate(p), "QueryParams.k = 0", "[1, 64]");
  QueryEngine q;
  check_rejects(q.build(ExampleSet(), p), "QueryParams.k = 0", "[1, 64]");
  p = QueryParams();
  p.percentile = 0.4;
  check_rejects(q.build(ExampleSet(), p), "QueryParams.percentile = 0.4", "[0.5, 1]");
  p = QueryParams();
  p.threshold_factor = 0;
  check_rejects(q.build(ExampleSet(), p), "QueryParams.threshold_factor = 0", "[> 0]");
  p = QueryParams();
  p.calibration_samples = 9;
  check_rejects(validate(p), "QueryParams.calibration_samples = 9", "[>= 10]");
  p = QueryParams();
  p.features.substeps = 17;
  check_rejects(q.build(ExampleSet(), p), "FeatureParams.substeps = 17", "[1, 16]");
  p = QueryParams();
  p.stream.max_tracks = 0;
  check_rejects(validate(p), "TouchStreamParams.max_tracks = 0", "[1, 1024]");
  p = QueryParams();
  p.knn.leaf_size = 0;
  check_rejects(validate(p), "KnnIndexParams.leaf_size = 0", "[>= 1]");
}

TEST_CASE("simulate_motion rejects out-of-range RealHandsParams instead of clamping", "[params]") {
  sim::CrowdFrame frame;
  frame.spread = 1;
  std::vector<Vec2> start, end;
  RealHandsParams p;
  p.agents = 1;
  check_rejects(simulate_motion(sim::CrowdMotion(), frame, p, &start, &end),
                "RealHandsParams.agents = 1", "[2, 2000]");
  p = RealHandsParams();
  p.sim_dt = 0;
  check_rejects(simulate_motion(sim::CrowdMotion(), frame, p, &start, &end),
                "RealHandsParams.sim_dt = 0", "(0, 0.25] s");
  p.sim_dt = 0.5;
  check_rejects(simulate_motion(sim::CrowdMotion(), frame, p, &start, &end),
                "RealHandsParams.sim_dt = 0.5", "(0, 0.25] s");
}
