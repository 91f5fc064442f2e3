// query.cpp - gesture -> K nearest examples -> interpolated crowd motion + confidence.
// The rule is documented in query.h and docs/control-database.md.
#include "control/query.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "param_check.h"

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

Status validate(const QueryParams& p) {
  constexpr double kMax = std::numeric_limits<double>::max();
  constexpr double kPositive = std::numeric_limits<double>::min();
  return detail::ParamCheck("QueryParams")
      .in("k", p.k, 1, 64, "[1, 64]")
      .in("percentile", p.percentile, 0.5, 1, "[0.5, 1]")
      .in("threshold_factor", p.threshold_factor, kPositive, kMax, "[> 0]")
      .in("weight_softening", p.weight_softening, kPositive, kMax, "[> 0]")
      .in("min_confidence", p.min_confidence, 0, 1, "[0, 1]")
      .in("calibration_samples", p.calibration_samples, 10, std::numeric_limits<int>::max(),
          "[>= 10]")
      .nested(validate(p.features))
      .nested(validate(p.knn))
      .nested(validate(p.stream))
      .status();
}

Status QueryEngine::build(ExampleSet set, const QueryParams& params) {
  if (Status s = validate(params); !s) return s;
  params_ = params;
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
  calibrate_confidence();
  return Status::Ok();
}

QueryEngine::Vote QueryEngine::vote(const std::vector<KnnHit>& hits,
                                    std::vector<QueryNeighbour>* nbs) const {
  Vote v;
  nbs->clear();
  if (hits.empty()) return v;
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
    nb.example = h.index;
    const double d = h.distance + soft;
    nb.weight = e.priority / (d * d);
    wsum += nb.weight;
    nbs->push_back(std::move(nb));
  }
  std::map<std::string, double> share;
  for (QueryNeighbour& nb : *nbs) {
    nb.weight /= wsum;
    share[nb.label] += nb.weight;
  }
  v.best = (*nbs)[0].label;
  v.best_share = share[v.best];
  for (const auto& [label, w] : share)
    if (w > v.best_share + 1e-12) v.best = label, v.best_share = w;
  double second = -1;
  for (const auto& [label, w] : share)
    if (label != v.best && w > second) v.second = label, second = w;
  v.d1 = (*nbs)[0].distance;
  v.score = T > 0 ? v.best_share * std::max(0.0, 1.0 - v.d1 / T) : (v.d1 == 0 ? v.best_share : 0);
  return v;
}

void QueryEngine::calibrate_confidence() {
  calib_ = ConfidenceCalibration();
  const int n = static_cast<int>(set_.examples.size());
  if (n < 20 || !(threshold_ > 0)) return;
  std::int64_t first = set_.examples[0].designer_id;
  bool several = false;
  for (const Example& e : set_.examples) several |= e.designer_id != first;
  if (!several) return;  // one designer: nothing is held out; confidence = score
  const int dim = index_.dim();
  const int samples = std::min(n, 600);
  const int want = params_.k;
  std::vector<std::pair<double, int>> rows;  // (score, right)
  std::vector<KnnHit> hits, kept;
  std::vector<QueryNeighbour> nbs;
  for (int s = 0; s < samples; ++s) {
    const int i = static_cast<int>(static_cast<std::int64_t>(s) * n / samples);
    const Example& ex = set_.examples[static_cast<std::size_t>(i)];
    // Enough neighbours to keep K from other designers (a designer has a few per clip).
    index_.search(normalised_.data() + static_cast<std::size_t>(i) * dim,
                  std::min(n, 4 * want + 32), &hits, i);
    kept.clear();
    for (const KnnHit& h : hits)
      if (set_.examples[static_cast<std::size_t>(h.index)].designer_id != ex.designer_id &&
          static_cast<int>(kept.size()) < want)
        kept.push_back(h);
    if (kept.empty()) continue;
    const Vote v = vote(kept, &nbs);
    if (v.d1 > threshold_) continue;  // rejected: confidence is shown for accepted answers
    rows.emplace_back(v.score, v.best == ex.label ? 1 : 0);
  }
  if (rows.size() < 20) return;
  std::sort(rows.begin(), rows.end());
  const int nb = std::clamp(static_cast<int>(rows.size()) / 40, 2, 10);
  for (int b = 0; b < nb; ++b) {
    const size_t lo = rows.size() * b / nb, hi = rows.size() * (b + 1) / nb;
    ConfidenceCalibration::Bin bin;
    bin.score_lo = rows[lo].first;
    bin.score_hi = rows[hi - 1].first;
    for (size_t k = lo; k < hi; ++k) bin.right += rows[k].second;
    bin.count = static_cast<int>(hi - lo);
    bin.right /= bin.count;
    calib_.bins.push_back(bin);
  }
  // Pool adjacent violators: the map never falls as the score rises.
  std::vector<double> val, wt;
  std::vector<int> len;
  for (const auto& b : calib_.bins) {
    val.push_back(b.right);
    wt.push_back(b.count);
    len.push_back(1);
    while (val.size() > 1 && val[val.size() - 2] > val.back()) {
      const double w = wt[wt.size() - 2] + wt.back();
      const double v2 = (val[val.size() - 2] * wt[wt.size() - 2] + val.back() * wt.back()) / w;
      const int l = len[len.size() - 2] + len.back();
      val.pop_back(), wt.pop_back(), len.pop_back();
      val.back() = v2, wt.back() = w, len.back() = l;
    }
  }
  size_t at = 0;
  for (size_t k = 0; k < val.size(); ++k)
    for (int j = 0; j < len[k]; ++j) calib_.bins[at++].confidence = val[k];
  calib_.samples = static_cast<int>(rows.size());
}

