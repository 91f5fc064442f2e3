// motion.cpp - the crowd-motion feature: fitting (grouping + per-step Gaussians), W2 distance,
// interpolation with group correspondence, resampling, validity and JSON serialisation.
//
// [SECTION] 2x2 symmetric matrix helpers (eigen, log, exp, floor)
// [SECTION] Exact small transport problem (successive shortest paths, real masses)
// [SECTION] Fitting (characters present part of the clip, grouping rule, per-step Gaussians)
// [SECTION] Distance, interpolation, resampling
// [SECTION] JSON
#include "sim/motion.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>

#include "sim/gmm.h"

namespace sim {
namespace {

// [SECTION] 2x2 symmetric matrix helpers

bool finite(const Mat2& m) {
  return std::isfinite(m.xx) && std::isfinite(m.xy) && std::isfinite(m.yy);
}
bool is_pd(const Mat2& m) {
  return finite(m) && m.xx > 0 && m.yy > 0 && m.det() > 0;
}

/// Eigen-decomposition of a symmetric 2x2: eigenvalues l1 >= l2, unit eigenvector (c, s) of l1.
struct Eig2 {
  double l1, l2, c, s;
};
Eig2 eig(const Mat2& m) {
  const double half_tr = 0.5 * (m.xx + m.yy);
  const double d = 0.5 * (m.xx - m.yy);
  const double r = std::hypot(d, m.xy);
  Eig2 e{half_tr + r, half_tr - r, 1, 0};
  if (r > 0) {
    const double th = 0.5 * std::atan2(m.xy, d);
    e.c = std::cos(th);
    e.s = std::sin(th);
  }
  return e;
}
Mat2 compose(const Eig2& e, double f1, double f2) {
  // V diag(f1, f2) V^T with V = [[c, -s], [s, c]].
  Mat2 m;
  m.xx = f1 * e.c * e.c + f2 * e.s * e.s;
  m.xy = (f1 - f2) * e.c * e.s;
  m.yy = f1 * e.s * e.s + f2 * e.c * e.c;
  return m;
}
/// Eigenvalues floored at `floor` (> 0): the result is PD.
Mat2 floor_eig(const Mat2& m, double floor) {
  Eig2 e = eig(m);
  return compose(e, std::max(e.l1, floor), std::max(e.l2, floor));
}
Mat2 sym_log(const Mat2& m) {
  Eig2 e = eig(m);
  const double tiny = 1e-300;
  return compose(e, std::log(std::max(e.l1, tiny)), std::log(std::max(e.l2, tiny)));
}
Mat2 sym_exp(const Mat2& m) {
  Eig2 e = eig(m);
  return compose(e, std::exp(e.l1), std::exp(e.l2));
}
Mat2 add(const Mat2& a, const Mat2& b, double wb = 1) {
  return {a.xx + wb * b.xx, a.xy + wb * b.xy, a.yy + wb * b.yy};
}
Mat2 scale(const Mat2& a, double s) {
  return {a.xx * s, a.xy * s, a.yy * s};
}
Mat2 zero2() {
  return {0, 0, 0};
}

// [SECTION] Exact small transport problem

/// Minimum-cost transport between masses a (sources) and b (sinks), both summing to the same
/// total, with cost C[i][j]. Successive shortest paths with Bellman-Ford on the residual graph:
/// exact for real-valued masses (each augmentation saturates a supply, a demand or a reverse
/// edge). Returns the cost; `plan` (may be null) receives the flows.
double transport(const std::vector<double>& a, const std::vector<double>& b,
                 const std::vector<std::vector<double>>& C,
                 std::vector<std::vector<double>>* plan) {
  const int na = static_cast<int>(a.size()), nb = static_cast<int>(b.size());
  std::vector<std::vector<double>> f(na, std::vector<double>(nb, 0.0));
  std::vector<double> ra = a, rb = b;  // remaining supply / demand
  const double total = std::accumulate(a.begin(), a.end(), 0.0);
  const double eps = 1e-14 * std::max(1.0, total);
  // Relaxations must improve by more than rounding noise, else a zero-cost cycle made
  // negative by rounding can put a cycle into `pred` (seen as a hang in live queries).
  double cmax = 0;
  for (const auto& row : C)
    for (double c : row) cmax = std::max(cmax, std::abs(c));
  const double tol = 1e-12 * (1.0 + cmax);
  // Nodes: sources 0..na-1, sinks na..na+nb-1. Edges i->j (cost C, unbounded), reverse j->i
  // (cost -C, capacity f). Virtual source feeds sources with ra > 0; sinks with rb > 0 drain.
  const int nn = na + nb;
  std::vector<double> dist(nn);
  std::vector<int> pred(nn);
  for (int iter = 0; iter < 4 * (na + nb) * (na + nb) + 16; ++iter) {
    double left = 0;
    for (double v : ra) left += v;
    if (left <= eps) break;
    std::fill(dist.begin(), dist.end(), std::numeric_limits<double>::infinity());
    std::fill(pred.begin(), pred.end(), -1);
    for (int i = 0; i < na; ++i)
      if (ra[i] > eps) dist[i] = 0;
    for (int round = 0; round < nn; ++round) {
      bool changed = false;
      for (int i = 0; i < na; ++i) {
        if (!std::isfinite(dist[i])) continue;
        for (int j = 0; j < nb; ++j) {
          double nd = dist[i] + C[i][j];
          if (nd < dist[na + j] - tol) {
            dist[na + j] = nd;
            pred[na + j] = i;
            changed = true;
          }
        }
      }
      for (int j = 0; j < nb; ++j) {
        if (!std::isfinite(dist[na + j])) continue;
        for (int i = 0; i < na; ++i) {
          if (f[i][j] <= eps) continue;
          double nd = dist[na + j] - C[i][j];
          if (nd < dist[i] - tol) {
            dist[i] = nd;
            pred[i] = na + j;
            changed = true;
          }
        }
      }
      if (!changed) break;
    }
    int best = -1;
    for (int j = 0; j < nb; ++j)
      if (rb[j] > eps && std::isfinite(dist[na + j]) &&
          (best < 0 || dist[na + j] < dist[na + best]))
        best = j;
    if (best < 0) break;
    // Bottleneck along the path.
    double push = rb[best];
    int v = na + best;
    bool cycle = false;
    for (int hops = 0;; ++hops) {
      if (hops > nn) {  // pred holds a cycle: stop augmenting, finish greedily below
        cycle = true;
        break;
      }
      int u = pred[v];
      if (v >= na) {  // forward edge u -> v (unbounded)
        v = u;
        if (pred[v] < 0) break;
      } else {  // reverse edge (sink u) -> (source v): capacity f[v][u - na]
        push = std::min(push, f[v][u - na]);
        v = u;
      }
    }
    if (cycle) break;
    push = std::min(push, ra[v]);
    const int src = v;
    v = na + best;
    while (v != src) {
      int u = pred[v];
      if (v >= na)
        f[u][v - na] += push;
      else
        f[v][u - na] -= push;
      v = u;
    }
    ra[src] -= push;
    rb[best] -= push;
  }
  // Whatever is left (only after a rounding-induced cycle, or masses that do not balance to
  // rounding) goes to the cheapest sinks that still have demand, so the plan is always full.
  for (int i = 0; i < na; ++i) {
    while (ra[i] > eps) {
      int jb = -1;
      for (int j = 0; j < nb; ++j)
        if (rb[j] > eps && (jb < 0 || C[i][j] < C[i][jb])) jb = j;
      if (jb < 0) break;
      const double push = std::min(ra[i], rb[jb]);
      f[i][jb] += push;
      ra[i] -= push;
      rb[jb] -= push;
    }
  }
  double cost = 0;
  for (int i = 0; i < na; ++i)
    for (int j = 0; j < nb; ++j) {
      if (f[i][j] < 0) f[i][j] = 0;
      cost += f[i][j] * C[i][j];
    }
  if (plan) *plan = std::move(f);
  return cost;
}

std::vector<double> normalised_weights(const CrowdMotion& m) {
  std::vector<double> w;
  double tot = 0;
  for (const auto& g : m.groups) {
    w.push_back(std::max(0.0, g.weight));
    tot += w.back();
  }
  for (double& x : w) x = tot > 0 ? x / tot : 1.0 / static_cast<double>(w.size());
  return w;
}

/// Time-averaged squared W2 between two groups with the same number of steps.
double group_cost(const MotionGroup& a, const MotionGroup& b) {
  const size_t n = std::min(a.steps.size(), b.steps.size());
  if (n == 0) return 0;
  double s = 0;
  for (size_t i = 0; i < n; ++i) s += wasserstein2_sq(a.steps[i], b.steps[i]);
  return s / static_cast<double>(n);
}

// [SECTION] Fitting

Status validate_clip(const CrowdClip& clip) {
  const std::string who = "fit_crowd_motion: clip '" + clip.name + "'";
  if (!std::isfinite(clip.duration) || !(clip.duration > 0))
    return Status::Error(who + ": duration " + std::to_string(clip.duration) +
                         " s; expected a finite duration > 0");
  bool any = false;
  for (const auto& tr : clip.tracks) {
    if (tr.t.size() != tr.p.size())
      return Status::Error(who + ": track " + std::to_string(tr.id) + " has " +
                           std::to_string(tr.t.size()) + " times but " +
                           std::to_string(tr.p.size()) + " positions");
    for (size_t i = 0; i < tr.t.size(); ++i) {
      if (!std::isfinite(tr.t[i]) || !is_finite(tr.p[i]))
        return Status::Error(who + ": track " + std::to_string(tr.id) + " sample " +
                             std::to_string(i) + " is not finite (NaN/inf); expected numbers");
      if (i > 0 && !(tr.t[i] > tr.t[i - 1]))
        return Status::Error(who + ": track " + std::to_string(tr.id) + " sample " +
                             std::to_string(i) + ": times must be strictly increasing");
    }
    any = any || !tr.t.empty();
  }
  if (!any) return Status::Error(who + ": no character has any sample");
  return Status::Ok();
}

/// Characters of `r` used for the feature ("core"): those present at the first step; if
/// nobody is, every character with any sample. Their trajectories are completed: steps before
/// a character's first sample hold its first position, steps after its last sample continue
/// at its last velocity (mean of the last <= 2 step intervals), interior gaps are linear.
struct Completed {
  std::vector<int> index;              // character index in r for each core character
  std::vector<std::vector<Vec2>> pos;  // [core][step], world metres
};

Completed complete(const ResampledClip& r) {
  Completed out;
  const int n = static_cast<int>(r.pos.size()), steps = r.steps;
  bool any_at_start = false;
  for (int c = 0; c < n; ++c) any_at_start = any_at_start || (steps > 0 && r.valid[c][0]);
  for (int c = 0; c < n; ++c) {
    const auto& v = r.valid[c];
    int first = -1, last = -1;
    for (int i = 0; i < steps; ++i)
      if (v[i]) {
        if (first < 0) first = i;
        last = i;
      }
    if (first < 0) continue;
    if (any_at_start && first != 0) continue;
    std::vector<Vec2> p = r.pos[c];
    for (int i = 0; i < first; ++i) p[i] = r.pos[c][first];
    // Interior gaps: linear between the nearest valid neighbours.
    int prev = first;
    for (int i = first + 1; i <= last; ++i) {
      if (!v[i]) continue;
      for (int j = prev + 1; j < i; ++j) {
        const double a = static_cast<double>(j - prev) / (i - prev);
        p[j] = r.pos[c][prev] * (1 - a) + r.pos[c][i] * a;
      }
      prev = i;
    }
    Vec2 vel;
    const int back = std::max(first, last - 2);
    if (last > back) vel = (p[last] - p[back]) / static_cast<double>(last - back);
    for (int i = last + 1; i < steps; ++i) p[i] = p[last] + vel * static_cast<double>(i - last);
    out.index.push_back(c);
    out.pos.push_back(std::move(p));
  }
  return out;
}

CrowdFrame frame_of(const std::vector<Vec2>& pts) {
  CrowdFrame f;
  if (pts.empty()) return f;
  Vec2 c;
  for (Vec2 p : pts) c += p;
  c = c / static_cast<double>(pts.size());
  double s2 = 0;
  for (Vec2 p : pts) s2 += length_sq(p - c);
  f.centroid = c;
  f.spread = std::max(kMinCrowdSpread, std::sqrt(s2 / static_cast<double>(pts.size())));
  return f;
}

/// Grouping rule (see docs/sim-representation.md): features are each character's displacement
/// from its start (local units) at `samples` evenly spaced times; they are projected on their
/// principal axes whose RMS-per-sample spread exceeds `noise` (at most 3); a GMM is fitted for
/// k = 1..max_groups and candidates are taken in increasing BIC order; the first one whose
/// groups are all separated (gap test) is kept. k = 1 always passes.
std::vector<int> group_characters(const std::vector<std::vector<Vec2>>& local,
                                  const MotionFitParams& p) {
  const int n = static_cast<int>(local.size());
  std::vector<int> labels(n, 0);
  if (n < 2 || p.max_groups < 2) return labels;
  const int steps = static_cast<int>(local[0].size());
  const int S = std::clamp(p.trajectory_samples, 2, steps);
  std::vector<int> idx;
  for (int s = 1; s <= S; ++s) {
    int i = static_cast<int>(std::lround(static_cast<double>(s) * (steps - 1) / S));
    idx.push_back(std::clamp(i, 1, steps - 1));
  }
  const int D = 2 * S;
  Eigen::MatrixXd F(n, D);
  for (int c = 0; c < n; ++c)
    for (int s = 0; s < S; ++s) {
      const Vec2 d = local[c][idx[s]] - local[c][0];
      F(c, 2 * s) = d.x;
      F(c, 2 * s + 1) = d.y;
    }
  // Distances are compared as RMS displacement difference per sample (local units).
  const double unit = 1.0 / std::sqrt(static_cast<double>(S));
  Eigen::RowVectorXd mean = F.colwise().mean();
  Eigen::MatrixXd Fc = F.rowwise() - mean;
  Eigen::MatrixXd cov = Fc.transpose() * Fc / static_cast<double>(n);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(cov);
  const double noise2 = p.group_noise * p.group_noise * S;  // variance of a projection
  int q = 0;
  std::vector<int> axes;
  for (int a = D - 1; a >= 0 && q < std::min(3, n - 1); --a) {
    if (es.eigenvalues()(a) > noise2) {
      axes.push_back(a);
      ++q;
    }
  }
  if (q == 0) return labels;  // everybody moves alike (within the noise floor)
  Eigen::MatrixXd Z(n, q);
  for (int j = 0; j < q; ++j) Z.col(j) = Fc * es.eigenvectors().col(axes[j]);

  GmmParams gp;
  gp.reg_covar = noise2;
  gp.restarts = 3;
  gp.seed = p.seed;
  gp.max_iter = 200;
  GmmSelection sel;
  if (!select_gmm(Z, {}, 1, std::min(p.max_groups, n), gp, Criterion::BIC, &sel)) return labels;

  std::vector<size_t> order(sel.ks.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return sel.scores[a] < sel.scores[b]; });
  // Pairwise feature distances (RMS per sample), computed once.
  Eigen::MatrixXd dist(n, n);
  for (int a = 0; a < n; ++a)
    for (int b = a; b < n; ++b) dist(a, b) = dist(b, a) = (F.row(a) - F.row(b)).norm() * unit;

