// crowd_bench.h - what the two crowd benchmarks (`bench sim`: bench_sim.cpp, circle scenario;
// `bench sim --scene`: bench_scene.cpp) share: per-step timing, the figures every engine's run
// reports, and DetourCrowd (Recast Navigation's crowd, Debian librecast-dev) set up the same
// way for both.
#pragma once
#include <chrono>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/types.h"

class dtCrowd;
class dtNavMesh;

namespace crowdctl {

/// CPU time of the calling thread, ms: robust when the machine is shared (wall time is also
/// reported).
double thread_cpu_ms();
/// CPU time of the whole process (every thread), ms: with a threaded step the calling
/// thread's CPU time is only its share.
double process_cpu_ms();

/// Each step's wall time and the calling thread's CPU time, ms.
struct StepTimes {
  std::vector<double> wall_ms, cpu_ms;
  void reserve(int steps) {
    wall_ms.reserve(steps);
    cpu_ms.reserve(steps);
  }
  /// Runs step() and records its times.
  template <class Step>
  void time(Step&& step) {
    const double c0 = thread_cpu_ms();
    const auto t0 = std::chrono::steady_clock::now();
    step();
    const auto t1 = std::chrono::steady_clock::now();
    cpu_ms.push_back(thread_cpu_ms() - c0);
    wall_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
};

/// Statistics of a series of per-step times, ms (all 0 for an empty series).
struct TimeSummary {
  double mean = 0, median = 0, p95 = 0, max = 0;
  double worst_window = 0;  ///< the worst mean over 100 consecutive steps (whole run if fewer)
};
TimeSummary summarize(const std::vector<double>& ms);

/// The figures of one engine's run that both crowd benchmarks report.
struct EngineRun {
  std::string engine;  ///< "crowdsim" or "detourcrowd"
  int agents = 0, steps = 0;
  double mean_ms = 0, median_ms = 0, p95_ms = 0;  ///< wall time per step
  double cpu_mean_ms = 0;                         ///< the stepping thread's CPU time per step
  double min_distance = 0;                        ///< closest two agents came, m
  bool overlap_failure = false;                   ///< min_distance < 2 radius - 1 % of it
  std::string note;
  /// Fills steps and the wall and CPU means, medians and p95 from t.
  void set_times(const StepTimes& t);
  /// Sets min_distance and overlap_failure (overlap by more than 1 % of the radius).
  void set_min_distance(double d, double radius);
};
/// EngineRun's fields under their JSON names ("note" only when there is one).
nlohmann::json to_json(const EngineRun& r);

/// A DetourCrowd on one navigation mesh tile, with the agent settings both benchmarks use:
/// the Recast demo's "high quality" avoidance (adaptive sampling, type 3), separation and
/// path optimisation on.
class DetourRun {
 public:
  struct Agent {
    double radius = 1.5, max_speed = 2, max_accel = 1e6, query_range = 15;
  };
  /// Takes the tile (allocated with dtAlloc, owned from here) of a Detour navmesh; "" on
  /// success, else what failed.
  std::string init(unsigned char* tile, int size, int max_agents, const Agent& agent);
  DetourRun() = default;
  DetourRun(const DetourRun&) = delete;
  DetourRun& operator=(const DetourRun&) = delete;
  ~DetourRun();
  /// Adds an agent at start heading for target (the mesh point nearest it); its index or -1.
  int add(sim::Vec2 start, sim::Vec2 target);
  void step(double dt);
  sim::Vec2 position(int index) const;

 private:
  dtNavMesh* nav_ = nullptr;
  dtCrowd* crowd_ = nullptr;
  Agent agent_;
};

}  // namespace crowdctl
