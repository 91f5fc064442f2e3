// test_emd.cpp - exact EMD: small known cases, invariants, and agreement with POT's ot.emd2.
#include <catch2/catch.hpp>
#include <cmath>

#include "mocap/emd.h"
#include "mocap/emd_pot.h"

namespace mi = mocap::interaction;

TEST_CASE("EMD of a known 2x2 problem and of identical histograms", "[emd]") {
  // Move 0.5 from item 0 to item 1 at cost 1, the rest stays at cost 0.
  std::vector<double> a = {1.0, 0.0}, b = {0.5, 0.5}, c = {0, 1, 1, 0};
  std::vector<mi::Flow> flow;
  CHECK(mi::emd(a, b, c, &flow) == Approx(0.5).margin(1e-12));
  double total = 0;
  for (const auto& f : flow) total += f.amount;
  CHECK(total == Approx(1.0));
  CHECK(mi::emd({0.3, 0.7}, {0.3, 0.7}, {0, 2, 2, 0}) == Approx(0.0).margin(1e-12));
  // Unnormalised masses are normalised.
  CHECK(mi::emd({3, 0}, {1, 1}, {0, 1, 1, 0}) == Approx(0.5).margin(1e-12));
}

TEST_CASE("EMD rejects invalid input", "[emd]") {
  CHECK(mi::emd({}, {1}, {}) < 0);
  CHECK(mi::emd({1, -1}, {1}, {0, 0}) < 0);
  CHECK(mi::emd({1}, {1}, {NAN}) < 0);
  CHECK(mi::emd({0, 0}, {1}, {1, 1}) < 0);
  CHECK(mi::emd({1, 1}, {1}, {1}) < 0);  // wrong cost size
}

TEST_CASE("EMD is symmetric and matches POT's ot.emd2 to 1e-9 relative", "[emd][pot]") {
  std::vector<mi::EmdProblem> probs;
  const int sizes[][2] = {{1, 7}, {5, 5}, {10, 30}, {40, 25}, {100, 100}, {200, 180}};
  unsigned seed = 1;
  for (const auto& s : sizes)
    for (int r = 0; r < 3; ++r) probs.push_back(mi::random_emd_problem(s[0], s[1], seed++));
  std::vector<double> ours;
  for (const auto& p : probs) {
    const double d = mi::emd(p.a, p.b, p.cost);
    REQUIRE(d >= 0);
    ours.push_back(d);
    // Transposed problem gives the same value.
    const int n = static_cast<int>(p.a.size()), m = static_cast<int>(p.b.size());
    std::vector<double> ct(p.cost.size());
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j)
        ct[static_cast<size_t>(j) * n + i] = p.cost[static_cast<size_t>(i) * m + j];
    CHECK(mi::emd(p.b, p.a, ct) == Approx(d).epsilon(1e-9));
  }
  if (!mi::pot_available()) {
    WARN("SKIPPED: /usr/bin/python3 with POT (python3-pot) not available; POT comparison skipped");
    return;
  }
  std::vector<double> ref, secs;
  auto s = mi::run_pot(mi::find_emd_pot_script(CROWDCTL_SOURCE_DIR), probs, 1, ref, secs);
  INFO(s.message());
  REQUIRE(s);
  double worst = 0;
  for (size_t k = 0; k < probs.size(); ++k) {
    const double rel = std::abs(ours[k] - ref[k]) / std::max(std::abs(ref[k]), 1e-300);
    worst = std::max(worst, rel);
    INFO("problem " << k << " ours " << ours[k] << " POT " << ref[k]);
    CHECK(rel <= 1e-9);
  }
  WARN("EMD vs POT: worst relative difference " << worst << " over " << probs.size()
                                                << " problems");
}
