// eval.cpp - leave-one-designer-out evaluation of recognisers (see eval.h).
#include "control/eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>

namespace control {

double motion_scale(const std::vector<EvalExample>& examples) {
  std::vector<std::pair<const sim::CrowdMotion*, std::string>> ms;
  std::set<const sim::CrowdMotion*> seen;
  for (const EvalExample& e : examples)
    if (e.motion && seen.insert(e.motion).second) ms.emplace_back(e.motion, e.label);
  double sum = 0;
  int n = 0;
  for (size_t i = 0; i < ms.size(); ++i)
    for (size_t j = i + 1; j < ms.size(); ++j) {
      if (ms[i].second == ms[j].second) continue;
      const double d = sim::motion_distance(*ms[i].first, *ms[j].first);
      if (std::isfinite(d)) {
        sum += d;
        ++n;
      }
    }
  return n > 0 && sum > 0 ? sum / n : 1.0;
}

Status evaluate(const std::vector<EvalExample>& examples, Recognizer& rec, double scale,
                EvalMetrics* out, const std::function<void(int, int)>& progress) {
  EvalMetrics m;
  m.name = rec.name();
  std::vector<std::string> designers;
  for (const EvalExample& e : examples)
    if (std::find(designers.begin(), designers.end(), e.designer) == designers.end())
      designers.push_back(e.designer);
  if (designers.size() < 2)
    return Status::Error("leave-one-designer-out needs examples of at least 2 designers (have " +
                         std::to_string(designers.size()) + ")");
  if (!(scale > 0)) scale = 1;
  int correct = 0, correct_acc = 0, rejected = 0, accepted = 0, tested = 0;
  double err_sum = 0, time_sum = 0;
  int fold = 0;
  for (const std::string& d : designers) {
    if (progress) progress(fold, static_cast<int>(designers.size()));
    std::vector<const EvalExample*> train, test;
    for (const EvalExample& e : examples) (e.designer == d ? test : train).push_back(&e);
    if (Status s = rec.train(train); !s) return Status::Error("fold " + d + ": " + s.message());
    for (const EvalExample* e : test) {
      EvalAnswer a;
      const auto t0 = std::chrono::steady_clock::now();
      Status s = rec.answer(e->recording, &a);
      const auto t1 = std::chrono::steady_clock::now();
      if (!s) return Status::Error("fold " + d + ": " + s.message());
      time_sum += std::chrono::duration<double, std::milli>(t1 - t0).count();
      ++tested;
      if (a.rejected) {
        ++rejected;
        continue;
      }
      ++accepted;
      if (a.label == e->label) {
        ++correct;
        ++correct_acc;
      }
      if (e->motion && a.motion.steps > 0) {
        const double dist = sim::motion_distance(a.motion, *e->motion);
        err_sum += std::isfinite(dist) ? dist / scale : 1.0;
      } else {
        err_sum += 1.0;  // no motion to compare: count as a typical wrong command
      }
    }
    ++fold;
  }
  if (progress) progress(fold, fold);
  m.folds = fold;
  m.tested = tested;
  m.accuracy = tested ? static_cast<double>(correct) / tested : 0;
  m.accuracy_accepted = accepted ? static_cast<double>(correct_acc) / accepted : 0;
  m.rejection_rate = tested ? static_cast<double>(rejected) / tested : 0;
  m.crowd_error = accepted ? err_sum / accepted : 0;
  m.latency_ms = tested ? time_sum / tested : 0;
  *out = m;
  return Status::Ok();
}

}  // namespace control
