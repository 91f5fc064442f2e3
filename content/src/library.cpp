// library.cpp - the crowd-clip library: parametric, deterministic generators.
//
// Every clip starts from a blob of N characters with realistic spacing (a jittered sunflower
// lattice, ~0.8 m between neighbours), each character follows a path (a polyline) with a
// trapezoidal speed profile (human walking speed ~1.3 m/s, accelerating over ~0.8 s), and
// stands still once arrived. Formations assign start positions to end slots without
// crossings (sorted row matching, then pairwise swaps that shorten the total travel).
//
// [SECTION] Deterministic random numbers
// [SECTION] Blobs, slots and assignment
// [SECTION] Paths and timing
// [SECTION] Generators (one per motion type)
// [SECTION] The table
#include "content/library.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <numeric>

namespace content {
namespace {

using sim::Vec2;
constexpr double kPi = 3.14159265358979323846;
constexpr double kWalkSpeed = 1.3;  // m/s, typical human walking speed
constexpr double kRampTime = 0.8;   // s to reach walking speed
constexpr double kSpacing = 0.8;    // m between neighbours in a blob
constexpr double kSampleDt = 0.1;   // s between clip samples
constexpr double kHoldTime = 0.6;   // s standing still at the end

// [SECTION] Deterministic random numbers
/// SplitMix64: the same numbers on every platform (std distributions are not portable).
struct Rng {
  std::uint64_t s;
  explicit Rng(std::uint64_t seed) : s(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
};

Vec2 rot(Vec2 v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v.x - s * v.y, s * v.x + c * v.y};
}
Vec2 dir_of(double angle_deg) {
  return rot({1, 0}, angle_deg * kPi / 180);
}

// [SECTION] Blobs, slots and assignment

/// A disc of n positions at `spacing` (sunflower lattice, jittered), centred at `c`,
/// stretched by `aspect` along x (aspect 1 = round).
std::vector<Vec2> blob(int n, Vec2 c, double spacing, Rng& rng, double aspect = 1.0) {
  std::vector<Vec2> p;
  p.reserve(n);
  // Area per agent of a hexagonal packing: sqrt(3)/2 d^2.
  const double radius = std::sqrt(n * 0.866 * spacing * spacing / kPi);
  const double golden = kPi * (3 - std::sqrt(5.0));
  const double sx = std::sqrt(aspect), sy = 1 / std::sqrt(aspect);
  for (int i = 0; i < n; ++i) {
    const double r = n == 1 ? 0 : radius * std::sqrt((i + 0.5) / n);
    const double a = i * golden;
    Vec2 q{r * std::cos(a) * sx, r * std::sin(a) * sy};
    q += Vec2(rng.uniform(-0.06, 0.06), rng.uniform(-0.06, 0.06)) * spacing;
    p.push_back(c + q);
  }
  return p;
}

double blob_radius(int n, double spacing) {
  return std::sqrt(n * 0.866 * spacing * spacing / kPi);
}

Vec2 centroid(const std::vector<Vec2>& p) {
  Vec2 c;
  for (const auto& q : p) c += q;
  return p.empty() ? c : c / static_cast<double>(p.size());
}

/// Assigns start[i] -> slots[a[i]] with no crossings in the common case: both sorted along
/// `axis`, cut into rows of ~sqrt(n), matched within a row along the perpendicular; then
/// pairwise swaps that lower the total squared travel. Returns slot index per start.
std::vector<int> assign_slots(const std::vector<Vec2>& start, const std::vector<Vec2>& slots,
                              Vec2 axis) {
  const int n = static_cast<int>(start.size());
  assert(slots.size() == start.size() && "assign_slots: one slot per character");
  const Vec2 perp{-axis.y, axis.x};
  std::vector<int> si(n), ti(n);
  std::iota(si.begin(), si.end(), 0);
  std::iota(ti.begin(), ti.end(), 0);
  auto by_axis = [&](const std::vector<Vec2>& p) {
    return [&](int a, int b) { return dot(p[a], axis) < dot(p[b], axis); };
  };
  std::stable_sort(si.begin(), si.end(), by_axis(start));
  std::stable_sort(ti.begin(), ti.end(), by_axis(slots));
  const int row = std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(n)))));
  std::vector<int> out(n);
  for (int r0 = 0; r0 < n; r0 += row) {
    const int r1 = std::min(n, r0 + row);
    auto by_perp = [&](const std::vector<Vec2>& p) {
      return [&](int a, int b) { return dot(p[a], perp) < dot(p[b], perp); };
    };
    std::stable_sort(si.begin() + r0, si.begin() + r1, by_perp(start));
    std::stable_sort(ti.begin() + r0, ti.begin() + r1, by_perp(slots));
    for (int k = r0; k < r1; ++k) out[si[k]] = ti[k];
  }
  if (n <= 1500) {
    for (int pass = 0; pass < 4; ++pass) {
      bool improved = false;
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
          const double now =
              length_sq(start[i] - slots[out[i]]) + length_sq(start[j] - slots[out[j]]);
          const double sw =
              length_sq(start[i] - slots[out[j]]) + length_sq(start[j] - slots[out[i]]);
          if (sw < now - 1e-9) {
            std::swap(out[i], out[j]);
            improved = true;
          }
        }
      if (!improved) break;
    }
  }
  return out;
}

