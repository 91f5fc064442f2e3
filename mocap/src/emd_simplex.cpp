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

#include "emd_internal.h"
#include "mocap/emd.h"

namespace mocap::interaction {

namespace detail {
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
bool reduce_problem(const std::vector<double>& a, const std::vector<double>& b,
                    const std::vector<double>& cost, std::vector<Flow>* flow, ReducedProblem* r,
                    double* forced) {
  if (flow) flow->clear();
  *forced = -1;
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  if (n == 0 || m == 0 || cost.size() != static_cast<size_t>(n) * m) return false;
  if (!integer_masses(a, r->ia) || !integer_masses(b, r->ib)) return false;
  for (double c : cost)
    if (!(c >= 0) || !std::isfinite(c)) return false;
  r->ra.clear();
  r->rb.clear();
  for (int i = 0; i < n; ++i)
    if (r->ia[i] > 0) r->ra.push_back(i);
  for (int j = 0; j < m; ++j)
    if (r->ib[j] > 0) r->rb.push_back(j);
  if (r->ra.size() == 1 || r->rb.size() == 1) {  // a single source or sink: the flow is forced
    double total = 0;
    for (int i : r->ra)
      for (int j : r->rb) {
        const double amt = (r->ra.size() == 1 ? r->ib[j] : r->ia[i]) / kMassUnits;
        total += amt * cost[static_cast<size_t>(i) * m + j];
        if (flow) flow->push_back({i, j, amt});
      }
    *forced = total;
  }
  return true;
}
}  // namespace detail

namespace {

using detail::integer_masses;
using detail::kMassUnits;
using detail::reduce_problem;
using detail::ReducedProblem;

// The transportation simplex on a reduced problem (all masses > 0).
class Transport {
 public:
  Transport(int n, int m, const double* cost, int64_t* sa, int64_t* sb)
      : n_(n), m_(m), c_(cost), sa_(sa), sb_(sb) {}

  // Returns false if the pivot budget ran out (the caller falls back to LEMON).
  bool solve(int64_t max_pivots, int64_t& pivots) {
    const int N = n_ + m_;
    parent_.assign(N, -1);
    first_.assign(N, -1);
    next_.assign(N, -1);
    prev_.assign(N, -1);
    pcell_.assign(N, -1);
    pcost_.assign(N, 0.0);
    depth_.assign(N, 0);
    pot_.assign(N, 0.0);
    cells_.clear();
    flow_.clear();
    initial_basis();
    build_tree();
    double cmax = 0;
    for (size_t k = 0; k < static_cast<size_t>(n_) * m_; ++k) cmax = std::max(cmax, c_[k]);
    tol_ = 1e-13 * std::max(cmax, 1e-300);
    block_ = std::max(static_cast<int>(2.0 * std::sqrt(static_cast<double>(n_) * m_)), 10);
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
  int add_cell(int i, int j, int64_t f) {
    const int slot = static_cast<int>(cells_.size());
    cells_.push_back(i * m_ + j);
    flow_.push_back(f);
    return slot;
  }

  // Initial basis, in two phases that both close exactly one line (row or column) per
  // allocation, the last allocation closing both, so the n + m - 1 cells form a spanning tree:
  //  1. least-cost greedy over candidate cells (each row's and each column's cheapest cell,
  //     sorted by cost): allocate min(supply, demand) where row and column are still open;
  //  2. row-minimum rule for what is left: each open row in turn ships to its cheapest open
  //     columns.
  // A row is closed when its supply is used up unless it is the last open row; otherwise the
  // column is closed (its demand is then used up).
  void initial_basis() {
    std::vector<int64_t> s(sa_, sa_ + n_), d(sb_, sb_ + m_);
    std::vector<char> row_open(n_, 1), col_open(m_, 1);
    int open_rows = n_, open_cols = m_;
    auto allocate = [&](int i, int j) {  // returns false once every line is closed
      const int64_t x = std::min(s[i], d[j]);
      add_cell(i, j, x);
      s[i] -= x;
      d[j] -= x;
      if (s[i] == 0 && open_rows > 1) {
        row_open[i] = 0, --open_rows;
      } else {
        col_open[j] = 0;
        if (--open_cols == 0) return false;
      }
      return true;
    };
    // Phase 1.
    std::vector<std::pair<double, int>> cand;
    cand.reserve(n_ + m_);
    std::vector<double> cmin(m_, std::numeric_limits<double>::infinity());
    std::vector<int> cbest(m_, 0);
    for (int i = 0; i < n_; ++i) {
      const double* r = c_ + static_cast<size_t>(i) * m_;
      int jb = 0;
      for (int j = 0; j < m_; ++j) {
        if (r[j] < r[jb]) jb = j;
        if (r[j] < cmin[j]) cmin[j] = r[j], cbest[j] = i;
      }
      cand.push_back({r[jb], i * m_ + jb});
    }
    for (int j = 0; j < m_; ++j) cand.push_back({cmin[j], cbest[j] * m_ + j});
    std::sort(cand.begin(), cand.end());
    for (const auto& [c, cell] : cand) {
      const int i = cell / m_, j = cell % m_;
      if (!row_open[i] || !col_open[j]) continue;
      if (!allocate(i, j)) return;
    }
    // Phase 2.
    std::vector<int> open;
    for (int j = 0; j < m_; ++j)
      if (col_open[j]) open.push_back(j);
    for (int i = 0; i < n_; ++i) {
      if (!row_open[i]) continue;
      const double* r = c_ + static_cast<size_t>(i) * m_;
      while (row_open[i]) {
        // Drop closed columns from the open list, find the cheapest open one.
        int best = -1;
        double bc = 0;
        for (size_t k = 0; k < open.size();) {
          if (!col_open[open[k]]) {
            open[k] = open.back();
            open.pop_back();
            continue;
          }
          if (best < 0 || r[open[k]] < bc) bc = r[open[k]], best = static_cast<int>(k);
          ++k;
        }
        if (!allocate(i, open[best])) return;
      }
    }
  }

  // Parent, parent cell, child lists, depth and potentials from the initial basic cells
  // (root: source 0 with u = 0).
  void build_tree() {
    const int N = n_ + m_;
    std::vector<int> deg(N + 1, 0), adj(2 * cells_.size()), adj_slot(2 * cells_.size());
    for (int c : cells_) ++deg[c / m_ + 1], ++deg[n_ + c % m_ + 1];
    for (int v = 0; v < N; ++v) deg[v + 1] += deg[v];
    std::vector<int> fill(deg.begin(), deg.end() - 1);
    for (size_t k = 0; k < cells_.size(); ++k) {
      const int i = cells_[k] / m_, j = n_ + cells_[k] % m_;
      adj[fill[i]] = j, adj_slot[fill[i]++] = static_cast<int>(k);
      adj[fill[j]] = i, adj_slot[fill[j]++] = static_cast<int>(k);
    }
    std::vector<int> stack = {0};
    parent_[0] = -1;
    pcell_[0] = -1;
    depth_[0] = 0;
    pot_[0] = 0;
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      for (int e = deg[v]; e < deg[v + 1]; ++e) {
        const int w = adj[e];
        if (w == parent_[v]) continue;
        parent_[w] = v;
        pcell_[w] = adj_slot[e];
        pcost_[w] = c_[cells_[adj_slot[e]]];
        attach(w, v);
        depth_[w] = depth_[v] + 1;
        pot_[w] = pcost_[w] - pot_[v];
        stack.push_back(w);
      }
    }
  }

