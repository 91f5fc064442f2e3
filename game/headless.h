// headless.h - the runs main() chooses between: an interactive or headless session (with
// --replay/--record/--report/--screenshot), the headless demo (--demo DIR) and the frame-time
// benchmark (--bench). All drive the same run_frame() of main.cpp.
#pragma once
#include <string>

#include "app.h"

namespace game {

/// One frame of `dt` s of game time (main.cpp).
void run_frame(App& app, double dt);

int run_session(App& app);
int run_demo(App& app);
int run_bench(App& app);
/// The JSON report: centroids at start and end, groups at the end, answers to each gesture.
sim::Status write_report(const App& app, const std::string& path);

}  // namespace game
