// cmd_bench.cpp - `crowdctl bench ...`: benchmarks that run side by side with their reference
// on the same data in one run and report ratios. Each family lives in its own bench_*.cpp.
#include "commands.h"

namespace crowdctl {
void register_bench_gmm(CLI::App& bench);          // bench_gmm.cpp (sim GMM vs scikit-learn)
void register_bench_sim(CLI::App& bench);          // bench_sim.cpp (circle scenario, DetourCrowd)
void register_bench_control(CLI::App& bench);      // bench_control.cpp (features, KNN, db build)
void register_bench_boxing(CLI::App& bench);       // bench_boxing.cpp (boxing analysis stages)
void register_bench_interaction(CLI::App& bench);  // bench_interaction.cpp (EMD vs POT, queries)

void register_bench(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks, side by side with their references");
  bench->require_subcommand(1);
  register_bench_gmm(*bench);
  register_bench_sim(*bench);
  register_bench_control(*bench);
  register_bench_boxing(*bench);
  register_bench_interaction(*bench);
}
}  // namespace crowdctl
