// interaction_bvh.cpp - two-person input from a pair of BVH files (see interaction.h:
// bvh_pair_skeleton, pair_from_bvh, load_bvh_pair).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "mocap/interaction.h"

namespace mocap::interaction {
namespace {

// One joint of the BVH pair skeleton: its name, body part, parent (index in this table, -1 for
// none) and the BVH joint names tried for it in order (matched with Skeleton::find_loose, which
// ignores case, '_', '-', ' ' and prefixes like "mixamorig:").
struct RoleDef {
  const char* name;
  BodyPart part;
  int parent;
  std::vector<const char*> names;
  bool required;
};

const std::vector<RoleDef>& role_table() {
  static const std::vector<RoleDef> t = {
      {"pelvis", BodyPart::Torso, -1, {"Hips", "Pelvis", "Hip", "Root", "joint_Root"}, true},
      {"chest",
       BodyPart::Torso,
       0,
       {"Chest", "Spine2", "Spine1", "UpperChest", "Spine", "Ab", "Abdomen", "LowerBack"},
       false},
      {"neck", BodyPart::Head, 1, {"Neck", "Neck1", "UpperNeck"}, false},
      {"head", BodyPart::Head, 2, {"Head"}, true},
      {"right_shoulder",
       BodyPart::RightArm,
       1,
       {"RightArm", "RightUpperArm", "UpperArm_R", "Arm_R", "RightShoulder", "Shoulder_R", "rShldr",
        "R_Shoulder"},
       false},
      {"right_elbow",
       BodyPart::RightArm,
       4,
       {"RightForeArm", "RightLowerArm", "LowerArm_R", "ForeArm_R", "RightElbow", "Elbow_R",
        "rForeArm", "R_Elbow"},
       false},
      {"right_hand",
       BodyPart::RightHand,
       5,
       {"RightHand", "Hand_R", "RightWrist", "Wrist_R", "rHand", "R_Wrist", "R_Hand"},
       true},
      {"left_shoulder",
       BodyPart::LeftArm,
       1,
       {"LeftArm", "LeftUpperArm", "UpperArm_L", "Arm_L", "LeftShoulder", "Shoulder_L", "lShldr",
        "L_Shoulder"},
       false},
      {"left_elbow",
       BodyPart::LeftArm,
       7,
       {"LeftForeArm", "LeftLowerArm", "LowerArm_L", "ForeArm_L", "LeftElbow", "Elbow_L",
        "lForeArm", "L_Elbow"},
       false},
      {"left_hand",
       BodyPart::LeftHand,
       8,
       {"LeftHand", "Hand_L", "LeftWrist", "Wrist_L", "lHand", "L_Wrist", "L_Hand"},
       true},
      {"right_hip",
       BodyPart::RightLeg,
       0,
       {"RightUpLeg", "RightUpperLeg", "UpperLeg_R", "UpLeg_R", "RightThigh", "Thigh_R", "RightHip",
        "rThigh", "R_Hip"},
       false},
      {"right_knee",
       BodyPart::RightLeg,
       10,
       {"RightLeg", "RightLowerLeg", "LowerLeg_R", "Leg_R", "RightKnee", "Knee_R", "RightShin",
        "rShin", "R_Knee"},
       false},
      {"right_foot",
       BodyPart::RightLeg,
       11,
       {"RightFoot", "Foot_R", "RightAnkle", "Ankle_R", "rFoot", "R_Ankle"},
       false},
      {"left_hip",
       BodyPart::LeftLeg,
       0,
       {"LeftUpLeg", "LeftUpperLeg", "UpperLeg_L", "UpLeg_L", "LeftThigh", "Thigh_L", "LeftHip",
        "lThigh", "L_Hip"},
       false},
      {"left_knee",
       BodyPart::LeftLeg,
       13,
       {"LeftLeg", "LeftLowerLeg", "LowerLeg_L", "Leg_L", "LeftKnee", "Knee_L", "LeftShin", "lShin",
        "L_Knee"},
       false},
      {"left_foot",
       BodyPart::LeftLeg,
       14,
       {"LeftFoot", "Foot_L", "LeftAnkle", "Ankle_L", "lFoot", "L_Ankle"},
       false},
  };
  return t;
}

// BVH joint index per role (-1 where not found).
std::vector<int> find_roles(const mocap::Skeleton& s) {
  std::vector<int> out;
  for (const RoleDef& r : role_table()) {
    int idx = -1;
    for (const char* n : r.names)
      if ((idx = s.find_loose(n)) >= 0) break;
    out.push_back(idx);
  }
  return out;
}

std::string names_tried(const RoleDef& r) {
  std::string s;
  for (const char* n : r.names) {
    if (!s.empty()) s += ", ";
    s += n;
  }
  return s;
}

// Poses (metres) of the mapped joints of every frame of a BVH motion.
std::vector<Pose> role_poses(const mocap::Motion& m, const std::vector<int>& joints) {
  std::vector<Pose> out(m.num_frames);
  std::vector<Eigen::Vector3d> world;
  for (int f = 0; f < m.num_frames; ++f) {
    forward_kinematics(m.skeleton, m.frame(f), m.unit_to_metre, &world);
    Pose& p = out[f];
    p.reserve(joints.size());
    for (int j : joints) p.push_back(world[j]);
  }
  return out;
}

// Linear resampling of a pose sequence from `from` Hz to `to` Hz, at most `max_n` frames (the
// other person's length: the pair is truncated to it anyway, and absurd rates cannot blow up).
std::vector<Pose> resample_poses(const std::vector<Pose>& in, double from, double to,
                                 size_t max_n) {
  if (in.size() < 2 || std::abs(from - to) < 1e-9) return in;
  const double duration = (in.size() - 1) / from;
  const double count = std::floor(duration * to + 1e-9) + 1;
  const int n = static_cast<int>(std::min(count, static_cast<double>(std::max<size_t>(max_n, 1))));
  std::vector<Pose> out(n);
  for (int f = 0; f < n; ++f) {
    const double t = f / to * from;
    const int i0 = std::min(static_cast<int>(t), static_cast<int>(in.size()) - 2);
    const double w = std::clamp(t - i0, 0.0, 1.0);
    out[f].resize(in[i0].size());
    for (size_t j = 0; j < in[i0].size(); ++j) out[f][j] = (1 - w) * in[i0][j] + w * in[i0 + 1][j];
  }
  return out;
}

}  // namespace

sim::Status bvh_pair_skeleton(const mocap::Skeleton& a, const mocap::Skeleton& b,
                              const std::string& name_a, const std::string& name_b, Skeleton* out,
                              std::vector<int>* joints_a, std::vector<int>* joints_b) {
  const auto& table = role_table();
  const std::vector<int> ra = find_roles(a), rb = find_roles(b);
  for (size_t r = 0; r < table.size(); ++r) {
    if (!table[r].required) continue;
    if (ra[r] < 0)
      return sim::Status::Error(name_a + ": no joint for the " + std::string(table[r].name) +
                                " (tried " + names_tried(table[r]) + ")");
    if (rb[r] < 0)
      return sim::Status::Error(name_b + ": no joint for the " + std::string(table[r].name) +
                                " (tried " + names_tried(table[r]) + ")");
  }
  // Roles found in both files; a parent that is missing is replaced by its nearest kept
  // ancestor so the bones stay connected.
  *out = Skeleton{};
  out->name = "bvh_pair";
  joints_a->clear();
  joints_b->clear();
  std::vector<int> index(table.size(), -1);
  for (size_t r = 0; r < table.size(); ++r) {
    if (ra[r] < 0 || rb[r] < 0) continue;
    index[r] = static_cast<int>(out->joints.size());
    out->joints.push_back(table[r].name);
    out->part.push_back(table[r].part);
    joints_a->push_back(ra[r]);
    joints_b->push_back(rb[r]);
    int p = table[r].parent;
    while (p >= 0 && index[p] < 0) p = table[p].parent;
    if (p >= 0) out->bones.push_back({index[p], index[r]});
  }
  return sim::Status::Ok();
}

sim::Status pair_from_bvh(const mocap::Motion& a, const mocap::Motion& b, PairMotion* out,
                          std::vector<std::string>* warnings) {
  if (a.num_frames < 1) return sim::Status::Error(a.source + ": no frames");
  if (b.num_frames < 1) return sim::Status::Error(b.source + ": no frames");
  if (!(a.frame_time > 0) || !(b.frame_time > 0))
    return sim::Status::Error((a.frame_time > 0 ? b.source : a.source) +
                              ": frame time must be > 0");
  std::vector<int> ja, jb;
  *out = PairMotion{};
  sim::Status s =
      bvh_pair_skeleton(a.skeleton, b.skeleton, a.source, b.source, &out->skeleton, &ja, &jb);
  if (!s) return s;
  out->fps = a.fps();
  out->source = a.source + " + " + b.source;
  out->a = role_poses(a, ja);
  std::vector<Pose> pb = role_poses(b, jb);
  if (std::abs(a.fps() - b.fps()) > 1e-6 * a.fps()) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%.4g Hz resampled to %.4g Hz (the first person's rate)",
                  b.fps(), a.fps());
    warnings->push_back(b.source + ": " + buf);
    pb = resample_poses(pb, b.fps(), a.fps(), out->a.size());
  }
  out->b = std::move(pb);
  if (out->a.size() != out->b.size()) {
    const size_t n = std::min(out->a.size(), out->b.size());
    warnings->push_back(out->source + ": " + std::to_string(out->a.size()) + " vs " +
                        std::to_string(out->b.size()) + " frames; truncated to " +
                        std::to_string(n));
    out->a.resize(n);
    out->b.resize(n);
  }
  // (the BVH loader's warnings already name the file)
  warnings->insert(warnings->end(), a.warnings.begin(), a.warnings.end());
  warnings->insert(warnings->end(), b.warnings.begin(), b.warnings.end());
  return validate(*out);
}

sim::Status load_bvh_pair(const std::string& path_a, const std::string& path_b, PairMotion* out,
                          std::vector<std::string>* warnings) {
  mocap::Motion a, b;
  sim::Status s = load_bvh(path_a, &a);
  if (!s) return s;
  s = load_bvh(path_b, &b);
  if (!s) return s;
  return pair_from_bvh(a, b, out, warnings);
}

}  // namespace mocap::interaction
