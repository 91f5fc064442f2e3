// adapt.cpp - interaction adaptation around the solver (adapt.h): target skeletons, BVH output
// with rotations recomputed from the new positions, metrics against the naive baseline.
#include "mocap/adapt.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

namespace mocap::interaction {
namespace {

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Euler angles (degrees) of R for three rotation channels composed in order, the solution (of
// the two) closest to `near` after unwrapping each angle by whole turns.
bool euler_near(const Eigen::Matrix3d& R, const int axes[3], const double near[3], double out[3]) {
  if (axes[0] == axes[1] || axes[1] == axes[2] || axes[0] == axes[2]) return false;
  const Eigen::Vector3d e = R.eulerAngles(axes[0], axes[1], axes[2]) * (180.0 / M_PI);
  const double cand[2][3] = {{e[0], e[1], e[2]}, {e[0] + 180, 180 - e[1], e[2] + 180}};
  double best = std::numeric_limits<double>::infinity();
  out[0] = out[1] = out[2] = 0;
  for (const auto& c : cand) {
    double v[3], cost = 0;
    for (int k = 0; k < 3; ++k) {
      v[k] = c[k] + 360.0 * std::round((near[k] - c[k]) / 360.0);
      cost += std::abs(v[k] - near[k]);
    }
    if (cost < best) {
      best = cost;
      std::copy(v, v + 3, out);
    }
  }
  return std::isfinite(out[0]) && std::isfinite(out[1]) && std::isfinite(out[2]);
}

// Rotation taking the vectors v (weighted) onto the directions of u, least squares (Kabsch);
// the shortest rotation for a single vector.
Eigen::Matrix3d fit_rotation(const std::vector<Vec3>& v, const std::vector<Vec3>& u,
                             const std::vector<double>& w) {
  if (v.size() == 1) {
    if (v[0].norm() < 1e-12 || u[0].norm() < 1e-12) return Eigen::Matrix3d::Identity();
    return Eigen::Quaterniond::FromTwoVectors(v[0], u[0]).toRotationMatrix();
  }
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (size_t k = 0; k < v.size(); ++k) H += w[k] * v[k] * u[k].transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (V * U.transpose()).determinant() < 0 ? -1 : 1;
  Eigen::Matrix3d R = V * D * U.transpose();
  return R.allFinite() ? R : Eigen::Matrix3d::Identity();
}

}  // namespace

sim::Status target_bone_scales(const Skeleton& s, const std::vector<Pose>& poses,
                               const std::vector<double>& target_lengths,
                               std::vector<double>* out) {
  out->clear();
  if (target_lengths.size() != s.bones.size())
    return sim::Status::Error("target skeleton: " + std::to_string(target_lengths.size()) +
                              " bone lengths for a skeleton of " + std::to_string(s.bones.size()) +
                              " bones");
  if (poses.empty()) return sim::Status::Error("target skeleton: the motion has no frames");
  for (size_t b = 0; b < s.bones.size(); ++b) {
    std::vector<double> len;
    for (const Pose& p : poses) len.push_back((p[s.bones[b][1]] - p[s.bones[b][0]]).norm());
    const double med = median_of(len);
    const std::string name = s.joints[s.bones[b][0]] + "-" + s.joints[s.bones[b][1]];
    if (!(target_lengths[b] > 0) || !std::isfinite(target_lengths[b]))
      return sim::Status::Error("target skeleton: bone " + name + " has length " +
                                std::to_string(target_lengths[b]) + " m (expected > 0)");
    if (!(med > 1e-6))
      return sim::Status::Error("bone " + name +
                                " has zero length in the motion; it cannot be scaled");
    out->push_back(target_lengths[b] / med);
  }
  return sim::Status::Ok();
}

std::vector<double> bvh_rest_bone_lengths(const mocap::Skeleton& bvh, double unit_to_metre,
                                          const Skeleton& s, const std::vector<int>& joints) {
  // Rest pose from the offsets (not from zero channels: files that store offsets in position
  // channels, as Bandai-Namco's do, would collapse).
  std::vector<Vec3> rest(bvh.size(), Vec3::Zero());
  for (int j = 0; j < bvh.size(); ++j) {
    const int p = bvh.joints[j].parent;
    rest[j] = (p >= 0 ? rest[p] : Vec3::Zero()) + unit_to_metre * bvh.joints[j].offset;
  }
  std::vector<double> out;
  for (const auto& b : s.bones) out.push_back((rest[joints[b[1]]] - rest[joints[b[0]]]).norm());
  return out;
}

std::vector<std::array<int, 2>> bvh_rigid_pairs(const mocap::Skeleton& bvh, const Skeleton& s,
                                                const std::vector<int>& joints) {
  std::vector<int> mapped(bvh.size(), -1);
  for (size_t k = 0; k < joints.size(); ++k)
    if (joints[k] >= 0 && joints[k] < bvh.size()) mapped[joints[k]] = static_cast<int>(k);
  std::vector<std::array<int, 2>> out;
  for (int p = 0; p < bvh.size(); ++p) {
    if (mapped[p] < 0) continue;
    std::vector<int> kids;
    for (int c = 0; c < bvh.size(); ++c)
      if (bvh.joints[c].parent == p && mapped[c] >= 0) kids.push_back(mapped[c]);
    for (size_t i = 0; i < kids.size(); ++i)
      for (size_t j = i + 1; j < kids.size(); ++j) out.push_back({kids[i], kids[j]});
  }
  (void)s;
  return out;
}

sim::Status adapted_bvh(const mocap::Motion& original, const Skeleton& s,
                        const std::vector<int>& joints, const std::vector<Pose>& poses,
                        const std::vector<double>& bone_scale, mocap::Motion* out,
                        double* max_error_m) {
  const mocap::Skeleton& bs = original.skeleton;
  const int n = bs.size();
  if (joints.size() != s.joints.size() || joints.empty())
    return sim::Status::Error(original.source + ": joint map does not match the pair skeleton");
  if (joints[0] != 0 || bs.joints[0].parent != -1)
    return sim::Status::Error(original.source + ": BVH output needs the pelvis (" +
                              (joints[0] >= 0 && joints[0] < n ? bs.joints[joints[0]].name : "?") +
                              ") to be the BVH root");
  if (static_cast<int>(poses.size()) > original.num_frames)
    return sim::Status::Error(original.source + ": " + std::to_string(poses.size()) +
                              " adapted frames for a motion of " +
                              std::to_string(original.num_frames));
  if (bone_scale.size() != s.bones.size())
    return sim::Status::Error(original.source + ": bone scales do not match the skeleton's bones");
  std::vector<int> mapped(n, -1);
  for (size_t k = 0; k < joints.size(); ++k) mapped[joints[k]] = static_cast<int>(k);
  std::vector<int> bone_of(s.joints.size(), -1);  // bone ending at each pair joint
  for (size_t b = 0; b < s.bones.size(); ++b) bone_of[s.bones[b][1]] = static_cast<int>(b);
  std::vector<std::vector<int>> kids(n);
  for (int j = 1; j < n; ++j)
    if (bs.joints[j].parent >= 0) kids[bs.joints[j].parent].push_back(j);
  // Nearest mapped strict descendants of each joint (pair joint, direct child?).
  std::vector<std::vector<std::pair<int, bool>>> targets(n);
  for (int j = n - 1; j >= 0; --j)
    for (int c : kids[j]) {
      if (mapped[c] >= 0)
        targets[j].push_back({mapped[c], true});
      else
        for (const auto& t : targets[c]) targets[j].push_back({t.first, false});
    }
  double mean_scale = 0;
  for (double v : bone_scale) mean_scale += v / bone_scale.size();
  // Offset scale of each joint: the bone its offset lies on.
  std::vector<double> oscale(n, mean_scale);
  for (int j = 1; j < n; ++j) {
    int pj = mapped[j];
    if (pj < 0 && !targets[j].empty()) pj = targets[j][0].first;
    if (pj >= 0 && bone_of[pj] >= 0) {
      oscale[j] = bone_scale[bone_of[pj]];
    } else {  // beyond the last mapped joint: the bone ending at the nearest mapped ancestor
      int a = bs.joints[j].parent;
      while (a >= 0 && mapped[a] < 0) a = bs.joints[a].parent;
      if (a >= 0 && bone_of[mapped[a]] >= 0) oscale[j] = bone_scale[bone_of[mapped[a]]];
    }
  }
  *out = original;
  out->num_frames = static_cast<int>(poses.size());
  out->values.assign(static_cast<size_t>(out->num_frames) * bs.num_channels, 0.0);
  out->warnings.clear();
  for (int j = 1; j < n; ++j) out->skeleton.joints[j].offset *= oscale[j];
  const double u = original.unit_to_metre;
  std::vector<Eigen::Vector3d> Xo;
  std::vector<Eigen::Matrix3d> Wo;
  std::vector<Vec3> Xs(n), Xn(n);
  std::vector<Eigen::Matrix3d> Wn(n), D(n);
  for (int f = 0; f < out->num_frames; ++f) {
    const double* in = original.frame(f);
    double* vals = out->frame(f);
    std::copy(in, in + bs.num_channels, vals);
    forward_kinematics(bs, in, u, &Xo, &Wo);
    for (int j = 0; j < n; ++j) {
      const int p = bs.joints[j].parent;
      const Vec3 t = local_translation(bs.joints[j], in) * u;
      Xs[j] = p < 0 ? Vec3(Xo[j]) : Vec3(Xs[p] + Wo[p] * (oscale[j] * t));
    }
    for (int j = 0; j < n; ++j) {
      const int p = bs.joints[j].parent;
      const Eigen::Matrix3d Dp = p < 0 ? Eigen::Matrix3d::Identity() : D[p];
      if (p < 0)
        Xn[j] = mapped[j] >= 0 ? poses[f][mapped[j]] : Vec3(Xo[j]);
      else
        Xn[j] = Xn[p] + Wn[p] * (oscale[j] * local_translation(bs.joints[j], in) * u);
      if (targets[j].empty() || bs.joints[j].end_site) {
        D[j] = Dp;
      } else {
        std::vector<Vec3> v, w3;
        std::vector<double> w;
        for (const auto& [t, direct] : targets[j]) {
          v.push_back(Dp * (Xs[joints[t]] - Xs[j]));
          w3.push_back(poses[f][t] - Xn[j]);
          w.push_back(direct ? 1e6 : 1.0);
        }
        D[j] = fit_rotation(v, w3, w) * Dp;
      }
      Wn[j] = D[j] * Wo[j];
    }
    // Channels: root position from the pelvis, other position channels scaled like the
    // offsets they store, rotations from the new local orientations.
    for (int j = 0; j < n; ++j) {
      const mocap::Joint& jt = bs.joints[j];
      const int p = jt.parent;
      int axes[3], idx[3], nrot = 0;
      for (size_t c = 0; c < jt.channels.size(); ++c) {
        const int ch = static_cast<int>(jt.channels[c]);
        const int at = jt.first_channel + static_cast<int>(c);
        if (ch <= 2) {
          vals[at] = p < 0 ? Xn[j][ch] / u : in[at] * oscale[j];
        } else if (nrot < 3) {
          axes[nrot] = ch - 3;
          idx[nrot++] = at;
        }
      }
      if (nrot != 3) continue;  // fewer rotation channels: kept as recorded
      const Eigen::Matrix3d L = p < 0 ? Wn[j] : Eigen::Matrix3d(Wn[p].transpose() * Wn[j]);
      const double near[3] = {in[idx[0]], in[idx[1]], in[idx[2]]};
      double e[3] = {0, 0, 0};
      if (euler_near(L, axes, near, e))
        for (int k = 0; k < 3; ++k) vals[idx[k]] = e[k];
    }
    for (int k = 0; k < bs.num_channels; ++k)
      if (!std::isfinite(vals[k]))
        return sim::Status::Error(original.source + ": frame " + std::to_string(f) +
                                  ": non-finite channel in the adapted BVH");
  }
  if (max_error_m) {
    double err = 0;
    std::vector<Eigen::Vector3d> X;
    for (int f = 0; f < out->num_frames; ++f) {
      forward_kinematics(out->skeleton, out->frame(f), u, &X);
      for (size_t k = 0; k < joints.size(); ++k)
        err = std::max(err, (X[joints[k]] - poses[f][k]).norm());
    }
    *max_error_m = err;
  }
  return sim::Status::Ok();
}

sim::Status bvh_pair_for_adapt(mocap::Motion a, mocap::Motion b, BvhPairInput* out,
                               std::vector<std::string>* warnings) {
  *out = BvhPairInput{};
  const std::string both = a.source + " + " + b.source;
  if (a.num_frames < 1) return sim::Status::Error(a.source + ": no frames");
  if (b.num_frames < 1) return sim::Status::Error(b.source + ": no frames");
  if (std::abs(a.fps() - b.fps()) > 1e-6 * std::max(a.fps(), b.fps())) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  ": frame rates differ (%.6g Hz vs %.6g Hz); adaptation writes one BVH per "
                  "person with its own frames, so both must have the same rate (resample one)",
                  a.fps(), b.fps());
    return sim::Status::Error(both + buf);
  }
  if (a.num_frames != b.num_frames)
    return sim::Status::Error(both + ": frame counts differ (" + std::to_string(a.num_frames) +
                              " vs " + std::to_string(b.num_frames) +
                              "); adaptation needs the two people frame by frame (cut both to the "
                              "same frames)");
  sim::Status s = pair_from_bvh(a, b, &out->pair, warnings);
  if (!s) return s;
  s = bvh_pair_skeleton(a.skeleton, b.skeleton, a.source, b.source, &out->pair.skeleton,
                        &out->joints_a, &out->joints_b);
  if (!s) return s;
  for (int who = 0; who < 2; ++who) {
    const mocap::Motion& m = who ? b : a;
    const int root = who ? out->joints_b[0] : out->joints_a[0];
    if (root != 0 || m.skeleton.joints[0].parent != -1)
      return sim::Status::Error(m.source + ": the pelvis (" + m.skeleton.joints[root].name +
                                ") must be the BVH root for adaptation (the root position is "
                                "rewritten from it)");
  }
  out->a = std::move(a);
  out->b = std::move(b);
  return sim::Status::Ok();
}

