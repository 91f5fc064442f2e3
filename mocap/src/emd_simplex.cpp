// emd_simplex.cpp - exact EMD with a network simplex specialised to the dense bipartite
// transportation problem (see emd.h: emd_transport).
//
// [SECTION] Method
// Nodes are the n sources (rows) and m sinks (columns); arcs are the n x m cells, implicit (no
// graph is built). A basis is a spanning tree of n + m - 1 cells, rooted at source 0, with a
// parent, the parent cell, a depth and a dual potential per node (u for rows, v for columns;
// u_i + v_j = c_ij on every basic cell). Masses are integers (2^40 units, largest remainder, so
// both sides balance exactly and flows stay exact); costs and potentials are double.
//  * Initial basis: the row-minimum rule (each row ships to its cheapest open columns; every
//    allocation closes one line, so the n + m - 1 cells form a tree).
//  * Pricing: block search as in LEMON/POT (about sqrt(n m) cells a block, the most negative
//    reduced cost of the block enters), scanned by rows so the inner loop is min_j (c_ij - v_j).
//  * Leaving cell: LEMON's rule (the last blocking cell met walking the cycle from its apex in
//    the direction of the new flow), then the detached subtree is re-hung on the entering cell
//    by a depth-first walk that also shifts its potentials.
//  * A pivot budget guards against cycling on degenerate bases: past it the problem is solved
//    by LEMON's network simplex instead (counted in EmdStats::fallback; not seen in tests).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "mocap/emd.h"

namespace mocap::interaction {
namespace {

constexpr double kMassUnits = 1099511627776.0;  // 2^40

// Integer masses in units of 1/kMassUnits summing exactly to kMassUnits (largest remainder).
bool integer_masses(const std::vector<double>& a, std::vector<int64_t>& out) {
  double total = 0;
  for (double v : a) {
    if (!(v >= 0) || !std::isfinite(v)) return false;
    total += v;
  }
  if (!(total > 0) || !std::isfinite(total)) return false;
  const int64_t units = static_cast<int64_t>(kMassUnits);
  out.resize(a.size());
  std::vector<std::pair<double, int>> rem(a.size());
  int64_t sum = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double x = a[i] / total * kMassUnits;
    const double f = std::floor(x);
    out[i] = static_cast<int64_t>(f);
    sum += out[i];
    rem[i] = {x - f, static_cast<int>(i)};
  }
  int64_t left = units - sum;
  if (left < 0 || left > static_cast<int64_t>(a.size())) return false;
  std::partial_sort(rem.begin(), rem.begin() + left, rem.end(),
                    [](const auto& p, const auto& q) { return p.first > q.first; });
  for (int64_t k = 0; k < left; ++k) ++out[rem[k].second];
  return true;
}

// The transportation simplex on a reduced problem (all masses > 0).
class Transport {
 public:
  Transport(int n, int m, const double* cost, int64_t* sa, int64_t* sb)
      : n_(n), m_(m), c_(cost), sa_(sa), sb_(sb) {}

  // Returns false if the pivot budget ran out (the caller falls back to LEMON).
  bool solve(int64_t max_pivots, int64_t& pivots) {
    const int N = n_ + m_;
    adj_.assign(N, {});
    parent_.assign(N, -1);
    pcell_.assign(N, -1);
    depth_.assign(N, 0);
    pot_.assign(N, 0.0);
    cells_.clear();
    flow_.clear();
    initial_basis();
    build_tree();
    double cmax = 0;
    for (size_t k = 0; k < static_cast<size_t>(n_) * m_; ++k) cmax = std::max(cmax, c_[k]);
    tol_ = 1e-13 * std::max(cmax, 1e-300);
    block_ = std::max(static_cast<int>(std::sqrt(static_cast<double>(n_) * m_)), 10);
    pivots = 0;
    int next_row = 0;
    while (true) {
      int ei = -1, ej = -1;
      if (!price(next_row, ei, ej)) return true;
      if (++pivots > max_pivots) return false;
      pivot(ei, ej);
    }
  }

  // Cost per unit mass of the optimal flow, and the flow itself.
  double result(std::vector<Flow>* flow, const std::vector<int>& ra, const std::vector<int>& rb,
                int full_m, const std::vector<double>& full_cost) const {
    double total = 0;
    for (size_t k = 0; k < cells_.size(); ++k) {
      if (flow_[k] == 0) continue;
      const int i = cells_[k] / m_, j = cells_[k] % m_;
      const double amt = flow_[k] / kMassUnits;
      total += amt * full_cost[static_cast<size_t>(ra[i]) * full_m + rb[j]];
      if (flow) flow->push_back({ra[i], rb[j], amt});
    }
    return total;
  }

