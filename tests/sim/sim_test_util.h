// sim_test_util.h - the scenes the crowd and navigation tests share: axis-aligned boxes, a
// wall across the world with one gap, and square blocks of agents. Header-only.
#pragma once
#include <vector>

#include "sim/crowd.h"

namespace sim_test {

/// The box [x0, x1] x [y0, y1] as a counter-clockwise obstacle.
inline sim::Obstacle rect(double x0, double y0, double x1, double y1) {
  return sim::Obstacle{{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
}

/// A wall across x in [-1, 1] of a 40 x 20 world with a gap of `gap` m at y = 0.
inline std::vector<sim::Obstacle> wall_with_gap(double gap) {
  return {rect(-1, gap / 2, 1, 10), rect(-1, -10, 1, -gap / 2)};
}

/// Adds `side` x `side` agents on a square lattice, `spacing` apart, centred at `c`; returns
/// their ids.
inline std::vector<int> add_block(sim::CrowdSim& sim, int side, double spacing, sim::Vec2 c) {
  std::vector<int> ids;
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x)
      ids.push_back(sim.add_agent(
          c + sim::Vec2((x - (side - 1) / 2.0) * spacing, (y - (side - 1) / 2.0) * spacing)));
  return ids;
}

}  // namespace sim_test
