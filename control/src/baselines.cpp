// baselines.cpp - template recognisers for the evaluation: ours (features.h + KNN
// interpolation), Gesture Coder T/R/S only, $P point clouds, DTW on the centroid path.
//
// [SECTION] template recogniser (shared by all)
// [SECTION] ours and Gesture Coder T/R/S
// [SECTION] $P
// [SECTION] DTW
#include "control/baselines.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "control/placement.h"

namespace control {

// [SECTION] template recogniser (shared by all)

namespace {

// A recogniser that stores one representation per training example and answers with the
// K nearest ones (1 for the nearest-template baselines). Rejection as in query.h: the
// query's nearest distance against a quantile of the training set's own leave-one-out
// nearest-neighbour distances, times a factor.
class TemplateKnn : public Recognizer {
 public:
  /// vote: label by weighted vote of the K nearest (else the nearest template's label).
  TemplateKnn(std::string name, KnnParams kp, bool vote)
      : name_(std::move(name)), kp_(kp), vote_(vote) {}
  std::string name() const override { return name_; }

  Status train(const std::vector<const EvalExample*>& train) override {
    train_ = train;
    reps_.clear();
    reps_.reserve(train.size());
    std::vector<const EvalExample*> kept;
    hands_.clear();
    motions_.clear();
    for (const EvalExample* e : train) {
      std::vector<float> r;
      if (!represent(e->recording, &r)) continue;  // unusable recording: not a template
      reps_.push_back(std::move(r));
      kept.push_back(e);
      // What the template's hand did and its motion did, for the gains (placement.h).
      Gesture g;
      GesturePlacement pl;
      Amounts h;
      if (recording_to_gesture(e->recording, &g) && measure_placement(g, placement_, &pl) &&
          !pl.path.empty()) {
        h.travel = pl.path.back();
        h.log_scale = pl.has_scale ? std::log(pl.scale_ratio) : 0.0;
        h.turn = pl.has_rotation ? pl.rotation : 0.0;
      }
      hands_.push_back(h);
      motions_.push_back(e->motion ? motion_amounts(*e->motion) : Amounts());
    }
    train_ = kept;
    if (train_.empty()) return Status::Error(name_ + ": no usable training example");
    post_fit(&reps_);
    // Calibrate the rejection threshold: leave-one-out nearest distances (query.h's rule).
    std::vector<double> nn;
    const size_t n = train_.size();
    const size_t samples = std::min(n, static_cast<size_t>(std::max(10, kp_.calibration_samples)));
    for (size_t s = 0; s < samples; ++s) {
      const size_t i = s * n / samples;
      double best = HUGE_VAL;
      for (size_t j = 0; j < n; ++j)
        if (j != i) best = std::min(best, distance_bounded(reps_[i], reps_[j], best));
      if (std::isfinite(best)) nn.push_back(best);
    }
    if (nn.empty()) {
      threshold_ = HUGE_VAL;
    } else {
      std::sort(nn.begin(), nn.end());
      const double pos = std::clamp(kp_.reject_quantile, 0.0, 1.0) * (nn.size() - 1);
      const size_t lo = static_cast<size_t>(pos), hi = std::min(nn.size() - 1, lo + 1);
      threshold_ = (nn[lo] + (nn[hi] - nn[lo]) * (pos - lo)) * std::max(kp_.reject_factor, 0.0);
    }
    return Status::Ok();
  }

