// bench_scene.h - `crowdctl bench sim --scene NAME`: one command to a scene's objective zones
// on sim::CrowdSim with its navigation mesh, and DetourCrowd on the same mesh side by side.
#pragma once
#include <string>

#include "sim/crowd.h"

namespace crowdctl {

struct SceneBenchOpts {
  std::string scene;           ///< content scene name (canyon, forest, two_gates, ...)
  int agents = 500;            ///< agents to spawn [1, 2000000]
  double scale = 1;            ///< scene geometry scaled by this (more room for big crowds)
                               ///< [0.25, 10]
  double max_time = 300;       ///< simulated seconds at most [1, 3600]
  double dt = 1.0 / 60;        ///< s per step [1e-3, 0.25]
  bool detour = true;          ///< also run DetourCrowd on the same scene
  bool nav = true;             ///< false: crowdsim without the mesh (local avoidance only)
  bool stop_when_done = true;  ///< stop once 99 % are in the zones and nobody moves
  std::string figure;          ///< PNG of the mesh, the routes and the crowd at 5 times ("" = none)
  std::string out_dir = "bench/results";  ///< a JSON file per run goes here ("" = none)
  bool json = false;                      ///< print the JSON on stdout as well
  bool quiet = false;
  unsigned seed = 1;
  int threads = 1;  ///< CrowdSimDef::threads of the crowdsim run [0, 64]; 0 = one per core
  /// CrowdSimDef::route_speed of the crowdsim run [0.05, 1] (default: the simulator's)
  double route_speed = sim::CrowdSimDef().route_speed;
};

/// Runs the scene benchmark; returns the process exit code (0 ok, 1 bad input or failure).
int run_scene_bench(const SceneBenchOpts& o);

}  // namespace crowdctl
