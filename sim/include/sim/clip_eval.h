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

/// What the real-data evaluation measures (docs/sim-clips.md).
enum class RealEvalMode {
  /// Fit on the whole window, play it from the window's first frame (how much of the real
  /// motion the feature keeps).
  kReconstruct,
  /// Fit on the window's first half, play that motion from the middle frame on the second
  /// half (a forecast); also compared with plain ORCA toward each person's true end point.
  kForecast,
};

/// What the forecast mode plays on the second half (docs/sim-clips.md).
enum class ForecastRule {
  /// Each group of the first half's motion continues from its state at the middle frame: its
  /// mean at its velocity over the last cv_fit_time, its covariance held.
  kContinue,
  /// The first half's motion played again from the middle frame.
  kReplay,
};

/// Settings of the real-data evaluation. Units: seconds, metres.
struct RealEvalParams {
  RealEvalMode mode = RealEvalMode::kReconstruct;
  double window = 8.0;  ///< window length, s [> 0]; usually 8
  /// When no window of `window` s has min_agents characters present throughout (people cross
  /// the view faster than that, as in biwi_eth), windows of this length are evaluated instead,
  /// s [0 = none; > cv_fit_time; used only if < window]; RealEvalResult::window says which
  /// length was evaluated.
  double fallback_window = 0;
  double stride = 0;         ///< s between window starts [>= 0]; 0 = window (no overlap)
  double cv_fit_time = 0.8;  ///< s from the window start used to estimate the baseline's
                             ///< constant velocity [> 0, < window]; usually 0.4-0.8
  double max_gap = 1.0;      ///< a character with a longer gap inside the window is left out, s
  int min_agents = 5;        ///< windows with fewer characters present throughout are skipped
  int max_windows = 0;       ///< evaluate at most this many windows [>= 0]; 0 = all
  double dt = 1.0 / 30;      ///< simulation step, s [(0, 0.2]]
  ForecastRule forecast = ForecastRule::kContinue;  ///< forecast mode only
  MotionFitParams fit;    ///< crowd-motion fit (steps default to one per 0.4 s frame)
  CrowdSimDef sim;        ///< simulator settings (defaults for people; see .cpp)
  CommandParams command;  ///< playback settings (blend_time 0: start on the real motion)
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
  double orca_error = -1;                ///< forecast: ORCA toward the true end, normalised
                                         ///< (-1 in reconstruct mode)
};

struct RealEvalResult {
  double window = 0;      ///< window length evaluated, s (params.window or its fallback)
  bool fallback = false;  ///< true if no window of params.window s qualified (see fallback_window)
  int windows_skipped_requested = 0;  ///< with fallback: the windows of params.window s skipped
  std::vector<RealEvalWindow> windows;
  int windows_skipped = 0;             ///< too few characters present throughout
  double representation_error = 0;     ///< mean over windows
  double constant_velocity_error = 0;  ///< mean over windows
  double representation_final = 0;
  double constant_velocity_final = 0;
  double representation_median = 0;
  double constant_velocity_median = 0;
  int wins = 0;            ///< windows where ours < baseline
  double orca_error = -1;  ///< forecast: mean over windows of RealEvalWindow::orca_error
  int wins_orca = 0;       ///< forecast: windows where ours < ORCA toward the true end
};

/// The characters of `clip` present throughout [t0, t1] (first sample at or before t0, last at
/// or after t1, no gap longer than max_gap s inside), cut to the window, times shifted to 0.
CrowdClip present_window(const CrowdClip& clip, double t0, double t1, double max_gap);

/// Plays `motion` on a CrowdSim crowd (params.sim, params.command) put at the characters'
/// first positions of `real` with the velocities `vel0` (m/s), stepping params.dt, and returns
/// each agent's position at every step of `real` (paths[c][i]): the reconstruction mode of
/// evaluate_real, for figures.
Status play_motion_on(const ResampledClip& real, const std::vector<Vec2>& vel0,
                      const CrowdMotion& motion, const RealEvalParams& params,
                      std::vector<std::vector<Vec2>>* paths);

/// Cuts `clip` into windows, and on each (reconstruct mode; forecast: docs/sim-clips.md): keeps the
/// characters present throughout (first sample at or before the window start, last at or after its
/// end, no gap > max_gap), fits the crowd motion on them, puts a CrowdSim crowd at their real
/// first-frame positions, commands it with the fitted motion, steps it, and compares with the real
/// positions and with each person continuing the velocity of its first cv_fit_time seconds.
/// If none of these windows has min_agents characters and params.fallback_window > 0, the same is
/// done with windows of fallback_window s (result.window, result.fallback).
/// `progress` (may be empty) is called with (windows done, windows total).
Status evaluate_real(const CrowdClip& clip, const RealEvalParams& params, RealEvalResult* out,
                     const std::function<void(int, int)>& progress = {});

}  // namespace sim
