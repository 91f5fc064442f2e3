// adapt_eval.cpp - evaluation of interaction adaptation (see adapt_eval.h).
#include "mocap/adapt_eval.h"

#include <chrono>

#include "mocap/interaction_eval.h"

namespace mocap::interaction {

bool AdaptEvalReport::goals_met() const {
  if (!options) return false;
  return precision_at_1 >= options->precision_goal && max_bone_error_mm <= options->bone_goal_mm &&
         contact_rows_met == contact_rows && !rows.empty();
}

sim::Status evaluate_adaptation(const std::vector<ButepageSegment>& db, const AdaptEvalOptions& o,
                                AdaptEvalReport* report) {
  *report = AdaptEvalReport{};
  report->options = &o;
  if (db.empty()) return sim::Status::Error("adaptation evaluation: no segments");
  if (o.scales.empty()) return sim::Status::Error("adaptation evaluation: no scales");
  const auto t0 = std::chrono::steady_clock::now();
  ClipIndex index;
  for (const auto& s : db) index.add(segment_clip(s, o.clip, o.threads));
  int hits = 0;
  for (double scale : o.scales) {
    for (size_t i = 0; i < db.size(); ++i) {
      const ButepageSegment& seg = db[i];
      AdaptOptions ao = o.adapt;
      ao.a = ao.b = BodyTarget{};
      (o.scale_person_b ? ao.b : ao.a).scale = scale;
      AdaptResult r;
      sim::Status s = adapt_interaction(seg.motion, ao, &r);
      if (!s)
        return sim::Status::Error(seg.id + " at scale " + std::to_string(scale) + ": " +
                                  s.message());
      AdaptEvalRow row;
      row.id = seg.id;
      row.cls = seg.ann.class_name;
      row.scale = scale;
      row.frames = seg.motion.frames();
      row.metrics = adapt_metrics(seg.motion, r, ao);
      row.non_converged = static_cast<int>(r.non_converged.size());
      row.seconds = r.seconds;
      for (const auto& c : row.metrics.contacts)
        if (c.baseline_error > o.baseline_off) {
          row.contact_goal_applies = true;
          if (!(c.adapted_error < o.contact_goal)) row.contact_goal_met = false;
        }
      // Semantic check against the unadapted segments, its own original left out.
      Clip q = make_clip(r.motion, seg.id + "@" + std::to_string(scale), seg.ann.class_name,
                         seg.ann.leader, o.clip, o.threads);
      ClipIndex::Query qo;
      qo.k = 1;
      qo.distance = o.distance;
      qo.threads = o.threads;
      qo.exclude = static_cast<int>(i);
      const auto found = index.query(q, qo);
      if (!found.empty()) {
        row.retrieved_id = db[found[0].index].id;
        row.retrieved_cls = db[found[0].index].ann.class_name;
      }
      hits += row.retrieved_cls == row.cls;
      report->max_bone_error_mm = std::max(report->max_bone_error_mm, row.metrics.bone_error_mm[1]);
      report->contact_rows += row.contact_goal_applies;
      report->contact_rows_met += row.contact_goal_applies && row.contact_goal_met;
      report->non_converged_frames += row.non_converged;
      report->frames += row.frames;
      report->solve_seconds += row.seconds;
      report->rows.push_back(std::move(row));
    }
  }
  report->precision_at_1 = static_cast<double>(hits) / report->rows.size();
  report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sim::Status::Ok();
}

}  // namespace mocap::interaction
