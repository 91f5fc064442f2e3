// route.cpp - see route.h.
#include "route.h"

#include <algorithm>
#include <cmath>

namespace sim::detail {
namespace {

constexpr double kSampleStep = 1.5;    // m between corridor samples (a pass is longer)
constexpr double kSmooth = 2.0;        // m: window of the squeeze / shift smoothing
constexpr double kTangentHalf = 1.5;   // m: half-window of the smoothed tangent
constexpr double kMinSqueeze = 0.02;   // a formation is never squeezed below this factor
constexpr double kMaxStretch = 8.0;    // ... nor stretched beyond this
constexpr double kSqueezeAhead = 4.5;  // m: a squeeze reaches this far back up the route
constexpr double kStretchSlope = 0.8;  // largest change of the stretch per along half-extent

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

Vec2 unit_or(Vec2 v, Vec2 fallback) {
  const double l = length(v);
  return l > 1e-12 ? v / l : fallback;
}

// Point at arc length s on a polyline (clamped to its ends).
Vec2 point_at(const std::vector<Vec2>& pts, const std::vector<double>& cum, double s) {
  if (s <= 0) return pts.front();
  if (s >= cum.back()) return pts.back();
  const size_t k = static_cast<size_t>(std::upper_bound(cum.begin(), cum.end(), s) - cum.begin());
  const size_t a = k - 1;
  const double len = cum[k] - cum[a];
  return len > 0 ? pts[a] + (pts[k] - pts[a]) * ((s - cum[a]) / len) : pts[a];
}

// Moving window minimum (over half_min samples behind and ahead_min ahead; ahead_min < 0: as
// many as behind) then moving average over +-half_mean samples.
std::vector<double> min_then_mean(const std::vector<double>& v, int half_min, int half_mean,
                                  int ahead_min = -1) {
  const int n = static_cast<int>(v.size());
  if (ahead_min < 0) ahead_min = half_min;
  std::vector<double> m(n), out(n);
  for (int k = 0; k < n; ++k) {
    double x = v[k];
    for (int j = std::max(0, k - half_min); j <= std::min(n - 1, k + ahead_min); ++j)
      x = std::min(x, v[j]);
    m[k] = x;
  }
  for (int k = 0; k < n; ++k) {
    double sum = 0;
    int cnt = 0;
    for (int j = std::max(0, k - half_mean); j <= std::min(n - 1, k + half_mean); ++j, ++cnt)
      sum += m[j];
    out[k] = sum / cnt;
  }
  return out;
}

// Lanes round posts. The room between walls comes from the mesh without the posts (the
// formation's squeeze and shift are computed from it as in a scene without posts); each post
// near a sample (its circle, widened by the agent radius, up to kPostAhead m ahead of the
// sample's cross line or kPostBehind * ds behind it) blocks the band it covers across the
// route, widened by the agent radius twice (centres, then the targets' margin): the formation
// parts 2 m before a post and closes up just after it. At a sample with posts the formation's
// window is the span about its axis, within the walls, whose free length is the formation's width
// there: it widens by what the posts take, so the crowd's density stays as it was, and splits into
// the lanes between the posts. Only where the walls leave less room is it squeezed.
constexpr double kPostAhead = 2.0;   // m: a post's band starts this far before its circle
constexpr double kPostBehind = 1.0;  // x ds: ... and ends this far after it (a sample
                                     // apart: a target between two samples never meets it)

// The bands (lateral, left +, sorted) that the posts near sample k block within [wlo, whi].
void post_bands(const std::vector<NavPost>& posts, const GroupRoute& r, int k, double radius,
                double wlo, double whi, std::vector<std::pair<double, double>>* bands) {
  bands->clear();
  const Vec2 t = r.t[k], nrm{-t.y, t.x};
  for (const NavPost& p : posts) {
    const Vec2 d = p.centre - r.p[k];
    const double a = dot(d, t);  // how far the post is ahead of the sample, m
    if (a >= p.radius + radius + kPostAhead || -a >= p.radius + radius + kPostBehind * r.ds)
      continue;
    const double c = dot(d, nrm), half = p.radius + 2 * radius;
    if (c + half > wlo && c - half < whi) bands->push_back({c - half, c + half});
  }
  std::sort(bands->begin(), bands->end());
}

// [wlo, whi] minus the bands.
void free_intervals(const std::vector<std::pair<double, double>>& bands, double wlo, double whi,
                    std::vector<std::pair<double, double>>* out) {
  out->clear();
  double at = wlo;
  for (const auto& [b0, b1] : bands) {
    if (b0 > at) out->push_back({at, std::min(b0, whi)});
    at = std::max(at, b1);
    if (at >= whi) break;
  }
  if (at < whi) out->push_back({at, whi});
}

}  // namespace

std::shared_ptr<const GroupRoute> plan_group_route(const NavMesh& nav, const RouteInput& in,
                                                   NavRoute* route_out, std::string* note) {
  note->clear();
  if (!nav.ready() || !is_finite(in.start) || !is_finite(in.end)) return nullptr;
  if (length(in.end - in.start) < 0.5) return nullptr;  // in place: nothing to route
  NavRoute route;
  if (Status st = nav.route(in.start, in.end, &route); !st) {
    *note = "no route: " + st.message() + "; the group walks straight";
    return nullptr;
  }
  *note = route.note;
  const double len = route.length;
  if (!(len > 1e-6)) {
    *route_out = route;
    return nullptr;
  }
  auto r = std::make_shared<GroupRoute>();
  r->length = len;
  r->end = route.points.back();
  const bool with_posts = !nav.posts().empty();
  const int n = static_cast<int>(std::ceil(len / kSampleStep)) + 1;
  r->ds = len / (n - 1);
  std::vector<double> cum(route.points.size(), 0.0);
  for (size_t k = 1; k < cum.size(); ++k)
    cum[k] = cum[k - 1] + length(route.points[k] - route.points[k - 1]);
  r->p.resize(n);
  r->t.resize(n);
  for (int k = 0; k < n; ++k) r->p[k] = point_at(route.points, cum, k * r->ds);
  const Vec2 first_dir = unit_or(route.points[1] - route.points[0], {1, 0});
  for (int k = 0; k < n; ++k) {
    const double s = k * r->ds;
    r->t[k] = unit_or(point_at(route.points, cum, s + kTangentHalf) -
                          point_at(route.points, cum, s - kTangentHalf),
                      k > 0 ? r->t[k - 1] : first_dir);
  }
  r->t0 = r->t[0];

  // Formation extents in the start frame.
  double across = in.agent_radius, along = in.agent_radius;
  for (const Vec2& d : in.offsets) {
    across = std::max(across, std::fabs(cross(r->t0, d)));
    along = std::max(along, std::fabs(dot(r->t0, d)));
  }
  r->half_width = across;

  // Free room across the route, then the squeeze (and shift) that fits the formation in it.
  // With posts: the room between the walls (the posts come in as lanes below).
  const std::vector<CorridorSample> cs =
      with_posts ? nav.wall_corridor(route.points, r->ds, 2 * across + 1)
                 : nav.corridor(route.points, r->ds, 2 * across + 1);
  std::vector<double> left(n, 0.0), right(n, 0.0);
  std::vector<char> have(n, 0);
  for (const CorridorSample& c : cs) {
    const int k = std::clamp(static_cast<int>(std::lround(c.s / r->ds)), 0, n - 1);
    if (have[k]) continue;
    have[k] = 1;
    left[k] = c.left;
    right[k] = c.right;
  }
  for (int k = 1; k < n; ++k)
    if (!have[k] && have[k - 1]) left[k] = left[k - 1], right[k] = right[k - 1], have[k] = 1;
  std::vector<double> sq(n), sh(n);
  double narrowest = 1e300;
  bool squeezed = false;
  for (int k = 0; k < n; ++k) {
    const double room = left[k] + right[k];
    narrowest = std::min(narrowest, room + 2 * in.agent_radius);
    // Targets keep one more radius off the walls where the formation must give way (the
    // corridor is only sampled every ds, and the frame turns smoothly round corners).
    const double margin = std::min(in.agent_radius, 0.25 * room);
    const double c = std::clamp((room - 2 * margin) / (2 * across), kMinSqueeze, 1.0);
    squeezed = squeezed || c < 0.999;
    sq[k] = c;
    const double lo = -right[k] + margin + c * across, hi = left[k] - margin - c * across;
    sh[k] = lo <= hi ? std::clamp(0.0, lo, hi) : 0.5 * (lo + hi);
  }
  // Posts near the route: the lanes between them at each sample they touch (none elsewhere),
  // and the narrowest free width for bodies summed over the lanes.
  std::vector<NavPost> posts;
  std::vector<char> post_at(n, 0);
  std::vector<std::vector<std::pair<double, double>>> lanes_at(n);
  std::vector<std::pair<double, double>> bands;
  if (with_posts) {
    Vec2 lo = route.points.front(), hi = lo;
    for (const Vec2& q : route.points) {
      lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)};
      hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
    }
    for (const NavPost& p : nav.posts()) {
      const double m = 2 * across + 1 + p.radius + 2 * in.agent_radius + r->ds;
      if (p.centre.x >= lo.x - m && p.centre.x <= hi.x + m && p.centre.y >= lo.y - m &&
          p.centre.y <= hi.y + m)
        posts.push_back(p);
    }
    narrowest = 1e300;
    for (int k = 0; k < n; ++k) {
      const double room = left[k] + right[k];
      const double margin = std::min(in.agent_radius, 0.25 * room);
      post_bands(posts, *r, k, in.agent_radius, -right[k] + margin, left[k] - margin, &bands);
      std::vector<std::pair<double, double>> lanes;
      free_intervals(bands, -right[k] + margin, left[k] - margin, &lanes);
      double bodies = 0;
      for (const auto& [a, b] : lanes) bodies += b - a + 2 * margin;
      narrowest = std::min(narrowest, bodies);
      post_at[k] = !bands.empty();
      squeezed = squeezed || post_at[k];
      if (post_at[k]) lanes_at[k] = std::move(lanes);
    }
  }
  r->min_width = narrowest;
  *route_out = route;
  const bool straight = route.points.size() == 2;
  if (straight && !squeezed && !route.end_moved && route.reachable) return nullptr;

  const int hs = std::max(1, static_cast<int>(std::lround(kSmooth / r->ds)));
  r->squeeze =
      min_then_mean(sq, hs, hs, std::max(1, static_cast<int>(std::lround(kSqueezeAhead / r->ds))));
  {
    std::vector<double> m(n);
    for (int k = 0; k < n; ++k) {
      double sum = 0;
      int cnt = 0;
      for (int j = std::max(0, k - hs); j <= std::min(n - 1, k + hs); ++j, ++cnt) sum += sh[j];
      m[k] = sum / cnt;
    }
    r->shift = std::move(m);
  }
  if (with_posts) {
    r->lanes = true;
    r->lane_first.assign(1, 0);
    r->lane_free.assign(n, 0.0);
    for (int k = 0; k < n; ++k) {
      const double c = r->squeeze[k], mid = r->shift[k];
      if (!post_at[k]) {  // the formation as without posts
        r->lane_lo.push_back(mid - c * across);
        r->lane_hi.push_back(mid + c * across);
        r->lane_free[k] = 2 * c * across;
        r->lane_first.push_back(static_cast<int>(r->lane_lo.size()));
        continue;
      }
      const std::vector<std::pair<double, double>>& lanes = lanes_at[k];
      // The window [mid - w, mid + w] whose free length is the formation's width 2 c across.
      auto free_in = [&](double w) {
        double f = 0;
        for (const auto& [a, b] : lanes)
          f += std::max(0.0, std::min(b, mid + w) - std::max(a, mid - w));
        return f;
      };
      const double want = 2 * c * across;
      const double margin = std::min(in.agent_radius, 0.25 * (left[k] + right[k]));
      double w = std::max(std::fabs(-right[k] + margin - mid), std::fabs(left[k] - margin - mid));
      if (free_in(w) > want) {
        double a = 0, b = w;
        for (int it = 0; it < 40; ++it) {
          const double m = 0.5 * (a + b);
          (free_in(m) >= want ? b : a) = m;
        }
        w = b;
      }
      double f = 0;
      for (const auto& [a, b] : lanes) {
        const double x0 = std::max(a, mid - w), x1 = std::min(b, mid + w);
        if (x1 <= x0) continue;
        r->lane_lo.push_back(x0);
        r->lane_hi.push_back(x1);
        f += x1 - x0;
      }
      if (static_cast<int>(r->lane_lo.size()) == r->lane_first.back()) {  // posts everywhere
        r->lane_lo.push_back(mid);
        r->lane_hi.push_back(mid);
      }
      r->lane_first.push_back(static_cast<int>(r->lane_lo.size()));
      r->lane_free[k] = f;
      r->squeeze[k] = std::clamp(f / (2 * across), kMinSqueeze, 1.0);
    }
  }
  // Stretch of a formation centred at s: the inverse of the tightest squeeze its body meets.
  const int ha = std::max(1, static_cast<int>(std::lround(along / r->ds)));
  {
    std::vector<double> inv(n);
    for (int k = 0; k < n; ++k) inv[k] = r->squeeze[k];
    const std::vector<double> mins = min_then_mean(inv, ha, std::max(1, ha / 2));
    r->stretch.resize(n);
    for (int k = 0; k < n; ++k) r->stretch[k] = std::clamp(1.0 / mins[k], 1.0, kMaxStretch);
    // The stretch changes by at most kStretchSlope per along half-extent of the centre's
    // travel (raised, never lowered, to meet that): once the group moves, an agent's arc length
    // s_c + along * k gains at least 1 - kStretchSlope of what the centre gains, so no target
    // stands still or walks back while the column forms or re-forms.
    const double delta = kStretchSlope * r->ds / along;
    for (int k = 1; k < n; ++k) r->stretch[k] = std::max(r->stretch[k], r->stretch[k - 1] - delta);
    for (int k = n - 2; k >= 0; --k)
      r->stretch[k] = std::max(r->stretch[k], r->stretch[k + 1] - delta);
  }
  r->end_blend = std::min(len, std::max(2.0, along));

  // Progress timing from the commanded mean track, projected on start -> end.
  const Vec2 dir = in.end - in.start;
  const double l2 = length_sq(dir);
  r->progress.resize(in.mean_track.size());
  double run = 0;
  for (size_t i = 0; i < in.mean_track.size(); ++i) {
    const double f = l2 > 0 ? std::clamp(dot(in.mean_track[i] - in.start, dir) / l2, 0.0, 1.0) : 1;
    run = std::max(run, f);
    r->progress[i] = run;
  }
  if (!r->progress.empty()) r->progress.back() = 1;
  return r;
}

RoutePose route_pose(const GroupRoute& r, int i, double w) {
  const int last = static_cast<int>(r.progress.size()) - 1;
  double prog = 1;
  if (last >= 0) {
    const int i0 = std::clamp(i, 0, last), i1 = std::min(i0 + 1, last);
    prog = r.progress[i0] * (1 - w) + r.progress[i1] * w;
  }
  RoutePose q;
  q.centre = prog * r.length;
  q.stretch = route_sample(r, r.stretch, q.centre / r.ds);
  q.end_weight =
      r.end_blend > 0 ? smoothstep((q.centre - (r.length - r.end_blend)) / r.end_blend) : 1.0;
  return q;
}

}  // namespace sim::detail
