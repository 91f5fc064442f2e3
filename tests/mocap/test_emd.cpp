// test_emd.cpp - exact EMD: small known cases, invariants, and agreement with POT's ot.emd2.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "mocap/emd.h"
#include "mocap_lab/emd_pot.h"

namespace mi = mocap::interaction;

namespace {
// Random problem variants for the solver cross-checks: `kind` 0 = Euclidean costs, 1 = ties
// (integer costs in {0, 1, 2}, integer masses), 2 = some zero masses, 3 = all-equal costs.
mi::EmdProblem variant_problem(int n, int m, int kind, unsigned seed) {
  mi::EmdProblem p = mi::random_emd_problem(n, m, seed);
  std::mt19937 rng(seed * 7919u + 13u);
  if (kind == 1) {
    std::uniform_int_distribution<int> c3(0, 2), w(1, 4);
    for (double& c : p.cost) c = c3(rng);
    for (double& v : p.a) v = w(rng);
    for (double& v : p.b) v = w(rng);
  } else if (kind == 2) {
    std::bernoulli_distribution zero(0.3);
    for (double& v : p.a)
      if (zero(rng)) v = 0;
    for (double& v : p.b)
      if (zero(rng)) v = 0;
    p.a[0] = std::max(p.a[0], 0.1);
    p.b[m - 1] = std::max(p.b[m - 1], 0.1);
  } else if (kind == 3) {
    for (double& c : p.cost) c = 0.25;
  }
  return p;
}

// Checks a flow's marginals against the normalised masses.
void check_marginals(const mi::EmdProblem& p, const std::vector<mi::Flow>& flow) {
  double sa = 0, sb = 0;
  for (double v : p.a) sa += v;
  for (double v : p.b) sb += v;
  std::vector<double> ra(p.a.size(), 0.0), rb(p.b.size(), 0.0);
  for (const auto& f : flow) {
    REQUIRE(f.amount > 0);
    ra[f.i] += f.amount;
    rb[f.j] += f.amount;
  }
  for (size_t i = 0; i < ra.size(); ++i) CHECK(ra[i] == Approx(p.a[i] / sa).margin(1e-11));
  for (size_t j = 0; j < rb.size(); ++j) CHECK(rb[j] == Approx(p.b[j] / sb).margin(1e-11));
}
}  // namespace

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

TEST_CASE("EMD is symmetric and matches POT's ot.emd2 and LEMON to 1e-9 relative", "[emd][pot]") {
  std::vector<mi::EmdProblem> probs;
  const int sizes[][2] = {{1, 7}, {5, 5}, {10, 30}, {40, 25}, {100, 100}, {200, 180}};
  unsigned seed = 1;
  for (const auto& s : sizes)
    for (int r = 0; r < 3; ++r) probs.push_back(mi::random_emd_problem(s[0], s[1], seed++));
  // Unequal sizes with ties, zero masses and constant costs (variant_problem kinds 1-3).
  const int more[][2] = {{3, 50}, {50, 3}, {33, 70}, {150, 90}};
  for (const auto& s : more)
    for (int kind = 1; kind <= 3; ++kind)
      probs.push_back(variant_problem(s[0], s[1], kind, seed++));
  std::vector<double> ours;
  for (const auto& p : probs) {
    const double d = mi::emd(p.a, p.b, p.cost);
    REQUIRE(d >= 0);
    ours.push_back(d);
    CHECK(std::abs(mi::emd_lemon(p.a, p.b, p.cost) - d) <= 1e-9 * std::max(d, 1e-12));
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
  auto s = mi::run_pot(mi::find_emd_pot_script(CROWDCTL_SOURCE_DIR), probs, 1, &ref, &secs);
  INFO(s.message());
  REQUIRE(s);
  double worst = 0;
  for (size_t k = 0; k < probs.size(); ++k) {
    const double rel = std::abs(ours[k] - ref[k]) / std::max(std::abs(ref[k]), 1e-12);
    worst = std::max(worst, rel);
    INFO("problem " << k << " ours " << ours[k] << " POT " << ref[k]);
    CHECK(rel <= 1e-9);
  }
  WARN("EMD vs POT: worst relative difference " << worst << " over " << probs.size()
                                                << " problems");
}

TEST_CASE("Transportation simplex agrees with LEMON on random, tie-heavy and zero-mass problems",
          "[emd]") {
  const int sizes[][2] = {{2, 2},  {2, 9},  {9, 2},   {3, 17},  {17, 3},   {12, 12},
                          {40, 7}, {7, 40}, {45, 38}, {64, 64}, {120, 80}, {200, 200}};
  unsigned seed = 100;
  int count = 0;
  for (const auto& s : sizes)
    for (int kind = 0; kind < 4; ++kind)
      for (int r = 0; r < 2; ++r, ++seed, ++count) {
        const mi::EmdProblem p = variant_problem(s[0], s[1], kind, seed);
        std::vector<mi::Flow> flow;
        mi::EmdStats st;
        const double ours = mi::emd_transport(p.a, p.b, p.cost, &flow, &st);
        const double ref = mi::emd_lemon(p.a, p.b, p.cost);
        INFO("size " << s[0] << "x" << s[1] << " kind " << kind << " seed " << seed);
        REQUIRE(ours >= 0);
        REQUIRE(ref >= 0);
        CHECK_FALSE(st.fallback);
        CHECK(std::abs(ours - ref) <= 1e-9 * std::max(std::abs(ref), 1e-12));
        check_marginals(p, flow);
        // The flow's cost is the returned value.
        double fc = 0;
        for (const auto& f : flow) fc += f.amount * p.cost[static_cast<size_t>(f.i) * s[1] + f.j];
        CHECK(fc == Approx(ours).epsilon(1e-12).margin(1e-15));
      }
  CHECK(count == 96);
}

TEST_CASE("Transportation simplex handles degenerate structure", "[emd]") {
  SECTION("Should give 0 for identical histograms with a zero-diagonal cost") {
    const int n = 30;
    std::vector<double> a(n), c(n * n);
    for (int i = 0; i < n; ++i) a[i] = 1 + i % 3;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) c[i * n + j] = std::abs(i - j);
    CHECK(mi::emd_transport(a, a, c) == Approx(0).margin(1e-15));
  }
  SECTION("Should match the 1-D closed form (sorted cumulative masses)") {
    // On a line with cost |x_i - y_j| the EMD is the integral of |F_a - F_b|.
    const int n = 50, m = 37;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<double> x(n), y(m), a(n), b(m), c(n * m);
    for (auto& v : x) v = u(rng);
    for (auto& v : y) v = u(rng);
    std::sort(x.begin(), x.end());
    std::sort(y.begin(), y.end());
    for (auto& v : a) v = 1.0 / n;
    for (auto& v : b) v = 1.0 / m;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j) c[i * m + j] = std::abs(x[i] - y[j]);
    // Closed form: merge the points, integrate |F_a - F_b| between consecutive ones.
    std::vector<std::pair<double, double>> ev;  // (position, +mass a / -mass b)
    for (int i = 0; i < n; ++i) ev.push_back({x[i], a[i]});
    for (int j = 0; j < m; ++j) ev.push_back({y[j], -b[j]});
    std::sort(ev.begin(), ev.end());
    double F = 0, ref = 0;
    for (size_t k = 0; k + 1 < ev.size(); ++k) {
      F += ev[k].second;
      ref += std::abs(F) * (ev[k + 1].first - ev[k].first);
    }
    CHECK(mi::emd_transport(a, b, c) == Approx(ref).epsilon(1e-9));
  }
}