  for (size_t oi : order) {
    const int k = sel.ks[oi];
    if (k == 1) return labels;
    gp.k = k;
    Gmm g;
    if (!fit_gmm(Z, {}, gp, &g)) continue;
    std::vector<int> lab = g.predict(Z);
    // Relabel densely (a component may own no character).
    std::vector<int> remap(g.k(), -1);
    int used = 0;
    for (int& l : lab) {
      if (remap[l] < 0) remap[l] = used++;
      l = remap[l];
    }
    if (used < 2) continue;
    bool ok = true;
    for (int grp = 0; grp < used && ok; ++grp) {
      double gap = std::numeric_limits<double>::infinity();
      std::vector<double> nn;
      for (int a = 0; a < n; ++a) {
        if (lab[a] != grp) continue;
        double near_in = std::numeric_limits<double>::infinity();
        for (int b = 0; b < n; ++b) {
          if (b == a) continue;
          if (lab[b] == grp)
            near_in = std::min(near_in, dist(a, b));
          else
            gap = std::min(gap, dist(a, b));
        }
        if (std::isfinite(near_in)) nn.push_back(near_in);
      }
      double typical = 0;
      if (!nn.empty()) {
        std::nth_element(nn.begin(), nn.begin() + nn.size() / 2, nn.end());
        typical = nn[nn.size() / 2];
      }
      if (!(gap >= p.min_group_separation && gap >= p.gap_ratio * typical)) ok = false;
    }
    if (ok) return lab;
  }
  return labels;
}

/// Phase-space grouping (see docs/sim-representation.md): each character gives one phase
/// point per key frame k, z = (x_k - v_k t_k, velocity_time * v_k) in local units, with v_k its
/// velocity over +-2 steps and t_k the key frame's time (s). A walker keeping its velocity gives
/// the same point at every key frame, so the points of one flow pile up however far it walks.
/// A full-covariance GMM over all key-frame points, k = 1..max_groups by BIC; a character joins
/// the component that maximises the sum of its key frames' log-responsibilities.
Eigen::MatrixXd phase_points(const std::vector<std::vector<Vec2>>& local, double duration,
                             const MotionFitParams& p) {
  const int n = static_cast<int>(local.size());
  if (n == 0) return Eigen::MatrixXd(0, 4);
  const int steps = static_cast<int>(local[0].size());
  const int K = std::clamp(p.key_frames, 2, steps);
  const double dt = duration / (steps - 1);
  Eigen::MatrixXd Z(static_cast<Eigen::Index>(n) * K, 4);
  for (int k = 0; k < K; ++k) {
    const int i = static_cast<int>(std::lround(static_cast<double>(k) * (steps - 1) / (K - 1)));
    const int a = std::max(0, i - 2), b = std::min(steps - 1, i + 2);
    for (int c = 0; c < n; ++c) {
      const Vec2 v = (local[c][b] - local[c][a]) / ((b - a) * dt);
      const Vec2 x0 = local[c][i] - v * (i * dt);
      const Eigen::Index row = static_cast<Eigen::Index>(k) * n + c;
      Z(row, 0) = x0.x;
      Z(row, 1) = x0.y;
      Z(row, 2) = p.velocity_time * v.x;
      Z(row, 3) = p.velocity_time * v.y;
    }
  }
  return Z;
}

std::vector<int> group_characters_phase(const std::vector<std::vector<Vec2>>& local,
                                        double duration, const MotionFitParams& p) {
  const int n = static_cast<int>(local.size());
  std::vector<int> labels(n, 0);
  if (n < 2 || p.max_groups < 2) return labels;
  const int steps = static_cast<int>(local[0].size());
  const int K = std::clamp(p.key_frames, 2, steps);
  const Eigen::MatrixXd Z = phase_points(local, duration, p);
  GmmParams gp;
  gp.reg_covar = p.group_noise * p.group_noise;
  gp.restarts = 1;
  gp.seed = p.seed;
  gp.max_iter = 100;
  // k = 1, 2, ... by BIC, each k warm-started from the previous k's mixture with its widest
  // component split; the sweep stops once three larger k in a row have not lowered the BIC (BIC
  // of a mixture rises steadily past the right count; this bounds the fit's cost).
  GmmSelection sel;
  if (!select_gmm_split(Z, {}, std::min(p.max_groups, n), gp, Criterion::BIC, 3, &sel))
    return labels;
  const Gmm& g = sel.best;
  const int best_k = g.k();
  if (best_k == 0) return labels;
  if (g.k() < 2) return labels;
  const Eigen::MatrixXd resp = g.predict_proba(Z);
  std::vector<int> lab(n, 0);
  for (int c = 0; c < n; ++c) {
    int best = 0;
    double best_v = -std::numeric_limits<double>::infinity();
    for (int j = 0; j < g.k(); ++j) {
      double v = 0;
      for (int k = 0; k < K; ++k)
        v += std::log(std::max(resp(static_cast<Eigen::Index>(k) * n + c, j), 1e-300));
      if (v > best_v) {
        best_v = v;
        best = j;
      }
    }
    lab[c] = best;
  }
  std::vector<int> remap(g.k(), -1);
  int used = 0;
  for (int& l : lab) {
    if (remap[l] < 0) remap[l] = used++;
    l = remap[l];
  }
  return used < 2 ? labels : lab;
}

}  // namespace

