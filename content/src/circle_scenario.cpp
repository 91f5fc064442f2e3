// circle_scenario.cpp - RVO2's circle scenario, its position hash and the pinned runs.
#include "content/circle_scenario.h"

#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace content {

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

sim::CrowdSimDef circle_def() {
  sim::CrowdSimDef d;
  d.radius = 1.5;
  d.max_speed = 2;
  d.max_accel = std::numeric_limits<double>::infinity();
  d.neighbor_dist = 15;
  d.max_neighbors = 10;
  d.time_horizon = 10;
  d.time_horizon_obst = 10;
  d.goal_speed = 1;  // RVO2 Circle: pref velocity = goal - pos, clamped to length 1
  d.arrive_time = 1;
  d.max_step = 0.25;
  return d;
}

double circle_radius(int n) {
  return 200.0 * n / 250.0;
}

sim::Vec2 circle_start(int n, int i) {
  const double a = 2 * kPi * i / n;
  const double r = circle_radius(n);
  return {r * std::cos(a), r * std::sin(a)};
}

CircleRun::CircleRun(int n) : sim_(circle_def()) {
  assert(n >= 1 && n <= 2000000 && "CircleRun: agents must be in [1, 2,000,000]");
  goals_.resize(n);
  for (int i = 0; i < n; ++i) {
    const sim::Vec2 p = circle_start(n, i);
    sim_.add_agent(p);
    goals_[i] = p * -1.0;
    sim_.set_goal(i, goals_[i]);
  }
}

bool CircleRun::all_arrived() const {
  const double r = sim_.def().radius;
  const auto& p = sim_.positions();
  for (size_t i = 0; i < goals_.size(); ++i) {
    if (sim::length_sq(p[i] - goals_[i]) > r * r) return false;
  }
  return true;
}

CircleResult run_circle(int n, int max_steps, bool stop_when_arrived) {
  CircleRun run(n);
  CircleResult r;
  while (run.steps() < max_steps) {
    run.step();
    if (stop_when_arrived && run.all_arrived()) {
      r.arrived = true;
      break;
    }
  }
  r.steps = run.steps();
  r.hash = position_hash(run.sim().positions());
  return r;
}

std::uint64_t position_hash(const std::vector<sim::Vec2>& positions) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const sim::Vec2& q : positions) {
    for (double d : {q.x, q.y}) {
      std::uint64_t bits;
      std::memcpy(&bits, &d, sizeof bits);
      h = (h ^ bits) * 1099511628211ULL;
    }
  }
  return h;
}

std::string hash_hex(std::uint64_t hash) {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash));
  return hex;
}

const std::vector<PinnedCircle>& pinned_circles() {
  // What `crowdctl bench sim --agents 250 1000 10000 100000 --json` runs: whole runs up to
  // 2,000 agents (until all arrived), the first 500 steps above.
  static const std::vector<PinnedCircle> pins = {
      {250, 3653, true, 0x9c6caa753da9dd30ULL},
      {1000, 11697, true, 0x27138168d0a1251fULL},
      {10000, 500, false, 0x61315bb020c20ce2ULL},
      {100000, 500, false, 0x894cf3c90331daddULL},
  };
  return pins;
}

const PinnedCircle* find_pinned_circle(int agents, int steps, bool arrived) {
  for (const PinnedCircle& p : pinned_circles()) {
    if (p.agents == agents && p.steps == steps && p.whole_run == arrived) return &p;
  }
  return nullptr;
}

}  // namespace content
