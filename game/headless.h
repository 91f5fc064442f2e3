// headless.h - the runs main() chooses between: an interactive or headless session (with
// --replay/--record/--report/--screenshot), the headless demo (--demo DIR) and the frame-time
// benchmark (--bench). All drive the same run_frame() of main.cpp.
#pragma once
#include <cstdint>
#include <string>

#include "app.h"

namespace game {

/// One frame of `dt` s of game time (main.cpp).
void run_frame(App& app, double dt);

int run_session(App& app);
int run_demo(App& app);
int run_bench(App& app);
/// Most frames a headless run through a replay may take [frames]: 24 h of game time at the
/// fixed 1/60 s step (an explicit --frames is bounded by its own range).
inline constexpr std::int64_t kMaxHeadlessFrames = 24LL * 3600 * 60;

/// Frames a headless run needs to play a replay ending at `end_time` s of game time and let
/// the crowd act on it for 8 s more; -1 when that is not finite or above kMaxHeadlessFrames
/// (absolute timestamps, t = 1e300). Computed in double and 64-bit: never overflows.
std::int64_t headless_replay_frames(double end_time);

/// The JSON report: centroids at start and end, groups at the end, answers to each gesture.
sim::Status write_report(const App& app, const std::string& path);

}  // namespace game