double ConfidenceCalibration::map(double score) const {
  if (bins.empty()) return std::clamp(score, 0.0, 1.0);
  // Piecewise linear between bin centres (in score), flat beyond the ends.
  auto centre = [&](size_t k) { return 0.5 * (bins[k].score_lo + bins[k].score_hi); };
  if (score <= centre(0)) return bins.front().confidence;
  for (size_t k = 0; k + 1 < bins.size(); ++k) {
    const double a = centre(k), b = centre(k + 1);
    if (score <= b) {
      const double f = b > a ? (score - a) / (b - a) : 1.0;
      return bins[k].confidence + (bins[k + 1].confidence - bins[k].confidence) * f;
    }
  }
  return bins.back().confidence;
}

const char* confidence_words(double c) {
  return c >= 0.8 ? "sure" : c >= 0.5 ? "likely" : "not sure";
}

Status QueryEngine::answer(const Gesture& g, QueryAnswer* out) const {
  GesturePlacement pl;
  if (Status s = measure_placement(g, params_.placement, &pl); !s) return s;
  if (pl.tap) {
    *out = QueryAnswer();
    out->threshold = threshold_;
    out->reason = "tap";
    out->placement = std::move(pl);
    return Status::Ok();
  }
  std::vector<float> raw;
  if (Status s = extract_features(g, params_.features, &raw); !s) return s;
  if (Status s = answer_features(raw, out); !s) return s;
  const bool stroke = params_.placement.route_fallback && single_stroke(g);
  if (out->status == AnswerStatus::Unknown && out->reason == "far" && stroke &&
      (length(pl.start) <= params_.placement.crowd_radius || pl.drag_away))
    route_answer(raw, out);
  if (out->status == AnswerStatus::Accepted) {
    place(pl, out);
    // A drag away from the crowd that the examples read as something staying in place (a
    // line, a gap): the hand says where to go, so the crowd walks it.
    if (!out->applied.moved && !out->route && stroke && pl.drag_away) {
      QueryAnswer routed = *out;
      route_answer(raw, &routed);
      if (routed.route) {
        routed.runner_up = out->label;
        *out = std::move(routed);
        place(pl, out);
      }
    }
  }
  out->placement = std::move(pl);
  return Status::Ok();
}

void QueryEngine::place(const GesturePlacement& pl, QueryAnswer* out) const {
  // What the neighbours' motions did per unit of what their hands did.
  const FeatureLayout L = feature_layout(params_.features);
  const std::size_t at = static_cast<std::size_t>(L.groups.back().begin);  // "hand"
  std::vector<Amounts> hands, motions;
  std::vector<double> w;
  for (const QueryNeighbour& nb : out->neighbours) {
    const Example& e = set_.examples[static_cast<std::size_t>(nb.example)];
    const sim::CrowdMotion* m = set_.motion_of(e.clip_id);
    if (!m || e.features.size() < at + 4) continue;
    Amounts h;
    h.travel = Vec2(e.features[at], e.features[at + 1]);
    h.log_scale = e.features[at + 2];
    h.turn = e.features[at + 3];
    hands.push_back(h);
    motions.push_back(motion_amounts(*m));
    w.push_back(nb.weight);
  }
  out->gains = placement_gains(hands, motions, w);
  PlacementParams pp = params_.placement;
  if (out->route) {  // a route goes where it is drawn, whichever way its examples went
    out->gains = unit_gains();
    pp.move_max_angle = 180;
  }
  apply_placement(pl, pp, &out->motion, &out->applied, out->gains);
}

