// mds.h - classical multidimensional scaling of a distance matrix.
#pragma once
#include <Eigen/Core>
#include <vector>

namespace mocap::interaction {

/// Classical (Torgerson) MDS: coordinates (n x dims) whose Euclidean distances approximate the
/// symmetric distance matrix `d` (n x n, zero diagonal). Asymmetric input is symmetrised.
Eigen::MatrixXd classical_mds(const std::vector<std::vector<double>>& d, int dims = 2);

}  // namespace mocap::interaction
