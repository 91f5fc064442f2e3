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

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define SIM_HAVE_AVX2_LP 1
#endif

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
// Unit directions of the two tangents from an agent at `rel` (relative to a vertex, |rel|^2 =
// dist_sq > radius_sq) to the disc of `radius` about that vertex: the left leg and the right leg
// of the velocity obstacle of an obstacle vertex (van den Berg, Guy, Lin and Manocha,
// "Reciprocal n-body collision avoidance", ISRR 2009; their RVO2 library).
inline Vec2 left_tangent(Vec2 rel, double dist_sq, double radius, double radius_sq) {
  const double leg = std::sqrt(dist_sq - radius_sq);
  return Vec2(rel.x * leg - rel.y * radius, rel.x * radius + rel.y * leg) / dist_sq;
}
inline Vec2 right_tangent(Vec2 rel, double dist_sq, double radius, double radius_sq) {
  const double leg = std::sqrt(dist_sq - radius_sq);
  return Vec2(rel.x * leg + rel.y * radius, -rel.x * radius + rel.y * leg) / dist_sq;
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

// Four linear_program2 calls in the lanes of one AVX2 vector. The scalar one spends most of its
// time on the mispredicted test of each line and on the sqrt / division latency of the 1-D
// programs; here a line is tested in all lanes at once (the branch on "any lane violates" is
// taken at the first lines and skipped at the later ones, so it is predicted), and the 1-D
// program runs for the lanes that need it in one pass. Every lane does the scalar program's
// operations in its order (no FMA: orca.cpp is built with -ffp-contract=off; min / max with
// the operands in the order that gives std::min / std::max), so the results are the same bits.
#ifdef SIM_HAVE_AVX2_LP
namespace {
__attribute__((target("avx2"))) void lp2_x4_avx2(const OrcaLine* const lines[4], const int n[4],
                                                 double radius, const Vec2 pref[4],
                                                 const Vec2 start[4], Vec2 result[4], int fail[4]) {
  const int nmax = std::max(std::max(n[0], n[1]), std::max(n[2], n[3]));
  alignas(32) double lx[kLp2x4MaxLines][4], ly[kLp2x4MaxLines][4];
  alignas(32) double ldx[kLp2x4MaxLines][4], ldy[kLp2x4MaxLines][4];
  // Structure of arrays: line i of the four lanes (one 32-byte line each, point then
  // direction) transposed in registers. (Stored as whole vectors: a vector load of four scalar
  // stores would wait for them to retire.) Lanes past their count read a padding line.
  static const OrcaLine kPad{{0, 0}, {1, 0}};
  static_assert(sizeof(OrcaLine) == 4 * sizeof(double), "OrcaLine is px py dx dy");
  for (int i = 0; i < nmax; ++i) {
    const __m256d a = _mm256_loadu_pd(&(i < n[0] ? lines[0][i] : kPad).point.x);
    const __m256d b = _mm256_loadu_pd(&(i < n[1] ? lines[1][i] : kPad).point.x);
    const __m256d c = _mm256_loadu_pd(&(i < n[2] ? lines[2][i] : kPad).point.x);
    const __m256d d = _mm256_loadu_pd(&(i < n[3] ? lines[3][i] : kPad).point.x);
    const __m256d t0 = _mm256_unpacklo_pd(a, b);  // px_a px_b dx_a dx_b
    const __m256d t1 = _mm256_unpackhi_pd(a, b);  // py_a py_b dy_a dy_b
    const __m256d t2 = _mm256_unpacklo_pd(c, d);
    const __m256d t3 = _mm256_unpackhi_pd(c, d);
    _mm256_store_pd(lx[i], _mm256_permute2f128_pd(t0, t2, 0x20));
    _mm256_store_pd(ldx[i], _mm256_permute2f128_pd(t0, t2, 0x31));
    _mm256_store_pd(ly[i], _mm256_permute2f128_pd(t1, t3, 0x20));
    _mm256_store_pd(ldy[i], _mm256_permute2f128_pd(t1, t3, 0x31));
  }
  __m256d rx = _mm256_setr_pd(start[0].x, start[1].x, start[2].x, start[3].x);
  __m256d ry = _mm256_setr_pd(start[0].y, start[1].y, start[2].y, start[3].y);
  const __m256d ox = _mm256_setr_pd(pref[0].x, pref[1].x, pref[2].x, pref[3].x);
  const __m256d oy = _mm256_setr_pd(pref[0].y, pref[1].y, pref[2].y, pref[3].y);
  const __m256d cnt = _mm256_setr_pd(n[0], n[1], n[2], n[3]);
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
  const __m256d inf = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  const __m256d eps = _mm256_set1_pd(kEps), r_sq = _mm256_set1_pd(radius * radius);
  const __m256d abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
  const __m256d sign =
      _mm256_castsi256_pd(_mm256_set1_epi64x(std::numeric_limits<long long>::min()));
  int done = 0;  // lanes that failed (4-bit mask)
  for (int k = 0; k < 4; ++k) fail[k] = n[k];
  for (int i = 0; i < nmax; ++i) {
    const __m256d px = _mm256_load_pd(lx[i]), py = _mm256_load_pd(ly[i]);
    const __m256d dx = _mm256_load_pd(ldx[i]), dy = _mm256_load_pd(ldy[i]);
    // det(direction, point - result) > 0, in lanes that still have line i.
    const __m256d dt = _mm256_sub_pd(_mm256_mul_pd(dx, _mm256_sub_pd(py, ry)),
                                     _mm256_mul_pd(dy, _mm256_sub_pd(px, rx)));
    const __m256d live = _mm256_cmp_pd(_mm256_set1_pd(i), cnt, _CMP_LT_OQ);
    const int viol =
        _mm256_movemask_pd(_mm256_and_pd(live, _mm256_cmp_pd(dt, zero, _CMP_GT_OQ))) & ~done;
    if (viol == 0) continue;
    // linear_program1 on line i.
    const __m256d dot_pd = _mm256_add_pd(_mm256_mul_pd(px, dx), _mm256_mul_pd(py, dy));
    const __m256d disc = _mm256_sub_pd(_mm256_add_pd(_mm256_mul_pd(dot_pd, dot_pd), r_sq),
                                       _mm256_add_pd(_mm256_mul_pd(px, px), _mm256_mul_pd(py, py)));
    __m256d bad = _mm256_cmp_pd(disc, zero, _CMP_LT_OQ);
    const __m256d sq = _mm256_sqrt_pd(_mm256_max_pd(disc, zero));  // (bad lanes: any value)
    const __m256d ndot = _mm256_xor_pd(dot_pd, sign);              // -dot_pd (0 - x would lose -0)
    __m256d tl = _mm256_sub_pd(ndot, sq), tr = _mm256_add_pd(ndot, sq);
    for (int k = 0; k < i; ++k) {
      const __m256d kx = _mm256_load_pd(lx[k]), ky = _mm256_load_pd(ly[k]);
      const __m256d kdx = _mm256_load_pd(ldx[k]), kdy = _mm256_load_pd(ldy[k]);
      const __m256d den = _mm256_sub_pd(_mm256_mul_pd(dx, kdy), _mm256_mul_pd(dy, kdx));
      const __m256d num = _mm256_sub_pd(_mm256_mul_pd(kdx, _mm256_sub_pd(py, ky)),
                                        _mm256_mul_pd(kdy, _mm256_sub_pd(px, kx)));
      const __m256d par = _mm256_cmp_pd(_mm256_and_pd(den, abs_mask), eps, _CMP_LE_OQ);
      bad = _mm256_or_pd(bad, _mm256_and_pd(par, _mm256_cmp_pd(num, zero, _CMP_LT_OQ)));
      const __m256d t = _mm256_div_pd(num, _mm256_blendv_pd(den, one, par));
      const __m256d den_pos = _mm256_cmp_pd(den, zero, _CMP_GE_OQ);
      // The end that t bounds gets + 0, the other + inf (as the scalar table).
      const __m256d off_r = _mm256_andnot_pd(_mm256_andnot_pd(par, den_pos), inf);
      const __m256d off_l =
          _mm256_andnot_pd(_mm256_andnot_pd(par, _mm256_cmp_pd(den, zero, _CMP_LT_OQ)), inf);
      tr = _mm256_min_pd(_mm256_add_pd(t, off_r), tr);  // std::min(tr, t + off_r)
      tl = _mm256_max_pd(_mm256_sub_pd(t, off_l), tl);  // std::max(tl, t - off_l)
    }
    bad = _mm256_or_pd(bad, _mm256_cmp_pd(tl, tr, _CMP_GT_OQ));
    const __m256d t = _mm256_add_pd(_mm256_mul_pd(dx, _mm256_sub_pd(ox, px)),
                                    _mm256_mul_pd(dy, _mm256_sub_pd(oy, py)));
    const __m256d tc = _mm256_min_pd(tr, _mm256_max_pd(tl, t));  // std::clamp(t, tl, tr)
    const __m256d nx = _mm256_add_pd(px, _mm256_mul_pd(dx, tc));
    const __m256d ny = _mm256_add_pd(py, _mm256_mul_pd(dy, tc));
    const int bad_m = _mm256_movemask_pd(bad);
    const int moved = viol & ~bad_m;
    const __m256d mv = _mm256_castsi256_pd(_mm256_setr_epi64x(
        -(moved & 1), -((moved >> 1) & 1), -((moved >> 2) & 1), -((moved >> 3) & 1)));
    rx = _mm256_blendv_pd(rx, nx, mv);
    ry = _mm256_blendv_pd(ry, ny, mv);
    const int failed = viol & bad_m;
    if (failed != 0) {
      for (int k = 0; k < 4; ++k) {
        if (failed & (1 << k)) fail[k] = i;
      }
      done |= failed;
    }
  }
  alignas(32) double out_x[4], out_y[4];
  _mm256_store_pd(out_x, rx);
  _mm256_store_pd(out_y, ry);
  for (int k = 0; k < 4; ++k) result[k] = {out_x[k], out_y[k]};
}
}  // namespace
#endif

void linear_program2_x4(const OrcaLine* const lines[4], const int n[4], double radius,
                        const Vec2 pref[4], const Vec2 start[4], Vec2 result[4], int fail[4]) {
#ifdef SIM_HAVE_AVX2_LP
  if (filter_kernels_vectorised()) {  // (the CPU has AVX2; checked once)
    lp2_x4_avx2(lines, n, radius, pref, start, result, fail);
    return;
  }
#endif
  (void)start;  // linear_program2 starts from lp2_start(pref) itself
  for (int k = 0; k < 4; ++k) {
    fail[k] = linear_program2(lines[k], n[k], radius, pref[k], false, &result[k]);
  }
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
      left_leg = left_tangent(rel1, dist_sq1, radius, radius_sq);
      right_leg = right_tangent(rel1, dist_sq1, radius, radius_sq);
    } else if (s > 1 && dist_sq_line <= radius_sq) {
      if (!o2->convex) continue;
      o1 = o2;
      left_leg = left_tangent(rel2, dist_sq2, radius, radius_sq);
      right_leg = right_tangent(rel2, dist_sq2, radius, radius_sq);
    } else {
      if (o1->convex) {
        left_leg = left_tangent(rel1, dist_sq1, radius, radius_sq);
      } else {
        left_leg = o1->unit_dir * -1.0;  // left leg extends the cut-off line
      }
      if (o2->convex) {
        right_leg = right_tangent(rel2, dist_sq2, radius, radius_sq);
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