// [SECTION] Public: validity, frame, fitting

bool CrowdMotion::valid() const {
  if (steps < 2 || !std::isfinite(duration) || !(duration > 0) || groups.empty()) return false;
  double tot = 0;
  for (const auto& g : groups) {
    if (!std::isfinite(g.weight) || g.weight < 0) return false;
    tot += g.weight;
    if (static_cast<int>(g.steps.size()) != steps) return false;
    for (const auto& s : g.steps)
      if (!is_finite(s.mean) || !is_pd(s.cov)) return false;
    if (!g.turn.empty() && static_cast<int>(g.turn.size()) != steps) return false;
    for (double a : g.turn)
      if (!std::isfinite(a) || std::fabs(a) > 1e3) return false;
  }
  return std::abs(tot - 1.0) < 1e-6;
}

CrowdFrame start_frame(const CrowdClip& clip) {
  if (clip.tracks.empty() || !(clip.duration > 0)) return CrowdFrame{};
  ResampledClip r = resample(clip, 2);
  Completed c = complete(r);
  std::vector<Vec2> pts;
  for (const auto& p : c.pos)
    if (is_finite(p[0])) pts.push_back(p[0]);
  return frame_of(pts);
}

namespace {

// The characters present at the start (completed over the clip), resampled to `steps` and
// expressed in the crowd frame of their start positions. `index[c]` is character c's index in
// the clip; `total` is the clip's character count.
struct LocalTrajectories {
  std::vector<std::vector<Vec2>> local;  // [character][step], crowd frame, metres
  std::vector<int> index;
  size_t total = 0;
};

Status local_trajectories(const CrowdClip& clip, int steps, const char* caller,
                          LocalTrajectories* out) {
  if (Status s = validate_clip(clip); !s) return s;
  const ResampledClip r = resample(clip, steps);
  Completed comp = complete(r);
  if (comp.pos.empty()) return Status::Error(std::string(caller) + ": no character present");
  std::vector<Vec2> start;
  for (const auto& p : comp.pos) start.push_back(p[0]);
  const CrowdFrame frame = frame_of(start);
  const int n = static_cast<int>(comp.pos.size());
  out->local.assign(n, std::vector<Vec2>(steps));
  for (int c = 0; c < n; ++c)
    for (int i = 0; i < steps; ++i) out->local[c][i] = frame.to_local(comp.pos[c][i]);
  out->index = std::move(comp.index);
  out->total = r.pos.size();
  return Status::Ok();
}

}  // namespace

