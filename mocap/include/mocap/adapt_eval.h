// adapt_eval.h - evaluation of interaction adaptation on Butepage-layout data: every annotated
// segment, one person rescaled by each of a list of scales, metrics against the baseline
// (adapt.h: adapt_metrics) and the semantic check (the adapted segment, queried against the
// unadapted segments without its own original, retrieves its class at rank 1).
#pragma once
#include <string>
#include <vector>

#include "mocap/adapt.h"
#include "mocap/butepage.h"
#include "mocap/retrieval.h"

namespace mocap::interaction {

struct AdaptEvalOptions {
  std::vector<double> scales = {0.7, 0.85, 1.2};  ///< each (0, 5]
  bool scale_person_b = false;                    ///< rescale person B instead of person A
  AdaptOptions adapt;  ///< solver options (its a/b targets are set per row)
  ClipOptions clip;    ///< retrieval clips (key-frame rate, mesh)
  ClipDistanceOptions distance;
  int threads = 2;              ///< worker threads [>= 1]
  double contact_goal = 0.15;   ///< adapted contact error must stay below this ...
  double baseline_off = 0.30;   ///< ... on critical pairs where the baseline's exceeds this
  double bone_goal_mm = 1.0;    ///< bone-length error goal, mm
  double precision_goal = 0.9;  ///< precision@1 goal of the adapted set
};

struct AdaptEvalRow {
  std::string id, cls;
  double scale = 1;
  int frames = 0;
  AdaptMetrics metrics;
  int non_converged = 0;
  double seconds = 0;                       ///< solve time
  std::string retrieved_id, retrieved_cls;  ///< rank-1 hit among the unadapted segments
  bool contact_goal_applies = false;  ///< some critical pair has baseline error > baseline_off
  bool contact_goal_met = true;       ///< every such pair has adapted error < contact_goal
};

struct AdaptEvalReport {
  std::vector<AdaptEvalRow> rows;
  double precision_at_1 = 0;
  double max_bone_error_mm = 0;
  int contact_rows = 0, contact_rows_met = 0;  ///< rows where the contact goal applies / is met
  int non_converged_frames = 0, frames = 0;
  double solve_seconds = 0, seconds = 0;
  bool goals_met() const;
  const AdaptEvalOptions* options = nullptr;
};

sim::Status evaluate_adaptation(const std::vector<ButepageSegment>& db, const AdaptEvalOptions& o,
                                AdaptEvalReport* report);

}  // namespace mocap::interaction