// [SECTION] Paths and timing

/// One character's plan: a polyline path, a start delay and its own pace factor.
struct Plan {
  std::vector<Vec2> path;
  double delay = 0;  ///< s before it starts walking
  double pace = 1;   ///< multiplies the walking speed (own pace)
};

double path_length(const std::vector<Vec2>& p) {
  double l = 0;
  for (size_t i = 1; i < p.size(); ++i) l += length(p[i] - p[i - 1]);
  return l;
}

Vec2 point_at(const std::vector<Vec2>& p, double d) {
  for (size_t i = 1; i < p.size(); ++i) {
    const double seg = length(p[i] - p[i - 1]);
    if (d <= seg) return seg > 0 ? p[i - 1] + (p[i] - p[i - 1]) * (d / seg) : p[i - 1];
    d -= seg;
  }
  return p.back();
}

/// Distance covered after time t by a trapezoidal profile that covers L in total time T
/// with ramps of `ramp` seconds (ramp <= T/2).
double trapezoid(double L, double T, double ramp, double t) {
  if (L <= 0 || T <= 0) return 0;
  if (t <= 0) return 0;
  if (t >= T) return L;
  ramp = std::min(ramp, T / 2);
  const double v = L / (T - ramp);  // cruise speed
  const double a = ramp > 0 ? v / ramp : 0;
  if (t < ramp) return 0.5 * a * t * t;
  if (t <= T - ramp) return 0.5 * v * ramp + v * (t - ramp);
  const double r = T - t;
  return L - 0.5 * a * r * r;
}

enum class Timing {
  kSync,     ///< everyone arrives together (formation changes): speed proportional to length
  kOwnPace,  ///< everyone walks at ~1.3 m/s (times its pace), starting after its delay
};

/// Turns plans into a clip: samples every kSampleDt seconds until everyone stood still
/// for kHoldTime.
sim::CrowdClip build(const std::vector<Plan>& plans, Timing timing) {
  const size_t n = plans.size();
  std::vector<double> len(n), move_time(n);
  double lmax = 0;
  for (size_t i = 0; i < n; ++i) lmax = std::max(lmax, len[i] = path_length(plans[i].path));
  const double t_sync = lmax / kWalkSpeed + kRampTime;
  double end = 0;
  for (size_t i = 0; i < n; ++i) {
    if (timing == Timing::kSync) {
      move_time[i] = len[i] > 0 ? t_sync * plans[i].pace : 0;
    } else {
      const double v = kWalkSpeed * plans[i].pace;
      move_time[i] = len[i] > 0 ? len[i] / v + kRampTime : 0;
      if (len[i] < v * kRampTime) move_time[i] = 2 * std::sqrt(len[i] * kRampTime / v);
    }
    end = std::max(end, plans[i].delay + move_time[i]);
  }
  sim::CrowdClip c;
  c.duration = std::max(1.0, std::ceil((end + kHoldTime) / kSampleDt) * kSampleDt);
  const int samples = static_cast<int>(std::lround(c.duration / kSampleDt)) + 1;
  c.tracks.resize(n);
  for (size_t i = 0; i < n; ++i) {
    auto& tr = c.tracks[i];
    tr.id = static_cast<int>(i);
    tr.t.reserve(samples);
    tr.p.reserve(samples);
    for (int k = 0; k < samples; ++k) {
      const double t = std::min(c.duration, k * kSampleDt);
      const double d = trapezoid(len[i], move_time[i], kRampTime, t - plans[i].delay);
      tr.t.push_back(t);
      tr.p.push_back(point_at(plans[i].path, d));
    }
  }
  return c;
}

