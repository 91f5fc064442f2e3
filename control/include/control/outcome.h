// outcome.h - what a command did to a crowd, from the agents' positions before and after: the
// centroid's travel and direction, the spread ratio and the Procrustes turn. Used by the game's
// headless report and by the real-hands evaluation (realhands.h), which scores outcomes.
#pragma once
#include <vector>

#include "control/touch.h"

namespace control {

/// The crowd's outcome of one answer.
struct CrowdOutcome {
  Vec2 displacement;         ///< centroid end - start, world metres (y up)
  double travel = 0;         ///< |displacement|, m
  double direction_deg = 0;  ///< of the displacement, counter-clockwise from east
  double spread_ratio = 1;   ///< RMS spread end / start
  double rotation_deg = 0;   ///< Procrustes angle, counter-clockwise positive (y up)
};
/// Measures the outcome from the agents' start and end positions (same order, same size).
CrowdOutcome measure_outcome(const std::vector<Vec2>& start, const std::vector<Vec2>& end);

}  // namespace control
