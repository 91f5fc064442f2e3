// bvh.h - BVH motion-capture files: skeleton, motion channels, loader, forward kinematics,
// and skeleton conventions (which joints are the pelvis, feet, hands) found by name.
//
// [SECTION] Skeleton
// [SECTION] Motion and loading
// [SECTION] Forward kinematics
// [SECTION] Skeleton conventions (joint roles)
//
// Conventions used everywhere in mocap/:
// - Operations that read outside input return sim::Status (sim/status.h), the one error value
//   of all the libraries.
// - Angles in the file are degrees; rotation channels compose in the order listed, each an
//   intrinsic rotation about the joint's local axis: "Zrotation Xrotation Yrotation" gives
//   R = Rz * Rx * Ry, and a child point p maps to the parent frame as t + R * p.
// - Position channels REPLACE the matching component of the joint's OFFSET (files that give
//   6 channels on every joint, like Bandai-Namco's, store the offset there); joints without
//   position channels translate by their OFFSET.
// - World positions returned by forward kinematics are in METRES (the file's unit times
//   Motion::unit_to_metre), in the file's axes (usually Y up).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sim/status.h"

namespace mocap {

// [SECTION] Skeleton

enum class Channel : uint8_t { kXpos, kYpos, kZpos, kXrot, kYrot, kZrot };
/// "Xposition", "Zrotation", ...
const char* channel_name(Channel c);

struct Joint {
  std::string name;                 ///< as in the file; end sites are named "<parent>_End"
  int parent = -1;                  ///< index into Skeleton::joints; -1 for a root
  Eigen::Vector3d offset{0, 0, 0};  ///< from the parent, in the file's unit
  std::vector<Channel> channels;    ///< in file order (empty for end sites)
  int first_channel = 0;            ///< index of channels[0] in a frame's channel vector
  bool end_site = false;            ///< an "End Site" leaf (no channels)
};

/// Joints in file order: a parent always comes before its children.
struct Skeleton {
  std::vector<Joint> joints;
  int num_channels = 0;  ///< channels per frame (sum over joints)

  int size() const { return static_cast<int>(joints.size()); }
  /// Index of the joint named `name` (exact match), or -1.
  int find(std::string_view name) const;
  /// Index of the first joint whose name matches case-insensitively, ignoring '_', '-', ' ',
  /// ':' and any namespace prefix like "mixamorig:"; or -1.
  int find_loose(std::string_view name) const;
  /// Longest path between two leaves along OFFSETs (head tip to toe tip for a human: about
  /// the body height), in the file's unit. Used to detect units and to scale thresholds.
  double span() const;
};

// [SECTION] Motion and loading

enum class Units : uint8_t { kAuto, kMetres, kCentimetres, kMillimetres, kInches };
const char* units_name(Units u);

struct BvhOptions {
  Units units = Units::kAuto;  ///< kAuto: from the skeleton's span (see detect_units)
  /// Frames beyond this are dropped with a warning [>= 1]. Protects against absurd headers.
  int max_frames = 10'000'000;
  /// Reject the file (instead of warning) when the motion section holds a different number
  /// of frame lines than `Frames:` declares.
  bool strict_frame_count = false;
};

struct Motion {
  Skeleton skeleton;
  int num_frames = 0;
  double frame_time = 0;              ///< s [> 0]
  std::vector<double> values;         ///< num_frames * skeleton.num_channels, frame-major
  Units units = Units::kCentimetres;  ///< unit of OFFSETs and position channels
  double unit_to_metre = 0.01;        ///< multiply file lengths by this to get metres
  std::vector<std::string> warnings;  ///< non-fatal problems found while loading
  std::string source;                 ///< file name (or "<memory>")