/// Straight paths start -> start + offset(i).
std::vector<Plan> straight(const std::vector<Vec2>& start, const std::vector<Vec2>& end) {
  std::vector<Plan> plans(start.size());
  for (size_t i = 0; i < start.size(); ++i) plans[i].path = {start[i], end[i]};
  return plans;
}

/// Small per-character variation of pace (+-4 %), so a crowd does not move like a rigid body.
void jitter_pace(std::vector<Plan>* plans, Rng& rng, double amount = 0.04) {
  for (auto& p : *plans) p.pace = 1 + rng.uniform(-amount, amount);
}

/// Arc around `c` from p by `angle` radians, as a polyline.
std::vector<Vec2> arc(Vec2 c, Vec2 p, double angle) {
  std::vector<Vec2> out;
  const int segs = std::max(2, static_cast<int>(std::ceil(std::fabs(angle) / (kPi / 36))));
  for (int k = 0; k <= segs; ++k) out.push_back(c + rot(p - c, angle * k / segs));
  return out;
}

// [SECTION] Generators (one per motion type)

struct Ctx {
  int n;
  Rng rng;
};

/// Formation helper: assigns the blob to slots and walks there in sync.
sim::CrowdClip to_slots(Ctx& x, const std::vector<Vec2>& start, const std::vector<Vec2>& slots,
                        Vec2 axis) {
  const auto a = assign_slots(start, slots, axis);
  std::vector<Vec2> end(start.size());
  for (size_t i = 0; i < start.size(); ++i) end[i] = slots[a[i]];
  auto plans = straight(start, end);
  jitter_pace(&plans, x.rng);
  return build(plans, Timing::kSync);
}

sim::CrowdClip gen_move(Ctx& x, double angle_deg, double dist) {
  auto s = blob(x.n, {0, 0}, kSpacing, x.rng);
  std::vector<Vec2> e(s.size());
  for (size_t i = 0; i < s.size(); ++i) e[i] = s[i] + dir_of(angle_deg) * dist;
  auto plans = straight(s, e);
  jitter_pace(&plans, x.rng);
  return build(plans, Timing::kOwnPace);
}

/// Walk `leg` metres east, turn by `angle_deg` (left > 0) on an arc, walk `leg` more; each
/// character keeps its place in the formation (arc around the turn centre).
sim::CrowdClip gen_turn(Ctx& x, double angle_deg, double leg) {
  auto s = blob(x.n, {0, 0}, kSpacing, x.rng);
  const double a = angle_deg * kPi / 180;
  const double turn_r = blob_radius(x.n, kSpacing) + 2;  // turn centre beside the crowd
  const Vec2 c{leg, angle_deg > 0 ? turn_r : -turn_r};
  std::vector<Plan> plans(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    std::vector<Vec2> p{s[i], s[i] + Vec2(leg, 0)};
    auto ar = arc(c, p.back(), a);
    p.insert(p.end(), ar.begin() + 1, ar.end());
    p.push_back(p.back() + rot({leg, 0}, a));
    plans[i].path = std::move(p);
  }
  jitter_pace(&plans, x.rng, 0.02);
  return build(plans, Timing::kSync);
}

sim::CrowdClip gen_rotate(Ctx& x, double angle_deg) {
  // An elongated blob (2:1), so the rotation shows in its shape.
  auto s = blob(x.n, {0, 0}, kSpacing, x.rng, 2.0);
  const Vec2 c = centroid(s);
  std::vector<Plan> plans(s.size());
  for (size_t i = 0; i < s.size(); ++i) plans[i].path = arc(c, s[i], angle_deg * kPi / 180);
  jitter_pace(&plans, x.rng, 0.02);
  return build(plans, Timing::kSync);
}

