// outcome.cpp - see outcome.h.
#include "control/outcome.h"

#include <algorithm>
#include <cmath>

namespace control {

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

CrowdOutcome measure_outcome(const std::vector<Vec2>& start, const std::vector<Vec2>& end) {
  CrowdOutcome o;
  const size_t n = std::min(start.size(), end.size());
  if (n == 0) return o;
  Vec2 c0{0, 0}, c1{0, 0};
  for (size_t i = 0; i < n; ++i) {
    c0 = c0 + start[i];
    c1 = c1 + end[i];
  }
  c0 = c0 / static_cast<double>(n);
  c1 = c1 / static_cast<double>(n);
  double s0 = 0, s1 = 0, cross = 0, dot = 0;
  for (size_t i = 0; i < n; ++i) {
    const Vec2 a = start[i] - c0, b = end[i] - c1;
    s0 += a.x * a.x + a.y * a.y;
    s1 += b.x * b.x + b.y * b.y;
    cross += a.x * b.y - a.y * b.x;
    dot += a.x * b.x + a.y * b.y;
  }
  o.displacement = c1 - c0;
  o.travel = std::hypot(o.displacement.x, o.displacement.y);
  o.direction_deg = o.travel > 0 ? std::atan2(o.displacement.y, o.displacement.x) * 180 / kPi : 0;
  o.spread_ratio = s0 > 0 ? std::sqrt(s1 / s0) : 1;
  o.rotation_deg = (cross != 0 || dot != 0) ? std::atan2(cross, dot) * 180 / kPi : 0;
  return o;
}

}  // namespace control
