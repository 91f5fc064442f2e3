// query.h - the query answer: gesture -> K nearest examples -> distance-weighted interpolation
// of their crowd motions (sim::interpolate_motions), with a confidence and an "unknown
// gesture" verdict when the gesture is far from every example.
//
// Unknown-gesture rule (see docs/control-database.md): T = threshold_factor (0.875) * the
// `percentile` of the database's own leave-one-out nearest-neighbour distances (normalised
// feature space). A gesture whose nearest example is farther than T is "unknown".
// Score = (weight share of the winning label) * max(0, 1 - d1 / T); the confidence shown is
// the score calibrated on held-out designers (ConfidenceCalibration).
// Precedence: real designers' recordings have priority 1, synthetic ones 0.25 (designer
// priority, database.h); priorities multiply the interpolation weights, and at equal distance
// a real recording is ranked first.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "control/database.h"
#include "control/features.h"
#include "control/knn.h"
#include "control/placement.h"
#include "control/touch.h"
#include "sim/motion.h"

namespace control {

struct QueryParams {
  int k = 5;                 ///< neighbours interpolated [1, 64]
  double percentile = 0.95;  ///< of leave-one-out NN distances [0.5, 1]
  /// T = factor * percentile distance [> 0]. 0.875 = `crowdctl db calibrate` on the default
  /// database (synthetic held-out commands vs synthetic doodles, >= 90% commands accepted).
  double threshold_factor = 0.875;
  double weight_softening = 0.05;  ///< w = priority / (d + s*T)^2, s [> 0]
  double min_confidence = 0.0;     ///< answers below are "unknown" too [0, 1]
  int calibration_samples = 2000;  ///< examples used for leave-one-out calibration [>= 10]
  FeatureParams features;
  KnnIndexParams knn;
  TouchStreamParams stream;   ///< recording -> gesture (grace etc.)
  PlacementParams placement;  ///< where and how much (answer() and answer_recording() only)
};

/// Checks every field, the nested features, knn and stream settings included, against its
/// documented range; the error names the field ("QueryParams.k = 0, expected [1, 64]").
/// QueryEngine::build rejects with it.
Status validate(const QueryParams& p);

enum class AnswerStatus { Accepted, Unknown };
const char* answer_status_name(AnswerStatus s);

struct QueryNeighbour {
  std::int64_t recording_id = 0;
  std::int64_t clip_id = 0;
  std::string label;
  bool synthetic = false;
  double distance = 0;  ///< normalised feature space
  double weight = 0;    ///< interpolation weight (sums to 1 over the neighbours)
  int example = -1;     ///< index in QueryEngine::examples()
};

struct QueryAnswer {
  AnswerStatus status = AnswerStatus::Unknown;
  std::string label;      ///< label with the largest weight share; empty when Unknown
  std::string guess;      ///< that label even when Unknown (empty if no example)
  std::string runner_up;  ///< the second label by weight share ("" if none)
  /// Calibrated: the fraction of answers with this score that named the right kind on
  /// held-out designers (QueryEngine::calibration()) [0, 1].
  double confidence = 0;
  double score = 0;  ///< raw score: share of the winning label * max(0, 1 - d1 / T) [0, 1]
  double nearest_distance = 0;  ///< d1
  double threshold = 0;         ///< T
  std::vector<QueryNeighbour> neighbours;
  /// The interpolated crowd motion (only when Accepted), with the gesture's placement applied
  /// when the answer came from a gesture (answer(), answer_recording()).
  sim::CrowdMotion motion;
  /// Why an Unknown answer is unknown: "tap" (the fingers did not travel: no command),
  /// "far" (nearest example beyond the threshold), "empty" (no example); "" when Accepted.
  std::string reason;
  GesturePlacement placement;  ///< read from the gesture (valid = false for raw features)
  PlacementApplied applied;    ///< what the placement changed in `motion`
  PlacementGains gains;        ///< what the neighbours did per unit of their hands (placement.h)
  /// Accepted as a route: like no example, but one continuous stroke (each finger landing
  /// once) that starts on the crowd - the crowd walks it, with the nearest moves' formation
  /// and pace (PlacementParams::route_fallback). confidence is 0.
  bool route = false;
};

/// Raw features of a recording: touch events -> gesture in the crowd frame -> features.
Status recording_features(const Recording& rec, const FeatureParams& params,
                          std::vector<float>* out,
                          const TouchStreamParams& stream = TouchStreamParams());
/// The same as a database Featurizer.
Featurizer standard_featurizer(const FeatureParams& params = FeatureParams());
/// The crowd-motion fit used for stored motions (sim::fit_crowd_motion, default params).
MotionFitter standard_motion_fitter();

/// Synthetic "non-command" gestures, used only to tune the unknown-gesture rule (never real
/// data): doodles of 1-4 sequential single-finger strokes (random polylines, arcs and loops,
/// zigzags), 1-5 crowd spreads in size, drawn over the crowd at 300-1200 px/s, 60 Hz.
std::vector<Recording> synthetic_doodles(int count, std::uint64_t seed);

/// Acceptance of command gestures and rejection of doodles as a function of the threshold
/// factor (T = factor * percentile of leave-one-out NN distances).
struct CalibrationRow {
  double factor = 0;
  double accept_positive = 0;  ///< fraction of held-out command gestures accepted
  double correct_positive =
      0;  ///< fraction of held-out command gestures accepted with the right label
  double reject_negative = 0;  ///< fraction of doodles rejected
};
struct Calibration {
  std::vector<CalibrationRow> rows;
  /// The factor rejecting the most doodles while accepting >= min_accept of the held-out
  /// command gestures (the smallest such factor; ties go to the smaller one).
  double best_factor = 0;
  double min_accept = 0.9;
  int positives = 0, negatives = 0;
};
/// Reliability of the answers' raw score, measured when the engine is built: each sampled
/// example is answered by the others with its own designer's examples left out (a designer
/// the engine has not seen), and the right-kind rate is tabulated against the raw score.
/// The map from score to confidence is that rate, made monotone (pool-adjacent-violators
/// over equal-count bins).
struct ConfidenceCalibration {
  struct Bin {
    double score_lo = 0, score_hi = 0;  ///< raw-score range of the bin
    double right = 0;                   ///< fraction answered with the right kind
    double confidence = 0;              ///< the monotone map's value for the bin
    int count = 0;
  };
  std::vector<Bin> bins;  ///< by increasing score; empty = uncalibrated (confidence = score)
  int samples = 0;        ///< accepted held-out answers tabulated
  double map(double score) const;
};

/// Words for a player: "sure" (confidence >= 0.8), "likely" (>= 0.5), else "not sure".
const char* confidence_words(double confidence);

class QueryEngine;
/// Evaluates the rule over factors [0.25, 4] in steps of 0.125 on held-out synthetic command
/// gestures (`positives`, with their labels) and synthetic `negatives` (doodles).
Status calibrate_unknown_rule(const QueryEngine& engine, const std::vector<Recording>& positives,
                              const std::vector<std::string>& positive_labels,
                              const std::vector<Recording>& negatives, Calibration* out,
                              double min_accept = 0.9);

class QueryEngine {
 public:
  /// Loads examples (current feature version, motion fit version) and builds the index.
  Status load(const Database& db, const QueryParams& params = QueryParams());
  /// Builds from examples in memory (features must be raw, all of one dimension).
  Status build(ExampleSet set, const QueryParams& params = QueryParams());