  Status answer(const Recording& query, EvalAnswer* out) const override {
    *out = EvalAnswer();
    // The same pipeline around every recogniser as around ours (query.cpp): a tap is no
    // command, the K nearest examples' motions are interpolated with ours' weights, and the
    // gesture's placement is applied. Only the representation and its distance differ.
    Gesture g;
    GesturePlacement pl;
    const bool have_gesture =
        recording_to_gesture(query, &g) && measure_placement(g, placement_, &pl);
    if (have_gesture && pl.tap) {
      out->rejected = true;
      return Status::Ok();
    }
    std::vector<float> r;
    if (!represent(query, &r)) {
      out->rejected = true;
      return Status::Ok();
    }
    post_apply(&r);
    const int k = std::clamp(kp_.k, 1, 64);
    std::vector<std::pair<double, size_t>> best;  // (distance, index), sorted, size <= k
    for (size_t j = 0; j < reps_.size(); ++j) {
      const double bound = static_cast<int>(best.size()) < k ? HUGE_VAL : best.back().first;
      const double d = distance_bounded(r, reps_[j], bound);
      if (static_cast<int>(best.size()) < k || d < best.back().first) {
        best.emplace_back(d, j);
        std::sort(best.begin(), best.end());
        if (static_cast<int>(best.size()) > k) best.pop_back();
      }
    }
    if (best.empty() || !(best.front().first <= threshold_)) {
      out->rejected = true;
      return Status::Ok();
    }
    std::vector<double> w;
    std::vector<const sim::CrowdMotion*> ms;
    std::vector<Amounts> hands, motions;
    std::map<std::string, double> votes;
    // Ours' weights (query.cpp): 1 / (d + 0.05 T)^2, T the rejection threshold.
    const double soft = 0.05 * (std::isfinite(threshold_) && threshold_ > 0 ? threshold_ : 1.0);
    for (const auto& [d, j] : best) {
      const double wi = 1.0 / ((d + soft) * (d + soft) + 1e-300);
      if (!train_[j]->motion) continue;
      w.push_back(wi);
      ms.push_back(train_[j]->motion);
      hands.push_back(hands_[j]);
      motions.push_back(motions_[j]);
      votes[train_[j]->label] += wi;
    }
    // KNN recognisers vote; $P and DTW keep their own rule, the nearest template's label.
    if (vote_ && !votes.empty())
      out->label = std::max_element(votes.begin(), votes.end(), [](auto& a, auto& b) {
                     return a.second < b.second;
                   })->first;
    else
      out->label = train_[best.front().second]->label;
    if (ms.empty()) return Status::Ok();
    if (Status s = sim::interpolate_motions(ms, w, &out->motion); !s) return s;
    if (have_gesture) {
      PlacementApplied applied;
      apply_placement(pl, placement_, &out->motion, &applied, placement_gains(hands, motions, w));
    }
    return Status::Ok();
  }

 protected:
  virtual bool represent(const Recording& rec, std::vector<float>* out) const = 0;
  virtual double distance(const std::vector<float>& a, const std::vector<float>& b) const = 0;
  /// Distance, or any value >= bound once it is known to exceed bound (early abandoning).
  virtual double distance_bounded(const std::vector<float>& a, const std::vector<float>& b,
                                  double bound) const {
    (void)bound;
    return distance(a, b);
  }
  virtual void post_fit(std::vector<std::vector<float>>* reps) { (void)reps; }
  virtual void post_apply(std::vector<float>* r) const { (void)r; }

 private:
  std::string name_;
  KnnParams kp_;
  bool vote_;
  PlacementParams placement_;
  std::vector<const EvalExample*> train_;
  std::vector<std::vector<float>> reps_;
  std::vector<Amounts> hands_, motions_;  // per template: what its hand did, its motion did
  double threshold_ = HUGE_VAL;
};

double l2(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0;
  const size_t n = std::min(a.size(), b.size());
  for (size_t i = 0; i < n; ++i) {
    const double d = a[i] - b[i];
    s += d * d;
  }
  return std::sqrt(s);
}

// [SECTION] ours and Gesture Coder T/R/S

class FeatureKnn : public TemplateKnn {
 public:
  FeatureKnn(std::string name, FeatureParams fp, KnnParams kp)
      : TemplateKnn(std::move(name), kp, true), fp_(fp) {}

 protected:
  bool represent(const Recording& rec, std::vector<float>* out) const override {
    Gesture g;
    if (!recording_to_gesture(rec, &g)) return false;
    return static_cast<bool>(extract_features(g, fp_, out));
  }
  double distance(const std::vector<float>& a, const std::vector<float>& b) const override {
    return l2(a, b);
  }
  void post_fit(std::vector<std::vector<float>>* reps) override {
    norm_.fit(*reps, fp_);
    for (auto& r : *reps) norm_.apply(&r);
  }
  void post_apply(std::vector<float>* r) const override { norm_.apply(r); }

