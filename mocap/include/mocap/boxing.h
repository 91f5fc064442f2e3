// boxing.h - boxing skill analysis of one motion-capture take (the thesis's chapter 3):
// segmentation into actions, effective joints, the posture-based Fat Graph with its
// Connectivity Index, and the action-based graph with its Action Strategy Index.
//
// [SECTION] Options (every threshold, with its unit; <0 = derived from fps / skeleton span)
// [SECTION] Postures and distances
// [SECTION] Clustering (k grown until a distance threshold holds)
// [SECTION] Results
// [SECTION] Graph indices (CI, ASI, entropy) on their own, for hand-built graphs
// [SECTION] The whole analysis
//
// Method, and where it departs from the thesis (see docs/boxing.md):
// - Foot contact: foot height (the lower of ankle and toe, above the floor = 2nd percentile
//   of that height over the take) below `foot_height` AND the lower point's speed below
//   `foot_speed`. Double support = both feet in contact.
// - Activity: E(t) = sum over joints of |a_j(t)|^2, a from Gaussian-smoothed world positions
//   (sigma `smoothing`) by central differences. Activity segments: E above
//   median(E) + activity_k * 1.4826 * MAD(E) (a robust mean + k sigma), grown outward while E
//   stays above median + (activity_k / 2) sigma, merged across gaps < `activity_merge_gap`, kept if
//   at least `activity_min` long.
// - Double-support STATES are runs (>= `min_double_support`) of double support outside any
//   activity segment (a punch thrown on both feet is therefore an action, which the thesis's
//   stepping boxers did not need). Actions run from the last frame of one state to the first
//   frame of the next. Cases: (1) no activity inside: transition, effective joint = pelvis;
//   (2) one activity; (3) several activities, or activity across a foot-only double-support
//   run (the thesis's merged movement segments). Case-1 actions shorter than `min_action` are
//   dropped (foot noise).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <limits>
#include <string>
#include <vector>

#include "mocap/bvh.h"