sim::CrowdClip gen_scale(Ctx& x, double start_spacing, double factor) {
  auto s = blob(x.n, {0, 0}, start_spacing, x.rng);
  const Vec2 c = centroid(s);
  std::vector<Vec2> e(s.size());
  for (size_t i = 0; i < s.size(); ++i) e[i] = c + (s[i] - c) * factor;
  auto plans = straight(s, e);
  jitter_pace(&plans, x.rng, 0.02);
  return build(plans, Timing::kSync);
}

/// Splits the blob into `parts` groups by angle sectors around `axis_deg` (2 parts: the two
/// halves either side of the line perpendicular to the axis), each walking `dist` metres
/// away along its own direction. For 3 parts along an axis, the middle group stays.
sim::CrowdClip gen_split(Ctx& x, int parts, double axis_deg, double dist, bool fan) {
  auto s = blob(x.n, {0, 0}, kSpacing, x.rng);
  const Vec2 c = centroid(s);
  const Vec2 ax = dir_of(axis_deg);
  std::vector<int> order(s.size());
  std::iota(order.begin(), order.end(), 0);
  std::vector<Vec2> offset(s.size());
  if (fan) {
    // Three sectors of 120 degrees, each walking out along its bisector.
    for (size_t i = 0; i < s.size(); ++i) {
      const Vec2 d = s[i] - c;
      // Sector 0 spans [-60, 60) degrees around the axis, 1 and 2 follow counter-clockwise.
      double ang = std::atan2(d.y, d.x) - axis_deg * kPi / 180 + kPi / 3;
      ang = std::fmod(ang, 2 * kPi);
      if (ang < 0) ang += 2 * kPi;
      const int sector = std::clamp(static_cast<int>(std::floor(ang / (2 * kPi / 3))), 0, 2);
      offset[i] = rot(ax, sector * 2 * kPi / 3) * dist;
    }
    // Balance: the sector rule with a sunflower lattice is already within a few agents.
  } else {
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return dot(s[a] - c, ax) < dot(s[b] - c, ax); });
    for (size_t k = 0; k < order.size(); ++k) {
      const int part = static_cast<int>(k * parts / order.size());
      const double side = parts == 2 ? (part == 0 ? -1.0 : 1.0) : (part - 1.0);
      offset[order[k]] = ax * (side * dist);
    }
  }
  std::vector<Vec2> e(s.size());
  for (size_t i = 0; i < s.size(); ++i) e[i] = s[i] + offset[i];
  auto plans = straight(s, e);
  jitter_pace(&plans, x.rng);
  return build(plans, Timing::kSync);
}

sim::CrowdClip gen_merge(Ctx& x, double axis_deg, double sep) {
  const Vec2 ax = dir_of(axis_deg);
  const int n1 = x.n / 2, n2 = x.n - n1;
  auto a = blob(n1, ax * (-sep / 2), kSpacing, x.rng);
  auto b = blob(n2, ax * (sep / 2), kSpacing, x.rng);
  a.insert(a.end(), b.begin(), b.end());
  const auto slots = blob(x.n, {0, 0}, kSpacing, x.rng);
  return to_slots(x, a, slots, ax);
}

/// Line across `angle_deg` (the line's direction), centred on the blob.
sim::CrowdClip gen_line(Ctx& x, double angle_deg) {
  auto s = blob(x.n, {0, 0}, kSpacing, x.rng);
  const Vec2 d = dir_of(angle_deg);
  std::vector<Vec2> slots;
  // Up to 3 ranks when the crowd is large, so the line stays walkable (<= ~40 m).
  const int ranks = std::clamp((x.n + 49) / 50, 1, 3);
  const int per = (x.n + ranks - 1) / ranks;
  const Vec2 perp{-d.y, d.x};
  for (int i = 0; i < x.n; ++i) {
    const int r = i / per, k = i % per;
    const int in_rank = std::min(per, x.n - r * per);
    slots.push_back(d * ((k - (in_rank - 1) / 2.0) * kSpacing) +
                    perp * ((r - (ranks - 1) / 2.0) * kSpacing));
  }
  return to_slots(x, s, slots, d);
}

