// adapt_solver.cpp - the interaction-adaptation solver (see adapt.h): per-frame Gauss-Newton
// over both people's joint positions with Eigen's sparse Cholesky (SimplicialLDLT). The only
// translation unit that includes Eigen/Sparse.
#include <Eigen/Sparse>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "mocap/adapt.h"

namespace mocap::interaction {
namespace {

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

bool in_range(double v, double lo, double hi, bool lo_open) {
  if (!std::isfinite(v)) return false;
  return (lo_open ? v > lo : v >= lo) && v <= hi;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// A mesh point: a joint, or a point inside a bone (weights of its two joints).
struct PointDef {
  int j0, j1;
  double w0, w1;
};

// Points of one person in sample_points order (joints, then bone samples).
std::vector<PointDef> point_defs(const Skeleton& s, int samples) {
  std::vector<PointDef> d;
  const int nj = static_cast<int>(s.joints.size());
  for (int j = 0; j < nj; ++j) d.push_back({j, j, 1.0, 0.0});
  const int k = std::clamp(samples, 0, 16);
  for (const auto& b : s.bones)
    for (int i = 1; i <= k; ++i) {
      const double t = static_cast<double>(i) / (k + 1);
      d.push_back({b[0], b[1], 1 - t, t});
    }
  return d;
}

using SpMat = Eigen::SparseMatrix<double>;
using Triplet = Eigen::Triplet<double>;

// One frame's least-squares problem over x (3 values per joint; A's joints then B's).
struct FrameProblem {
  int nj = 0;                                  // joints per person
  const std::vector<PointDef>* pts = nullptr;  // both people (B's joint indices offset by nj)
  int npp = 0;                                 // points per person
  // Laplacian rows: coefficients over joints and the target, per point.
  std::vector<std::vector<std::pair<int, double>>> lap_coef;
  std::vector<Vec3> lap_target;
  // Distance constraints (bones and rigid pairs of both people): joints, length, sqrt weight.
  struct Dist {
    int i, j;
    double len, sw;
    Vec3 fallback;  // direction if the two joints coincide
  };
  std::vector<Dist> dists;
  // Root: joint, target, sqrt weights (y, xz).
  struct Root {
    int j;
    Vec3 target;
    double sy, sxz;
  };
  std::vector<Root> roots;
  // Smoothness: x - offset_target per joint (empty on the first frame).
  std::vector<Vec3> smooth_target;
  double smooth_sw = 0;
  // Penetration: eligible point pairs (A point, B point), minimum distance, sqrt weight.
  std::vector<std::pair<int, int>> pen_pairs;
  double pen_min = 0, pen_sw = 0;
  double damping = 1e-9;  // added to the normal matrix's diagonal (keeps it definite)

  Vec3 point(const Eigen::VectorXd& x, int p) const {
    const PointDef& d = (*pts)[p];
    return d.w0 * x.segment<3>(3 * d.j0) + d.w1 * x.segment<3>(3 * d.j1);
  }

  // Residuals (and Jacobian triplets if `jac`), returns the energy.
  double eval(const Eigen::VectorXd& x, std::vector<double>* r, std::vector<Triplet>* jac) const {
    double e = 0;
    int row = 0;
    auto put = [&](double v) {
      e += v * v;
      if (r) r->push_back(v);
      return row++;
    };
    for (size_t i = 0; i < lap_coef.size(); ++i) {
      Vec3 v = -lap_target[i];
      for (const auto& [j, c] : lap_coef[i]) v += c * x.segment<3>(3 * j);
      for (int c = 0; c < 3; ++c) {
        const int rw = put(v[c]);
        if (jac)
          for (const auto& [j, w] : lap_coef[i]) jac->emplace_back(rw, 3 * j + c, w);
      }
    }
    for (const Dist& d : dists) {
      const Vec3 v = x.segment<3>(3 * d.j) - x.segment<3>(3 * d.i);
      const double n = v.norm();
      const Vec3 u = n > 1e-9 ? Vec3(v / n) : d.fallback;
      const int rw = put(d.sw * (n - d.len));
      if (jac)
        for (int c = 0; c < 3; ++c) {
          jac->emplace_back(rw, 3 * d.j + c, d.sw * u[c]);
          jac->emplace_back(rw, 3 * d.i + c, -d.sw * u[c]);
        }
    }
    for (const Root& rt : roots) {
      for (int c = 0; c < 3; ++c) {
        const double sw = c == 1 ? rt.sy : rt.sxz;
        if (sw <= 0) continue;
        const int rw = put(sw * (x[3 * rt.j + c] - rt.target[c]));
        if (jac) jac->emplace_back(rw, 3 * rt.j + c, sw);
      }
    }
    if (!smooth_target.empty() && smooth_sw > 0) {
      for (int j = 0; j < 2 * nj; ++j)
        for (int c = 0; c < 3; ++c) {
          const int rw = put(smooth_sw * (x[3 * j + c] - smooth_target[j][c]));
          if (jac) jac->emplace_back(rw, 3 * j + c, smooth_sw);
        }
    }
    if (pen_sw > 0) {
      for (const auto& [pa, pb] : pen_pairs) {
        const Vec3 v = point(x, pa) - point(x, pb);
        const double n = v.norm();
        if (n >= pen_min) continue;
        const Vec3 u = n > 1e-9 ? Vec3(v / n) : Vec3(1, 0, 0);
        const int rw = put(pen_sw * (pen_min - n));
        if (jac) {
          const PointDef& a = (*pts)[pa];
          const PointDef& b = (*pts)[pb];
          for (int c = 0; c < 3; ++c) {
            jac->emplace_back(rw, 3 * a.j0 + c, -pen_sw * a.w0 * u[c]);
            if (a.w1 != 0) jac->emplace_back(rw, 3 * a.j1 + c, -pen_sw * a.w1 * u[c]);
            jac->emplace_back(rw, 3 * b.j0 + c, pen_sw * b.w0 * u[c]);
            if (b.w1 != 0) jac->emplace_back(rw, 3 * b.j1 + c, pen_sw * b.w1 * u[c]);
          }
        }
      }
    }
    return e;
  }
};

}  // namespace

sim::Status validate(const AdaptOptions& o, const Skeleton& s) {
  const BodyTarget* t[2] = {&o.a, &o.b};
  for (int p = 0; p < 2; ++p) {
    const std::string who = p ? "person B" : "person A";
    if (!in_range(t[p]->scale, 0, 5, true))
      return sim::Status::Error(who + " scale " + num(t[p]->scale) + " is out of range (0, 5]");
    if (!t[p]->bone_scale.empty()) {
      if (t[p]->bone_scale.size() != s.bones.size())
        return sim::Status::Error(who + ": " + std::to_string(t[p]->bone_scale.size()) +
                                  " bone scales for a skeleton of " +
                                  std::to_string(s.bones.size()) + " bones");
      for (size_t b = 0; b < s.bones.size(); ++b)
        if (!in_range(t[p]->bone_scale[b], 0, 5, true))
          return sim::Status::Error(who + ": scale of bone " + s.joints[s.bones[b][0]] + "-" +
                                    s.joints[s.bones[b][1]] + " is " + num(t[p]->bone_scale[b]) +
                                    ", out of range (0, 5]");
    }
  }
  for (const auto& rp : o.rigid_pairs)
    if (rp[0] < 0 || rp[1] < 0 || rp[0] >= static_cast<int>(s.joints.size()) ||
        rp[1] >= static_cast<int>(s.joints.size()) || rp[0] == rp[1])
      return sim::Status::Error("rigid pair (" + std::to_string(rp[0]) + ", " +
                                std::to_string(rp[1]) +
                                ") is not two different joints of the skeleton");
  struct R {
    const char* name;
    double v, lo, hi;
    bool open;
  };
  const R ranges[] = {
      {"laplacian_weight", o.laplacian_weight, 0, 1e9, true},
      {"contact_boost", o.contact_boost, 0, 1e9, false},
      {"contact_range", o.contact_range, 0, 10, true},
      {"bone_weight", o.bone_weight, 0, 1e12, true},
      {"root_height_weight", o.root_height_weight, 0, 1e9, false},
      {"root_horizontal_weight", o.root_horizontal_weight, 0, 1e9, false},
      {"smooth_weight", o.smooth_weight, 0, 1e9, false},
      {"penetration_weight", o.penetration_weight, 0, 1e9, false},
      {"penetration_distance", o.penetration_distance, 0, 1, false},
      {"floor_below_head", o.floor_below_head, 0, 3, true},
      {"tolerance", o.tolerance, 0, 1, true},
      {"remesh_distance", o.remesh_distance, 0, 1e3, false},
  };
  for (const R& r : ranges)
    if (!in_range(r.v, r.lo, r.hi, r.open))
      return sim::Status::Error(std::string("adaptation option ") + r.name + " = " + num(r.v) +
                                " is out of range " + (r.open ? "(" : "[") + num(r.lo) + ", " +
                                num(r.hi) + "]");
  if (o.max_iterations < 1 || o.max_iterations > 1000)
    return sim::Status::Error("adaptation option max_iterations = " +
                              std::to_string(o.max_iterations) + " is out of range [1, 1000]");
  if (o.mesh.samples_per_bone < 0 || o.mesh.samples_per_bone > 16)
    return sim::Status::Error("adaptation option samples_per_bone = " +
                              std::to_string(o.mesh.samples_per_bone) + " is out of range [0, 16]");
  return sim::Status::Ok();
}

sim::Status adapt_interaction(const PairMotion& m, const AdaptOptions& o, AdaptResult* out) {
  *out = AdaptResult{};
  sim::Status st = validate(m);
  if (!st) return st;
  const Skeleton& sk = m.skeleton;
  st = validate(o, sk);
  if (!st) return st;
  const int nj = static_cast<int>(sk.joints.size());
  const int nb = static_cast<int>(sk.bones.size());
  const int nf = m.frames();
  if (nj < 2) return sim::Status::Error(m.source + ": the skeleton needs at least 2 joints");
  if (nf < 1) return sim::Status::Error(m.source + ": no frames to adapt");
  // The bones must form a tree rooted at joint 0, parents listed before their children.
  {
    std::vector<char> reached(nj, 0);
    reached[0] = 1;
    for (const auto& b : sk.bones) {
      if (b[0] < 0 || b[0] >= nj || b[1] <= 0 || b[1] >= nj || !reached[b[0]] || reached[b[1]])
        return sim::Status::Error(
            "skeleton " + sk.name +
            ": the bones must form a tree rooted at joint 0 with parents listed "
            "before children (bone " +
            std::to_string(b[0]) + "-" + std::to_string(b[1]) + ")");
      reached[b[1]] = 1;
    }
    for (int j = 0; j < nj; ++j)
      if (!reached[j])
        return sim::Status::Error("skeleton " + sk.name + ": joint " + sk.joints[j] +
                                  " is not connected to the root by bones");
  }
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Pose>* orig[2] = {&m.a, &m.b};
  const BodyTarget* tgt[2] = {&o.a, &o.b};

  // Bone scales, sizes and per-frame target lengths.
  std::vector<double> scl[2];
  for (int p = 0; p < 2; ++p) {
    scl[p] =
        tgt[p]->bone_scale.empty() ? std::vector<double>(nb, tgt[p]->scale) : tgt[p]->bone_scale;
    double num_l = 0, den_l = 0;
    for (int b = 0; b < nb; ++b) {
      std::vector<double> len(nf);
      for (int f = 0; f < nf; ++f)
        len[f] = ((*orig[p])[f][sk.bones[b][1]] - (*orig[p])[f][sk.bones[b][0]]).norm();
      const double med = median(len);
      num_l += scl[p][b] * med;
      den_l += med;
    }
    out->size[p] = den_l > 1e-9 ? num_l / den_l : tgt[p]->scale;
    out->bone_length[p].assign(nf, std::vector<double>(nb));
    for (int f = 0; f < nf; ++f)
      for (int b = 0; b < nb; ++b)
        out->bone_length[p][f][b] =
            scl[p][b] * ((*orig[p])[f][sk.bones[b][1]] - (*orig[p])[f][sk.bones[b][0]]).norm();
  }
  const double mean_size = 0.5 * (out->size[0] + out->size[1]);

  // Baseline: each person rebuilt along its bones with the scaled bone vectors (about its root).
  out->baseline = m;
  out->baseline.source = m.source + " (baseline: scaled about each root)";
  for (int p = 0; p < 2; ++p) {
    std::vector<Pose>& g = p ? out->baseline.b : out->baseline.a;
    for (int f = 0; f < nf; ++f)
      for (int b = 0; b < nb; ++b) {
        const int pa = sk.bones[b][0], ch = sk.bones[b][1];
        g[f][ch] = g[f][pa] + scl[p][b] * ((*orig[p])[f][ch] - (*orig[p])[f][pa]);
      }
  }

  // Floor per person: the lowest foot, or a fixed distance below the median head height.
  const int foot[2] = {sk.joint_index("right_foot"), sk.joint_index("left_foot")};
  const int head = sk.joint_index("head");
  for (int p = 0; p < 2; ++p) {
    double fl = std::numeric_limits<double>::infinity();
    if (foot[0] >= 0 || foot[1] >= 0) {
      for (int f = 0; f < nf; ++f)
        for (int k : foot)
          if (k >= 0) fl = std::min(fl, (*orig[p])[f][k].y());
    } else if (head >= 0) {
      std::vector<double> hy(nf);
      for (int f = 0; f < nf; ++f) hy[f] = (*orig[p])[f][head].y();
      fl = median(hy) - o.floor_below_head;
    } else {
      for (int f = 0; f < nf; ++f)
        for (const Vec3& v : (*orig[p])[f]) fl = std::min(fl, v.y());
    }
    out->floor_y[p] = fl;
  }
  auto root_target = [&](int p, int f) {
    Vec3 r = (*orig[p])[f][0];
    r.y() = out->floor_y[p] + out->size[p] * (r.y() - out->floor_y[p]);
    return r;
  };

  // Mesh points of both people.
  std::vector<PointDef> pts = point_defs(sk, o.mesh.samples_per_bone);
  const int npp = static_cast<int>(pts.size());
  for (int i = 0; i < npp; ++i) {
    PointDef d = pts[i];
    d.j0 += nj;
    d.j1 += nj;
    pts.push_back(d);
  }
  const int np = 2 * npp;
  auto orig_points = [&](int f, std::vector<Vec3>& q) {
    q.resize(np);
    for (int i = 0; i < np; ++i) {
      const PointDef& d = pts[i];
      const Pose& pa = i < npp ? m.a[f] : m.b[f];
      const int o0 = i < npp ? 0 : nj;
      q[i] = d.w0 * pa[d.j0 - o0] + d.w1 * pa[d.j1 - o0];
    }
  };

  out->motion = m;
  out->motion.source = m.source + " (adapted)";
  out->iterations.assign(nf, 0);
  std::vector<std::vector<int>> nbr;  // mesh neighbours per point
  std::vector<Vec3> q, q_mesh;
  Eigen::VectorXd x(6 * nj), x_prev(6 * nj), g(6 * nj), g_prev(6 * nj);
  Eigen::SimplicialLDLT<SpMat> ldlt;
  std::vector<double> r;
  std::vector<Triplet> trip;
  FrameProblem fp;
  fp.nj = nj;
  fp.pts = &pts;
  fp.npp = npp;
  const double pen_min = o.penetration_distance * mean_size;

  for (int f = 0; f < nf; ++f) {
    orig_points(f, q);
    // Topology: rebuilt when a point moved more than remesh_distance since the last build.
    bool remesh = nbr.empty();
    if (!remesh)
      for (int i = 0; i < np && !remesh; ++i)
        remesh = (q[i] - q_mesh[i]).norm() > o.remesh_distance;
    if (remesh) {
      nbr.assign(np, {});
      for (const auto& e : delaunay_edges(q)) {
        nbr[e[0]].push_back(e[1]);
        nbr[e[1]].push_back(e[0]);
      }
      q_mesh = q;
      ++out->remeshes;
    }
    // Laplacian rows with inverse-distance weights; targets scaled per edge.
    fp.lap_coef.assign(np, {});
    fp.lap_target.assign(np, Vec3::Zero());
    for (int i = 0; i < np; ++i) {
      const bool ia = i < npp;
      double dmin = std::numeric_limits<double>::infinity();
      for (int k = ia ? npp : 0; k < (ia ? np : npp); ++k)
        dmin = std::min(dmin, (q[i] - q[k]).norm());
      const double wi = o.laplacian_weight *
                        (1 + o.contact_boost * std::exp(-std::pow(dmin / o.contact_range, 2)));
      if (nbr[i].empty()) continue;
      double wsum = 0;
      std::vector<double> w(nbr[i].size());
      for (size_t k = 0; k < nbr[i].size(); ++k) {
        w[k] = 1.0 / std::max((q[i] - q[nbr[i][k]]).norm(), 1e-4);
        wsum += w[k];
      }
      Vec3 delta = Vec3::Zero();
      auto add = [&](int p, double c) {
        const PointDef& d = pts[p];
        fp.lap_coef[i].push_back({d.j0, c * d.w0});
        if (d.w1 != 0) fp.lap_coef[i].push_back({d.j1, c * d.w1});
      };
      add(i, wi);
      for (size_t k = 0; k < nbr[i].size(); ++k) {
        const int j = nbr[i][k];
        const double wk = w[k] / wsum;
        const bool ja = j < npp;
        const double s = ia == ja ? out->size[ia ? 0 : 1] : mean_size;
        delta += wk * s * (q[i] - q[j]);
        add(j, -wi * wk);
      }
      fp.lap_target[i] = wi * delta;
    }
    // Distances: bones and rigid pairs.
    fp.dists.clear();
    const double sb = std::sqrt(o.bone_weight);
    for (int p = 0; p < 2; ++p) {
      const Pose& po = p ? m.b[f] : m.a[f];
      const int off = p ? nj : 0;
      for (int b = 0; b < nb; ++b) {
        const int i = sk.bones[b][0], j = sk.bones[b][1];
        Vec3 dir = po[j] - po[i];
        dir = dir.norm() > 1e-12 ? Vec3(dir.normalized()) : Vec3(0, 1, 0);
        fp.dists.push_back({i + off, j + off, out->bone_length[p][f][b], sb, dir});
      }
      for (const auto& rp : o.rigid_pairs) {
        Vec3 dir = po[rp[1]] - po[rp[0]];
        const double len = dir.norm() * out->size[p];
        dir = dir.norm() > 1e-12 ? Vec3(dir.normalized()) : Vec3(0, 1, 0);
        fp.dists.push_back({rp[0] + off, rp[1] + off, len, sb, dir});
      }
    }
    fp.roots.clear();
    for (int p = 0; p < 2; ++p)
      fp.roots.push_back({p ? nj : 0, root_target(p, f), std::sqrt(o.root_height_weight),
                          std::sqrt(o.root_horizontal_weight)});
    // Penetration: A-B point pairs that were apart in the original (at the new sizes).
    fp.pen_pairs.clear();
    fp.pen_min = pen_min;
    fp.pen_sw = std::sqrt(o.penetration_weight);
    if (fp.pen_sw > 0 && pen_min > 0)
      for (int i = 0; i < npp; ++i)
        for (int k = npp; k < np; ++k)
          if ((q[i] - q[k]).norm() * mean_size >= pen_min) fp.pen_pairs.push_back({i, k});

    // Warm start: the previous solution moved like the baseline; frame 0 starts from the
    // baseline with each root at its target height.
    for (int j = 0; j < nj; ++j) {
      g.segment<3>(3 * j) = out->baseline.a[f][j];
      g.segment<3>(3 * (nj + j)) = out->baseline.b[f][j];
    }
    if (f == 0) {
      x = g;
      for (int p = 0; p < 2; ++p) {
        const Vec3 shift = root_target(p, 0) - g.segment<3>(3 * (p ? nj : 0));
        for (int j = 0; j < nj; ++j) x.segment<3>(3 * (p * nj + j)) += Vec3(0, shift.y(), 0);
      }
      fp.smooth_target.clear();
    } else {
      x = x_prev + (g - g_prev);
      fp.smooth_target.resize(2 * nj);
      for (int j = 0; j < 2 * nj; ++j) fp.smooth_target[j] = x.segment<3>(3 * j);
    }
    fp.smooth_sw = std::sqrt(o.smooth_weight);

    bool converged = false;
    int it = 0;
    double e = fp.eval(x, nullptr, nullptr);
    for (; it < o.max_iterations; ++it) {
      r.clear();
      trip.clear();
      fp.eval(x, &r, &trip);
      const int rows = static_cast<int>(r.size());
      SpMat J(rows, 6 * nj);
      J.setFromTriplets(trip.begin(), trip.end());
      Eigen::Map<const Eigen::VectorXd> rv(r.data(), rows);
      SpMat H = SpMat(J.transpose()) * J;
      for (int k = 0; k < 6 * nj; ++k) H.coeffRef(k, k) += fp.damping;
      const Eigen::VectorXd grad = J.transpose() * rv;
      ldlt.compute(H);
      if (ldlt.info() != Eigen::Success)
        return sim::Status::Error(m.source + ": frame " + std::to_string(f) +
                                  ": the Gauss-Newton system could not be factorised");
      Eigen::VectorXd dx = -ldlt.solve(grad);
      if (!dx.allFinite())
        return sim::Status::Error(m.source + ": frame " + std::to_string(f) +
                                  ": non-finite Gauss-Newton step");
      // Backtracking: halve the step until the energy does not grow.
      double alpha = 1;
      Eigen::VectorXd xn = x + dx;
      double en = fp.eval(xn, nullptr, nullptr);
      for (int k = 0; k < 10 && !(en <= e); ++k) {
        alpha *= 0.5;
        xn = x + alpha * dx;
        en = fp.eval(xn, nullptr, nullptr);
      }
      if (!(en <= e)) {  // no descent along the step: at a minimum to rounding
        converged = true;
        break;
      }
      const double step = alpha * dx.lpNorm<Eigen::Infinity>();
      const double decrease = e - en;
      x = xn;
      e = en;
      // Converged: the step is below the tolerance, or the energy has stopped falling (the
      // penetration hinge can make the step hop between two active sets at equal energy).
      if (step < o.tolerance || decrease <= 1e-12 * std::max(e, 1e-30)) {
        converged = true;
        ++it;
        break;
      }
    }
    out->iterations[f] = it;
    if (!converged) out->non_converged.push_back(f);
    x_prev = x;
    g_prev = g;
    // Exact bone lengths: each child placed along its solved direction from its placed parent.
    for (int p = 0; p < 2; ++p) {
      Pose& po = p ? out->motion.b[f] : out->motion.a[f];
      const int off = p ? nj : 0;
      for (int j = 0; j < nj; ++j) po[j] = x.segment<3>(3 * (off + j));
      for (int b = 0; b < nb; ++b) {
        const int i = sk.bones[b][0], j = sk.bones[b][1];
        Vec3 d = x.segment<3>(3 * (off + j)) - x.segment<3>(3 * (off + i));
        if (!(d.norm() > 1e-12)) d = (*orig[p])[f][j] - (*orig[p])[f][i];
        const double n = d.norm();
        po[j] = po[i] + (n > 1e-12 ? out->bone_length[p][f][b] / n : 0.0) * d;
      }
      for (int j = 0; j < nj; ++j)
        if (!po[j].allFinite())
          return sim::Status::Error(m.source + ": frame " + std::to_string(f) +
                                    ": the adapted pose is not finite");
    }
  }
  out->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!out->non_converged.empty()) {
    std::string list;
    for (size_t k = 0; k < out->non_converged.size() && k < 20; ++k)
      list += (k ? ", " : "") + std::to_string(out->non_converged[k]);
    if (out->non_converged.size() > 20)
      list += ", ... (" + std::to_string(out->non_converged.size()) + " in all)";
    out->message = m.source + ": " + std::to_string(out->non_converged.size()) + " of " +
                   std::to_string(nf) + " frames did not converge in " +
                   std::to_string(o.max_iterations) +
                   " Gauss-Newton iterations (largest step still >= " + num(o.tolerance) +
                   " m; the best iterate is kept, bone lengths are exact): frames " + list;
  }
  return sim::Status::Ok();
}

}  // namespace mocap::interaction