  double fps() const { return frame_time > 0 ? 1.0 / frame_time : 0.0; }
  const double* frame(int f) const {
    return values.data() + static_cast<size_t>(f) * skeleton.num_channels;
  }
  double* frame(int f) { return values.data() + static_cast<size_t>(f) * skeleton.num_channels; }
  /// Skeleton span in metres (about the body height for a human).
  double span_m() const { return skeleton.span() * unit_to_metre; }
};

/// Units guessed from a skeleton span given in the file's unit: [0.3, 4) m, [4, 30) ?,
/// [30, 400) cm, [400, 4000) mm. Spans in [4, 30) and outside all ranges are ambiguous:
/// the result is kCentimetres with `*ambiguous` set (the loader then warns).
Units detect_units(double span, bool* ambiguous = nullptr);
double units_to_metre(Units u);

/// Parses BVH text. `source` names the text in messages ("file.bvh:12: expected ...").
/// Copes with: any channel order, 0-6 channels per joint, End Sites, tabs, CRLF/CR line ends,
/// scientific notation, "-0", a leading '+', a motion section with more or fewer frame lines
/// than `Frames:` declares (warning; extra complete lines are kept, missing ones truncate),
/// a truncated last line (dropped with a warning). Rejects (sim::Status error naming the line and
/// what was expected): unknown keywords, unbalanced braces, bad numbers, NaN/inf, a
/// non-positive frame time, a frame line with the wrong number of values before the last.
sim::Status parse_bvh(std::string_view text, Motion* out, const BvhOptions& options = {},
                      std::string_view source = "<memory>");
/// Reads and parses a file (see parse_bvh). Error if it cannot be read.
sim::Status load_bvh(const std::string& path, Motion* out, const BvhOptions& options = {});
/// Writes BVH text (channels as given, %.6g), readable by parse_bvh. Units are not written.
std::string write_bvh(const Motion& motion);

// [SECTION] Forward kinematics

/// Local rotation of joint `j` from a frame's channel values (identity for end sites).
Eigen::Matrix3d local_rotation(const Joint& joint, const double* frame_values);
/// Local translation (file unit) of joint `j`: OFFSET with position channels replacing it.
Eigen::Vector3d local_translation(const Joint& joint, const double* frame_values);

/// World positions (metres when scale = unit_to_metre) of every joint for one frame.
/// `rotations` (optional) receives world orientations.
void forward_kinematics(const Skeleton& skeleton, const double* frame_values, double scale,
                        std::vector<Eigen::Vector3d>* positions,
                        std::vector<Eigen::Matrix3d>* rotations = nullptr);

/// World positions of all joints for all frames, metres, frame-major.
struct Positions {
  int num_frames = 0;
  int num_joints = 0;
  std::vector<Eigen::Vector3d> p;  ///< num_frames * num_joints
  const Eigen::Vector3d& at(int f, int j) const {
    return p[static_cast<size_t>(f) * num_joints + j];
  }
  Eigen::Vector3d& at(int f, int j) { return p[static_cast<size_t>(f) * num_joints + j]; }
};
Positions compute_positions(const Motion& motion);

// [SECTION] Skeleton conventions (joint roles)

/// Which joints play which role. -1 where not found. Feet are the ankle joints; toes the
/// toe joints (or the ankle's end site); hands the wrist/hand joints.
struct JointRoles {
  int pelvis = -1;
  int left_foot = -1, right_foot = -1;
  int left_toe = -1, right_toe = -1;
  int left_hand = -1, right_hand = -1;
  int head = -1;
  std::string convention;  ///< "cmu", "bandai-namco", "assimp", "override" or "guessed"
};

/// Joint-name overrides (empty = use the convention). Names are matched with find_loose.
struct RoleNames {
  std::string pelvis, left_foot, right_foot, left_toe, right_toe, left_hand, right_hand, head;
};

/// Finds joint roles by name. Mapping (first match wins, matched with Skeleton::find_loose):
///   role        CMU-style (cgspeed)   Bandai-Namco     assimp / Boxing_Toes / Mixamo
///   pelvis      Hips                  Hips             Hips / mixamorig:Hips / pelvis
///   left_foot   LeftFoot              Foot_L           LeftAnkle / LeftFoot
///   left_toe    LeftToeBase           Toes_L           LeftToes / LeftToeBase / LeftToe
///   left_hand   LeftHand              Hand_L           LeftWrist / LeftHand
///   head        Head                  Head             Head
/// (right side: Right*, *_R). A missing toe falls back to the foot's first child / end site.
/// Fails (error naming the role and the names tried) if the pelvis or a foot is not found;
/// `overrides` names any role explicitly.
sim::Status find_joint_roles(const Skeleton& skeleton, JointRoles* roles,
                             const RoleNames& overrides = {});

}  // namespace mocap
