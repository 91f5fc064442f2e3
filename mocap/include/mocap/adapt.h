// adapt.h - interaction adaptation: a two-person motion retargeted to new body sizes while the
// spatial relation between the two people is kept, by deforming the interaction mesh (after
// E. S. L. Ho, T. Komura, C.-L. Tai, "Spatial relationship preserving character motion
// adaptation", ACM Transactions on Graphics 29(4) (SIGGRAPH), 2010).
//
// Per frame, the new joint positions of both people minimise (Gauss-Newton, Eigen sparse
// Cholesky; the solver is in mocap/src/adapt_solver.cpp, the only file that sees Eigen/Sparse)
//   E = sum_i w_i^2 |L_i(x) - delta_i|^2           interaction-mesh Laplacian coordinates
//     + w_bone    sum_bones (|x_c - x_p| - l)^2     new bone lengths (near-hard)
//     + w_rigid   sum_rigid (|x_i - x_j| - l)^2     distances rigid in the output skeleton
//     + w_root_y  (y_root - y*)^2 + w_root_xz |xz_root - xz*|^2
//     + w_smooth  |(x - g) - (x_prev - g_prev)|^2   the adaptation offset varies smoothly
//     + w_pen     sum (d_min - |p_i - p_j|)_+^2     no new inter-person penetration
// then projects the bones exactly along the hierarchy (lengths exact to rounding). The mesh is
// the 3-D Delaunay tetrahedralisation (mesh.h: delaunay_edges) of both people's joints and
// bone points in the original frame; the target Laplacian coordinates are the original ones
// with every edge scaled to the new sizes (intra-person edges by the person's size, A-B edges
// by the mean of the two), and w_i grows for points close to the other person. docs/
// interaction.md, section Adaptation, gives the weights and why.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "mocap/interaction.h"
#include "mocap/mesh.h"

