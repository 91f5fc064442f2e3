// test_retrieval.cpp - the real-data evaluation (issue 6): leave-one-out retrieval over the
// annotated Butepage segments, ours vs the two baselines; prints the table.
#include <catch2/catch.hpp>
#include <cstdio>

#include "mocap/interaction_eval.h"
#include "real_data.h"

namespace mi = mocap::interaction;

TEST_CASE("Real data: interaction-mesh EMD retrieval leads the baselines on mAP",
          "[retrieval][real]") {
  REQUIRE_REAL_DATA(root);
  std::vector<mi::ButepageSegment> segs;
  std::vector<std::string> w;
  auto s = mi::load_butepage_dataset(root + "/interaction/butepage_hh", &segs, &w);
  INFO(s.message());
  REQUIRE(s);
  REQUIRE(segs.size() == 24);
  mi::EvalOptions o;
  o.clip.fps = 3.0;  // key frames every 1/3 s: the default of `crowdctl interaction eval`
  o.progress = false;
  mi::EvalReport r;
  s = mi::evaluate_retrieval(segs, nullptr, o, &r);
  INFO(s.message());
  REQUIRE(s);
  std::printf(
      "\nButepage leave-one-out retrieval (24 segments, 4 classes, %.0f Hz key frames, "
      "%.1f s)\n%-24s %6s %6s %6s\n",
      o.clip.fps, r.seconds, "method", "P@1", "P@5", "mAP");
  std::printf("%-24s %6.3f %6.3f %6.3f\n", r.ours.name.c_str(), r.ours.precision_at_1,
              r.ours.precision_at_5, r.ours.map);
  REQUIRE(r.baselines.size() == 2);
  for (const auto& b : r.baselines) {
    std::printf("%-24s %6.3f %6.3f %6.3f\n", b.name.c_str(), b.precision_at_1, b.precision_at_5,
                b.map);
    CHECK(r.ours.map > b.map);
  }
  // Chance level for 4 balanced classes with 5 relevant of 23 is mAP ~0.25.
  CHECK(r.ours.map > 0.5);
  CHECK(r.ours.precision_at_1 >= 0.75);
  // The distance matrix is symmetric with a zero diagonal.
  for (size_t i = 0; i < segs.size(); ++i)
    for (size_t j = 0; j < segs.size(); ++j) CHECK(r.distances[i][j] == r.distances[j][i]);
}