Status phase_space_points(const CrowdClip& clip, const MotionFitParams& params,
                          std::vector<double>* points, int* characters) {
  if (params.steps < 2 || params.steps > 256 || params.key_frames < 2 ||
      !std::isfinite(params.velocity_time) || params.velocity_time < 0.1 ||
      params.velocity_time > 60)
    return Status::Error(
        "phase_space_points: steps 2..256, key_frames >= 2, velocity_time "
        "0.1..60 s expected");
  LocalTrajectories t;
  if (Status s = local_trajectories(clip, params.steps, "phase_space_points", &t); !s) return s;
  const int n = static_cast<int>(t.local.size());
  const Eigen::MatrixXd Z = phase_points(t.local, clip.duration, params);
  points->resize(static_cast<size_t>(Z.rows()) * 4);
  for (Eigen::Index i = 0; i < Z.rows(); ++i)
    for (int j = 0; j < 4; ++j) (*points)[static_cast<size_t>(i) * 4 + j] = Z(i, j);
  if (characters) *characters = n;
  return Status::Ok();
}

Status fit_crowd_motion(const CrowdClip& clip, const MotionFitParams& params, CrowdMotion* out,
                        std::vector<int>* assignment) {
  if (params.steps < 2 || params.steps > 256)
    return Status::Error("fit_crowd_motion: steps = " + std::to_string(params.steps) +
                         "; expected 2..256");
  if (params.max_groups < 1 || params.max_groups > kMaxFitGroups)
    return Status::Error("fit_crowd_motion: max_groups = " + std::to_string(params.max_groups) +
                         "; expected 1.." + std::to_string(kMaxFitGroups));
  if (!std::isfinite(params.velocity_time) || params.velocity_time < 0.1 ||
      params.velocity_time > 60)
    return Status::Error("fit_crowd_motion: velocity_time = " +
                         std::to_string(params.velocity_time) + " s; expected 0.1..60");
  if (params.key_frames < 2)
    return Status::Error("fit_crowd_motion: key_frames = " + std::to_string(params.key_frames) +
                         "; expected >= 2");
  if (params.trajectory_samples < 2 || params.trajectory_samples > params.steps)
    return Status::Error("fit_crowd_motion: trajectory_samples = " +
                         std::to_string(params.trajectory_samples) + "; expected 2..steps");
  if (!std::isfinite(params.min_cov) || !(params.min_cov > 0))
    return Status::Error("fit_crowd_motion: min_cov must be finite and > 0");
  if (!std::isfinite(params.group_noise) || !(params.group_noise > 0) ||
      !std::isfinite(params.min_group_separation) || params.min_group_separation < 0 ||
      !std::isfinite(params.gap_ratio) || params.gap_ratio < 0)
    return Status::Error(
        "fit_crowd_motion: group_noise must be > 0, min_group_separation and gap_ratio >= 0");
  LocalTrajectories t;
  if (Status s = local_trajectories(clip, params.steps, "fit_crowd_motion", &t); !s) return s;
  const std::vector<std::vector<Vec2>>& local = t.local;
  const int n = static_cast<int>(local.size()), steps = params.steps;

  std::vector<int> lab = params.grouping == MotionGrouping::kPhaseSpace
                             ? group_characters_phase(local, clip.duration, params)
                             : group_characters(local, params);
  int G = 0;
  for (int l : lab) G = std::max(G, l + 1);

  // Per group per step Gaussian (population covariance, eigenvalues floored at min_cov).
  std::vector<MotionGroup> groups(G);
  std::vector<int> count(G, 0);
  for (int l : lab) ++count[l];
  for (int g = 0; g < G; ++g) {
    groups[g].weight = static_cast<double>(count[g]) / n;
    groups[g].steps.resize(steps);
    for (int i = 0; i < steps; ++i) {
      Vec2 m;
      for (int c = 0; c < n; ++c)
        if (lab[c] == g) m += local[c][i];
      m = m / static_cast<double>(count[g]);
      Mat2 cv = zero2();
      for (int c = 0; c < n; ++c) {
        if (lab[c] != g) continue;
        const Vec2 d = local[c][i] - m;
        cv = add(cv, Mat2{d.x * d.x, d.x * d.y, d.y * d.y});
      }
      cv = scale(cv, 1.0 / count[g]);
      groups[g].steps[i] = Gaussian2{m, floor_eig(cv, params.min_cov)};
    }
    // Turn of the formation: the Procrustes angle between consecutive steps' offsets from the
    // mean, each whitened by its step's covariance^-1/2 (so a stretch is not read as a turn),
    // accumulated (so turns past 180 degrees are kept).
    std::vector<double> turn(steps, 0.0);
    std::vector<Vec2> prev_e, cur_e;
    double max_turn = 0;
    for (int i = 0; i < steps; ++i) {
      const Gaussian2& st = groups[g].steps[i];
      const Eig2 e = eig(st.cov);
      const Mat2 w =
          compose(e, 1 / std::sqrt(std::max(e.l1, 1e-300)), 1 / std::sqrt(std::max(e.l2, 1e-300)));
      cur_e.clear();
      for (int c = 0; c < n; ++c) {
        if (lab[c] != g) continue;
        const Vec2 d = local[c][i] - st.mean;
        cur_e.push_back({w.xx * d.x + w.xy * d.y, w.xy * d.x + w.yy * d.y});
      }
      if (i > 0) {
        double sc = 0, sd = 0;
        for (size_t k = 0; k < cur_e.size(); ++k) {
          sc += cross(prev_e[k], cur_e[k]);
          sd += dot(prev_e[k], cur_e[k]);
        }
        turn[i] = turn[i - 1] + (sc != 0 || sd != 0 ? std::atan2(sc, sd) : 0.0);
        max_turn = std::max(max_turn, std::fabs(turn[i]));
      }
      std::swap(prev_e, cur_e);
    }
    if (max_turn > 1e-3) groups[g].turn = std::move(turn);
  }
  // Deterministic order: heavier groups first, then by end position (x, then y).
  std::vector<int> order(G);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    if (count[a] != count[b]) return count[a] > count[b];
    const Vec2 ea = groups[a].steps.back().mean, eb = groups[b].steps.back().mean;
    if (ea.x != eb.x) return ea.x < eb.x;
    return ea.y < eb.y;
  });
  std::vector<int> rank(G);
  for (int i = 0; i < G; ++i) rank[order[i]] = i;

  CrowdMotion m;
  m.steps = steps;
  m.duration = clip.duration;
  m.label = clip.label;
  for (int i = 0; i < G; ++i) m.groups.push_back(std::move(groups[order[i]]));
  if (!m.valid()) return Status::Error("fit_crowd_motion: internal error, invalid motion");
  if (assignment) {
    assignment->assign(t.total, -1);
    for (int c = 0; c < n; ++c) (*assignment)[t.index[c]] = rank[lab[c]];
  }
  *out = std::move(m);
  return Status::Ok();
}

