// features.h - gesture features after Lu & Li's Gesture Coder: translation, rotation and
// scaling of the finger set over time, the minimum oriented bounding box of the finger
// positions, and where the gesture starts relative to the crowd; sampled at a fixed number
// of normalised time steps into a fixed-length vector, whatever the number of fingers.
#pragma once
#include <string>
#include <vector>

#include "control/touch.h"

namespace control {

/// Bump whenever the definition of the features changes: stored features are rebuilt.
inline constexpr int kFeatureVersion = 2;

struct FeatureParams {
  int steps = 16;    ///< normalised time steps [2, 128]
  int substeps = 4;  ///< increments are integrated on steps * substeps intervals [1, 16]
  // Group weights (multiply each group's normalised entries) [>= 0]; documented in features.cpp.
  double w_translation = 1.0;
  double w_rotation = 1.0;
  double w_scaling = 1.0;
  double w_orbit = 0.5;  ///< swept area of the finger centroid about the crowd centre
  double w_obb = 0.5;
  double w_start = 0.5;
  double w_fingers = 0.25;
  // The "hand" group (the hand's travel in crowd units, log spread ratio, turn) always has
  // weight 0: it is never searched, only read by placement (placement.h).
};

/// Checks every field against its documented range; the error names the field, its value and
/// the range ("FeatureParams.steps = 1, expected [2, 128]"). extract_features rejects with it;
/// feature_layout asserts it (README, Conventions).
Status validate(const FeatureParams& p);

/// Names of the feature groups, with [begin, end) index ranges in the vector.
struct FeatureLayout {
  struct Group {
    std::string name;
    int begin, end;
    double weight;
  };
  std::vector<Group> groups;
  int dim = 0;
};
FeatureLayout feature_layout(const FeatureParams& params = FeatureParams());

/// Convex hull (counter-clockwise, no collinear points) of a point set; handles 0-2 points.
std::vector<Vec2> convex_hull(std::vector<Vec2> pts);
/// Minimum-area oriented bounding box (rotating calipers over the hull's edges).
struct OrientedBox {
  Vec2 center;
  Vec2 axis{1, 0};   ///< unit direction of the longer side
  double major = 0;  ///< extent (full length) along axis
  double minor = 0;  ///< extent across axis
};
OrientedBox min_area_box(const std::vector<Vec2>& pts);

/// Position of a track at time t (linear between samples); false if the finger is not down
/// at t.
bool sample_track(const FingerTrack& tr, double t, Vec2* p);

/// The well-formed tracks of a gesture (times finite and non-decreasing, positions finite,
/// as many as times; a malformed track, not from a TouchStream, is skipped) and, in
/// `duration`, the latest time among them (0 if none). The features and the placement read
/// the same tracks.
std::vector<const FingerTrack*> valid_tracks(const Gesture& g, double* duration);

/// The finger set's motion between two grid times, over the fingers down at both (`ok`
/// flags): the rule the features and the placement share, so a finger landing late or lifting
/// early moves, spreads or turns nothing.
struct FingerSetStep {
  int fingers = 0;  ///< fingers down at both times (0: nothing below is set)
  Vec2 c0, c1;      ///< their centroid before and after
  /// Sum of w * (angle change about the centroid) and of w = |a| + |b|, over the fingers
  /// farther than the radius floor from the centroid at both times.
  double turn_sum = 0, turn_weight = 0;
  double r0_sum = 0, r1_sum = 0;  ///< summed finger distance from the centroid before, after
};
FingerSetStep finger_set_step(const std::vector<Vec2>& prev, const std::vector<char>& prev_ok,
                              const std::vector<Vec2>& cur, const std::vector<char>& cur_ok,
                              double turn_min_radius);

/// Raw (un-normalised, unweighted) feature vector of a gesture; works on a partial gesture.
/// A gesture with no valid sample yields an error.
Status extract_features(const Gesture& g, const FeatureParams& params, std::vector<float>* out);

/// Normalisation from a database's feature statistics, then group weights: each dimension
/// is centred on its mean and divided by its group's pooled standard deviation (so the
/// geometry inside a group - x against y, early against late steps - is kept).
struct FeatureNormalizer {
  std::vector<float> mean, inv_std;  ///< per dimension
  std::vector<float> weight;         ///< per dimension (from the group weights)
  void fit(const std::vector<std::vector<float>>& rows, const FeatureParams& params);
  void apply(std::vector<float>* v) const;  ///< (v - mean) * inv_std * weight
  std::string to_json() const;
  Status from_json(const std::string& text);
};

}  // namespace control
