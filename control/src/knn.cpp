// knn.cpp - exact and approximate K nearest neighbours (FLANN), see knn.h.
//
// Exact: FLANN KDTreeSingleIndex (one tree, eps 0: exact). On high-dimensional data a kd-tree
// prunes little, so for exactness we also provide the brute-force scan used as reference.
// Approximate: PCA to `pca_dims` (fitted on up to 20,000 rows), FLANN randomised kd-trees
// (KDTreeIndex, `trees` trees, `checks` leaves), `rerank_factor * k` candidates re-ranked with
// exact distances in the full dimension.
#include "control/knn.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <flann/flann.hpp>
#include <limits>
#include <random>

#include "param_check.h"

namespace control {

const char* knn_method_name(KnnMethod m) {
  switch (m) {
    case KnnMethod::Auto:
      return "auto";
    case KnnMethod::BruteForce:
      return "brute-force";
    case KnnMethod::Exact:
      return "exact-kdtree";
    case KnnMethod::Approximate:
      return "approximate-pca-kdtrees";
  }
  return "?";
}

namespace {

inline float dist_sq(const float* a, const float* b, int dim) {
  float s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  int i = 0;
  for (; i + 4 <= dim; i += 4) {
    float d0 = a[i] - b[i], d1 = a[i + 1] - b[i + 1], d2 = a[i + 2] - b[i + 2],
          d3 = a[i + 3] - b[i + 3];
    s0 += d0 * d0;
    s1 += d1 * d1;
    s2 += d2 * d2;
    s3 += d3 * d3;
  }
  for (; i < dim; ++i) {
    float d = a[i] - b[i];
    s0 += d * d;
  }
  return (s0 + s1) + (s2 + s3);
}

/// Keeps the k smallest (distance_sq, index) pairs; ties broken by lower index.
struct TopK {
  int k;
  std::vector<std::pair<float, int>> heap;  // max-heap
  explicit TopK(int k_) : k(k_) { heap.reserve(static_cast<std::size_t>(k_) + 1); }
  float worst() const { return static_cast<int>(heap.size()) < k ? INFINITY : heap.front().first; }
  void push(float d, int i) {
    if (static_cast<int>(heap.size()) < k) {
      heap.emplace_back(d, i);
      std::push_heap(heap.begin(), heap.end());
    } else if (std::make_pair(d, i) < heap.front()) {
      std::pop_heap(heap.begin(), heap.end());
      heap.back() = {d, i};
      std::push_heap(heap.begin(), heap.end());
    }
  }
  void finish(std::vector<KnnHit>* out) {
    std::sort(heap.begin(), heap.end());
    out->clear();
    for (auto& [d, i] : heap) out->push_back({i, std::sqrt(std::max(0.f, d))});
  }
};

}  // namespace

void brute_force_knn(const float* data, int n, int dim, const float* q, int k,
                     std::vector<KnnHit>* out, int exclude) {
  out->clear();
  if (k <= 0 || n <= 0) return;
  TopK top(k);
  for (int i = 0; i < n; ++i) {
    if (i == exclude) continue;
    float d = dist_sq(data + static_cast<std::size_t>(i) * dim, q, dim);
    if (d <= top.worst()) top.push(d, i);
  }
  top.finish(out);
}

double recall_at_k(const std::vector<KnnHit>& exact, const std::vector<KnnHit>& approx) {
  if (exact.empty()) return 1.0;
  int found = 0;
  for (const auto& e : exact)
    for (const auto& a : approx)
      if (a.index == e.index) {
        ++found;
        break;
      }
  return static_cast<double>(found) / static_cast<double>(exact.size());
}

struct KnnIndex::Impl {
  KnnIndexParams params;
  KnnMethod method = KnnMethod::BruteForce;
  int n = 0, dim = 0;
  std::vector<float> data;  // n x dim
  // Approximate: PCA projection.
  int pdim = 0;
  std::vector<float> mean;       // dim
  std::vector<float> basis;      // pdim x dim (rows = principal axes)
  std::vector<float> projected;  // n x pdim
  std::unique_ptr<flann::Index<flann::L2<float>>> index;