namespace mocap::interaction {

/// New body size of one person.
struct BodyTarget {
  double scale = 1.0;  ///< uniform scale of every bone (0, 5]
  /// Per-bone scales in Skeleton::bones order, each (0, 5]; empty = `scale` for every bone.
  /// (target_bone_scales computes them from a target skeleton.)
  std::vector<double> bone_scale;
};

struct AdaptOptions {
  BodyTarget a, b;   ///< new sizes of person A and person B
  MeshOptions mesh;  ///< bone points of the interaction mesh (samples_per_bone [0, 16])
  /// Extra distances to keep (pairs of joints, e.g. the two hips hanging rigidly off the BVH
  /// pelvis), scaled like the bones; both people. Joint indices < skeleton size.
  std::vector<std::array<int, 2>> rigid_pairs;
  double laplacian_weight = 1.0;   ///< base weight of a point's Laplacian residual [> 0]
  double contact_boost = 60.0;     ///< extra weight at zero distance to the other person [>= 0]
  double contact_range = 0.25;     ///< m, fall-off of the boost, exp(-(d / range)^2) (0, 10]
  double bone_weight = 1e4;        ///< per m^2 of bone-length error [> 0]
  double root_height_weight = 10;  ///< per m^2 of root height error [>= 0]
  double root_horizontal_weight = 0.05;  ///< per m^2 of horizontal root drift [>= 0]
  double smooth_weight = 10.0;           ///< per m^2 of offset change per frame [>= 0]
  double penetration_weight = 100;       ///< per m^2 below penetration_distance [>= 0]
  double penetration_distance = 0.04;    ///< m, closest allowed A-B point distance [0, 1]
  /// Floor for skeletons without feet: this far below the median head height, m (0, 3].
  double floor_below_head = 1.6;
  int max_iterations = 100;       ///< Gauss-Newton iterations per frame [1, 1000]
  double tolerance = 1e-6;        ///< m, converged when the largest step is below this (0, 1]
  double remesh_distance = 0.10;  ///< m, rebuild the Delaunay mesh when a point moved more (>= 0)
};

/// Checks ranges of the options against the skeleton (bone_scale sizes, rigid pairs); the
/// message names the field and the expected range.
sim::Status validate(const AdaptOptions& o, const Skeleton& s);

struct AdaptResult {
  PairMotion motion;    ///< adapted
  PairMotion baseline;  ///< each person scaled about its own root (naive retargeting)
  /// Target bone length per frame, [person][frame][bone], m.
  std::vector<std::vector<double>> bone_length[2];
  std::vector<int> iterations;     ///< Gauss-Newton iterations per frame
  std::vector<int> non_converged;  ///< frames that hit max_iterations (best iterate kept)
  int remeshes = 0;                ///< Delaunay rebuilds (the rest reused the topology)
  double size[2] = {1, 1};         ///< overall size factor of each person
  double floor_y[2] = {0, 0};      ///< floor height used for each person, m
  double seconds = 0;              ///< solve time
  std::string message;             ///< "" or the non-converged frames, ready to print
};

/// Adapts `m` (validated first). Errors: invalid motion or options, fewer than 2 joints, a
/// skeleton whose bones are not a tree rooted at joint 0 (parents listed before children).
/// Non-converged frames are not an error: they are listed in `non_converged` and `message`.
/// The output never holds NaN (checked; a non-finite iterate is an error naming the frame).
sim::Status adapt_interaction(const PairMotion& m, const AdaptOptions& o, AdaptResult* out);

/// Per-bone scales taking the bones of `s` (lengths: medians over `poses`) to the lengths of
/// a target skeleton's bones (`target_lengths`, m, Skeleton::bones order, each > 0).
sim::Status target_bone_scales(const Skeleton& s, const std::vector<Pose>& poses,
                               const std::vector<double>& target_lengths, std::vector<double>* out);

/// Bone lengths (m) of the BVH-pair skeleton `s` in the rest pose of a BVH skeleton
/// (`joints`: BVH joint per pair joint, from bvh_pair_skeleton).
std::vector<double> bvh_rest_bone_lengths(const mocap::Skeleton& bvh, double unit_to_metre,
                                          const Skeleton& s, const std::vector<int>& joints);

/// Pairs of pair joints that are rigid relative to each other in a BVH skeleton: two mapped
/// joints that are direct BVH children of the same joint (their parent's rotation moves both).
std::vector<std::array<int, 2>> bvh_rigid_pairs(const mocap::Skeleton& bvh, const Skeleton& s,
                                                const std::vector<int>& joints);

/// A BVH motion with the same hierarchy and channels as `original`, offsets scaled per bone
/// (`bone_scale`, Skeleton::bones order), whose mapped joints (`joints`) follow `poses` (m):
/// root position from the pelvis, each joint's rotation turned (least squares over its
/// mapped descendants; unmapped joints in between keep their local rotations where they can).
/// `max_error_m` receives the largest distance between the mapped joints of the result and
/// `poses`. Errors: the pelvis (pair joint 0) is not the BVH root, a frame-count mismatch.
sim::Status adapted_bvh(const mocap::Motion& original, const Skeleton& s,
                        const std::vector<int>& joints, const std::vector<Pose>& poses,
                        const std::vector<double>& bone_scale, mocap::Motion* out,
                        double* max_error_m = nullptr);

/// A BVH pair kept with its files' motions, for adaptation (the output is a BVH per person, so
/// unlike load_bvh_pair nothing is resampled or truncated).
struct BvhPairInput {
  mocap::Motion a, b;
  PairMotion pair;
  std::vector<int> joints_a, joints_b;  ///< BVH joint of each pair-skeleton joint
};

/// A BVH pair for adaptation from two motions. Errors (naming both files): different frame
/// rates or frame counts, a missing pelvis/head/hand (bvh_pair_skeleton's message), a pelvis
/// that is not the BVH root.
sim::Status bvh_pair_for_adapt(mocap::Motion a, mocap::Motion b, BvhPairInput* out,
                               std::vector<std::string>* warnings);
/// Loads both files (mocap::load_bvh), then bvh_pair_for_adapt.
sim::Status load_bvh_pair_for_adapt(const std::string& path_a, const std::string& path_b,
                                    BvhPairInput* out, std::vector<std::string>* warnings);

/// Per-bone scales of person A (or B) of a BVH pair that give it the bone lengths of a target
/// skeleton BVH file's rest pose. Errors: the target lacks a joint of the pair skeleton (named).
sim::Status target_skeleton_scales(const BvhPairInput& in, bool person_b,
                                   const mocap::Motion& target, std::vector<double>* out);

// [SECTION] Metrics

/// One critical inter-person joint pair, distances over time.
struct ContactTrack {
  int joint_a = 0, joint_b = 0;           ///< joints of A and B
  std::vector<double> reference;          ///< original distance times the mean size of the two, m
  std::vector<double> baseline, adapted;  ///< m
  double baseline_error = 0, adapted_error = 0;  ///< mean |d - ref| / mean ref
};

struct AdaptMetrics {
  double bone_error_mm[2] = {0, 0};        ///< max bone-length error: baseline, adapted
  std::vector<ContactTrack> contacts;      ///< the closest pairs of the original (mean distance)
  int penetration_frames[3] = {0, 0, 0};   ///< original, baseline, adapted
  int new_penetration_frames[2] = {0, 0};  ///< baseline, adapted: where the original had none
  double jerk[3] = {0, 0, 0};  ///< mean |d3x/dt3| over joints and frames, m/s^3: orig, base, ours
  double worst_baseline_error() const;
  double worst_adapted_error() const;
};

/// Metrics of an adaptation of `original` (contacts: the `contacts` closest A-B joint pairs by
/// mean distance; penetration: an A-B point pair, joints and bone points, closer than
/// o.penetration_distance scaled by the mean size).
AdaptMetrics adapt_metrics(const PairMotion& original, const AdaptResult& r, const AdaptOptions& o,
                           int contacts = 3);

}  // namespace mocap::interaction
