// Dense, multi-directional crowds: phase-space grouping, velocity-aware assignment.
#include <algorithm>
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
// `speed` m/s for `dur` seconds, sampled every 0.4 s, with a small deterministic wobble.
CrowdClip counter_flow(int n, double dur, double speed = 1.3) {
  CrowdClip c;
  c.name = c.label = "counter_flow";
  c.duration = dur;
  const int side = static_cast<int>(std::ceil(std::sqrt(n)));
  for (int k = 0; k < n; ++k) {
    sim::Track tr;
    tr.id = k;
    const Vec2 p0{0.8 * (k % side), 0.8 * (k / side)};
    const double vx = (k % 2 == 0 ? speed : -speed) * (1 + 0.03 * std::sin(k * 1.7));
    for (double t = 0; t <= dur + 1e-9; t += 0.4) {
      tr.t.push_back(t);
      tr.p.push_back({p0.x + vx * t, p0.y + 0.05 * std::sin(0.9 * t + k)});
    }
    c.tracks.push_back(tr);
  }
  return c;
}
// The largest eastward and westward travel (end mean x - start mean x) of a motion's groups.
void flow_travel(const CrowdMotion& m, double* east, double* west) {
  *east = 0;
  *west = 0;
  for (const auto& g : m.groups) {
    const double dx = g.steps.back().mean.x - g.steps.front().mean.x;
    *east = std::max(*east, dx);
    *west = std::min(*west, dx);
  }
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

TEST_CASE("Phase-space motions interpolate into a valid motion that keeps both flows",
          "[motion][dense]") {
  // Three counter-flows of different sizes and speeds, as a KNN answer would blend them.
  CrowdMotion a, b, c;
  REQUIRE(sim::fit_crowd_motion(counter_flow(40, 8.0), phase_params(), &a));
  REQUIRE(sim::fit_crowd_motion(counter_flow(30, 8.0, 0.9), phase_params(), &b));
  REQUIRE(sim::fit_crowd_motion(counter_flow(50, 8.0, 1.6), phase_params(), &c));
  double ae, aw, be, bw;
  flow_travel(a, &ae, &aw);
  flow_travel(b, &be, &bw);
  REQUIRE(ae > 1.0);
  REQUIRE(bw < -1.0);
  auto check_valid = [](const CrowdMotion& o) {
    REQUIRE(o.valid());
    for (const auto& g : o.groups)
      for (const auto& st : g.steps) {
        CHECK(std::isfinite(st.mean.x));
        CHECK(std::isfinite(st.mean.y));
        CHECK((st.cov.xx > 0 && st.cov.det() > 0));
      }
  };
  SECTION("Should lie between two motions and keep an eastward and a westward group") {
    CrowdMotion o;
    REQUIRE(sim::interpolate_motions({&a, &b}, {0.5, 0.5}, &o));
    check_valid(o);
    const double dab = sim::motion_distance(a, b);
    CHECK(sim::motion_distance(o, a) < dab);
    CHECK(sim::motion_distance(o, b) < dab);
    // Matching an eastward group of one with a westward group of the other would cancel
    // the travel: both flows keep at least half of the slower motion's.
    double oe, ow;
    flow_travel(o, &oe, &ow);
    CHECK(oe > 0.5 * std::min(ae, be));
    CHECK(ow < 0.5 * std::max(aw, bw));
  }
  SECTION("Should blend three motions into one that still separates the flows") {
    CrowdMotion o;
    REQUIRE(sim::interpolate_motions({&a, &b, &c}, {0.5, 0.2, 0.3}, &o));
    check_valid(o);
    CHECK(o.num_groups() >= 2);
    double oe, ow;
    flow_travel(o, &oe, &ow);
    CHECK(oe > 0.5 * std::min(ae, be));
    CHECK(ow < 0.5 * std::max(aw, bw));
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
