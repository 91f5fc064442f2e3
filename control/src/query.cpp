// query.cpp - gesture -> K nearest examples -> interpolated crowd motion + confidence.
// The rule is documented in query.h and docs/control-database.md.
#include "control/query.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace control {

const char* answer_status_name(AnswerStatus s) {
  return s == AnswerStatus::Accepted ? "accepted" : "unknown";
}

Status recording_features(const Recording& rec, const FeatureParams& params,
                          std::vector<float>* out, const TouchStreamParams& stream) {
  Gesture g;
  if (Status s = recording_to_gesture(rec, &g, stream); !s) return s;
  return extract_features(g, params, out);
}

Featurizer standard_featurizer(const FeatureParams& params) {
  return [params](const Recording& rec, std::vector<float>* out) {
    return recording_features(rec, params, out);
  };
}

MotionFitter standard_motion_fitter() {
  return [](const sim::CrowdClip& clip, sim::CrowdMotion* out) {
    return sim::fit_crowd_motion(clip, sim::MotionFitParams(), out);
  };
}

Status QueryEngine::load(const Database& db, const QueryParams& params) {
  ExampleSet set;
  if (Status s = db.load_examples(kFeatureVersion, kMotionFitVersion, &set); !s) return s;
  if (set.examples.empty()) {
    DbMeta m;
    db.meta(&m);
    std::int64_t recs = 0;
    db.counts(nullptr, nullptr, &recs, nullptr, nullptr);
    if (recs > 0)
      return Status::Error(db.path() + ": " + std::to_string(recs) +
                           " recordings but no features at feature version " +
                           std::to_string(kFeatureVersion) +
                           " (stored: " + std::to_string(m.feature_version) +
                           "); run `crowdctl db rebuild --db " + db.path() + "`");
  }
  return build(std::move(set), params);
}

Status QueryEngine::build(ExampleSet set, const QueryParams& params) {
  params_ = params;
  params_.k = std::clamp(params_.k, 1, 64);
  if (!(params_.percentile >= 0.5 && params_.percentile <= 1)) params_.percentile = 0.95;
  if (!(params_.threshold_factor > 0) || !std::isfinite(params_.threshold_factor))
    params_.threshold_factor = 1.5;
  if (!(params_.weight_softening > 0) || !std::isfinite(params_.weight_softening))
    params_.weight_softening = 0.05;
  set_ = std::move(set);
  const int n = static_cast<int>(set_.examples.size());
  int dim = n ? static_cast<int>(set_.examples[0].features.size()) : 0;
  std::vector<std::vector<float>> rows;
  rows.reserve(static_cast<std::size_t>(n));
  for (const Example& e : set_.examples) {
    if (static_cast<int>(e.features.size()) != dim)
      return Status::Error("examples have different feature dimensions (" + std::to_string(dim) +
                           " and " + std::to_string(e.features.size()) + "); rebuild features");
    rows.push_back(e.features);
  }
  for (const Example& e : set_.examples)
    if (!set_.motion_of(e.clip_id))
      return Status::Error("no crowd motion stored for clip id " + std::to_string(e.clip_id) +
                           " (label '" + e.label + "'); run `crowdctl db rebuild`");
  if (n > 0) norm_.fit(rows, params_.features);
  normalised_.assign(static_cast<std::size_t>(n) * dim, 0.f);
  for (int i = 0; i < n; ++i) {
    std::vector<float> v = rows[static_cast<std::size_t>(i)];
    norm_.apply(&v);
    std::copy(v.begin(), v.end(), normalised_.begin() + static_cast<std::ptrdiff_t>(i) * dim);
  }
  index_.build(normalised_.data(), n, dim, params_.knn);
  // Leave-one-out nearest-neighbour distances on a deterministic subsample.
  loo_.clear();
  threshold_ = 0;
  base_ = 0;
  if (n >= 2) {
    int samples = std::min(n, std::max(10, params_.calibration_samples));
    std::vector<KnnHit> hits;
    for (int s = 0; s < samples; ++s) {
      int i = static_cast<int>(static_cast<std::int64_t>(s) * n / samples);
      index_.search(normalised_.data() + static_cast<std::size_t>(i) * dim, 1, &hits, i);
      if (!hits.empty()) loo_.push_back(hits[0].distance);
    }
    std::vector<double> sorted = loo_;
    std::sort(sorted.begin(), sorted.end());
    if (!sorted.empty()) {
      double pos = params_.percentile * static_cast<double>(sorted.size() - 1);
      std::size_t lo = static_cast<std::size_t>(std::floor(pos));
      std::size_t hi = std::min(sorted.size() - 1, lo + 1);
      double q = sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - static_cast<double>(lo));
      base_ = q;
      threshold_ = params_.threshold_factor * q;
    }
  }
  return Status::Ok();
}

