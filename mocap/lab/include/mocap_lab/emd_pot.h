// emd_pot.h - side-by-side reference: runs POT's ot.emd2 (bench/emd_pot.py under
// /usr/bin/python3) on the same problems, for the EMD test and `crowdctl bench interaction`.
#pragma once
#include <string>
#include <vector>

#include "mocap/interaction.h"

namespace mocap::interaction {

struct EmdProblem {
  std::vector<double> a, b, cost;  ///< cost row-major a.size() x b.size()
};

/// Random problem: n x m, masses uniform in (0.01, 1], costs = Euclidean distances of random
/// points in the unit cube (`seed` makes it reproducible).
EmdProblem random_emd_problem(int n, int m, unsigned seed);

/// Locates bench/emd_pot.py: `hint` (a source dir) first, then ./bench, ../bench, and
/// $CROWDCTL_SOURCE_DIR/bench. Empty if not found.
std::string find_emd_pot_script(const std::string& hint = "");

/// True if /usr/bin/python3 can import ot (POT).
bool pot_available();

/// Runs POT on the problems: values[i] = ot.emd2 value, seconds[i] = best-of-`repeat` time of
/// one solve. Error if python/POT/script is missing or the output cannot be parsed.
sim::Status run_pot(const std::string& script, const std::vector<EmdProblem>& problems, int repeat,
                    std::vector<double>* values, std::vector<double>* seconds);

}  // namespace mocap::interaction
