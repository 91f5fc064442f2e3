// gmm.cpp - Gaussian mixtures with full covariances fitted by EM (Eigen).
//
// [SECTION] Helpers (validation, RNG, data scale)
// [SECTION] Initialisation (weighted greedy k-means++, Lloyd refinement)
// [SECTION] EM, 2-D fast path (closed-form 2x2 inverse/determinant, vectorised exp/log)
// [SECTION] EM, every other dimension (one template: fixed-size 3-D/4-D, dynamic otherwise)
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

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace sim {
namespace {

// [SECTION] Helpers

constexpr double kLog2Pi = 1.8378770664093453;  // log(2 pi)
constexpr double kEps = std::numeric_limits<double>::epsilon();
// Lloyd rounds after k-means++ seeding: to convergence (<= 30) on small problems, 3 on large
// ones (EM refines the rest; measured: more rounds cost more than the EM iterations they save).
constexpr int kLloydRoundsSmall = 30, kLloydRoundsLarge = 3;
constexpr double kLloydSmallWork = 20000;  // n * k at or below which Lloyd runs to convergence
constexpr int kMaxAccK = 64;               // stack accumulators up to this k (heap beyond)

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
        os << "fit_gmm: sample weight " << i << " is " << w[i] << "; expected a finite number >= 0";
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
    return Status::Error("fit_gmm: reg_covar = " + std::to_string(p.reg_covar) + "; expected >= 0");
  if (p.restarts < 1 || p.restarts > 100)
    return Status::Error("fit_gmm: restarts = " + std::to_string(p.restarts) + "; expected 1..100");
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
/// Returns the Cholesky factor. M: Eigen::MatrixXd or a fixed-size matrix.
template <class M>
Eigen::LLT<M> make_pd(M& cov, double scale2) {
  cov = 0.5 * (cov + cov.transpose()).eval();
  Eigen::LLT<M> llt(cov);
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

  // Squared distances of every sample to point `c` (column by column: contiguous, vectorised).
  auto dist2_to = [&](const double* c, Eigen::ArrayXd& out) {
    out = (X.col(0).array() - c[0]).square();
    for (int q = 1; q < dim; ++q) out += (X.col(q).array() - c[q]).square();
  };
  std::vector<double> pt(dim);
  auto row = [&](int i) {
    for (int q = 0; q < dim; ++q) pt[q] = X(i, q);
    return pt.data();
  };
  int first = draw(d.w.data(), n, d.total, rng);
  centres.row(0) = X.row(first);
  dist2_to(row(first), d2);
  const int trials = 2 + static_cast<int>(std::log(static_cast<double>(k)));
  for (int c = 1; c < k; ++c) {
    pw = d2 * d.w;
    double pot = pw.sum();
    int best = -1;
    double best_pot = std::numeric_limits<double>::infinity();
    for (int t = 0; t < trials; ++t) {
      int idx = pot > 0 ? draw(pw.data(), n, pot, rng) : draw(d.w.data(), n, d.total, rng);
      dist2_to(row(idx), cand);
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

  // Lloyd refinement until the assignment is stable (at most kLloydRounds rounds).
  std::vector<int> label(n, -1);
  Eigen::VectorXd cnt(k);
  Eigen::MatrixXd sums(k, dim);
  Eigen::ArrayXXd D(n, k);
  std::vector<double> cen(dim);
  const int rounds =
      static_cast<double>(n) * k <= kLloydSmallWork ? kLloydRoundsSmall : kLloydRoundsLarge;
  for (int iter = 0; iter < rounds; ++iter) {
    for (int j = 0; j < k; ++j) {
      for (int q = 0; q < dim; ++q) cen[q] = centres(j, q);
      Eigen::ArrayXd dj;
      dist2_to(cen.data(), dj);
      D.col(j) = dj;
    }
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      int bj = 0;
      double bd = D(i, 0);
      for (int j = 1; j < k; ++j)
        if (D(i, j) < bd) {
          bd = D(i, j);
          bj = j;
        }
      if (label[i] != bj) {
        label[i] = bj;
        changed = true;
      }
    }
    if (!changed && iter > 0) break;
    cnt.setZero();
    sums.setZero();
    for (int i = 0; i < n; ++i) cnt(label[i]) += d.w(i);
    for (int q = 0; q < dim; ++q) {
      const double* col = X.col(q).data();
      for (int i = 0; i < n; ++i) sums(label[i], q) += d.w(i) * col[i];
    }
    for (int j = 0; j < k; ++j)
      if (cnt(j) > 0) centres.row(j) = sums.row(j) / cnt(j);
  }

  Gmm g;
  g.dim = dim;
  g.weights.assign(k, 0.0);
  g.means.assign(k, Eigen::VectorXd::Zero(dim));
  g.covs.assign(k, Eigen::MatrixXd::Zero(dim, dim));
  cnt.setZero();
  for (int i = 0; i < n; ++i) cnt(label[i]) += d.w(i);
  for (int j = 0; j < k; ++j) g.means[j] = centres.row(j).transpose();
  // Scatter about each cluster's centre, one (q1 <= q2) pair of columns at a time.
  for (int q1 = 0; q1 < dim; ++q1)
    for (int q2 = q1; q2 < dim; ++q2) {
      const double* c1 = X.col(q1).data();
      const double* c2 = X.col(q2).data();
      double acc[kMaxAccK] = {0};
      std::vector<double> big;
      double* a = acc;
      if (k > kMaxAccK) {
        big.assign(k, 0.0);
        a = big.data();
      }
      for (int i = 0; i < n; ++i) {
        const int j = label[i];
        a[j] += d.w(i) * (c1[i] - centres(j, q1)) * (c2[i] - centres(j, q2));
      }
      for (int j = 0; j < k; ++j) g.covs[j](q1, q2) = g.covs[j](q2, q1) = a[j];
    }
  bool any_empty = false;
  for (int j = 0; j < k; ++j) any_empty = any_empty || !(cnt(j) > 0);
  Eigen::MatrixXd gcov;
  if (any_empty) {
    Eigen::RowVectorXd gmean = (X.array().colwise() * d.w).colwise().sum().matrix() / d.total;
    Eigen::MatrixXd Xc = X.rowwise() - gmean;
    gcov = (Xc.array().colwise() * d.w).matrix().transpose() * Xc / d.total;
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

/// The EM loop shared by every dimension: `pass(accumulate)` returns the mean log-likelihood
/// under the current parameters (and, with accumulate, gathers the M-step's moments); `mstep()`
/// updates g from them. Stops when the log-likelihood changes by less than p.tol or after
/// p.max_iter iterations; the last pass sets g.mean_log_likelihood.
template <class Pass, class MStep>
void em_iterate(const GmmParams& p, Gmm& g, Pass& pass, MStep& mstep) {
  double prev = -std::numeric_limits<double>::infinity();
  g.converged = false;
  g.iterations = 0;
  for (int it = 1; it <= p.max_iter; ++it) {
    const double ll = pass(true);
    mstep();
    g.iterations = it;
    if (std::abs(ll - prev) < p.tol) {
      g.converged = true;
      break;
    }
    prev = ll;
  }
  g.mean_log_likelihood = pass(false);  // also makes the final covariances PD (load())
}

// [SECTION] EM, 2-D fast path

/// One component in the form the 2-D kernels use: log(w N(x)) = cst - 0.5 q(dx, dy) with
/// q = ia dx^2 + ib2 dx dy + ic dy^2 (closed-form 2x2 inverse; ib2 = 2 * off-diagonal).
struct Comp2 {
  double mx, my, ia, ib2, ic, cst;
};
/// Responsibility-weighted moments of one component about its current mean.
struct Acc2 {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
};
constexpr int kMaxK2 = 32;  // the fused 2-D kernels handle up to this many components

/// The E-step's log-sum-exp for one sample: turns the k log-densities l[j] (their maximum m)
/// into exp(l[j] - m), adds the sample's weighted log-likelihood w (m + log sum) to *ll and
/// returns the sum (w / sum makes l[j] the weighted responsibilities). Shared by the 2-D and
/// D-dim scalar passes; exp_and_loglik4 is its AVX2 form.
inline double exp_and_loglik(double* l, int k, double m, double w, double* ll) {
  double s = 0;
  for (int j = 0; j < k; ++j) s += (l[j] = std::exp(l[j] - m));
  *ll += w * (m + std::log(s));
  return s;
}

/// Fused E+M pass over samples [begin, end): returns sum_i w_i log p(x_i) (log-sum-exp per
/// sample, so far outliers never underflow) and, if `acc`, adds each component's
/// responsibility-weighted moments. Portable scalar version.
double pass2_scalar(const double* x, const double* y, const double* w, Eigen::Index begin,
                    Eigen::Index end, const Comp2* c, int k, Acc2* acc) {
  double ll = 0;
  double l[kMaxK2];
  for (Eigen::Index i = begin; i < end; ++i) {
    double m = -std::numeric_limits<double>::infinity();
    for (int j = 0; j < k; ++j) {
      const double dx = x[i] - c[j].mx, dy = y[i] - c[j].my;
      l[j] = c[j].cst - 0.5 * (c[j].ia * dx * dx + c[j].ib2 * dx * dy + c[j].ic * dy * dy);
      m = std::max(m, l[j]);
    }
    const double s = exp_and_loglik(l, k, m, w[i], &ll);
    if (!acc) continue;
    const double ws = w[i] / s;
    for (int j = 0; j < k; ++j) {
      const double r = l[j] * ws, dx = x[i] - c[j].mx, dy = y[i] - c[j].my;
      Acc2& a = acc[j];
      a.n += r;
      a.sx += r * dx;
      a.sy += r * dy;
      a.sxx += r * dx * dx;
      a.sxy += r * dx * dy;
      a.syy += r * dy * dy;
    }
  }
  return ll;
}

#if defined(__x86_64__) && defined(__GNUC__)
#define SIM_GMM_AVX2 1
/// exp for 4 doubles (AVX2 + FMA): Cody-Waite reduction by ln 2, degree-12 Taylor polynomial on
/// |r| <= ln2/2 (relative error ~2e-16), scaling by 2^n through the exponent bits. Inputs are
/// clamped to [-708, 708] (callers pass log-sum-exp offsets <= 0).
__attribute__((target("avx2,fma"))) inline __m256d exp4(__m256d x) {
  x = _mm256_max_pd(x, _mm256_set1_pd(-708.0));
  x = _mm256_min_pd(x, _mm256_set1_pd(708.0));
  const __m256d n = _mm256_round_pd(_mm256_mul_pd(x, _mm256_set1_pd(1.4426950408889634)),
                                    _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256d r = _mm256_fnmadd_pd(n, _mm256_set1_pd(6.93145751953125e-1), x);
  r = _mm256_fnmadd_pd(n, _mm256_set1_pd(1.42860682030941723212e-6), r);
  __m256d p = _mm256_set1_pd(1.0 / 479001600.0);  // 1/12!
  p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(1.0 / 39916800.0));
  p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(1.0 / 3628800.0));
  p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(1.0 / 362880.0));
  p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(1.0 / 40320.0));
  p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(1.0 / 5040.0));
  p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(1.0 / 720.0));
  p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(1.0 / 120.0));
  p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(1.0 / 24.0));
  p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(1.0 / 6.0));
  p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(0.5));
  p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(1.0));
  p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(1.0));
  const __m256d magic = _mm256_set1_pd(0x1.8p52);
  const __m256i ni =
      _mm256_sub_epi64(_mm256_castpd_si256(_mm256_add_pd(n, magic)), _mm256_castpd_si256(magic));
  const __m256i e = _mm256_slli_epi64(_mm256_add_epi64(ni, _mm256_set1_epi64x(1023)), 52);
  return _mm256_mul_pd(p, _mm256_castsi256_pd(e));
}

