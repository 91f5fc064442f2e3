// retrieval.cpp - clip distances over time and the clip index (see retrieval.h).
#include "mocap/retrieval.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>

#include "parallel_each.h"

namespace mocap::interaction {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// Which assignments of the candidate's people to try: 0 = as recorded, 1 = swapped.
std::vector<int> orders_for(const Clip& q, const Clip& c, PersonOrder order) {
  if (order == PersonOrder::AsRecorded) return {0};
  if (order == PersonOrder::MatchLeader && q.leader >= 0 && c.leader >= 0)
    return {q.leader == c.leader ? 0 : 1};
  return {0, 1};
}

}  // namespace

Clip make_clip(const PairMotion& m, const std::string& id, const std::string& cls, int leader,
               const ClipOptions& o, int threads) {
  Clip c;
  c.id = id;
  c.cls = cls;
  c.leader = leader;
  c.motion = std::abs(m.fps - o.fps) > 1e-9 ? resample(m, o.fps) : m;
  c.meshes = build_meshes(c.motion, o.mesh, threads);
  return c;
}

PreparedClip prepare_clip(const Clip& c, const FrameDistanceOptions& o) {
  PreparedClip p;
  p.sig[0].reserve(c.meshes.size());
  p.sig[1].reserve(c.meshes.size());
  for (const FrameMesh& m : c.meshes) {
    p.sig[0].push_back(make_signature(m, o));
    p.sig[1].push_back(make_signature(swap_mesh(m), o));
  }
  return p;
}

namespace {
// clip_distance that also counts the frame EMDs it solves. With `bounded`, DTW skips cells that
// cannot lie on a path within `abandon_above` (dtw_bounded; no path is returned).
double clip_distance_counted(const Clip& q, const PreparedClip& pq, const Clip& c,
                             const PreparedClip& pc, const ClipDistanceOptions& o, ClipMatch* match,
                             double abandon_above, int64_t* emds, bool bounded = false,
                             int64_t* matrices = nullptr) {
  const int n = static_cast<int>(pq.sig[0].size()), m = static_cast<int>(pc.sig[0].size());
  double best = kInf;
  DtwOptions d = o.dtw;
  int64_t count = 0, cells = 0;
  for (int s : orders_for(q, c, o.order)) {
    d.abandon_above = std::min(abandon_above, best);
    std::vector<std::pair<int, int>> path;
    auto cost = [&](int i, int j) {
      ++count;
      return frame_distance(pq.sig[0][i], pc.sig[s][j], o.frame);
    };
    double v;
    if (bounded) {
      v = dtw_bounded(
          n, m,
          [&](int i, int j, double budget) {
            bool solved = false;
            ++cells;
            const double v =
                frame_distance_bounded(pq.sig[0][i], pc.sig[s][j], o.frame, budget, &solved);
            count += solved;
            return v;
          },
          [&](int i, int j) {
            return frame_distance_lower_bound(pq.sig[0][i], pc.sig[s][j], o.frame);
          },
          d.abandon_above, d);
    } else {
      v = dtw(n, m, cost, d, match ? &path : nullptr);
    }
    if (v < best) {
      best = v;
      if (match) {
        match->distance = v;
        match->swapped = s == 1;
        match->path = std::move(path);
      }
    }
  }
  if (emds) *emds += count;
  if (matrices) *matrices += bounded ? cells : count;
  return best;
}

// Frame EMDs an unpruned clip_distance solves (band cells x person orders).
int64_t unpruned_emds(const Clip& q, const PreparedClip& pq, const Clip& c, const PreparedClip& pc,
                      const ClipDistanceOptions& o) {
  int64_t count = 0;
  const int n = static_cast<int>(pq.sig[0].size()), m = static_cast<int>(pc.sig[0].size());
  for (size_t k = 0; k < orders_for(q, c, o.order).size(); ++k)
    dtw(
        n, m,
        [&](int, int) {
          ++count;
          return 0.0;
        },
        o.dtw);
  return count;
}
}  // namespace

double clip_distance(const Clip& q, const PreparedClip& pq, const Clip& c, const PreparedClip& pc,
                     const ClipDistanceOptions& o, ClipMatch* match, double abandon_above) {
  return clip_distance_counted(q, pq, c, pc, o, match, abandon_above, nullptr);
}

double clip_lower_bound(const Clip& q, const PreparedClip& pq, const Clip& c,
                        const PreparedClip& pc, const ClipDistanceOptions& o) {
  const int n = static_cast<int>(pq.sig[0].size()), m = static_cast<int>(pc.sig[0].size());
  double best = kInf;
  for (int s : orders_for(q, c, o.order)) {
    best =
        std::min(best, dtw(
                           n, m,
                           [&](int i, int j) {
                             return frame_distance_lower_bound(pq.sig[0][i], pc.sig[s][j], o.frame);
                           },
                           o.dtw));
  }
  return best;
}

PartBreakdown explain_clip_distance(const Clip& q, const Clip& c, const ClipDistanceOptions& o,
                                    ClipMatch* match) {
  const PreparedClip pq = prepare_clip(q, o.frame), pc = prepare_clip(c, o.frame);
  ClipMatch mm;
  clip_distance(q, pq, c, pc, o, &mm);
  PartBreakdown total;
  const int s = mm.swapped ? 1 : 0;
  const double norm = static_cast<double>(pq.sig[0].size() + pc.sig[0].size());
  for (size_t k = 0; k < mm.path.size(); ++k) {
    const auto [i, j] = mm.path[k];
    const bool diagonal = k == 0 || (mm.path[k - 1].first != i && mm.path[k - 1].second != j);
    PartBreakdown b;
    frame_distance(pq.sig[0][i], pc.sig[s][j], o.frame, &b);
    b *= (diagonal ? 2.0 : 1.0) / norm;
    total += b;
  }
  if (match) *match = std::move(mm);
  return total;
}

