// circle_scenario.h - the crowd benchmark's scenario, defined once for `crowdctl bench sim`
// and the determinism tests: RVO2's "circle" (J. van den Berg, S. J. Guy, J. Snape, M. C. Lin,
// D. Manocha, "RVO2 Library: Reciprocal Collision Avoidance for Real-Time Multi-Agent
// Simulation", UNC Chapel Hill, 2011; examples/Circle.cpp), the position hash that names a
// run's result bits, and the hashes the current code is pinned to.
//
// N agents evenly on a circle of radius 200 N / 250 (neighbours about 5 m apart), each walks
// to its antipode. dt 0.25 s, neighbour distance 15 m, at most 10 neighbours, time horizons
// 10 s, radius 1.5 m, max speed 2 m/s, preferred velocity = goal - position clamped to length 1
// (RVO2's rule), no acceleration limit (RVO2 has none).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "sim/crowd.h"
#include "sim/types.h"

namespace content {

/// Time step of the circle runs, s (RVO2's example).
constexpr double kCircleDt = 0.25;

/// The simulator settings of the circle scenario (see the file comment).
sim::CrowdSimDef circle_def();
/// Radius of the start circle for n agents, m: 200 n / 250.
double circle_radius(int n);
/// Start of agent i of n [0, n): angle 2 pi i / n on the circle. Its goal is the antipode.
sim::Vec2 circle_start(int n, int i);

/// One circle run on sim::CrowdSim: n agents placed and given their goals.
class CircleRun {
 public:
  /// n agents [1, 2,000,000].
  explicit CircleRun(int n);
  /// One step of dt seconds [> 0]; usually kCircleDt.
  void step(double dt = kCircleDt) {
    sim_.step(dt);
    ++steps_;
  }
  /// true when every agent is within one radius of its goal (the end of a whole run).
  bool all_arrived() const;
  int steps() const { return steps_; }
  const sim::CrowdSim& sim() const { return sim_; }
  const std::vector<sim::Vec2>& goals() const { return goals_; }

 private:
  sim::CrowdSim sim_;
  std::vector<sim::Vec2> goals_;
  int steps_ = 0;
};

/// What a run ended with.
struct CircleResult {
  int steps = 0;           ///< steps run
  bool arrived = false;    ///< all agents arrived (the run stopped there)
  std::uint64_t hash = 0;  ///< position_hash of the final positions
};
/// Runs n agents [1, 2,000,000] for max_steps [>= 0] steps of kCircleDt, stopping early when
/// all arrived if stop_when_arrived.
CircleResult run_circle(int n, int max_steps, bool stop_when_arrived);

/// FNV-1a (64-bit) over the bits of every position, x then y, in agent order: equal hashes mean
/// (practically) the same bits.
std::uint64_t position_hash(const std::vector<sim::Vec2>& positions);
/// 16 lower-case hex digits.
std::string hash_hex(std::uint64_t hash);

/// A circle run whose final positions the current code must reproduce bit for bit (any
/// instruction set: the crowd step forms no fused multiply-adds).
struct PinnedCircle {
  int agents;
  int steps;           ///< steps run (for a whole run: the step at which all arrived)
  bool whole_run;      ///< the run stops at `steps` because all arrived
  std::uint64_t hash;  ///< position_hash after `steps`
};
/// Every pinned run: the whole runs of 250 and 1,000 agents, the first 500 steps of 10,000 and
/// 100,000 agents.
const std::vector<PinnedCircle>& pinned_circles();
/// The pinned run with these agents and steps (and whether it stopped because all arrived), or
/// nullptr.
const PinnedCircle* find_pinned_circle(int agents, int steps, bool arrived);

}  // namespace content