/// log for 4 doubles in [1, 2^20) (AVX2 + FMA): s = 2^e m with m in [sqrt(1/2), sqrt(2)),
/// log m = 2 atanh(t), t = (m-1)/(m+1), |t| <= 0.172, series to t^21 (error < 1e-17).
__attribute__((target("avx2,fma"))) inline __m256d log4(__m256d s) {
  const __m256i bits = _mm256_castpd_si256(s);
  __m256i e = _mm256_sub_epi64(_mm256_srli_epi64(bits, 52), _mm256_set1_epi64x(1023));
  __m256d m = _mm256_castsi256_pd(
      _mm256_or_si256(_mm256_and_si256(bits, _mm256_set1_epi64x(0x000FFFFFFFFFFFFFll)),
                      _mm256_set1_epi64x(0x3FF0000000000000ll)));  // [1, 2)
  const __m256d big = _mm256_cmp_pd(m, _mm256_set1_pd(1.4142135623730951), _CMP_GE_OQ);
  m = _mm256_blendv_pd(m, _mm256_mul_pd(m, _mm256_set1_pd(0.5)), big);
  e = _mm256_add_epi64(e, _mm256_and_si256(_mm256_castpd_si256(big), _mm256_set1_epi64x(1)));
  // int64 -> double for small values through the magic-number trick.
  const __m256d magic = _mm256_set1_pd(0x1.8p52);
  const __m256d ed =
      _mm256_sub_pd(_mm256_castsi256_pd(_mm256_add_epi64(e, _mm256_castpd_si256(magic))), magic);
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d t = _mm256_div_pd(_mm256_sub_pd(m, one), _mm256_add_pd(m, one));
  const __m256d t2 = _mm256_mul_pd(t, t);
  __m256d p = _mm256_set1_pd(1.0 / 21);
  for (int c = 19; c >= 1; c -= 2) p = _mm256_fmadd_pd(p, t2, _mm256_set1_pd(1.0 / c));
  const __m256d logm = _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(2.0), t), p);
  return _mm256_fmadd_pd(ed, _mm256_set1_pd(0.6931471805599453), logm);
}