/// A column two abreast heading `angle_deg`, walking `dist` metres in that direction.
sim::CrowdClip gen_column(Ctx& x, double angle_deg, double dist) {
  auto s = blob(x.n, {0, 0}, kSpacing, x.rng);
  const Vec2 d = dir_of(angle_deg), perp{-d.y, d.x};
  const int abreast = x.n >= 60 ? 3 : 2;
  const int rows = (x.n + abreast - 1) / abreast;
  std::vector<Vec2> slots;
  for (int i = 0; i < x.n; ++i) {
    const int r = i / abreast, k = i % abreast;
    // Head of the column at +dist along d; rows trail behind.
    slots.push_back(d * (dist - (r - (rows - 1) / 2.0) * kSpacing * 1.1) +
                    perp * ((k - (abreast - 1) / 2.0) * kSpacing));
  }
  return to_slots(x, s, slots, d);
}

/// A ring (several rings for large crowds) around the blob's centre.
sim::CrowdClip gen_circle(Ctx& x, double radius_factor) {
  auto s = blob(x.n, {0, 0}, kSpacing, x.rng);
  double r0 = std::max(2.0, blob_radius(x.n, kSpacing) * radius_factor);
  std::vector<Vec2> slots;
  int left = x.n;
  double r = r0;
  while (left > 0) {
    const int cap = std::max(1, static_cast<int>(2 * kPi * r / kSpacing));
    const int m = std::min(cap, left);
    for (int k = 0; k < m; ++k) slots.push_back(rot({r, 0}, 2 * kPi * k / m));
    left -= m;
    r += kSpacing;
  }
  return to_slots(x, s, slots, {1, 0});
}

/// A filled wedge (triangle) whose tip points `angle_deg`, `dist` metres ahead.
sim::CrowdClip gen_wedge(Ctx& x, double angle_deg, double dist) {
  auto s = blob(x.n, {0, 0}, kSpacing, x.rng);
  const Vec2 d = dir_of(angle_deg), perp{-d.y, d.x};
  std::vector<Vec2> slots;
  for (int r = 0; static_cast<int>(slots.size()) < x.n; ++r) {
    for (int k = 0; k <= r && static_cast<int>(slots.size()) < x.n; ++k)
      slots.push_back(d * (dist - r * kSpacing) + perp * ((k - r / 2.0) * kSpacing * 1.15));
  }
  return to_slots(x, s, slots, d);
}

/// Everyone walks to a random point of a disc `factor` times larger (at least 2 m apart).
sim::CrowdClip gen_scatter(Ctx& x, double factor) {
  auto s = blob(x.n, {0, 0}, kSpacing, x.rng);
  const double R = std::max(4.0, blob_radius(x.n, kSpacing) * factor);
  std::vector<Vec2> slots;
  const double min_d = std::min(2.0, 0.8 * std::sqrt(kPi * R * R / x.n));
  for (int i = 0; i < x.n; ++i) {
    Vec2 best;
    double best_d = -1;
    // Best of a few random candidates (a cheap Poisson-disc approximation).
    for (int tries = 0; tries < 12; ++tries) {
      const double r = R * std::sqrt(x.rng.uniform()), a = x.rng.uniform(0, 2 * kPi);
      const Vec2 q{r * std::cos(a), r * std::sin(a)};
      double dmin = 1e18;
      for (const auto& o : slots) dmin = std::min(dmin, length_sq(o - q));
      if (dmin > best_d) best_d = dmin, best = q;
      if (dmin >= min_d * min_d) break;
    }
    slots.push_back(best);
  }
  return to_slots(x, s, slots, {1, 0});
}

/// A loosely spread crowd gathers into a tight blob at a point `dist` metres ahead.
sim::CrowdClip gen_gather(Ctx& x, double angle_deg, double dist) {
  auto s = blob(x.n, {0, 0}, kSpacing * 3, x.rng);
  const auto slots = blob(x.n, dir_of(angle_deg) * dist, kSpacing * 0.85, x.rng);
  return to_slots(x, s, slots, dir_of(angle_deg));
}

