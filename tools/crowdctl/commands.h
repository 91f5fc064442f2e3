// commands.h - each subcommand family registers itself on the top-level CLI11 app.
#pragma once
#include <CLI/CLI.hpp>

#include "cli_numbers.h"  // cli::Real, cli::Integer: the numeric option checks

namespace crowdctl {
void register_clip(CLI::App& app);         // cmd_clip.cpp: crowd clips (sim/, content/)
void register_bench(CLI::App& app);        // cmd_bench.cpp: benchmarks side by side with references
void register_db(CLI::App& app);           // cmd_db.cpp: the example database (control/)
void register_boxing(CLI::App& app);       // cmd_boxing.cpp: boxing skill graphs (mocap/)
void register_interaction(CLI::App& app);  // cmd_interaction.cpp: interaction retrieval (mocap/)
/// cmd_interaction_adapt.cpp: `interaction adapt` and `adapt-eval` under the interaction command
void register_interaction_adapt(CLI::App* interaction);

/// The top-level app's settings and every subcommand family (what main() parses).
void register_all(CLI::App& app);

/// The real-data directory: --data option, else $CROWDCTL_REAL_DATA, else ../shared/data
/// relative to the current directory if it exists; empty if none.
std::string default_real_data_dir();
}  // namespace crowdctl
