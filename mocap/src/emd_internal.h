// emd_internal.h - private pieces shared by the two exact EMD solvers (emd_simplex.cpp, the
// default; emd.cpp, LEMON's network simplex kept as the reference). Not installed.
#pragma once
#include <cstdint>
#include <vector>

#include "mocap/emd.h"

namespace mocap::interaction::detail {

/// Masses are solved exactly as integers in units of 1/kMassUnits.
constexpr double kMassUnits = 1099511627776.0;  // 2^40

/// Integer masses in units of 1/kMassUnits summing exactly to kMassUnits (largest remainder).
/// False if a mass is negative or not finite, or the total is not > 0 and finite.
bool integer_masses(const std::vector<double>& a, std::vector<int64_t>& out);

/// An EMD problem after validation, with zero-mass items left out (they carry no flow).
struct ReducedProblem {
  std::vector<int64_t> ia, ib;  ///< integer masses of every item
  std::vector<int> ra, rb;      ///< the items with mass > 0
};

/// The preparation both solvers share: validates sizes, masses and costs (false: bad input,
/// the solver returns -1), clears `flow`, computes integer masses and drops zero-mass items.
/// With a single source or sink the flow is forced: `*forced` receives its cost and `flow` the
/// flows; otherwise `*forced` is -1 and `r` is the problem left to solve.
bool reduce_problem(const std::vector<double>& a, const std::vector<double>& b,
                    const std::vector<double>& cost, std::vector<Flow>* flow, ReducedProblem* r,
                    double* forced);

}  // namespace mocap::interaction::detail
