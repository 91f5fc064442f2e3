// placement.cpp - see placement.h.
//
// [SECTION] measure_placement
// [SECTION] motion_shape, apply_placement
//
// Measurement follows the features' rule (features.cpp): the gesture is read on a fine grid of
// normalised times and, between two grid times, only the fingers down at both contribute; the
// increments (mean displacement, log ratio of the mean finger distance from the centroid,
// spread-weighted angle change) are accumulated. So a finger landing late or lifting early
// does not move the destination, change the pinch ratio or fake a twist.
#include "control/placement.h"

#include <algorithm>
#include <cmath>

#include "control/features.h"

namespace control {

// [SECTION] measure_placement

Status measure_placement(const Gesture& g, const PlacementParams& params, GesturePlacement* out,
                         int samples) {
  *out = GesturePlacement();
  samples = std::clamp(samples, 2, 1024);
  double D = 0;
  const std::vector<const FingerTrack*> tracks = valid_tracks(g, &D);
  if (tracks.empty()) return Status::Error("gesture has no valid touch sample");
  const size_t n = tracks.size();
  const double mm_per_local = g.px_per_local > 0 && g.px_per_mm > 0
                                  ? g.px_per_local / g.px_per_mm
                                  : 0;  // 0 = screen scale unknown
  // Fingers nearer their centroid than this carry no ratio or angle (local units).
  const double r_min = mm_per_local > 0 ? params.finger_radius_mm / mm_per_local : 0.02;
  const double r_pinch = mm_per_local > 0 ? params.pinch_radius_mm / mm_per_local : 0.005;

  const int sub = 4;
  const int S = (samples - 1) * sub + 1;
  std::vector<Vec2> prev(n), cur(n);
  std::vector<char> prev_ok(n, 0), cur_ok(n, 0);
  Vec2 trans;
  double rot = 0, scl = 0;
  int pairs_scale = 0, pairs_rot = 0;
  out->path.assign(static_cast<size_t>(samples), Vec2());
  for (int j = 0; j < S; ++j) {
    const double t = S > 1 ? D * j / (S - 1) : 0.0;
    for (size_t k = 0; k < n; ++k) cur_ok[k] = sample_track(*tracks[k], t, &cur[k]);
    if (j > 0) {
      const FingerSetStep st = finger_set_step(prev, prev_ok, cur, cur_ok, r_min);
      if (const int m = st.fingers; m > 0) {
        trans += st.c1 - st.c0;
        if (m >= 2 && st.turn_weight > 0) {
          rot += st.turn_sum / st.turn_weight;
          ++pairs_rot;
        }
        if (m >= 2 && st.r0_sum / m > r_pinch && st.r1_sum / m > r_pinch) {
          scl += std::log(st.r1_sum / st.r0_sum);
          ++pairs_scale;
        }
      }
    }
    if (j % sub == 0) out->path[static_cast<size_t>(j / sub)] = trans;
    std::swap(prev, cur);
    std::swap(prev_ok, cur_ok);
  }
  for (size_t i = 1; i < out->path.size(); ++i)
    out->path_length += length(out->path[i] - out->path[i - 1]);

  // Start: the fingers landing in the first 10 % of the gesture (as the features).
  double t_first = HUGE_VAL;
  for (const FingerTrack* tr : tracks) t_first = std::min(t_first, tr->t.front());
  Vec2 s;
  int ns = 0;
  for (const FingerTrack* tr : tracks)
    if (tr->t.front() <= t_first + 0.1 * D + 1e-9) {
      s += tr->p.front();
      ++ns;
    }
  out->start = s / std::max(ns, 1);
  out->end = out->start + trans;

  double travel = 0;  // local units
  for (const FingerTrack* tr : tracks)
    for (const Vec2& p : tr->p) travel = std::max(travel, length(p - tr->p.front()));
  out->travel_mm = mm_per_local > 0 ? travel * mm_per_local : -1;

  out->has_scale = pairs_scale > 0;
  out->scale_ratio = std::exp(std::clamp(scl, -10.0, 10.0));
  out->has_rotation = pairs_rot > 0;
  out->rotation = rot;
  const bool pinch = out->has_scale && (out->scale_ratio > params.tap_scale ||
                                        out->scale_ratio < 1 / params.tap_scale);
  out->tap = out->travel_mm >= 0 && out->travel_mm < params.tap_mm && !pinch;
  const double near_local = g.px_per_local > 0 ? params.near_px / g.px_per_local : 0;
  out->on_crowd = length(out->start) <= params.crowd_radius + near_local;
  {
    const double disp = length(trans);
    const bool rigid =
        !out->has_scale ||
        (out->scale_ratio <= params.tap_scale && out->scale_ratio >= 1 / params.tap_scale &&
         std::fabs(out->rotation) < params.rotate_min_deg * M_PI / 180);
    const double along = disp > 0 ? dot(Vec2() - out->start, trans) / (disp * disp) : 1.0;
    out->drag_away = out->on_crowd && rigid && disp >= params.drag_away_min &&
                     disp >= params.drag_away_straightness * out->path_length &&
                     along <= params.drag_away_max_projection;
  }
  out->valid = true;
  return Status::Ok();
}

// [SECTION] motion_shape, apply_placement

MotionShape motion_shape(const sim::CrowdMotion& m) {
  MotionShape sh;
  const int T = m.steps;
  sh.centroid.assign(static_cast<size_t>(std::max(T, 0)), Vec2());
  sh.spread.assign(static_cast<size_t>(std::max(T, 0)), 1.0);
  sh.turn.assign(static_cast<size_t>(std::max(T, 0)), 0.0);
  if (T < 1 || m.groups.empty()) return sh;
  std::vector<double> ss(static_cast<size_t>(T), 0.0);
  for (int i = 0; i < T; ++i) {
    Vec2 c;
    double w = 0;
    for (const sim::MotionGroup& g : m.groups) {
      c += g.steps[static_cast<size_t>(i)].mean * g.weight;
      w += g.weight;
    }
    c = w > 0 ? c / w : c;
    double v = 0;
    for (const sim::MotionGroup& g : m.groups) {
      const sim::Gaussian2& st = g.steps[static_cast<size_t>(i)];
      v += g.weight * (length_sq(st.mean - c) + st.cov.xx + st.cov.yy);
    }
    double turn = 0;
    for (const sim::MotionGroup& g : m.groups) turn += g.weight * g.turn_at(i);
    sh.turn[static_cast<size_t>(i)] = w > 0 ? turn / w : 0;
    sh.centroid[static_cast<size_t>(i)] = c;
    ss[static_cast<size_t>(i)] = std::sqrt(std::max(w > 0 ? v / w : v, 0.0));
  }
  const double s0 = std::max(ss[0], 1e-9);
  for (int i = 0; i < T; ++i) sh.spread[static_cast<size_t>(i)] = ss[static_cast<size_t>(i)] / s0;
  return sh;
}

namespace {
// Value of a polyline sampled at uniform normalised times, at u in [0, 1].
Vec2 path_at(const std::vector<Vec2>& p, double u) {
  if (p.empty()) return Vec2();
  if (p.size() == 1) return p[0];
  const double f = std::clamp(u, 0.0, 1.0) * static_cast<double>(p.size() - 1);
  const size_t i = std::min(static_cast<size_t>(f), p.size() - 2);
  const double a = f - static_cast<double>(i);
  return p[i] * (1 - a) + p[i + 1] * a;
}
}  // namespace

Amounts motion_amounts(const sim::CrowdMotion& m) {
  Amounts a;
  const MotionShape sh = motion_shape(m);
  if (sh.centroid.empty()) return a;
  a.travel = sh.centroid.back() - sh.centroid.front();
  a.log_scale = std::log(std::max(sh.spread.back(), 1e-9));
  a.turn = sh.turn.back();
  return a;
}

PlacementGains placement_gains(const std::vector<Amounts>& hands,
                               const std::vector<Amounts>& motions,
                               const std::vector<double>& weights) {
  double tn = 0, td = 0, sn = 0, sd = 0, rn = 0, rd = 0;
  const size_t n = std::min({hands.size(), motions.size(), weights.size()});
  for (size_t i = 0; i < n; ++i) {
    const double w = weights[i];
    if (!(w > 0)) continue;
    const Amounts &h = hands[i], &m = motions[i];
    if (length(h.travel) > 0.05 && is_finite(m.travel)) {
      tn += w * dot(m.travel, h.travel);
      td += w * length_sq(h.travel);
    }
    if (std::fabs(h.log_scale) > 0.05 && std::isfinite(m.log_scale)) {
      sn += w * m.log_scale * h.log_scale;
      sd += w * h.log_scale * h.log_scale;
    }
    if (std::fabs(h.turn) > 0.1 && std::isfinite(m.turn)) {
      rn += w * m.turn * h.turn;
      rd += w * h.turn * h.turn;
    }
  }
  PlacementGains g;
  g.travel = td > 0 ? std::clamp(tn / td, 0.0, 10.0) : 0.0;
  g.scale = sd > 0 ? std::clamp(sn / sd, 0.0, 10.0) : 0.0;
  g.turn = rd > 0 ? std::clamp(rn / rd, 0.0, 10.0) : 0.0;
  return g;
}

void apply_placement(const GesturePlacement& p, const PlacementParams& params, sim::CrowdMotion* m,
                     PlacementApplied* info, const PlacementGains& gains) {
  auto agrees = [&](double gain) {  // the examples do what their hands do
    return std::isfinite(gain) && gain >= params.gain_min && gain <= params.gain_max;
  };
  *info = PlacementApplied();
  if (!params.apply || !p.valid || !m || m->steps < 1 || m->groups.empty()) return;
  const int T = m->steps;
  const MotionShape sh = motion_shape(*m);
  const Vec2 c0 = sh.centroid.front();
  const Vec2 dm = sh.centroid.back() - c0;
  double len_m = 0;
  for (int i = 1; i < T; ++i)
    len_m += length(sh.centroid[static_cast<size_t>(i)] - sh.centroid[static_cast<size_t>(i - 1)]);

  // Translation: the drag decides where the crowd goes when the answer travels the same way.
  const Vec2 dg = p.path.empty() ? Vec2() : p.path.back();
  const double cos_max = std::cos(std::clamp(params.move_max_angle, 0.0, 180.0) * M_PI / 180);
  const bool travels = length(dm) >= params.move_min && length(dg) > 0 &&
                       dot(dm, dg) >= cos_max * length(dm) * length(dg) && agrees(gains.travel);
  std::vector<Vec2> centroid = sh.centroid;
  if (travels) {
    // From the crowd's centroid along the drag's route; a drag that starts on the crowd ends
    // at the lift point, one that starts elsewhere moves the crowd by its displacement. The
    // route is the hand's, the pace the answer's: the centroid is as far along the drag's
    // route (by length) as the answer's own centroid is along its own at each step.
    const Vec2 offset = p.on_crowd ? p.start - c0 : Vec2();
    std::vector<double> cum_g(p.path.size(), 0.0);
    for (size_t i = 1; i < p.path.size(); ++i)
      cum_g[i] = cum_g[i - 1] + length(p.path[i] - p.path[i - 1]);
    auto along_drag = [&](double f) {  // point at fraction f of the drag's length
      const double target = f * cum_g.back();
      if (!(cum_g.back() > 0)) return path_at(p.path, f);
      const size_t j =
          static_cast<size_t>(std::lower_bound(cum_g.begin(), cum_g.end(), target) - cum_g.begin());
      if (j == 0) return p.path.front();
      if (j >= cum_g.size()) return p.path.back();
      const double seg = cum_g[j] - cum_g[j - 1];
      const double a = seg > 0 ? (target - cum_g[j - 1]) / seg : 1.0;
      return p.path[j - 1] * (1 - a) + p.path[j] * a;
    };
    double len_new = 0, cum_m = 0;
    Vec2 last = c0;
    for (int i = 0; i < T; ++i) {
      if (i > 0)
        cum_m +=
            length(sh.centroid[static_cast<size_t>(i)] - sh.centroid[static_cast<size_t>(i - 1)]);
      const double f = len_m > 1e-9 ? cum_m / len_m : (T > 1 ? double(i) / (T - 1) : 1.0);
      const Vec2 q = c0 + along_drag(f) + offset * f;
      centroid[static_cast<size_t>(i)] = q;
      len_new += length(q - last);
      last = q;
    }
    info->moved = true;
    info->destination = centroid.back();
    if (len_m > 1e-6) {
      info->duration_ratio = std::clamp(len_new / len_m, 0.25, 20.0);
      m->duration *= info->duration_ratio;
    }
  }

  // Scale: the pinch decides how much when the answer scales the crowd the same way, and
  // evenly: one group whose formation grows or shrinks alike in every direction. A line, a
  // column or a split also widen the crowd, but the fingers that draw them part by far more
  // than the crowd's spread changes: they keep the examples' amount.
  std::vector<double> k(static_cast<size_t>(T), 1.0);
  const double lm = std::log(std::max(sh.spread.back(), 1e-9));
  const double lg = std::log(std::max(p.scale_ratio, 1e-9));
  bool even = m->groups.size() == 1;
  if (even) {
    const sim::Mat2& a = m->groups[0].steps.front().cov;
    const sim::Mat2& b = m->groups[0].steps.back().cov;
    // Eigenvalues of A^-1 B (the squared stretch of the formation along its principal axes).
    const double det_a = a.det(), tr = (a.yy * b.xx - 2 * a.xy * b.xy + a.xx * b.yy) / det_a;
    const double det = b.det() / det_a, disc = std::sqrt(std::max(tr * tr / 4 - det, 0.0));
    const double l1 = tr / 2 + disc, l2 = tr / 2 - disc;
    even = det_a > 0 && l2 > 0 && std::sqrt(l1 / l2) <= params.scale_max_anisotropy;
  }
  if (even && p.has_scale && std::fabs(lm) >= std::log(std::max(params.scale_min, 1.0)) &&
      lm * lg > 0 && agrees(gains.scale)) {
    const double r = std::clamp(p.scale_ratio, params.scale_lo, params.scale_hi);
    for (int i = 0; i < T; ++i) {
      const double si = std::max(sh.spread[static_cast<size_t>(i)], 1e-9);
      const double f = std::clamp(std::log(si) / lm, -1.0, 2.0);  // progress of the change
      k[static_cast<size_t>(i)] = std::exp(std::log(r) * f) / si;
    }
    info->scaled = true;
    info->scale_ratio = r;
  }

  // Turn: the twist decides how far when the answer turns the formation the same way.
  const double tm = sh.turn.back();
  const double t_min = std::clamp(params.rotate_min_deg, 0.0, 180.0) * M_PI / 180;
  double turn_gain = 1;
  if (p.has_rotation && std::fabs(p.rotation) >= t_min && std::fabs(tm) >= t_min &&
      tm * p.rotation > 0 && agrees(gains.turn)) {
    turn_gain = p.rotation / tm;
    info->turned = true;
    info->turn = p.rotation;
  }

  if (!info->moved && !info->scaled && !info->turned) return;
  for (sim::MotionGroup& g : m->groups) {
    for (int i = 0; i < T; ++i) {
      sim::Gaussian2& st = g.steps[static_cast<size_t>(i)];
      const double ki = k[static_cast<size_t>(i)];
      Vec2 off = (st.mean - sh.centroid[static_cast<size_t>(i)]) * ki;
      if (info->turned) {  // the groups' places about the centroid turn with the formation
        const double extra = (turn_gain - 1) * sh.turn[static_cast<size_t>(i)];
        const double c = std::cos(extra), sn = std::sin(extra);
        off = Vec2(c * off.x - sn * off.y, sn * off.x + c * off.y);
        const sim::Mat2 cv = st.cov;  // R C R^T: the formation's shape turns as well
        st.cov.xx = c * c * cv.xx - 2 * c * sn * cv.xy + sn * sn * cv.yy;
        st.cov.xy = c * sn * (cv.xx - cv.yy) + (c * c - sn * sn) * cv.xy;
        st.cov.yy = sn * sn * cv.xx + 2 * c * sn * cv.xy + c * c * cv.yy;
      }
      st.mean = centroid[static_cast<size_t>(i)] + off;
      st.cov.xx *= ki * ki;
      st.cov.xy *= ki * ki;
      st.cov.yy *= ki * ki;
    }
    if (info->turned)
      for (double& a : g.turn) a *= turn_gain;
  }
  char buf[160];
  if (info->turned)
    std::snprintf(buf, sizeof buf, "turn %.0f degrees", info->turn * 180 / M_PI);
  else if (info->moved && info->scaled)
    std::snprintf(buf, sizeof buf, "to (%.2f, %.2f) spreads, x%.2f", info->destination.x,
                  info->destination.y, info->scale_ratio);
  else if (info->moved)
    std::snprintf(buf, sizeof buf, "to (%.2f, %.2f) spreads", info->destination.x,
                  info->destination.y);
  else
    std::snprintf(buf, sizeof buf, "spread x%.2f", info->scale_ratio);
  info->note = buf;
}

}  // namespace control