std::vector<SubsequenceMatch> find_in_recording(const Clip& query, const Clip& recording,
                                                const ClipDistanceOptions& o, int k, int threads) {
  const PreparedClip pq = prepare_clip(query, o.frame), pr = prepare_clip(recording, o.frame);
  const int n = static_cast<int>(pq.sig[0].size()), m = static_cast<int>(pr.sig[0].size());
  std::vector<SubsequenceMatch> best;
  double best_cost = kInf;
  sim::ThreadPool pool(detail::pool_threads(threads));
  for (int s : orders_for(query, recording, o.order)) {
    std::vector<double> C(static_cast<size_t>(n) * m);
    detail::parallel_each(pool, n, [&](int i) {
      for (int j = 0; j < m; ++j)
        C[static_cast<size_t>(i) * m + j] = frame_distance(pq.sig[0][i], pr.sig[s][j], o.frame);
    });
    auto r = subsequence_dtw(
        n, m, [&](int i, int j) { return C[static_cast<size_t>(i) * m + j]; }, k);
    if (!r.empty() && r[0].cost < best_cost) {
      best_cost = r[0].cost;
      best = std::move(r);
    }
  }
  return best;
}

void ClipIndex::add(Clip c) {
  std::lock_guard<std::mutex> lock(mutex_);
  clips_.push_back(std::move(c));
  cache_.clear();
}

const std::vector<PreparedClip>& ClipIndex::prepared(const FrameDistanceOptions& o) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& [opt, v] : cache_)
    if (opt == o) return v;
  std::vector<PreparedClip> v(clips_.size());
  sim::ThreadPool pool(2);
  detail::parallel_each(pool, static_cast<int>(clips_.size()),
                        [&](int i) { v[i] = prepare_clip(clips_[i], o); });
  cache_.emplace_back(o, std::move(v));
  return cache_.back().second;
}

std::vector<ClipIndex::Hit> ClipIndex::query(const Clip& q, const Query& opt, Stats* stats) const {
  auto now = [] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  };
  Stats st;
  double t0 = now();
  const std::vector<PreparedClip>& prep = prepared(opt.distance.frame);
  const PreparedClip pq = prepare_clip(q, opt.distance.frame);
  st.prepare_s = now() - t0;
  std::vector<int> cand;
  for (int i = 0; i < static_cast<int>(clips_.size()); ++i) {
    if (i == opt.exclude) continue;
    if (!opt.class_filter.empty() && clips_[i].cls != opt.class_filter) continue;
    cand.push_back(i);
  }
  st.candidates = static_cast<int>(cand.size());
  t0 = now();
  std::vector<double> lb(clips_.size(), 0.0);
  sim::ThreadPool pool(detail::pool_threads(opt.threads));
  if (opt.use_lower_bounds) {
    detail::parallel_each(pool, static_cast<int>(cand.size()), [&](int k) {
      lb[cand[k]] = clip_lower_bound(q, pq, clips_[cand[k]], prep[cand[k]], opt.distance);
    });
    // Ties by index, so the evaluation order (and so the result) does not depend on the sort.
    std::sort(cand.begin(), cand.end(),
              [&](int a, int b) { return lb[a] < lb[b] || (lb[a] == lb[b] && a < b); });
  }
  st.lower_bound_s = now() - t0;
  t0 = now();
  const size_t k = static_cast<size_t>(std::max(opt.k, 1));
  std::mutex hits_mutex;
  std::vector<Hit> hits;  // kept sorted, at most k
  double threshold = kInf;
  std::atomic<int> evaluated{0}, pruned{0};
  std::atomic<int64_t> emds{0}, matrices{0};
  detail::parallel_each(pool, static_cast<int>(cand.size()), [&](int idx) {
    const int i = cand[idx];
    double thr;
    {
      std::lock_guard<std::mutex> lock(hits_mutex);
      thr = threshold;
    }
    if (opt.use_lower_bounds && lb[i] > thr) {
      ++pruned;
      return;
    }
    ClipMatch match;
    int64_t count = 0, cells = 0;
    const double d = clip_distance_counted(q, pq, clips_[i], prep[i], opt.distance, &match,
                                           opt.use_lower_bounds ? thr : kInf, &count,
                                           opt.use_lower_bounds, &cells);
    emds += count;
    matrices += cells;
    ++evaluated;
    if (!(d < kInf)) {
      ++pruned;
      return;
    }
    std::lock_guard<std::mutex> lock(hits_mutex);
    hits.push_back({i, d, match.swapped});
    std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) {
      return a.distance < b.distance || (a.distance == b.distance && a.index < b.index);
    });
    if (hits.size() > k) hits.resize(k);
    if (hits.size() == k) threshold = hits.back().distance;
  });
  st.exact_s = now() - t0;
  st.evaluated = evaluated;
  st.pruned = pruned;
  st.frame_emds = emds;
  st.frame_cost_matrices = matrices;
  if (stats) {
    for (int i : cand)
      st.frame_emds_unpruned += unpruned_emds(q, pq, clips_[i], prep[i], opt.distance);
    *stats = st;
  }
  return hits;
}

}  // namespace mocap::interaction
