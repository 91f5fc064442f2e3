// dtw.cpp - banded DTW and subsequence DTW (see dtw.h).
#include "mocap/dtw.h"

#include <algorithm>
#include <cmath>

namespace mocap::interaction {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// Column range [lo, hi] of row i: cells with |i (m-1) - j (n-1)| <= W (symmetric in the two
// sequences, so dtw(x, y) == dtw(y, x)).
void band_range(int i, int n, int m, double W, int& lo, int& hi) {
  if (n == 1) {
    lo = 0, hi = m - 1;
    return;
  }
  const double c = static_cast<double>(i) * (m - 1);
  lo = std::max(0, static_cast<int>(std::ceil((c - W) / (n - 1) - 1e-9)));
  hi = std::min(m - 1, static_cast<int>(std::floor((c + W) / (n - 1) + 1e-9)));
}
}  // namespace

double dtw(int n, int m, const CostFn& cost, const DtwOptions& o,
           std::vector<std::pair<int, int>>* path) {
  if (path) path->clear();
  if (n <= 0 || m <= 0) return kInf;
  // Band: |i/(n-1) - j/(m-1)| <= band, widened to at least one step of the longer sequence.
  const double W = std::max(std::clamp(o.band, 0.0, 1.0) * (n - 1) * (m - 1),
                            static_cast<double>(std::max(n - 1, m - 1)));
  const double norm = n + m;
  std::vector<double> D(static_cast<size_t>(n) * m, kInf);
  std::vector<double> C(path ? static_cast<size_t>(n) * m : 0, 0.0);
  auto at = [&](int i, int j) -> double& { return D[static_cast<size_t>(i) * m + j]; };
  for (int i = 0; i < n; ++i) {
    int lo, hi;
    band_range(i, n, m, W, lo, hi);
    double row_min = kInf;
    for (int j = lo; j <= hi; ++j) {
      double best = kInf;
      double c = 0;
      if (i == 0 && j == 0) {
        c = cost(0, 0);
        best = 2 * c;
      } else {
        const double up = i > 0 ? at(i - 1, j) : kInf;
        const double left = j > 0 ? at(i, j - 1) : kInf;
        const double diag = (i > 0 && j > 0) ? at(i - 1, j - 1) : kInf;
        if (up == kInf && left == kInf && diag == kInf) continue;
        c = cost(i, j);
        best = std::min({up + c, left + c, diag + 2 * c});
      }
      at(i, j) = best;
      if (path) C[static_cast<size_t>(i) * m + j] = c;
      row_min = std::min(row_min, best);
    }
    if (row_min / norm > o.abandon_above) return kInf;
  }
  const double total = at(n - 1, m - 1);
  if (path && total < kInf) {
    int i = n - 1, j = m - 1;
    path->push_back({i, j});
    while (i > 0 || j > 0) {
      // The predecessor the recurrence chose (same weights as the forward pass).
      const double c = C[static_cast<size_t>(i) * m + j];
      const double up = i > 0 ? at(i - 1, j) + c : kInf;
      const double left = j > 0 ? at(i, j - 1) + c : kInf;
      const double diag = (i > 0 && j > 0) ? at(i - 1, j - 1) + 2 * c : kInf;
      if (diag <= up && diag <= left)
        --i, --j;
      else if (up <= left)
        --i;
      else
        --j;
      path->push_back({i, j});
    }
    std::reverse(path->begin(), path->end());
  }
  return total / norm;
}