 private:
  FeatureParams fp_;
  FeatureNormalizer norm_;
};

}  // namespace

std::unique_ptr<Recognizer> make_feature_knn(const FeatureParams& fp, const KnnParams& kp,
                                             const std::string& name) {
  return std::make_unique<FeatureKnn>(name, fp, kp);
}

std::unique_ptr<Recognizer> make_gesture_coder_trs(const KnnParams& kp) {
  FeatureParams fp;
  fp.w_translation = fp.w_rotation = fp.w_scaling = 1;
  fp.w_orbit = fp.w_obb = fp.w_start = fp.w_fingers = 0;
  return std::make_unique<FeatureKnn>("gesture_coder_trs", fp, kp);
}

// [SECTION] $P

namespace {
// All points of all tracks in time order of their strokes, resampled to n points equally
// spaced along the (concatenated) path, then scaled into the unit box and centred ($P).
std::vector<Vec2> resample_path(const Gesture& g, int n) {
  std::vector<std::vector<Vec2>> strokes;
  for (const FingerTrack& tr : g.tracks)
    if (!tr.p.empty()) strokes.push_back(tr.p);
  double total = 0;
  for (const auto& s : strokes)
    for (size_t i = 1; i < s.size(); ++i) total += length(s[i] - s[i - 1]);
  std::vector<Vec2> out;
  if (strokes.empty()) return out;
  if (!(total > 0)) {
    out.assign(n, strokes[0][0]);
    return out;
  }
  const double I = total / (n - 1);
  double D = 0;
  out.push_back(strokes[0][0]);
  for (const auto& s0 : strokes) {
    std::vector<Vec2> s = s0;
    for (size_t i = 1; i < s.size(); ++i) {
      const double d = length(s[i] - s[i - 1]);
      if (D + d >= I && d > 0) {
        const Vec2 q = s[i - 1] + (s[i] - s[i - 1]) * ((I - D) / d);
        out.push_back(q);
        s.insert(s.begin() + i, q);
        D = 0;
      } else {
        D += d;
      }
      if (static_cast<int>(out.size()) >= n) break;
    }
    if (static_cast<int>(out.size()) >= n) break;
  }
  while (static_cast<int>(out.size()) < n) out.push_back(strokes.back().back());
  return out;
}
}  // namespace

std::vector<Vec2> dollar_p_cloud(const Gesture& g, int points) {
  points = std::clamp(points, 4, 256);
  std::vector<Vec2> p = resample_path(g, points);
  if (p.empty()) return p;
  double x0 = HUGE_VAL, x1 = -HUGE_VAL, y0 = HUGE_VAL, y1 = -HUGE_VAL;
  for (Vec2 q : p) {
    x0 = std::min(x0, q.x);
    x1 = std::max(x1, q.x);
    y0 = std::min(y0, q.y);
    y1 = std::max(y1, q.y);
  }
  const double s = std::max({x1 - x0, y1 - y0, 1e-9});
  Vec2 c;
  for (Vec2& q : p) {
    q = Vec2((q.x - x0) / s, (q.y - y0) / s);
    c += q;
  }
  c = c / static_cast<double>(p.size());
  for (Vec2& q : p) q -= c;
  return p;
}

static double cloud_distance(const std::vector<Vec2>& a, const std::vector<Vec2>& b, size_t start,
                             double bound = HUGE_VAL) {
  const size_t n = a.size();
  std::vector<char> matched(n, 0);
  double sum = 0;
  size_t i = start;
  do {
    double best = HUGE_VAL;
    size_t idx = 0;
    for (size_t j = 0; j < n; ++j)
      if (!matched[j]) {
        const double d = length_sq(a[i] - b[j]);
        if (d < best) {
          best = d;
          idx = j;
        }
      }
    matched[idx] = 1;
    const double w = 1 - static_cast<double>((i + n - start) % n) / n;
    sum += w * std::sqrt(best);
    if (sum >= bound) return sum;  // early abandoning: cannot beat the best so far
    i = (i + 1) % n;
  } while (i != start);
  return sum;
}

static double dollar_p_bounded(const std::vector<Vec2>& a, const std::vector<Vec2>& b,
                               double bound) {
  if (a.empty() || a.size() != b.size()) return HUGE_VAL;
  const size_t n = a.size();
  const size_t step = std::max<size_t>(1, static_cast<size_t>(std::floor(std::pow(n, 0.5))));
  double best = bound;
  for (size_t i = 0; i < n; i += step) {
    best = std::min(best, cloud_distance(a, b, i, best));
    best = std::min(best, cloud_distance(b, a, i, best));
  }
  return best;
}

double dollar_p_distance(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  return dollar_p_bounded(a, b, HUGE_VAL);
}

namespace {
std::vector<float> flatten(const std::vector<Vec2>& v) {
  std::vector<float> f;
  f.reserve(2 * v.size());
  for (Vec2 p : v) {
    f.push_back(static_cast<float>(p.x));
    f.push_back(static_cast<float>(p.y));
  }
  return f;
}
std::vector<Vec2> unflatten(const std::vector<float>& f) {
  std::vector<Vec2> v(f.size() / 2);
  for (size_t i = 0; i < v.size(); ++i) v[i] = Vec2(f[2 * i], f[2 * i + 1]);
  return v;
}

/// A template recogniser over one point sequence per recording: `points` resamples the
/// gesture to n points, `distance` compares two sequences of n points (any value >= bound
/// once the distance is known to exceed bound; HUGE_VAL as bound asks for the distance).
struct PointMethod {
  const char* name;
  std::vector<Vec2> (*points)(const Gesture& g, int n);
  double (*distance)(const std::vector<Vec2>& a, const std::vector<Vec2>& b, int n, double bound);
};

class PointKnn : public TemplateKnn {
 public:
  PointKnn(PointMethod m, KnnParams kp, int points)
      : TemplateKnn(m.name, kp, false), m_(m), n_(points) {}

