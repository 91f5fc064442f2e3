// motion.h - the crowd-motion feature: groups of characters, each a Gaussian over time,
// in the crowd's frame (centroid and spread at the start), so it applies to any crowd.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "sim/clip.h"
#include "sim/status.h"
#include "sim/types.h"

namespace sim {

/// Smallest crowd spread (metres): one agent or a crowd standing on one point still has a frame.
constexpr double kMinCrowdSpread = 0.5;

/// The crowd's frame: world = centroid + spread * local. spread is the RMS distance of the
/// characters from their centroid (metres), floored so one agent or a point crowd is valid.
struct CrowdFrame {
  Vec2 centroid;
  double spread = 1;  ///< metres [> 0]
  Vec2 to_local(Vec2 w) const { return (w - centroid) / spread; }
  Vec2 to_world(Vec2 l) const { return centroid + l * spread; }
};

/// One group of characters that move together.
struct MotionGroup {
  double weight = 1;             ///< fraction of the crowd in this group; groups sum to 1
  std::vector<Gaussian2> steps;  ///< Gaussian (local frame) at each normalised time step
  /// How far the group's formation has turned about its mean since step 0, per step, radians
  /// (counter-clockwise, y up); empty = no turn. A Gaussian does not say it (a round crowd
  /// turning keeps its covariance): the map from the start's formation to step i's is
  /// S_i R(turn_i) S_0^-1 with S = covariance^1/2, which takes the covariance to step i's
  /// whatever the turn. Fitted from the characters (whitened Procrustes angle).
  std::vector<double> turn;
  /// turn at step i (0 when there is none).
  double turn_at(int i) const {
    return i >= 0 && i < static_cast<int>(turn.size()) ? turn[static_cast<size_t>(i)] : 0.0;
  }
};

/// A crowd motion: G groups, each with `steps` Gaussians at normalised times u = i/(steps-1).
/// duration is the clip's length in seconds (playback speed scales it).
struct CrowdMotion {
  int steps = 0;
  double duration = 0;  ///< seconds [> 0]
  std::vector<MotionGroup> groups;
  std::string label;  ///< label of the source clip (or of the strongest neighbour)

  int num_groups() const { return static_cast<int>(groups.size()); }
  /// true if every number is finite, weights sum to 1 and covariances are positive definite.
  bool valid() const;
};

/// How fit_crowd_motion groups the characters (docs/sim-representation.md).
enum class MotionGrouping {
  /// GMM over each character's displacement trajectory, BIC + gap test: groups are distinct
  /// motions (splits, flanks). Suits authored clips, whose characters start in one blob.
  kTrajectory,
  /// GMM over phase space (position and scaled velocity) at key frames, k by BIC: groups may
  /// overlap in space when their headings differ (counter-flows). Suits real, dense crowds.
  kPhaseSpace,
};

/// Largest group count a fit may produce (bounds the feature's size).
constexpr int kMaxFitGroups = 16;

/// Settings for fitting a crowd motion to a clip.
struct MotionFitParams {
  int steps = 16;              ///< normalised time steps [2, 256]
  int max_groups = 4;          ///< largest group count tried by BIC [1, kMaxFitGroups]
  int trajectory_samples = 8;  ///< samples per trajectory used for grouping [2, steps]
  double min_cov = 1e-3;       ///< covariance floor in local units^2 [> 0]
  std::uint64_t seed = 1;      ///< deterministic for a given seed
  /// Grouping noise floor: RMS displacement (local units, per trajectory sample) below which
  /// differences between characters' motions are ignored [> 0]. Also the GMM's reg_covar.
  double group_noise = 0.05;
  /// Two groups are kept apart only if their nearest members' trajectories differ by at least
  /// this RMS displacement (local units) [>= 0] ...
  double min_group_separation = 0.25;
  /// ... and by at least this multiple of the typical nearest-neighbour distance inside the
  /// group [>= 0], so a continuous spread of motions (expand, rotate, noise) stays one group.
  double gap_ratio = 1.5;
  MotionGrouping grouping = MotionGrouping::kTrajectory;  ///< grouping rule
  /// Phase space only: velocity is turned into position units by multiplying it by this time,
  /// s [0.1, 60]: two characters whose velocities differ by dv are as far apart as two standing
  /// dv * velocity_time apart. Usually a few seconds (the window's length or half of it).
  double velocity_time = 8.0;
  /// Phase space only: key frames per character (evenly spaced steps, each a phase point)
  /// [2, steps]; clamped to steps.
  int key_frames = 8;
};

/// Groups the clip's characters by how they move (GMM over trajectories, k by BIC), then
/// fits a Gaussian per group per time step in the crowd's start frame. Degenerate crowds
/// (one agent, all at one point, collinear) give valid, regularised motions; never NaN.
/// `assignment` (may be null) receives the group index of each character of resample().
Status fit_crowd_motion(const CrowdClip& clip, const MotionFitParams& params, CrowdMotion* out,
                        std::vector<int>* assignment = nullptr);

/// The points the phase-space grouping fits: one row (x0, y0, velocity_time * v) in local
/// units per character and key frame (row k * n + c; see docs/sim-representation.md), 4
/// numbers per row, row-major. `characters` (may be null) receives n. For benchmarks; fails
/// on bad input as the fit does.
Status phase_space_points(const CrowdClip& clip, const MotionFitParams& params,
                          std::vector<double>* points, int* characters = nullptr);

/// The crowd frame of the clip's characters at its start.
CrowdFrame start_frame(const CrowdClip& clip);

/// Squared 2-Wasserstein distance between two Gaussians (local units^2).
double wasserstein2_sq(const Gaussian2& a, const Gaussian2& b);

/// Distance between two crowd motions: groups matched by optimal transport on their weights
/// with a ground cost of the time-averaged squared W2 distance between the matched groups'
/// Gaussians; returns the square root of the optimal transport cost (local units).
/// Both motions are resampled to a common step count first. Symmetric, 0 for identical motions.
double motion_distance(const CrowdMotion& a, const CrowdMotion& b);

/// Weighted interpolation of K crowd motions (weights >= 0, normalised internally). Group
/// correspondence is found against the highest-weight motion; means are averaged linearly,
/// covariances in the log-Euclidean space so they stay positive definite. Motions of weight 0
/// are ignored. When group counts differ, groups split/merge along the optimal transport
/// plan, so the result may have more groups than the reference (see docs/sim-representation.md).
Status interpolate_motions(const std::vector<const CrowdMotion*>& motions,
                           const std::vector<double>& weights, CrowdMotion* out);

/// The same motion resampled to `steps` normalised time steps.
CrowdMotion resample_motion(const CrowdMotion& m, int steps);

/// Serialisation (JSON, `crowdmotion` version 1).
std::string motion_to_json(const CrowdMotion& m);
Status motion_from_json(const std::string& text, CrowdMotion* out);

}  // namespace sim
