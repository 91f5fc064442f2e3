// gmm.cpp - Gaussian mixtures with full covariances fitted by EM (Eigen).
//
// [SECTION] Helpers (validation, RNG, data scale)
// [SECTION] Initialisation (weighted greedy k-means++, Lloyd refinement)
// [SECTION] EM, any dimension (Cholesky per component)
// [SECTION] EM, 2-D fast path (closed-form 2x2 inverse/determinant, vectorised exp/log)
// [SECTION] Public API (fit_gmm, select_gmm, Gmm methods)
//
// The EM loop mirrors scikit-learn 1.2's GaussianMixture so results compare side by side:
// each iteration is E-step (mean log-likelihood of the current parameters) then M-step, and it
// stops when the mean log-likelihood changes by less than `tol`. M-step: nk = sum(resp) + 10 eps,
// means = resp^T X / nk, covariances = centred scatter / nk + reg_covar I, weights = nk / n.
#include "sim/gmm.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <sstream>

namespace sim {
namespace {

// [SECTION] Helpers

constexpr double kLog2Pi = 1.8378770664093453;  // log(2 pi)
constexpr double kEps = std::numeric_limits<double>::epsilon();

/// splitmix64: small deterministic RNG (identical results on every platform and library).
struct Rng {
  std::uint64_t s;
  explicit Rng(std::uint64_t seed) : s(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

/// Index drawn with probability proportional to `p` (non-negative, total > 0).
int draw(const double* p, int n, double total, Rng& rng) {
  double u = rng.uniform() * total, acc = 0;
  int last_pos = -1;
  for (int i = 0; i < n; ++i) {
    if (p[i] <= 0) continue;
    acc += p[i];
    last_pos = i;
    if (u < acc) return i;
  }
  return last_pos >= 0 ? last_pos : 0;  // rounding at the end of the range
}

Status validate(const Eigen::MatrixXd& X, const std::vector<double>& w, const GmmParams& p) {
  if (X.rows() == 0 || X.cols() == 0) {
    std::ostringstream os;
    os << "fit_gmm: no data (X is " << X.rows() << " x " << X.cols()
       << "); expected at least one sample of dimension >= 1";
    return Status::Error(os.str());
  }
  for (Eigen::Index c = 0; c < X.cols(); ++c)
    for (Eigen::Index r = 0; r < X.rows(); ++r)
      if (!std::isfinite(X(r, c))) {
        std::ostringstream os;
        os << "fit_gmm: sample " << r << " coordinate " << c << " is " << X(r, c)
           << "; expected a finite number";
        return Status::Error(os.str());
      }
  if (!w.empty()) {
    if (static_cast<Eigen::Index>(w.size()) != X.rows()) {
      std::ostringstream os;
      os << "fit_gmm: " << w.size() << " sample weights for " << X.rows()
         << " samples; expected one weight per sample (or none)";
      return Status::Error(os.str());
    }
    double total = 0;
    for (size_t i = 0; i < w.size(); ++i) {
      if (!std::isfinite(w[i]) || w[i] < 0) {
        std::ostringstream os;
        os << "fit_gmm: sample weight " << i << " is " << w[i]
           << "; expected a finite number >= 0";
        return Status::Error(os.str());
      }
      total += w[i];
    }
    if (!(total > 0) || !std::isfinite(total))
      return Status::Error("fit_gmm: sample weights sum to " + std::to_string(total) +
                           "; expected a positive finite total");
  }
  if (p.k < 1) return Status::Error("fit_gmm: k = " + std::to_string(p.k) + "; expected k >= 1");
  if (p.max_iter < 1 || p.max_iter > 10000)
    return Status::Error("fit_gmm: max_iter = " + std::to_string(p.max_iter) +
                         "; expected 1..10000");
  if (!std::isfinite(p.tol) || p.tol < 0)
    return Status::Error("fit_gmm: tol = " + std::to_string(p.tol) + "; expected >= 0");
  if (!std::isfinite(p.reg_covar) || p.reg_covar < 0)
    return Status::Error("fit_gmm: reg_covar = " + std::to_string(p.reg_covar) +
                         "; expected >= 0");
  if (p.restarts < 1 || p.restarts > 100)
    return Status::Error("fit_gmm: restarts = " + std::to_string(p.restarts) +
                         "; expected 1..100");
  return Status::Ok();
}

/// Prepared data: X, weights (always present), total weight, a variance scale for jitter.
struct Data {
  const Eigen::MatrixXd* X = nullptr;
  Eigen::ArrayXd w;
  double total = 0;
  double scale2 = 1;  // mean weighted variance per dimension (or 1 if the data is a point)
  int positive = 0;   // samples with weight > 0
  bool unit_weights = true;
};

Data prepare(const Eigen::MatrixXd& X, const std::vector<double>& sw) {
  Data d;
  d.X = &X;
  const Eigen::Index n = X.rows();
  if (sw.empty()) {
    d.w = Eigen::ArrayXd::Ones(n);
  } else {
    d.w = Eigen::Map<const Eigen::ArrayXd>(sw.data(), n);
    d.unit_weights = (d.w == 1.0).all();
  }
  d.total = d.w.sum();
  d.positive = static_cast<int>((d.w > 0).count());
  Eigen::RowVectorXd mean = (X.array().colwise() * d.w).colwise().sum().matrix() / d.total;
  double var = 0;
  for (Eigen::Index c = 0; c < X.cols(); ++c)
    var += (d.w * (X.col(c).array() - mean(c)).square()).sum() / d.total;
  var /= static_cast<double>(X.cols());
  double mag = mean.squaredNorm() / static_cast<double>(X.cols());
  d.scale2 = var > 0 ? var : (mag > 0 ? mag : 1.0);
  return d;
}

/// Makes `cov` symmetric positive definite, adding jitter relative to the data scale if needed.
/// Returns the Cholesky factor.
Eigen::LLT<Eigen::MatrixXd> make_pd(Eigen::MatrixXd& cov, double scale2) {
  cov = 0.5 * (cov + cov.transpose()).eval();
  Eigen::LLT<Eigen::MatrixXd> llt(cov);
  double jitter = 1e-12 * scale2;
  for (int attempt = 0; llt.info() != Eigen::Success && attempt < 40; ++attempt) {
    cov.diagonal().array() += jitter;
    llt.compute(cov);
    jitter *= 10;
  }
  return llt;
}

// [SECTION] Initialisation

/// Weighted greedy k-means++ (as scikit-learn: 2 + ln k local trials per centre), then Lloyd
/// iterations until the assignment is stable; the hard assignment gives the first weights,
/// means and covariances (empty clusters get the global covariance and a tiny weight).
Gmm initialise(const Data& d, int k, double reg, std::uint64_t seed) {
  const Eigen::MatrixXd& X = *d.X;
  const int n = static_cast<int>(X.rows()), dim = static_cast<int>(X.cols());
  Rng rng(seed);
  Eigen::MatrixXd centres(k, dim);
  Eigen::ArrayXd d2(n), cand(n), best_cand(n), pw(n);

  auto dist2_to = [&](const Eigen::RowVectorXd& c, Eigen::ArrayXd& out) {
    out = (X.rowwise() - c).rowwise().squaredNorm().array();
  };
  int first = draw(d.w.data(), n, d.total, rng);
  centres.row(0) = X.row(first);
  dist2_to(centres.row(0), d2);
  const int trials = 2 + static_cast<int>(std::log(static_cast<double>(k)));
  for (int c = 1; c < k; ++c) {
    pw = d2 * d.w;
    double pot = pw.sum();
    int best = -1;
    double best_pot = std::numeric_limits<double>::infinity();
    for (int t = 0; t < trials; ++t) {
      int idx = pot > 0 ? draw(pw.data(), n, pot, rng) : draw(d.w.data(), n, d.total, rng);
      dist2_to(X.row(idx), cand);
      cand = cand.min(d2);
      double cpot = (cand * d.w).sum();
      if (cpot < best_pot) {
        best_pot = cpot;
        best = idx;
        best_cand = cand;
      }
    }
    centres.row(c) = X.row(best);
    d2 = best_cand;
  }

  // Lloyd refinement.
  std::vector<int> label(n, -1);
  Eigen::VectorXd cnt(k);
  Eigen::MatrixXd sums(k, dim);
  for (int iter = 0; iter < 30; ++iter) {
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      int bj = 0;
      double bd = std::numeric_limits<double>::infinity();
      for (int j = 0; j < k; ++j) {
        double dd = (X.row(i) - centres.row(j)).squaredNorm();
        if (dd < bd) {
          bd = dd;
          bj = j;
        }
      }
      if (label[i] != bj) {
        label[i] = bj;
        changed = true;
      }
    }
    if (!changed && iter > 0) break;
    cnt.setZero();
    sums.setZero();
    for (int i = 0; i < n; ++i) {
      cnt(label[i]) += d.w(i);
      sums.row(label[i]) += d.w(i) * X.row(i);
    }
    for (int j = 0; j < k; ++j)
      if (cnt(j) > 0) centres.row(j) = sums.row(j) / cnt(j);
  }

  Gmm g;
  g.dim = dim;
  g.weights.assign(k, 0.0);
  g.means.assign(k, Eigen::VectorXd::Zero(dim));
  g.covs.assign(k, Eigen::MatrixXd::Zero(dim, dim));
  Eigen::VectorXd gmean = ((X.array().colwise() * d.w).colwise().sum() / d.total).transpose();
  Eigen::MatrixXd gcov = Eigen::MatrixXd::Zero(dim, dim);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd df = X.row(i).transpose() - gmean;
    gcov += d.w(i) * df * df.transpose();
  }
  gcov /= d.total;
  cnt.setZero();
  for (int i = 0; i < n; ++i) cnt(label[i]) += d.w(i);
  for (int j = 0; j < k; ++j) g.means[j] = centres.row(j).transpose();
  for (int i = 0; i < n; ++i) {
    if (d.w(i) == 0) continue;
    int j = label[i];
    Eigen::VectorXd df = X.row(i).transpose() - g.means[j];
    g.covs[j] += d.w(i) * df * df.transpose();
  }
  double wsum = 0;
  for (int j = 0; j < k; ++j) {
    double nk = cnt(j) + 10 * kEps;
    if (cnt(j) > 0) {
      g.covs[j] /= nk;
    } else {
      g.covs[j] = gcov;
    }
    g.covs[j].diagonal().array() += reg;
    make_pd(g.covs[j], d.scale2);
    g.weights[j] = nk;
    wsum += nk;
  }
  for (double& wj : g.weights) wj /= wsum;
  return g;
}

// [SECTION] EM, any dimension

/// Workspace for the general path: log densities (n x k).
void em_general(const Data& d, const GmmParams& p, Gmm& g) {
  const Eigen::MatrixXd& X = *d.X;
  const int n = static_cast<int>(X.rows()), dim = static_cast<int>(X.cols()), k = g.k();
  Eigen::MatrixXd logp(n, k), diff(n, dim);
  Eigen::ArrayXd lse(n), wr(n);

  auto estep = [&]() -> double {
    for (int j = 0; j < k; ++j) {
      Eigen::LLT<Eigen::MatrixXd> llt = make_pd(g.covs[j], d.scale2);
      Eigen::MatrixXd L = llt.matrixL();
      double logdet = 2 * L.diagonal().array().log().sum();
      diff = X.rowwise() - g.means[j].transpose();
      // Solve L z = diff^T for each sample: z^T = diff L^{-T}.
      Eigen::MatrixXd z = L.triangularView<Eigen::Lower>().solve(diff.transpose());
      logp.col(j) = (std::log(g.weights[j]) - 0.5 * (dim * kLog2Pi + logdet) -
                     0.5 * z.colwise().squaredNorm().transpose().array())
                        .matrix();
    }
    Eigen::VectorXd mx = logp.rowwise().maxCoeff();
    for (int i = 0; i < n; ++i) {
      double s = (logp.row(i).array() - mx(i)).exp().sum();
      lse(i) = mx(i) + std::log(s);
    }
    return (d.w * lse).sum() / d.total;
  };
  auto mstep = [&]() {
    for (int j = 0; j < k; ++j) {
      wr = d.w * (logp.col(j).array() - lse).exp();
      double nk = wr.sum() + 10 * kEps;
      g.weights[j] = nk / d.total;
      if (wr.sum() < 1e-12 * d.total) continue;  // empty component: keep its mean and covariance
      g.means[j] = (X.transpose() * wr.matrix()) / nk;
      diff = X.rowwise() - g.means[j].transpose();
      g.covs[j] = (diff.array().colwise() * wr).matrix().transpose() * diff / nk;
      g.covs[j].diagonal().array() += p.reg_covar;
    }
    double ws = 0;
    for (double wj : g.weights) ws += wj;
    for (double& wj : g.weights) wj /= ws;
  };

  double prev = -std::numeric_limits<double>::infinity();
  g.converged = false;
  g.iterations = 0;
  for (int it = 1; it <= p.max_iter; ++it) {
    double ll = estep();
    mstep();
    g.iterations = it;
    if (std::abs(ll - prev) < p.tol) {
      g.converged = true;
      break;
    }
    prev = ll;
  }
  for (auto& c : g.covs) make_pd(c, d.scale2);
  g.mean_log_likelihood = estep();
}

// [SECTION] EM, 2-D fast path

/// 2-D EM with closed-form 2x2 inverses and determinants. Densities are evaluated in the
/// linear domain with vectorised exp/log over contiguous columns; rows whose total density
/// under- or overflows are redone in the log domain (log-sum-exp), so far outliers stay exact.
/// All buffers are allocated once per fit.
void em_2d(const Data& d, const GmmParams& p, Gmm& g) {
  const Eigen::MatrixXd& X = *d.X;
  const Eigen::Index n = X.rows();
  const int k = g.k();
  const auto x = X.col(0).array();
  const auto y = X.col(1).array();
  Eigen::ArrayXXd P(n, k);  // density of each component (times its weight), possibly rescaled
  Eigen::ArrayXd s(n), off(n), ws(n), r(n), dx(n), dy(n);
  std::vector<double> cst(k), ia(k), ib(k), ic(k), mxs(k), mys(k);
  constexpr double kTiny = 1e-280, kHuge = 1e280;

  auto load = [&](int j) {
    double a = g.covs[j](0, 0), b = 0.5 * (g.covs[j](0, 1) + g.covs[j](1, 0)), c = g.covs[j](1, 1);
    double det = a * c - b * b;
    double jitter = 1e-12 * d.scale2;
    while (!(a > 0 && c > 0 && det > 1e-14 * a * c) && jitter < 1e30) {
      a += jitter;
      c += jitter;
      det = a * c - b * b;
      jitter *= 10;
    }
    g.covs[j] << a, b, b, c;
    cst[j] = std::log(g.weights[j]) - kLog2Pi - 0.5 * std::log(det);
    ia[j] = c / det;
    ib[j] = -b / det;
    ic[j] = a / det;
    mxs[j] = g.means[j](0);
    mys[j] = g.means[j](1);
  };

  auto estep = [&]() -> double {
    for (int j = 0; j < k; ++j) load(j);
    for (int j = 0; j < k; ++j) {
      const double mx = mxs[j], my = mys[j], A = -0.5 * ia[j], B = -ib[j], C = -0.5 * ic[j],
                   K = cst[j];
      P.col(j) = (K + A * (x - mx).square() + B * (x - mx) * (y - my) + C * (y - my).square()).exp();
    }
    s = P.col(0);
    for (int j = 1; j < k; ++j) s += P.col(j);
    off.setZero();
    if (!(s.minCoeff() > kTiny && s.maxCoeff() < kHuge)) {
      for (Eigen::Index i = 0; i < n; ++i) {
        if (s(i) > kTiny && s(i) < kHuge) continue;
        double lp[64], m = -std::numeric_limits<double>::infinity();
        std::vector<double> big;
        double* l = lp;
        if (k > 64) {
          big.resize(k);
          l = big.data();
        }
        for (int j = 0; j < k; ++j) {
          double ddx = x(i) - mxs[j], ddy = y(i) - mys[j];
          l[j] = cst[j] - 0.5 * (ia[j] * ddx * ddx + 2 * ib[j] * ddx * ddy + ic[j] * ddy * ddy);
          m = std::max(m, l[j]);
        }
        double tot = 0;
        for (int j = 0; j < k; ++j) tot += (P(i, j) = std::exp(l[j] - m));
        s(i) = tot;
        off(i) = m;
      }
    }
    if (d.unit_weights) return (off + s.log()).sum() / d.total;
    return (d.w * (off + s.log())).sum() / d.total;
  };
  auto mstep = [&]() {
    ws = d.w / s;
    double wsum = 0;
    for (int j = 0; j < k; ++j) {
      r = P.col(j) * ws;
      double raw = r.sum();
      double nk = raw + 10 * kEps;
      g.weights[j] = nk / d.total;
      wsum += g.weights[j];
      if (raw < 1e-12 * d.total) continue;  // empty component: keep its mean and covariance
      double mx = (r * x).sum() / nk, my = (r * y).sum() / nk;
      dx = x - mx;
      dy = y - my;
      double sxx = (r * dx.square()).sum() / nk, sxy = (r * dx * dy).sum() / nk,
             syy = (r * dy.square()).sum() / nk;
      g.means[j] << mx, my;
      g.covs[j] << sxx + p.reg_covar, sxy, sxy, syy + p.reg_covar;
    }
    for (double& wj : g.weights) wj /= wsum;
  };

  double prev = -std::numeric_limits<double>::infinity();
  g.converged = false;
  g.iterations = 0;
  for (int it = 1; it <= p.max_iter; ++it) {
    double ll = estep();
    mstep();
    g.iterations = it;
    if (std::abs(ll - prev) < p.tol) {
      g.converged = true;
      break;
    }
    prev = ll;
  }
  g.mean_log_likelihood = estep();  // also makes the final covariances PD (load())
}

Status fit_one(const Data& d, const GmmParams& p, std::uint64_t seed, Gmm* out) {
  int k = std::min(p.k, std::max(1, d.positive));
  Gmm g = initialise(d, k, p.reg_covar, seed);
  g.total_weight = d.total;
  if (g.dim == 2)
    em_2d(d, p, g);
  else
    em_general(d, p, g);
  if (!std::isfinite(g.mean_log_likelihood))
    return Status::Error("fit_gmm: the log-likelihood is not finite (data scale out of range?)");
  *out = std::move(g);
  return Status::Ok();
}

std::uint64_t restart_seed(std::uint64_t seed, int restart) {
  Rng r(seed ^ (0xA0761D6478BD642Full * static_cast<std::uint64_t>(restart + 1)));
  return r.next();
}

}  // namespace

// [SECTION] Public API

int Gmm::num_parameters() const {
  const int kk = k(), d = dim;
  return (kk - 1) + kk * d + kk * d * (d + 1) / 2;
}

double Gmm::bic() const {
  double n = total_weight > 0 ? total_weight : 1.0;
  return -2.0 * mean_log_likelihood * total_weight + num_parameters() * std::log(n);
}

double Gmm::aic() const {
  return -2.0 * mean_log_likelihood * total_weight + 2.0 * num_parameters();
}

Eigen::VectorXd Gmm::score_samples(const Eigen::MatrixXd& X) const {
  assert(X.cols() == dim && "score_samples: X must have `dim` columns");
  const Eigen::Index n = X.rows();
  Eigen::MatrixXd logp(n, k());
  for (int j = 0; j < k(); ++j) {
    Eigen::MatrixXd c = covs[j];
    Eigen::LLT<Eigen::MatrixXd> llt = make_pd(c, 1.0);
    Eigen::MatrixXd L = llt.matrixL();
    double logdet = 2 * L.diagonal().array().log().sum();
    Eigen::MatrixXd diff = X.rowwise() - means[j].transpose();
    Eigen::MatrixXd z = L.triangularView<Eigen::Lower>().solve(diff.transpose());
    logp.col(j) = (std::log(weights[j]) - 0.5 * (dim * kLog2Pi + logdet) -
                   0.5 * z.colwise().squaredNorm().transpose().array())
                      .matrix();
  }
  Eigen::VectorXd out(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    double m = logp.row(i).maxCoeff();
    out(i) = m + std::log((logp.row(i).array() - m).exp().sum());
  }
  return out;
}

Eigen::MatrixXd Gmm::predict_proba(const Eigen::MatrixXd& X) const {
  assert(X.cols() == dim && "predict_proba: X must have `dim` columns");
  const Eigen::Index n = X.rows();
  Eigen::MatrixXd logp(n, k());
  for (int j = 0; j < k(); ++j) {
    Eigen::MatrixXd c = covs[j];
    Eigen::LLT<Eigen::MatrixXd> llt = make_pd(c, 1.0);
    Eigen::MatrixXd L = llt.matrixL();
    double logdet = 2 * L.diagonal().array().log().sum();
    Eigen::MatrixXd diff = X.rowwise() - means[j].transpose();
    Eigen::MatrixXd z = L.triangularView<Eigen::Lower>().solve(diff.transpose());
    logp.col(j) = (std::log(weights[j]) - 0.5 * (dim * kLog2Pi + logdet) -
                   0.5 * z.colwise().squaredNorm().transpose().array())
                      .matrix();
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    double m = logp.row(i).maxCoeff();
    logp.row(i) = (logp.row(i).array() - m).exp().matrix();
    logp.row(i) /= logp.row(i).sum();
  }
  return logp;
}

std::vector<int> Gmm::predict(const Eigen::MatrixXd& X) const {
  Eigen::MatrixXd r = predict_proba(X);
  std::vector<int> out(static_cast<size_t>(X.rows()));
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    Eigen::Index j;
    r.row(i).maxCoeff(&j);
    out[static_cast<size_t>(i)] = static_cast<int>(j);
  }
  return out;
}