 protected:
  bool represent(const Recording& rec, std::vector<float>* out) const override {
    Gesture g;
    if (!recording_to_gesture(rec, &g)) return false;
    *out = flatten(m_.points(g, n_));
    return !out->empty();
  }
  double distance(const std::vector<float>& a, const std::vector<float>& b) const override {
    return m_.distance(unflatten(a), unflatten(b), n_, HUGE_VAL);
  }
  double distance_bounded(const std::vector<float>& a, const std::vector<float>& b,
                          double bound) const override {
    return m_.distance(unflatten(a), unflatten(b), n_, bound);
  }

 private:
  PointMethod m_;
  int n_;
};
}  // namespace

std::unique_ptr<Recognizer> make_dollar_p(const KnnParams& kp, int points) {
  const PointMethod m{"dollar_p", dollar_p_cloud,
                      [](const std::vector<Vec2>& a, const std::vector<Vec2>& b, int,
                         double bound) { return dollar_p_bounded(a, b, bound); }};
  return std::make_unique<PointKnn>(m, kp, points);
}

// [SECTION] DTW

std::vector<Vec2> centroid_trajectory(const Gesture& g, int points) {
  points = std::clamp(points, 2, 1024);
  double D = 0;
  for (const FingerTrack& tr : g.tracks)
    if (!tr.t.empty()) D = std::max(D, tr.t.back());
  std::vector<Vec2> out;
  Vec2 last;
  for (int i = 0; i < points; ++i) {
    const double t = D * i / (points - 1);
    Vec2 c;
    int m = 0;
    for (const FingerTrack& tr : g.tracks) {
      if (tr.t.empty() || t < tr.t.front() || t > tr.t.back()) continue;
      auto it = std::upper_bound(tr.t.begin(), tr.t.end(), t);
      size_t j = static_cast<size_t>(it - tr.t.begin());
      Vec2 p;
      if (j == 0)
        p = tr.p.front();
      else if (j >= tr.t.size())
        p = tr.p.back();
      else {
        const double t0 = tr.t[j - 1], t1 = tr.t[j];
        const double a = t1 > t0 ? (t - t0) / (t1 - t0) : 1;
        p = tr.p[j - 1] * (1 - a) + tr.p[j] * a;
      }
      c += p;
      ++m;
    }
    if (m > 0) last = c / m;
    out.push_back(last);  // no finger down at t (between strokes): hold the last centroid
  }
  return out;
}

double dtw_distance(const std::vector<Vec2>& a, const std::vector<Vec2>& b, int band) {
  const size_t n = a.size(), m = b.size();
  if (n == 0 || m == 0) return HUGE_VAL;
  const size_t w = band < 0 ? std::max(n, m) : std::max<size_t>(band, n > m ? n - m : m - n);
  std::vector<double> prev(m + 1, HUGE_VAL), cur(m + 1, HUGE_VAL);
  std::vector<int> plen(m + 1, 0), clen(m + 1, 0);
  prev[0] = 0;
  for (size_t i = 1; i <= n; ++i) {
    std::fill(cur.begin(), cur.end(), HUGE_VAL);
    const size_t lo = i > w ? i - w : 1, hi = std::min(m, i + w);
    for (size_t j = lo; j <= hi; ++j) {
      const double c = length(a[i - 1] - b[j - 1]);
      double best = prev[j - 1];
      int len = plen[j - 1];
      if (prev[j] < best) {
        best = prev[j];
        len = plen[j];
      }
      if (cur[j - 1] < best) {
        best = cur[j - 1];
        len = clen[j - 1];
      }
      cur[j] = best + c;
      clen[j] = len + 1;
    }
    std::swap(prev, cur);
    std::swap(plen, clen);
  }
  return plen[m] > 0 ? prev[m] / plen[m] : HUGE_VAL;
}

std::unique_ptr<Recognizer> make_centroid_dtw(const KnnParams& kp, int points) {
  // DTW runs in full whatever the bound (no early abandoning), its band a quarter of the points.
  const PointMethod m{"centroid_dtw", centroid_trajectory,
                      [](const std::vector<Vec2>& a, const std::vector<Vec2>& b, int n, double) {
                        return dtw_distance(a, b, std::max(2, n / 4));
                      }};
  return std::make_unique<PointKnn>(m, kp, points);
}

}  // namespace control
