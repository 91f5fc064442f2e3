// grid.cpp - uniform-grid helpers: the minimum distance between points (benchmarks, checks).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "sim/crowd.h"

namespace sim {

double min_pair_distance(const std::vector<Vec2>& points, double cutoff) {
  const int n = static_cast<int>(points.size());
  if (n < 2 || !(cutoff > 0)) return cutoff;
  // Spatial hash with cell = cutoff; a pair closer than cutoff lies in adjacent cells.
  std::uint32_t m = 16;
  while (m < 2u * static_cast<std::uint32_t>(n)) m <<= 1;
  const std::uint32_t mask = m - 1;
  const double inv = 1 / cutoff;
  std::vector<std::int32_t> cx(n), cy(n);
  std::vector<std::uint32_t> start(m + 1, 0), bucket(n);
  auto hash = [mask](std::int32_t x, std::int32_t y) {
    return ((static_cast<std::uint32_t>(x) * 73856093u) ^
            (static_cast<std::uint32_t>(y) * 19349663u)) &
           mask;
  };
  for (int i = 0; i < n; ++i) {
    cx[i] = static_cast<std::int32_t>(std::clamp(std::floor(points[i].x * inv), -1e9, 1e9));
    cy[i] = static_cast<std::int32_t>(std::clamp(std::floor(points[i].y * inv), -1e9, 1e9));
    bucket[i] = hash(cx[i], cy[i]);
    ++start[bucket[i] + 1];
  }
  for (std::uint32_t b = 0; b < m; ++b) start[b + 1] += start[b];
  std::vector<int> order(n);
  std::vector<std::uint32_t> cursor(start.begin(), start.end() - 1);
  for (int i = 0; i < n; ++i) order[cursor[bucket[i]]++] = i;
  double best = cutoff * cutoff;
  for (int i = 0; i < n; ++i) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const std::int32_t qx = cx[i] + dx, qy = cy[i] + dy;
        const std::uint32_t b = hash(qx, qy);
        for (std::uint32_t k = start[b]; k < start[b + 1]; ++k) {
          const int j = order[k];
          if (j <= i || cx[j] != qx || cy[j] != qy) continue;
          best = std::min(best, length_sq(points[i] - points[j]));
        }
      }
    }
  }
  return std::sqrt(best);
}

}  // namespace sim
