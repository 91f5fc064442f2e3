// boxing.cpp - boxing skill analysis (see boxing.h for the method).
//
// [SECTION] Options

// [SECTION] Postures and distances
// [SECTION] Signals (smoothing, energy, feet)
// [SECTION] Segmentation
// [SECTION] Graph indices
// [SECTION] The whole analysis
#include "mocap/boxing.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>

namespace mocap {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
Eigen::Vector3d axis(int a) {
  return Eigen::Vector3d::Unit(std::clamp(a, 0, 2));
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  auto mid = v.begin() + v.size() / 2;
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}
double percentile_of(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  size_t k = static_cast<size_t>(std::clamp(q, 0.0, 1.0) * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

/// Heading frame (columns: lateral, up, forward) from the thighs; falls back to the pelvis
/// orientation's first axis when the thighs are degenerate.
Eigen::Matrix3d heading_frame(const Eigen::Vector3d& left, const Eigen::Vector3d& right,
                              const Eigen::Matrix3d& pelvis_rot, int up_axis) {
  const Eigen::Vector3d up = axis(up_axis);
  Eigen::Vector3d l = left - right;
  l -= l.dot(up) * up;
  if (l.norm() < 1e-9) {
    l = pelvis_rot.col(0);
    l -= l.dot(up) * up;
    if (l.norm() < 1e-9) l = axis((up_axis + 1) % 3);
  }
  l.normalize();
  Eigen::Matrix3d h;
  h.col(0) = l;
  h.col(1) = up;
  h.col(2) = l.cross(up);
  return h;
}
}  // namespace

// [SECTION] Options

double body_height_m(const Motion& m, const JointRoles& r) {
  const Skeleton& sk = m.skeleton;
  auto end_of = [&](int j) {  // the joint's end site if it has one
    if (j < 0) return j;
    for (int i = j + 1; i < sk.size(); ++i)
      if (sk.joints[i].parent == j && sk.joints[i].end_site) return i;
    return j;
  };
  auto path = [&](int a, int b) {  // tree path length along OFFSETs
    std::vector<double> up_a(sk.size(), -1);
    double acc = 0;
    for (int j = a; j >= 0; j = sk.joints[j].parent) {
      up_a[j] = acc;
      acc += sk.joints[j].offset.norm();
    }
    acc = 0;
    for (int j = b; j >= 0; j = sk.joints[j].parent) {
      if (up_a[j] >= 0) return up_a[j] + acc;
      acc += sk.joints[j].offset.norm();
    }
    return 0.0;
  };
  const int head = end_of(r.head >= 0 ? r.head : r.pelvis);
  const int toe = end_of(r.left_toe >= 0 ? r.left_toe : r.left_foot);
  const double h = (head >= 0 && toe >= 0) ? path(head, toe) * m.unit_to_metre : 0.0;
  return h > 1e-6 ? h : m.span_m();
}
ResolvedOptions resolve_options(const BoxingOptions& o, double fps, double span_m,
                                int posture_joints) {
  ResolvedOptions r;
  r.fps = fps;
  r.span_m = span_m;
  r.foot_height = o.foot_height > 0 ? o.foot_height : 0.06 * span_m;
  r.foot_speed = o.foot_speed > 0 ? o.foot_speed : 0.5 * span_m;
  r.posture_threshold = o.posture_threshold > 0 ? o.posture_threshold : 0.3 * posture_joints;
  r.action_threshold = o.action_threshold > 0 ? o.action_threshold : 0.12 * span_m;
  return r;
}

// [SECTION] Postures and distances

PostureModel PostureModel::build(const Skeleton& sk, const JointRoles& roles) {
  PostureModel pm;
  pm.posture_of_joint.assign(sk.size(), -1);
  if (roles.pelvis < 0) return pm;
  std::vector<uint8_t> below(sk.size(), 0);
  below[roles.pelvis] = 1;
  pm.joints.push_back(roles.pelvis);
  pm.posture_of_joint[roles.pelvis] = 0;
  for (int j = roles.pelvis + 1; j < sk.size(); ++j) {
    const int p = sk.joints[j].parent;
    if (p >= 0 && below[p]) {
      below[j] = 1;
      if (!sk.joints[j].end_site) {
        pm.posture_of_joint[j] = pm.size();
        pm.joints.push_back(j);
      }
    }
  }
  auto thigh = [&](int foot) {
    // The joint two levels above the foot (ankle -> knee -> hip), or the foot's parent.
    if (foot < 0) return -1;
    int k = sk.joints[foot].parent;
    if (k < 0) return foot;
    int h = sk.joints[k].parent;
    return h >= 0 ? h : k;
  };
  pm.left_thigh = thigh(roles.left_foot);
  pm.right_thigh = thigh(roles.right_foot);
  return pm;
}

double posture_distance(const Posture& a, const Posture& b) {
  const size_t n = std::min(a.size(), b.size());
  double s = 0;
  for (size_t i = 0; i < n; ++i) {
    const double d = std::abs(a[i].dot(b[i]));
    s += 2.0 * std::acos(std::min(1.0, d));
  }
  return s;
}

Posture mean_posture(const std::vector<const Posture*>& members) {
  if (members.empty()) return {};
  const size_t n = members[0]->size();
  Posture m(n);
  for (size_t j = 0; j < n; ++j) {
    Eigen::Vector4d acc = Eigen::Vector4d::Zero();
    const Eigen::Quaterniond& ref = (*members[0])[j];
    for (const Posture* p : members) {
      Eigen::Vector4d q = (*p)[j].coeffs();
      if (q.dot(ref.coeffs()) < 0) q = -q;
      acc += q;
    }
    if (acc.norm() < 1e-12) acc = ref.coeffs();
    acc.normalize();
    m[j] = Eigen::Quaterniond(acc[3], acc[0], acc[1], acc[2]);
  }
  return m;
}

Eigen::VectorXd posture_vector(const Posture& p) {
  Eigen::VectorXd v(4 * p.size());
  for (size_t j = 0; j < p.size(); ++j) {
    const double s = p[j].w() < 0 ? -1.0 : 1.0;
    v.segment<4>(4 * j) << s * p[j].w(), s * p[j].x(), s * p[j].y(), s * p[j].z();
  }
  return v;
}

Posture posture_from_vector(const Eigen::VectorXd& v) {
  Posture p(v.size() / 4);
  for (size_t j = 0; j < p.size(); ++j) {
    Eigen::Vector4d q = v.segment<4>(4 * j);
    if (q.norm() < 1e-12) q << 1, 0, 0, 0;
    q.normalize();
    p[j] = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  }
  return p;
}

std::vector<Eigen::Vector3d> posture_positions(const Skeleton& sk, const PostureModel& pm,
                                               const Posture& p, double scale, int up_axis) {
  std::vector<Eigen::Vector3d> pos(sk.size(), Eigen::Vector3d::Zero());
  std::vector<Eigen::Matrix3d> rot(sk.size(), Eigen::Matrix3d::Identity());
  if (pm.joints.empty() || p.size() != pm.joints.size()) return pos;
  const int pelvis = pm.joints[0];
  std::vector<uint8_t> below(sk.size(), 0);
  below[pelvis] = 1;
  // Heading-frame coordinates use (lateral, up, forward) = the frame's columns; the stored
  // pelvis rotation is already H^T * R_world, so nothing else depends on up_axis here.
  (void)up_axis;
  rot[pelvis] = p[0].toRotationMatrix();
  for (int j = pelvis + 1; j < sk.size(); ++j) {
    const int par = sk.joints[j].parent;
    if (par < 0 || !below[par]) continue;
    below[j] = 1;
    const int k = pm.posture_of_joint[j];
    const Eigen::Matrix3d local = k >= 0 ? p[k].toRotationMatrix() : Eigen::Matrix3d::Identity();
    pos[j] = pos[par] + rot[par] * (sk.joints[j].offset * scale);
    rot[j] = rot[par] * local;
  }
  return pos;
}

ActionTrajectory action_trajectory(const Positions& pos, const PostureModel& pm, int pelvis,
                                   const std::vector<int>& effective_joints, int start, int end,
                                   int up_axis) {
  ActionTrajectory t;
  t.effective_joints = effective_joints;
  for (int j : effective_joints)
    if (std::find(t.distinct.begin(), t.distinct.end(), j) == t.distinct.end())
      t.distinct.push_back(j);
  start = std::max(0, start);
  end = std::min(pos.num_frames - 1, end);
  t.frames = std::max(0, end - start + 1);
  t.p.resize(static_cast<size_t>(t.frames) * t.distinct.size());
  auto frame_h = [&](int f) {
    const Eigen::Vector3d l =
        pm.left_thigh >= 0 ? pos.at(f, pm.left_thigh) : Eigen::Vector3d::Zero();
    const Eigen::Vector3d r =
        pm.right_thigh >= 0 ? pos.at(f, pm.right_thigh) : Eigen::Vector3d::Zero();
    return heading_frame(l, r, Eigen::Matrix3d::Identity(), up_axis);
  };
  const Eigen::Matrix3d h0 = t.frames > 0 ? frame_h(start) : Eigen::Matrix3d::Identity();
  for (int f = 0; f < t.frames; ++f) {
    const Eigen::Matrix3d h = frame_h(start + f);
    const Eigen::Vector3d pp = pos.at(start + f, pelvis);
    for (size_t e = 0; e < t.distinct.size(); ++e) {
      const int j = t.distinct[e];
      Eigen::Vector3d v;
      if (j == pelvis)
        v = h0.transpose() * (pp - pos.at(start, pelvis));
      else
        v = h.transpose() * (pos.at(start + f, j) - pp);
      t.p[f * t.distinct.size() + e] = v;
    }
  }
  return t;
}

double action_distance(const ActionTrajectory& a, const ActionTrajectory& b) {
  if (a.effective_joints != b.effective_joints) return kInf;
  if (a.frames == 0 || b.frames == 0) return a.frames == b.frames ? 0.0 : kInf;
  const ActionTrajectory& L = a.frames >= b.frames ? a : b;
  const ActionTrajectory& S = a.frames >= b.frames ? b : a;
  const size_t e = L.distinct.size();
  double sum = 0;
  for (int f = 0; f < L.frames; ++f) {
    // Linear time scaling of the shorter action onto the longer's frames.
    const double u = L.frames > 1 ? static_cast<double>(f) * (S.frames - 1) / (L.frames - 1) : 0.0;
    const int f0 = static_cast<int>(std::floor(u));
    const int f1 = std::min(S.frames - 1, f0 + 1);
    const double w = u - f0;
    for (size_t k = 0; k < e; ++k) {
      const Eigen::Vector3d ps = (1 - w) * S.p[f0 * e + k] + w * S.p[f1 * e + k];
      sum += (L.p[f * e + k] - ps).norm();
    }
  }
  return sum / L.frames;
}

// [SECTION] Graph indices

ConnectivityIndex connectivity_index(const std::vector<FatNode>& nodes,
                                     const std::vector<FatEdge>& edges, int min_edge_members) {
  ConnectivityIndex ci;
  for (const FatNode& n : nodes) ci.counted_nodes += n.intentional ? 1 : 0;
  for (const FatEdge& e : edges)
    if (static_cast<int>(e.actions.size()) >= min_edge_members) ++ci.counted_edges;
  ci.value = ci.counted_nodes > 0 ? static_cast<double>(ci.counted_edges) / ci.counted_nodes : 0.0;
  return ci;
}

StrategyIndex strategy_index(const Eigen::MatrixXi& c) {
  StrategyIndex s;
  const int n = static_cast<int>(c.rows());
  s.transitions = Eigen::MatrixXd::Zero(n, n);
  s.out_degree.assign(n, 0);
  s.entropy.assign(n, 0.0);
  const double total = c.cast<double>().sum();
  if (total > 0) s.transitions = c.cast<double>() / total;
  for (int i = 0; i < n; ++i) {
    double row = 0;
    for (int j = 0; j < n; ++j) {
      if (c(i, j) > 0) ++s.out_degree[i];
      row += c(i, j);
    }
    double h = 0;
    for (int j = 0; j < n && row > 0; ++j)
      if (c(i, j) > 0) {
        const double p = c(i, j) / row;
        h -= p * std::log2(p);
      }
    s.entropy[i] = h;
  }
  if (n == 0) return s;  // no graph: ASI 0, not infinite
  double mean = 0;
  for (int d : s.out_degree) mean += d;
  mean /= n;
  double var = 0;
  for (int d : s.out_degree) var += (d - mean) * (d - mean);
  s.out_degree_std = std::sqrt(var / n);
  if (s.out_degree_std < 1e-12) {
    s.asi_infinite = true;
    s.asi = kInf;
  } else {
    s.asi = 1.0 / s.out_degree_std;
  }
  return s;
}

// [SECTION] The whole analysis

namespace {

/// Gaussian smoothing of each joint's coordinates over time (sigma in frames), edges
/// renormalised.
Positions smooth(const Positions& in, double sigma) {
  if (!(sigma >= 0.3) || in.num_frames < 3) return in;
  // Radius 3 sigma, never wider than the take (beyond it the window is clipped anyway).
  const double radius = std::ceil(3 * sigma);
  const int r = radius >= in.num_frames ? in.num_frames : std::max(1, static_cast<int>(radius));
  std::vector<double> w(2 * r + 1);
  for (int k = -r; k <= r; ++k) w[k + r] = std::exp(-0.5 * k * k / (sigma * sigma));
  Positions out = in;
  const int n = in.num_frames, J = in.num_joints;
  for (int f = 0; f < n; ++f) {
    const int lo = std::max(0, f - r), hi = std::min(n - 1, f + r);
    double ws = 0;
    for (int g = lo; g <= hi; ++g) ws += w[g - f + r];
    for (int j = 0; j < J; ++j) {
      Eigen::Vector3d acc = Eigen::Vector3d::Zero();
      for (int g = lo; g <= hi; ++g) acc += w[g - f + r] * in.at(g, j);
      out.at(f, j) = acc / ws;
    }
  }
  return out;
}

std::vector<FrameRange> runs(const std::vector<uint8_t>& mask, int min_len) {
  std::vector<FrameRange> r;
  const int n = static_cast<int>(mask.size());
  for (int i = 0; i < n;) {
    if (!mask[i]) {
      ++i;
      continue;
    }
    int j = i;
    while (j + 1 < n && mask[j + 1]) ++j;
    if (j - i + 1 >= min_len) r.push_back({i, j});
    i = j + 1;
  }
  return r;
}

/// A duration in frames, rounded, within [0, n + 1]: durations are validated, frame rates
/// come from files, and the product never overflows an int.
int frames_of(double seconds, double fps, int n) {
  const double f = std::round(seconds * fps);
  if (!(f > 0)) return 0;
  return f > n + 1.0 ? n + 1 : static_cast<int>(f);
}

sim::Status check_range(const char* field, double v, double lo, double hi, const char* unit,
                        bool allow_auto) {
  if (allow_auto && v < 0 && std::isfinite(v)) return sim::Status::Ok();
  if (std::isfinite(v) && v >= lo && v <= hi) return sim::Status::Ok();
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s = %g%s%s is outside [%g, %g]%s%s%s", field, v,
                *unit ? " " : "", unit, lo, hi, *unit ? " " : "", unit,
                allow_auto ? " (or < 0 for the default)" : "");
  return sim::Status::Error(buf);
}

}  // namespace

sim::Status validate_boxing_options(const BoxingOptions& o) {
  const struct {
    const char* field;
    double v, lo, hi;
    const char* unit;
    bool allow_auto;
  } checks[] = {
      {"foot_height", o.foot_height, 0, 10, "m", true},
      {"foot_speed", o.foot_speed, 0, 100, "m/s", true},
      {"min_double_support", o.min_double_support, 0, kMaxBoxingDuration, "s", false},
      {"smoothing", o.smoothing, 0, kMaxBoxingSmoothing, "s", false},
      {"activity_k", o.activity_k, 1e-3, 1000, "", false},
      {"activity_min", o.activity_min, 0, kMaxBoxingDuration, "s", false},
      {"activity_merge_gap", o.activity_merge_gap, 0, kMaxBoxingDuration, "s", false},
      {"min_action", o.min_action, 0, kMaxBoxingDuration, "s", false},
      {"posture_threshold", o.posture_threshold, 0, 1e4, "rad", true},
      {"action_threshold", o.action_threshold, 0, 1e4, "m", true},
  };
  for (const auto& c : checks)
    if (sim::Status s = check_range(c.field, c.v, c.lo, c.hi, c.unit, c.allow_auto); !s) return s;
  if (o.up_axis < 0 || o.up_axis > 2)
    return sim::Status::Error("up_axis = " + std::to_string(o.up_axis) +
                              " must be 0 (X), 1 (Y) or 2 (Z)");
  if (o.min_edge_members < 1 || o.min_edge_members > 1000000)
    return sim::Status::Error("min_edge_members = " + std::to_string(o.min_edge_members) +
                              " is outside [1, 1000000]");
  return sim::Status::Ok();
}

sim::Status analyze_boxing(const Motion& m, const BoxingOptions& o, BoxingAnalysis* out) {
  *out = BoxingAnalysis();
  const auto t_all = Clock::now();
  if (sim::Status s = validate_boxing_options(o); !s)
    return sim::Status::Error("boxing options: " + s.message());
  if (m.num_frames < 3)
    return sim::Status::Error(m.source + ": boxing analysis needs at least 3 frames, found " +
                              std::to_string(m.num_frames));
  if (sim::Status s = find_joint_roles(m.skeleton, &out->roles, o.roles); !s)
    return sim::Status::Error(m.source + ": " + s.message());
  const Skeleton& sk = m.skeleton;
  const JointRoles& roles = out->roles;
  out->posture_model = PostureModel::build(sk, roles);
  const PostureModel& pm = out->posture_model;
  const double fps = m.fps();
  out->fps = fps;
  const int n = m.num_frames;
  out->frames = n;
  out->options = resolve_options(o, fps, body_height_m(m, out->roles), pm.size());
  const ResolvedOptions& ro = out->options;
  const int up = o.up_axis;

  // Limbs: a role joint's chain up to (excluding) the nearest branching ancestor, plus its
  // descendants, reports as that role joint; everything else as the pelvis.
  {
    std::vector<int> kids(sk.size(), 0);
    for (const Joint& j : sk.joints)
      if (j.parent >= 0 && !j.end_site) ++kids[j.parent];
    out->limb_of_joint.assign(sk.size(), roles.pelvis);
    for (int role :
         {roles.left_hand, roles.right_hand, roles.left_foot, roles.right_foot, roles.head}) {
      if (role < 0) continue;
      for (int j = role; j >= 0 && j != roles.pelvis; j = sk.joints[j].parent) {
        out->limb_of_joint[j] = role;
        const int p = sk.joints[j].parent;
        if (p < 0 || kids[p] >= 2) break;
      }
      for (int j = role + 1; j < sk.size(); ++j)
        if (sk.joints[j].parent >= 0 && out->limb_of_joint[sk.joints[j].parent] == role)
          out->limb_of_joint[j] = role;
    }
    if (!o.limb_effective_joints)
      for (int j = 0; j < sk.size(); ++j) out->limb_of_joint[j] = j;
  }

  // Forward kinematics + postures.
  auto t0 = Clock::now();
  Positions pos;
  pos.num_frames = n;
  pos.num_joints = sk.size();
  pos.p.resize(static_cast<size_t>(n) * sk.size());
  out->postures.resize(n);
  {
    std::vector<Eigen::Vector3d> p;
    std::vector<Eigen::Matrix3d> rot;
    for (int f = 0; f < n; ++f) {
      forward_kinematics(sk, m.frame(f), m.unit_to_metre, &p, &rot);
      std::copy(p.begin(), p.end(), pos.p.begin() + static_cast<size_t>(f) * sk.size());
      Posture& q = out->postures[f];
      q.resize(pm.size());
      const Eigen::Matrix3d h = heading_frame(
          pm.left_thigh >= 0 ? p[pm.left_thigh] : Eigen::Vector3d::Zero(),
          pm.right_thigh >= 0 ? p[pm.right_thigh] : Eigen::Vector3d::Zero(), rot[roles.pelvis], up);
      q[0] = Eigen::Quaterniond(Eigen::Matrix3d(h.transpose() * rot[roles.pelvis]));
      for (int k = 1; k < pm.size(); ++k)
        q[k] = Eigen::Quaterniond(local_rotation(sk.joints[pm.joints[k]], m.frame(f)));
      for (auto& qq : q) qq.normalize();
    }
  }
  out->times.fk = seconds_since(t0);

  // Signals.
  t0 = Clock::now();
  const Positions sp = smooth(pos, o.smoothing * fps);
  std::vector<int> energy_joints;
  for (int j = 0; j < sk.size(); ++j)
    if (!sk.joints[j].end_site && (pm.posture_of_joint[j] >= 0)) energy_joints.push_back(j);
  auto accel = [&](int f, int j) -> Eigen::Vector3d {
    const int a = std::max(0, f - 1), b = std::min(n - 1, f + 1);
    const int c = std::clamp(f, 1, n - 2);
    (void)a;
    (void)b;
    return (sp.at(c + 1, j) - 2 * sp.at(c, j) + sp.at(c - 1, j)) * fps * fps;
  };
  auto speed = [&](int f, int j) {
    const int a = std::max(0, f - 1), b = std::min(n - 1, f + 1);
    return (sp.at(b, j) - sp.at(a, j)).norm() * fps / std::max(1, b - a);
  };
  out->energy.resize(n);
  for (int f = 0; f < n; ++f) {
    double e = 0;
    for (int j : energy_joints) e += accel(f, j).squaredNorm();
    out->energy[f] = e;
  }
  const double med = median_of(out->energy);
  std::vector<double> dev(n);
  for (int f = 0; f < n; ++f) dev[f] = std::abs(out->energy[f] - med);
  const double sigma = 1.4826 * median_of(dev);
  out->activity_threshold = med + o.activity_k * sigma;
  const double low_threshold = med + 0.5 * o.activity_k * sigma;
  // Feet.
  auto low_point = [&](int f, int foot, int toe, double* h, double* v) {
    const double hf = sp.at(f, foot)[up];
    const double ht = toe >= 0 ? sp.at(f, toe)[up] : hf;
    if (ht < hf)
      *h = ht, *v = speed(f, toe);
    else
      *h = hf, *v = speed(f, foot);
  };
  std::vector<double> lh(n), rh(n), lv(n), rv(n), lows(n);
  for (int f = 0; f < n; ++f) {
    low_point(f, roles.left_foot, roles.left_toe, &lh[f], &lv[f]);
    low_point(f, roles.right_foot, roles.right_toe, &rh[f], &rv[f]);
    lows[f] = std::min(lh[f], rh[f]);
  }
  const double floor_h = percentile_of(lows, 0.02);
  out->left_height.resize(n);
  out->right_height.resize(n);
  out->left_contact.resize(n);
  out->right_contact.resize(n);
  out->double_support.resize(n);
  for (int f = 0; f < n; ++f) {
    out->left_height[f] = lh[f] - floor_h;
    out->right_height[f] = rh[f] - floor_h;
    out->left_contact[f] = out->left_height[f] < ro.foot_height && lv[f] < ro.foot_speed;
    out->right_contact[f] = out->right_height[f] < ro.foot_height && rv[f] < ro.foot_speed;
    out->double_support[f] = out->left_contact[f] && out->right_contact[f];
  }
  out->times.signals = seconds_since(t0);

  // Segmentation.
  t0 = Clock::now();
  const int min_ds = std::max(1, frames_of(o.min_double_support, fps, n));
  const std::vector<FrameRange> foot_ds = runs(out->double_support, min_ds);
  for (size_t i = 0; i + 1 < foot_ds.size(); ++i)
    out->movement_segments.push_back({foot_ds[i].end, foot_ds[i + 1].start});
  // Activity segments with hysteresis, merge, minimum length.
  {
    std::vector<uint8_t> above(n), grown(n, 0);
    for (int f = 0; f < n; ++f) above[f] = out->energy[f] > out->activity_threshold;
    for (const FrameRange& r : runs(above, 1)) {
      int a = r.start, b = r.end;
      while (a > 0 && out->energy[a - 1] > low_threshold) --a;
      while (b + 1 < n && out->energy[b + 1] > low_threshold) ++b;
      for (int f = a; f <= b; ++f) grown[f] = 1;
    }
    std::vector<FrameRange> segs = runs(grown, 1);
    const int gap = frames_of(o.activity_merge_gap, fps, n);
    std::vector<FrameRange> merged;
    for (const FrameRange& s : segs) {
      if (!merged.empty() && s.start - merged.back().end - 1 < gap)
        merged.back().end = s.end;
      else
        merged.push_back(s);
    }
    const int min_len = std::max(1, frames_of(o.activity_min, fps, n));
    for (const FrameRange& s : merged) {
      if (s.end - s.start + 1 < min_len) continue;
      ActivitySegment a;
      a.start = s.start;
      a.end = s.end;
      double best = -1;
      for (int j : energy_joints) {
        double sum = 0;
        for (int f = s.start; f <= s.end; ++f) sum += accel(f, j).squaredNorm();
        if (sum > best) best = sum, a.effective_joint = j;
      }
      a.effective_joint = out->limb_of_joint[a.effective_joint];
      for (int f = s.start; f <= s.end; ++f)
        if (out->energy[f] > a.peak_energy) a.peak_energy = out->energy[f], a.peak_frame = f;
      out->activities.push_back(a);
    }
  }
  std::vector<uint8_t> active(n, 0);
  for (const ActivitySegment& a : out->activities)
    for (int f = a.start; f <= a.end; ++f) active[f] = 1;
  {
    std::vector<uint8_t> quiet_ds(n);
    for (int f = 0; f < n; ++f) quiet_ds[f] = out->double_support[f] && !active[f];
    out->double_support_states = runs(quiet_ds, min_ds);
  }
  const auto& states = out->double_support_states;
  const int min_action = frames_of(o.min_action, fps, n);
  size_t next_act = 0;
  for (size_t i = 0; i + 1 < states.size(); ++i) {
    Action a;
    a.start = states[i].end;
    a.end = states[i + 1].start;
    while (next_act < out->activities.size() && out->activities[next_act].end < a.start) ++next_act;
    for (size_t k = next_act; k < out->activities.size() && out->activities[k].start <= a.end; ++k)
      a.activities.push_back(static_cast<int>(k));
    bool crosses_ds = false;
    for (const FrameRange& r : foot_ds)
      if (r.start > a.start && r.end < a.end) crosses_ds = true;
    if (a.activities.empty()) {
      a.kind = 1;
      if (a.end - a.start < min_action) {
        ++out->dropped_short_actions;
        continue;
      }
      a.effective_joints = {roles.pelvis};
    } else {
      a.kind = (a.activities.size() > 1 || crosses_ds) ? 3 : 2;
      for (int k : a.activities) a.effective_joints.push_back(out->activities[k].effective_joint);
    }
    double best = -1;
    for (int f = a.start; f <= a.end; ++f)
      if (out->energy[f] > best) best = out->energy[f], a.peak_frame = f;
    out->actions.push_back(std::move(a));
  }
  out->times.segmentation = seconds_since(t0);

  // Fat Nodes.
  t0 = Clock::now();
  const int na = static_cast<int>(out->actions.size());
  {
    std::vector<Posture> items;
    items.reserve(2 * na);
    for (const Action& a : out->actions) {
      items.push_back(out->postures[a.start]);
      items.push_back(out->postures[a.end]);
    }
    std::vector<Posture> means;
    const std::vector<int> assign = grow_kmeans_postures(items, ro.posture_threshold, &means);
    out->nodes.resize(means.size());
    for (size_t c = 0; c < means.size(); ++c) out->nodes[c].mean = means[c];
    for (int i = 0; i < 2 * na; ++i) out->nodes[assign[i]].postures.push_back(i);
    for (int k = 0; k < na; ++k) {
      out->actions[k].start_node = assign[2 * k];
      out->actions[k].end_node = assign[2 * k + 1];
    }
    for (FatNode& node : out->nodes) {
      std::vector<int> acts;
      for (int i : node.postures) acts.push_back(i / 2);
      std::sort(acts.begin(), acts.end());
      node.actions = static_cast<int>(std::unique(acts.begin(), acts.end()) - acts.begin());
      node.intentional = node.actions > 1;
    }
  }
  out->times.fat_nodes = seconds_since(t0);

  // Fat Edges: per (start node, end node, effective-joint sequence), k-medoids on the action
  // distance.
  t0 = Clock::now();
  std::vector<ActionTrajectory> traj(na);
  for (int k = 0; k < na; ++k)
    traj[k] = action_trajectory(pos, pm, roles.pelvis, out->actions[k].effective_joints,
                                out->actions[k].start, out->actions[k].end, up);
  Eigen::MatrixXd dist(na, na);
  for (int i = 0; i < na; ++i) {
    dist(i, i) = 0;
    for (int j = i + 1; j < na; ++j) dist(i, j) = dist(j, i) = action_distance(traj[i], traj[j]);
  }
  {
    std::map<std::tuple<int, int, std::vector<int>>, std::vector<int>> by_key;
    for (int k = 0; k < na; ++k)
      by_key[{out->actions[k].start_node, out->actions[k].end_node,
              out->actions[k].effective_joints}]
          .push_back(k);
    for (const auto& [key, members] : by_key) {
      const int g = static_cast<int>(members.size());
      Eigen::MatrixXd d(g, g);
      for (int i = 0; i < g; ++i)
        for (int j = 0; j < g; ++j) d(i, j) = dist(members[i], members[j]);
      const std::vector<int> assign = grow_kmedoids(d, ro.action_threshold);
      const int k_clusters =
          assign.empty() ? 0 : *std::max_element(assign.begin(), assign.end()) + 1;
      const size_t base = out->edges.size();
      for (int c = 0; c < k_clusters; ++c) {
        FatEdge e;
        e.from = std::get<0>(key);
        e.to = std::get<1>(key);
        e.effective_joints = std::get<2>(key);
        out->edges.push_back(e);
      }
      for (int i = 0; i < g; ++i) {
        out->edges[base + assign[i]].actions.push_back(members[i]);
        out->actions[members[i]].fat_edge = static_cast<int>(base + assign[i]);
      }
    }
  }
  out->ci = connectivity_index(out->nodes, out->edges, o.min_edge_members);
  out->times.fat_edges = seconds_since(t0);

  // Action-based graph.
  t0 = Clock::now();
  {
    std::vector<int> medoids;
    const std::vector<int> assign = grow_kmedoids(dist, ro.action_threshold, &medoids);
    out->groups.resize(medoids.size());
    for (size_t c = 0; c < medoids.size(); ++c) {
      out->groups[c].medoid = medoids[c];
      out->groups[c].effective_joints = out->actions[medoids[c]].effective_joints;
    }
    for (int k = 0; k < na; ++k) {
      out->actions[k].group = assign[k];
      out->groups[assign[k]].actions.push_back(k);
    }
    const int ng = static_cast<int>(out->groups.size());
    out->counts = Eigen::MatrixXi::Zero(ng, ng);
    for (int k = 0; k + 1 < na; ++k)
      ++out->counts(out->actions[k].group, out->actions[k + 1].group);
    out->strategy = strategy_index(out->counts);
  }
  out->times.groups = seconds_since(t0);
  out->times.total = seconds_since(t_all);
  return sim::Status::Ok();
}

}  // namespace mocap