__attribute__((target("avx2,fma"))) inline double hsum(__m256d v) {
  alignas(32) double t[4];
  _mm256_store_pd(t, v);
  return (t[0] + t[1]) + (t[2] + t[3]);
}

/// The E-step's log-sum-exp for 4 samples: turns the k log-densities l[j] (their maximum m) into
/// exp(l[j] - m), adds the samples' weighted log-likelihood W (m + log sum) to *ll and returns
/// the sum (W / sum makes l[j] the weighted responsibilities). Shared by the 2-D and D-dim passes.
__attribute__((target("avx2,fma"))) inline __m256d exp_and_loglik4(__m256d* l, int k, __m256d m,
                                                                   __m256d W, __m256d* ll) {
  __m256d s = _mm256_setzero_pd();
  for (int j = 0; j < k; ++j) {
    l[j] = exp4(_mm256_sub_pd(l[j], m));
    s = _mm256_add_pd(s, l[j]);
  }
  *ll = _mm256_fmadd_pd(W, _mm256_add_pd(m, log4(s)), *ll);
  return s;
}

/// The fused pass over samples [0, n4) (n4 a multiple of 4), 4 samples per step (AVX2 + FMA).
__attribute__((target("avx2,fma"))) double pass2_avx2(const double* x, const double* y,
                                                      const double* w, Eigen::Index n4,
                                                      const Comp2* c, int k, Acc2* acc) {
  __m256d l[kMaxK2];
  __m256d A[kMaxK2][6];
  for (int j = 0; j < k; ++j)
    for (int q = 0; q < 6; ++q) A[j][q] = _mm256_setzero_pd();
  __m256d ll = _mm256_setzero_pd();
  const __m256d half = _mm256_set1_pd(-0.5);
  for (Eigen::Index i = 0; i < n4; i += 4) {
    const __m256d X = _mm256_loadu_pd(x + i), Y = _mm256_loadu_pd(y + i),
                  W = _mm256_loadu_pd(w + i);
    __m256d m = _mm256_set1_pd(-std::numeric_limits<double>::infinity());
    for (int j = 0; j < k; ++j) {
      const __m256d dx = _mm256_sub_pd(X, _mm256_set1_pd(c[j].mx));
      const __m256d dy = _mm256_sub_pd(Y, _mm256_set1_pd(c[j].my));
      __m256d q = _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(c[j].ia), dx), dx);
      q = _mm256_fmadd_pd(_mm256_mul_pd(_mm256_set1_pd(c[j].ib2), dx), dy, q);
      q = _mm256_fmadd_pd(_mm256_mul_pd(_mm256_set1_pd(c[j].ic), dy), dy, q);
      l[j] = _mm256_fmadd_pd(half, q, _mm256_set1_pd(c[j].cst));
      m = _mm256_max_pd(m, l[j]);
    }
    const __m256d s = exp_and_loglik4(l, k, m, W, &ll);
    if (!acc) continue;
    const __m256d ws = _mm256_div_pd(W, s);
    for (int j = 0; j < k; ++j) {
      const __m256d r = _mm256_mul_pd(l[j], ws);
      const __m256d dx = _mm256_sub_pd(X, _mm256_set1_pd(c[j].mx));
      const __m256d dy = _mm256_sub_pd(Y, _mm256_set1_pd(c[j].my));
      const __m256d rdx = _mm256_mul_pd(r, dx);
      A[j][0] = _mm256_add_pd(A[j][0], r);
      A[j][1] = _mm256_add_pd(A[j][1], rdx);
      A[j][2] = _mm256_fmadd_pd(r, dy, A[j][2]);
      A[j][3] = _mm256_fmadd_pd(rdx, dx, A[j][3]);
      A[j][4] = _mm256_fmadd_pd(rdx, dy, A[j][4]);
      A[j][5] = _mm256_fmadd_pd(_mm256_mul_pd(r, dy), dy, A[j][5]);
    }
  }
  if (acc)
    for (int j = 0; j < k; ++j) {
      acc[j].n += hsum(A[j][0]);
      acc[j].sx += hsum(A[j][1]);
      acc[j].sy += hsum(A[j][2]);
      acc[j].sxx += hsum(A[j][3]);
      acc[j].sxy += hsum(A[j][4]);
      acc[j].syy += hsum(A[j][5]);
    }
  return hsum(ll);
}