/// Two halves go round a point `dist` ahead on either side and close on its far side.
sim::CrowdClip gen_flank(Ctx& x, double angle_deg, double dist) {
  auto s = blob(x.n, {0, 0}, kSpacing, x.rng);
  const Vec2 d = dir_of(angle_deg), perp{-d.y, d.x};
  const Vec2 c = centroid(s);
  const Vec2 target = c + d * dist;
  const double around = std::max(3.0, blob_radius(x.n, kSpacing) * 0.8);
  std::vector<Plan> plans(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    const double side = dot(s[i] - c, perp) >= 0 ? 1 : -1;
    const Vec2 rel = s[i] - c;
    // Keep the formation offset along d; the lateral offset shrinks as they wrap round.
    const double fwd = dot(rel, d) * 0.5;
    const double lat = std::fabs(dot(rel, perp)) * 0.5;
    std::vector<Vec2> p{s[i]};
    const Vec2 side_pt = target + perp * (side * (around + lat)) + d * fwd;
    p.push_back(side_pt - d * (around * 0.8));
    p.push_back(side_pt);
    // Quarter arc round the target onto its far side.
    const auto ar = arc(target, side_pt, -side * kPi / 2 * 0.85);
    p.insert(p.end(), ar.begin() + 1, ar.end());
    plans[i].path = std::move(p);
  }
  jitter_pace(&plans, x.rng, 0.02);
  return build(plans, Timing::kSync);
}

/// The crowd passes east through a gap of `width` metres between two walls at x = gap_x,
/// queueing in lanes; the walls are the clip's obstacles.
sim::CrowdClip gen_gap(Ctx& x, double width) {
  const double R = blob_radius(x.n, kSpacing);
  auto s = blob(x.n, {0, 0}, kSpacing, x.rng);
  const double gap_x = R + 4, thick = 1.0, wall_len = std::max(8.0, 2 * R + 6);
  const double half = width / 2;
  const double margin = 0.4;  // agents keep this far from the walls (radius 0.3 + clearance)
  const int lanes = std::max(1, static_cast<int>(std::floor((width - 2 * margin) / 0.7)) + 1);
  std::vector<double> lane_y(lanes);
  for (int l = 0; l < lanes; ++l)
    lane_y[l] = lanes == 1 ? 0 : -half + margin + (width - 2 * margin) * l / (lanes - 1);
  // Queue order: closest to the gap first.
  std::vector<int> order(s.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return s[a].x > s[b].x; });
  const auto slots = blob(x.n, {gap_x + thick + R + 3, 0}, kSpacing, x.rng);
  // Far-side slots: the first through take the farthest slots, so nobody blocks the exit.
  std::vector<int> slot_order(slots.size());
  std::iota(slot_order.begin(), slot_order.end(), 0);
  std::stable_sort(slot_order.begin(), slot_order.end(),
                   [&](int a, int b) { return slots[a].x > slots[b].x; });
  std::vector<Plan> plans(s.size());
  const double headway = kSpacing * 1.2 / kWalkSpeed;  // s between people in one lane
  std::vector<int> lane_count(lanes, 0);
  for (size_t k = 0; k < order.size(); ++k) {
    const int i = order[k];
    // Lane nearest to the agent's y among the least used lanes.
    int lane = 0;
    for (int l = 1; l < lanes; ++l) {
      if (lane_count[l] < lane_count[lane] ||
          (lane_count[l] == lane_count[lane] &&
           std::fabs(lane_y[l] - s[i].y) < std::fabs(lane_y[lane] - s[i].y)))
        lane = l;
    }
    const int place = lane_count[lane]++;
    const Vec2 entry{gap_x - 1.2, lane_y[lane]}, exit{gap_x + thick + 1.2, lane_y[lane]};
    plans[i].path = {s[i], entry, exit, slots[slot_order[k]]};
    plans[i].delay = place * headway;
  }
  // Each agent's approach starts later the further back it is; the straight approach leg
  // stays at x < gap_x - 1.2, the passage is a lane inside the gap, the exit leg stays at
  // x > gap_x + thick + 1.2: no leg crosses a wall.
  sim::CrowdClip c = build(plans, Timing::kOwnPace);
  auto rect = [](double x0, double y0, double x1, double y1) {
    return sim::Obstacle{{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
  };
  c.obstacles.push_back(rect(gap_x, half, gap_x + thick, half + wall_len));
  c.obstacles.push_back(rect(gap_x, -half - wall_len, gap_x + thick, -half));
  return c;
}

// [SECTION] The table

/// FNV-1a: a portable string hash (std::hash differs between standard libraries).
std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : s) h = (h ^ ch) * 1099511628211ull;
  return h;
}