  /// The answer to a gesture: its kind from the examples, its placement from itself (a tap
  /// is no command: Unknown, reason "tap").
  Status answer(const Gesture& g, QueryAnswer* out) const;
  Status answer_recording(const Recording& rec, QueryAnswer* out) const;
  /// From a raw feature vector (normalised here): the examples' motion as they hold it, no
  /// placement (nothing but the features is known).
  Status answer_features(const std::vector<float>& raw, QueryAnswer* out) const;

  double threshold() const { return threshold_; }
  /// The calibrated percentile distance itself (threshold = factor * this).
  double base_distance() const { return base_; }
  int size() const { return static_cast<int>(set_.examples.size()); }
  const ExampleSet& examples() const { return set_; }
  const FeatureNormalizer& normalizer() const { return norm_; }
  const KnnIndex& index() const { return index_; }
  const QueryParams& params() const { return params_; }
  /// Leave-one-out nearest-neighbour distances used for the calibration.
  const std::vector<double>& loo_distances() const { return loo_; }
  /// Score -> confidence map measured on held-out designers at build time.
  const ConfidenceCalibration& calibration() const { return calib_; }

 private:
  QueryParams params_;
  ExampleSet set_;
  FeatureNormalizer norm_;
  KnnIndex index_;
  std::vector<float> normalised_;
  std::vector<double> loo_;
  ConfidenceCalibration calib_;
  double threshold_ = 0;
  void calibrate_confidence();
  static bool single_stroke(const Gesture& g);
  void route_answer(const std::vector<float>& raw, QueryAnswer* out) const;
  /// The gesture's placement applied to an accepted answer (gains from its neighbours).
  void place(const GesturePlacement& pl, QueryAnswer* out) const;
  // The K nearest (with exclusions) -> label shares, weights; shared by answers and calibration.
  struct Vote {
    std::string best, second;
    double best_share = 0, d1 = 0, score = 0;
  };
  Vote vote(const std::vector<KnnHit>& hits, std::vector<QueryNeighbour>* nbs) const;
  double base_ = 0;
};

}  // namespace control