bool cpu_has_avx2_fma() {
  static const bool ok = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return ok;
}
#endif

/// 2-D EM: one fused pass per iteration (E-step of the current parameters and the moments for
/// the M-step together), closed-form 2x2 inverses, AVX2 when the CPU has it, no allocation in
/// the loop. Same iteration, M-step and stopping rule as the general path.
void em_2d(const Data& d, const GmmParams& p, Gmm& g) {
  const Eigen::MatrixXd& X = *d.X;
  const Eigen::Index n = X.rows();
  const int k = g.k();
  const double* x = X.col(0).data();
  const double* y = X.col(1).data();
  const double* w = d.w.data();
  Comp2 c[kMaxK2];
  Acc2 acc[kMaxK2];
#ifdef SIM_GMM_AVX2
  const bool avx = cpu_has_avx2_fma();
#else
  const bool avx = false;
#endif
  const Eigen::Index n4 = avx ? (n / 4) * 4 : 0;

  auto load = [&](int j) {
    double a = g.covs[j](0, 0), b = 0.5 * (g.covs[j](0, 1) + g.covs[j](1, 0)), cc = g.covs[j](1, 1);
    double det = a * cc - b * b;
    double jitter = 1e-12 * d.scale2;
    while (!(a > 0 && cc > 0 && det > 1e-14 * a * cc) && jitter < 1e30) {
      a += jitter;
      cc += jitter;
      det = a * cc - b * b;
      jitter *= 10;
    }
    g.covs[j] << a, b, b, cc;
    c[j] =
        Comp2{g.means[j](0), g.means[j](1), cc / det,
              -2 * b / det,  a / det,       std::log(g.weights[j]) - kLog2Pi - 0.5 * std::log(det)};
  };
  auto pass = [&](bool with_acc) {
    for (int j = 0; j < k; ++j) {
      load(j);
      acc[j] = Acc2{};
    }
    Acc2* a = with_acc ? acc : nullptr;
    double ll = 0;
#ifdef SIM_GMM_AVX2
    if (n4 > 0) ll += pass2_avx2(x, y, w, n4, c, k, a);
#endif
    ll += pass2_scalar(x, y, w, n4, n, c, k, a);
    return ll / d.total;
  };
  auto mstep = [&]() {
    double wsum = 0;
    for (int j = 0; j < k; ++j) {
      const Acc2& a = acc[j];
      const double nk = a.n + 10 * kEps;
      g.weights[j] = nk / d.total;
      wsum += g.weights[j];
      if (a.n < 1e-12 * d.total) continue;  // empty component: keep its mean and covariance
      // Moments were taken about the old mean mo: with delta = new mean - mo,
      // sum r (x - mean)^2 = sxx - 2 delta sx + n delta^2 (and likewise for xy, yy).
      const double ddx = a.sx / nk, ddy = a.sy / nk;
      const double sxx = (a.sxx - 2 * ddx * a.sx + a.n * ddx * ddx) / nk;
      const double syy = (a.syy - 2 * ddy * a.sy + a.n * ddy * ddy) / nk;
      const double sxy = (a.sxy - ddx * a.sy - ddy * a.sx + a.n * ddx * ddy) / nk;
      g.means[j] << c[j].mx + ddx, c[j].my + ddy;
      g.covs[j] << sxx + p.reg_covar, sxy, sxy, syy + p.reg_covar;
    }
    for (double& wj : g.weights) wj /= wsum;
  };

  em_iterate(p, g, pass, mstep);
}

