// Dense, multi-directional crowds: phase-space grouping, velocity-aware assignment.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "sim/clip.h"
#include "sim/crowd.h"
#include "sim/motion.h"

using sim::CrowdClip;
using sim::CrowdMotion;
using sim::Vec2;

namespace {
// n characters on an interleaved lattice (0.8 m apart), alternately walking east and west at
// 1.3 m/s for `dur` seconds, sampled every 0.4 s, with a small deterministic wobble.
CrowdClip counter_flow(int n, double dur) {
  CrowdClip c;
  c.name = c.label = "counter_flow";
  c.duration = dur;
  const int side = static_cast<int>(std::ceil(std::sqrt(n)));
  for (int k = 0; k < n; ++k) {
    sim::Track tr;
    tr.id = k;
    const Vec2 p0{0.8 * (k % side), 0.8 * (k / side)};
    const double vx = (k % 2 == 0 ? 1.3 : -1.3) * (1 + 0.03 * std::sin(k * 1.7));
    for (double t = 0; t <= dur + 1e-9; t += 0.4) {
      tr.t.push_back(t);
      tr.p.push_back({p0.x + vx * t, p0.y + 0.05 * std::sin(0.9 * t + k)});
    }
    c.tracks.push_back(tr);
  }
  return c;
}
sim::MotionFitParams phase_params() {
  sim::MotionFitParams p;
  p.grouping = sim::MotionGrouping::kPhaseSpace;
  p.max_groups = 12;
  p.steps = 21;
  return p;
}
}  // namespace

TEST_CASE("Phase-space grouping separates counter-flows that start side by side",
          "[motion][dense]") {
  const CrowdClip clip = counter_flow(40, 8.0);
  CrowdMotion m;
  std::vector<int> lab;
  REQUIRE(sim::fit_crowd_motion(clip, phase_params(), &m, &lab));
  REQUIRE(m.valid());
  REQUIRE(m.num_groups() >= 2);
  CHECK(m.num_groups() <= 12);
  // Every group holds one heading only.
  for (int g = 0; g < m.num_groups(); ++g) {
    int east = 0, west = 0;
    for (size_t k = 0; k < lab.size(); ++k)
      if (lab[k] == g) (k % 2 == 0 ? east : west)++;
    INFO("group " << g << ": " << east << " east, " << west << " west");
    CHECK((east == 0 || west == 0));
  }
  // The flows overlap in space at the start (an eastward and a westward group start on
  // nearly the same spot) and part.
  double start_gap = 1e9, end_gap = 0;
  for (int g = 0; g < m.num_groups(); ++g)
    for (int h = 0; h < m.num_groups(); ++h) {
      const auto& a = m.groups[g].steps;
      const auto& b = m.groups[h].steps;
      const bool ga_east = a.back().mean.x > a.front().mean.x;
      const bool hb_east = b.back().mean.x > b.front().mean.x;
      if (!ga_east || hb_east) continue;
      const double d0 = sim::length(a.front().mean - b.front().mean);
      if (d0 < start_gap) {
        start_gap = d0;
        end_gap = sim::length(a.back().mean - b.back().mean);
      }
    }
  CHECK(start_gap < 0.5);
  CHECK(end_gap > 3.0);
  SECTION("Should reject out-of-range phase-space settings") {
    sim::MotionFitParams p = phase_params();
    p.velocity_time = 0;
    CHECK_THAT(sim::fit_crowd_motion(clip, p, &m).message(), Catch::Contains("velocity_time"));
    p = phase_params();
    p.max_groups = sim::kMaxFitGroups + 1;
    CHECK_THAT(sim::fit_crowd_motion(clip, p, &m).message(), Catch::Contains("max_groups"));
    p = phase_params();
    p.key_frames = 1;
    CHECK_THAT(sim::fit_crowd_motion(clip, p, &m).message(), Catch::Contains("key_frames"));
  }
}

// The fit time of an 8 s window of 50 people is a benchmark figure (`crowdctl bench gmm`, the
// phase-space line), not a timed test: the machine is shared.

TEST_CASE("Assignment keeps headings, and a crowd at rest assigns as without velocity",
          "[crowd][assign][dense]") {
  // Two groups that start on the same spot, one walking east, one west, 6 m in 4 s.
  CrowdMotion m;
  m.steps = 5;
  m.duration = 4;
  for (int g = 0; g < 2; ++g) {
    sim::MotionGroup grp;
    grp.weight = 0.5;
    for (int i = 0; i < m.steps; ++i)
      grp.steps.push_back({{(g == 0 ? 1.5 : -1.5) * i, 0}, {1, 0, 1}});
    m.groups.push_back(grp);
  }
  REQUIRE(m.valid());
  auto crowd = [](sim::CrowdSim& s, bool moving) {
    std::vector<int> ids;
    for (int k = 0; k < 36; ++k) {
      ids.push_back(s.add_agent({0.8 * (k % 6), 0.8 * (k / 6)}));
      if (moving) s.set_velocity(ids.back(), {k % 2 == 0 ? 1.3 : -1.3, 0});
    }
    return ids;
  };
  SECTION("Should send each walking agent with the flow of its own heading") {
    sim::CrowdSim s;
    const auto ids = crowd(s, true);
    REQUIRE(s.command(ids, m, sim::CommandParams{}));
    // Group 0 walks east (+x): the motion's frame keeps the sign.
    for (int k = 0; k < 36; ++k) CHECK(s.agent_groups()[ids[k]] == (k % 2 == 0 ? 0 : 1));
    sim::CrowdSimDef d;
    d.assign_velocity_time = 0;  // positions only: half of them join the wrong flow
    sim::CrowdSim p(d);
    const auto pid = crowd(p, true);
    REQUIRE(p.command(pid, m, sim::CommandParams{}));
    int wrong = 0;
    for (int k = 0; k < 36; ++k) wrong += p.agent_groups()[pid[k]] != (k % 2 == 0 ? 0 : 1);
    CHECK(wrong >= 10);
  }
  SECTION("Should assign a crowd at rest exactly as the positions-only cost does") {
    sim::CrowdSim a;
    sim::CrowdSimDef d;
    d.assign_velocity_time = 0;
    sim::CrowdSim b(d);
    const auto ia = crowd(a, false), ib = crowd(b, false);
    REQUIRE(a.command(ia, m, sim::CommandParams{}));
    REQUIRE(b.command(ib, m, sim::CommandParams{}));
    CHECK(a.agent_groups() == b.agent_groups());
  }
  SECTION("Should cap set_velocity at max_speed and ignore NaN") {
    sim::CrowdSim s;
    const int i = s.add_agent({0, 0});
    s.set_velocity(i, {10, 0});
    CHECK(s.velocities()[i].x == Approx(s.def().max_speed));
    s.set_velocity(i, {std::nan(""), 0});
    CHECK(std::isfinite(s.velocities()[i].x));
  }
}
