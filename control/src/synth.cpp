// synth.cpp - synthetic-designer models: the touch gesture a designer would draw for a clip.
//
// [SECTION] random numbers (portable, deterministic)
// [SECTION] styles
// [SECTION] reading the clip: frame, centroid path, groups
// [SECTION] intended gesture
// [SECTION] contact plans: what each finger does
// [SECTION] touch sampling
//
// Method. intended_gesture() measures the clip in its start frame (local units, 1 = the
// crowd's spread): centroid path, accumulated rotation about the centroid, spread ratio,
// the principal axis of the final formation and, for splits/merges, the groups' centroids
// (k-means on end/start positions). The clip's motion type picks the kind of gesture (its
// label is the fallback when the type is missing). A "contact plan" turns the intention into
// finger paths for the style's hand(s): multi-finger styles move their fingers like the
// crowd moves (drag along the centroid path, spread, pinch, twist, part along the split
// axis); one finger draws a symbol-like stroke where the intention is geometric (cut across
// a split, radial strokes for spread/pinch, an arc for a rotation, a circle, a chevron).
// Then the style's hand draws it: per-gesture size and direction jitter, low-frequency
// wobble, overshoot, minimum-jerk timing at the style's speed, fingers landing and lifting a
// few tens of ms apart, per-sample pixel noise, 30-240 Hz sampling with jitter and repeated
// timestamps, positions clamped to the screen.
#include "control/synth.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <functional>

namespace control {

// [SECTION] random numbers (portable, deterministic)

namespace {

std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

std::uint64_t fnv1a(const std::string& s, std::uint64_t h = 1469598103934665603ull) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

struct Rng {
  std::uint64_t s;
  explicit Rng(std::uint64_t seed) : s(seed) {}
  double uniform() { return (splitmix(s) >> 11) * (1.0 / 9007199254740992.0); }  // [0, 1)
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  double normal() {  // Box-Muller
    const double u1 = std::max(uniform(), 1e-300), u2 = uniform();
    return std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
  }
  int below(int n) { return static_cast<int>(uniform() * n) % std::max(n, 1); }
};

Vec2 rot(Vec2 v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v.x - s * v.y, s * v.x + c * v.y};
}

Vec2 unit(Vec2 v, Vec2 fallback = {1, 0}) {
  const double L = length(v);
  return L > 1e-9 ? v / L : fallback;
}

double min_jerk(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10 - 15 * u + 6 * u * u);
}

}  // namespace

// [SECTION] styles

namespace {
/// The style with its per-gesture size and direction jitter, sample period jitter and
/// repeated-timestamp probability set.
DesignerStyle jittered(DesignerStyle s, double size, double angle, double timing, double repeat) {
  s.size_jitter = size;
  s.angle_jitter = angle;
  s.timing_jitter = timing;
  s.repeat_prob = repeat;
  return s;
}
/// The style on a screen of w x h device pixels at `dpi`.
DesignerStyle on_screen(DesignerStyle s, double w, double h, double dpi) {
  s.screen_w = w;
  s.screen_h = h;
  s.screen_dpi = dpi;
  return s;
}
}  // namespace

const std::vector<DesignerStyle>& designer_styles() {
  // Each style keeps DesignerStyle's defaults but where it says.
  static const std::vector<DesignerStyle> styles = {
      {.name = "one_finger", .fingers = 1},
      {.name = "two_fingers", .fingers = 2},
      {.name = "whole_hand", .fingers = 5},  // 4 or 5 per gesture
      {.name = "two_hands", .fingers = 3, .hands = 2},
      {.name = "fast", .fingers = 2, .speed = 2.2, .overshoot = 0.05, .sample_hz = 120},
      {.name = "slow", .fingers = 1, .speed = 0.45, .noise_px = 0.8, .wobble = 0.03},
      jittered({.name = "precise", .fingers = 2, .noise_px = 0.2}, 0.02, 0.02, 0.05, 0.0),
      jittered({.name = "sloppy", .fingers = 3, .noise_px = 3.0, .wobble = 0.12, .overshoot = 0.15},
               0.15, 0.15, 0.3, 0.2),
      {.name = "left_handed", .fingers = 3, .mirrored = true},
      on_screen({.name = "phone", .fingers = 2, .sample_hz = 120}, 1080, 1920, 420),
      on_screen({.name = "tablet_hidpi", .fingers = 4, .sample_hz = 60}, 2048, 1536, 264),
  };
  return styles;
}

const DesignerStyle* find_designer_style(const std::string& name) {
  for (const DesignerStyle& s : designer_styles())
    if (s.name == name) return &s;
  return nullptr;
}