Status QueryEngine::answer(const Gesture& g, QueryAnswer* out) const {
  std::vector<float> raw;
  if (Status s = extract_features(g, params_.features, &raw); !s) return s;
  return answer_features(raw, out);
}

Status QueryEngine::answer_recording(const Recording& rec, QueryAnswer* out) const {
  std::vector<float> raw;
  if (Status s = recording_features(rec, params_.features, &raw, params_.stream); !s) return s;
  return answer_features(raw, out);
}

Status QueryEngine::answer_features(const std::vector<float>& raw, QueryAnswer* out) const {
  *out = QueryAnswer();
  out->threshold = threshold_;
  if (set_.examples.empty()) return Status::Ok();  // unknown: nothing to compare with
  if (static_cast<int>(raw.size()) != index_.dim())
    return Status::Error("feature vector has " + std::to_string(raw.size()) +
                         " dimensions, the database " + std::to_string(index_.dim()));
  for (float v : raw)
    if (!std::isfinite(v)) return Status::Error("feature vector contains NaN/inf");
  std::vector<float> q = raw;
  norm_.apply(&q);
  std::vector<KnnHit> hits;
  index_.search(q.data(), params_.k, &hits);
  if (hits.empty()) return Status::Ok();
  // Precedence: at (numerically) equal distance, real designers' recordings first.
  std::stable_sort(hits.begin(), hits.end(), [&](const KnnHit& a, const KnnHit& b) {
    if (std::fabs(a.distance - b.distance) > 1e-6f * std::max(1.f, a.distance))
      return a.distance < b.distance;
    return !set_.examples[static_cast<std::size_t>(a.index)].synthetic &&
           set_.examples[static_cast<std::size_t>(b.index)].synthetic;
  });
  const double T = threshold_;
  const double soft = params_.weight_softening * (T > 0 ? T : 1.0);
  double wsum = 0;
  for (const KnnHit& h : hits) {
    const Example& e = set_.examples[static_cast<std::size_t>(h.index)];
    QueryNeighbour nb;
    nb.recording_id = e.recording_id;
    nb.clip_id = e.clip_id;
    nb.label = e.label;
    nb.synthetic = e.synthetic;
    nb.distance = h.distance;
    double d = h.distance + soft;
    nb.weight = e.priority / (d * d);
    wsum += nb.weight;
    out->neighbours.push_back(std::move(nb));
  }
  std::map<std::string, double> share;
  for (QueryNeighbour& nb : out->neighbours) {
    nb.weight /= wsum;
    share[nb.label] += nb.weight;
  }
  std::string best = out->neighbours[0].label;
  double best_share = share[best];
  for (const auto& [label, w] : share)
    if (w > best_share + 1e-12) best = label, best_share = w;
  const double d1 = out->neighbours[0].distance;
  out->nearest_distance = d1;
  out->guess = best;
  out->confidence = T > 0 ? best_share * std::max(0.0, 1.0 - d1 / T) : (d1 == 0 ? best_share : 0);
  bool accepted = d1 <= T && out->confidence >= params_.min_confidence;
  if (!accepted) {
    out->status = AnswerStatus::Unknown;
    return Status::Ok();
  }
  std::vector<const sim::CrowdMotion*> motions;
  std::vector<double> weights;
  for (const QueryNeighbour& nb : out->neighbours) {
    const sim::CrowdMotion* m = set_.motion_of(nb.clip_id);
    if (!m) return Status::Error("no crowd motion for clip id " + std::to_string(nb.clip_id));
    motions.push_back(m);
    weights.push_back(nb.weight);
  }
  if (Status s = sim::interpolate_motions(motions, weights, &out->motion); !s) return s;
  out->motion.label = best;
  out->status = AnswerStatus::Accepted;
  out->label = best;
  return Status::Ok();
}

}  // namespace control