// [SECTION] EM, every other dimension (one template: fixed sizes for 3-D and 4-D)

/// One component in the form the fused pass uses: log(w N(x)) = cst - 0.5 |li (x - mu)|^2, with
/// li the inverse of the covariance's lower Cholesky factor (lower triangular).
template <int D>
struct CompD {
  Eigen::Matrix<double, D, 1> mu;
  Eigen::Matrix<double, D, D> li;
  double cst = 0;
};
/// Responsibility-weighted moments of one component about its current mean: sum r, sum r dx and
/// the upper triangle of sum r dx dx^T (dx = x - mean).
template <int D>
struct AccD {
  double n = 0;
  Eigen::Matrix<double, D, 1> s;
  Eigen::Matrix<double, D, D> ss;
};

/// Fused E+M pass over samples [begin, end) of X (column-major): returns sum_i w_i log p(x_i)
/// (log-sum-exp per sample) and, if `acc`, adds each component's moments. Portable scalar
/// version, any dimension (D = Eigen::Dynamic: X.cols()); `l` holds k doubles, `x` and `dx` are
/// dim-sized scratch vectors.
template <int D>
double passd_scalar(const Eigen::MatrixXd& X, const double* w, Eigen::Index begin, Eigen::Index end,
                    const CompD<D>* c, int k, AccD<D>* acc, double* l,
                    Eigen::Matrix<double, D, 1>& x, Eigen::Matrix<double, D, 1>& dx) {
  // Plain loops over the coordinates (no Eigen expressions: one light instantiation per D).
  const int dim = static_cast<int>(X.cols());
  double ll = 0;
  for (Eigen::Index i = begin; i < end; ++i) {
    for (int q = 0; q < dim; ++q) x(q) = X(i, q);
    double m = -std::numeric_limits<double>::infinity();
    for (int j = 0; j < k; ++j) {
      for (int q = 0; q < dim; ++q) dx(q) = x(q) - c[j].mu(q);
      double qd = 0;
      for (int r = 0; r < dim; ++r) {
        double z = 0;
        for (int q = 0; q <= r; ++q) z += c[j].li(r, q) * dx(q);
        qd += z * z;
      }
      l[j] = c[j].cst - 0.5 * qd;
      m = std::max(m, l[j]);
    }
    const double s = exp_and_loglik(l, k, m, w[i], &ll);
    if (!acc) continue;
    const double ws = w[i] / s;
    for (int j = 0; j < k; ++j) {
      const double r = l[j] * ws;
      AccD<D>& a = acc[j];
      a.n += r;
      for (int q = 0; q < dim; ++q) dx(q) = x(q) - c[j].mu(q);
      for (int p = 0; p < dim; ++p) {
        const double rd = r * dx(p);
        a.s(p) += rd;
        for (int q = p; q < dim; ++q) a.ss(p, q) += rd * dx(q);  // upper triangle
      }
    }
  }
  return ll;
}

constexpr int kMaxKD = 32;  // the vectorised 3-D/4-D pass handles up to this many components

