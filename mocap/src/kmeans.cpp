// kmeans.cpp - clustering with k grown until a distance threshold holds: k-medoids over a
// distance matrix (actions) and k-means over postures (quaternion means).
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "mocap/boxing.h"

namespace mocap {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxIterations = 30;

/// Assigns each of the `n` items to the nearest of `k` centres by `d(i, c)` (the first centre on
/// ties). Returns the item furthest from its centre among those further than `threshold` (-1 if
/// none); *changed (optional) tells whether any assignment changed.
template <class Dist>
int assign_nearest(int n, int k, const Dist& d, double threshold, std::vector<int>* assign,
                   bool* changed = nullptr) {
  int worst = -1;
  double worst_d = -1;
  for (int i = 0; i < n; ++i) {
    int b = 0;
    double bd = kInf;
    for (int c = 0; c < k; ++c) {
      const double v = d(i, c);
      if (v < bd) bd = v, b = c;
    }
    if (changed && (*assign)[i] != b) *changed = true;
    (*assign)[i] = b;
    if (bd > threshold && bd > worst_d) worst_d = bd, worst = i;
  }
  return worst;
}

/// Drops the centres no item is assigned to and renumbers the assignment in order of first use.
template <class T>
std::vector<T> drop_empty_clusters(const std::vector<T>& centres, std::vector<int>* assign) {
  std::vector<int> remap(centres.size(), -1);
  std::vector<T> kept;
  for (int& a : *assign) {
    if (remap[a] < 0) remap[a] = static_cast<int>(kept.size()), kept.push_back(centres[a]);
    a = remap[a];
  }
  return kept;
}

}  // namespace

std::vector<int> grow_kmedoids(const Eigen::MatrixXd& dist, double threshold,
                               std::vector<int>* medoids_out) {
  const int n = static_cast<int>(dist.rows());
  std::vector<int> assign(n, 0);
  std::vector<int> medoids;
  if (n == 0) {
    if (medoids_out) medoids_out->clear();
    return assign;
  }
  // First medoid: the item with the smallest sum of finite distances (most central).
  {
    int best = 0;
    double best_sum = kInf;
    for (int i = 0; i < n; ++i) {
      double s = 0;
      for (int j = 0; j < n; ++j) s += std::isfinite(dist(i, j)) ? dist(i, j) : 1e12;
      if (s < best_sum) best_sum = s, best = i;
    }
    medoids.push_back(best);
  }
  auto to_medoid = [&](int i, int c) { return dist(i, medoids[c]); };
  while (true) {
    // Lloyd-style alternation.
    for (int it = 0; it < kMaxIterations; ++it) {
      assign_nearest(n, static_cast<int>(medoids.size()), to_medoid, kInf, &assign);
      bool changed = false;
      for (int c = 0; c < static_cast<int>(medoids.size()); ++c) {
        int best = medoids[c];
        double best_sum = kInf;
        for (int i = 0; i < n; ++i) {
          if (assign[i] != c) continue;
          double s = 0;
          for (int j = 0; j < n && s < best_sum; ++j)
            if (assign[j] == c) s += dist(i, j);
          if (s < best_sum) best_sum = s, best = i;
        }
        if (best != medoids[c]) medoids[c] = best, changed = true;
      }
      if (!changed) break;
    }
    // Reassign once more to the final medoids, then check the threshold.
    const int worst =
        assign_nearest(n, static_cast<int>(medoids.size()), to_medoid, threshold, &assign);
    if (worst < 0 || static_cast<int>(medoids.size()) >= n) break;
    if (std::find(medoids.begin(), medoids.end(), worst) != medoids.end()) break;  // cannot happen
    medoids.push_back(worst);
  }
  const std::vector<int> kept = drop_empty_clusters(medoids, &assign);
  if (medoids_out) *medoids_out = kept;
  return assign;
}

std::vector<int> grow_kmeans_postures(const std::vector<Posture>& items, double threshold,
                                      std::vector<Posture>* means_out) {
  const int n = static_cast<int>(items.size());
  std::vector<int> assign(n, 0);
  std::vector<Posture> means;
  if (n == 0) {
    if (means_out) means_out->clear();
    return assign;
  }
  {
    std::vector<const Posture*> all;
    for (const auto& p : items) all.push_back(&p);
    means.push_back(mean_posture(all));
  }
  auto to_mean = [&](int i, int c) { return posture_distance(items[i], means[c]); };
  while (true) {
    for (int it = 0; it < kMaxIterations; ++it) {
      bool changed = false;
      assign_nearest(n, static_cast<int>(means.size()), to_mean, kInf, &assign, &changed);
      if (!changed && it > 0) break;
      for (int c = 0; c < static_cast<int>(means.size()); ++c) {
        std::vector<const Posture*> m;
        for (int i = 0; i < n; ++i)
          if (assign[i] == c) m.push_back(&items[i]);
        if (!m.empty()) means[c] = mean_posture(m);
      }
    }
    // Final assignment against the final means.
    const int worst =
        assign_nearest(n, static_cast<int>(means.size()), to_mean, threshold, &assign);
    if (worst < 0 || static_cast<int>(means.size()) >= n) break;
    means.push_back(items[worst]);
  }
  std::vector<Posture> kept = drop_empty_clusters(means, &assign);
  if (means_out) *means_out = std::move(kept);
  return assign;
}

}  // namespace mocap