// [SECTION] Distance, interpolation, resampling

double wasserstein2_sq(const Gaussian2& a, const Gaussian2& b) {
  // |m1 - m2|^2 + tr S1 + tr S2 - 2 tr (S2^1/2 S1 S2^1/2)^1/2. The inner matrix M has
  // tr M = tr(S1 S2) and det M = det S1 det S2, and for a 2x2 PSD matrix
  // tr sqrt(M) = sqrt(tr M + 2 sqrt(det M)).
  const Mat2 &s1 = a.cov, &s2 = b.cov;
  const double tr12 = s1.xx * s2.xx + 2 * s1.xy * s2.xy + s1.yy * s2.yy;
  const double det = std::max(0.0, s1.det()) * std::max(0.0, s2.det());
  const double cross_term = std::sqrt(std::max(0.0, tr12 + 2 * std::sqrt(det)));
  const double w = length_sq(a.mean - b.mean) + s1.trace() + s2.trace() - 2 * cross_term;
  return std::max(0.0, w);
}

CrowdMotion resample_motion(const CrowdMotion& m, int steps) {
  assert(steps >= 2 && "resample_motion: steps must be >= 2");
  if (steps == m.steps || m.steps < 1) return m;
  CrowdMotion o = m;
  o.steps = steps;
  for (size_t g = 0; g < m.groups.size(); ++g) {
    const auto& src = m.groups[g].steps;
    auto& dst = o.groups[g].steps;
    dst.assign(steps, Gaussian2{});
    if (src.empty()) continue;
    const int ns = static_cast<int>(src.size());
    for (int i = 0; i < steps; ++i) {
      const double u = static_cast<double>(i) * (ns - 1) / (steps - 1);
      const int i0 = std::min(ns - 1, static_cast<int>(std::floor(u)));
      const int i1 = std::min(ns - 1, i0 + 1);
      const double a = u - i0;
      dst[i].mean = src[i0].mean * (1 - a) + src[i1].mean * a;
      dst[i].cov = add(scale(src[i0].cov, 1 - a), src[i1].cov, a);  // convex: stays PD
    }
    if (!m.groups[g].turn.empty()) {
      auto& tt = o.groups[g].turn;
      tt.assign(steps, 0.0);
      for (int i = 0; i < steps; ++i) {
        const double u = static_cast<double>(i) * (ns - 1) / (steps - 1);
        const int i0 = std::min(ns - 1, static_cast<int>(std::floor(u)));
        const int i1 = std::min(ns - 1, i0 + 1);
        const double a = u - i0;
        tt[i] = m.groups[g].turn_at(i0) * (1 - a) + m.groups[g].turn_at(i1) * a;
      }
    }
  }
  return o;
}