#ifdef SIM_GMM_AVX2
/// The fused pass over samples [0, n4) (n4 a multiple of 4) for D = 3 or 4, 4 samples per step
/// (AVX2 + FMA): the same sums as passd_scalar, the upper triangle of sum r dx dx^T.
template <int D>
__attribute__((target("avx2,fma"))) double passd_avx2(const double* const* col, const double* w,
                                                      Eigen::Index n4, const CompD<D>* c, int k,
                                                      AccD<D>* acc) {
  constexpr int kTri = D * (D + 1) / 2, kSums = 1 + D + kTri;
  __m256d l[kMaxKD];
  __m256d A[kMaxKD][kSums];
  for (int j = 0; j < k; ++j)
    for (int q = 0; q < kSums; ++q) A[j][q] = _mm256_setzero_pd();
  __m256d ll = _mm256_setzero_pd();
  const __m256d half = _mm256_set1_pd(-0.5);
  for (Eigen::Index i = 0; i < n4; i += 4) {
    __m256d X[D];
    for (int q = 0; q < D; ++q) X[q] = _mm256_loadu_pd(col[q] + i);
    const __m256d W = _mm256_loadu_pd(w + i);
    __m256d m = _mm256_set1_pd(-std::numeric_limits<double>::infinity());
    for (int j = 0; j < k; ++j) {
      __m256d dx[D];
      for (int q = 0; q < D; ++q) dx[q] = _mm256_sub_pd(X[q], _mm256_set1_pd(c[j].mu(q)));
      __m256d qd = _mm256_setzero_pd();
      for (int r = 0; r < D; ++r) {
        __m256d z = _mm256_mul_pd(_mm256_set1_pd(c[j].li(r, 0)), dx[0]);
        for (int q = 1; q <= r; ++q) z = _mm256_fmadd_pd(_mm256_set1_pd(c[j].li(r, q)), dx[q], z);
        qd = _mm256_fmadd_pd(z, z, qd);
      }
      l[j] = _mm256_fmadd_pd(half, qd, _mm256_set1_pd(c[j].cst));
      m = _mm256_max_pd(m, l[j]);
    }
    const __m256d s = exp_and_loglik4(l, k, m, W, &ll);
    if (!acc) continue;
    const __m256d ws = _mm256_div_pd(W, s);
    for (int j = 0; j < k; ++j) {
      const __m256d r = _mm256_mul_pd(l[j], ws);
      __m256d dx[D], rdx[D];
      for (int q = 0; q < D; ++q) {
        dx[q] = _mm256_sub_pd(X[q], _mm256_set1_pd(c[j].mu(q)));
        rdx[q] = _mm256_mul_pd(r, dx[q]);
      }
      __m256d* a = A[j];
      a[0] = _mm256_add_pd(a[0], r);
      for (int q = 0; q < D; ++q) a[1 + q] = _mm256_add_pd(a[1 + q], rdx[q]);
      int t = 1 + D;
      for (int p = 0; p < D; ++p)
        for (int q = p; q < D; ++q, ++t) a[t] = _mm256_fmadd_pd(rdx[p], dx[q], a[t]);
    }
  }
  if (acc)
    for (int j = 0; j < k; ++j) {
      acc[j].n += hsum(A[j][0]);
      for (int q = 0; q < D; ++q) acc[j].s(q) += hsum(A[j][1 + q]);
      int t = 1 + D;
      for (int p = 0; p < D; ++p)
        for (int q = p; q < D; ++q, ++t) acc[j].ss(p, q) += hsum(A[j][t]);
    }
  return hsum(ll);
}
#endif

