// kmeans.cpp - clustering with k grown until a distance threshold holds: k-medoids over a
// distance matrix (actions) and k-means over postures (quaternion means).
#include <algorithm>
#include <cmath>
#include <limits>

#include "mocap/boxing.h"

namespace mocap {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxIterations = 30;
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
  while (true) {
    // Lloyd-style alternation.
    for (int it = 0; it < kMaxIterations; ++it) {
      for (int i = 0; i < n; ++i) {
        int b = 0;
        double bd = kInf;
        for (int c = 0; c < static_cast<int>(medoids.size()); ++c) {
          const double d = dist(i, medoids[c]);
          if (d < bd) bd = d, b = c;
        }
        assign[i] = b;
      }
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
    int worst = -1;
    double worst_d = -1;
    for (int i = 0; i < n; ++i) {
      int b = 0;
      double bd = kInf;
      for (int c = 0; c < static_cast<int>(medoids.size()); ++c)
        if (dist(i, medoids[c]) < bd) bd = dist(i, medoids[c]), b = c;
      assign[i] = b;
      if (bd > threshold && bd > worst_d) worst_d = bd, worst = i;
    }
    if (worst < 0 || static_cast<int>(medoids.size()) >= n) break;
    if (std::find(medoids.begin(), medoids.end(), worst) != medoids.end()) break;  // cannot happen
    medoids.push_back(worst);
  }
  // Drop empty clusters and renumber.
  std::vector<int> remap(medoids.size(), -1);
  std::vector<int> kept;
  for (int i = 0; i < n; ++i)
    if (remap[assign[i]] < 0)
      remap[assign[i]] = static_cast<int>(kept.size()), kept.push_back(medoids[assign[i]]);
  for (int i = 0; i < n; ++i) assign[i] = remap[assign[i]];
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
  std::vector<double> dmin(n);
  while (true) {
    for (int it = 0; it < kMaxIterations; ++it) {
      bool changed = false;
      for (int i = 0; i < n; ++i) {
        int b = 0;
        double bd = kInf;
        for (int c = 0; c < static_cast<int>(means.size()); ++c) {
          const double d = posture_distance(items[i], means[c]);
          if (d < bd) bd = d, b = c;
        }
        if (assign[i] != b) changed = true;
        assign[i] = b;
        dmin[i] = bd;
      }
      if (!changed && it > 0) break;
      for (int c = 0; c < static_cast<int>(means.size()); ++c) {
        std::vector<const Posture*> m;
        for (int i = 0; i < n; ++i)
          if (assign[i] == c) m.push_back(&items[i]);
        if (!m.empty()) means[c] = mean_posture(m);
      }
    }
    // Final assignment against the final means.
    int worst = -1;
    double worst_d = -1;
    for (int i = 0; i < n; ++i) {
      int b = 0;
      double bd = kInf;
      for (int c = 0; c < static_cast<int>(means.size()); ++c) {
        const double d = posture_distance(items[i], means[c]);
        if (d < bd) bd = d, b = c;
      }
      assign[i] = b;
      if (bd > threshold && bd > worst_d) worst_d = bd, worst = i;
    }
    if (worst < 0 || static_cast<int>(means.size()) >= n) break;
    means.push_back(items[worst]);
  }
  std::vector<int> remap(means.size(), -1);
  std::vector<Posture> kept;
  for (int i = 0; i < n; ++i)
    if (remap[assign[i]] < 0)
      remap[assign[i]] = static_cast<int>(kept.size()), kept.push_back(means[assign[i]]);
  for (int i = 0; i < n; ++i) assign[i] = remap[assign[i]];
  if (means_out) *means_out = kept;
  return assign;
}

}  // namespace mocap