sim::Status load_bvh_pair_for_adapt(const std::string& path_a, const std::string& path_b,
                                    BvhPairInput* out, std::vector<std::string>* warnings) {
  mocap::Motion a, b;
  sim::Status s = load_bvh(path_a, &a);
  if (!s) return s;
  s = load_bvh(path_b, &b);
  if (!s) return s;
  return bvh_pair_for_adapt(std::move(a), std::move(b), out, warnings);
}

sim::Status target_skeleton_scales(const BvhPairInput& in, bool person_b,
                                   const mocap::Motion& target, std::vector<double>* out) {
  const mocap::Motion& src = person_b ? in.b : in.a;
  Skeleton st;
  std::vector<int> js, jt;
  sim::Status s =
      bvh_pair_skeleton(src.skeleton, target.skeleton, src.source, target.source, &st, &js, &jt);
  if (!s) return s;
  const Skeleton& sk = in.pair.skeleton;
  std::vector<int> map(sk.joints.size(), -1);
  for (size_t k = 0; k < sk.joints.size(); ++k) {
    const int t = st.joint_index(sk.joints[k]);
    if (t < 0)
      return sim::Status::Error(target.source + ": the target skeleton has no joint for the " +
                                sk.joints[k] + " (the motion's skeleton uses it)");
    map[k] = jt[t];
  }
  const std::vector<double> len =
      bvh_rest_bone_lengths(target.skeleton, target.unit_to_metre, sk, map);
  return target_bone_scales(sk, person_b ? in.pair.b : in.pair.a, len, out);
}

