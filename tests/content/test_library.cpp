// test_library.cpp - the crowd-clip library: every clip is valid, deterministic, walks at
// human speed from realistic spacing, and keeps out of its obstacles.
#include <catch2/catch.hpp>
#include <cmath>
#include <set>

#include "content/library.h"
#include "polygon_util.h"
#include "sim/clip.h"

using test_util::inside;

namespace {
double min_pair_distance(const std::vector<sim::Vec2>& p) {
  double m = 1e18;
  for (size_t i = 0; i < p.size(); ++i)
    for (size_t j = i + 1; j < p.size(); ++j) m = std::min(m, sim::length(p[i] - p[j]));
  return m;
}
}  // namespace

TEST_CASE("The library covers at least 16 motion types with unique names", "[library]") {
  const auto& lib = content::clip_library();
  const auto types = content::motion_types();
  CHECK(types.size() >= 16);
  for (const char* t : {"move", "turn", "rotate", "expand", "contract", "split2", "split3", "merge",
                        "line", "column", "circle", "wedge", "scatter", "gather", "flank", "gap"}) {
    INFO(t);
    CHECK(std::find(types.begin(), types.end(), t) != types.end());
  }
  std::set<std::string> names;
  for (const auto& s : lib) {
    CHECK(names.insert(s.name).second);
    CHECK_FALSE(s.label.empty());
    CHECK_FALSE(s.description.empty());
  }
  // move: 8 directions, several distances each
  std::set<std::string> move_labels;
  for (const auto& s : lib)
    if (s.motion_type == "move") move_labels.insert(s.label);
  CHECK(move_labels.size() == 8);
  sim::CrowdClip c;
  CHECK_FALSE(content::make_clip("no_such_clip", 10, 1, &c));
}

TEST_CASE("Every library clip is a valid clip at several crowd sizes", "[library]") {
  for (const auto& spec : content::clip_library()) {
    for (int n : {1, 7, 60}) {
      INFO(spec.name << " with " << n << " agents");
      sim::CrowdClip c;
      REQUIRE(content::make_clip(spec.name, n, 3, &c));
      CHECK(c.name == spec.name);
      CHECK(c.label == spec.label);
      CHECK(c.motion_type == spec.motion_type);
      REQUIRE(c.tracks.size() == static_cast<size_t>(n));
      CHECK(c.duration > 0);
      CHECK(c.duration < 120);
      // Round-trips through the JSON format, whose loader validates everything.
      sim::CrowdClip back;
      const auto st = sim::parse_clip_json(sim::clip_to_json(c), spec.name, &back);
      INFO(st.message());
      REQUIRE(st);
      double max_speed = 0;
      for (const auto& tr : c.tracks) {
        REQUIRE(tr.t.size() >= 2);
        CHECK(tr.t.front() == 0);
        CHECK(tr.t.back() == Approx(c.duration));
        for (size_t k = 1; k < tr.t.size(); ++k) {
          REQUIRE(sim::is_finite(tr.p[k]));
          max_speed =
              std::max(max_speed, sim::length(tr.p[k] - tr.p[k - 1]) / (tr.t[k] - tr.t[k - 1]));
        }
      }
      // Human walking speed: ~1.3 m/s with small per-person variation.
      CHECK(max_speed < 1.6);
      if (n > 1) CHECK(max_speed > 0.3);
    }
  }
}

TEST_CASE("Clips start from a blob with realistic spacing", "[library]") {
  sim::CrowdClip c;
  REQUIRE(content::make_clip("move_e_10m", 100, 1, &c));
  std::vector<sim::Vec2> start;
  for (const auto& tr : c.tracks) start.push_back(tr.p.front());
  const double d = min_pair_distance(start);
  CHECK(d > 0.55);
  CHECK(d < 1.0);
  SECTION("Should move the crowd 10 m east") {
    sim::Vec2 a, b;
    for (const auto& tr : c.tracks) a += tr.p.front(), b += tr.p.back();
    const sim::Vec2 shift = (b - a) / 100.0;
    CHECK(shift.x == Approx(10).margin(1e-6));
    CHECK(shift.y == Approx(0).margin(1e-6));
    CHECK(c.duration == Approx(10 / 1.3).margin(2.0));
  }
}

TEST_CASE("Formations end with realistic spacing", "[library]") {
  for (const char* name : {"line_x", "column_e", "circle", "wedge_n", "merge_x", "gather_e"}) {
    INFO(name);
    sim::CrowdClip c;
    REQUIRE(content::make_clip(name, 80, 2, &c));
    std::vector<sim::Vec2> end;
    for (const auto& tr : c.tracks) end.push_back(tr.p.back());
    CHECK(min_pair_distance(end) > 0.5);
  }
}

TEST_CASE("Splits end as separate groups", "[library]") {
  sim::CrowdClip c;
  REQUIRE(content::make_clip("split2_x", 100, 5, &c));
  int west = 0, east = 0;
  for (const auto& tr : c.tracks) (tr.p.back().x < tr.p.front().x ? west : east)++;
  CHECK(west == 50);
  CHECK(east == 50);
  REQUIRE(content::make_clip("split3_fan", 99, 5, &c));
  std::set<std::pair<long, long>> dirs;
  for (const auto& tr : c.tracks) {
    const auto d = tr.p.back() - tr.p.front();
    dirs.insert({std::lround(d.x), std::lround(d.y)});
  }
  CHECK(dirs.size() == 3);
}

TEST_CASE("Clips are deterministic for a seed and vary with it", "[library]") {
  sim::CrowdClip a, b, c;
  REQUIRE(content::make_clip("scatter", 50, 9, &a));
  REQUIRE(content::make_clip("scatter", 50, 9, &b));
  REQUIRE(content::make_clip("scatter", 50, 10, &c));
  CHECK(sim::clip_to_json(a) == sim::clip_to_json(b));
  CHECK(sim::clip_to_json(a) != sim::clip_to_json(c));
}

TEST_CASE("Gap clips carry obstacles and nobody walks through them", "[library]") {
  for (const char* name : {"gap_2m", "gap_4m"}) {
    for (int n : {5, 40, 150}) {
      INFO(name << " " << n);
      sim::CrowdClip c;
      REQUIRE(content::make_clip(name, n, 1, &c));
      REQUIRE(c.obstacles.size() == 2);
      int crossed = 0;
      for (const auto& tr : c.tracks) {
        // Dense check between samples too: linear segments of the clip.
        for (size_t k = 1; k < tr.p.size(); ++k)
          for (int s = 0; s <= 4; ++s) {
            const auto p = tr.p[k - 1] + (tr.p[k] - tr.p[k - 1]) * (s / 4.0);
            for (const auto& o : c.obstacles) REQUIRE_FALSE(inside(p, o.vertices));
          }
        crossed += tr.p.back().x > c.obstacles[0].vertices[1].x;
      }
      CHECK(crossed == n);  // everyone ends past the walls
    }
  }
}
