// baselines.h - the recognisers `crowdctl db eval` compares ours against:
//  (a) Gesture Coder translation/rotation/scaling features only (KNN as ours),
//  (b) the $P point-cloud recogniser (Vatavu, Anthony, Wobbrock 2012): nearest template's label,
//  (c) DTW on the finger-centroid trajectory (crowd-local coordinates): nearest template's label.
// Around every recogniser the pipeline is ours (query.cpp): taps are no command, the motion is
// the interpolation of the K nearest examples' motions with ours' weights, and the gesture's
// placement is applied; they reject with the same quantile rule as ours on their own distances.
#pragma once
#include <memory>
#include <vector>

#include "control/eval.h"

namespace control {

std::unique_ptr<Recognizer> make_gesture_coder_trs(const KnnParams& kp);
std::unique_ptr<Recognizer> make_dollar_p(const KnnParams& kp, int points = 32);
std::unique_ptr<Recognizer> make_centroid_dtw(const KnnParams& kp, int points = 32);

/// $P: resampled, scale- and translation-normalised point cloud of all strokes.
std::vector<Vec2> dollar_p_cloud(const Gesture& g, int points);
/// $P greedy cloud distance (symmetric: min of both directions).
double dollar_p_distance(const std::vector<Vec2>& a, const std::vector<Vec2>& b);
/// Finger-centroid trajectory resampled to `points` normalised times (crowd-local).
std::vector<Vec2> centroid_trajectory(const Gesture& g, int points);
/// DTW distance (sum of Euclidean step costs / path length) between two trajectories.
double dtw_distance(const std::vector<Vec2>& a, const std::vector<Vec2>& b, int band = -1);

}  // namespace control