// [SECTION] reading the clip: frame, centroid path, groups

namespace {

bool track_at(const sim::Track& tr, double t, Vec2* p) {
  if (tr.t.empty() || tr.t.size() != tr.p.size() || t < tr.t.front() || t > tr.t.back())
    return false;
  auto it = std::upper_bound(tr.t.begin(), tr.t.end(), t);
  const size_t i = static_cast<size_t>(it - tr.t.begin());
  if (i == 0)
    *p = tr.p.front();
  else if (i >= tr.t.size())
    *p = tr.p.back();
  else {
    const double t0 = tr.t[i - 1], t1 = tr.t[i];
    const double a = t1 > t0 ? (t - t0) / (t1 - t0) : 1;
    *p = tr.p[i - 1] * (1 - a) + tr.p[i] * a;
  }
  return is_finite(*p);
}

// Positions at time t of tracks present at both t_a and t_b (so start/end sets match).
struct Snap {
  std::vector<Vec2> a, b;
};
Snap snap(const sim::CrowdClip& clip, double ta, double tb) {
  Snap s;
  for (const sim::Track& tr : clip.tracks) {
    Vec2 pa, pb;
    if (track_at(tr, ta, &pa) && track_at(tr, tb, &pb)) {
      s.a.push_back(pa);
      s.b.push_back(pb);
    }
  }
  return s;
}

Vec2 mean_of(const std::vector<Vec2>& v) {
  Vec2 m;
  for (Vec2 p : v) m += p;
  return v.empty() ? m : m / static_cast<double>(v.size());
}

double rms_of(const std::vector<Vec2>& v, Vec2 c) {
  double s = 0;
  for (Vec2 p : v) s += length_sq(p - c);
  return v.empty() ? 0 : std::sqrt(s / v.size());
}

// The crowd frame at the clip's start: same definition as sim::start_frame (centroid, RMS
// distance from it, floored).
sim::CrowdFrame clip_start_frame(const sim::CrowdClip& clip) {
  std::vector<Vec2> pts;
  double t0 = HUGE_VAL;
  for (const sim::Track& tr : clip.tracks)
    if (!tr.t.empty()) t0 = std::min(t0, tr.t.front());
  if (!std::isfinite(t0)) t0 = 0;
  for (const sim::Track& tr : clip.tracks) {
    Vec2 p;
    if (track_at(tr, t0, &p)) pts.push_back(p);
  }
  sim::CrowdFrame f;
  f.centroid = mean_of(pts);
  f.spread = std::max(rms_of(pts, f.centroid), 0.1);
  return f;
}

// Principal axis (unit) of a point set and the extent (max - min) along it.
Vec2 principal_axis(const std::vector<Vec2>& pts, double* extent) {
  const Vec2 c = mean_of(pts);
  double xx = 0, xy = 0, yy = 0;
  for (Vec2 p : pts) {
    const Vec2 d = p - c;
    xx += d.x * d.x;
    xy += d.x * d.y;
    yy += d.y * d.y;
  }
  const double a = 0.5 * std::atan2(2 * xy, xx - yy);
  const Vec2 ax(std::cos(a), std::sin(a));
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (Vec2 p : pts) {
    lo = std::min(lo, dot(p - c, ax));
    hi = std::max(hi, dot(p - c, ax));
  }
  if (extent) *extent = pts.empty() ? 0 : hi - lo;
  return ax;
}

// Deterministic k-means (farthest-point init); returns centroids ordered by angle, and
// (if `labels`) each point's index into them.
std::vector<Vec2> kmeans(const std::vector<Vec2>& pts, int k, std::vector<int>* labels = nullptr) {
  std::vector<Vec2> c;
  if (pts.empty()) return c;
  c.push_back(pts[0]);
  while (static_cast<int>(c.size()) < k) {
    double best = -1;
    Vec2 far = pts[0];
    for (Vec2 p : pts) {
      double d = HUGE_VAL;
      for (Vec2 q : c) d = std::min(d, length_sq(p - q));
      if (d > best) {
        best = d;
        far = p;
      }
    }
    c.push_back(far);
  }
  std::vector<int> lab(pts.size(), 0);
  for (int it = 0; it < 30; ++it) {
    for (size_t i = 0; i < pts.size(); ++i) {
      double bd = HUGE_VAL;
      for (int j = 0; j < k; ++j)
        if (double d = length_sq(pts[i] - c[j]); d < bd) {
          bd = d;
          lab[i] = j;
        }
    }
    std::vector<Vec2> s(k);
    std::vector<int> n(k, 0);
    for (size_t i = 0; i < pts.size(); ++i) {
      s[lab[i]] += pts[i];
      ++n[lab[i]];
    }
    for (int j = 0; j < k; ++j)
      if (n[j]) c[j] = s[j] / n[j];
  }
  const Vec2 m = mean_of(pts);
  std::vector<int> order(k);
  for (int j = 0; j < k; ++j) order[j] = j;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return std::atan2(c[a].y - m.y, c[a].x - m.x) < std::atan2(c[b].y - m.y, c[b].x - m.x);
  });
  std::vector<int> rank(k);
  std::vector<Vec2> sorted(k);
  for (int j = 0; j < k; ++j) {
    rank[order[j]] = j;
    sorted[j] = c[order[j]];
  }
  if (labels) {
    labels->resize(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) (*labels)[i] = rank[lab[i]];
  }
  return sorted;
}