// [SECTION] Metrics

double AdaptMetrics::worst_baseline_error() const {
  double w = 0;
  for (const auto& c : contacts) w = std::max(w, c.baseline_error);
  return w;
}
double AdaptMetrics::worst_adapted_error() const {
  double w = 0;
  for (const auto& c : contacts) w = std::max(w, c.adapted_error);
  return w;
}

AdaptMetrics adapt_metrics(const PairMotion& original, const AdaptResult& r, const AdaptOptions& o,
                           int contacts) {
  AdaptMetrics mt;
  const Skeleton& sk = original.skeleton;
  const int nf = original.frames();
  const int nj = static_cast<int>(sk.joints.size());
  const double mean_size = 0.5 * (r.size[0] + r.size[1]);
  // Bone-length errors against the per-frame targets.
  const PairMotion* mo[2] = {&r.baseline, &r.motion};
  for (int k = 0; k < 2; ++k)
    for (int p = 0; p < 2; ++p)
      for (int f = 0; f < nf && f < static_cast<int>(r.bone_length[p].size()); ++f)
        for (size_t b = 0; b < sk.bones.size(); ++b) {
          const Pose& po = p ? mo[k]->b[f] : mo[k]->a[f];
          const double len = (po[sk.bones[b][1]] - po[sk.bones[b][0]]).norm();
          mt.bone_error_mm[k] =
              std::max(mt.bone_error_mm[k], 1000 * std::abs(len - r.bone_length[p][f][b]));
        }
  // Closest A-B joint pairs of the original by mean distance.
  std::vector<std::pair<double, std::array<int, 2>>> pairs;
  for (int i = 0; i < nj; ++i)
    for (int j = 0; j < nj; ++j) {
      double s = 0;
      for (int f = 0; f < nf; ++f) s += (original.a[f][i] - original.b[f][j]).norm();
      pairs.push_back({s / std::max(nf, 1), {i, j}});
    }
  std::sort(pairs.begin(), pairs.end());
  for (int k = 0; k < contacts && k < static_cast<int>(pairs.size()); ++k) {
    ContactTrack c;
    c.joint_a = pairs[k].second[0];
    c.joint_b = pairs[k].second[1];
    double ref_sum = 0, eb = 0, ea = 0;
    for (int f = 0; f < nf; ++f) {
      const double ref = mean_size * (original.a[f][c.joint_a] - original.b[f][c.joint_b]).norm();
      const double db = (r.baseline.a[f][c.joint_a] - r.baseline.b[f][c.joint_b]).norm();
      const double da = (r.motion.a[f][c.joint_a] - r.motion.b[f][c.joint_b]).norm();
      c.reference.push_back(ref);
      c.baseline.push_back(db);
      c.adapted.push_back(da);
      ref_sum += ref;
      eb += std::abs(db - ref);
      ea += std::abs(da - ref);
    }
    ref_sum = std::max(ref_sum, 1e-9);
    c.baseline_error = eb / ref_sum;
    c.adapted_error = ea / ref_sum;
    mt.contacts.push_back(std::move(c));
  }
  // Penetration: closest A-B point pair (joints and bone points) below the threshold.
  const double thr = o.penetration_distance * mean_size;
  auto min_dist = [&](const Pose& a, const Pose& b, double scale) {
    std::vector<Vec3> pa, pb;
    std::vector<BodyPart> la, lb;
    sample_points(a, sk, o.mesh, &pa, &la);
    sample_points(b, sk, o.mesh, &pb, &lb);
    double d = std::numeric_limits<double>::infinity();
    for (const Vec3& x : pa)
      for (const Vec3& y : pb) d = std::min(d, (x - y).norm());
    return d * scale;
  };
  for (int f = 0; f < nf; ++f) {
    const bool po = min_dist(original.a[f], original.b[f], mean_size) < thr;
    const bool pbase = min_dist(r.baseline.a[f], r.baseline.b[f], 1) < thr;
    const bool pad = min_dist(r.motion.a[f], r.motion.b[f], 1) < thr;
    mt.penetration_frames[0] += po;
    mt.penetration_frames[1] += pbase;
    mt.penetration_frames[2] += pad;
    mt.new_penetration_frames[0] += pbase && !po;
    mt.new_penetration_frames[1] += pad && !po;
  }
  // Jerk: third differences of every joint, times fps^3.
  const PairMotion* all[3] = {&original, &r.baseline, &r.motion};
  for (int k = 0; k < 3; ++k) {
    double s = 0;
    long cnt = 0;
    for (int f = 3; f < nf; ++f)
      for (int p = 0; p < 2; ++p) {
        const std::vector<Pose>& v = p ? all[k]->b : all[k]->a;
        for (int j = 0; j < nj; ++j) {
          s += (v[f][j] - 3 * v[f - 1][j] + 3 * v[f - 2][j] - v[f - 3][j]).norm();
          ++cnt;
        }
      }
    mt.jerk[k] = cnt ? s / cnt * std::pow(original.fps, 3) : 0.0;
  }
  return mt;
}

}  // namespace mocap::interaction
