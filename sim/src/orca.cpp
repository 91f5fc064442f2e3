// orca.cpp - Optimal Reciprocal Collision Avoidance: the half-planes induced by neighbours and
// static obstacles, and the linear programs that pick the new velocity. The algorithm follows
// RVO2 (van den Berg, Guy, Snape, Lin, Manocha: "Reciprocal n-body collision avoidance", 2011);
// this is an independent implementation in double precision over flat arrays.
//
// [SECTION] Linear programs
// [SECTION] Agent half-planes
// [SECTION] Obstacle half-planes
#include <algorithm>
#include <cmath>
#include <limits>

#include "crowd_internal.h"

namespace sim::detail {
namespace {
constexpr double kEps = 1e-9;

inline Vec2 normalize(Vec2 v) {
  const double l = length(v);
  return l > 0 ? v / l : Vec2(0, 0);
}
inline double det(Vec2 a, Vec2 b) {
  return cross(a, b);
}
inline Vec2 perp_left(Vec2 v) {
  return {-v.y, v.x};
}
}  // namespace

// [SECTION] Linear programs ------------------------------------------------------------------

// Optimises along line `line_no` subject to lines [0, line_no) and the speed disc.
static bool linear_program1(const OrcaLine* lines, int line_no, double radius, Vec2 opt,
                            bool direction_opt, Vec2* result) {
  const OrcaLine& ln = lines[line_no];
  const double dot_pd = dot(ln.point, ln.direction);
  const double discriminant = dot_pd * dot_pd + radius * radius - length_sq(ln.point);
  if (discriminant < 0) return false;  // the speed disc fully invalidates this line
  const double sqrt_disc = std::sqrt(discriminant);
  double t_left = -dot_pd - sqrt_disc;
  double t_right = -dot_pd + sqrt_disc;
  // Branch-free over the earlier lines (in a jam most tests are unpredictable): the interval
  // only shrinks and the parallel-line failure is sticky, so testing once after the loop gives
  // the same answer as RVO2's early returns.
  bool parallel_fail = false;
  for (int i = 0; i < line_no; ++i) {
    const double denominator = det(ln.direction, lines[i].direction);
    const double numerator = det(lines[i].direction, ln.point - lines[i].point);
    const bool parallel = std::fabs(denominator) <= kEps;
    parallel_fail |= parallel & (numerator < 0);  // (almost) parallel and on the wrong side
    const double t = numerator / (parallel ? 1.0 : denominator);
    // t bounds the right end (denominator >= 0) or the left end; the other end gets +-inf,
    // taken from a table (GCC turns a select of doubles into a branch, mispredicted here).
    static constexpr double kOff[2] = {std::numeric_limits<double>::infinity(), 0.0};
    t_right = std::min(t_right, t + kOff[!parallel & (denominator >= 0)]);
    t_left = std::max(t_left, t - kOff[!parallel & (denominator < 0)]);
  }
  if (parallel_fail || t_left > t_right) return false;
  if (direction_opt) {
    *result = ln.point + ln.direction * (dot(opt, ln.direction) > 0 ? t_right : t_left);
  } else {
    const double t = dot(ln.direction, opt - ln.point);
    *result = ln.point + ln.direction * std::clamp(t, t_left, t_right);
  }
  return true;
}

int linear_program2(const OrcaLine* lines, int n, double radius, Vec2 pref, bool direction_opt,
                    Vec2* result) {
  if (direction_opt) {
    *result = pref * radius;  // pref is a unit direction here
  } else {
    *result = lp2_start(pref, radius);
  }
  for (int i = 0; i < n; ++i) {
    if (det(lines[i].direction, lines[i].point - *result) > 0) {
      const Vec2 keep = *result;
      if (!linear_program1(lines, i, radius, pref, direction_opt, result)) {
        *result = keep;
        return i;
      }
    }
  }
  return n;
}

void linear_program3(const OrcaLine* lines, int n, int num_obst, int begin, double radius,
                     Vec2* result, OrcaLine* scratch) {
  double distance = 0;
  for (int i = begin; i < n; ++i) {
    if (det(lines[i].direction, lines[i].point - *result) <= distance) continue;
    // The result violates line i more than the current worst: re-solve on the projected lines.
    int m = 0;
    for (int j = 0; j < num_obst; ++j) scratch[m++] = lines[j];
    for (int j = num_obst; j < i; ++j) {
      OrcaLine line;
      const double determinant = det(lines[i].direction, lines[j].direction);
      if (std::fabs(determinant) <= kEps) {
        if (dot(lines[i].direction, lines[j].direction) > 0) continue;  // same direction
        line.point = (lines[i].point + lines[j].point) * 0.5;
      } else {
        line.point = lines[i].point +
                     lines[i].direction *
                         (det(lines[j].direction, lines[i].point - lines[j].point) / determinant);
      }
      line.direction = normalize(lines[j].direction - lines[i].direction);
      scratch[m++] = line;
    }
    const Vec2 keep = *result;
    if (linear_program2(scratch, m, radius, perp_left(lines[i].direction), true, result) < m) {
      *result = keep;  // floating-point failure; keep the previous (feasible) result
    }
    distance = det(lines[i].direction, lines[i].point - *result);
  }
}

// [SECTION] Agent half-planes ----------------------------------------------------------------

OrcaLine agent_orca_line(Vec2 vel, Vec2 rel_pos, Vec2 rel_vel, double combined_radius,
                         double inv_time_horizon, double inv_dt) {
  OrcaLine line;
  Vec2 u;
  const double dist_sq = length_sq(rel_pos);
  const double r_sq = combined_radius * combined_radius;
  if (dist_sq > r_sq) {
    const Vec2 w = rel_vel - rel_pos * inv_time_horizon;  // from cut-off centre to rel. velocity
    const double w_len_sq = length_sq(w);
    const double dot1 = dot(w, rel_pos);
    if (dot1 < 0 && dot1 * dot1 > r_sq * w_len_sq) {
      // Project on the cut-off circle.
      const double w_len = std::sqrt(w_len_sq);
      const Vec2 unit_w = w / w_len;
      line.direction = {unit_w.y, -unit_w.x};
      u = unit_w * (combined_radius * inv_time_horizon - w_len);
    } else {
      // Project on the legs.
      const double leg = std::sqrt(dist_sq - r_sq);
      if (det(rel_pos, w) > 0) {
        line.direction = Vec2(rel_pos.x * leg - rel_pos.y * combined_radius,
                              rel_pos.x * combined_radius + rel_pos.y * leg) /
                         dist_sq;
      } else {
        line.direction = Vec2(rel_pos.x * leg + rel_pos.y * combined_radius,
                              -rel_pos.x * combined_radius + rel_pos.y * leg) /
                         -dist_sq;
      }
      u = line.direction * dot(rel_vel, line.direction) - rel_vel;
    }
  } else {
    // Already overlapping: resolve within one time step.
    const Vec2 w = rel_vel - rel_pos * inv_dt;
    const double w_len = length(w);
    const Vec2 unit_w = w_len > 0 ? w / w_len : Vec2(1, 0);
    line.direction = {unit_w.y, -unit_w.x};
    u = unit_w * (combined_radius * inv_dt - w_len);
  }
  line.point = vel + u * 0.5;
  return line;
}

// AVX2 copy chosen at load time where the CPU has it (4 lanes instead of SSE2's 2; no FMA, so
// the results are the same bits on every machine).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SIM_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define SIM_VECTOR_CLONES
#endif
SIM_VECTOR_CLONES
void agent_orca_lines(const double* __restrict rpx, const double* __restrict rpy,
                      const double* __restrict rvx, const double* __restrict rvy,
                      const double* __restrict ovx, const double* __restrict ovy,
                      const double* __restrict sx, const double* __restrict sy, int n,
                      double combined_radius, double inv_th, double inv_dt, OrcaLine* out,
                      double* __restrict viol) {
  // The three cases of agent_orca_line: (A) projection on the cut-off circle and (C) overlap
  // share one form (w / |w|, scale s); (B) the legs. Both forms are computed and selected, so
  // the loop has no branches.
  constexpr int kBatch = 16;
  const double R = combined_radius, r_sq = R * R;
  for (int base = 0; base < n; base += kBatch) {
    const int m = std::min(kBatch, n - base);
    double dx[kBatch], dy[kBatch], px[kBatch], py[kBatch];
    double vf[kBatch];  // (doubles, like the rest: mixed widths stop the vectoriser)
    for (int k = 0; k < m; ++k) {
      const double ax = rpx[base + k], ay = rpy[base + k];
      const double vx = rvx[base + k], vy = rvy[base + k];
      const double dist_sq = ax * ax + ay * ay;
      const bool overlap = !(dist_sq > r_sq);
      const double wx = vx - ax * inv_th, wy = vy - ay * inv_th;
      const double wl2 = wx * wx + wy * wy;
      const double dot1 = wx * ax + wy * ay;
      const bool cutoff = (dot1 < 0) & (dot1 * dot1 > r_sq * wl2);
      // (A)/(C): the circle form.
      const double s = overlap ? inv_dt : inv_th;
      const double cx = overlap ? vx - ax * inv_dt : wx;
      const double cy = overlap ? vy - ay * inv_dt : wy;
      const double cl = std::sqrt(cx * cx + cy * cy);
      const bool cl_pos = cl > 1e-150;  // below: as 0 (the product below must not underflow)
      // One division for both reciprocals, 1 / cl and 1 / dist_sq (divisions are the slowest
      // part of this loop).
      const double cl1 = cl_pos ? cl : 1;
      const double dd1 = overlap ? 1.0 : dist_sq;
      const double r1 = 1 / (cl1 * dd1);
      const double inv_cl = r1 * dd1;
      const double ux = cl_pos ? cx * inv_cl : 1, uy = cl_pos ? cy * inv_cl : 0;
      const double a_dx = uy, a_dy = -ux;
      const double a_sc = R * s - (cl_pos ? cl : 0);
      const double a_ux = ux * a_sc, a_uy = uy * a_sc;
      // (B): the legs.
      const double leg_sq = dist_sq - r_sq;
      const double leg = std::sqrt(leg_sq > 0 ? leg_sq : 0.0);
      const double sg = (ax * wy - ay * wx) > 0 ? 1.0 : -1.0;
      const double f = sg * (r1 * cl1);
      const double b_dx = (ax * leg - sg * ay * R) * f;
      const double b_dy = (sg * ax * R + ay * leg) * f;
      const double proj = vx * b_dx + vy * b_dy;
      const double b_ux = b_dx * proj - vx, b_uy = b_dy * proj - vy;
      const bool circle = overlap | cutoff;
      dx[k] = circle ? a_dx : b_dx;
      dy[k] = circle ? a_dy : b_dy;
      px[k] = ovx[base + k] + 0.5 * (circle ? a_ux : b_ux);
      py[k] = ovy[base + k] + 0.5 * (circle ? a_uy : b_uy);
      // linear_program2's test: det(direction, point - start) > 0.
      vf[k] = dx[k] * (py[k] - sy[base + k]) - dy[k] * (px[k] - sx[base + k]) > 0 ? 1.0 : 0.0;
    }
    for (int k = 0; k < m; ++k) {
      out[base + k].direction = {dx[k], dy[k]};
      out[base + k].point = {px[k], py[k]};
      viol[base + k] = vf[k];
    }
  }
}

// [SECTION] Obstacle half-planes -------------------------------------------------------------

double dist_sq_point_segment(Vec2 a, Vec2 b, Vec2 p) {
  const Vec2 ab = b - a;
  const double l2 = length_sq(ab);
  const double r = l2 > 0 ? dot(p - a, ab) / l2 : 0;
  if (r < 0) return length_sq(p - a);
  if (r > 1) return length_sq(p - b);
  return length_sq(p - (a + ab * r));
}

int obstacle_orca_lines(const std::vector<ObstacleVertex>& verts, const int* edges, int num_edges,
                        Vec2 pos, Vec2 vel, double radius, double inv_th, OrcaLine* lines,
                        int num_lines) {
  const double radius_sq = radius * radius;
  for (int e = 0; e < num_edges; ++e) {
    const ObstacleVertex* o1 = &verts[edges[e]];
    const ObstacleVertex* o2 = &verts[o1->next];
    const Vec2 rel1 = o1->point - pos;
    const Vec2 rel2 = o2->point - pos;

    // Already covered by previous obstacle lines?
    bool covered = false;
    for (int j = 0; j < num_lines; ++j) {
      if (det(rel1 * inv_th - lines[j].point, lines[j].direction) - inv_th * radius >= -kEps &&
          det(rel2 * inv_th - lines[j].point, lines[j].direction) - inv_th * radius >= -kEps) {
        covered = true;
        break;
      }
    }
    if (covered) continue;

    const double dist_sq1 = length_sq(rel1);
    const double dist_sq2 = length_sq(rel2);
    const Vec2 obst_vec = o2->point - o1->point;
    const double ov_sq = length_sq(obst_vec);
    if (ov_sq <= 0) continue;
    const double s = dot(rel1 * -1.0, obst_vec) / ov_sq;
    const double dist_sq_line = length_sq(rel1 * -1.0 - obst_vec * s);

    OrcaLine line;
    if (s < 0 && dist_sq1 <= radius_sq) {
      // Collision with the left vertex; ignore if non-convex.
      if (o1->convex && dist_sq1 > 0) {
        line.point = {0, 0};
        line.direction = normalize(Vec2(-rel1.y, rel1.x));
        lines[num_lines++] = line;
      }
      continue;
    }
    if (s > 1 && dist_sq2 <= radius_sq) {
      // Collision with the right vertex; ignore if non-convex or handled by the next edge.
      if (o2->convex && dist_sq2 > 0 && det(rel2, o2->unit_dir) >= 0) {
        line.point = {0, 0};
        line.direction = normalize(Vec2(-rel2.y, rel2.x));
        lines[num_lines++] = line;
      }
      continue;
    }
    if (s >= 0 && s < 1 && dist_sq_line <= radius_sq) {
      // Collision with the segment.
      line.point = {0, 0};
      line.direction = o1->unit_dir * -1.0;
      lines[num_lines++] = line;
      continue;
    }

    // No collision: compute the legs (both may come from one vertex when viewed obliquely).
    Vec2 left_leg, right_leg;
    if (s < 0 && dist_sq_line <= radius_sq) {
      if (!o1->convex) continue;
      o2 = o1;
      const double leg1 = std::sqrt(dist_sq1 - radius_sq);
      left_leg = Vec2(rel1.x * leg1 - rel1.y * radius, rel1.x * radius + rel1.y * leg1) / dist_sq1;
      right_leg =
          Vec2(rel1.x * leg1 + rel1.y * radius, -rel1.x * radius + rel1.y * leg1) / dist_sq1;
    } else if (s > 1 && dist_sq_line <= radius_sq) {
      if (!o2->convex) continue;
      o1 = o2;
      const double leg2 = std::sqrt(dist_sq2 - radius_sq);
      left_leg = Vec2(rel2.x * leg2 - rel2.y * radius, rel2.x * radius + rel2.y * leg2) / dist_sq2;
      right_leg =
          Vec2(rel2.x * leg2 + rel2.y * radius, -rel2.x * radius + rel2.y * leg2) / dist_sq2;
    } else {
      if (o1->convex) {
        const double leg1 = std::sqrt(dist_sq1 - radius_sq);
        left_leg =
            Vec2(rel1.x * leg1 - rel1.y * radius, rel1.x * radius + rel1.y * leg1) / dist_sq1;
      } else {
        left_leg = o1->unit_dir * -1.0;  // left leg extends the cut-off line
      }
      if (o2->convex) {
        const double leg2 = std::sqrt(dist_sq2 - radius_sq);
        right_leg =
            Vec2(rel2.x * leg2 + rel2.y * radius, -rel2.x * radius + rel2.y * leg2) / dist_sq2;
      } else {
        right_leg = o1->unit_dir;  // right leg extends the cut-off line
      }
    }

    // Legs never point into the neighbouring edge at a convex vertex: use that edge instead,
    // and add no constraint if the velocity projects on such a "foreign" leg.
    const ObstacleVertex& left_neighbor = verts[o1->prev];
    bool left_foreign = false, right_foreign = false;
    if (o1->convex && det(left_leg, left_neighbor.unit_dir * -1.0) >= 0) {
      left_leg = left_neighbor.unit_dir * -1.0;
      left_foreign = true;
    }
    if (o2->convex && det(right_leg, o2->unit_dir) <= 0) {
      right_leg = o2->unit_dir;
      right_foreign = true;
    }

    const Vec2 left_cutoff = (o1->point - pos) * inv_th;
    const Vec2 right_cutoff = (o2->point - pos) * inv_th;
    const Vec2 cutoff_vec = right_cutoff - left_cutoff;
    const bool same = o1 == o2;
    const double cv_sq = length_sq(cutoff_vec);
    const double t = (same || cv_sq <= 0) ? 0.5 : dot(vel - left_cutoff, cutoff_vec) / cv_sq;
    const double t_left = dot(vel - left_cutoff, left_leg);
    const double t_right = dot(vel - right_cutoff, right_leg);

    if ((t < 0 && t_left < 0) || (same && t_left < 0 && t_right < 0)) {
      const Vec2 unit_w = normalize(vel - left_cutoff);
      line.direction = {unit_w.y, -unit_w.x};
      line.point = left_cutoff + unit_w * (radius * inv_th);
      lines[num_lines++] = line;
      continue;
    }
    if (t > 1 && t_right < 0) {
      const Vec2 unit_w = normalize(vel - right_cutoff);
      line.direction = {unit_w.y, -unit_w.x};
      line.point = right_cutoff + unit_w * (radius * inv_th);
      lines[num_lines++] = line;
      continue;
    }
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const double d_cut =
        (t < 0 || t > 1 || same) ? kInf : length_sq(vel - (left_cutoff + cutoff_vec * t));
    const double d_left = t_left < 0 ? kInf : length_sq(vel - (left_cutoff + left_leg * t_left));
    const double d_right =
        t_right < 0 ? kInf : length_sq(vel - (right_cutoff + right_leg * t_right));
    if (d_cut <= d_left && d_cut <= d_right) {
      line.direction = o1->unit_dir * -1.0;
      line.point = left_cutoff + perp_left(line.direction) * (radius * inv_th);
      lines[num_lines++] = line;
    } else if (d_left <= d_right) {
      if (left_foreign) continue;
      line.direction = left_leg;
      line.point = left_cutoff + perp_left(line.direction) * (radius * inv_th);
      lines[num_lines++] = line;
    } else {
      if (right_foreign) continue;
      line.direction = right_leg * -1.0;
      line.point = right_cutoff + perp_left(line.direction) * (radius * inv_th);
      lines[num_lines++] = line;
    }
  }
  return num_lines;
}

}  // namespace sim::detail
