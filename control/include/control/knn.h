// knn.h - K nearest neighbours over normalised feature vectors (FLANN). Exact search for small
// sets (FLANN's single kd-tree, or brute force), an approximate index for large ones
// (PCA to a few dimensions, randomised kd-trees, candidates re-ranked exactly in full
// dimension), chosen by size. Distances are Euclidean (not squared).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sim/status.h"

namespace control {

enum class KnnMethod {
  Auto,        ///< Exact below `approx_threshold` points, Approximate above
  BruteForce,  ///< linear scan (the reference)
  Exact,       ///< FLANN KDTreeSingleIndex (exact)
  Approximate  ///< PCA + FLANN randomised kd-trees + exact re-ranking
};
const char* knn_method_name(KnnMethod m);

struct KnnIndexParams {
  KnnMethod method = KnnMethod::Auto;
  int approx_threshold = 50000;  ///< point count above which Auto goes approximate [>= 1]
  // Approximate defaults: chosen with `crowdctl bench control --sweep` on 1,000,000 generated
  // examples (dim 214), with a margin for the build-to-build spread of recall (see `seed`):
  // docs/control-database.md has the table.
  int pca_dims = 64;       ///< PCA dimensions for the approximate index [1, dim]; 0 = no PCA
  int trees = 4;           ///< randomised kd-trees [1, 16]
  int checks = 640;        ///< leaves checked per query (approximate) [>= 1]
  int rerank_factor = 16;  ///< candidates fetched per wanted neighbour, re-ranked exactly [>= 1]
  int leaf_size = 16;      ///< exact kd-tree leaf size [>= 1]
  /// Seed of the PCA sample and of FLANN's split choice. Debian's FLANN 1.9.2 shuffles the
  /// points of each randomised tree with std::random_device, so approximate builds are NOT
  /// reproducible (recall@5 varies by about +-0.01 between builds); exact ones are.
  std::uint64_t seed = 1;
};

/// Checks every field against its documented range (pca_dims only >= 0: dim is known at build);
/// the error names the field, its value and the range. KnnIndex::build asserts it.
sim::Status validate(const KnnIndexParams& p);

struct KnnHit {
  int index = 0;       ///< row in the data the index was built on
  float distance = 0;  ///< Euclidean distance
};

class KnnIndex {
 public:
  KnnIndex();
  ~KnnIndex();
  KnnIndex(KnnIndex&&) noexcept;
  KnnIndex& operator=(KnnIndex&&) noexcept;

  /// Builds over `n` rows of `dim` floats (row-major, copied). n may be 0 (queries return
  /// nothing). Rows must be finite (assert).
  void build(const float* data, int n, int dim, const KnnIndexParams& params = KnnIndexParams());
  void build(const std::vector<std::vector<float>>& rows,
             const KnnIndexParams& params = KnnIndexParams());

  /// The k nearest rows to `q` (dim floats), closest first; fewer if the set is smaller.
  /// `exclude` (>= 0) skips that row (leave-one-out).
  void search(const float* q, int k, std::vector<KnnHit>* out, int exclude = -1) const;

  /// Changes the approximate index's search-time settings (no rebuild): leaves checked and
  /// candidates per wanted neighbour (both >= 1, asserted). No effect on exact methods.
  void set_search_params(int checks, int rerank_factor);
  const KnnIndexParams& params() const;

  int size() const;
  int dim() const;
  KnnMethod method() const;          ///< the method actually used (Auto resolved)
  std::size_t memory_bytes() const;  ///< data + index structures (estimate)
  const float* row(int i) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Brute-force reference: k nearest by linear scan (Euclidean).
void brute_force_knn(const float* data, int n, int dim, const float* q, int k,
                     std::vector<KnnHit>* out, int exclude = -1);

/// recall@k of `approx` against `exact` (fraction of exact's indices found).
double recall_at_k(const std::vector<KnnHit>& exact, const std::vector<KnnHit>& approx);

}  // namespace control