/// EM in any dimension but the 2-D fast path's: D = 3 or 4 (fixed-size Eigen types, the
/// phase-space grouping's 4-D points) or Eigen::Dynamic (X.cols()). One fused pass per iteration
/// (the E-step of the current parameters and the moments for the M-step together), AVX2 for
/// D = 3, 4 when the CPU has it, no allocation inside the iterations. Iteration, M-step
/// (means and centred covariances from the moments about the old mean, + reg_covar), stopping
/// rule and regularisation as the 2-D path (and scikit-learn).
template <int D>
void em_d(const Data& d, const GmmParams& p, Gmm& g) {
  using Vec = Eigen::Matrix<double, D, 1>;
  using Mat = Eigen::Matrix<double, D, D>;
  const Eigen::MatrixXd& X = *d.X;
  const Eigen::Index n = X.rows();
  const int dim = static_cast<int>(X.cols()), k = g.k();
  const double* w = d.w.data();
  std::vector<CompD<D>> c(k);
  std::vector<AccD<D>> acc(k);
  for (int j = 0; j < k; ++j) {
    c[j].mu = Vec::Zero(dim);
    c[j].li = Mat::Zero(dim, dim);
    acc[j].s = Vec::Zero(dim);
    acc[j].ss = Mat::Zero(dim, dim);
  }
  std::vector<double> l(k);
  Vec x = Vec::Zero(dim), dx = Vec::Zero(dim);
  Mat cov = Mat::Zero(dim, dim), L = Mat::Zero(dim, dim);
#ifdef SIM_GMM_AVX2
  const bool avx = D != Eigen::Dynamic && k <= kMaxKD && cpu_has_avx2_fma();
#else
  const bool avx = false;
#endif
  const Eigen::Index n4 = avx ? (n / 4) * 4 : 0;
  const double* col[D == Eigen::Dynamic ? 1 : D] = {};
  if constexpr (D != Eigen::Dynamic)
    for (int q = 0; q < D; ++q) col[q] = X.col(q).data();

  // Cholesky factor L of cov (lower); false if a pivot is not positive (as Eigen's LLT).
  auto cholesky = [&]() {
    for (int a = 0; a < dim; ++a) {
      double piv = cov(a, a);
      for (int q = 0; q < a; ++q) piv -= L(a, q) * L(a, q);
      if (!(piv > 0)) return false;
      L(a, a) = std::sqrt(piv);
      for (int b = a + 1; b < dim; ++b) {
        double v = cov(b, a);
        for (int q = 0; q < a; ++q) v -= L(b, q) * L(a, q);
        L(b, a) = v / L(a, a);
      }
    }
    return true;
  };
  // Component j in the pass's form; its covariance made symmetric positive definite first
  // (jitter relative to the data scale, x10 per attempt, as make_pd).
  auto load = [&](int j) {
    Eigen::MatrixXd& gc = g.covs[j];
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b) cov(a, b) = 0.5 * (gc(a, b) + gc(b, a));
    double jitter = 1e-12 * d.scale2;
    for (int attempt = 0; !cholesky() && attempt < 40; ++attempt) {
      for (int a = 0; a < dim; ++a) cov(a, a) += jitter;
      jitter *= 10;
    }
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b) gc(a, b) = cov(a, b);
    // li = L^-1 (lower triangular), column by column by forward substitution.
    Mat& li = c[j].li;
    double logdet_half = 0;
    for (int a = 0; a < dim; ++a) logdet_half += std::log(L(a, a));
    for (int cc = 0; cc < dim; ++cc) {
      for (int r = 0; r < cc; ++r) li(r, cc) = 0;
      li(cc, cc) = 1 / L(cc, cc);
      for (int r = cc + 1; r < dim; ++r) {
        double v = 0;
        for (int q = cc; q < r; ++q) v += L(r, q) * li(q, cc);
        li(r, cc) = -v / L(r, r);
      }
    }
    for (int q = 0; q < dim; ++q) c[j].mu(q) = g.means[j](q);
    c[j].cst = std::log(g.weights[j]) - 0.5 * dim * kLog2Pi - logdet_half;
  };
  auto pass = [&](bool with_acc) {
    for (int j = 0; j < k; ++j) {
      load(j);
      acc[j].n = 0;
      acc[j].s.setZero();
      acc[j].ss.setZero();
    }
    AccD<D>* a = with_acc ? acc.data() : nullptr;
    double ll = 0;
#ifdef SIM_GMM_AVX2
    if constexpr (D != Eigen::Dynamic)
      if (n4 > 0) ll += passd_avx2<D>(col, w, n4, c.data(), k, a);
#endif
    ll += passd_scalar<D>(X, w, n4, n, c.data(), k, a, l.data(), x, dx);
    return ll / d.total;
  };
  auto mstep = [&]() {
    double wsum = 0;
    for (int j = 0; j < k; ++j) {
      const AccD<D>& a = acc[j];
      const double nk = a.n + 10 * kEps;
      g.weights[j] = nk / d.total;
      wsum += g.weights[j];
      if (a.n < 1e-12 * d.total) continue;  // empty component: keep its mean and covariance
      // Moments were taken about the old mean mo: with delta = new mean - mo,
      // sum r (x - mean)(x - mean)^T = ss - delta s^T - s delta^T + n delta delta^T.
      for (int q = 0; q < dim; ++q) dx(q) = a.s(q) / nk;
      Eigen::MatrixXd& gc = g.covs[j];
      for (int pp = 0; pp < dim; ++pp)
        for (int q = pp; q < dim; ++q) {
          const double v =
              (a.ss(pp, q) - dx(pp) * a.s(q) - a.s(pp) * dx(q) + a.n * dx(pp) * dx(q)) / nk;
          gc(pp, q) = gc(q, pp) = v + (pp == q ? p.reg_covar : 0.0);
        }
      for (int q = 0; q < dim; ++q) g.means[j](q) = c[j].mu(q) + dx(q);
    }
    for (double& wj : g.weights) wj /= wsum;
  };

  em_iterate(p, g, pass, mstep);
}

/// EM from g's parameters, by dimension: the 2-D fast path, or the template.
Status run_em(const Data& d, const GmmParams& p, Gmm& g) {
  g.total_weight = d.total;
  if (g.dim == 2 && g.k() <= kMaxK2)
    em_2d(d, p, g);
  else if (g.dim == 3)
    em_d<3>(d, p, g);
  else if (g.dim == 4)
    em_d<4>(d, p, g);
  else
    em_d<Eigen::Dynamic>(d, p, g);
  if (!std::isfinite(g.mean_log_likelihood))
    return Status::Error("fit_gmm: the log-likelihood is not finite (data scale out of range?)");
  return Status::Ok();
}