double motion_distance(const CrowdMotion& a, const CrowdMotion& b) {
  if (a.groups.empty() || b.groups.empty())
    return a.groups.empty() && b.groups.empty() ? 0.0 : std::numeric_limits<double>::infinity();
  const int steps = std::max({a.steps, b.steps, 2});
  const CrowdMotion ra = resample_motion(a, steps), rb = resample_motion(b, steps);
  std::vector<std::vector<double>> C(ra.groups.size(), std::vector<double>(rb.groups.size()));
  for (size_t i = 0; i < ra.groups.size(); ++i)
    for (size_t j = 0; j < rb.groups.size(); ++j) C[i][j] = group_cost(ra.groups[i], rb.groups[j]);
  return std::sqrt(
      std::max(0.0, transport(normalised_weights(ra), normalised_weights(rb), C, nullptr)));
}

Status interpolate_motions(const std::vector<const CrowdMotion*>& motions,
                           const std::vector<double>& weights, CrowdMotion* out) {
  if (motions.empty()) return Status::Error("interpolate_motions: no motions given");
  if (motions.size() != weights.size())
    return Status::Error("interpolate_motions: " + std::to_string(motions.size()) +
                         " motions but " + std::to_string(weights.size()) + " weights");
  double wsum = 0;
  for (size_t i = 0; i < motions.size(); ++i) {
    if (!motions[i])
      return Status::Error("interpolate_motions: motion " + std::to_string(i) + " is null");
    if (!std::isfinite(weights[i]) || weights[i] < 0)
      return Status::Error("interpolate_motions: weight " + std::to_string(i) +
                           " must be finite and >= 0");
    if (weights[i] > 0 && !motions[i]->valid())
      return Status::Error("interpolate_motions: motion " + std::to_string(i) +
                           " is not valid (NaN, bad weights or non-PD covariance)");
    wsum += weights[i];
  }
  if (!(wsum > 0)) return Status::Error("interpolate_motions: weights sum to 0");
  // Motions with weight 0 take no part (so weight 0/1 gives the endpoint exactly).
  std::vector<const CrowdMotion*> ms;
  std::vector<double> lam;
  size_t ref = 0;
  for (size_t i = 0; i < motions.size(); ++i) {
    if (weights[i] <= 0) continue;
    if (ms.empty() || weights[i] > lam[ref]) ref = ms.size();
    ms.push_back(motions[i]);
    lam.push_back(weights[i] / wsum);
  }
  std::swap(ms[0], ms[ref]);  // the reference (highest weight) first
  std::swap(lam[0], lam[ref]);
  if (ms.size() == 1) {  // exactly the endpoint (no log/exp round trip)
    *out = *ms[0];
    return Status::Ok();
  }
  const int steps = ms[0]->steps;
  std::vector<CrowdMotion> rs;
  for (const auto* m : ms) rs.push_back(resample_motion(*m, steps));

  // Cells: a mass and, for every motion processed so far, its group there. Start with the
  // reference's groups; each further motion refines the cells by the optimal transport plan
  // between the cells' reference Gaussians and that motion's groups: a cell matched to several
  // groups splits, several cells matched to one group all follow it (a merge).
  struct Cell {
    double mass;
    std::vector<int> group;  // per motion
  };
  std::vector<Cell> cells;
  {
    std::vector<double> w0 = normalised_weights(rs[0]);
    for (size_t g = 0; g < w0.size(); ++g) cells.push_back({w0[g], {static_cast<int>(g)}});
  }
  for (size_t mi = 1; mi < rs.size(); ++mi) {
    std::vector<double> a, b = normalised_weights(rs[mi]);
    for (const auto& c : cells) a.push_back(c.mass);
    std::vector<std::vector<double>> C(cells.size(), std::vector<double>(b.size()));
    for (size_t c = 0; c < cells.size(); ++c)
      for (size_t j = 0; j < b.size(); ++j)
        C[c][j] = group_cost(rs[0].groups[cells[c].group[0]], rs[mi].groups[j]);
    std::vector<std::vector<double>> plan;
    transport(a, b, C, &plan);
    std::vector<Cell> next;
    for (size_t c = 0; c < cells.size(); ++c)
      for (size_t j = 0; j < b.size(); ++j) {
        if (plan[c][j] <= 1e-9) continue;
        Cell nc = cells[c];
        nc.mass = plan[c][j];
        nc.group.push_back(static_cast<int>(j));
        next.push_back(std::move(nc));
      }
    if (next.empty()) return Status::Error("interpolate_motions: transport failed");
    cells = std::move(next);
  }
  CrowdMotion o;
  o.steps = steps;
  o.duration = 0;
  for (size_t mi = 0; mi < rs.size(); ++mi) o.duration += lam[mi] * rs[mi].duration;
  o.label = rs[0].label;
  double mass = 0;
  for (const auto& c : cells) mass += c.mass;
  for (const auto& c : cells) {
    MotionGroup g;
    g.weight = c.mass / mass;
    g.steps.resize(steps);
    bool turns = false;
    for (size_t mi = 0; mi < rs.size(); ++mi) turns |= !rs[mi].groups[c.group[mi]].turn.empty();
    if (turns) g.turn.assign(steps, 0.0);
    for (int i = 0; i < steps; ++i) {
      Vec2 mean;
      Mat2 lg = zero2();
      for (size_t mi = 0; mi < rs.size(); ++mi) {
        const MotionGroup& src = rs[mi].groups[c.group[mi]];
        const Gaussian2& s = src.steps[i];
        mean += s.mean * lam[mi];
        lg = add(lg, sym_log(s.cov), lam[mi]);
        if (turns) g.turn[i] += lam[mi] * src.turn_at(i);  // angles average linearly
      }
      g.steps[i] = Gaussian2{mean, sym_exp(lg)};
    }
    o.groups.push_back(std::move(g));
  }
  if (!o.valid()) return Status::Error("interpolate_motions: result not valid (overflow?)");
  *out = std::move(o);
  return Status::Ok();
}