Status gmm_initial_model(const Eigen::MatrixXd& X, const std::vector<double>& sample_weights,
                         const GmmParams& params, int restart, Gmm* out) {
  if (Status s = validate(X, sample_weights, params); !s) return s;
  Data d = prepare(X, sample_weights);
  int k = std::min(params.k, std::max(1, d.positive));
  *out = initialise(d, k, params.reg_covar, restart_seed(params.seed, restart));
  out->total_weight = d.total;
  return Status::Ok();
}

Status fit_gmm(const Eigen::MatrixXd& X, const std::vector<double>& sample_weights,
               const GmmParams& params, Gmm* out) {
  if (Status s = validate(X, sample_weights, params); !s) return s;
  Data d = prepare(X, sample_weights);
  Gmm best;
  bool have = false;
  for (int r = 0; r < params.restarts; ++r) {
    Gmm g;
    Status s = fit_one(d, params, restart_seed(params.seed, r), &g);
    if (!s) {
      if (!have && r == params.restarts - 1) return s;
      continue;
    }
    if (!have || g.mean_log_likelihood > best.mean_log_likelihood) {
      best = std::move(g);
      have = true;
    }
  }
  *out = std::move(best);
  return Status::Ok();
}

Status select_gmm(const Eigen::MatrixXd& X, const std::vector<double>& sample_weights, int k_min,
                  int k_max, const GmmParams& params, Criterion criterion, GmmSelection* out) {
  if (k_min < 1 || k_max < k_min)
    return Status::Error("select_gmm: k range [" + std::to_string(k_min) + ", " +
                         std::to_string(k_max) + "]; expected 1 <= k_min <= k_max");
  GmmParams p = params;
  p.k = 1;
  if (Status s = validate(X, sample_weights, p); !s) return s;
  Data d = prepare(X, sample_weights);
  int kmax = std::min(k_max, std::max(1, d.positive));
  int kmin = std::min(k_min, kmax);
  GmmSelection sel;
  double best_score = std::numeric_limits<double>::infinity();
  for (int k = kmin; k <= kmax; ++k) {
    p.k = k;
    Gmm best;
    bool have = false;
    for (int r = 0; r < p.restarts; ++r) {
      Gmm g;
      if (!fit_one(d, p, restart_seed(p.seed, r), &g)) continue;
      if (!have || g.mean_log_likelihood > best.mean_log_likelihood) {
        best = std::move(g);
        have = true;
      }
    }
    if (!have) return Status::Error("select_gmm: no finite fit for k = " + std::to_string(k));
    double score = criterion == Criterion::BIC ? best.bic() : best.aic();
    sel.ks.push_back(k);
    sel.scores.push_back(score);
    if (score < best_score) {
      best_score = score;
      sel.best = std::move(best);
    }
  }
  *out = std::move(sel);
  return Status::Ok();
}

}  // namespace sim
