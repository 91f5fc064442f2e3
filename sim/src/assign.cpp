// assign.cpp - exact minimum-cost assignment of many agents to few groups with fixed counts
// (a transportation problem with g <= ~16 sinks and n up to 10^5 sources).
//
// Method: successive shortest paths on the *sink* graph. Items are inserted one at a time; an
// item goes to the sink minimising its reduced cost c(i,g) - psi(g). If that sink is full, a
// shortest path over sinks is found with Dijkstra (g nodes, dense): the arc g -> h moves the
// item of g that is cheapest to move to h (cost c(k,h) - c(k,g), kept in one lazy min-heap per
// ordered sink pair), with reduced costs made non-negative by the potentials psi. The
// invariant "every placed item sits at a sink minimising c(k,.) - psi(.)" is the
// complementary-slackness condition, so the final full assignment is optimal.
// Cost: O(n g) for items whose best sink has room, O(g^2 + path * g log n) otherwise.
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include "crowd_internal.h"
#include "sim/crowd.h"

namespace sim {
namespace detail {

std::vector<int> proportional_counts(const std::vector<double>& weights, int n) {
  const int g = static_cast<int>(weights.size());
  std::vector<int> counts(g, 0);
  if (g == 0 || n <= 0) return counts;
  std::vector<double> w(g);
  double sum = 0;
  for (int j = 0; j < g; ++j) {
    w[j] = (std::isfinite(weights[j]) && weights[j] > 0) ? weights[j] : 0;
    sum += w[j];
  }
  if (!(sum > 0)) {
    std::fill(w.begin(), w.end(), 1.0);
    sum = g;
  }
  std::vector<std::pair<double, int>> rem(g);
  int total = 0;
  for (int j = 0; j < g; ++j) {
    const double exact = w[j] / sum * n;
    counts[j] = std::min(n, static_cast<int>(std::floor(exact)));
    total += counts[j];
    rem[j] = {exact - counts[j], j};
  }
  // Largest remainder; ties to the lower index.
  std::stable_sort(rem.begin(), rem.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  for (int k = 0; total < n; k = (k + 1) % g) {
    ++counts[rem[k].second];
    ++total;
  }
  while (total > n) {  // only with pathological rounding
    for (int j = g - 1; j >= 0 && total > n; --j) {
      if (counts[j] > 0) {
        --counts[j];
        --total;
      }
    }
  }
  return counts;
}

namespace {
struct HeapItem {
  double key;
  int item;
};
struct HeapGreater {
  bool operator()(const HeapItem& a, const HeapItem& b) const {
    return a.key > b.key || (a.key == b.key && a.item > b.item);
  }
};
}  // namespace

namespace {
// The exact solver, starting from potentials `psi` (any values are valid starting potentials:
// nothing is placed yet); returns the final potentials in `psi`.
std::vector<int> solve(const std::vector<double>& cost, int n, int g, const std::vector<int>& caps,
                       std::vector<double>& psi);
}  // namespace

std::vector<int> min_cost_assignment(const std::vector<double>& cost, int n, int g,
                                     const std::vector<int>& caps) {
  assert(static_cast<int>(cost.size()) == n * g && "cost must be n x g row-major");
  assert(static_cast<int>(caps.size()) == g && "one capacity per sink");
  assert(std::accumulate(caps.begin(), caps.end(), 0) == n && "capacities must sum to n");
  if (n == 0 || g == 0) return std::vector<int>(n, -1);
  if (g == 1) return std::vector<int>(n, 0);
  std::vector<double> psi(g, 0.0);
  // Warm start for large n: solve an evenly strided subsample with proportional capacities and
  // start from its potentials, so most items then take the fast path. Exactness is unaffected.
  constexpr int kSample = 512;
  if (n > 4 * kSample && g > 2) {
    const int stride = n / kSample;
    const int m = n / stride;
    std::vector<double> sub(static_cast<size_t>(m) * g);
    for (int k = 0; k < m; ++k)
      std::copy_n(&cost[static_cast<size_t>(k) * stride * g], g, &sub[static_cast<size_t>(k) * g]);
    std::vector<double> w(caps.begin(), caps.end());
    solve(sub, m, g, proportional_counts(w, m), psi);
  }
  return solve(cost, n, g, caps, psi);
}

namespace {
std::vector<int> solve(const std::vector<double>& cost, int n, int g, const std::vector<int>& caps,
                       std::vector<double>& psi) {
  std::vector<int> sink(n, -1);
  std::vector<int> count(g, 0);
  // heaps[a * g + b]: items in sink a keyed by c(k,b) - c(k,a); stale entries skipped lazily.
  std::vector<std::vector<HeapItem>> heaps(static_cast<size_t>(g) * g);
  const HeapGreater cmp;
  auto place = [&](int k, int s) {
    sink[k] = s;
    ++count[s];
    const double* ck = &cost[static_cast<size_t>(k) * g];
    for (int b = 0; b < g; ++b) {
      if (b == s) continue;
      auto& h = heaps[static_cast<size_t>(s) * g + b];
      h.push_back({ck[b] - ck[s], k});
      std::push_heap(h.begin(), h.end(), cmp);
    }
  };
  auto top = [&](int a, int b) -> const HeapItem* {
    auto& h = heaps[static_cast<size_t>(a) * g + b];
    while (!h.empty() && sink[h.front().item] != a) {
      std::pop_heap(h.begin(), h.end(), cmp);
      h.pop_back();
    }
    return h.empty() ? nullptr : &h.front();
  };

  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(g);
  std::vector<int> pred(g), pred_item(g);
  std::vector<char> done(g);
  for (int i = 0; i < n; ++i) {
    const double* ci = &cost[static_cast<size_t>(i) * g];
    int best = 0;
    double best_val = kInf;
    for (int s = 0; s < g; ++s) {
      const double v = ci[s] - psi[s];
      if (v < best_val) {
        best_val = v;
        best = s;
      }
    }
    if (count[best] < caps[best]) {  // fast path: the best sink has room
      place(i, best);
      continue;
    }
    // Dijkstra over sinks from the item (start labels = reduced item costs).
    for (int s = 0; s < g; ++s) {
      dist[s] = ci[s] - psi[s];
      pred[s] = -1;
      pred_item[s] = -1;
      done[s] = 0;
    }
    int target = -1;
    for (int it = 0; it < g; ++it) {
      int a = -1;
      for (int s = 0; s < g; ++s) {
        if (!done[s] && (a < 0 || dist[s] < dist[a])) a = s;
      }
      done[a] = 1;
      if (count[a] < caps[a]) {
        target = a;
        break;
      }
      for (int b = 0; b < g; ++b) {
        if (done[b]) continue;
        const HeapItem* t = top(a, b);
        if (!t) continue;
        const double nd = dist[a] + std::max(0.0, t->key - psi[b] + psi[a]);
        if (nd < dist[b]) {
          dist[b] = nd;
          pred[b] = a;
          pred_item[b] = t->item;
        }
      }
    }
    assert(target >= 0 && "capacities sum to n, so a sink with room exists");
    // Potentials: psi += min(dist, dist[target]) keeps all reduced sink arcs non-negative.
    const double dt = dist[target];
    for (int s = 0; s < g; ++s) psi[s] += std::min(dist[s], dt);
    // Augment along the path: move each path item one sink forward, then place i.
    for (int b = target; pred[b] >= 0; b = pred[b]) {
      const int k = pred_item[b];
      --count[sink[k]];
      place(k, b);
    }
    int first = target;
    while (pred[first] >= 0) first = pred[first];
    place(i, first);
  }
  return sink;
}
}  // namespace

}  // namespace detail

std::vector<int> assign_to_groups(const std::vector<Vec2>& points,
                                  const std::vector<Vec2>& group_pos,
                                  const std::vector<double>& weights) {
  assert(group_pos.size() == weights.size() && "one weight per group position");
  const int n = static_cast<int>(points.size());
  const int g = static_cast<int>(group_pos.size());
  if (g == 0) return std::vector<int>(n, -1);
  std::vector<double> cost(static_cast<size_t>(n) * g);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < g; ++j) {
      const double d = length(points[i] - group_pos[j]);  // travel distance
      cost[static_cast<size_t>(i) * g + j] = std::isfinite(d) ? d : 1e300;
    }
  }
  return detail::min_cost_assignment(cost, n, g, detail::proportional_counts(weights, n));
}

}  // namespace sim