  void project(const float* x, float* y) const {
    for (int a = 0; a < pdim; ++a) {
      const float* b = basis.data() + static_cast<std::size_t>(a) * dim;
      float s = 0;
      for (int j = 0; j < dim; ++j) s += (x[j] - mean[static_cast<std::size_t>(j)]) * b[j];
      y[a] = s;
    }
  }
};

KnnIndex::KnnIndex() : impl_(std::make_unique<Impl>()) {}
KnnIndex::~KnnIndex() = default;
KnnIndex::KnnIndex(KnnIndex&&) noexcept = default;
KnnIndex& KnnIndex::operator=(KnnIndex&&) noexcept = default;

sim::Status validate(const KnnIndexParams& p) {
  constexpr int kMax = std::numeric_limits<int>::max();
  return detail::ParamCheck("KnnIndexParams")
      .in("approx_threshold", p.approx_threshold, 1, kMax, "[>= 1]")
      .in("pca_dims", p.pca_dims, 0, kMax, "[1, dim]; 0 = no PCA")
      .in("trees", p.trees, 1, 16, "[1, 16]")
      .in("checks", p.checks, 1, kMax, "[>= 1]")
      .in("rerank_factor", p.rerank_factor, 1, kMax, "[>= 1]")
      .in("leaf_size", p.leaf_size, 1, kMax, "[>= 1]")
      .status();
}

void KnnIndex::set_search_params(int checks, int rerank_factor) {
  assert(checks >= 1 && rerank_factor >= 1 && "set_search_params: both must be >= 1");
  impl_->params.checks = checks;
  impl_->params.rerank_factor = rerank_factor;
}
const KnnIndexParams& KnnIndex::params() const {
  return impl_->params;
}

int KnnIndex::size() const {
  return impl_->n;
}
int KnnIndex::dim() const {
  return impl_->dim;
}
KnnMethod KnnIndex::method() const {
  return impl_->method;
}
const float* KnnIndex::row(int i) const {
  assert(i >= 0 && i < impl_->n && "row index out of range");
  return impl_->data.data() + static_cast<std::size_t>(i) * impl_->dim;
}

std::size_t KnnIndex::memory_bytes() const {
  std::size_t b = impl_->data.size() * sizeof(float) + impl_->projected.size() * sizeof(float) +
                  impl_->basis.size() * sizeof(float);
  if (impl_->index) b += static_cast<std::size_t>(impl_->index->usedMemory());
  return b;
}

void KnnIndex::build(const std::vector<std::vector<float>>& rows, const KnnIndexParams& params) {
  int dim = rows.empty() ? 0 : static_cast<int>(rows[0].size());
  std::vector<float> flat;
  flat.reserve(rows.size() * static_cast<std::size_t>(dim));
  for (const auto& r : rows) {
    assert(static_cast<int>(r.size()) == dim && "all rows must have the same dimension");
    flat.insert(flat.end(), r.begin(), r.end());
  }
  build(flat.data(), static_cast<int>(rows.size()), dim, params);
}

void KnnIndex::build(const float* data, int n, int dim, const KnnIndexParams& params) {
  assert(n >= 0 && dim >= 0 && (n == 0 || data) && "bad KnnIndex::build arguments");
  auto impl = std::make_unique<Impl>();
  impl->params = params;
  impl->n = n;
  assert(validate(params).ok() && "KnnIndex::build: KnnIndexParams out of range (see validate())");
  impl->dim = dim;
  impl->data.assign(data, data + static_cast<std::size_t>(n) * dim);
  KnnMethod m = params.method;
  if (m == KnnMethod::Auto)
    m = n > params.approx_threshold ? KnnMethod::Approximate : KnnMethod::Exact;
  if (n == 0 || dim == 0) m = KnnMethod::BruteForce;
  impl->method = m;
  if (m == KnnMethod::Exact) {
    flann::Matrix<float> mat(impl->data.data(), static_cast<std::size_t>(n),
                             static_cast<std::size_t>(dim));
    impl->index = std::make_unique<flann::Index<flann::L2<float>>>(
        mat, flann::KDTreeSingleIndexParams(params.leaf_size));
    impl->index->buildIndex();
  } else if (m == KnnMethod::Approximate) {
    int p = params.pca_dims <= 0 ? dim : std::min(params.pca_dims, dim);
    impl->pdim = p;
    impl->mean.assign(static_cast<std::size_t>(dim), 0.f);
    // PCA on a deterministic sample.
    int sample = std::min(n, 20000);
    std::mt19937_64 rng(params.seed);
    std::vector<int> idx(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) idx[static_cast<std::size_t>(i)] = i;
    if (sample < n) {
      for (int i = 0; i < sample; ++i) {
        std::uniform_int_distribution<int> u(i, n - 1);
        std::swap(idx[static_cast<std::size_t>(i)], idx[static_cast<std::size_t>(u(rng))]);
      }
    }
    Eigen::MatrixXd X(sample, dim);
    for (int i = 0; i < sample; ++i)
      for (int j = 0; j < dim; ++j)
        X(i, j) = impl->data[static_cast<std::size_t>(idx[static_cast<std::size_t>(i)]) * dim + j];
    Eigen::RowVectorXd mu = X.colwise().mean();
    X.rowwise() -= mu;
    Eigen::MatrixXd C = (X.transpose() * X) / std::max(1, sample - 1);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(C);
    impl->basis.resize(static_cast<std::size_t>(p) * dim);
    for (int a = 0; a < p; ++a) {
      int col = dim - 1 - a;  // eigenvalues ascending
      for (int j = 0; j < dim; ++j)
        impl->basis[static_cast<std::size_t>(a) * dim + j] =
            static_cast<float>(es.eigenvectors()(j, col));
    }
    for (int j = 0; j < dim; ++j)
      impl->mean[static_cast<std::size_t>(j)] = static_cast<float>(mu(j));
    impl->projected.resize(static_cast<std::size_t>(n) * p);
    for (int i = 0; i < n; ++i)
      impl->project(impl->data.data() + static_cast<std::size_t>(i) * dim,
                    impl->projected.data() + static_cast<std::size_t>(i) * p);
    flann::seed_random(static_cast<unsigned>(params.seed));
    flann::Matrix<float> mat(impl->projected.data(), static_cast<std::size_t>(n),
                             static_cast<std::size_t>(p));
    impl->index = std::make_unique<flann::Index<flann::L2<float>>>(
        mat, flann::KDTreeIndexParams(params.trees));
    impl->index->buildIndex();
  }
  impl_ = std::move(impl);
}

void KnnIndex::search(const float* q, int k, std::vector<KnnHit>* out, int exclude) const {
  const Impl& m = *impl_;
  out->clear();
  if (k <= 0 || m.n == 0) return;
  int want = std::min(k + (exclude >= 0 ? 1 : 0), m.n);
  if (m.method == KnnMethod::BruteForce) {
    brute_force_knn(m.data.data(), m.n, m.dim, q, k, out, exclude);
    return;
  }
  if (m.method == KnnMethod::Exact) {
    std::vector<int> ind(static_cast<std::size_t>(want));
    std::vector<float> dst(static_cast<std::size_t>(want));
    flann::Matrix<int> mi(ind.data(), 1, static_cast<std::size_t>(want));
    flann::Matrix<float> md(dst.data(), 1, static_cast<std::size_t>(want));
    flann::Matrix<float> mq(const_cast<float*>(q), 1, static_cast<std::size_t>(m.dim));
    flann::SearchParams sp(flann::FLANN_CHECKS_UNLIMITED);
    sp.eps = 0;
    sp.sorted = true;
    int found = m.index->knnSearch(mq, mi, md, static_cast<std::size_t>(want), sp);
    for (int i = 0; i < found && static_cast<int>(out->size()) < k; ++i) {
      if (ind[static_cast<std::size_t>(i)] == exclude || ind[static_cast<std::size_t>(i)] < 0)
        continue;
      out->push_back({ind[static_cast<std::size_t>(i)],
                      std::sqrt(std::max(0.f, dst[static_cast<std::size_t>(i)]))});
    }
    return;
  }
  // Approximate: candidates in PCA space, re-ranked exactly.
  int cand = std::min(m.n, want * m.params.rerank_factor);
  std::vector<float> pq(static_cast<std::size_t>(m.pdim));
  m.project(q, pq.data());
  std::vector<int> ind(static_cast<std::size_t>(cand));
  std::vector<float> dst(static_cast<std::size_t>(cand));
  flann::Matrix<int> mi(ind.data(), 1, static_cast<std::size_t>(cand));
  flann::Matrix<float> md(dst.data(), 1, static_cast<std::size_t>(cand));
  flann::Matrix<float> mq(pq.data(), 1, static_cast<std::size_t>(m.pdim));
  flann::SearchParams sp(m.params.checks);
  sp.sorted = false;
  int found = m.index->knnSearch(mq, mi, md, static_cast<std::size_t>(cand), sp);
  TopK top(k);
  for (int i = 0; i < found; ++i) {
    int r = ind[static_cast<std::size_t>(i)];
    if (r < 0 || r >= m.n || r == exclude) continue;
    top.push(dist_sq(m.data.data() + static_cast<std::size_t>(r) * m.dim, q, m.dim), r);
  }
  top.finish(out);
}

}  // namespace control