std::string kind_for(const std::string& type) {
  static const std::vector<std::pair<std::string, std::string>> map = {
      {"move", "drag"},     {"turn", "drag"},       {"flank", "flank"},    {"rotate", "twist"},
      {"expand", "spread"}, {"scatter", "scatter"}, {"contract", "pinch"}, {"gather", "pinch"},
      {"split2", "split"},  {"split3", "split"},    {"gap", "gap"},        {"merge", "merge"},
      {"line", "line"},     {"column", "column"},   {"circle", "circle"},  {"wedge", "wedge"}};
  for (const auto& [k, v] : map)
    if (type == k) return v;
  return "";
}

}  // namespace

// [SECTION] intended gesture

namespace {
struct Intention {
  IntendedGesture g;
  std::vector<Vec2> path;                      // centroid path (local), 17 samples from 0
  std::vector<Vec2> end_groups;                // group centroids at the end (local)
  std::vector<Vec2> start_groups;              // group centroids at the start (local)
  std::vector<std::vector<Vec2>> group_paths;  // per group, its centroid path (local), K+1
  double end_extent = 2;  // extent of the final formation along its axis (local)
  double end_radius = 1;  // RMS radius of the final formation (local)
};

Intention measure(const sim::CrowdClip& clip, const std::string& label) {
  Intention in;
  IntendedGesture& g = in.g;
  std::string type = clip.motion_type;
  if (kind_for(type).empty()) {  // fall back to the label's family ("split2_x" -> "split2")
    type = label.substr(0, label.find('_'));
    if (kind_for(type).empty()) type = clip.label.substr(0, clip.label.find('_'));
  }
  g.kind = kind_for(type);
  if (g.kind.empty()) g.kind = "drag";
  g.parts = type == "split3" ? 3 : (type == "split2" || type == "flank" || type == "merge") ? 2 : 1;

  const sim::CrowdFrame f = clip_start_frame(clip);
  double t0 = HUGE_VAL, t1 = -HUGE_VAL;
  for (const sim::Track& tr : clip.tracks)
    if (!tr.t.empty()) {
      t0 = std::min(t0, tr.t.front());
      t1 = std::max(t1, tr.t.back());
    }
  if (!std::isfinite(t0)) {
    t0 = 0;
    t1 = 1;
  }
  const int K = 16;
  in.path.push_back({0, 0});
  double rotation = 0;
  for (int i = 1; i <= K; ++i) {
    const double ta = t0 + (t1 - t0) * (i - 1) / K, tb = t0 + (t1 - t0) * i / K;
    Snap s = snap(clip, ta, tb);
    const Vec2 ca = mean_of(s.a), cb = mean_of(s.b);
    double c = 0, d = 0;
    for (size_t k = 0; k < s.a.size(); ++k) {
      c += cross(s.a[k] - ca, s.b[k] - cb);
      d += dot(s.a[k] - ca, s.b[k] - cb);
    }
    if (!s.a.empty()) rotation += std::atan2(c, d);
    in.path.push_back(s.b.empty() ? in.path.back() : f.to_local(cb));
  }
  Snap se = snap(clip, t0, t1);
  std::vector<Vec2> la, lb;
  for (size_t k = 0; k < se.a.size(); ++k) {
    la.push_back(f.to_local(se.a[k]));
    lb.push_back(f.to_local(se.b[k]));
  }
  g.translation = in.path.back();
  g.rotation = rotation;
  const double r0 = rms_of(la, mean_of(la)), r1 = rms_of(lb, mean_of(lb));
  g.scale = r0 > 1e-6 && r1 > 1e-6 ? r1 / r0 : 1.0;
  in.end_radius = std::max(r1, 0.2);
  g.axis = principal_axis(lb, &in.end_extent);
  in.end_extent = std::max(in.end_extent, 0.5);
  g.duration = std::max(t1 - t0, 0.1);
  if (g.parts > 1 && !lb.empty()) {
    in.end_groups = kmeans(lb, g.parts);
    in.start_groups = kmeans(la, g.parts);
    if (g.kind != "merge" && in.end_groups.size() >= 2)
      g.axis = unit(in.end_groups[1] - in.end_groups[0], g.axis);
    if (g.kind == "merge" && in.start_groups.size() >= 2)
      g.axis = unit(in.start_groups[1] - in.start_groups[0], g.axis);
  }
  if (g.parts > 1) {
    // Group the characters present throughout (by where they end for a split, start for a
    // merge, are half-way for a flank) and follow each group's centroid.
    std::vector<const sim::Track*> whole;
    std::vector<Vec2> key;
    const double tk = g.kind == "merge" ? t0 : g.kind == "flank" ? 0.5 * (t0 + t1) : t1;
    for (const sim::Track& tr : clip.tracks) {
      Vec2 a, b, c;
      if (track_at(tr, t0, &a) && track_at(tr, t1, &b) && track_at(tr, tk, &c)) {
        whole.push_back(&tr);
        key.push_back(f.to_local(c));
      }
    }
    std::vector<int> lab;
    if (static_cast<int>(key.size()) >= g.parts) {
      kmeans(key, g.parts, &lab);
      in.group_paths.assign(g.parts, {});
      for (int i = 0; i <= K; ++i) {
        const double t = t0 + (t1 - t0) * i / K;
        std::vector<Vec2> sum(g.parts);
        std::vector<int> cnt(g.parts, 0);
        for (size_t q = 0; q < whole.size(); ++q) {
          Vec2 p;
          if (track_at(*whole[q], t, &p)) {
            sum[lab[q]] += f.to_local(p);
            ++cnt[lab[q]];
          }
        }
        for (int j = 0; j < g.parts; ++j)
          in.group_paths[j].push_back(
              cnt[j] ? sum[j] / cnt[j]
                     : (in.group_paths[j].empty() ? Vec2() : in.group_paths[j].back()));
      }
      in.end_groups.clear();
      in.start_groups.clear();
      for (const auto& gp : in.group_paths) {
        in.start_groups.push_back(gp.front());
        in.end_groups.push_back(gp.back());
      }
    }
  }
  while (static_cast<int>(in.end_groups.size()) < g.parts) {  // empty clip: synthesise groups
    const double a = 2 * M_PI * in.end_groups.size() / g.parts;
    in.end_groups.push_back({1.5 * std::cos(a), 1.5 * std::sin(a)});
    in.start_groups.push_back({1.5 * std::cos(a), 1.5 * std::sin(a)});
  }
  if (static_cast<int>(in.group_paths.size()) != g.parts) {
    in.group_paths.clear();
    for (int j = 0; j < g.parts; ++j) {
      std::vector<Vec2> gp;
      for (int i = 0; i <= K; ++i)
        gp.push_back(in.start_groups[j] +
                     (in.end_groups[j] - in.start_groups[j]) * (double(i) / K));
      in.group_paths.push_back(gp);
    }
  }
  return in;
}
}  // namespace

