// emd.cpp - exact EMD entry points (LEMON reference), frame distances (see emd.h).
#include "mocap/emd.h"

#include <lemon/network_simplex.h>
#include <lemon/smart_graph.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "emd_internal.h"

namespace mocap::interaction {
namespace {

using detail::kMassUnits;
constexpr double kCostUnits = 1099511627776.0;  // 2^40

}  // namespace

double emd(const std::vector<double>& a, const std::vector<double>& b,
           const std::vector<double>& cost, std::vector<Flow>* flow) {
  return emd_transport(a, b, cost, flow);
}

double emd_lemon(const std::vector<double>& a, const std::vector<double>& b,
                 const std::vector<double>& cost, std::vector<Flow>* flow) {
  detail::ReducedProblem rp;
  double forced = -1;
  if (!detail::reduce_problem(a, b, cost, flow, &rp, &forced)) return -1;
  if (forced >= 0) return forced;
  const int m = static_cast<int>(b.size());
  const std::vector<int64_t>&ia = rp.ia, &ib = rp.ib;
  const std::vector<int>&ra = rp.ra, &rb = rp.rb;
  double cmax = 0;
  for (double c : cost) cmax = std::max(cmax, c);
  const double scale = cmax > 0 ? kCostUnits / cmax : 0.0;
  using Graph = lemon::SmartDigraph;
  Graph g;
  g.reserveNode(static_cast<int>(ra.size() + rb.size()));
  g.reserveArc(static_cast<int>(ra.size() * rb.size()));
  std::vector<Graph::Node> na(ra.size()), nb(rb.size());
  for (auto& v : na) v = g.addNode();
  for (auto& v : nb) v = g.addNode();
  Graph::NodeMap<int64_t> supply(g);
  for (size_t i = 0; i < ra.size(); ++i) supply[na[i]] = ia[ra[i]];
  for (size_t j = 0; j < rb.size(); ++j) supply[nb[j]] = -ib[rb[j]];
  Graph::ArcMap<int64_t> icost(g);
  for (size_t i = 0; i < ra.size(); ++i)
    for (size_t j = 0; j < rb.size(); ++j) {
      Graph::Arc arc = g.addArc(na[i], nb[j]);
      icost[arc] = std::llround(cost[static_cast<size_t>(ra[i]) * m + rb[j]] * scale);
    }
  lemon::NetworkSimplex<Graph, int64_t, int64_t> ns(g);
  ns.supplyMap(supply).costMap(icost);
  if (ns.run() != lemon::NetworkSimplex<Graph, int64_t, int64_t>::OPTIMAL) return -1;
  double total = 0;
  int arc_id = 0;
  for (size_t i = 0; i < ra.size(); ++i)
    for (size_t j = 0; j < rb.size(); ++j, ++arc_id) {
      const int64_t f = ns.flow(g.arcFromId(arc_id));
      if (f == 0) continue;
      const double amt = f / kMassUnits;
      total += amt * cost[static_cast<size_t>(ra[i]) * m + rb[j]];
      if (flow) flow->push_back({ra[i], rb[j], amt});
    }
  return total;
}

FrameSignature make_signature(const FrameMesh& mesh, const FrameDistanceOptions& o) {
  FrameSignature s;
  auto keep = [&](const MeshEdge& e) {
    return ((o.part_mask >> static_cast<int>(e.part_a)) & 1u) ||
           ((o.part_mask >> static_cast<int>(e.part_b)) & 1u);
  };
  bool any = false;
  for (const MeshEdge& e : mesh.edges) any = any || keep(e);
  double total = 0;
  for (const MeshEdge& e : mesh.edges) {
    if (any && !keep(e)) continue;
    const Vec3 d = e.pb - e.pa;
    const double len = d.norm();
    const double w = o.weights == FrameDistanceOptions::Weights::Uniform
                         ? 1.0
                         : 1.0 / (len + std::max(o.length_scale, 1e-6));
    s.w.push_back(w);
    s.pa.push_back(e.pa);
    s.pb.push_back(e.pb);
    s.dir.push_back(len > 1e-12 ? Vec3(d / len) : Vec3(1, 0, 0));
    s.part_a.push_back(e.part_a);
    s.part_b.push_back(e.part_b);
    total += w;
  }
  for (size_t i = 0; i < s.w.size(); ++i) {
    s.w[i] /= total;
    s.mean.head<3>() += s.w[i] * s.pa[i];
    s.mean.tail<3>() += s.w[i] * s.pb[i];
    s.mean_dir += s.w[i] * s.dir[i];
  }
  return s;
}

double edge_ground_distance(const FrameSignature& x, int i, const FrameSignature& y, int j,
                            const FrameDistanceOptions& o) {
  const double pos = (x.pa[i] - y.pa[j]).norm() + (x.pb[i] - y.pb[j]).norm();
  const double ang = 0.5 * (1.0 - x.dir[i].dot(y.dir[j]));
  return o.position_weight * pos + o.direction_weight * std::max(ang, 0.0);
}

double PartBreakdown::total() const {
  double t = 0;
  for (int p = 0; p < kBodyPartCount; ++p) t += a[p] + b[p];
  return t;
}
PartBreakdown& PartBreakdown::operator+=(const PartBreakdown& o) {
  for (int p = 0; p < kBodyPartCount; ++p) a[p] += o.a[p], b[p] += o.b[p];
  return *this;
}
PartBreakdown& PartBreakdown::operator*=(double s) {
  for (int p = 0; p < kBodyPartCount; ++p) a[p] *= s, b[p] *= s;
  return *this;
}

double frame_distance(const FrameSignature& x, const FrameSignature& y,
                      const FrameDistanceOptions& o, PartBreakdown* breakdown) {
  const int n = x.size(), m = y.size();
  if (n == 0 && m == 0) return 0;
  if (n == 0 || m == 0) return -1;
  std::vector<double> cost(static_cast<size_t>(n) * m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j)
      cost[static_cast<size_t>(i) * m + j] = edge_ground_distance(x, i, y, j, o);
  std::vector<Flow> flow;
  const double d = emd(x.w, y.w, cost, breakdown ? &flow : nullptr);
  if (breakdown) {
    for (const Flow& f : flow) {
      const double c = 0.5 * f.amount * cost[static_cast<size_t>(f.i) * m + f.j];
      breakdown->a[static_cast<int>(x.part_a[f.i])] += c;
      breakdown->b[static_cast<int>(x.part_b[f.i])] += c;
    }
  }
  return d;
}

double frame_distance_bounded(const FrameSignature& x, const FrameSignature& y,
                              const FrameDistanceOptions& o, double budget, bool* solved) {
  if (solved) *solved = false;
  const int n = x.size(), m = y.size();
  if (n == 0 && m == 0) return 0;
  if (n == 0 || m == 0) return -1;
  std::vector<double> cost(static_cast<size_t>(n) * m);
  std::vector<double> col_min(m, std::numeric_limits<double>::infinity());
  double rows = 0;
  for (int i = 0; i < n; ++i) {
    double row_min = std::numeric_limits<double>::infinity();
    for (int j = 0; j < m; ++j) {
      const double c = edge_ground_distance(x, i, y, j, o);
      cost[static_cast<size_t>(i) * m + j] = c;
      row_min = std::min(row_min, c);
      col_min[j] = std::min(col_min[j], c);
    }
    rows += x.w[i] * row_min;
  }
  double cols = 0;
  for (int j = 0; j < m; ++j) cols += y.w[j] * col_min[j];
  // The relaxed bound (each side ships to its nearest items) is <= the EMD; with a small slack
  // for the rounding of the masses (2^-40 units) and of the sums.
  const double relaxed = std::max(rows, cols) * (1 - 1e-9);
  if (relaxed > budget) return relaxed;
  if (solved) *solved = true;
  return emd(x.w, y.w, cost);
}

double frame_distance_lower_bound(const FrameSignature& x, const FrameSignature& y,
                                  const FrameDistanceOptions& o) {
  if (x.size() == 0 || y.size() == 0) return 0;
  const double pos =
      (x.mean.head<3>() - y.mean.head<3>()).norm() + (x.mean.tail<3>() - y.mean.tail<3>()).norm();
  return o.position_weight * pos +
         0.25 * o.direction_weight * (x.mean_dir - y.mean_dir).squaredNorm();
}

}  // namespace mocap::interaction
