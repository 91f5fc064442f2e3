// interaction.h - two-person motion: skeleton definitions and pair motions.
//
// The interaction-retrieval pipeline works on *pair motions*: two people, the same
// skeleton, the same frame count, positions in metres with +Y up. Loaders (butepage.h, the BVH
// pair loader) produce them; mesh.h turns each frame into an interaction mesh; emd.h compares
// two frames; retrieval.h aggregates over time (dtw.h) and searches a collection.
//
// [SECTION] Skeletons and body parts
// [SECTION] Pair motions
// [SECTION] BVH pairs
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "mocap/bvh.h"

namespace mocap::interaction {

// [SECTION] Skeletons and body parts

using Vec3 = Eigen::Vector3d;

/// Coarse body parts, used for constraints ("only edges touching the hands") and for the
/// per-part breakdown of a distance. Bit i of a part mask is BodyPart(i).
enum class BodyPart : uint8_t {
  Torso = 0,
  Head,
  RightArm,  ///< shoulder .. elbow
  LeftArm,
  RightHand,  ///< forearm end / hand
  LeftHand,
  RightLeg,
  LeftLeg,
  Count
};
constexpr int kBodyPartCount = static_cast<int>(BodyPart::Count);
constexpr uint32_t kAllParts = (1u << kBodyPartCount) - 1;
inline constexpr uint32_t part_bit(BodyPart p) {
  return 1u << static_cast<int>(p);
}
/// Lower-case name ("torso", "right_hand", ...).
const char* body_part_name(BodyPart p);
/// Parses a comma-separated list of part names ("hands", "arms" and "all" are accepted as
/// groups) into `*out`. Errors: an unknown name (named, with the accepted ones), an empty list;
/// `*out` is then left unchanged.
sim::Status parse_part_mask(const std::string& text, uint32_t* out);

/// Joints, bones and body-part labels of one person.
struct Skeleton {
  std::string name;                       ///< e.g. "butepage8"
  std::vector<std::string> joints;        ///< joint names, index = joint id
  std::vector<BodyPart> part;             ///< body part of each joint (same size as joints)
  std::vector<std::array<int, 2>> bones;  ///< (joint, joint) pairs; points are sampled along them
  /// Body part of a point sampled on bone `bone` (the part of its child end, bones[bone][1]).
  BodyPart bone_part(int bone) const { return part[bones[bone][1]]; }
  int joint_index(const std::string& n) const;  ///< -1 if absent
};

/// The 8-joint upper-body skeleton of the Butepage et al. text format. Joint identities are not
/// documented by the data set; they were inferred from bone-length statistics and which hand
/// meets the partner's in hand shakes (see docs/interaction.md): 0 torso, 1 head,
/// 2/3 right/left shoulder, 4/5 right/left elbow, 6/7 right/left hand.
const Skeleton& butepage_skeleton();

// [SECTION] Pair motions

/// One person's pose in one frame: a position per skeleton joint, metres.
using Pose = std::vector<Vec3>;

/// Two people moving together. a[f] and b[f] are the poses of person A and B in frame f.
struct PairMotion {
  Skeleton skeleton;
  double fps = 30.0;  ///< frames per second [> 0]
  std::vector<Pose> a, b;
  std::string source;  ///< where it came from (file names), for messages
  int frames() const { return static_cast<int>(a.size()); }
};

/// Checks sizes (a and b same frame count, each pose skeleton-sized) and that every coordinate
/// is finite; the message names the frame and person.
sim::Status validate(const PairMotion& m);

/// Linear resampling to `fps` [> 0] by time (frame f at f / m.fps seconds).
PairMotion resample(const PairMotion& m, double fps);

/// Frames [begin, end) (clamped to the motion).
PairMotion slice(const PairMotion& m, int begin, int end);

/// The same motion with A and B swapped.
PairMotion swapped(const PairMotion& m);

// [SECTION] BVH pairs

/// Skeleton definition for a BVH pair: up to 16 joints found by name in both files (matched
/// with mocap::Skeleton::find_loose; CMU, Bandai-Namco, assimp/Boxing_Toes and Mixamo names):
/// pelvis, chest, neck, head (torso/head parts), right/left shoulder and elbow (arm parts),
/// right/left hand (hand parts), right/left hip, knee, foot (leg parts). The pelvis, head and
/// both hands are required (error naming the file and the names tried); others are kept if
/// both files have them. Bones join each joint to its nearest kept ancestor. joints_a/_b give
/// the BVH joint index of each kept joint in a and in b.
sim::Status bvh_pair_skeleton(const mocap::Skeleton& a, const mocap::Skeleton& b,
                              const std::string& name_a, const std::string& name_b, Skeleton* out,
                              std::vector<int>* joints_a, std::vector<int>* joints_b);

/// A pair motion from two BVH motions (A = a, B = b) by forward kinematics (metres, the files'
/// axes: +Y up as usual for BVH). If the frame rates differ, b is resampled (linear) to a's
/// rate with a warning; different frame counts are truncated to the shorter with a warning.
sim::Status pair_from_bvh(const mocap::Motion& a, const mocap::Motion& b, PairMotion* out,
                          std::vector<std::string>* warnings);

/// Loads two BVH files (mocap::load_bvh: errors name the file and line) into a pair motion.
sim::Status load_bvh_pair(const std::string& path_a, const std::string& path_b, PairMotion* out,
                          std::vector<std::string>* warnings);

}  // namespace mocap::interaction
