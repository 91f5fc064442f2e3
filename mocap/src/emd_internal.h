// emd_internal.h - private pieces shared by the two exact EMD solvers (emd_simplex.cpp, the
// default; emd.cpp, LEMON's network simplex kept as the reference). Not installed.
#pragma once
#include <cstdint>
#include <vector>

namespace mocap::interaction::detail {

/// Masses are solved exactly as integers in units of 1/kMassUnits.
constexpr double kMassUnits = 1099511627776.0;  // 2^40

/// Integer masses in units of 1/kMassUnits summing exactly to kMassUnits (largest remainder).
/// False if a mass is negative or not finite, or the total is not > 0 and finite.
bool integer_masses(const std::vector<double>& a, std::vector<int64_t>& out);

}  // namespace mocap::interaction::detail
