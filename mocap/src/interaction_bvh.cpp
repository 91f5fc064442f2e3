// interaction_bvh.cpp - two-person input from a pair of BVH files (see interaction.h:
// bvh_pair_skeleton, pair_from_bvh, load_bvh_pair).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>

#include "mocap/interaction.h"

namespace mocap::interaction {
namespace {

// One joint of the BVH pair skeleton: its name, body part, parent (index in this table, -1 for
// none) and the BVH joint names tried for it in order (matched with Skeleton::find_loose, which
// ignores case, '_', '-', ' ' and prefixes like "mixamorig:").
struct RoleDef {
  std::string name;
  BodyPart part;
  int parent;
  std::vector<std::string> names;
  bool required;
};

/// The left-side twin of a right-side name: a "right_", "Right", "R_" or "r" (before a capital)
/// prefix or an "_R" suffix becomes the left one.
std::string left_of(std::string s) {
  static const char* const kPrefixes[][2] = {{"right_", "left_"}, {"Right", "Left"}, {"R_", "L_"}};
  for (const auto& p : kPrefixes)
    if (s.rfind(p[0], 0) == 0) return s.replace(0, std::strlen(p[0]), p[1]);
  if (s.size() > 2 && s.compare(s.size() - 2, 2, "_R") == 0)
    s.back() = 'L';
  else if (s.size() > 1 && s[0] == 'r' && std::isupper(static_cast<unsigned char>(s[1])))
    s[0] = 'l';
  return s;
}

BodyPart left_part(BodyPart p) {
  switch (p) {
    case BodyPart::RightArm:
      return BodyPart::LeftArm;
    case BodyPart::RightHand:
      return BodyPart::LeftHand;
    case BodyPart::RightLeg:
      return BodyPart::LeftLeg;
    default:
      return p;
  }
}

// The roles in order: torso and head, the right arm then its left twin, the right leg then its
// left twin (a twin's names, part and in-limb parents mirror the right side's).
std::vector<RoleDef> make_role_table() {
  std::vector<RoleDef> t = {
      {"pelvis", BodyPart::Torso, -1, {"Hips", "Pelvis", "Hip", "Root", "joint_Root"}, true},
      {"chest",
       BodyPart::Torso,
       0,
       {"Chest", "Spine2", "Spine1", "UpperChest", "Spine", "Ab", "Abdomen", "LowerBack"},
       false},
      {"neck", BodyPart::Head, 1, {"Neck", "Neck1", "UpperNeck"}, false},
      {"head", BodyPart::Head, 2, {"Head"}, true},
  };
  const int chest = 1, pelvis = 0;
  // Each limb: shoulder/hip (parent: chest/pelvis), elbow/knee, hand/foot, chained in order.
  const std::vector<RoleDef> right_arm = {
      {"right_shoulder",
       BodyPart::RightArm,
       chest,
       {"RightArm", "RightUpperArm", "UpperArm_R", "Arm_R", "RightShoulder", "Shoulder_R", "rShldr",
        "R_Shoulder"},
       false},
      {"right_elbow",
       BodyPart::RightArm,
       0,
       {"RightForeArm", "RightLowerArm", "LowerArm_R", "ForeArm_R", "RightElbow", "Elbow_R",
        "rForeArm", "R_Elbow"},
       false},
      {"right_hand",
       BodyPart::RightHand,
       1,
       {"RightHand", "Hand_R", "RightWrist", "Wrist_R", "rHand", "R_Wrist", "R_Hand"},
       true},
  };
  const std::vector<RoleDef> right_leg = {
      {"right_hip",
       BodyPart::RightLeg,
       pelvis,
       {"RightUpLeg", "RightUpperLeg", "UpperLeg_R", "UpLeg_R", "RightThigh", "Thigh_R", "RightHip",
        "rThigh", "R_Hip"},
       false},
      {"right_knee",
       BodyPart::RightLeg,
       0,
       {"RightLeg", "RightLowerLeg", "LowerLeg_R", "Leg_R", "RightKnee", "Knee_R", "RightShin",
        "rShin", "R_Knee"},
       false},
      {"right_foot",
       BodyPart::RightLeg,
       1,
       {"RightFoot", "Foot_R", "RightAnkle", "Ankle_R", "rFoot", "R_Ankle"},
       false},
  };
  for (const std::vector<RoleDef>* limb : {&right_arm, &right_leg}) {
    for (bool left : {false, true}) {
      const int first = static_cast<int>(t.size());
      for (size_t k = 0; k < limb->size(); ++k) {
        RoleDef r = (*limb)[k];
        if (k > 0) r.parent = first + static_cast<int>(k) - 1;  // the previous joint of the limb
        if (left) {
          r.name = left_of(r.name);
          r.part = left_part(r.part);
          for (std::string& n : r.names) n = left_of(n);
        }
        t.push_back(std::move(r));
      }
    }
  }
  return t;
}

const std::vector<RoleDef>& role_table() {
  static const std::vector<RoleDef> t = make_role_table();
  return t;
}

// BVH joint index per role (-1 where not found).
std::vector<int> find_roles(const mocap::Skeleton& s) {
  std::vector<int> out;
  for (const RoleDef& r : role_table()) {
    int idx = -1;
    for (const std::string& n : r.names)
      if ((idx = s.find_loose(n)) >= 0) break;
    out.push_back(idx);
  }
  return out;
}

std::string names_tried(const RoleDef& r) {
  std::string s;
  for (const std::string& n : r.names) {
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
      return sim::Status::Error(name_a + ": no joint for the " + table[r].name + " (tried " +
                                names_tried(table[r]) + ")");
    if (rb[r] < 0)
      return sim::Status::Error(name_b + ": no joint for the " + table[r].name + " (tried " +
                                names_tried(table[r]) + ")");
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
