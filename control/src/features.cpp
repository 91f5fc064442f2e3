// features.cpp - gesture features after Lu & Li's Gesture Coder (CHI 2012), for crowd commands.
//
// [SECTION] geometry: convex hull, minimum-area box
// [SECTION] sampling tracks, the finger set's step
// [SECTION] extract_features
// [SECTION] layout, normaliser
//
// The gesture (finger tracks in the crowd's local frame: 1 unit = the crowd's spread) is
// looked at on a fine grid of S = steps * substeps + 1 normalised times. Between two grid
// times, only the fingers present at both contribute, and the increments are accumulated:
//   translation  += mean displacement of those fingers                     (2 per step)
//   rotation     += spread-weighted mean angle change about their centroid  (1 per step)
//   scaling      += log(mean distance to centroid now / before)             (1 per step)
//   orbit        += signed area swept by their centroid about the crowd centre (1 per step)
// So a finger lifting or landing changes no increment by itself: nothing jumps. The
// accumulated values are read at `steps` normalised times (the first is always 0 and kept so
// the layout is simple). Shape, per step:
//   path box     min-area box of the finger set's path so far (the accumulated translation):
//                major, minor extent, and the major axis as (cos 2a, sin 2a) * elongation
//                (an axis has no sign; round boxes have no reliable axis: it fades to 0)
//                                                                              (4 per step)
//   finger box   the same for the finger positions (extents in units of the larger of L and
//                the hand's own extent at the start); a finger not down yet / lifted already is
//                carried along with the set's translation from its first / last position (so
//                landing and lifting do not make it jump)                              (4 per step)
// Global:
//   start        centroid of the first finger positions (x, y) and its distance from the
//                crowd centre                                                       (3)
//   fingers      log of the mean and the maximum number of fingers down, log of tracks (3)
//   hand         the accumulated translation (crowd units), scaling and rotation, weight 0:
//                never searched; it tells placement how much each example's hand did (4)
// Lengths are then divided by the gesture's own size L (the largest distance the finger set
// travels from its start, or the largest mean finger distance from the set's centroid,
// whichever is larger; areas by L^2; the start offset from the crowd centre is squashed to
// tanh(|s| / L)): the search sees the gesture's kind and shape, never its length, zoom, screen
// or start offset. How far and where is read from the gesture itself (placement.h).
#include "control/features.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "param_check.h"