IntendedGesture intended_gesture(const sim::CrowdClip& clip, const std::string& label) {
  return measure(clip, label).g;
}

// [SECTION] contact plans: what each finger does

namespace {

// One finger contact: lands at fraction `u0` of the gesture and lifts at `u1`; its local
// position for the stroke parameter s in [0, 1] (already eased).
struct Contact {
  double u0 = 0, u1 = 1;
  std::function<Vec2(double s)> pos;
};

Vec2 path_at(const std::vector<Vec2>& path, double s) {
  const double x = std::clamp(s, 0.0, 1.0) * (path.size() - 1);
  const size_t i = std::min(static_cast<size_t>(x), path.size() - 2);
  const double a = x - i;
  return path[i] * (1 - a) + path[i + 1] * a;
}

// Fingertip offsets of a hand (local units), centred on the hand; right hand, fingers
// along an arc, thumb below; mirrored for a left hand.
std::vector<Vec2> hand_offsets(int n, double span, bool mirrored) {
  std::vector<Vec2> o;
  for (int k = 0; k < n; ++k) {
    const double a = n == 1 ? M_PI / 2 : M_PI * (0.15 + 0.7 * k / (n - 1));
    Vec2 p(std::cos(a) * span * 0.5, std::sin(a) * span * 0.35);
    if (n >= 4 && k == 0) p = {span * 0.55, -span * 0.25};  // thumb
    if (mirrored) p.x = -p.x;
    o.push_back(p);
  }
  const Vec2 c = mean_of(o);
  for (Vec2& p : o) p -= c;
  return o;
}

std::vector<Contact> plan(const Intention& in, int hands, int per_hand, bool mirrored,
                          double hand_span, Rng& rng) {
  const IntendedGesture& g = in.g;
  const int N = hands * per_hand;
  std::vector<Contact> cs;
  std::vector<Vec2> offs;  // per contact, hand layout around the hand centres
  for (int h = 0; h < hands; ++h) {
    const Vec2 hc = hands == 1 ? Vec2() : Vec2((h == 0 ? -1 : 1) * hand_span * 0.9, 0);
    for (Vec2 o : hand_offsets(per_hand, hand_span, mirrored ? h == 0 : h == 1))
      offs.push_back(hc + o);
  }
  const Vec2 start_off(rng.normal() * 0.1,
                       rng.normal() * 0.1);  // where the hand lands on the crowd
  auto seq = [&](int strokes, const std::function<Vec2(int, double)>& f) {  // sequential strokes
    for (int k = 0; k < strokes; ++k) {
      Contact c;
      const double len = 1.0 / strokes;
      c.u0 = k * len;
      c.u1 = (k + 1) * len - (k + 1 < strokes ? 0.25 * len : 0);  // a short gap between strokes
      c.pos = [f, k](double s) { return f(k, s); };
      cs.push_back(c);
    }
  };
  auto each = [&](const std::function<Vec2(int, double)>& f) {
    for (int k = 0; k < N; ++k) {
      Contact c;
      c.pos = [f, k](double s) { return f(k, s); };
      cs.push_back(c);
    }
  };
  const double rot_sign = g.rotation >= 0 ? 1 : -1;
  const Vec2 axis = g.axis, perp(-g.axis.y, g.axis.x);
  const Vec2 heading = unit(g.translation, axis);
  const std::vector<Vec2> path = in.path;
  const double ring = std::max(0.6, hand_span * 0.6);  // radius fingers are placed at for geometry

  const std::vector<std::vector<Vec2>> gpaths = in.group_paths;
  if (g.kind == "drag" || g.kind == "gap") {
    // Fingers on the crowd, dragged along the crowd's centroid path. Through a gap the hand
    // narrows (fingers close up across the heading) half-way and opens again.
    const bool narrow = g.kind == "gap";
    each([=](int k, double s) {
      Vec2 o = N > 1 ? offs[k] : Vec2();
      if (narrow) {
        const double across = dot(o, Vec2(-heading.y, heading.x)), along = dot(o, heading);
        const double f = 1 - 0.7 * std::sin(M_PI * std::clamp(s, 0.0, 1.0));
        o = heading * along + Vec2(-heading.y, heading.x) * (across * f);
      }
      return start_off + path_at(path, s) + o;
    });
  } else if (g.kind == "flank" || (g.kind == "merge" && N > 1) ||
             (g.kind == "split" && N >= g.parts)) {
    // Several fingers: each follows one group of the crowd (fingers shared out round robin).
    if (N == 1) {  // flank with one finger: the two halves' paths, one stroke each
      seq(g.parts, [=](int k, double s) { return start_off + path_at(gpaths[k], s); });
    } else {
      each([=](int k, double s) {
        const int part = k % g.parts;
        return start_off + offs[k] * 0.25 + path_at(gpaths[part], s);
      });
    }
  } else if (g.kind == "split") {
    // Fewer fingers than parts. One finger cuts a two-way split across the split axis;
    // otherwise radial strokes from the centre to each part that moves.
    if (g.parts == 2 && N == 1) {
      each([=](int, double s) { return start_off + perp * (1.4 * (2 * s - 1)); });
    } else {
      std::vector<Vec2> ends;
      for (const Vec2& e : in.end_groups)
        if (length(e) > 0.5) ends.push_back(e);
      if (ends.empty()) ends = in.end_groups;
      seq(static_cast<int>(ends.size()),
          [=](int k, double s) { return start_off + ends[k] * (0.15 + 0.85 * s); });
    }
  } else if (g.kind == "merge") {  // one finger: from each group towards the meeting point
    const std::vector<Vec2> groups = in.start_groups;
    const Vec2 end = g.translation;
    seq(2, [=](int k, double s) { return groups[k] + (end - groups[k]) * (0.85 * s); });
  } else if (g.kind == "spread" || g.kind == "pinch" || g.kind == "scatter") {
    const double sc =
        g.kind == "pinch" ? std::clamp(g.scale, 0.15, 0.8) : std::clamp(g.scale, 1.3, 4.0);
    const Vec2 tr = g.translation;
    if (N == 1) {
      // One finger: radial strokes (out from the centre, or in towards it), 3 (or 5 for scatter).
      const int strokes = g.kind == "scatter" ? 5 : 3;
      const double phase = rng.uniform(0, 2 * M_PI);
      std::vector<double> ang;
      for (int k = 0; k < strokes; ++k)
        ang.push_back(phase + 2 * M_PI * k / strokes +
                      (g.kind == "scatter" ? rng.normal() * 0.5 : 0));
      const double rin = 0.25, rout = std::max(1.0, sc * 0.8);
      seq(strokes, [=](int k, double s) {
        const Vec2 d(std::cos(ang[k]), std::sin(ang[k]));
        const double r = g.kind == "pinch" ? rout + (rin - rout) * s : rin + (rout - rin) * s;
        return start_off + tr * s + d * r;
      });
    } else {
      std::vector<double> ang;
      const double phase = rng.uniform(0, 2 * M_PI);
      for (int k = 0; k < N; ++k)
        ang.push_back(phase + 2 * M_PI * k / N +
                      (g.kind == "scatter" ? rng.normal() * 0.6 : rng.normal() * 0.15));
      const double r0 = g.kind == "pinch" ? ring * 1.2 : ring * 0.4;
      const double r1 = g.kind == "pinch" ? r0 * sc : r0 * sc * (g.kind == "scatter" ? 1.6 : 1.0);
      each([=](int k, double s) {
        const Vec2 d(std::cos(ang[k]), std::sin(ang[k]));
        return start_off + tr * s + d * (r0 + (r1 - r0) * s);
      });
    }
  } else if (g.kind == "twist") {
    const double turn = std::clamp(std::abs(g.rotation), 0.5, 2 * M_PI) * rot_sign;
    if (N == 1) {  // an arc around the crowd
      const double a0 = rng.uniform(0, 2 * M_PI);
      each([=](int, double s) {
        const double a = a0 + turn * s;
        return start_off + Vec2(std::cos(a), std::sin(a)) * 1.2;
      });
    } else {
      const double phase = rng.uniform(0, 2 * M_PI);
      each([=](int k, double s) {
        const double a = phase + 2 * M_PI * k / N + turn * std::min(1.0, s);
        return start_off + Vec2(std::cos(a), std::sin(a)) * ring;
      });
    }
  } else if (g.kind == "line" || g.kind == "column") {
    const double L = std::clamp(in.end_extent, 1.0, 6.0);
    const Vec2 c1 = g.translation;
    if (N == 1) {
      each([=](int, double s) { return start_off + c1 + axis * (L * (s - 0.5)); });
    } else {
      each([=](int k, double s) {
        const double slot = (static_cast<double>(k) / (N - 1) - 0.5) * L;
        const Vec2 p0 = offs[k] * 0.3, p1 = c1 + axis * slot;
        return start_off + p0 + (p1 - p0) * s;
      });
    }
  } else if (g.kind == "circle") {
    const double R = std::clamp(in.end_radius * 1.2, 0.8, 3.0);
    const double a0 = rng.uniform(0, 2 * M_PI);
    const double dir = rng.uniform() < 0.5 ? 1 : -1;  // designers circle either way
    each([=](int k, double s) {
      const double a = a0 + dir * 2 * M_PI * 1.05 * s;
      return start_off + Vec2(std::cos(a), std::sin(a)) * R + (N > 1 ? offs[k] * 0.3 : Vec2());
    });
  } else {  // wedge: a chevron pointing where the crowd heads
    const double L = 1.5;
    if (N == 1) {
      each([=](int, double s) {
        const Vec2 back_l = heading * (-L * 0.5) + perp * L * 0.6, tip = heading * (L * 0.7),
                   back_r = heading * (-L * 0.5) - perp * L * 0.6;
        const Vec2 p =
            s < 0.5 ? back_l + (tip - back_l) * (2 * s) : tip + (back_r - tip) * (2 * s - 1);
        return start_off + g.translation * 0.3 + p;
      });
    } else {
      each([=](int k, double s) {
        const double side = N == 1 ? 0 : static_cast<double>(k) / (N - 1) * 2 - 1;  // -1..1
        const Vec2 p1 =
            g.translation + heading * (-std::abs(side) * L * 0.8) + perp * (side * L * 0.7);
        const Vec2 p0 = offs[k] * 0.3;
        return start_off + p0 + (p1 - p0) * s;
      });
    }
  }
  return cs;
}

}  // namespace

