// bench.h - `crowdctl bench ...`: benchmarks that run side by side with their reference on the
// same data in one run and report ratios (library crowdctl_bench, linked by crowdctl). Each
// family lives in its own bench_*.cpp and registers itself under the `bench` command.
#pragma once
#include <CLI/CLI.hpp>

#include "cli_numbers.h"  // cli::Real, cli::Integer: the numeric option checks
#include "cli_util.h"     // default_real_data_dir

namespace crowdctl {
/// The `bench` command and all its families (cmd_bench.cpp).
void register_bench(CLI::App& app);

void register_bench_gmm(CLI::App& bench);          // bench_gmm.cpp (sim GMM vs scikit-learn)
void register_bench_sim(CLI::App& bench);          // bench_sim.cpp (circle scenario, DetourCrowd)
void register_bench_control(CLI::App& bench);      // bench_control.cpp (features, KNN, db build)
void register_bench_boxing(CLI::App& bench);       // bench_boxing.cpp (boxing analysis stages)
void register_bench_interaction(CLI::App& bench);  // bench_interaction.cpp (EMD vs POT, queries)
}  // namespace crowdctl
