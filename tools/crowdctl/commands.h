// commands.h - each subcommand family registers itself on the top-level CLI11 app.
#pragma once
#include <CLI/CLI.hpp>

#include "cli_numbers.h"  // cli::Real, cli::Integer: the numeric option checks
#include "cli_util.h"     // default_real_data_dir

namespace crowdctl {
void register_clip(CLI::App& app);         // cmd_clip.cpp: crowd clips (sim/, content/)
void register_db(CLI::App& app);           // cmd_db.cpp: the example database (control/)
void register_boxing(CLI::App& app);       // cmd_boxing.cpp: boxing skill graphs (mocap/)
void register_interaction(CLI::App& app);  // cmd_interaction.cpp: interaction retrieval (mocap/)
/// cmd_interaction_adapt.cpp: `interaction adapt` and `adapt-eval` under the interaction command
void register_interaction_adapt(CLI::App* interaction);

/// The top-level app's settings and every subcommand family (what main() parses), with the
/// benchmarks of bench/src (register_bench, bench.h).
void register_all(CLI::App& app);
}  // namespace crowdctl