  // Child lists (first child, doubly linked siblings).
  void attach(int v, int p) {
    prev_[v] = -1;
    next_[v] = first_[p];
    if (first_[p] >= 0) prev_[first_[p]] = v;
    first_[p] = v;
  }
  void detach(int v) {
    const int p = parent_[v];
    if (prev_[v] >= 0)
      next_[prev_[v]] = next_[v];
    else
      first_[p] = next_[v];
    if (next_[v] >= 0) prev_[next_[v]] = prev_[v];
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
      // Minimum first (a branch-free loop the compiler vectorises), its column only when the
      // row improves on the block's best.
      constexpr double kInf = std::numeric_limits<double>::infinity();
      double m0 = kInf, m1 = kInf, m2 = kInf, m3 = kInf;  // independent chains
      int j = 0;
      for (; j + 4 <= m_; j += 4) {
        const double r0 = row[j] - v[j], r1 = row[j + 1] - v[j + 1];
        const double r2 = row[j + 2] - v[j + 2], r3 = row[j + 3] - v[j + 3];
        m0 = r0 < m0 ? r0 : m0;
        m1 = r1 < m1 ? r1 : m1;
        m2 = r2 < m2 ? r2 : m2;
        m3 = r3 < m3 ? r3 : m3;
      }
      for (; j < m_; ++j) {
        const double r = row[j] - v[j];
        m0 = r < m0 ? r : m0;
      }
      const double rmin = std::min(std::min(m0, m1), std::min(m2, m3));
      const double rc = rmin - pot_[i];
      if (rc < best) {
        int jmin = 0;
        while (row[jmin] - v[jmin] != rmin) ++jmin;
        best = rc, ei = i, ej = jmin;
      }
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
    const int slot = pcell_[u_out];
    cells_[slot] = ei * m_ + ej;
    flow_[slot] = delta;
    // Re-hang the detached subtree (it holds `first` if side 1, else `second`) below the other
    // endpoint: the path w .. u_out reverses its parent links.
    const int w = side == 1 ? first : second, z = side == 1 ? second : first;
    const double c_in = c_[static_cast<size_t>(ei) * m_ + ej];
    double nc = c_in;
    for (int v = w, np = z, ns = slot;;) {
      const int op = parent_[v], os = pcell_[v];
      const double oc = pcost_[v];
      detach(v);
      parent_[v] = np;
      pcell_[v] = ns;
      pcost_[v] = nc;
      attach(v, np);
      if (v == u_out) break;
      np = v, ns = os, nc = oc, v = op;
    }
    // Depths and potentials of the subtree (preorder walk), recomputed from the basic cells so
    // they do not drift.
    for (int v = w;;) {
      const int p = parent_[v];
      depth_[v] = depth_[p] + 1;
      pot_[v] = pcost_[v] - pot_[p];
      if (first_[v] >= 0) {
        v = first_[v];
        continue;
      }
      while (v != w && next_[v] < 0) v = parent_[v];
      if (v == w) break;
      v = next_[v];
    }
  }

  int n_, m_;
  const double* c_;
  const int64_t *sa_, *sb_;
  double tol_ = 0;
  int block_ = 10;
  std::vector<int> parent_, pcell_, depth_, cells_, first_, next_, prev_;
  std::vector<int64_t> flow_;
  std::vector<double> pot_, pcost_;  // dual potentials; cost of the cell to the parent
};

}  // namespace

double emd_transport(const std::vector<double>& a, const std::vector<double>& b,
                     const std::vector<double>& cost, std::vector<Flow>* flow, EmdStats* stats) {
  if (stats) *stats = {};
  ReducedProblem rp;
  double forced = -1;
  if (!reduce_problem(a, b, cost, flow, &rp, &forced)) return -1;
  if (forced >= 0) return forced;
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  const std::vector<int64_t>&ia = rp.ia, &ib = rp.ib;
  const std::vector<int>&ra = rp.ra, &rb = rp.rb;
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