namespace mocap {

// [SECTION] Options

struct BoxingOptions {
  RoleNames roles;  ///< joint-name overrides (pelvis, feet, toes, hands, head)
  int up_axis = 1;  ///< 0 = X, 1 = Y, 2 = Z up [0..2]; usually 1 (Y up)
  // Feet and double support
  double foot_height = -1;          ///< m above the floor (0, 10]; < 0: 0.06 * body height
  double foot_speed = -1;           ///< m/s (0, 100]; < 0: 0.5 * body height per second
  double min_double_support = 0.2;  ///< s [0, 60]; shorter double-support states are ignored
  // Activity
  double smoothing = 0.03;          ///< s [0, 1], Gaussian sigma on positions before differencing
  double activity_k = 3.0;          ///< robust sigmas above the median energy [0.001, 1000]
  double activity_min = 0.05;       ///< s [0, 60]: shorter activity segments are dropped
  double activity_merge_gap = 0.1;  ///< s [0, 60]: closer activity segments are merged
  double min_action = 0.2;  ///< s [0, 60]: shorter pure transitions are dropped (foot noise)
  // Clustering thresholds
  /// rad summed over posture joints (0, 1e4]; < 0: 0.3 rad * joints (the middle of the plateau
  /// of the Fat Node count on a real 30 s take, docs/boxing.md "Choosing the thresholds")
  double posture_threshold = -1;
  double action_threshold = -1;  ///< m (mean over frames, summed over effective joints) (0, 1e4];
                                 ///< < 0: 0.12 * body height
  /// Report effective joints per limb: the winning joint is replaced by its limb's role joint
  /// (hand, foot, head; trunk joints -> pelvis). At 30 fps the elbow and the wrist trade first
  /// place from punch to punch; limbs keep one punch type one effective joint. false = the
  /// thesis's raw joint.
  bool limb_effective_joints = true;
  int min_edge_members = 3;  ///< CI counts Fat Edges with at least this many actions [1, 1e6]
};

/// Largest Gaussian smoothing sigma [s]: a second already blurs every punch away.
inline constexpr double kMaxBoxingSmoothing = 1.0;
/// Largest duration option (min_double_support, activity_min, ...) [s].
inline constexpr double kMaxBoxingDuration = 60.0;

/// Checks every option against its range (NaN and inf are refused); the message names the
/// field, its value and the range.
sim::Status validate_boxing_options(const BoxingOptions& o);

/// Options with every derived (< 0) value resolved for a take (fps, span in metres).
struct ResolvedOptions {
  double foot_height, foot_speed, posture_threshold, action_threshold, span_m,
      fps;  ///< span_m = body height (m)
};
/// Body height (m): the OFFSET path from the head (its end site) to the left toe (end site);
/// the skeleton span if those roles are missing. Thresholds scale with it.
double body_height_m(const Motion& m, const JointRoles& roles);
ResolvedOptions resolve_options(const BoxingOptions& o, double fps, double span_m,
                                int posture_joints);

// [SECTION] Postures and distances

/// A posture: one unit quaternion per posture joint (see PostureModel).
using Posture = std::vector<Eigen::Quaterniond>;

/// Which joints make a posture and how to rebuild world positions from one. Posture joint 0
/// is the pelvis's world orientation with the heading (rotation about the up axis, from the
/// thighs) removed; the others are the local rotations of every non-end-site joint below it.
struct PostureModel {
  std::vector<int> joints;            ///< skeleton index of each posture joint; joints[0] = pelvis
  std::vector<int> posture_of_joint;  ///< skeleton joint -> posture index or -1
  int left_thigh = -1, right_thigh = -1;
  static PostureModel build(const Skeleton& sk, const JointRoles& roles);
  int size() const { return static_cast<int>(joints.size()); }
};

/// Sum over joints of the rotation angle between the two (rad): the thesis's "sum of absolute
/// joint-angle differences", made independent of Euler order and angle wrap.
double posture_distance(const Posture& a, const Posture& b);
/// Per-joint normalised, sign-aligned quaternion average (the k-means mean).
Posture mean_posture(const std::vector<const Posture*>& members);
/// Flat 4*J vector (w,x,y,z per joint, sign chosen so w >= 0) and back (renormalised).
Eigen::VectorXd posture_vector(const Posture& p);
Posture posture_from_vector(const Eigen::VectorXd& v);
/// World positions (m) of every skeleton joint for a posture, pelvis at the origin, in the
/// heading frame (x = left thigh - right thigh direction, up axis up).
std::vector<Eigen::Vector3d> posture_positions(const Skeleton& sk, const PostureModel& pm,
                                               const Posture& p, double scale, int up_axis = 1);

/// One action's effective-joint trajectories: per frame, per effective joint, a position (m):
/// joints relative to the pelvis in the pelvis heading frame; for the pelvis itself (pure
/// transitions) its displacement from the action's first frame, in that frame's heading frame.
struct ActionTrajectory {
  std::vector<int> effective_joints;  ///< skeleton joints, in activity order (may repeat)
  std::vector<int> distinct;          ///< distinct effective joints, order of first use
  int frames = 0;
  std::vector<Eigen::Vector3d> p;  ///< frames * distinct.size()
};
/// +inf if the effective-joint sequences differ; else the mean over the longer action's frames
/// of the summed distance between the distinct effective joints, the shorter action linearly
/// resampled to the longer's length (m).
double action_distance(const ActionTrajectory& a, const ActionTrajectory& b);

// [SECTION] Clustering

/// k-medoids with k grown from 1: each round adds the item farthest from its medoid as a new
/// medoid, then alternates assignment / medoid update, until every item is within `threshold`
/// of its medoid. `dist` is n x n, symmetric; +inf entries never share a cluster.
/// Returns the cluster of each item; `medoids` (optional) receives each cluster's medoid.
std::vector<int> grow_kmedoids(const Eigen::MatrixXd& dist, double threshold,
                               std::vector<int>* medoids = nullptr);
/// k-means on postures with the same growth rule (means = mean_posture). Returns assignment;
/// `means` receives each cluster's mean posture.
std::vector<int> grow_kmeans_postures(const std::vector<Posture>& items, double threshold,
                                      std::vector<Posture>* means);

// [SECTION] Results

struct FrameRange {
  int start = 0, end = 0;  ///< frames, inclusive
};

struct ActivitySegment {
  int start = 0, end = 0;    ///< frames, inclusive
  int effective_joint = -1;  ///< skeleton joint with the largest summed |a|^2 over the segment
  int peak_frame = 0;        ///< frame of the largest E(t)
  double peak_energy = 0;    ///< m^2/s^4
};

struct Action {
  int start = 0, end = 0;              ///< frames, inclusive (double-support postures)
  int kind = 1;                        ///< thesis case 1, 2 or 3
  std::vector<int> activities;         ///< indices into BoxingAnalysis::activities
  std::vector<int> effective_joints;   ///< skeleton joints (pelvis for case 1)
  int peak_frame = 0;                  ///< highest-energy frame (landmark posture)
  int start_node = -1, end_node = -1;  ///< Fat Nodes
  int fat_edge = -1;                   ///< Fat Edge
  int group = -1;                      ///< action group (node of the action-based graph)
};

struct FatNode {
  Posture mean;
  std::vector<int> postures;  ///< members: 2*action + 0 (start) / 1 (end)
  int actions = 0;            ///< distinct actions starting or ending here
  bool intentional = true;    ///< false if reached by a single action only (see CI)
};

struct FatEdge {
  int from = -1, to = -1;
  std::vector<int> actions;
  std::vector<int> effective_joints;  ///< shared effective-joint sequence
};

struct ActionGroup {
  std::vector<int> actions;
  std::vector<int> effective_joints;
  int medoid = -1;  ///< representative action
};

/// Connectivity Index: edges with >= min_edge_members actions / intentional nodes.
struct ConnectivityIndex {
  double value = 0;  ///< 0 when there is no intentional node
  int counted_edges = 0;
  int counted_nodes = 0;
};

/// Action Strategy Index = 1 / std of out-degrees (population std, out-degree = number of
/// distinct successor groups). std = 0 (every node has the same out-degree, including a single
/// node) makes ASI infinite: `asi_infinite` is set and `asi` holds +inf (JSON: null).
struct StrategyIndex {
  double asi = 0;
  bool asi_infinite = false;
  double out_degree_std = 0;
  std::vector<int> out_degree;
  std::vector<double> entropy;  ///< bits, of each node's outgoing transition distribution
                                ///< (0 for a node with no successor)
  Eigen::MatrixXd transitions;  ///< T_ij = c_ij / sum c
};

struct StageTimes {
  double fk = 0, signals = 0, segmentation = 0, fat_nodes = 0, fat_edges = 0, groups = 0,
         total = 0;  ///< s
};

struct BoxingAnalysis {
  ResolvedOptions options{};
  JointRoles roles;
  PostureModel posture_model;
  std::vector<int> limb_of_joint;  ///< skeleton joint -> role joint it reports as
  int frames = 0;
  double fps = 0;
  // Per-frame signals
  std::vector<double> energy;                     ///< m^2/s^4
  double activity_threshold = 0;                  ///< m^2/s^4
  std::vector<double> left_height, right_height;  ///< m above the floor
  std::vector<uint8_t> left_contact, right_contact, double_support;
  std::vector<Posture> postures;  ///< per frame
  // Segmentation
  std::vector<FrameRange> double_support_states;
  std::vector<FrameRange> movement_segments;  ///< between foot-only double-support runs
  std::vector<ActivitySegment> activities;
  std::vector<Action> actions;
  int dropped_short_actions = 0;
  // Graphs
  std::vector<FatNode> nodes;
  std::vector<FatEdge> edges;
  ConnectivityIndex ci;
  std::vector<ActionGroup> groups;
  Eigen::MatrixXi counts;  ///< c_ij
  StrategyIndex strategy;
  StageTimes times;
};

// [SECTION] Graph indices

/// CI from a graph: nodes given by their action counts (a node is intentional if more than one
/// action starts or ends there), edges by (from, to, members).
ConnectivityIndex connectivity_index(const std::vector<FatNode>& nodes,
                                     const std::vector<FatEdge>& edges, int min_edge_members = 3);
/// ASI, entropy and transition matrix from transition counts c_ij.
StrategyIndex strategy_index(const Eigen::MatrixXi& counts);

// [SECTION] The whole analysis

/// Runs every stage on one take. Errors: no pelvis/feet found, fewer than 3 frames.
sim::Status analyze_boxing(const Motion& motion, const BoxingOptions& options, BoxingAnalysis* out);

/// Effective-joint trajectory of frames [start, end] (see ActionTrajectory).
ActionTrajectory action_trajectory(const Positions& pos, const PostureModel& pm, int pelvis,
                                   const std::vector<int>& effective_joints, int start, int end,
                                   int up_axis = 1);

}  // namespace mocap