// [SECTION] touch sampling

std::vector<Recording> synthesize_gestures(const sim::CrowdClip& clip, const std::string& label,
                                           const DesignerStyle& style_in, int count,
                                           std::uint64_t seed) {
  std::vector<Recording> out;
  if (count <= 0) return out;
  DesignerStyle st = style_in;
  st.fingers = std::clamp(st.fingers, 1, 5);
  st.hands = std::clamp(st.hands, 1, 2);
  st.speed = std::clamp(st.speed, 0.25, 4.0);
  st.sample_hz = std::clamp(st.sample_hz, 30.0, 240.0);
  if (!(st.screen_w > 0)) st.screen_w = 1280;
  if (!(st.screen_h > 0)) st.screen_h = 720;
  if (!(st.screen_dpi > 0)) st.screen_dpi = 96;
  const Intention in = measure(clip, label);
  const sim::CrowdFrame frame = clip_start_frame(clip);
  // The view: the crowd's spread shown as ~1 inch (at most 15% of the smaller screen side);
  // zoomed out (per gesture) if the gesture would not fit, and centred on the gesture, as a
  // designer frames the crowd before drawing.
  const double spread_px0 =
      std::min(1.0 * st.screen_dpi, 0.15 * std::min(st.screen_w, st.screen_h));
  RecordingMeta meta0;
  meta0.designer = "synthetic:" + st.name;
  meta0.clip = clip.name;
  meta0.screen_w = st.screen_w;
  meta0.screen_h = st.screen_h;
  meta0.screen_dpi = st.screen_dpi;
  meta0.created = "2026-01-01T00:00:00Z";  // fixed: generation is deterministic
  meta0.source = "synthetic";
  meta0.crowd = frame;

  std::uint64_t base = seed ^ fnv1a(clip.name) ^ (fnv1a(label) * 31) ^ (fnv1a(st.name) * 131);
  for (int n = 0; n < count; ++n) {
    std::uint64_t sseed = base + 0x632be59bd9b4e019ull * (n + 1);
    Rng rng(splitmix(sseed));
    int per_hand = st.fingers;
    if (st.fingers == 5 && st.hands == 1 && rng.uniform() < 0.4) per_hand = 4;
    double spread_px = spread_px0;
    std::vector<Contact> cs;
    Vec2 view_c;  // local point shown at the screen centre
    for (int pass = 0; pass < 3; ++pass) {
      Rng r2 = rng;
      const double hand_span = 1.6 * st.screen_dpi / spread_px * 0.5;  // ~0.8 inch spread, local
      cs = plan(in, st.hands, per_hand, st.mirrored, hand_span, r2);
      double x0 = HUGE_VAL, x1 = -HUGE_VAL, y0 = HUGE_VAL, y1 = -HUGE_VAL;
      for (const Contact& c : cs)
        for (int i = 0; i <= 20; ++i) {
          const Vec2 p = c.pos(i / 20.0);
          x0 = std::min(x0, p.x);
          x1 = std::max(x1, p.x);
          y0 = std::min(y0, p.y);
          y1 = std::max(y1, p.y);
        }
      view_c = Vec2((x0 + x1) / 2, (y0 + y1) / 2);
      const double fit = std::min(0.75 * st.screen_w / std::max(x1 - x0, 1e-3),
                                  0.75 * st.screen_h / std::max(y1 - y0, 1e-3));
      if (fit >= spread_px || pass == 2) {
        if (pass == 2) spread_px = std::min(spread_px, fit);
        rng = r2;
        break;
      }
      spread_px = fit;
    }
    RecordingMeta meta = meta0;
    meta.world_per_px = frame.spread / spread_px;
    const double cx = st.screen_w / 2 - view_c.x * spread_px,
                 cy = st.screen_h / 2 + view_c.y * spread_px;
    meta.world_origin = {frame.centroid.x - cx * meta.world_per_px,
                         frame.centroid.y + cy * meta.world_per_px};
    // Per-gesture variation.
    const double size = std::max(0.5, 1 + st.size_jitter * rng.normal());
    const double ang = st.angle_jitter * rng.normal();
    const double wob_a = st.wobble * rng.uniform(0.5, 1.0), wob_f = rng.uniform(0.8, 2.0),
                 wob_p = rng.uniform(0, 2 * M_PI);
    // Drawing time: from the length of the longest finger path, at the style's speed.
    double plen = 0;
    for (const Contact& c : cs) {
      double L = 0;
      Vec2 q = c.pos(0);
      for (int i = 1; i <= 20; ++i) {
        const Vec2 p = c.pos(i / 20.0);
        L += length(p - q);
        q = p;
      }
      plen = std::max(plen, L / std::max(c.u1 - c.u0, 0.2));
    }
    const double dur =
        std::clamp(0.45 + 0.22 * plen, 0.35, 3.5) / st.speed * (1 + 0.1 * rng.normal());
    const double duration = std::max(dur, 0.08);
    std::vector<double> land(cs.size()), lift(cs.size());
    for (size_t k = 0; k < cs.size(); ++k) {
      const double order =
          st.mirrored ? static_cast<double>(cs.size() - 1 - k) : static_cast<double>(k);
      land[k] = cs[k].u0 * duration + (cs.size() > 1 ? 0.01 * order + 0.01 * rng.uniform() : 0);
      lift[k] = cs[k].u1 * duration + (cs.size() > 1 ? 0.015 * order + 0.02 * rng.uniform() : 0);
      if (lift[k] <= land[k]) lift[k] = land[k] + 0.03;
    }
    // Sequential strokes: the finger is up for 40-100 ms between strokes (within the touch
    // stream's grace period, so it stays one gesture).
    for (size_t k = 0; k + 1 < cs.size(); ++k)
      if (cs[k].u1 < 1 && cs[k + 1].u0 > 0)
        lift[k] = std::max(lift[k], land[k + 1] - rng.uniform(0.04, 0.1));
    auto to_px = [&](Vec2 l) {
      Vec2 p(cx + l.x * spread_px, cy - l.y * spread_px);
      p.x = std::clamp(p.x, 0.0, st.screen_w - 1);
      p.y = std::clamp(p.y, 0.0, st.screen_h - 1);
      return p;
    };
    auto shape = [&](size_t k, double s_lin) {
      // Overshoot: go past the end and come back during the last fifth.
      double s = min_jerk(s_lin);
      if (st.overshoot > 0 && s_lin > 0.6) {
        const double b = (s_lin - 0.6) / 0.4;
        s += st.overshoot * std::sin(M_PI * b) * (1 - 0.3 * b);
      }
      Vec2 p = cs[k].pos(s);
      p = rot(p, ang) * size;
      if (wob_a > 0) {
        const double w = wob_a * std::sin(2 * M_PI * wob_f * s_lin + wob_p + k);
        p += Vec2(w * std::cos(wob_p * 1.7 + k), w * std::sin(wob_p * 1.3 + k)) *
             std::max(1.0, plen * 0.5);
      }
      return p;
    };

    Recording rec;
    rec.meta = meta;
    const double t_start = 0.2 + 0.3 * rng.uniform();  // seconds into the session
    std::vector<int> state(cs.size(), 0);              // 0 = not down, 1 = down, 2 = lifted
    const std::int64_t id_base = rng.below(4);
    const bool sequential = cs.size() > 1 && cs[0].u1 < 1;
    const double dt0 = 1.0 / st.sample_hz;
    double t = 0, t_prev_report = -1;
    const double t_end = *std::max_element(lift.begin(), lift.end());
    bool done = false;
    while (!done) {
      double report = t_start + t;
      if (t_prev_report >= 0 && rng.uniform() < st.repeat_prob) report = t_prev_report;  // dt = 0
      done = true;
      for (size_t k = 0; k < cs.size(); ++k) {
        if (state[k] == 2) continue;
        done = false;
        if (t < land[k]) continue;
        const double s_lin =
            std::clamp((t - land[k]) / std::max(lift[k] - land[k], 1e-3), 0.0, 1.0);
        Vec2 px = to_px(shape(k, s_lin));
        px.x = std::clamp(px.x + st.noise_px * rng.normal(), 0.0, st.screen_w - 1);
        px.y = std::clamp(px.y + st.noise_px * rng.normal(), 0.0, st.screen_h - 1);
        TouchEvent e;
        // Sequential single-finger strokes reuse the device id (as hardware does).
        e.finger = sequential ? id_base : id_base + static_cast<std::int64_t>(k);
        e.t = report;
        e.x = px.x;
        e.y = px.y;
        if (state[k] == 0) {
          e.type = TouchType::Down;
          state[k] = 1;
        } else if (t >= lift[k]) {
          e.type = TouchType::Up;
          state[k] = 2;
        } else {
          e.type = TouchType::Move;
        }
        rec.events.push_back(e);
      }
      t_prev_report = report;
      t += dt0 * (1 + st.timing_jitter * rng.uniform(-1, 1));
      if (t > t_end + 1.0) break;  // safety: every finger lifts by then
    }
    out.push_back(std::move(rec));
  }
  return out;
}

}  // namespace control