 private:
  struct Adj {
    int node, slot;  // neighbour, index into cells_/flow_
  };

  int add_cell(int i, int j, int64_t f) {
    const int slot = static_cast<int>(cells_.size());
    cells_.push_back(i * m_ + j);
    flow_.push_back(f);
    adj_[i].push_back({n_ + j, slot});
    adj_[n_ + j].push_back({i, slot});
    return slot;
  }

  // Row-minimum rule: rows in order; each row ships to its cheapest open column until its
  // supply is exhausted. Each allocation closes exactly one line (the row if its supply is
  // used up and it is not the last row, else the column), the last one closes both.
  void initial_basis() {
    std::vector<int64_t> s(sa_, sa_ + n_), d(sb_, sb_ + m_);
    std::vector<int> open(m_);
    for (int j = 0; j < m_; ++j) open[j] = j;
    int open_n = m_;
    for (int i = 0; i < n_; ++i) {
      const double* row = c_ + static_cast<size_t>(i) * m_;
      const bool last_row = i == n_ - 1;
      while (true) {
        int best = 0;
        if (!last_row) {
          double bc = row[open[0]];
          for (int k = 1; k < open_n; ++k)
            if (row[open[k]] < bc) bc = row[open[k]], best = k;
        }
        const int j = open[best];
        const int64_t x = std::min(s[i], d[j]);
        add_cell(i, j, x);
        s[i] -= x;
        d[j] -= x;
        if (s[i] == 0 && !last_row) break;  // close the row
        // Close the column.
        open[best] = open[--open_n];
        if (open_n == 0) break;
      }
    }
  }

  // Parent, parent cell, depth and potentials from the basic cells (root: source 0, u = 0).
  void build_tree() {
    std::vector<int> stack = {0};
    parent_[0] = -1;
    pcell_[0] = -1;
    depth_[0] = 0;
    pot_[0] = 0;
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      for (const Adj& e : adj_[v]) {
        if (e.node == parent_[v]) continue;
        set_child(e.node, v, e.slot);
        stack.push_back(e.node);
      }
    }
  }

  // Makes `w` a child of `p` through basic cell `slot`; its potential from the cell.
  void set_child(int w, int p, int slot) {
    parent_[w] = p;
    pcell_[w] = slot;
    depth_[w] = depth_[p] + 1;
    pot_[w] = c_[cells_[slot]] - pot_[p];
  }

  // Block search over rows from `next_row`: the most negative reduced cost of the first block
  // that has one. False if none is below -tol (optimal).
  bool price(int& next_row, int& ei, int& ej) {
    double best = -tol_;
    int count = 0, scanned = 0;
    const double* v = pot_.data() + n_;
    int i = next_row;
    while (scanned < n_) {
      const double* row = c_ + static_cast<size_t>(i) * m_;
      double rmin = std::numeric_limits<double>::infinity();
      int jmin = 0;
      for (int j = 0; j < m_; ++j) {
        const double r = row[j] - v[j];
        if (r < rmin) rmin = r, jmin = j;
      }
      const double rc = rmin - pot_[i];
      if (rc < best) best = rc, ei = i, ej = jmin;
      ++scanned;
      i = i + 1 == n_ ? 0 : i + 1;
      count += m_;
      if (count >= block_) {
        if (ei >= 0) break;
        count = 0;
      }
    }
    next_row = i;
    return ei >= 0;
  }

