// cmd_bench.cpp - `crowdctl bench ...` (see bench.h).
#include "bench.h"

namespace crowdctl {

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
