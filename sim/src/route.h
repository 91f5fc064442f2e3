// route.h - internal: a commanded group's formation travelling along a route on the navigation
// mesh (used by crowd.cpp's command records). The formation is measured in the route's frame
// at the start (along / across the first direction of travel); as the group's centre moves
// along the route, each agent keeps its along / across place in that frame, bent round the
// route's corners. Where the corridor is narrower than the formation, across offsets are
// compressed to fit and along offsets stretched by the inverse factor (area, hence density,
// kept: a wide block files into a column); past the narrow part both relax back. Over the
// route's last metres the formation turns into the commanded end formation.
#pragma once
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "sim/nav.h"
#include "sim/types.h"

namespace sim::detail {

struct GroupRoute {
  double ds = 1.5;               // sample spacing along the route, m
  double length = 0;             // m
  std::vector<Vec2> p;           // route points at s = k ds (the last one at length)
  std::vector<Vec2> t;           // smoothed unit tangents there
  std::vector<double> squeeze;   // across factor of an agent at s, (0, 1]
  std::vector<double> shift;     // lateral shift of the formation's axis at s (left +), m
  std::vector<double> stretch;   // along factor of the formation whose centre is at s, >= 1
  std::vector<double> progress;  // per motion step: fraction of the route done, monotone [0, 1]
  Vec2 t0{1, 0};                 // direction of travel at the start (frame of the offsets)
  Vec2 end;                      // route end (commanded end or the nearest reachable point)
  double half_width = 0;         // formation half-width across t0, m
  double end_blend = 0;          // m before the end over which the end formation takes over
  double min_width = 0;          // narrowest corridor for bodies along the route, m
  // Lanes (a scene with posts): per sample k the free intervals across the route of the
  // formation's window, lane_lo/hi[lane_first[k] .. lane_first[k + 1]) (lateral, left +, m),
  // free length lane_free[k]. An agent at `across` sits at free length
  // (across + half_width) / (2 half_width) * lane_free[k] from the window's right end.
  bool lanes = false;
  std::vector<int> lane_first;
  std::vector<double> lane_lo, lane_hi, lane_free;
};

struct RouteInput {
  Vec2 start, end;               // the group's mean at the start and end of the motion
  std::vector<Vec2> mean_track;  // the group's means per motion step (progress timing)
  std::vector<Vec2> offsets;     // its agents' offsets from the start mean, m
  double agent_radius = 0.3;     // m
};

/// Plans a group's route. Returns nullptr when the group need not be routed (it walks a
/// straight, wide-enough line, or barely moves); `info` gets the route, its figures and any
/// note (destination moved, unreachable, no route). Never throws.
std::shared_ptr<const GroupRoute> plan_group_route(const NavMesh& nav, const RouteInput& in,
                                                   NavRoute* route_out, std::string* note);

/// What route_place needs of the group's progress alone, the same for all of its agents:
/// the arc length of the group's centre, the formation's along factor there and the weight of
/// the end formation.
struct RoutePose {
  double centre = 0;      ///< arc length of the group's centre, m [0, length]
  double stretch = 1;     ///< along factor of the formation centred there, [1, 8]
  double end_weight = 0;  ///< weight of the commanded end formation, [0, 1]
};
/// The group's pose at motion step position (i, w) (step i, weight w toward i + 1).
RoutePose route_pose(const GroupRoute& r, int i, double w);
/// Value of the per-sample array v (of r's samples) at sample position x = s / ds: linear
/// between samples, clamped to the ends.
inline double route_sample(const GroupRoute& r, const std::vector<double>& v, double x) {
  const int n = static_cast<int>(r.p.size());
  x = std::clamp(x, 0.0, static_cast<double>(n - 1));
  const int k = std::min(static_cast<int>(x), n - 2);
  const double u = x - k;
  return v[k] * (1 - u) + v[k + 1] * u;
}
/// Lateral place (left +) of the formation's `across` at sample k of a route with lanes.
inline double lane_place(const GroupRoute& r, int k, double across) {
  const int b = r.lane_first[k], e = r.lane_first[k + 1];
  const double hw = std::max(r.half_width, 1e-9);
  double l = (across + hw) / (2 * hw) * r.lane_free[k];
  if (l <= 0 || b == e) return (b == e ? 0.0 : r.lane_lo[b]) + l;
  for (int j = b; j < e; ++j) {
    const double len = r.lane_hi[j] - r.lane_lo[j];
    if (l <= len || j + 1 == e) return r.lane_lo[j] + l;
    l -= len;
  }
  return 0;
}
/// Target of an agent whose formation offset (after the motion's affine map) is `f`, with the
/// group at pose `q` (from route_pose). Inline: the crowd step places every routed agent's
/// target with it.
inline Vec2 route_place(const GroupRoute& r, const RoutePose& q, Vec2 f) {
  const int n = static_cast<int>(r.p.size());
  const double along = dot(f, r.t0), across = cross(r.t0, f);
  const double si = q.centre + along * q.stretch;
  const double x = si / r.ds;  // sample position of the agent
  Vec2 p, t;
  if (si <= 0) {
    t = r.t[0];
    p = r.p[0] + t * si;
  } else if (si >= r.length) {
    t = r.t[n - 1];
    p = r.p[n - 1] + t * (si - r.length);
  } else {
    const int k = std::min(static_cast<int>(x), n - 2);
    const double u = x - k;
    p = r.p[k] * (1 - u) + r.p[k + 1] * u;
    t = r.t[k] * (1 - u) + r.t[k + 1] * u;
    const double l = length(t);
    t = l > 1e-12 ? t / l : r.t[k];
  }
  const Vec2 nrm{-t.y, t.x};
  double lat;
  if (r.lanes) {
    const double xc = std::clamp(x, 0.0, static_cast<double>(n - 1));
    const int k = std::min(static_cast<int>(xc), n - 2);
    const double u = xc - k;
    lat = lane_place(r, k, across) * (1 - u) + lane_place(r, k + 1, across) * u;
  } else {
    lat = route_sample(r, r.shift, x) + across * route_sample(r, r.squeeze, x);
  }
  Vec2 at = p + nrm * lat;
  const double beta = q.end_weight;
  if (beta > 0) at = at * (1 - beta) + (r.end + f) * beta;
  return at;
}

}  // namespace sim::detail
