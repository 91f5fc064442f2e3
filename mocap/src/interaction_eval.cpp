// interaction_eval.cpp - retrieval evaluation (see interaction_eval.h).
#include "mocap/interaction_eval.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <numeric>

#include "parallel_each.h"

namespace mocap::interaction {
namespace {
Vec3 pair_centre(const Pose& a, const Pose& b) {
  Vec3 c = Vec3::Zero();
  for (const Vec3& p : a) c += p;
  for (const Vec3& p : b) c += p;
  return c / std::max<size_t>(a.size() + b.size(), 1);
}
}  // namespace

std::vector<Eigen::VectorXd> baseline_joint_positions(const PairMotion& m) {
  std::vector<Eigen::VectorXd> out(m.frames());
  for (int f = 0; f < m.frames(); ++f) {
    const Vec3 c = pair_centre(m.a[f], m.b[f]);
    Eigen::VectorXd v(3 * (m.a[f].size() + m.b[f].size()));
    int k = 0;
    for (const Vec3& p : m.a[f]) v.segment<3>(k) = p - c, k += 3;
    for (const Vec3& p : m.b[f]) v.segment<3>(k) = p - c, k += 3;
    out[f] = v;
  }
  return out;
}

std::vector<Eigen::VectorXd> baseline_relative_distances(const PairMotion& m) {
  std::vector<Eigen::VectorXd> out(m.frames());
  for (int f = 0; f < m.frames(); ++f) {
    Eigen::VectorXd v(m.a[f].size() * m.b[f].size());
    int k = 0;
    for (const Vec3& p : m.a[f])
      for (const Vec3& q : m.b[f]) v[k++] = (p - q).norm();
    out[f] = v;
  }
  return out;
}

double feature_dtw(const std::vector<Eigen::VectorXd>& x, const std::vector<Eigen::VectorXd>& y,
                   const DtwOptions& o) {
  return dtw(
      static_cast<int>(x.size()), static_cast<int>(y.size()),
      [&](int i, int j) { return (x[i] - y[j]).norm(); }, o);
}

RetrievalScores score_retrieval(const std::vector<std::vector<double>>& dist,
                                const std::vector<std::string>& query_labels,
                                const std::vector<std::string>& db_labels,
                                const std::vector<int>& self) {
  RetrievalScores s;
  int nq = 0;
  for (size_t q = 0; q < dist.size(); ++q) {
    std::vector<int> order;
    for (int j = 0; j < static_cast<int>(db_labels.size()); ++j)
      if (j != self[q]) order.push_back(j);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return dist[q][a] < dist[q][b]; });
    int relevant_total = 0;
    for (int j : order) relevant_total += db_labels[j] == query_labels[q];
    if (order.empty()) continue;
    ++nq;
    int hits = 0;
    double ap = 0;
    for (size_t r = 0; r < order.size(); ++r) {
      const bool rel = db_labels[order[r]] == query_labels[q];
      if (rel) {
        ++hits;
        ap += static_cast<double>(hits) / (r + 1);
      }
      if (r == 0) s.precision_at_1 += rel ? 1 : 0;
      if (r == 4 || (r + 1 == order.size() && r < 4))
        s.precision_at_5 += static_cast<double>(hits) / 5.0;
    }
    s.map += relevant_total > 0 ? ap / relevant_total : 0;
  }
  if (nq > 0) {
    s.precision_at_1 /= nq;
    s.precision_at_5 /= nq;
    s.map /= nq;
  }
  return s;
}

Clip segment_clip(const ButepageSegment& s, const ClipOptions& o, int threads) {
  return make_clip(s.motion, s.id, s.ann.class_name, s.ann.leader, o, threads);
}