namespace control {

// [SECTION] geometry: convex hull, minimum-area box

std::vector<Vec2> convex_hull(std::vector<Vec2> pts) {
  pts.erase(std::remove_if(pts.begin(), pts.end(), [](Vec2 p) { return !is_finite(p); }),
            pts.end());
  std::sort(pts.begin(), pts.end(),
            [](Vec2 a, Vec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  const size_t n = pts.size();
  if (n <= 2) return pts;
  std::vector<Vec2> h(2 * n);
  size_t k = 0;
  for (size_t i = 0; i < n; ++i) {  // lower hull (Andrew's monotone chain)
    while (k >= 2 && cross(h[k - 1] - h[k - 2], pts[i] - h[k - 2]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (size_t i = n - 1, t = k + 1; i-- > 0;) {  // upper hull
    while (k >= t && cross(h[k - 1] - h[k - 2], pts[i] - h[k - 2]) <= 0) --k;
    h[k++] = pts[i];
  }
  h.resize(k - 1);
  return h;
}

static OrientedBox box_of_hull(const std::vector<Vec2>& h) {
  OrientedBox b;
  if (h.empty()) return b;
  if (h.size() == 1) {
    b.center = h[0];
    return b;
  }
  if (h.size() == 2) {
    const Vec2 d = h[1] - h[0];
    const double L = length(d);
    b.center = (h[0] + h[1]) * 0.5;
    b.axis = L > 0 ? d / L : Vec2(1, 0);
    b.major = L;
    return b;
  }
  // Rotating calipers: the minimum-area box has a side collinear with a hull edge. The hull
  // of a gesture has few vertices, so the O(h^2) scan over edges is cheaper than the
  // bookkeeping of the O(h) version up to a few hundred vertices.
  double best = HUGE_VAL;
  const size_t n = h.size();
  for (size_t i = 0; i < n; ++i) {
    Vec2 e = h[(i + 1) % n] - h[i];
    const double L = length(e);
    if (!(L > 0)) continue;
    e = e / L;
    const Vec2 nrm(-e.y, e.x);
    double lo_u = HUGE_VAL, hi_u = -HUGE_VAL, lo_v = HUGE_VAL, hi_v = -HUGE_VAL;
    for (const Vec2& p : h) {
      const double u = dot(p - h[i], e), v = dot(p - h[i], nrm);
      lo_u = std::min(lo_u, u);
      hi_u = std::max(hi_u, u);
      lo_v = std::min(lo_v, v);
      hi_v = std::max(hi_v, v);
    }
    const double area = (hi_u - lo_u) * (hi_v - lo_v);
    if (area < best) {
      best = area;
      const double du = hi_u - lo_u, dv = hi_v - lo_v;
      b.center = h[i] + e * ((lo_u + hi_u) / 2) + nrm * ((lo_v + hi_v) / 2);
      if (du >= dv) {
        b.axis = e;
        b.major = du;
        b.minor = dv;
      } else {
        b.axis = nrm;
        b.major = dv;
        b.minor = du;
      }
    }
  }
  return b;
}

OrientedBox min_area_box(const std::vector<Vec2>& pts) {
  return box_of_hull(convex_hull(pts));
}

// [SECTION] sampling tracks, the finger set's step

std::vector<const FingerTrack*> valid_tracks(const Gesture& g, double* duration) {
  std::vector<const FingerTrack*> tracks;
  *duration = 0;
  for (const FingerTrack& tr : g.tracks) {
    if (tr.t.empty() || tr.t.size() != tr.p.size()) continue;
    bool ok = true;
    for (size_t i = 0; i < tr.t.size() && ok; ++i)
      ok = std::isfinite(tr.t[i]) && is_finite(tr.p[i]) && (i == 0 || tr.t[i] >= tr.t[i - 1]);
    if (!ok) continue;
    tracks.push_back(&tr);
    *duration = std::max(*duration, tr.t.back());
  }
  return tracks;
}

FingerSetStep finger_set_step(const std::vector<Vec2>& prev, const std::vector<char>& prev_ok,
                              const std::vector<Vec2>& cur, const std::vector<char>& cur_ok,
                              double turn_min_radius) {
  FingerSetStep s;
  const size_t n = std::min({prev.size(), prev_ok.size(), cur.size(), cur_ok.size()});
  for (size_t k = 0; k < n; ++k)
    if (prev_ok[k] && cur_ok[k]) {
      s.c0 += prev[k];
      s.c1 += cur[k];
      ++s.fingers;
    }
  if (s.fingers == 0) return s;
  s.c0 = s.c0 / s.fingers;
  s.c1 = s.c1 / s.fingers;
  for (size_t k = 0; k < n; ++k)
    if (prev_ok[k] && cur_ok[k]) {
      const Vec2 a = prev[k] - s.c0, b = cur[k] - s.c1;
      const double la = length(a), lb = length(b);
      s.r0_sum += la;
      s.r1_sum += lb;
      if (la > turn_min_radius && lb > turn_min_radius) {
        const double w = la + lb;
        s.turn_sum += w * std::atan2(cross(a, b), dot(a, b));
        s.turn_weight += w;
      }
    }
  return s;
}

bool sample_track(const FingerTrack& tr, double t, Vec2* p) {
  if (tr.t.empty() || t < tr.t.front() || t > tr.t.back()) return false;
  auto it = std::upper_bound(tr.t.begin(), tr.t.end(), t);
  const size_t i = static_cast<size_t>(it - tr.t.begin());  // first index with t_i > t
  if (i == 0) {
    *p = tr.p.front();
    return true;
  }
  if (i >= tr.t.size()) {
    *p = tr.p.back();
    return true;
  }
  const double t0 = tr.t[i - 1], t1 = tr.t[i];
  const double a = t1 > t0 ? (t - t0) / (t1 - t0) : 1.0;
  *p = tr.p[i - 1] * (1 - a) + tr.p[i] * a;
  return true;
}

namespace {

void push_box(const OrientedBox& b, std::vector<float>* out, size_t at) {
  const double el = (b.major - b.minor) / (b.major + b.minor + 1e-9);
  const double a = std::atan2(b.axis.y, b.axis.x);
  (*out)[at + 0] = static_cast<float>(b.major);
  (*out)[at + 1] = static_cast<float>(b.minor);
  (*out)[at + 2] = static_cast<float>(std::cos(2 * a) * el);
  (*out)[at + 3] = static_cast<float>(std::sin(2 * a) * el);
}

constexpr double kMinRadius = 0.02;  // local units: fingers closer to the centroid carry no angle
constexpr double kMinSize = 1e-4;    // local units: floor of the gesture size (a tap)

}  // namespace

// [SECTION] extract_features

Status validate(const FeatureParams& p) {
  constexpr double kMax = std::numeric_limits<double>::max();
  return detail::ParamCheck("FeatureParams")
      .in("steps", p.steps, 2, 128, "[2, 128]")
      .in("substeps", p.substeps, 1, 16, "[1, 16]")
      .in("w_translation", p.w_translation, 0, kMax, "[>= 0]")
      .in("w_rotation", p.w_rotation, 0, kMax, "[>= 0]")
      .in("w_scaling", p.w_scaling, 0, kMax, "[>= 0]")
      .in("w_orbit", p.w_orbit, 0, kMax, "[>= 0]")
      .in("w_obb", p.w_obb, 0, kMax, "[>= 0]")
      .in("w_start", p.w_start, 0, kMax, "[>= 0]")
      .in("w_fingers", p.w_fingers, 0, kMax, "[>= 0]")
      .status();
}

FeatureLayout feature_layout(const FeatureParams& p) {
  assert(validate(p).ok() && "feature_layout: FeatureParams out of range (see validate())");
  const int T = p.steps;
  FeatureLayout L;
  int at = 0;
  auto add = [&](const char* name, int n, double w) {
    L.groups.push_back({name, at, at + n, w});
    at += n;
  };
  add("translation", 2 * T, p.w_translation);
  add("rotation", T, p.w_rotation);
  add("scaling", T, p.w_scaling);
  add("orbit", T, p.w_orbit);
  add("obb", 8 * T, p.w_obb);
  add("start", 3, p.w_start);
  add("fingers", 3, p.w_fingers);
  add("hand", 4, 0.0);  // never searched: the hand's amounts, for placement gains
  L.dim = at;
  return L;
}

Status extract_features(const Gesture& g, const FeatureParams& params, std::vector<float>* out) {
  if (Status s = validate(params); !s) return s;
  const int T = params.steps;
  const int sub = params.substeps;
  double D = 0;
  const std::vector<const FingerTrack*> tracks = valid_tracks(g, &D);
  if (tracks.empty()) return Status::Error("gesture has no valid touch sample");
  const FeatureLayout L = feature_layout(params);
  out->assign(static_cast<size_t>(L.dim), 0.0f);
  const size_t n = tracks.size();
  const int S = (T - 1) * sub + 1;  // fine grid points

  std::vector<Vec2> prev(n), cur(n);
  std::vector<char> prev_ok(n, 0), cur_ok(n, 0);
  std::vector<Vec2> transG(S);  // accumulated translation at each fine grid time
  Vec2 trans;
  double rot = 0, scl = 0, orbit = 0;
  double size = 0;  // the gesture's own size: largest travel or finger radius (local units)
  double count_sum = 0;
  int count_max = 0;

  const size_t o_tr = L.groups[0].begin, o_rot = L.groups[1].begin, o_scl = L.groups[2].begin,
               o_orb = L.groups[3].begin, o_obb = L.groups[4].begin, o_start = L.groups[5].begin,
               o_fing = L.groups[6].begin;
  // Grid times at equal steps of the gesture's *activity* (the mean distance the fingers have
  // moved, accumulated), not of clock time: a hold before a drag, a flick's quick start and
  // long tail, or a slow finish read like any other drag of that shape. A gesture that does
  // not move (a tap) keeps clock time.
  std::vector<double> gt(static_cast<size_t>(S), 0.0);
  {
    const int M = 8 * (S - 1) + 1;
    std::vector<double> act(static_cast<size_t>(M), 0.0);
    std::vector<Vec2> a0(n), a1(n);
    std::vector<char> ok0(n, 0), ok1(n, 0);
    for (int m = 0; m < M; ++m) {
      const double t = M > 1 ? D * m / (M - 1) : 0.0;
      double sum = 0;
      int cnt = 0;
      for (size_t k = 0; k < n; ++k) {
        ok1[k] = sample_track(*tracks[k], t, &a1[k]);
        if (m > 0 && ok0[k] && ok1[k]) {
          sum += length(a1[k] - a0[k]);
          ++cnt;
        }
      }
      act[static_cast<size_t>(m)] =
          (m > 0 ? act[static_cast<size_t>(m - 1)] : 0.0) + (cnt > 0 ? sum / cnt : 0.0);
      std::swap(a0, a1);
      std::swap(ok0, ok1);
    }
    const double total = act.back();
    size_t m = 0;
    for (int j = 0; j < S; ++j) {
      if (S == 1 || !(total > 1e-9)) {
        gt[static_cast<size_t>(j)] = S > 1 ? D * j / (S - 1) : 0.0;
        continue;
      }
      const double target = total * j / (S - 1);
      while (m + 1 < act.size() && act[m + 1] < target) ++m;
      if (j == 0) {
        gt[0] = 0;
      } else if (j == S - 1) {
        gt[static_cast<size_t>(j)] = D;
      } else {
        const size_t m1 = std::min(m + 1, act.size() - 1);
        const double seg = act[m1] - act[m];
        const double f = seg > 0 ? std::clamp((target - act[m]) / seg, 0.0, 1.0) : 0.0;
        gt[static_cast<size_t>(j)] = D * (static_cast<double>(m) + f) / (M - 1);
      }
    }
  }
  auto grid_t = [&](int j) { return gt[static_cast<size_t>(j)]; };

  // Pass 1: increments over fingers present at both grid times, accumulated.
  for (int j = 0; j < S; ++j) {
    const double t = grid_t(j);
    int present = 0;
    for (size_t k = 0; k < n; ++k) {
      cur_ok[k] = sample_track(*tracks[k], t, &cur[k]);
      present += cur_ok[k];
    }
    if (j > 0) {
      const FingerSetStep st = finger_set_step(prev, prev_ok, cur, cur_ok, kMinRadius);
      if (const int m = st.fingers; m > 0) {
        trans += st.c1 - st.c0;
        if (st.turn_weight > 0) rot += st.turn_sum / st.turn_weight;
        size = std::max(size, st.r1_sum / m);
        if (m >= 2 && st.r0_sum / m > kMinRadius && st.r1_sum / m > kMinRadius)
          scl += std::log(st.r1_sum / st.r0_sum);
        orbit += 0.5 * cross(st.c0, st.c1);
      }
    }
    transG[j] = trans;
    size = std::max(size, length(trans));
    count_sum += present;
    count_max = std::max(count_max, present);
    if (j % sub == 0) {
      const int i = j / sub;  // output step
      (*out)[o_tr + 2 * i] = static_cast<float>(trans.x);
      (*out)[o_tr + 2 * i + 1] = static_cast<float>(trans.y);
      (*out)[o_rot + i] = static_cast<float>(rot);
      (*out)[o_scl + i] = static_cast<float>(scl);
      (*out)[o_orb + i] = static_cast<float>(orbit);
    }
    std::swap(prev, cur);
    std::swap(prev_ok, cur_ok);
  }

  // Pass 2: shapes. The path box is the box of the accumulated translation so far (the
  // finger set's path, immune to fingers landing/lifting). In the finger box a finger that
  // has not landed yet / has lifted is carried along with the set's translation from its
  // first / last position, so the set's shape does not jump either.
  auto trans_at = [&](double t) {
    if (S == 1 || !(D > 0)) return transG[0];
    const auto it = std::upper_bound(gt.begin(), gt.end(), t);
    const int j = std::clamp(static_cast<int>(it - gt.begin()) - 1, 0, S - 2);
    const double span = gt[static_cast<size_t>(j) + 1] - gt[static_cast<size_t>(j)];
    const double a = span > 0 ? std::clamp((t - gt[static_cast<size_t>(j)]) / span, 0.0, 1.0) : 1.0;
    return transG[j] * (1 - a) + transG[j + 1] * a;
  };
  std::vector<Vec2> path_hull, path_new, fingers(n);
  std::vector<Vec2> front_shift(n), back_shift(n);
  for (size_t k = 0; k < n; ++k) {
    front_shift[k] = trans_at(tracks[k]->t.front());
    back_shift[k] = trans_at(tracks[k]->t.back());
  }
  for (int i = 0; i < T; ++i) {
    const int j = i * sub;
    const double t = grid_t(j);
    path_new = path_hull;
    for (int q = std::max(0, j - sub + 1); q <= j; ++q) path_new.push_back(transG[q]);
    path_hull = convex_hull(path_new);
    push_box(box_of_hull(path_hull), out, o_obb + 8 * i);
    for (size_t k = 0; k < n; ++k) {
      const FingerTrack& tr = *tracks[k];
      if (t < tr.t.front())
        fingers[k] = tr.p.front() - (front_shift[k] - transG[j]);
      else if (t > tr.t.back())
        fingers[k] = tr.p.back() + (transG[j] - back_shift[k]);
      else
        sample_track(tr, t, &fingers[k]);
    }
    push_box(min_area_box(fingers), out, o_obb + 8 * i + 4);
  }

  // Start: the fingers that land in the first 10% of the gesture (at least the first one).
  Vec2 s;
  int ns = 0;
  const double t_first =
      tracks.empty() ? 0 : (*std::min_element(tracks.begin(), tracks.end(), [](auto a, auto b) {
                             return a->t.front() < b->t.front();
                           }))->t.front();
  for (const FingerTrack* tr : tracks)
    if (tr->t.front() <= t_first + 0.1 * D + 1e-9) {
      s += tr->p.front();
      ++ns;
    }
  s = s / std::max(ns, 1);
  // Placement invariance: lengths are read in units of the gesture's own size, so a drag is a
  // drag at any length, zoom and screen size, wherever it starts (the placement - where it
  // ends, how far, how much - is read from the gesture itself: placement.h).
  const double inv_L = 1.0 / std::max(size, kMinSize);
  const double F0 = (*out)[o_obb + 4] + (*out)[o_obb + 5];  // finger box at the start
  const double inv_F = 1.0 / std::max({F0, size, kMinSize});
  for (int i = 0; i < T; ++i) {
    (*out)[o_tr + 2 * i] *= static_cast<float>(inv_L);
    (*out)[o_tr + 2 * i + 1] *= static_cast<float>(inv_L);
    (*out)[o_orb + i] *= static_cast<float>(inv_L * inv_L);
    // The path box in units of the gesture's size; the finger box in units of the larger of
    // that and the finger set's own extent at the start, so a big hand on a short drag does
    // not read as a formation, and fingers that start together and part stay bounded.
    (*out)[o_obb + 8 * i + 0] *= static_cast<float>(inv_L);
    (*out)[o_obb + 8 * i + 1] *= static_cast<float>(inv_L);
    (*out)[o_obb + 8 * i + 4] *= static_cast<float>(inv_F);
    (*out)[o_obb + 8 * i + 5] *= static_cast<float>(inv_F);
  }
  const double sr = length(s) * inv_L;
  const double squash = sr > 0 ? std::tanh(sr) / sr : 1.0;  // start offset, bounded by 1
  (*out)[o_start + 0] = static_cast<float>(s.x * inv_L * squash);
  (*out)[o_start + 1] = static_cast<float>(s.y * inv_L * squash);
  (*out)[o_start + 2] = static_cast<float>(std::tanh(sr));
  (*out)[o_fing + 0] = static_cast<float>(std::log(std::max(count_sum / S, 1.0)));
  (*out)[o_fing + 1] = static_cast<float>(std::log(std::max(count_max, 1)));
  (*out)[o_fing + 2] = static_cast<float>(std::log(static_cast<double>(n)));
  // The hand's amounts (crowd-local units, not / L): travel, log spread ratio, turn.
  (*out)[L.groups[7].begin + 0] = static_cast<float>(trans.x);
  (*out)[L.groups[7].begin + 1] = static_cast<float>(trans.y);
  (*out)[L.groups[7].begin + 2] = static_cast<float>(scl);
  (*out)[L.groups[7].begin + 3] = static_cast<float>(rot);
  for (float& v : *out)
    if (!std::isfinite(v)) v = 0;  // cannot happen with finite input; never let NaN out
  return Status::Ok();
}

// [SECTION] layout, normaliser

void FeatureNormalizer::fit(const std::vector<std::vector<float>>& rows,
                            const FeatureParams& params) {
  const FeatureLayout L = feature_layout(params);
  const size_t d = static_cast<size_t>(L.dim);
  mean.assign(d, 0.0f);
  inv_std.assign(d, 1.0f);
  weight.assign(d, 1.0f);
  for (const auto& g : L.groups)
    for (int i = g.begin; i < g.end; ++i) weight[i] = static_cast<float>(g.weight);
  std::vector<double> m(d, 0.0);
  size_t cnt = 0;
  for (const auto& r : rows) {
    if (r.size() != d) continue;
    for (size_t i = 0; i < d; ++i) m[i] += r[i];
    ++cnt;
  }
  if (cnt == 0) return;
  for (size_t i = 0; i < d; ++i) m[i] /= cnt;
  for (const auto& g : L.groups) {
    double var = 0;
    for (const auto& r : rows) {
      if (r.size() != d) continue;
      for (int i = g.begin; i < g.end; ++i) var += (r[i] - m[i]) * (r[i] - m[i]);
    }
    var /= static_cast<double>(cnt) * (g.end - g.begin);
    const double sd = std::sqrt(var);
    // Pooled group std; the group's vector is then scaled so the group as a whole has unit
    // RMS per entry. A constant group carries no information: it is switched off.
    const float inv = sd > 1e-9 ? static_cast<float>(1.0 / sd) : 0.0f;
    for (int i = g.begin; i < g.end; ++i) inv_std[i] = inv;
  }
  for (size_t i = 0; i < d; ++i) mean[i] = static_cast<float>(m[i]);
}

void FeatureNormalizer::apply(std::vector<float>* v) const {
  assert(v->size() == mean.size() &&
         "FeatureNormalizer::apply: fit() with the same FeatureParams first");
  const size_t d = std::min(v->size(), mean.size());
  for (size_t i = 0; i < d; ++i) (*v)[i] = ((*v)[i] - mean[i]) * inv_std[i] * weight[i];
}

std::string FeatureNormalizer::to_json() const {
  nlohmann::json j = {{"type", "feature_normalizer"},
                      {"feature_version", kFeatureVersion},
                      {"mean", mean},
                      {"inv_std", inv_std},
                      {"weight", weight}};
  return j.dump();
}

Status FeatureNormalizer::from_json(const std::string& text) {
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    return Status::Error("feature normaliser: not a JSON object");
  auto arr = [&](const char* key, std::vector<float>* out) -> Status {
    auto it = j.find(key);
    if (it == j.end() || !it->is_array())
      return Status::Error(std::string("feature normaliser: missing array \"") + key + "\"");
    std::vector<float> v;
    v.reserve(it->size());
    for (const auto& x : *it) {
      if (!x.is_number())
        return Status::Error(std::string("feature normaliser: \"") + key + "\" holds a non-number");
      const double d = x.get<double>();
      if (!std::isfinite(d))
        return Status::Error(std::string("feature normaliser: \"") + key +
                             "\" holds a non-finite value");
      v.push_back(static_cast<float>(d));
    }
    *out = std::move(v);
    return Status::Ok();
  };
  if (j.contains("feature_version") && (!j["feature_version"].is_number_integer() ||
                                        j["feature_version"].get<int>() != kFeatureVersion))
    return Status::Error("feature normaliser was made for another feature version (expected " +
                         std::to_string(kFeatureVersion) + "); rebuild features");
  std::vector<float> m, s, w;
  if (Status st = arr("mean", &m); !st) return st;
  if (Status st = arr("inv_std", &s); !st) return st;
  if (Status st = arr("weight", &w); !st) return st;
  if (m.size() != s.size() || m.size() != w.size())
    return Status::Error("feature normaliser: mean, inv_std and weight differ in length");
  mean = std::move(m);
  inv_std = std::move(s);
  weight = std::move(w);
  return Status::Ok();
}

}  // namespace control
