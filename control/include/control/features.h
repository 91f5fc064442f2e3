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
inline constexpr int kFeatureVersion = 1;

struct FeatureParams {
  int steps = 16;   ///< normalised time steps [2, 128]
  // Group weights (multiply each group's normalised entries) [>= 0]; documented in features.cpp.
  double w_translation = 1.0;
  double w_rotation = 1.0;
  double w_scaling = 1.0;
  double w_obb = 0.5;
  double w_start = 0.5;
  double w_fingers = 0.25;
};

/// Names of the feature groups, with [begin, end) index ranges in the vector.
struct FeatureLayout {
  struct Group { std::string name; int begin, end; double weight; };
  std::vector<Group> groups;
  int dim = 0;
};
FeatureLayout feature_layout(const FeatureParams& params = FeatureParams());

/// Raw (un-normalised, unweighted) feature vector of a gesture; works on a partial gesture.
/// A gesture with no valid sample yields an error.
Status extract_features(const Gesture& g, const FeatureParams& params, std::vector<float>* out);

/// Per-dimension normalisation from a database's feature statistics, then group weights.
struct FeatureNormalizer {
  std::vector<float> mean, inv_std;   ///< per dimension
  std::vector<float> weight;          ///< per dimension (from the group weights)
  void fit(const std::vector<std::vector<float>>& rows, const FeatureParams& params);
  void apply(std::vector<float>* v) const;  ///< (v - mean) * inv_std * weight
  std::string to_json() const;
  Status from_json(const std::string& text);
};

}  // namespace control