  void pivot(int ei, int ej) {
    const int first = ei, second = n_ + ej;
    // Apex (join) of the cycle.
    int a = first, b = second;
    while (a != b) {
      if (depth_[a] >= depth_[b])
        a = parent_[a];
      else
        b = parent_[b];
    }
    const int join = a;
    // Leaving cell: on the first side (from the source up) cells whose child is a source lose
    // flow; on the second side (from the sink up) cells whose child is a sink lose flow.
    int64_t delta = std::numeric_limits<int64_t>::max();
    int u_out = -1, side = 0;
    for (int u = first; u != join; u = parent_[u])
      if (u < n_ && flow_[pcell_[u]] < delta) delta = flow_[pcell_[u]], u_out = u, side = 1;
    for (int u = second; u != join; u = parent_[u])
      if (u >= n_ && flow_[pcell_[u]] <= delta) delta = flow_[pcell_[u]], u_out = u, side = 2;
    // New flows along the cycle.
    if (delta > 0) {
      for (int u = first; u != join; u = parent_[u]) flow_[pcell_[u]] += u < n_ ? -delta : delta;
      for (int u = second; u != join; u = parent_[u]) flow_[pcell_[u]] += u >= n_ ? -delta : delta;
    }
    // Replace the leaving cell (u_out - parent) by the entering one, reusing its slot.
    const int slot = pcell_[u_out], up = parent_[u_out];
    remove_adj(u_out, slot);
    remove_adj(up, slot);
    cells_[slot] = ei * m_ + ej;
    flow_[slot] = delta;
    adj_[first].push_back({second, slot});
    adj_[second].push_back({first, slot});
    // Re-hang the detached subtree (it holds `first` if side 1, else `second`) below the other
    // endpoint; set_child recomputes its potentials from the basic cells (no drift).
    const int w = side == 1 ? first : second, z = side == 1 ? second : first;
    stack_.clear();
    set_child(w, z, slot);
    stack_.push_back(w);
    while (!stack_.empty()) {
      const int v = stack_.back();
      stack_.pop_back();
      for (const Adj& e : adj_[v]) {
        if (e.node == parent_[v]) continue;
        set_child(e.node, v, e.slot);
        stack_.push_back(e.node);
      }
    }
  }

  void remove_adj(int v, int slot) {
    auto& l = adj_[v];
    for (size_t k = 0; k < l.size(); ++k)
      if (l[k].slot == slot) {
        l[k] = l.back();
        l.pop_back();
        return;
      }
  }

  int n_, m_;
  const double* c_;
  const int64_t *sa_, *sb_;
  double tol_ = 0;
  int block_ = 10;
  std::vector<std::vector<Adj>> adj_;
  std::vector<int> parent_, pcell_, depth_, cells_, stack_;
  std::vector<int64_t> flow_;
  std::vector<double> pot_;
};

}  // namespace

double emd_transport(const std::vector<double>& a, const std::vector<double>& b,
                     const std::vector<double>& cost, std::vector<Flow>* flow, EmdStats* stats) {
  if (flow) flow->clear();
  if (stats) *stats = {};
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  if (n == 0 || m == 0 || cost.size() != static_cast<size_t>(n) * m) return -1;
  std::vector<int64_t> ia, ib;
  if (!integer_masses(a, ia) || !integer_masses(b, ib)) return -1;
  for (double c : cost)
    if (!(c >= 0) || !std::isfinite(c)) return -1;
  // Items with zero mass carry no flow: leave them out.
  std::vector<int> ra, rb;
  for (int i = 0; i < n; ++i)
    if (ia[i] > 0) ra.push_back(i);
  for (int j = 0; j < m; ++j)
    if (ib[j] > 0) rb.push_back(j);
  if (ra.size() == 1 || rb.size() == 1) {  // a single source or sink: the flow is forced
    double total = 0;
    for (int i : ra)
      for (int j : rb) {
        const double amt = (ra.size() == 1 ? ib[j] : ia[i]) / kMassUnits;
        total += amt * cost[static_cast<size_t>(i) * m + j];
        if (flow) flow->push_back({i, j, amt});
      }
    return total;
  }
  const int rn = static_cast<int>(ra.size()), rm = static_cast<int>(rb.size());
  const bool full = rn == n && rm == m;
  std::vector<double> rcost;
  if (!full) {
    rcost.resize(static_cast<size_t>(rn) * rm);
    for (int i = 0; i < rn; ++i)
      for (int j = 0; j < rm; ++j)
        rcost[static_cast<size_t>(i) * rm + j] = cost[static_cast<size_t>(ra[i]) * m + rb[j]];
  }
  std::vector<int64_t> sa(rn), sb(rm);
  for (int i = 0; i < rn; ++i) sa[i] = ia[ra[i]];
  for (int j = 0; j < rm; ++j) sb[j] = ib[rb[j]];
  Transport t(rn, rm, full ? cost.data() : rcost.data(), sa.data(), sb.data());
  int64_t pivots = 0;
  const int64_t budget = 50 * static_cast<int64_t>(rn + rm) * (rn + rm) + 10000;
  const bool ok = t.solve(budget, pivots);
  if (stats) stats->pivots = pivots;
  if (!ok) {
    if (stats) stats->fallback = true;
    return emd_lemon(a, b, cost, flow);
  }
  return t.result(flow, ra, rb, m, cost);
}

}  // namespace mocap::interaction
