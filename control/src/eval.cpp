// eval.cpp - leave-one-designer-out evaluation of recognisers (see eval.h).
#include "control/eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <set>

#include "control/query.h"

namespace control {

double eval_motion_distance(const sim::CrowdMotion& a, const sim::CrowdMotion& b) {
  // sim's exact optimal-transport distance (tests/sim/test_motion.cpp checks it against LEMON's
  // network simplex on random, tie-heavy problems).
  if (a.groups.empty() || b.groups.empty())
    return a.groups.empty() && b.groups.empty() ? 0.0 : HUGE_VAL;
  const double d = sim::motion_distance(a, b);
  return std::isfinite(d) ? d : HUGE_VAL;
}

namespace {
// Ours as shipped: the product's QueryEngine over the fold's training examples.
class QueryRecognizer : public Recognizer {
 public:
  QueryRecognizer(const QueryParams& qp, std::string name) : qp_(qp), name_(std::move(name)) {}
  std::string name() const override { return name_; }
  Status train(const std::vector<const EvalExample*>& train) override {
    ExampleSet set;
    set.feature_version = kFeatureVersion;
    std::map<const sim::CrowdMotion*, std::int64_t> ids;
    std::map<std::string, std::int64_t> designer_ids;
    std::int64_t rid = 0;
    for (const EvalExample* e : train) {
      if (!e->motion) continue;
      Example x;
      if (!recording_features(e->recording, qp_.features, &x.features, qp_.stream)) continue;
      x.recording_id = ++rid;
      auto [it, fresh] = ids.emplace(
          e->motion, e->clip_id > 0 ? e->clip_id : static_cast<std::int64_t>(ids.size() + 1));
      x.clip_id = it->second;
      if (fresh) set.motions.emplace_back(x.clip_id, *e->motion);
      x.designer_id =
          designer_ids.emplace(e->designer, static_cast<std::int64_t>(designer_ids.size() + 1))
              .first->second;
      x.label = e->label;
      x.synthetic = e->synthetic;
      x.priority = e->synthetic ? kSyntheticDesignerPriority : kRealDesignerPriority;
      set.examples.push_back(std::move(x));
    }
    if (set.examples.empty()) return Status::Error(name_ + ": no usable training example");
    std::sort(set.motions.begin(), set.motions.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    for (size_t i = 1; i < set.motions.size(); ++i)
      if (set.motions[i].first == set.motions[i - 1].first)
        return Status::Error(name_ + ": two different motions share clip id " +
                             std::to_string(set.motions[i].first));
    return engine_.build(std::move(set), qp_);
  }
  Status answer(const Recording& query, EvalAnswer* out) const override {
    *out = EvalAnswer();
    QueryAnswer a;
    Status s = engine_.answer_recording(query, &a);
    if (!s) {  // a recording with no usable sample is an unknown gesture, not a failure
      out->rejected = true;
      return Status::Ok();
    }
    out->rejected = a.status != AnswerStatus::Accepted;
    out->label = a.label;
    out->motion = std::move(a.motion);
    return Status::Ok();
  }

 private:
  QueryParams qp_;
  std::string name_;
  QueryEngine engine_;
};
}  // namespace

std::unique_ptr<Recognizer> make_query_recognizer(const QueryParams& qp, const std::string& name) {
  return std::make_unique<QueryRecognizer>(qp, name);
}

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
      const double d = eval_motion_distance(*ms[i].first, *ms[j].first);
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
      ++m.confusion[e->label][a.rejected ? std::string("unknown") : a.label];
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
        const double dist = eval_motion_distance(a.motion, *e->motion);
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
  *out = std::move(m);
  return Status::Ok();
}

}  // namespace control