Status fit_one(const Data& d, const GmmParams& p, std::uint64_t seed, Gmm* out) {
  int k = std::min(p.k, std::max(1, d.positive));
  Gmm g = initialise(d, k, p.reg_covar, seed);
  if (Status s = run_em(d, p, g); !s) return s;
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

namespace {
/// log(w_j N(x_i; mu_j, S_j)) for every row i of X and component j (n x k).
Eigen::MatrixXd weighted_log_prob(const Gmm& g, const Eigen::MatrixXd& X) {
  Eigen::MatrixXd logp(X.rows(), g.k());
  for (int j = 0; j < g.k(); ++j) {
    Eigen::MatrixXd c = g.covs[j];
    Eigen::LLT<Eigen::MatrixXd> llt = make_pd(c, 1.0);
    Eigen::MatrixXd L = llt.matrixL();
    double logdet = 2 * L.diagonal().array().log().sum();
    Eigen::MatrixXd diff = X.rowwise() - g.means[j].transpose();
    Eigen::MatrixXd z = L.triangularView<Eigen::Lower>().solve(diff.transpose());
    logp.col(j) = (std::log(g.weights[j]) - 0.5 * (g.dim * kLog2Pi + logdet) -
                   0.5 * z.colwise().squaredNorm().transpose().array())
                      .matrix();
  }
  return logp;
}
}  // namespace

Eigen::VectorXd Gmm::score_samples(const Eigen::MatrixXd& X) const {
  assert(X.cols() == dim && "score_samples: X must have `dim` columns");
  const Eigen::Index n = X.rows();
  Eigen::MatrixXd logp = weighted_log_prob(*this, X);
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
  Eigen::MatrixXd logp = weighted_log_prob(*this, X);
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

Gmm split_widest_component(const Gmm& g, double offset) {
  assert(g.k() >= 1 && "split_widest_component: the mixture needs a component");
  // The widest component: largest weight x largest covariance eigenvalue (power iteration; the
  // covariances are small and PD, so this converges to the top eigenvector or, on a tie, to a
  // vector of the top eigenspace, either of which is a valid split axis).
  int w = 0;
  double best = -1, lambda = 0;
  Eigen::VectorXd axis = Eigen::VectorXd::Zero(g.dim), v(g.dim), u(g.dim);
  for (int j = 0; j < g.k(); ++j) {
    const Eigen::MatrixXd& c = g.covs[j];
    Eigen::Index q0 = 0;
    c.diagonal().maxCoeff(&q0);
    v.setConstant(0.1);
    v(q0) = 1;
    v.normalize();
    double l = 0;
    for (int it = 0; it < 200; ++it) {
      u.noalias() = c * v;
      const double nu = u.norm();
      if (!(nu > 0)) break;
      u /= nu;
      const bool done = std::abs(nu - l) <= 1e-12 * nu;
      l = nu;
      v.swap(u);
      if (done) break;
    }
    if (g.weights[j] * l > best) {
      best = g.weights[j] * l;
      w = j;
      axis = v;
      lambda = std::max(l, 0.0);
    }
  }
  Gmm o = g;
  const Eigen::VectorXd off = offset * std::sqrt(lambda) * axis;
  Eigen::MatrixXd cov = g.covs[w];
  cov.noalias() -= (0.75 * lambda) * axis * axis.transpose();
  o.weights[w] *= 0.5;
  o.weights.push_back(o.weights[w]);
  o.means[w] = g.means[w] - off;
  o.means.push_back(g.means[w] + off);
  o.covs[w] = cov;
  o.covs.push_back(cov);
  return o;
}

Status select_gmm_split(const Eigen::MatrixXd& X, const std::vector<double>& sample_weights,
                        int k_max, const GmmParams& params, Criterion criterion, int patience,
                        GmmSelection* out, double split_offset) {
  if (k_max < 1 || patience < 1 || !std::isfinite(split_offset) || !(split_offset > 0) ||
      split_offset > 2)
    return Status::Error("select_gmm_split: k_max = " + std::to_string(k_max) +
                         ", patience = " + std::to_string(patience) +
                         ", split_offset = " + std::to_string(split_offset) +
                         "; expected k_max >= 1, patience >= 1, split_offset in (0, 2]");
  GmmParams p = params;
  p.k = 1;
  if (Status s = validate(X, sample_weights, p); !s) return s;
  Data d = prepare(X, sample_weights);
  const int kmax = std::min(k_max, std::max(1, d.positive));
  GmmSelection sel;
  double best_score = std::numeric_limits<double>::infinity();
  int best_k = 0;
  Gmm prev;
  for (int k = 1; k <= kmax && k - best_k <= patience; ++k) {
    Gmm g;
    if (k == 1) {
      bool have = false;
      for (int r = 0; r < p.restarts; ++r) {
        Gmm c;
        if (!fit_one(d, p, restart_seed(p.seed, r), &c)) continue;
        if (!have || c.mean_log_likelihood > g.mean_log_likelihood) {
          g = std::move(c);
          have = true;
        }
      }
      if (!have) return Status::Error("select_gmm_split: no finite fit for k = 1");
    } else {
      g = split_widest_component(prev, split_offset);
      if (Status s = run_em(d, p, g); !s)
        return Status::Error("select_gmm_split: k = " + std::to_string(k) + ": " + s.message());
    }
    const double score = criterion == Criterion::BIC ? g.bic() : g.aic();
    sel.ks.push_back(k);
    sel.scores.push_back(score);
    if (score < best_score) {
      best_score = score;
      best_k = k;
      sel.best = g;
    }
    prev = std::move(g);
  }
  *out = std::move(sel);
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