sim::Status evaluate_retrieval(const std::vector<ButepageSegment>& db,
                               const std::vector<ButepageSegment>* queries, const EvalOptions& o,
                               EvalReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  *report = EvalReport{};
  if (db.size() < 2 && !queries) return sim::Status::Error("need at least 2 annotated segments");
  const bool loo = queries == nullptr;
  const std::vector<ButepageSegment>& qs = loo ? db : *queries;
  if (qs.empty()) return sim::Status::Error("no query segments");
  const int nd = static_cast<int>(db.size()), nq = static_cast<int>(qs.size());
  for (const auto& s : db) {
    sim::Status st = validate(s.motion);
    if (!st) return st;
  }
  for (const auto& s : qs) {
    sim::Status st = validate(s.motion);
    if (!st) return st;
  }
  sim::ThreadPool pool(detail::pool_threads(o.threads));
  using detail::parallel_each;
  std::vector<Clip> dclips(nd), qclips;
  parallel_each(pool, nd, [&](int i) { dclips[i] = segment_clip(db[i], o.clip); });
  if (!loo) {
    qclips.resize(nq);
    parallel_each(pool, nq, [&](int i) { qclips[i] = segment_clip(qs[i], o.clip); });
  }
  const std::vector<Clip>& qc = loo ? dclips : qclips;
  std::vector<PreparedClip> dprep(nd), qprep;
  parallel_each(pool, nd, [&](int i) { dprep[i] = prepare_clip(dclips[i], o.distance.frame); });
  if (!loo) {
    qprep.resize(nq);
    parallel_each(pool, nq, [&](int i) { qprep[i] = prepare_clip(qc[i], o.distance.frame); });
  }
  const std::vector<PreparedClip>& qp = loo ? dprep : qprep;

  for (const auto& s : db)
    report->db_ids.push_back(s.id), report->db_labels.push_back(s.ann.class_name);
  for (const auto& s : qs)
    report->query_ids.push_back(s.id), report->query_labels.push_back(s.ann.class_name);
  std::vector<int> self(nq, -1);
  if (loo) std::iota(self.begin(), self.end(), 0);

  // Pairs to compute; in leave-one-out the matrix is symmetric (the distance is symmetric up
  // to the DTW band's rounding), so compute the upper triangle once.
  std::vector<std::pair<int, int>> pairs;
  for (int q = 0; q < nq; ++q)
    for (int d = loo ? q + 1 : 0; d < nd; ++d) pairs.push_back({q, d});
  auto run = [&](const char* name, const std::function<double(int, int)>& f) {
    std::vector<std::vector<double>> D(nq, std::vector<double>(nd, 0.0));
    std::atomic<int> done{0};
    std::mutex io;
    const int total = static_cast<int>(pairs.size());
    parallel_each(pool, total, [&](int k) {
      const auto [q, d] = pairs[k];
      const double v = f(q, d);
      D[q][d] = v;
      if (loo) D[d][q] = v;
      const int c = ++done;
      if (o.progress && (c % std::max(1, total / 10) == 0 || c == total)) {
        std::lock_guard<std::mutex> lock(io);
        std::fprintf(stderr, "[interaction eval] %s: %d/%d clip pairs\n", name, c, total);
      }
    });
    return D;
  };
  report->distances = run("interaction-mesh EMD", [&](int q, int d) {
    return clip_distance(qc[q], qp[q], dclips[d], dprep[d], o.distance);
  });
  report->ours = score_retrieval(report->distances, report->query_labels, report->db_labels, self);
  report->ours.name = "interaction_mesh_emd";
  if (o.baselines) {
    using FeatFn = std::vector<Eigen::VectorXd> (*)(const PairMotion&);
    const std::pair<const char*, FeatFn> bl[2] = {
        {"joint_positions", &baseline_joint_positions},
        {"relative_distances", &baseline_relative_distances}};
    for (const auto& [name, fn] : bl) {
      std::vector<std::vector<Eigen::VectorXd>> fd(nd), fq;
      for (int i = 0; i < nd; ++i) fd[i] = fn(dclips[i].motion);
      if (!loo) {
        fq.resize(nq);
        for (int i = 0; i < nq; ++i) fq[i] = fn(qc[i].motion);
      }
      const auto& fqq = loo ? fd : fq;
      auto D = run(name, [&](int q, int d) { return feature_dtw(fqq[q], fd[d], o.distance.dtw); });
      RetrievalScores s = score_retrieval(D, report->query_labels, report->db_labels, self);
      s.name = name;
      report->baselines.push_back(s);
    }
  }
  report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sim::Status::Ok();
}

}  // namespace mocap::interaction
