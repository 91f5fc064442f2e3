// crowd_internal.h - private pieces of the crowd simulator shared by crowd.cpp, orca.cpp,
// assign.cpp and grid.cpp. Not installed; not part of the public API.
//
// [SECTION] ORCA half-planes and the 2-D / 3-D linear programs (orca.cpp)
// [SECTION] Static obstacle edges (orca.cpp)
// [SECTION] Neighbour-search filters (header; vector copies in filter.cpp)
// [SECTION] Exact few-sink transport (assign.cpp)
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "sim/types.h"

namespace sim::detail {

// [SECTION] ORCA half-planes and the 2-D / 3-D linear programs ------------------------------

/// A directed line; the permitted half-plane is to its left (as in RVO2).
struct OrcaLine {
  Vec2 point;
  Vec2 direction;  ///< unit length
};

/// Where linear_program2 starts without direction_opt: pref, clamped to the speed disc. If the
/// start satisfies every line, it is the result.
inline Vec2 lp2_start(Vec2 pref, double radius) {
  if (dot(pref, pref) > radius * radius) {
    const double l = std::sqrt(dot(pref, pref));
    return pref / l * radius;  // l > radius > 0 here
  }
  return pref;
}
/// Smallest change of `pref` (or, with direction_opt, the point furthest along `pref`) inside
/// the speed disc `radius` satisfying lines[0..n). Returns n on success, else the index of the
/// first line that made it infeasible (`result` then holds the best point before that line).
int linear_program2(const OrcaLine* lines, int n, double radius, Vec2 pref, bool direction_opt,
                    Vec2* result);
/// linear_program2 without direction_opt for four agents at once (one per lane of a vector):
/// lane k solves lines[k][0..n[k]) from start[k] (lp2_start(pref[k], radius)) and writes what
/// linear_program2 would, bit for bit: the result to result[k] and the returned index to
/// fail[k]. Lanes with n[k] = 0 return start[k]. n[k] <= kLp2x4MaxLines.
constexpr int kLp2x4MaxLines = 32;
void linear_program2_x4(const OrcaLine* const lines[4], const int n[4], double radius,
                        const Vec2 pref[4], const Vec2 start[4], Vec2 result[4], int fail[4]);
/// RVO2's 3-D fallback: minimises the maximum violation of the agent lines [begin, n), keeping
/// the first `num_obst` (obstacle) lines hard. `scratch` needs room for n lines.
void linear_program3(const OrcaLine* lines, int n, int num_obst, int begin, double radius,
                     Vec2* result, OrcaLine* scratch);

/// ORCA half-plane induced by one neighbour (relative position / velocity of the neighbour
/// with respect to the agent; both agents take half of the avoidance).
OrcaLine agent_orca_line(Vec2 vel, Vec2 rel_pos, Vec2 rel_vel, double combined_radius,
                         double inv_time_horizon, double inv_dt);

/// The same half-planes for n neighbours at once, branch-free over structure-of-arrays input
/// so the compiler vectorises it (the scalar agent_orca_line is the reference; tests compare
/// them). rp* / rv*: neighbour position / velocity relative to the agent; ov*: the agent's own
/// velocity (per line, so lines of several agents go in one call). Writes n lines, and in
/// viol[k] 1 if (sx[k], sy[k]) (the agent's lp2_start) violates line k by the test
/// linear_program2 makes, else 0.
void agent_orca_lines(const double* rpx, const double* rpy, const double* rvx, const double* rvy,
                      const double* ovx, const double* ovy, const double* sx, const double* sy,
                      int n, double combined_radius, double inv_time_horizon, double inv_dt,
                      OrcaLine* out, double* viol);

// [SECTION] Static obstacle edges -------------------------------------------------------------

/// Obstacle vertices as in RVO2: each vertex knows its successor along the polygon (CCW), the
/// unit direction to it and whether the polygon is convex at the vertex.
struct ObstacleVertex {
  Vec2 point;
  Vec2 unit_dir;
  int next = 0;
  int prev = 0;
  bool convex = true;
};

/// Adds the obstacle ORCA lines (RVO2 algorithm) for edges `edges` (vertex indices, each edge
/// vertex -> next, sorted by distance) to `lines`; returns the new line count.
int obstacle_orca_lines(const std::vector<ObstacleVertex>& verts, const int* edges, int num_edges,
                        Vec2 pos, Vec2 vel, double radius, double inv_time_horizon_obst,
                        OrcaLine* lines, int num_lines);

/// Squared distance from p to segment ab.
double dist_sq_point_segment(Vec2 a, Vec2 b, Vec2 p);

// [SECTION] Neighbour-search filters ----------------------------------------------

/// Counts of a filter's three outputs (in the order of its output arguments).
struct FilterCounts {
  std::uint32_t a, b, c;
};
/// The outputs of a kept list's filter (below), one candidate j at squared distance d at a time.
struct ListSplit {
  double contact_sq, keep_sq;
  std::uint32_t self;
  std::uint32_t *ct, *cj;
  double* cd;
  std::uint32_t* out;
  std::uint32_t nc = 0, nr = 0, no = 0;
  void put(std::uint32_t j, double d) {
    ct[nc] = j;
    nc += (d < contact_sq) & (j > self);
    const bool in = d < keep_sq;
    cj[nr] = j;
    cd[nr] = d;
    nr += in;
    out[no] = j;
    no += !in;
  }
};
/// Splits a kept candidate list by squared distance d to p (positions by id): ct gets the ids
/// with d < contact_sq and id > self, cj / cd the (id, d) with d < keep_sq, out the other ids;
/// each output in list order. Each output may be written up to 3 entries past its count.
inline FilterCounts filter_list_scalar(const std::uint32_t* list, std::uint32_t len,
                                       const Vec2* pos, Vec2 p, double contact_sq, double keep_sq,
                                       std::uint32_t self, std::uint32_t* ct, std::uint32_t* cj,
                                       double* cd, std::uint32_t* out) {
  ListSplit s{contact_sq, keep_sq, self, ct, cj, cd, out};
  for (std::uint32_t t = 0; t < len; ++t) {
    const std::uint32_t j = list[t];
    const double ex = pos[j].x - p.x, ey = pos[j].y - p.y;
    s.put(j, ex * ex + ey * ey);
  }
  return {s.nc, s.nr, s.no};
}
/// The two halves of filter_list_scalar, for a list whose first entries are the agent's previous
/// neighbours (their distances bound the search): list_dist_scalar writes the squared distance
/// of every entry to dd (the same values the filters compute); split_list_scalar then splits
/// the list by them exactly as filter_list_scalar would. dd needs room for len rounded up to 4.
inline void list_dist_scalar(const std::uint32_t* list, std::uint32_t len, const Vec2* pos, Vec2 p,
                             double* dd) {
  for (std::uint32_t t = 0; t < len; ++t) {
    const double ex = pos[list[t]].x - p.x, ey = pos[list[t]].y - p.y;
    dd[t] = ex * ex + ey * ey;
  }
}
inline FilterCounts split_list_scalar(const std::uint32_t* list, const double* dd,
                                      std::uint32_t len, double contact_sq, double keep_sq,
                                      std::uint32_t self, std::uint32_t* ct, std::uint32_t* cj,
                                      double* cd, std::uint32_t* out) {
  ListSplit s{contact_sq, keep_sq, self, ct, cj, cd, out};
  for (std::uint32_t t = 0; t < len; ++t) s.put(list[t], dd[t]);
  return {s.nc, s.nr, s.no};
}
/// The same over a candidate block (structure of arrays): ct as above, cj / cd the (id, d)
/// with d < keep_sq and id != self, vl the ids with keep_sq <= d < list_sq and id != self (with
/// cj, everything a rebuilt list holds).
inline FilterCounts filter_block_scalar(const double* bx, const double* by,
                                        const std::uint32_t* bid, std::uint32_t n, Vec2 p,
                                        double contact_sq, double keep_sq, double list_sq,
                                        std::uint32_t self, std::uint32_t* ct, std::uint32_t* cj,
                                        double* cd, std::uint32_t* vl) {
  std::uint32_t nc = 0, nr = 0, nl = 0;
  for (std::uint32_t t = 0; t < n; ++t) {
    const double ex = bx[t] - p.x, ey = by[t] - p.y;
    const double d = ex * ex + ey * ey;
    const std::uint32_t j = bid[t];
    ct[nc] = j;
    nc += (d < contact_sq) & (j > self);
    cj[nr] = j;
    cd[nr] = d;
    nr += (d < keep_sq) & (j != self);
    vl[nl] = j;
    nl += (d < list_sq) & !(d < keep_sq) & (j != self);
  }
  return {nc, nr, nl};
}
/// Inputs of the half-plane batch for n <= 64 neighbours (ids j, squared distances d): their
/// position and velocity relative to the agent's (p, v), v itself and the agent's LP start s
/// (once per line). Returns the mask of the
/// neighbours with d < 1e-18 (coincident: the caller replaces their relative position). Vector
/// copies write and read up to n rounded up to 4 entries (j there must be valid ids).
inline std::uint64_t neighbor_rel_scalar(const int* j, const double* d, int n, const Vec2* pos,
                                         const Vec2* vel, Vec2 p, Vec2 v, Vec2 s, double* rpx,
                                         double* rpy, double* rvx, double* rvy, double* ovx,
                                         double* ovy, double* sx, double* sy) {
  std::uint64_t coincident = 0;
  for (int k = 0; k < n; ++k) {
    rpx[k] = pos[j[k]].x - p.x;
    rpy[k] = pos[j[k]].y - p.y;
    rvx[k] = v.x - vel[j[k]].x;
    rvy[k] = v.y - vel[j[k]].y;
    ovx[k] = v.x;
    ovy[k] = v.y;
    sx[k] = s.x;
    sy[k] = s.y;
    coincident |= static_cast<std::uint64_t>(d[k] < 1e-18) << k;
  }
  return coincident;
}
/// Largest squared distance from p to the agents ids[0..n) (0 for n = 0). Vector copies read
/// ids up to n rounded up to 4 (valid ids there).
inline double max_dist_sq_scalar(const int* ids, int n, const Vec2* pos, Vec2 p) {
  double m = 0;
  for (int k = 0; k < n; ++k) {
    const double ex = pos[ids[k]].x - p.x, ey = pos[ids[k]].y - p.y;
    m = std::max(m, ex * ex + ey * ey);
  }
  return m;
}
struct FilterKernels {
  decltype(&filter_list_scalar) list;
  decltype(&filter_block_scalar) block;
  decltype(&neighbor_rel_scalar) rel;
  decltype(&max_dist_sq_scalar) bound;
  decltype(&list_dist_scalar) list_dist;
  decltype(&split_list_scalar) split_list;
};
/// The fastest kernels this CPU runs (AVX2 where present, else the scalar ones); chosen once.
/// Every kernel writes the same values as the scalar reference.
const FilterKernels& filter_kernels();
/// Whether filter_kernels() are the vector copies, i.e. the CPU has AVX2 (also what selects
/// linear_program2_x4's vector copy; tests say when they compare scalar only).
bool filter_kernels_vectorised();

// [SECTION] Exact few-sink transport ---------------------------------------------------------

/// Minimum-cost assignment of n items to g sinks with capacities caps (sum caps == n).
/// cost is n x g row-major. Exact (successive shortest paths over the sink graph with
/// potentials). Returns the sink of each item. Deterministic.
std::vector<int> min_cost_assignment(const std::vector<double>& cost, int n, int g,
                                     const std::vector<int>& caps);

/// Counts proportional to weights (largest remainder; ties to the lower index); sum == n.
/// Non-finite or negative weights count as 0; all-zero weights are treated as equal.
std::vector<int> proportional_counts(const std::vector<double>& weights, int n);

}  // namespace sim::detail