// [SECTION] JSON

std::string motion_to_json(const CrowdMotion& m) {
  nlohmann::json j;
  j["format"] = "crowdmotion";
  j["version"] = 1;
  j["label"] = m.label;
  j["steps"] = m.steps;
  j["duration"] = m.duration;
  nlohmann::json gs = nlohmann::json::array();
  for (const auto& g : m.groups) {
    nlohmann::json gj;
    gj["weight"] = g.weight;
    nlohmann::json st = nlohmann::json::array();
    for (const auto& s : g.steps) st.push_back({s.mean.x, s.mean.y, s.cov.xx, s.cov.xy, s.cov.yy});
    gj["steps"] = std::move(st);
    if (!g.turn.empty()) gj["turn"] = g.turn;
    gs.push_back(std::move(gj));
  }
  j["groups"] = std::move(gs);
  return j.dump();
}

Status motion_from_json(const std::string& text, CrowdMotion* out) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {  // parse_error, and out_of_range for numbers like 1e871
    return Status::Error(std::string("crowdmotion JSON: ") + e.what());
  }
  auto err = [](const std::string& field, const std::string& what) {
    return Status::Error("crowdmotion JSON: field '" + field + "': expected " + what);
  };
  if (!j.is_object()) return err("(root)", "an object");
  if (!j.contains("format") || j["format"] != "crowdmotion")
    return err("format", "\"crowdmotion\"");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"] != 1)
    return err("version", "1");
  CrowdMotion m;
  if (!j.contains("steps") || !j["steps"].is_number_integer()) return err("steps", "an integer");
  const auto steps64 = j["steps"].get<std::int64_t>();
  if (steps64 < 2 || steps64 > 4096) return err("steps", "2..4096");
  m.steps = static_cast<int>(steps64);
  if (!j.contains("duration") || !j["duration"].is_number()) return err("duration", "a number");
  m.duration = j["duration"].get<double>();
  if (!std::isfinite(m.duration) || !(m.duration > 0)) return err("duration", "> 0 seconds");
  if (j.contains("label")) {
    if (!j["label"].is_string()) return err("label", "a string");
    m.label = j["label"].get<std::string>();
  }
  if (!j.contains("groups") || !j["groups"].is_array() || j["groups"].empty())
    return err("groups", "a non-empty array");
  for (size_t g = 0; g < j["groups"].size(); ++g) {
    const auto& gj = j["groups"][g];
    const std::string gname = "groups[" + std::to_string(g) + "]";
    if (!gj.is_object()) return err(gname, "an object");
    MotionGroup grp;
    if (!gj.contains("weight") || !gj["weight"].is_number())
      return err(gname + ".weight", "a number");
    grp.weight = gj["weight"].get<double>();
    if (!gj.contains("steps") || !gj["steps"].is_array() ||
        static_cast<int>(gj["steps"].size()) != m.steps)
      return err(gname + ".steps", "an array of " + std::to_string(m.steps) + " steps");
    for (size_t i = 0; i < gj["steps"].size(); ++i) {
      const auto& s = gj["steps"][i];
      const std::string sname = gname + ".steps[" + std::to_string(i) + "]";
      if (!s.is_array() || s.size() != 5) return err(sname, "[mean_x, mean_y, cxx, cxy, cyy]");
      double v[5];
      for (int c = 0; c < 5; ++c) {
        if (!s[c].is_number()) return err(sname, "5 numbers (NaN is written as null)");
        v[c] = s[c].get<double>();
      }
      grp.steps.push_back(Gaussian2{Vec2{v[0], v[1]}, Mat2{v[2], v[3], v[4]}});
    }
    if (gj.contains("turn")) {
      const auto& tj = gj["turn"];
      if (!tj.is_array() || static_cast<int>(tj.size()) != m.steps)
        return err(gname + ".turn", "an array of " + std::to_string(m.steps) + " angles (radians)");
      for (const auto& a : tj) {
        if (!a.is_number()) return err(gname + ".turn", "numbers (radians)");
        grp.turn.push_back(a.get<double>());
      }
    }
    m.groups.push_back(std::move(grp));
  }
  if (!m.valid())
    return Status::Error(
        "crowdmotion JSON: not a valid motion (weights must be >= 0 and sum to 1, numbers "
        "finite, covariances positive definite, turns finite and within 1000 rad)");
  *out = std::move(m);
  return Status::Ok();
}

}  // namespace sim