struct Entry {
  ClipSpec spec;
  std::function<sim::CrowdClip(Ctx&)> make;
};

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::vector<Entry> build_table() {
  std::vector<Entry> t;
  auto add = [&](std::string name, std::string label, std::string type, std::string desc,
                 std::function<sim::CrowdClip(Ctx&)> f) {
    t.push_back(
        {{std::move(name), std::move(label), std::move(type), std::move(desc)}, std::move(f)});
  };
  const char* dirs[8] = {"e", "ne", "n", "nw", "w", "sw", "s", "se"};
  const char* dir_words[8] = {"east", "north-east", "north", "north-west",
                              "west", "south-west", "south", "south-east"};
  for (int d = 0; d < 8; ++d)
    for (double dist : {5.0, 10.0, 20.0}) {
      const double ang = 45.0 * d;
      add(std::string("move_") + dirs[d] + fmt("_%.0fm", dist), std::string("move_") + dirs[d],
          "move", "the crowd walks " + fmt("%.0f", dist) + " m " + dir_words[d],
          [ang, dist](Ctx& x) { return gen_move(x, ang, dist); });
    }
  add("turn_left", "turn_left", "turn", "walks east 6 m, turns 90 degrees left, walks 6 m",
      [](Ctx& x) { return gen_turn(x, 90, 6); });
  add("turn_right", "turn_right", "turn", "walks east 6 m, turns 90 degrees right, walks 6 m",
      [](Ctx& x) { return gen_turn(x, -90, 6); });
  add("turn_around", "turn_around", "turn", "walks east 6 m, turns back (180 degrees), walks 6 m",
      [](Ctx& x) { return gen_turn(x, 180, 6); });
  for (double a : {90.0, 180.0}) {
    add(fmt("rotate_ccw_%.0f", a), "rotate_ccw", "rotate",
        "an elongated crowd rotates " + fmt("%.0f", a) + " degrees counter-clockwise in place",
        [a](Ctx& x) { return gen_rotate(x, a); });
    add(fmt("rotate_cw_%.0f", a), "rotate_cw", "rotate",
        "an elongated crowd rotates " + fmt("%.0f", a) + " degrees clockwise in place",
        [a](Ctx& x) { return gen_rotate(x, -a); });
  }
  add("expand_2x", "expand", "expand", "the crowd spreads out to twice its size",
      [](Ctx& x) { return gen_scale(x, kSpacing, 2.0); });
  add("expand_3x", "expand", "expand", "the crowd spreads out to three times its size",
      [](Ctx& x) { return gen_scale(x, kSpacing, 3.0); });
  add("contract_half", "contract", "contract", "a loose crowd (1.6 m apart) closes up to 0.8 m",
      [](Ctx& x) { return gen_scale(x, 2 * kSpacing, 0.5); });
  add("contract_2of3", "contract", "contract", "a loose crowd (1.2 m apart) closes up to 0.8 m",
      [](Ctx& x) { return gen_scale(x, 1.5 * kSpacing, 2.0 / 3.0); });
  const struct {
    const char* tag;
    double deg;
    const char* words;
  } axes[4] = {{"x", 0, "east and west"},
               {"y", 90, "north and south"},
               {"d1", 45, "north-east and south-west"},
               {"d2", 135, "north-west and south-east"}};
  for (const auto& a : axes) {
    const double deg = a.deg;
    add(std::string("split2_") + a.tag, std::string("split2_") + a.tag, "split2",
        std::string("splits in two halves walking 5 m apart, ") + a.words,
        [deg](Ctx& x) { return gen_split(x, 2, deg, 5, false); });
  }
  for (int k = 0; k < 2; ++k) {
    const double deg = axes[k].deg;
    add(std::string("split3_") + axes[k].tag, std::string("split3_") + axes[k].tag, "split3",
        std::string("splits in three along the axis: the outer thirds walk 6 m ") + axes[k].words +
            ", the middle stays",
        [deg](Ctx& x) { return gen_split(x, 3, deg, 6, false); });
  }
  add("split3_fan", "split3_fan", "split3",
      "splits in three sectors walking 6 m out at 120 degrees",
      [](Ctx& x) { return gen_split(x, 3, 0, 6, true); });
  add("merge_x", "merge_x", "merge", "two groups 12 m apart (east-west) merge into one",
      [](Ctx& x) { return gen_merge(x, 0, 12); });
  add("merge_y", "merge_y", "merge", "two groups 12 m apart (north-south) merge into one",
      [](Ctx& x) { return gen_merge(x, 90, 12); });
  add("line_x", "line_x", "line", "forms a line running east-west (up to 3 ranks)",
      [](Ctx& x) { return gen_line(x, 0); });
  add("line_y", "line_y", "line", "forms a line running north-south (up to 3 ranks)",
      [](Ctx& x) { return gen_line(x, 90); });
  add("column_e", "column_e", "column", "forms a column two or three abreast heading east",
      [](Ctx& x) { return gen_column(x, 0, 6); });
  add("column_n", "column_n", "column", "forms a column two or three abreast heading north",
      [](Ctx& x) { return gen_column(x, 90, 6); });
  add("circle", "circle", "circle", "forms a ring round its centre",
      [](Ctx& x) { return gen_circle(x, 1.5); });
  add("circle_wide", "circle", "circle", "forms a wide ring round its centre",
      [](Ctx& x) { return gen_circle(x, 2.5); });
  add("wedge_e", "wedge_e", "wedge", "forms a wedge pointing east, its tip 6 m ahead",
      [](Ctx& x) { return gen_wedge(x, 0, 6); });
  add("wedge_n", "wedge_n", "wedge", "forms a wedge pointing north, its tip 6 m ahead",
      [](Ctx& x) { return gen_wedge(x, 90, 6); });
  add("scatter", "scatter", "scatter", "everyone walks to a random spot of a 3x larger area",
      [](Ctx& x) { return gen_scatter(x, 3); });
  add("scatter_wide", "scatter", "scatter", "everyone walks to a random spot of a 5x larger area",
      [](Ctx& x) { return gen_scatter(x, 5); });
  add("gather_e", "gather", "gather", "a spread-out crowd gathers tightly at a point 8 m east",
      [](Ctx& x) { return gen_gather(x, 0, 8); });
  add("gather_here", "gather", "gather", "a spread-out crowd gathers tightly at its centre",
      [](Ctx& x) { return gen_gather(x, 0, 0); });
  add("flank_e", "flank_e", "flank", "two halves go round a point 10 m east on both sides",
      [](Ctx& x) { return gen_flank(x, 0, 10); });
  add("flank_n", "flank_n", "flank", "two halves go round a point 10 m north on both sides",
      [](Ctx& x) { return gen_flank(x, 90, 10); });
  add("gap_2m", "gap", "gap", "passes east through a 2 m gap between two walls",
      [](Ctx& x) { return gen_gap(x, 2); });
  add("gap_4m", "gap", "gap", "passes east through a 4 m gap between two walls",
      [](Ctx& x) { return gen_gap(x, 4); });
  return t;
}