bool QueryEngine::single_stroke(const Gesture& g) {
  // Each finger lands once: no track starts after another has lifted (a symbol drawn in
  // strokes has), and there is at least one.
  double first_up = HUGE_VAL;
  int tracks = 0;
  for (const FingerTrack& tr : g.tracks)
    if (!tr.t.empty()) first_up = std::min(first_up, tr.t.back()), ++tracks;
  for (const FingerTrack& tr : g.tracks)
    if (!tr.t.empty() && tr.t.front() > first_up) return false;
  return tracks > 0;
}

void QueryEngine::route_answer(const std::vector<float>& raw, QueryAnswer* out) const {
  // The nearest examples that go where they are dragged and travel: their motion,
  // interpolated, walks the hand's route (apply_placement, with gain 1).
  const int n = static_cast<int>(set_.examples.size());
  if (n == 0) return;
  std::vector<float> q = raw;
  norm_.apply(&q);
  const FeatureLayout L = feature_layout(params_.features);
  const std::size_t at = static_cast<std::size_t>(L.groups.back().begin);  // "hand"
  // The 64 nearest first; where none of them travels (a drag unlike every travelling
  // example), every example: the route needs a pace and a formation, not a resemblance.
  std::vector<KnnHit> hits, kept;
  for (int reach = std::min(n, 64); kept.empty(); reach = n) {
    hits.clear();
    index_.search(q.data(), reach, &hits);
    for (const KnnHit& h : hits) {
      const Example& e = set_.examples[static_cast<std::size_t>(h.index)];
      const sim::CrowdMotion* m = set_.motion_of(e.clip_id);
      if (!m || e.features.size() < at + 4) continue;
      Amounts hand;
      hand.travel = Vec2(e.features[at], e.features[at + 1]);
      const Amounts mot = motion_amounts(*m);
      const PlacementGains g = placement_gains({hand}, {mot}, {1.0});
      if (m->num_groups() == 1 && length(mot.travel) >= params_.placement.move_min &&
          g.travel >= params_.placement.gain_min && g.travel <= params_.placement.gain_max &&
          std::fabs(mot.log_scale) < std::log(params_.placement.scale_min))
        kept.push_back(h);
      if (static_cast<int>(kept.size()) >= params_.k) break;
    }
    if (reach == n) break;
  }
  if (kept.empty()) return;
  std::vector<QueryNeighbour> nbs;
  const Vote v = vote(kept, &nbs);
  std::vector<const sim::CrowdMotion*> motions;
  std::vector<double> weights;
  for (const QueryNeighbour& nb : nbs) {
    motions.push_back(set_.motion_of(nb.clip_id));
    weights.push_back(nb.weight);
  }
  sim::CrowdMotion m;
  if (!sim::interpolate_motions(motions, weights, &m)) return;
  // Accepted as a route: not recognised as any example, so no confidence to speak of.
  out->status = AnswerStatus::Accepted;
  out->route = true;
  out->label = v.best;
  out->motion = std::move(m);
  out->motion.label = v.best;
  out->confidence = 0;
  out->reason.clear();
}

Status QueryEngine::answer_recording(const Recording& rec, QueryAnswer* out) const {
  Gesture g;
  if (Status s = recording_to_gesture(rec, &g, params_.stream); !s) return s;
  return answer(g, out);
}

Status QueryEngine::answer_features(const std::vector<float>& raw, QueryAnswer* out) const {
  *out = QueryAnswer();
  out->threshold = threshold_;
  out->reason = "empty";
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
  const Vote v = vote(hits, &out->neighbours);
  const std::string& best = v.best;
  const double d1 = v.d1;
  out->nearest_distance = d1;
  out->guess = best;
  out->runner_up = v.second;
  out->score = v.score;
  // Confidence is that of an accepted answer; beyond the threshold there is none.
  out->confidence = d1 <= T ? calib_.map(v.score) : 0.0;
  bool accepted = d1 <= T && out->confidence >= params_.min_confidence;
  if (!accepted) {
    out->status = AnswerStatus::Unknown;
    out->reason = "far";
    return Status::Ok();
  }
  out->reason.clear();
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
