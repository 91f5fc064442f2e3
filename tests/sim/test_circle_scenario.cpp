// test_circle_scenario.cpp - determinism: RVO2's circle scenario (content/circle_scenario.h,
// the one `crowdctl bench sim` runs) must give the pinned position hashes, bit for bit, in
// every build (native or portable instruction set, with or without asserts).
#include <catch2/catch.hpp>
#include <cmath>

#include "content/circle_scenario.h"

namespace {

// Sanitizer builds run the crowd step several times slower: the whole 1,000-agent run (11,697
// steps) is left to the optimised builds there; the prefixes run everywhere.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

void check_pinned(int agents, int steps, bool whole_run) {
  const content::PinnedCircle* pin = content::find_pinned_circle(agents, steps, whole_run);
  REQUIRE(pin != nullptr);
  const content::CircleResult r =
      content::run_circle(agents, whole_run ? 20000 : steps, /*stop_when_arrived=*/whole_run);
  INFO(agents << " agents: " << r.steps << " steps, arrived " << r.arrived << ", hash "
              << content::hash_hex(r.hash) << ", pinned " << content::hash_hex(pin->hash));
  CHECK(r.steps == steps);
  CHECK(r.arrived == whole_run);
  CHECK(r.hash == pin->hash);
}

}  // namespace

TEST_CASE("Circle scenario: placement and goals", "[crowd][circle]") {
  SECTION("Should place n agents evenly on the circle of radius 200 n / 250, goals opposite") {
    const int n = 40;
    const content::CircleRun run(n);
    const auto& p = run.sim().positions();
    REQUIRE(static_cast<int>(p.size()) == n);
    for (int i = 0; i < n; ++i) {
      CHECK(sim::length(p[i]) == Approx(content::circle_radius(n)));
      CHECK(sim::length(run.goals()[i] + p[i]) < 1e-12);
      CHECK(sim::length(p[(i + 1) % n] - p[i]) ==
            Approx(2 * content::circle_radius(n) * std::sin(M_PI / n)));
    }
    CHECK_FALSE(run.all_arrived());
  }
  SECTION("Should hash the position bits (x then y, agent order)") {
    const std::vector<sim::Vec2> a{{1, 2}, {3, 4}}, b{{2, 1}, {3, 4}}, c{{1, 2}, {3, 4}};
    CHECK(content::position_hash(a) == content::position_hash(c));
    CHECK(content::position_hash(a) != content::position_hash(b));
    CHECK(content::position_hash({{0.0, 0.0}}) != content::position_hash({{-0.0, 0.0}}));
    CHECK(content::hash_hex(0x27138168d0a1251fULL) == "27138168d0a1251f");
  }
  SECTION("Should find only the pinned runs") {
    CHECK(content::find_pinned_circle(1000, 11697, true) != nullptr);
    CHECK(content::find_pinned_circle(1000, 11697, false) == nullptr);
    CHECK(content::find_pinned_circle(1000, 11696, true) == nullptr);
    CHECK(content::find_pinned_circle(999, 500, false) == nullptr);
  }
}

TEST_CASE("Circle scenario: the crowd step gives the pinned bits", "[crowd][circle][determinism]") {
  SECTION("Should reproduce the whole 250-agent run (jam included), all arrived at its step") {
    check_pinned(250, 3653, true);
  }
  SECTION("Should reproduce the 10,000-agent prefix") {
    check_pinned(10000, 500, false);
  }
  SECTION("Should reproduce the whole 1,000-agent run (jam included), all arrived at its step") {
    if (kSanitized) {
      WARN("sanitizer build: the whole 1,000-agent run is checked in the optimised build only");
      return;
    }
    check_pinned(1000, 11697, true);
  }
}
