// gmm.h - Gaussian mixture models with full covariances, fitted by EM (Eigen).
// Works in any dimension: 2-D positions, and long trajectory vectors for grouping.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "sim/status.h"

namespace sim {

/// Settings for one EM fit. Defaults match scikit-learn 1.2's GaussianMixture where it has
/// the same parameter (tol, reg_covar, max_iter), so results can be compared side by side.
struct GmmParams {
  int k = 1;                ///< number of components [1, n_samples]; clamped to the sample count
  int max_iter = 100;       ///< EM iterations per restart [1, 10000]
  double tol = 1e-3;        ///< stop when the mean log-likelihood gains less than this [>= 0]
  double reg_covar = 1e-6;  ///< added to covariance diagonals (units^2) [>= 0]; keeps them PD
  int restarts = 1;         ///< k-means++ initialisations tried; best likelihood kept [1, 100]
  std::uint64_t seed = 0;   ///< deterministic for a given seed
};

/// A fitted mixture. means[j] has `dim` entries, covs[j] is dim x dim.
struct Gmm {
  int dim = 0;
  std::vector<double> weights;  ///< mixing weights, sum to 1
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covs;
  double mean_log_likelihood = 0;  ///< per (weighted) sample, nats
  double total_weight = 0;         ///< sum of sample weights used in the fit (n if unweighted)
  int iterations = 0;
  bool converged = false;

  int k() const { return static_cast<int>(weights.size()); }
  /// Free parameters of a full-covariance mixture: (k-1) + k*d + k*d(d+1)/2.
  int num_parameters() const;
  /// BIC = -2 logL + p ln(n), with n the total sample weight. Lower is better.
  double bic() const;
  /// AIC = -2 logL + 2p. Lower is better.
  double aic() const;
  /// Per-sample log density log p(x) for each row of X (n x dim).
  Eigen::VectorXd score_samples(const Eigen::MatrixXd& X) const;
  /// Responsibilities (n x k), rows sum to 1.
  Eigen::MatrixXd predict_proba(const Eigen::MatrixXd& X) const;
  /// Most likely component for each row.
  std::vector<int> predict(const Eigen::MatrixXd& X) const;
};

/// Fits a mixture to the rows of X (n x dim). `sample_weights` may be empty (all 1) or hold
/// n non-negative finite weights. Fails (with a message) on empty/NaN input or bad params;
/// degenerate data (duplicates, collinear points, k > distinct points) still gives a valid,
/// regularised model.
Status fit_gmm(const Eigen::MatrixXd& X, const std::vector<double>& sample_weights,
               const GmmParams& params, Gmm* out);

/// The initial model of restart `restart` (weighted greedy k-means++ seeds refined by Lloyd
/// iterations; weights, means and covariances from the hard assignment), exactly as fit_gmm
/// starts EM from it. For side-by-side checks against another EM implementation.
Status gmm_initial_model(const Eigen::MatrixXd& X, const std::vector<double>& sample_weights,
                         const GmmParams& params, int restart, Gmm* out);

enum class Criterion { BIC, AIC };

/// Result of a model-selection sweep over k.
struct GmmSelection {
  Gmm best;
  std::vector<int> ks;         ///< the k values tried
  std::vector<double> scores;  ///< criterion value for each k (lower is better)
};

/// Fits k = k_min..k_max (clamped to the sample count) and keeps the lowest criterion.
Status select_gmm(const Eigen::MatrixXd& X, const std::vector<double>& sample_weights, int k_min,
                  int k_max, const GmmParams& params, Criterion criterion, GmmSelection* out);

/// The mixture with its widest component (largest weight x largest covariance eigenvalue
/// lambda) split in two along that eigenvector: means at +-offset sqrt(lambda) from the old
/// mean, the variance along the axis reduced to lambda / 4, half the weight each. A warm start
/// for k + 1 components (select_gmm_split).
Gmm split_widest_component(const Gmm& g, double offset = 0.6);

/// Greedy sweep k = 1, 2, ...: k = 1 from the k-means++ initialisation (params.restarts), each
/// larger k by EM from the previous k's fitted model with its widest component split
/// (split_widest_component, `split_offset`), so each k starts near a fitted model instead of
/// from scratch. Stops once `patience` larger k in a row have not lowered the criterion, or at
/// k_max (clamped to the sample count); keeps the lowest. ks/scores list the k tried.
Status select_gmm_split(const Eigen::MatrixXd& X, const std::vector<double>& sample_weights,
                        int k_max, const GmmParams& params, Criterion criterion, int patience,
                        GmmSelection* out, double split_offset = 0.6);

}  // namespace sim
