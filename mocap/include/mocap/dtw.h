// dtw.h - dynamic time warping with a Sakoe-Chiba band, and subsequence DTW.
#pragma once
#include <functional>
#include <limits>
#include <utility>
#include <vector>

namespace mocap::interaction {

/// Cost of aligning frame i of the first sequence with frame j of the second.
using CostFn = std::function<double(int i, int j)>;

struct DtwOptions {
  double band = 0.2;  ///< Sakoe-Chiba half-width as a fraction of the longer length [0, 1];
                      ///< widened where needed so a path always exists
  /// Stop early and return +inf once every cell of a row exceeds this (normalised) value.
  double abandon_above = std::numeric_limits<double>::infinity();
};

/// DTW with symmetric step weights (diagonal 2, horizontal/vertical 1), normalised by n + m so
/// that two identical sequences give the mean diagonal cost. Returns +inf if n or m is 0 (or on
/// early abandon). `path` (optional) receives the warping path, (0,0) first.
double dtw(int n, int m, const CostFn& cost, const DtwOptions& o = {},
           std::vector<std::pair<int, int>>* path = nullptr);

/// A cell cost for a search: cost(i, j) exactly when it is <= `budget`, otherwise any value
/// above `budget` not exceeding cost(i, j) (so a cheap bound can stand in for it).
using BoundedCostFn = std::function<double(int i, int j, double budget)>;

/// dtw() for a search with a threshold: exactly dtw() of the exact costs when that is
/// <= `threshold` (normalised, like the result); otherwise +inf or a value above `threshold`.
/// `lower(i, j)` must never exceed the cost: a cell is evaluated only if its best predecessor
/// plus its lower bound plus the lower-bound cost of the cheapest way to the end could still
/// stay within the threshold, and then with the budget that keeps it so. The cheap lower
/// bounds are computed for every band cell first. With threshold = +inf this is dtw().
double dtw_bounded(int n, int m, const BoundedCostFn& cost, const CostFn& lower, double threshold,
                   const DtwOptions& o = {});

/// Same as dtw() on a precomputed row-major n x m cost matrix.
double dtw_matrix(int n, int m, const std::vector<double>& cost, const DtwOptions& o = {},
                  std::vector<std::pair<int, int>>* path = nullptr);

/// A match of a query inside a longer sequence.
struct SubsequenceMatch {
  int begin = -1, end = -1;  ///< frames [begin, end] of the long sequence
  double cost = std::numeric_limits<double>::infinity();  ///< normalised by n + matched length
};

/// Subsequence DTW (free start and end in the long sequence of m frames; query of n frames).
/// Returns the `k` best non-overlapping matches, best first.
std::vector<SubsequenceMatch> subsequence_dtw(int n, int m, const CostFn& cost, int k = 1);

}  // namespace mocap::interaction
