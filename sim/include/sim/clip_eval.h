// clip_eval.h - the real-data check: does the crowd-motion feature, played by the simulator,
// reproduce real pedestrian motion better than a constant-velocity baseline?
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "sim/clip.h"
#include "sim/crowd.h"
#include "sim/motion.h"
#include "sim/status.h"

namespace sim {

/// Settings of the real-data evaluation. Units: seconds, metres.
struct RealEvalParams {
  double window = 8.0;       ///< window length, s [> 0]; usually 8
  double stride = 0;         ///< s between window starts [>= 0]; 0 = window (no overlap)
  double cv_fit_time = 0.8;  ///< s from the window start used to estimate the baseline's
                             ///< constant velocity [> 0, < window]; usually 0.4-0.8
  double max_gap = 1.0;      ///< a character with a longer gap inside the window is left out, s
  int min_agents = 5;        ///< windows with fewer characters present throughout are skipped
  int max_windows = 0;       ///< evaluate at most this many windows [>= 0]; 0 = all
  double dt = 1.0 / 30;      ///< simulation step, s [(0, 0.2]]
  MotionFitParams fit;       ///< crowd-motion fit (steps default to one per 0.4 s frame)
  CrowdSimDef sim;           ///< simulator settings (defaults for people; see .cpp)
  CommandParams command;     ///< playback settings (blend_time 0: start on the real motion)
};

/// Default settings for ETH/UCY data (documented in docs/sim-clips.md).
RealEvalParams default_real_eval_params();

/// One window's figures. Errors are mean distances between predicted and real positions,
/// over the characters and the window's frames, divided by the real crowd's spread (RMS
/// distance from its centroid) at the window's end.
struct RealEvalWindow {
  double t0 = 0;                         ///< window start, s from the clip start
  int agents = 0;                        ///< characters present throughout the window
  int groups = 0;                        ///< groups of the fitted crowd motion
  double spread_end = 0;                 ///< m
  double representation_error = 0;       ///< ours, mean over frames, normalised
  double constant_velocity_error = 0;    ///< baseline, mean over frames, normalised
  double representation_final = 0;       ///< ours at the window's last frame, normalised
  double constant_velocity_final = 0;    ///< baseline at the last frame, normalised
  double representation_error_m = 0;     ///< ours, mean over frames, metres
  double constant_velocity_error_m = 0;  ///< baseline, metres
};

struct RealEvalResult {
  std::vector<RealEvalWindow> windows;
  int windows_skipped = 0;             ///< too few characters present throughout
  double representation_error = 0;     ///< mean over windows
  double constant_velocity_error = 0;  ///< mean over windows
  double representation_final = 0;
  double constant_velocity_final = 0;
  double representation_median = 0;
  double constant_velocity_median = 0;
  int wins = 0;  ///< windows where ours < baseline
};

/// Cuts `clip` into windows, and on each: keeps the characters present throughout (first
/// sample at or before the window start, last at or after its end, no gap > max_gap), fits
/// the crowd motion on them, puts a CrowdSim crowd at their real first-frame positions,
/// commands it with the fitted motion, steps it, and compares with the real positions and
/// with each person continuing the velocity of its first cv_fit_time seconds.
/// `progress` (may be empty) is called with (windows done, windows total).
Status evaluate_real(const CrowdClip& clip, const RealEvalParams& params, RealEvalResult* out,
                     const std::function<void(int, int)>& progress = {});

}  // namespace sim