double dtw_bounded(int n, int m, const BoundedCostFn& cost, const CostFn& lower, double threshold,
                   const DtwOptions& o) {
  if (!(threshold < kInf))
    return dtw(
        n, m, [&](int i, int j) { return cost(i, j, kInf); }, o);
  if (n <= 0 || m <= 0) return kInf;
  const double W = std::max(std::clamp(o.band, 0.0, 1.0) * (n - 1) * (m - 1),
                            static_cast<double>(std::max(n - 1, m - 1)));
  const double norm = n + m;
  // Slack so that rounding in the bound sums never prunes a cell of a path within threshold
  // (pruning is only an optimisation: a kept cell costs time, not exactness).
  const double limit = threshold * norm * (1 + 1e-9) + 1e-300;
  const size_t nm = static_cast<size_t>(n) * m;
  std::vector<double> L(nm, kInf), B(nm, kInf), D(nm, kInf);
  std::vector<int> lo(n), hi(n);
  for (int i = 0; i < n; ++i) {
    band_range(i, n, m, W, lo[i], hi[i]);
    for (int j = lo[i]; j <= hi[i]; ++j) L[static_cast<size_t>(i) * m + j] = lower(i, j);
  }
  auto id = [m](int i, int j) { return static_cast<size_t>(i) * m + j; };
  // B(i, j): lower-bound cost of the cheapest way from (i, j) to (n-1, m-1), excluding (i, j).
  for (int i = n - 1; i >= 0; --i)
    for (int j = hi[i]; j >= lo[i]; --j) {
      if (i == n - 1 && j == m - 1) {
        B[id(i, j)] = 0;
        continue;
      }
      double b = kInf;
      if (i + 1 < n) b = std::min(b, B[id(i + 1, j)] + L[id(i + 1, j)]);
      if (j + 1 < m) b = std::min(b, B[id(i, j + 1)] + L[id(i, j + 1)]);
      if (i + 1 < n && j + 1 < m) b = std::min(b, B[id(i + 1, j + 1)] + 2 * L[id(i + 1, j + 1)]);
      B[id(i, j)] = b;
    }
  if (2 * L[0] + B[0] > limit) return kInf;  // the whole lower bound is above the threshold
  for (int i = 0; i < n; ++i) {
    double row_min = kInf;
    for (int j = lo[i]; j <= hi[i]; ++j) {
      // The cell can lie on a path within the limit only if its cost c satisfies
      // min(up + c, left + c, diag + 2 c) + B <= limit, i.e. c <= budget.
      const double R = limit - B[id(i, j)];
      double up = kInf, left = kInf, diag = kInf, budget;
      if (i == 0 && j == 0) {
        budget = R / 2;
      } else {
        up = i > 0 ? D[id(i - 1, j)] : kInf;
        left = j > 0 ? D[id(i, j - 1)] : kInf;
        diag = (i > 0 && j > 0) ? D[id(i - 1, j - 1)] : kInf;
        if (up == kInf && left == kInf && diag == kInf) continue;
        budget = std::max(R - std::min(up, left), (R - diag) / 2);
      }
      if (L[id(i, j)] > budget) continue;
      const double c = cost(i, j, budget);
      if (c > budget) continue;
      const double best = i == 0 && j == 0 ? 2 * c : std::min({up + c, left + c, diag + 2 * c});
      D[id(i, j)] = best;
      row_min = std::min(row_min, best);
    }
    if (row_min == kInf || row_min / norm > o.abandon_above) return kInf;
  }
  const double total = D[id(n - 1, m - 1)];
  return total < kInf ? total / norm : kInf;
}

double dtw_matrix(int n, int m, const std::vector<double>& cost, const DtwOptions& o,
                  std::vector<std::pair<int, int>>* path) {
  return dtw(
      n, m, [&](int i, int j) { return cost[static_cast<size_t>(i) * m + j]; }, o, path);
}

std::vector<SubsequenceMatch> subsequence_dtw(int n, int m, const CostFn& cost, int k) {
  std::vector<SubsequenceMatch> out;
  if (n <= 0 || m <= 0 || k <= 0) return out;
  // D: accumulated cost with symmetric weights; S: start column; L: matched length in the long
  // sequence is end - start + 1, used for normalisation by n + length.
  std::vector<double> C(static_cast<size_t>(n) * m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) C[static_cast<size_t>(i) * m + j] = cost(i, j);
  std::vector<bool> used(m, false);
  for (int round = 0; round < k; ++round) {
    std::vector<double> D(static_cast<size_t>(n) * m, kInf);
    std::vector<int> S(static_cast<size_t>(n) * m, 0);
    auto idx = [&](int i, int j) { return static_cast<size_t>(i) * m + j; };
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j) {
        if (used[j]) continue;
        const double c = C[idx(i, j)];
        if (i == 0) {
          D[idx(i, j)] = 2 * c;  // free start
          S[idx(i, j)] = j;
          continue;
        }
        double best = kInf;
        int s = j;
        auto consider = [&](int pi, int pj, double v) {
          if (pi < 0 || pj < 0 || D[idx(pi, pj)] == kInf) return;
          // Compare normalised costs so that long and short paths compete fairly.
          const double len = n + (j - S[idx(pi, pj)] + 1);
          const double bl = n + (j - s + 1);
          if (best == kInf || (D[idx(pi, pj)] + v) / len < best / bl) {
            best = D[idx(pi, pj)] + v;
            s = S[idx(pi, pj)];
          }
        };
        consider(i - 1, j - 1, 2 * c);
        consider(i - 1, j, c);
        consider(i, j - 1, c);
        D[idx(i, j)] = best;
        S[idx(i, j)] = s;
      }
    SubsequenceMatch best;
    for (int j = 0; j < m; ++j) {
      const double d = D[idx(n - 1, j)];
      if (d == kInf) continue;
      const double v = d / (n + (j - S[idx(n - 1, j)] + 1));
      if (v < best.cost) best = {S[idx(n - 1, j)], j, v};
    }
    if (best.begin < 0) break;
    out.push_back(best);
    for (int j = best.begin; j <= best.end; ++j) used[j] = true;
  }
  return out;
}

}  // namespace mocap::interaction
