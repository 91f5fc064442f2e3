// polygon_util.h - polygon predicates the tests check the content against, written apart from
// the library's own (an even-odd point test and the shoelace area). Header-only.
#pragma once
#include <vector>

#include "sim/types.h"

namespace test_util {

/// Whether `p` is inside the simple polygon `poly` (even-odd rule; boundary points either way).
inline bool inside(sim::Vec2 p, const std::vector<sim::Vec2>& poly) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto a = poly[i], b = poly[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) in = !in;
  }
  return in;
}

/// The signed area of polygon `v` (positive when counter-clockwise).
inline double signed_area(const std::vector<sim::Vec2>& v) {
  double a = 0;
  for (size_t i = 0; i < v.size(); ++i) a += sim::cross(v[i], v[(i + 1) % v.size()]);
  return a / 2;
}

}  // namespace test_util
