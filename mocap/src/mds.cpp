// mds.cpp - classical MDS (see mds.h).
#include "mocap/mds.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace mocap::interaction {

Eigen::MatrixXd classical_mds(const std::vector<std::vector<double>>& d, int dims) {
  const int n = static_cast<int>(d.size());
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(n, dims);
  if (n == 0) return out;
  Eigen::MatrixXd D2(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double v = 0.5 * (d[i][j] + d[j][i]);
      D2(i, j) = std::isfinite(v) ? v * v : 0.0;
    }
  const Eigen::MatrixXd J =
      Eigen::MatrixXd::Identity(n, n) - Eigen::MatrixXd::Constant(n, n, 1.0 / n);
  const Eigen::MatrixXd B = -0.5 * J * D2 * J;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(B);
  for (int k = 0; k < dims && k < n; ++k) {
    const int idx = n - 1 - k;  // eigenvalues ascending
    const double lambda = std::max(es.eigenvalues()[idx], 0.0);
    out.col(k) = es.eigenvectors().col(idx) * std::sqrt(lambda);
  }
  return out;
}

}  // namespace mocap::interaction
