// interaction_eval.h - leave-one-out / query-set retrieval evaluation of the interaction-mesh
// EMD against two human-centred baselines, on Butepage-layout data (issue 6).
//
// Baselines (both with the same banded DTW, Euclidean frame cost, people as recorded):
//  (a) "joint_positions": both people's joints, each relative to the pair's centre (the mean of
//      all joints of both in that frame), concatenated (48 values for 8 joints);
//  (b) "relative_distances": distances between every joint of A and every joint of B
//      (Yun et al. 2012 style two-person joint-distance features; 64 values).
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "mocap/butepage.h"
#include "mocap/retrieval.h"

namespace mocap::interaction {

/// Per-frame feature vectors of a baseline.
std::vector<Eigen::VectorXd> baseline_joint_positions(const PairMotion& m);
std::vector<Eigen::VectorXd> baseline_relative_distances(const PairMotion& m);
/// Banded DTW over Euclidean distances of feature vectors.
double feature_dtw(const std::vector<Eigen::VectorXd>& x, const std::vector<Eigen::VectorXd>& y,
                   const DtwOptions& o);

struct RetrievalScores {
  std::string name;
  double precision_at_1 = 0, precision_at_5 = 0, map = 0;
};

/// Scores a distance matrix (queries x database): relevant = same label; `self[q]` is the
/// database index to skip for query q (-1 for none; leave-one-out passes q itself).
RetrievalScores score_retrieval(const std::vector<std::vector<double>>& dist,
                                const std::vector<std::string>& query_labels,
                                const std::vector<std::string>& db_labels,
                                const std::vector<int>& self);

struct EvalOptions {
  ClipOptions clip;
  ClipDistanceOptions distance;
  int threads = 2;        ///< worker threads [>= 1]
  bool progress = true;   ///< progress lines on stderr
  bool baselines = true;  ///< also evaluate the two baselines
};

struct EvalReport {
  RetrievalScores ours;
  std::vector<RetrievalScores> baselines;
  std::vector<std::vector<double>> distances;  ///< ours, queries x database
  std::vector<std::string> query_ids, db_ids, query_labels, db_labels;
  double seconds = 0;
};

/// Evaluates retrieval of `queries` against `db` (leave-one-out within db if queries is null).
sim::Status evaluate_retrieval(const std::vector<ButepageSegment>& db,
                               const std::vector<ButepageSegment>* queries, const EvalOptions& o,
                               EvalReport* report);

/// Clip of an annotated segment (class label, leader as annotated).
Clip segment_clip(const ButepageSegment& s, const ClipOptions& o, int threads = 1);

}  // namespace mocap::interaction