const std::vector<Entry>& table() {
  static const std::vector<Entry> t = build_table();
  return t;
}

}  // namespace

const std::vector<ClipSpec>& clip_library() {
  static const std::vector<ClipSpec> specs = [] {
    std::vector<ClipSpec> s;
    for (const auto& e : table()) s.push_back(e.spec);
    return s;
  }();
  return specs;
}

bool make_clip(const std::string& name, int agents, std::uint64_t seed, sim::CrowdClip* out) {
  assert(out && "make_clip: pass a CrowdClip to fill");
  assert(agents >= 1 && "make_clip: agents must be >= 1");
  agents = std::max(1, agents);
  for (const auto& e : table()) {
    if (e.spec.name != name) continue;
    Ctx x{agents, Rng(seed ^ fnv1a(name))};
    sim::CrowdClip c = e.make(x);
    c.name = e.spec.name;
    c.label = e.spec.label;
    c.motion_type = e.spec.motion_type;
    char buf[160];
    std::snprintf(buf, sizeof buf, "content::make_clip(\"%s\", agents=%d, seed=%llu)", name.c_str(),
                  agents, static_cast<unsigned long long>(seed));
    c.provenance = buf;
    *out = std::move(c);
    return true;
  }
  return false;
}

std::vector<std::string> motion_types() {
  std::vector<std::string> types;
  for (const auto& e : table())
    if (std::find(types.begin(), types.end(), e.spec.motion_type) == types.end())
      types.push_back(e.spec.motion_type);
  return types;
}

}  // namespace content
