// crowd.cpp - CrowdSim: crowd-motion synthesis (frame, assignment, affine targets, blending),
// preferred velocities, neighbour grid, ORCA steering and the hard obstacle constraint.
//
// [SECTION] State
// [SECTION] Motion validation and command records
// [SECTION] Targets and preferred velocities
// [SECTION] Neighbour grid (agents sorted by cell, order repaired every step)
// [SECTION] Obstacles (edge grid, hard position constraint)
// [SECTION] Step
// [SECTION] Public API
#include "sim/crowd.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "crowd_internal.h"
#include "route.h"

namespace sim {
using detail::ObstacleVertex;
using detail::OrcaLine;

namespace {
constexpr int kMaxObstNeighbors = 32;
constexpr int kMaxNeighborsCap = 64;
constexpr int kMaxLines = kMaxObstNeighbors + kMaxNeighborsCap;
constexpr int kCellsPerRange = 2;  // grid cell = (range + skin) / this (candidate block 5 x 5)
constexpr std::uint32_t kRankSortMax = 24;  // neighbour candidates sorted by rank up to this many
constexpr std::uint32_t kVectorFilterMin = 16;  // shorter candidate sets: the inline scalar filter
constexpr std::uint32_t kMaxList = 128;  // longest kept candidate list (longer: block search)
constexpr double kMinCovEig = 1e-4;      // local units^2: floor of a group's covariance eigenvalues
constexpr double kMaxAffineNorm = 50;    // cap of |A(u)| (Frobenius) against degenerate groups

// General 2x2 matrix (row-major).
struct M22 {
  double a = 1, b = 0, c = 0, d = 1;
  Vec2 mul(Vec2 v) const { return {a * v.x + b * v.y, c * v.x + d * v.y}; }
};
M22 mat_mul(const M22& p, const M22& q) {
  return {p.a * q.a + p.b * q.c, p.a * q.b + p.b * q.d, p.c * q.a + p.d * q.c,
          p.c * q.b + p.d * q.d};
}
// Eigenvalue-floored copy of a symmetric 2x2 matrix.
Mat2 floor_cov(const Mat2& m) {
  const double tr = m.xx + m.yy;
  const double diff = 0.5 * (m.xx - m.yy);
  const double r = std::sqrt(diff * diff + m.xy * m.xy);
  double l1 = 0.5 * tr + r, l2 = 0.5 * tr - r;
  if (l2 >= kMinCovEig) return m;
  l1 = std::max(l1, kMinCovEig);
  l2 = std::max(l2, kMinCovEig);
  // Eigenvector of l1.
  double ex = m.xy, ey = (0.5 * tr + r) - m.xx;
  if (std::fabs(ex) + std::fabs(ey) < 1e-300) {
    ex = m.xx >= m.yy ? 1 : 0;
    ey = m.xx >= m.yy ? 0 : 1;
  }
  const double n = std::sqrt(ex * ex + ey * ey);
  ex /= n;
  ey /= n;
  Mat2 o;
  o.xx = l1 * ex * ex + l2 * ey * ey;
  o.xy = (l1 - l2) * ex * ey;
  o.yy = l1 * ey * ey + l2 * ex * ex;
  return o;
}
// Symmetric square root of an SPD 2x2 matrix: (C + sqrt(det) I) / sqrt(tr + 2 sqrt(det)).
M22 sqrtm(const Mat2& m) {
  const double s = std::sqrt(std::max(0.0, m.det()));
  const double t = std::sqrt(std::max(1e-300, m.trace() + 2 * s));
  return {(m.xx + s) / t, m.xy / t, m.xy / t, (m.yy + s) / t};
}
M22 inverse(const M22& m) {
  const double det = m.a * m.d - m.b * m.c;
  return {m.d / det, -m.b / det, -m.c / det, m.a / det};
}

inline double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

inline std::uint64_t mix64(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

// Sort key of a grid cell: row-major (y, then x), signed coordinates mapped to unsigned order.
inline std::uint64_t cell_key(std::int32_t cx, std::int32_t cy) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(cy) ^ 0x80000000u) << 32) |
         (static_cast<std::uint32_t>(cx) ^ 0x80000000u);
}
// c ? a : b without a branch (GCC turns the plain forms into jumps, which mispredict here).
inline std::uint32_t select_u32(bool c, std::uint32_t a, std::uint32_t b) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  std::uint32_t r = b;
  asm("test %b1, %b1\n\tcmovnz %2, %0" : "+r"(r) : "q"(c), "r"(a) : "cc");
  return r;
#else
  return c ? a : b;
#endif
}
// dst[0..n) = src[0..n) for n a multiple of 4, in 16-byte moves (a plain loop becomes a
// memcpy call, whose start-up costs more than the copy of a neighbour slot).
inline void copy_id_groups(int* dst, const std::uint32_t* src, int n) {
#if defined(__SSE2__)
  for (int k = 0; k < n; k += 4) {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst + k),
                     _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + k)));
  }
#else
  for (int k = 0; k < n; ++k) dst[k] = static_cast<int>(src[k]);
#endif
}

inline std::int32_t cell_coord(double v, double inv_cell) {
  // floor() without the library call (x86-64's baseline has no rounding instruction).
  const double c = std::clamp(v * inv_cell, -1.0e9, 1.0e9);  // NaN cannot occur (finite pos)
  const auto t = static_cast<std::int32_t>(c);
  return t - (static_cast<double>(t) > c ? 1 : 0);
}
}  // namespace

// [SECTION] State -------------------------------------------------------------------------------

struct CrowdSim::Impl {
  // Precomputed per-group tracks of a command: world means and affine maps per motion step.
  struct GroupTrack {
    std::vector<Vec2> mean;                           // world
    std::vector<M22> a;                               // S(u) S(0)^-1
    std::shared_ptr<const detail::GroupRoute> route;  // routed on the mesh (route.h), or null
    double dur = 0;  // routed: the group's own playback duration, s (else the record's)
  };
  struct CommandRec {
    CommandId id = 0;
    double t0 = 0;     // start time, s
    double dur = 1;    // playback duration, s
    double blend = 0;  // blend time, s
    int steps = 1;
    std::vector<GroupTrack> groups;
    int refs = 0;        // agents whose current command this is
    double dur_all = 1;  // longest of dur and the routed groups' own durations, s
  };
  enum Mode : std::uint8_t { kHold = 0, kGoal = 1, kCommand = 2 };

  CrowdSimDef def;
  double time = 0;
  std::vector<Vec2> pos, vel, tgt;
  std::vector<int> group, squad;
  std::vector<std::uint8_t> mode;
  std::vector<Vec2> goal;       // hold point / goal
  std::vector<int> rec;         // command record (kCommand)
  std::vector<Vec2> offset;     // x_agent_at_start - group mean(0), world
  std::vector<Vec2> blend_off;  // target discontinuity absorbed by the blend
  std::vector<CommandRec> recs;
  CommandId next_id = 1;
  int next_squad = 1;

  // Navigation (route.h): the mesh, the latest command's routes, and each agent's own
  // re-planned way when it got stuck (sized lazily to the agent count).
  std::shared_ptr<const NavMesh> nav;
  std::vector<GroupRouteInfo> last_routes;
  long replans = 0;
  std::vector<Vec2> nav_anchor;           // where the agent was when it last made progress
  std::vector<double> nav_anchor_t;       // ... and when, s
  std::vector<std::vector<Vec2>> nav_wp;  // its own remaining way (reversed: back() is next)
  std::vector<double> nav_wp_until;       // the own way is dropped after this time, s
  void nav_pref(int i, Vec2 target, double cap, Vec2* p);

  // Per-step scratch (sized once per agent count; no allocation in step()).
  std::vector<Vec2> pref, new_vel, prev_pos;
  // Pairs of agents (ids) close enough to touch during this sub-step (found by the neighbour
  // search, independent of max_neighbors); the separation pass works on these.
  struct Contact {
    int a, b;
  };
  std::vector<Contact> contacts;
  std::uint32_t sep_pass = 0;
  std::uint64_t step_count = 0;
  // Agents sorted by grid cell (row-major), kept from step to step: agents rarely change cell,
  // so the order is repaired by insertion sort. sid[k] = agent at sorted position k.
  struct SortRec {
    std::uint64_t key;
    int id;
  };
  std::vector<SortRec> sort_recs;
  std::vector<std::uint64_t> skey;
  std::vector<int> sid;
  std::vector<std::uint32_t> srun;  // srun[k]: first sorted position after k's cell
  // Candidate block of the current cell (structure of arrays: positions, agent ids): agents of
  // the 3 x 3 cells around it first, then the rest of the 5 x 5 cells. Per-agent filter output
  // (contacts, candidate ids and distances) beside it.
  std::vector<double> bx, by;
  std::vector<std::uint32_t> bid;
  std::vector<std::uint32_t> f_ct, f_cj, f_cl;
  std::vector<double> f_cd;
  // Candidate lists kept over several sub-steps (Verlet lists): at the last rebuild, each
  // agent listed every agent within vl_r of it (ids); valid while no agent has moved more
  // than (vl_r - needed radius) / 2 since (see compute_velocities).
  std::vector<std::uint32_t> vl_ids;
  std::vector<std::uint32_t> vl_off, vl_len;
  std::vector<double> vl_r;
  // vl_head[i]: agent i's list starts with its previous neighbours (prev_nb), in order (the
  // kept-list path wrote both), so their distances come with the list's.
  std::vector<std::uint8_t> vl_head;
  std::vector<Vec2> vl_pos0;
  std::vector<double> vl_d;  // each agent's distance from its vl_pos0 (this sub-step)
  bool vl_have = false;
  int vl_misses = 0;
  double skin = 1;
  std::vector<Vec2> spos;
  std::vector<std::int32_t> scx, scy;
  // Each agent's neighbours (ids) found in the previous sub-step: their current distances bound
  // this sub-step's search range from the start (exact: the bound only drops candidates farther
  // than max_neighbors agents already known).
  // Slots of nb_stride ids per agent: max_neighbors + 1 rounded up to 4, so a slot holds the
  // padding the half-plane input kernel reads (whole groups of 4) and at least one entry of it.
  std::vector<int> prev_nb;
  std::vector<std::uint8_t> prev_nnb;
  int nb_stride = 0;
  double cell = 1, inv_cell = 1;

  // Obstacles.
  std::vector<Obstacle> obstacles;
  std::vector<ObstacleVertex> verts;
  std::vector<int> vert_poly;
  double eg_x0 = 0, eg_y0 = 0, eg_cell = 1;
  int eg_nx = 0, eg_ny = 0;
  std::vector<int> eg_start, eg_edges;

  explicit Impl(const CrowdSimDef& d) : def(d) {
    assert(def.radius > 0 && "CrowdSimDef::radius must be > 0");
    assert(def.max_speed >= 0 && "CrowdSimDef::max_speed must be >= 0");
    assert(def.max_accel > 0 && "CrowdSimDef::max_accel must be > 0 (infinity for none)");
    assert(def.neighbor_dist > 0 && "CrowdSimDef::neighbor_dist must be > 0");
    assert(def.time_horizon > 0 && def.time_horizon_obst > 0 && "horizons must be > 0");
    assert(def.max_step > 0 && def.max_frame > 0 && "max_step/max_frame must be > 0");
    def.max_neighbors = std::clamp(def.max_neighbors, 0, kMaxNeighborsCap);
    def.separation_iters = std::clamp(def.separation_iters, 0, 256);
    if (!(def.jitter >= 0)) def.jitter = 0;
    if (!(def.min_spread > 0)) def.min_spread = 1.0;
    if (!(def.arrive_time > 0)) def.arrive_time = 0.5;
    if (!(def.assign_end_weight >= 0)) def.assign_end_weight = 0;
    if (!(def.route_speed > 0 && def.route_speed <= 1)) def.route_speed = 0.75;
    if (!(def.stuck_time > 0 && std::isfinite(def.stuck_time))) def.stuck_time = 2.0;
    // The grid's reach (kCellsPerRange cells) covers the neighbour range and the contact
    // distance of the separation pass, plus the skin of the kept candidate lists (see
    // compute_velocities).
    // The cells follow the largest skin whatever list_skin is: the cell order sets the order of
    // the agents and so of the separation pass, which must not depend on list_skin.
    const double max_skin = 0.3 * def.neighbor_dist;
    skin = def.list_skin >= 0 ? std::min(def.list_skin, max_skin) : max_skin;
    cell = (std::max(def.neighbor_dist, 3 * def.radius + 2 * def.max_speed * def.max_step) +
            max_skin) /
           kCellsPerRange;
    inv_cell = 1 / cell;
  }

  int n() const { return static_cast<int>(pos.size()); }
  // Seeded unit direction for a coincident pair; pair_direction(a, b) == -pair_direction(b, a).
  Vec2 pair_direction(int a, int b) const {
    const std::uint64_t h =
        mix64(def.seed * 0x9e3779b97f4a7c15ULL ^ (static_cast<std::uint64_t>(std::min(a, b)) << 32 |
                                                  static_cast<std::uint32_t>(std::max(a, b))));
    const double ang = static_cast<double>(h >> 11) * (6.283185307179586 / 9007199254740992.0);
    const Vec2 d{std::cos(ang), std::sin(ang)};
    return a < b ? d : d * -1.0;
  }
  double separate();
  void resize_scratch();
  void release_rec(int agent);
  Vec2 eval_rec(const CommandRec& r, int g, Vec2 d, double t) const;
  Vec2 target_at(int i, double t) const;
  void compute_pref(double dt);
  void build_grid();
  void build_edge_grid();
  const int* edge_candidates(Vec2 p, int* count) const;
  Vec2 constrain_move(Vec2 p0, Vec2 p1) const;
  Vec2 project_out(Vec2 p) const;
  void compute_velocities(double dt);
  void substep(double dt);
};

// [SECTION] Motion validation and command records ----------------------------------------------

namespace {
Status check_motion(const CrowdMotion& m) {
  if (m.groups.empty()) return Status::Error("crowd motion has no groups");
  if (m.groups.size() > 64) return Status::Error("crowd motion has more than 64 groups");
  if (m.steps < 1 || m.steps > 100000)
    return Status::Error("crowd motion steps must be in [1, 100000], got " +
                         std::to_string(m.steps));
  if (!std::isfinite(m.duration) || m.duration <= 0)
    return Status::Error("crowd motion duration must be a finite number > 0 s");
  double wsum = 0;
  for (size_t g = 0; g < m.groups.size(); ++g) {
    const MotionGroup& grp = m.groups[g];
    const std::string where = "crowd motion group " + std::to_string(g);
    if (!std::isfinite(grp.weight) || grp.weight < 0)
      return Status::Error(where + ": weight must be finite and >= 0");
    wsum += grp.weight;
    if (static_cast<int>(grp.steps.size()) != m.steps)
      return Status::Error(where + ": has " + std::to_string(grp.steps.size()) +
                           " Gaussians, expected steps = " + std::to_string(m.steps));
    for (size_t i = 0; i < grp.steps.size(); ++i) {
      const Gaussian2& gs = grp.steps[i];
      const std::string at = where + " step " + std::to_string(i);
      if (!is_finite(gs.mean) || std::fabs(gs.mean.x) > 1e6 || std::fabs(gs.mean.y) > 1e6)
        return Status::Error(at + ": mean must be finite (|x| <= 1e6 local units)");
      const Mat2& c = gs.cov;
      if (!std::isfinite(c.xx) || !std::isfinite(c.xy) || !std::isfinite(c.yy) || c.xx > 1e12 ||
          c.yy > 1e12)
        return Status::Error(at + ": covariance must be finite");
      if (!(c.xx > 0) || !(c.yy > 0) || !(c.det() > 0))
        return Status::Error(at + ": covariance must be positive definite");
    }
  }
  if (std::fabs(wsum - 1) > 1e-3)
    return Status::Error("crowd motion weights must sum to 1 (got " + std::to_string(wsum) + ")");
  return Status::Ok();
}
}  // namespace

void CrowdSim::Impl::release_rec(int agent) {
  if (mode[agent] == kCommand && rec[agent] >= 0) --recs[rec[agent]].refs;
  rec[agent] = -1;
}

Vec2 CrowdSim::Impl::eval_rec(const CommandRec& r, int g, Vec2 d, double t) const {
  const GroupTrack& tr = r.groups[g];
  if (r.steps == 1) return tr.mean[0] + tr.a[0].mul(d);
  const double u = std::clamp((t - r.t0) / (tr.route ? tr.dur : r.dur), 0.0, 1.0);
  const double f = u * (r.steps - 1);
  const int i = std::min(static_cast<int>(f), r.steps - 2);
  const double w = f - i;
  const Vec2 m = tr.mean[i] * (1 - w) + tr.mean[i + 1] * w;
  const M22& a0 = tr.a[i];
  const M22& a1 = tr.a[i + 1];
  const M22 a{a0.a * (1 - w) + a1.a * w, a0.b * (1 - w) + a1.b * w, a0.c * (1 - w) + a1.c * w,
              a0.d * (1 - w) + a1.d * w};
  if (tr.route) return detail::route_target(*tr.route, i, w, a.mul(d));
  return m + a.mul(d);
}

// [SECTION] Targets and preferred velocities ---------------------------------------------------

Vec2 CrowdSim::Impl::target_at(int i, double t) const {
  if (mode[i] != kCommand) return goal[i];
  const CommandRec& r = recs[rec[i]];
  Vec2 x = eval_rec(r, group[i], offset[i], t);
  if (r.blend > 0 && t < r.t0 + r.blend) x += blend_off[i] * (1 - smoothstep((t - r.t0) / r.blend));
  return x;
}

// A routed agent that made no progress for stuck_time re-plans its own way to its target on
// the mesh and walks it (at cruise speed) until it reaches it or stuck_time * 2 passes.
void CrowdSim::Impl::nav_pref(int i, Vec2 target, double cap, Vec2* p) {
  if (length_sq(pos[i] - nav_anchor[i]) > 0.25) {
    nav_anchor[i] = pos[i];
    nav_anchor_t[i] = time;
  }
  std::vector<Vec2>& wp = nav_wp[i];
  if (!wp.empty() && (time > nav_wp_until[i] || length_sq(target - pos[i]) < 1.0)) wp.clear();
  if (wp.empty() && time - nav_anchor_t[i] > def.stuck_time && length_sq(target - pos[i]) > 1.0) {
    nav_anchor_t[i] = time;
    // Held up by other agents only (the straight way is open): waiting is right.
    NavRoute r;
    if (!nav->straight_walkable(pos[i], target) && nav->route(pos[i], target, &r) &&
        r.points.size() > 2) {
      ++replans;
      wp.assign(r.points.rbegin(), r.points.rend() - 1);  // without the start
      nav_wp_until[i] = time + 2 * def.stuck_time;
    }
  }
  while (wp.size() > 1 && length_sq(wp.back() - pos[i]) < 0.16) wp.pop_back();
  if (wp.size() <= 1) {  // only the target itself left: the command's own velocity
    wp.clear();
    return;
  }
  const Vec2 d = wp.back() - pos[i];
  const double l = length(d);
  if (l > 1e-9) *p = d * (cap / l);
}

void CrowdSim::Impl::compute_pref(double dt) {
  const int count = n();
  if (nav && static_cast<int>(nav_anchor.size()) != count) {
    nav_anchor = pos;
    nav_anchor_t.assign(count, time);
    nav_wp.assign(count, {});
    nav_wp_until.assign(count, 0.0);
  }
  const double goal_speed =
      def.goal_speed >= 0 ? std::min(def.goal_speed, def.max_speed) : def.max_speed;
  const double inv_arrive = 1 / def.arrive_time;
  for (int i = 0; i < count; ++i) {
    Vec2 p;
    double cap = def.max_speed;
    if (mode[i] == kCommand) {
      const Vec2 t_now = target_at(i, time);
      const Vec2 t_next = target_at(i, time + dt);
      tgt[i] = t_now;
      p = (t_next - t_now) / dt + (t_now - pos[i]) * inv_arrive;
      if (nav && recs[rec[i]].groups[group[i]].route) nav_pref(i, t_now, goal_speed, &p);
    } else {
      tgt[i] = goal[i];
      p = (goal[i] - pos[i]) * inv_arrive;
      if (mode[i] == kGoal) cap = goal_speed;
    }
    const double l2 = length_sq(p);
    if (l2 > cap * cap) p *= cap / std::sqrt(l2);
    // Seeded perturbation proportional to the preferred speed: breaks perfectly symmetric
    // standoffs (a ring converging on one point packs and stalls without it).
    const double jit = def.jitter * std::sqrt(length_sq(p));
    if (jit > 0) {
      const std::uint64_t h = mix64(def.seed ^ (step_count * 0x9e3779b97f4a7c15ULL) ^
                                    (static_cast<std::uint64_t>(i) << 1));
      const double jx = static_cast<double>(h & 0xffffffffu) * (2.0 / 4294967296.0) - 1.0;
      const double jy = static_cast<double>(h >> 32) * (2.0 / 4294967296.0) - 1.0;
      p += Vec2(jx, jy) * jit;
    }
    if (!is_finite(p)) p = {0, 0};
    pref[i] = p;
  }
}

// [SECTION] Neighbour grid ---------------------------------------------------------------------

void CrowdSim::Impl::resize_scratch() {
  const size_t count = pos.size();
  pref.resize(count);
  new_vel.resize(count);
  prev_pos.resize(count);
  // Agents are only appended or all cleared: keep the sorted order and append new ids (the
  // next build_grid sorts them in), so adding n agents one by one stays O(n).
  if (sort_recs.size() > count) sort_recs.clear();
  for (size_t k = sort_recs.size(); k < count; ++k) sort_recs.push_back({0, static_cast<int>(k)});
  sid.resize(count);
  srun.resize(count + 1);
  skey.resize(count + 1);
  spos.resize(count);
  scx.resize(count);
  scy.resize(count);
  nb_stride = (def.max_neighbors + 1 + 3) & ~3;
  prev_nb.resize(count * static_cast<size_t>(nb_stride));
  prev_nnb.resize(count);
  vl_off.resize(count);
  vl_len.resize(count);
  vl_r.resize(count);
  vl_head.assign(count, 0);
  vl_pos0.resize(count);
  vl_d.resize(count);
  vl_have = false;
}

void CrowdSim::Impl::build_grid() {
  const int count = n();
  // Keys in the previous order, then repair the order: insertion sort while few agents changed
  // cell (the usual case), a full sort if that would cost more than a few passes.
  for (int k = 0; k < count; ++k) {
    const Vec2 p = pos[sort_recs[k].id];
    sort_recs[k].key = cell_key(cell_coord(p.x, inv_cell), cell_coord(p.y, inv_cell));
  }
  // Bitwise, not short-circuit: whether two neighbours in the order share a cell is
  // unpredictable, a branch on it mispredicts.
  auto before = [](const SortRec& a, const SortRec& b) {
    return (a.key < b.key) | ((a.key == b.key) & (a.id < b.id));
  };
  std::int64_t budget = 8 * static_cast<std::int64_t>(count) + 64;
  for (int k = 1; k < count && budget >= 0; ++k) {
    if (!before(sort_recs[k], sort_recs[k - 1])) continue;
    const SortRec r = sort_recs[k];
    int q = k;
    while (q > 0 && before(r, sort_recs[q - 1])) {
      sort_recs[q] = sort_recs[q - 1];
      --q;
    }
    sort_recs[q] = r;
    budget -= k - q;
  }
  if (budget < 0) std::sort(sort_recs.begin(), sort_recs.end(), before);
  for (int k = 0; k < count; ++k) {
    const int i = sort_recs[k].id;
    sid[k] = i;
    skey[k] = sort_recs[k].key;
    spos[k] = pos[i];
    // The cell back from the key (no second floor per agent).
    scx[k] = static_cast<std::int32_t>(static_cast<std::uint32_t>(skey[k]) ^ 0x80000000u);
    scy[k] = static_cast<std::int32_t>(static_cast<std::uint32_t>(skey[k] >> 32) ^ 0x80000000u);
  }
  // Sentinel: a key above every cell's, so the scans below need no bounds checks.
  skey[count] = ~std::uint64_t{0};
  srun[count] = static_cast<std::uint32_t>(count);
  for (int k = count - 1; k >= 0; --k) {
    srun[k] = select_u32(skey[k + 1] == skey[k], srun[k + 1], static_cast<std::uint32_t>(k + 1));
  }
}

// [SECTION] Obstacles --------------------------------------------------------------------------

void CrowdSim::Impl::build_edge_grid() {
  verts.clear();
  vert_poly.clear();
  eg_start.clear();
  eg_edges.clear();
  eg_nx = eg_ny = 0;
  for (size_t pi = 0; pi < obstacles.size(); ++pi) {
    const auto& vs = obstacles[pi].vertices;
    const int base = static_cast<int>(verts.size());
    const int m = static_cast<int>(vs.size());
    for (int k = 0; k < m; ++k) {
      ObstacleVertex v;
      v.point = vs[k];
      v.next = base + (k + 1) % m;
      v.prev = base + (k + m - 1) % m;
      const Vec2 d = vs[(k + 1) % m] - vs[k];
      v.unit_dir = d / length(d);
      v.convex = m == 2 ? true : cross(vs[k] - vs[(k + m - 1) % m], vs[(k + 1) % m] - vs[k]) >= 0;
      verts.push_back(v);
      vert_poly.push_back(static_cast<int>(pi));
    }
  }
  if (verts.empty()) return;
  // Every edge goes into each cell within `expand` of it, so one cell lookup finds every edge
  // an agent in that cell can see (ORCA range) or reach during a sub-step.
  const double range_obst = def.time_horizon_obst * def.max_speed + def.radius;
  const double expand = range_obst + def.max_speed * def.max_step + 2 * def.radius + 1e-3;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& v : verts) {
    x0 = std::min(x0, v.point.x);
    y0 = std::min(y0, v.point.y);
    x1 = std::max(x1, v.point.x);
    y1 = std::max(y1, v.point.y);
  }
  x0 -= expand;
  y0 -= expand;
  x1 += expand;
  y1 += expand;
  eg_cell = std::max(expand, std::max(x1 - x0, y1 - y0) / 512);
  eg_x0 = x0;
  eg_y0 = y0;
  eg_nx = static_cast<int>((x1 - x0) / eg_cell) + 1;
  eg_ny = static_cast<int>((y1 - y0) / eg_cell) + 1;
  std::vector<std::vector<int>> cells(static_cast<size_t>(eg_nx) * eg_ny);
  for (int e = 0; e < static_cast<int>(verts.size()); ++e) {
    const Vec2 a = verts[e].point, b = verts[verts[e].next].point;
    const int cx0 = std::max(0, static_cast<int>((std::min(a.x, b.x) - expand - x0) / eg_cell));
    const int cx1 =
        std::min(eg_nx - 1, static_cast<int>((std::max(a.x, b.x) + expand - x0) / eg_cell));
    const int cy0 = std::max(0, static_cast<int>((std::min(a.y, b.y) - expand - y0) / eg_cell));
    const int cy1 =
        std::min(eg_ny - 1, static_cast<int>((std::max(a.y, b.y) + expand - y0) / eg_cell));
    for (int cy = cy0; cy <= cy1; ++cy) {
      for (int cx = cx0; cx <= cx1; ++cx) {
        // Keep only cells whose box is within `expand` of the segment.
        const Vec2 c{x0 + (cx + 0.5) * eg_cell, y0 + (cy + 0.5) * eg_cell};
        const double reach = expand + eg_cell * 0.7072;
        if (detail::dist_sq_point_segment(a, b, c) > reach * reach) continue;
        cells[static_cast<size_t>(cy) * eg_nx + cx].push_back(e);
      }
    }
  }
  eg_start.assign(cells.size() + 1, 0);
  for (size_t c = 0; c < cells.size(); ++c)
    eg_start[c + 1] = eg_start[c] + static_cast<int>(cells[c].size());
  eg_edges.reserve(eg_start.back());
  for (const auto& c : cells) eg_edges.insert(eg_edges.end(), c.begin(), c.end());
}

const int* CrowdSim::Impl::edge_candidates(Vec2 p, int* count) const {
  *count = 0;
  if (eg_nx == 0) return nullptr;
  const double fx = (p.x - eg_x0) / eg_cell, fy = (p.y - eg_y0) / eg_cell;
  if (!(fx >= 0 && fy >= 0 && fx < eg_nx && fy < eg_ny)) return nullptr;
  const size_t c = static_cast<size_t>(static_cast<int>(fy)) * eg_nx + static_cast<int>(fx);
  *count = eg_start[c + 1] - eg_start[c];
  return eg_edges.data() + eg_start[c];
}

// Moves from p0 toward p1 without the centre crossing any obstacle edge from outside, then
// pushes the disc out of edges it overlaps (never across another edge).
Vec2 CrowdSim::Impl::constrain_move(Vec2 p0, Vec2 p1) const {
  int ne = 0;
  const int* edges = edge_candidates(p0, &ne);
  if (ne == 0) return p1;
  auto first_hit = [&](Vec2 a0, Vec2 a1) {
    const Vec2 r = a1 - a0;
    double t_min = 2;
    for (int k = 0; k < ne; ++k) {
      const ObstacleVertex& v = verts[edges[k]];
      const Vec2 a = v.point, s = verts[v.next].point - a;
      if (cross(s, a0 - a) > 0) continue;  // start is on the inner side of this edge
      const double denom = cross(r, s);
      if (denom <= 1e-300 && denom >= -1e-300) continue;
      const double t = cross(a - a0, s) / denom;
      const double u = cross(a - a0, r) / denom;
      if (t >= 0 && t <= 1 && u >= -1e-9 && u <= 1 + 1e-9 && cross(s, r) > 0) {
        t_min = std::min(t_min, t);
      }
    }
    return t_min;
  };
  Vec2 p = p1;
  const double t_hit = first_hit(p0, p1);
  if (t_hit <= 1) {
    const double len = length(p1 - p0);
    const double back = len > 0 ? 1e-6 / len : 0;
    p = p0 + (p1 - p0) * std::max(0.0, t_hit - back);
  }
  // Disc push-out.
  const double r = def.radius;
  for (int k = 0; k < ne; ++k) {
    const ObstacleVertex& v = verts[edges[k]];
    const Vec2 a = v.point, b = verts[v.next].point, s = b - a;
    if (cross(s, p - a) > 0) continue;  // inner side
    const double l2 = length_sq(s);
    const double u = std::clamp(dot(p - a, s) / l2, 0.0, 1.0);
    const Vec2 q = a + s * u;
    const Vec2 d = p - q;
    const double dl = length(d);
    if (dl >= r) continue;
    const Vec2 dir = dl > 1e-12 ? d / dl : Vec2(s.y, -s.x) / std::sqrt(l2);
    const Vec2 pushed = q + dir * r;
    if (first_hit(p, pushed) > 1) p = pushed;
  }
  return p;
}

Vec2 CrowdSim::Impl::project_out(Vec2 p) const {
  for (int iter = 0; iter < 4; ++iter) {
    int inside = -1;
    for (size_t k = 0; k < obstacles.size(); ++k) {
      if (obstacles[k].vertices.size() >= 3 && point_in_obstacle(obstacles[k], p)) {
        inside = static_cast<int>(k);
        break;
      }
    }
    if (inside < 0) return p;
    // Nearest boundary point, then radius outward.
    const auto& vs = obstacles[inside].vertices;
    double best = 1e300;
    Vec2 out = p;
    for (size_t k = 0; k < vs.size(); ++k) {
      const Vec2 a = vs[k], b = vs[(k + 1) % vs.size()], s = b - a;
      const double u = std::clamp(dot(p - a, s) / length_sq(s), 0.0, 1.0);
      const Vec2 q = a + s * u;
      const double d = length_sq(p - q);
      if (d < best) {
        best = d;
        out = q + Vec2(s.y, -s.x) / length(s) * (def.radius * 1.01);
      }
    }
    p = out;
  }
  return p;
}

// [SECTION] Step -------------------------------------------------------------------------------

void CrowdSim::Impl::compute_velocities(double dt) {
  const int count = n();
  const double range0 = def.neighbor_dist * def.neighbor_dist;
  const double range_obst = def.time_horizon_obst * def.max_speed + def.radius;
  const double range_obst_sq = range_obst * range_obst;
  const double inv_th = 1 / def.time_horizon;
  const double inv_th_obst = 1 / def.time_horizon_obst;
  const double inv_dt = 1 / dt;
  const double comb_r = 2 * def.radius;
  const int max_nb = def.max_neighbors;
  static_assert(kCellsPerRange == 2, "the candidate block is 5 x 5 cells");
  std::uint32_t row_cursor[5] = {};
  const std::uint32_t* const RUN = srun.data();
  std::int32_t block_cx = 0, block_cy = 0;
  bool have_block = false;
  std::uint32_t n_inner = 0, n_all = 0;
  // The 3 x 3 block holds the disc of radius `cell` around any point of the centre cell
  // (less a hair for the rounding of the cell coordinate).
  const double inner_sq = cell * cell * (1 - 1e-9);
  // The filters may write kFilterSlack entries past their counts.
  constexpr std::uint32_t kFilterSlack = 4;
  if (f_cd.size() < kMaxList + kFilterSlack) {  // a kept list is filtered into these unchecked
    for (auto* v : {&bx, &by, &f_cd}) v->resize(kMaxList + kFilterSlack);
    for (auto* v : {&bid, &f_ct, &f_cj, &f_cl}) v->resize(kMaxList + kFilterSlack);
  }
  const detail::FilterKernels& filter = detail::filter_kernels();
  // Verlet lists: d_i = agent i's move since the lists were built, D = the largest d_j. An
  // agent j not in i's list was farther than vl_r[i] then, so it is farther than
  // vl_r[i] - d_i - D now: the list holds everything within that. An agent is stale once
  // d_i + D exceeds two thirds of the skin (the rest is room for its search radius to grow);
  // the lists are rebuilt when a quarter of the agents are stale or fell back to the block
  // search. (For agents that move with the rest, d_i = D: the usual rule, D > skin / 3. Agents
  // standing still go stale only at D > 2 skin / 3, twice as late.)
  double disp = 0;
  int stale = 0;
  if (vl_have) {
    double d2max = 0;
    double* const VD = vl_d.data();
    for (int i = 0; i < count; ++i) {
      const double d2 = length_sq(pos[i] - vl_pos0[i]);
      VD[i] = d2;
      d2max = std::max(d2max, d2);
    }
    disp = std::sqrt(d2max);
    const double stale_at = 2.0 / 3.0 * skin - disp;
    for (int i = 0; i < count; ++i) {
      VD[i] = std::sqrt(VD[i]);
      stale += VD[i] > stale_at;
    }
  }
  const bool rebuild = !vl_have || stale * 4 > count || vl_misses * 4 > count;
  if (rebuild) {
    vl_ids.clear();
    vl_pos0 = pos;
    disp = 0;
    vl_have = true;
  }
  vl_misses = 0;
  std::uint32_t out_j[kMaxList + kFilterSlack];
  alignas(32) double list_dd[kMaxList + kFilterSlack];
  // Contact distance: touching now, or able to touch after this sub-step's moves (both agents
  // at max_speed) and the separation pushes (up to half a radius more; the 1,000-, 10,000- and
  // 100,000-agent circles give the same bits with no margin at all, so pushes into a pair
  // farther apart than this never happened there; a full radius cost 2-3 % more time).
  const double contact_d = 2.5 * def.radius + 2 * def.max_speed * dt;
  const double contact_sq = def.separation_iters > 0 ? contact_d * contact_d : 0;
  contacts.clear();
  const std::uint64_t* const SK = skey.data();
  const Vec2* const SP = spos.data();
  alignas(64) OrcaLine lines[kMaxLines];
  alignas(64) OrcaLine scratch[kMaxLines];
  // (+ 4: the vector neighbour kernel reads up to 3 padding entries past the count)
  alignas(64) double nb_d[kMaxNeighborsCap + 4];
  // Agents go in batches: neighbour search for each, then the half-planes of all their
  // neighbours in one call (a few lines per agent leave the vector units waiting on sqrt and
  // division latency; a batch keeps them busy), then each agent's linear program.
  constexpr int kAgentBatch = 16;
  constexpr int kBatchLines = kAgentBatch * kMaxNeighborsCap + 4;  // + 4: vector kernel writes
  alignas(64) double rpx[kBatchLines];
  alignas(64) double rpy[kBatchLines];
  alignas(64) double rvx[kBatchLines];
  alignas(64) double rvy[kBatchLines];
  alignas(64) double ovx[kBatchLines];
  alignas(64) double ovy[kBatchLines];
  alignas(64) double stx[kBatchLines];
  alignas(64) double sty[kBatchLines];
  alignas(64) OrcaLine alines[kBatchLines];
  // Whether each agent's LP start violates the line, and the running count over the batch: an
  // agent with no obstacle lines and no violated line keeps its start (linear_program2 would
  // return it unchanged), which is the usual case outside a jam.
  alignas(64) double viol[kBatchLines];
  std::uint32_t viol_before[kBatchLines + 1];
  Vec2 b_start[kAgentBatch];
  OrcaLine olines[kAgentBatch][kMaxObstNeighbors];
  int b_nob[kAgentBatch], b_nnb[kAgentBatch], b_off[kAgentBatch];
  double ob_d[kMaxObstNeighbors + 1];
  int ob_e[kMaxObstNeighbors + 1];

  for (int b0 = 0; b0 < count; b0 += kAgentBatch) {
    const int b1 = std::min(count, b0 + kAgentBatch);
    int b_lines = 0;
    for (int si = b0; si < b1; ++si) {
      const int id = sid[si];
      const Vec2 p = spos[si];
      const Vec2 v = vel[id];
      int num_lines = 0;

      // Obstacle neighbours: visible edges (agent on the outer side) within range, by distance.
      if (eg_nx > 0) {
        int ne = 0;
        const int* edges = edge_candidates(p, &ne);
        int nob = 0;
        for (int k = 0; k < ne; ++k) {
          const ObstacleVertex& o1 = verts[edges[k]];
          const Vec2 a = o1.point, b = verts[o1.next].point;
          if (cross(a - p, b - a) >= 0) continue;  // RVO2 leftOf(a, b, p) >= 0: not visible
          const double d = detail::dist_sq_point_segment(a, b, p);
          if (d >= range_obst_sq) continue;
          int q;
          if (nob < kMaxObstNeighbors) {
            q = nob++;
          } else {
            if (d >= ob_d[kMaxObstNeighbors - 1]) continue;
            q = kMaxObstNeighbors - 1;
          }
          while (q > 0 && ob_d[q - 1] > d) {
            ob_d[q] = ob_d[q - 1];
            ob_e[q] = ob_e[q - 1];
            --q;
          }
          ob_d[q] = d;
          ob_e[q] = edges[k];
        }
        num_lines = detail::obstacle_orca_lines(verts, ob_e, nob, p, v, def.radius, inv_th_obst,
                                                olines[si - b0], 0);
      }
      b_nob[si - b0] = num_lines;

      // Agent neighbours: the max_nb nearest within neighbor_dist, from the agent's kept
      // candidate list when it provably holds them all, else from its cell's candidate block.
      // Their ids go straight into the agent's prev_nb slot (NJ), their distances to ND.
      int nnb = 0;
      bool relist = false;  // a rebuilt list: the sort below writes its candidates in range
      int* const NJ = prev_nb.data() + static_cast<size_t>(id) * nb_stride;
      double* ND = nb_d;
      {
        double range_sq = range0;
        const double have_r = vl_r[id] - disp - vl_d[id];
        const bool list_live = !rebuild && have_r > 0;
        std::uint32_t* const L = list_live ? vl_ids.data() + vl_off[id] : nullptr;
        const std::uint32_t len = list_live ? vl_len[id] : 0;  // <= kMaxList: buffers are larger
        bool have_dd = false;
        if (max_nb > 0 && prev_nnb[id] == max_nb) {
          // The previous neighbours' current distances bound this search (exact: only agents
          // farther than max_nb known ones are dropped).
          double bound = 0;
          if (list_live && vl_head[id]) {
            // They head the list (len >= max_nb): measure the whole list once.
            if (len < kVectorFilterMin) {
              detail::list_dist_scalar(L, len, pos.data(), p, list_dd);
            } else {
              filter.list_dist(L, len, pos.data(), p, list_dd);
            }
            for (int k = 0; k < max_nb; ++k) bound = std::max(bound, list_dd[k]);
            have_dd = true;
          } else {
            // (The slot holds valid ids up to nb_stride, a multiple of 4.)
            bound = filter.bound(NJ, max_nb, pos.data(), p);
          }
          // Strictly above the bound: the farthest known agent itself must still be accepted.
          range_sq = std::min(range_sq, bound * (1 + 1e-12) + 1e-300);
        }
        const double need_sq = std::max(range_sq, contact_sq);
        const std::uint32_t self = static_cast<std::uint32_t>(id);
        const double keep_sq = max_nb > 0 ? range_sq : 0;
        std::uint32_t* CT = f_ct.data();
        std::uint32_t* CJ = f_cj.data();
        double* CD = f_cd.data();
        std::uint32_t nc = 0, nr = 0;
        bool sorted = false;
        if (list_live && have_r * have_r >= need_sq) {
          // The list holds every candidate: filter it (ids, positions by id). The list is kept
          // in the order of the last sub-step's distances (in range first, nearest first), so
          // the candidates arrive nearly sorted and an insertion sort rarely moves anything
          // (its branches are then predicted); the new order is written back.
          std::uint32_t* const OJ = out_j;
          // Short lists (sparse crowds) are not worth a call and the vector set-up.
          const bool short_list = len < kVectorFilterMin;
          detail::FilterCounts fc;
          if (have_dd) {
            fc = short_list ? detail::split_list_scalar(L, list_dd, len, contact_sq, keep_sq, self,
                                                        CT, CJ, CD, OJ)
                            : filter.split_list(L, list_dd, len, contact_sq, keep_sq, self, CT, CJ,
                                                CD, OJ);
          } else {
            fc = short_list ? detail::filter_list_scalar(L, len, pos.data(), p, contact_sq, keep_sq,
                                                         self, CT, CJ, CD, OJ)
                            : filter.list(L, len, pos.data(), p, contact_sq, keep_sq, self, CT, CJ,
                                          CD, OJ);
          }
          nc = fc.a;
          nr = fc.b;
          const std::uint32_t no = fc.c;
          for (std::uint32_t t = 1; t < nr; ++t) {
            const double d = CD[t];
            const std::uint32_t j = CJ[t];
            std::uint32_t q = t;
            // Equal distances: the lower id first (as in the other sorts, so the order does not
            // depend on which search found the candidates).
            while (q > 0 && (CD[q - 1] > d || (CD[q - 1] == d && CJ[q - 1] > j))) {
              CD[q] = CD[q - 1];
              CJ[q] = CJ[q - 1];
              --q;
            }
            CD[q] = d;
            CJ[q] = j;
          }
          if (len > 0) {  // (memcpy needs valid pointers even for 0 bytes)
            std::memcpy(L, CJ, nr * sizeof(std::uint32_t));
            std::memcpy(L + nr, OJ, no * sizeof(std::uint32_t));
          }
          sorted = true;
        } else {
          vl_misses += rebuild ? 0 : 1;
          const std::int32_t cx = scx[si], cy = scy[si];
          if (!have_block || cx != block_cx || cy != block_cy) {
            // New cell (agents are visited in cell order): gather its 5 x 5 candidate cells. Each
            // row of them is one run of the sorted order; its start comes from a per-row cursor
            // that only moves forward; the cell boundaries inside it from the run ends.
            have_block = true;
            block_cx = cx;
            block_cy = cy;
            std::uint32_t a[5], b1[5], b2[5], e[5];
            for (int r = 0; r < 5; ++r) {
              const std::int32_t qy = cy + r - 2;
              const std::uint64_t k0 = cell_key(cx - 2, qy);
              std::uint32_t k = row_cursor[r];
              while (SK[k] < k0) k = RUN[k];
              row_cursor[r] = k;
              a[r] = k;
              // Past one cell if k is in it (branch-free: these tests are unpredictable).
              auto skip = [&](std::uint32_t at, std::uint64_t key) {
                return select_u32(SK[at] == key, RUN[at], at);
              };
              k = skip(k, k0);
              b1[r] = k;
              for (int c = -1; c <= 1; ++c) k = skip(k, cell_key(cx + c, qy));
              b2[r] = k;
              e[r] = skip(k, cell_key(cx + 2, qy));
            }
            std::uint32_t total = 0;
            for (int r = 0; r < 5; ++r) total += e[r] - a[r];
            if (bx.size() < total + kFilterSlack) {
              const size_t cap = std::max<size_t>(total + kFilterSlack, 2 * bx.size());
              for (auto* v : {&bx, &by, &f_cd}) v->resize(cap);
              for (auto* v : {&bid, &f_ct, &f_cj, &f_cl}) v->resize(cap);
            }
            std::uint32_t m = 0;
            auto put = [&](std::uint32_t from, std::uint32_t to) {
              for (std::uint32_t j = from; j < to; ++j, ++m) {
                bx[m] = SP[j].x;
                by[m] = SP[j].y;
                bid[m] = static_cast<std::uint32_t>(sid[j]);
              }
            };
            for (int r = 1; r <= 3; ++r) put(b1[r], b2[r]);
            n_inner = m;
            for (int r = 1; r <= 3; ++r) {
              put(a[r], b1[r]);
              put(b2[r], e[r]);
            }
            put(a[0], e[0]);
            put(a[4], e[4]);
            n_all = m;
          }

          // Branch-free filter over the block (its comparisons are unpredictable): contact
          // pairs (each once: the larger id) and agents within the range; on a rebuild also
          // the agent's list (everything within the needed radius + skin).
          const double list_r = std::sqrt(need_sq) + skin;
          const double list_sq = rebuild ? list_r * list_r : 0;
          const double scan_sq = std::max(need_sq, list_sq);
          const bool inner_only = scan_sq <= inner_sq;
          const std::uint32_t n_scan = inner_only ? n_inner : n_all;
          const double* const BX = bx.data();
          const double* const BY = by.data();
          const std::uint32_t* const BI = bid.data();
          CT = f_ct.data();  // the block build may have grown the buffers
          CJ = f_cj.data();
          CD = f_cd.data();
          // The new list's entries beyond the kept range (those in it follow from the sort
          // below). Not a rebuild: list_sq is 0, so nothing is counted.
          std::uint32_t* const VL = rebuild ? f_cl.data() : out_j;
          const detail::FilterCounts fc =
              n_scan < kVectorFilterMin
                  ? detail::filter_block_scalar(BX, BY, BI, n_scan, p, contact_sq, keep_sq, list_sq,
                                                self, CT, CJ, CD, VL)
                  : filter.block(BX, BY, BI, n_scan, p, contact_sq, keep_sq, list_sq, self, CT, CJ,
                                 CD, VL);
          nc = fc.a;
          nr = fc.b;
          const std::uint32_t nl = fc.c;
          if (rebuild) {
            // A list covers at most the scanned block (radius cell or 2 cell).
            // (By the radius scanned, not by the counts: with the outer cells empty, n_all equals
            // n_inner, and the list still covers 2 cell.)
            const double covered = inner_only ? cell : 2 * cell;
            const std::uint32_t len_new = nr + nl;
            const bool keep = len_new <= kMaxList;
            // The list in the kept-list order: the candidates in range, nearest first (written
            // by the sort below), then the rest; the next sub-step finds it nearly sorted.
            const std::uint32_t base = static_cast<std::uint32_t>(vl_ids.size());
            vl_ids.resize(base + (keep ? len_new : 0));
            if (keep && nl > 0)
              std::memcpy(vl_ids.data() + base + nr, VL, nl * sizeof(std::uint32_t));
            vl_off[id] = base;
            vl_len[id] = keep ? len_new : 0;
            vl_r[id] = keep ? std::min(list_r, covered * (1 - 1e-9)) : 0;
            relist = keep;
          }
        }
        if (nc > 0) {
          // By id (the list and the block find them in different orders; the separation pass
          // must see one order).
          for (std::uint32_t t = 1; t < nc; ++t) {
            const std::uint32_t c = CT[t];
            std::uint32_t q = t;
            for (; q > 0 && CT[q - 1] > c; --q) CT[q] = CT[q - 1];
            CT[q] = c;
          }
          const size_t c0 = contacts.size();
          contacts.resize(c0 + nc);
          Contact* const C = contacts.data() + c0;
          for (std::uint32_t t = 0; t < nc; ++t) C[t] = {id, static_cast<int>(CT[t])};
        }
        // The max_nb nearest, sorted by distance (ties: lower id first): a kept list is sorted
        // already; else small candidate sets by rank (branch-free, O(nr^2)), long ones (no
        // bound yet in a dense crowd) by partial sort.
        if (sorted) {
          nnb = std::min(static_cast<int>(nr), max_nb);
          // The whole slot (a trip count fixed for the run, so no mispredicted exit; the
          // entries past nnb are ignored; CJ is longer than any slot).
          copy_id_groups(NJ, CJ, nb_stride);
          ND = CD;
        } else if (nr <= kRankSortMax) {
          std::uint32_t* const LS = relist ? vl_ids.data() + vl_off[id] : nullptr;
          for (std::uint32_t t = 0; t < nr; ++t) {
            const double d = CD[t];
            // Nearer candidates plus equal ones of lower id; the same trip count for every t,
            // so the loop exit is predicted.
            const std::uint32_t jt = CJ[t];
            std::int64_t rank = 0;
            for (std::uint32_t u = 0; u < nr; ++u)
              rank += (CD[u] < d) | ((CD[u] == d) & (CJ[u] < jt));
            if (relist) LS[rank] = jt;  // (ranks are distinct: ids are)
            if (rank < max_nb) {
              nb_d[rank] = d;
              NJ[rank] = static_cast<int>(CJ[t]);
            }
          }
          nnb = std::min(static_cast<int>(nr), max_nb);
        } else {
          std::uint32_t* const ord = CT;  // contacts are already stored
          for (std::uint32_t t = 0; t < nr; ++t) ord[t] = t;
          const std::uint32_t k = std::min<std::uint32_t>(nr, static_cast<std::uint32_t>(max_nb));
          auto nearer = [CD, CJ](std::uint32_t u, std::uint32_t w) {
            return CD[u] < CD[w] || (CD[u] == CD[w] && CJ[u] < CJ[w]);
          };
          if (relist) {
            std::sort(ord, ord + nr, nearer);
            std::uint32_t* const LS = vl_ids.data() + vl_off[id];
            for (std::uint32_t t = 0; t < nr; ++t) LS[t] = CJ[ord[t]];
          } else {
            std::partial_sort(ord, ord + k, ord + nr, nearer);
          }
          for (std::uint32_t t = 0; t < k; ++t) {
            nb_d[t] = CD[ord[t]];
            NJ[t] = static_cast<int>(CJ[ord[t]]);
          }
          nnb = static_cast<int>(k);
        }
        // The list now starts with the neighbours just found (kept-list path or a rebuilt
        // list); after a block search it does not.
        vl_head[id] = sorted || relist;
      }
      prev_nnb[id] = static_cast<std::uint8_t>(nnb);
      b_nnb[si - b0] = nnb;
      b_off[si - b0] = b_lines;
      // Padding up to the next multiple of 4, read by the vector kernel: 3 fixed stores, the
      // ones past the slot clamped to its last entry (nnb < nb_stride, so never a neighbour).
      for (int q = 0; q < 3; ++q) {
        NJ[std::min(nnb + q, nb_stride - 1)] = id;
        ND[nnb + q] = 1;  // (ND has at least 4 entries past any nnb)
      }
      const Vec2 start = detail::lp2_start(pref[id], def.max_speed);
      b_start[si - b0] = start;
      std::uint64_t coincident = filter.rel(
          NJ, ND, nnb, pos.data(), vel.data(), p, v, start, rpx + b_lines, rpy + b_lines,
          rvx + b_lines, rvy + b_lines, ovx + b_lines, ovy + b_lines, stx + b_lines, sty + b_lines);
      while (coincident != 0) {
        // Coincident agents: a pair-hashed direction (antisymmetric) separates them.
        const int k = __builtin_ctzll(coincident);
        coincident &= coincident - 1;
        const Vec2 rel_pos = pair_direction(id, NJ[k]) * 1e-6;
        rpx[b_lines + k] = rel_pos.x;
        rpy[b_lines + k] = rel_pos.y;
      }
      b_lines += nnb;
    }
    detail::agent_orca_lines(rpx, rpy, rvx, rvy, ovx, ovy, stx, sty, b_lines, comb_r, inv_th,
                             inv_dt, alines, viol);
    viol_before[0] = 0;  // (integers: a chain of double additions would wait on their latency)
    for (int k = 0; k < b_lines; ++k) viol_before[k + 1] = viol_before[k] + (viol[k] > 0);
    // Agents with only agent lines go through the 2-D program four at a time (the same
    // results as one at a time; see linear_program2_x4).
    int q_n = 0;
    int q_a[4];
    auto flush = [&]() {
      const OrcaLine* q_lines[4];
      int q_cnt[4];
      Vec2 q_pref[4], q_start[4], q_res[4];
      int q_fail[4];
      for (int k = 0; k < 4; ++k) {
        const bool used = k < q_n;
        const int a = q_a[used ? k : 0];
        q_lines[k] = alines + b_off[a];
        q_cnt[k] = used ? b_nnb[a] : 0;
        q_pref[k] = pref[sid[b0 + a]];
        q_start[k] = b_start[a];
      }
      detail::linear_program2_x4(q_lines, q_cnt, def.max_speed, q_pref, q_start, q_res, q_fail);
      for (int k = 0; k < q_n; ++k) {
        Vec2 result = q_res[k];
        if (q_fail[k] < q_cnt[k]) {
          detail::linear_program3(q_lines[k], q_cnt[k], 0, q_fail[k], def.max_speed, &result,
                                  scratch);
        }
        if (!is_finite(result)) result = {0, 0};
        new_vel[sid[b0 + q_a[k]]] = result;
      }
      q_n = 0;
    };
    for (int si = b0; si < b1; ++si) {
      const int a = si - b0;
      const int id = sid[si];
      const int num_obst_lines = b_nob[a];
      const int num_lines = num_obst_lines + b_nnb[a];
      // Obstacle lines first (LP3 keeps them hard); without any, the batch's lines in place.
      const OrcaLine* ln = alines + b_off[a];
      if (num_obst_lines > 0) {
        for (int k = 0; k < num_obst_lines; ++k) lines[k] = olines[a][k];
        for (int k = 0; k < b_nnb[a]; ++k) lines[num_obst_lines + k] = ln[k];
        ln = lines;
      }

      Vec2 result = b_start[a];
      const bool start_ok =
          num_obst_lines == 0 && viol_before[b_off[a] + b_nnb[a]] == viol_before[b_off[a]];
      if (!start_ok && num_obst_lines == 0 && num_lines <= detail::kLp2x4MaxLines) {
        q_a[q_n++] = a;
        if (q_n == 4) flush();
        continue;
      }
      if (!start_ok) {
        const Vec2 pv = pref[id];
        const int fail = detail::linear_program2(ln, num_lines, def.max_speed, pv, false, &result);
        if (fail < num_lines) {
          detail::linear_program3(ln, num_lines, num_obst_lines, fail, def.max_speed, &result,
                                  scratch);
        }
      }
      if (!is_finite(result)) result = {0, 0};
      new_vel[id] = result;
    }
    if (q_n > 0) flush();
  }
}

void CrowdSim::Impl::substep(double dt) {
  const int count = n();
  compute_pref(dt);
  build_grid();
  compute_velocities(dt);
  const double max_dv = std::isfinite(def.max_accel) ? def.max_accel * dt : -1;
  const bool have_obst = eg_nx > 0;
  for (int i = 0; i < count; ++i) {
    Vec2 nv = new_vel[i];
    if (max_dv >= 0) {
      const Vec2 dv = nv - vel[i];
      const double l2 = length_sq(dv);
      if (l2 > max_dv * max_dv) nv = vel[i] + dv * (max_dv / std::sqrt(l2));
    }
    const Vec2 p0 = pos[i];
    prev_pos[i] = p0;
    Vec2 p1 = p0 + nv * dt;
    if (have_obst) {
      p1 = constrain_move(p0, p1);
      nv = (p1 - p0) / dt;
    }
    if (!is_finite(p1)) {  // cannot happen with finite inputs; keep the agent where it is
      p1 = p0;
      nv = {0, 0};
    }
    pos[i] = p1;
    vel[i] = nv;
  }
  if (def.separation_iters > 0) {
    // Gauss-Seidel passes until the worst overlap is below 0.2 % of the contact distance.
    for (int it = 0; it < def.separation_iters; ++it) {
      if (separate() < 0.002 * 2 * def.radius) break;
    }
    // Velocities follow the corrected motion (position-based dynamics), so agents stop pushing
    // into each other; capped at max_speed.
    const double inv_dt = 1 / dt;
    const double vmax_sq = def.max_speed * def.max_speed;
    for (int i = 0; i < count; ++i) {
      Vec2 v = (pos[i] - prev_pos[i]) * inv_dt;
      const double l2 = length_sq(v);
      if (l2 > vmax_sq) v *= def.max_speed / std::sqrt(l2);
      vel[i] = v;
    }
  }
  time += dt;
  ++step_count;
}

// Positional pass: pushes overlapping neighbours (from this step's neighbour lists) apart,
// half each, Gauss-Seidel in the grid order; obstacles stay hard (constrain_move).
double CrowdSim::Impl::separate() {
  const double d_min = 2 * def.radius;
  const double d_min_sq = d_min * d_min;
  const bool have_obst = eg_nx > 0;
  double worst = 0;
  // Alternate the sweep direction (symmetric Gauss-Seidel: pressure travels both ways).
  const bool backward = (sep_pass++ & 1) != 0;
  const size_t nc = contacts.size();
  for (size_t q = 0; q < nc; ++q) {
    const Contact& c = contacts[backward ? nc - 1 - q : q];
    const int i = c.a, j = c.b;
    const Vec2 d = pos[j] - pos[i];
    const double l2 = length_sq(d);
    if (l2 >= d_min_sq) continue;
    const double l = std::sqrt(l2);
    worst = std::max(worst, d_min - l);
    const Vec2 dir = l > 1e-9 ? d / l : pair_direction(i, j);
    // Over-relaxed (x 1.5): plain Gauss-Seidel converges too slowly in a jam of a thousand
    // agents pressing inward (circle benchmark: 64 passes left 1 % overlaps; with 1.5 < 0.3 %).
    // Overshoot only leaves a small gap, never an overlap.
    const Vec2 push = dir * (0.5 * (d_min - l) * 1.5);
    Vec2 pi = pos[i] - push, pj = pos[j] + push;
    if (have_obst) {
      pi = constrain_move(pos[i], pi);
      pj = constrain_move(pos[j], pj);
    }
    pos[i] = pi;
    pos[j] = pj;
  }
  return worst;
}

// [SECTION] Public API -------------------------------------------------------------------------

const char* step_build() {
#ifdef SIM_STEP_NATIVE
  return "native";
#else
  return "portable";
#endif
}

CrowdSim::CrowdSim(const CrowdSimDef& def) : impl_(new Impl(def)) {}
CrowdSim::~CrowdSim() {
  delete impl_;
}
CrowdSim::CrowdSim(CrowdSim&& o) noexcept : impl_(o.impl_) {
  o.impl_ = nullptr;
}
CrowdSim& CrowdSim::operator=(CrowdSim&& o) noexcept {
  if (this != &o) {
    delete impl_;
    impl_ = o.impl_;
    o.impl_ = nullptr;
  }
  return *this;
}

int CrowdSim::add_agent(Vec2 p) {
  Impl& s = *impl_;
  if (!is_finite(p)) p = {0, 0};  // never let NaN into the crowd
  p.x = std::clamp(p.x, -1e7, 1e7);
  p.y = std::clamp(p.y, -1e7, 1e7);
  p = s.project_out(p);
  s.pos.push_back(p);
  s.vel.push_back({0, 0});
  s.tgt.push_back(p);
  s.group.push_back(-1);
  s.squad.push_back(0);
  s.mode.push_back(Impl::kHold);
  s.goal.push_back(p);
  s.rec.push_back(-1);
  s.offset.push_back({0, 0});
  s.blend_off.push_back({0, 0});
  s.resize_scratch();
  return s.n() - 1;
}

void CrowdSim::clear_agents() {
  Impl& s = *impl_;
  for (auto* v : {&s.pos, &s.vel, &s.tgt, &s.goal, &s.offset, &s.blend_off}) v->clear();
  s.group.clear();
  s.squad.clear();
  s.mode.clear();
  s.rec.clear();
  s.recs.clear();
  s.resize_scratch();
}

int CrowdSim::num_agents() const {
  return impl_->n();
}

void CrowdSim::set_obstacles(const std::vector<Obstacle>& obstacles) {
  Impl& s = *impl_;
  s.obstacles.clear();
  for (const Obstacle& o : obstacles) {
    // Drop non-finite and repeated vertices; orient counter-clockwise.
    Obstacle c;
    for (const Vec2& v : o.vertices) {
      if (!is_finite(v)) {
        c.vertices.clear();
        break;
      }
      if (c.vertices.empty() || length_sq(v - c.vertices.back()) > 1e-18) c.vertices.push_back(v);
    }
    while (c.vertices.size() > 1 && length_sq(c.vertices.front() - c.vertices.back()) <= 1e-18)
      c.vertices.pop_back();
    if (c.vertices.size() < 2) continue;
    double area = 0;
    for (size_t k = 0; k < c.vertices.size(); ++k)
      area += cross(c.vertices[k], c.vertices[(k + 1) % c.vertices.size()]);
    if (c.vertices.size() >= 3 && area < 0) std::reverse(c.vertices.begin(), c.vertices.end());
    if (c.vertices.size() >= 3 && std::fabs(area) < 1e-12) continue;  // degenerate polygon
    s.obstacles.push_back(std::move(c));
  }
  s.build_edge_grid();
  for (int i = 0; i < s.n(); ++i) {
    const Vec2 p = s.project_out(s.pos[i]);
    if (!(p == s.pos[i])) {
      s.pos[i] = p;
      s.vel[i] = {0, 0};
      if (s.mode[i] == Impl::kHold) s.goal[i] = p;
    }
  }
}

const std::vector<Obstacle>& CrowdSim::obstacles() const {
  return impl_->obstacles;
}

void CrowdSim::set_navmesh(std::shared_ptr<const NavMesh> nav) {
  impl_->nav = std::move(nav);
  impl_->nav_anchor.clear();  // re-sized at the next step
}
const std::shared_ptr<const NavMesh>& CrowdSim::navmesh() const {
  return impl_->nav;
}
const std::vector<GroupRouteInfo>& CrowdSim::last_routes() const {
  return impl_->last_routes;
}
long CrowdSim::replans() const {
  return impl_->replans;
}

void CrowdSim::set_goal(int agent, Vec2 goal) {
  Impl& s = *impl_;
  assert(agent >= 0 && agent < s.n() && "set_goal: agent index out of range");
  if (agent < 0 || agent >= s.n() || !is_finite(goal)) return;
  s.release_rec(agent);
  s.mode[agent] = Impl::kGoal;
  s.goal[agent] = goal;
  s.group[agent] = -1;
}

Status CrowdSim::command(const std::vector<int>& agents, const CrowdMotion& motion,
                         const CommandParams& params, CommandId* id) {
  Impl& s = *impl_;
  if (Status st = check_motion(motion); !st) return Status::Error("rejected: " + st.message());
  if (!std::isfinite(params.playback_speed) || params.playback_speed < 0.1 ||
      params.playback_speed > 10)
    return Status::Error("playback_speed must be in [0.1, 10]");
  if (!std::isfinite(params.blend_time) || params.blend_time < 0)
    return Status::Error("blend_time must be finite and >= 0 s");
  std::vector<char> seen(s.n(), 0);
  for (int a : agents) {
    if (a < 0 || a >= s.n())
      return Status::Error("command: agent index " + std::to_string(a) + " out of range [0, " +
                           std::to_string(s.n()) + ")");
    if (seen[a]) return Status::Error("command: agent " + std::to_string(a) + " listed twice");
    seen[a] = 1;
  }
  if (agents.empty()) return Status::Ok();

  // Current targets (before this command), so the blend starts exactly there.
  const int na = static_cast<int>(agents.size());
  std::vector<Vec2> cur_tgt(na), x(na);
  for (int k = 0; k < na; ++k) {
    cur_tgt[k] = s.target_at(agents[k], s.time);
    x[k] = s.pos[agents[k]];
  }
  // Frame of these agents now.
  CrowdFrame frame;
  {
    Vec2 c{0, 0};
    for (const Vec2& p : x) c += p;
    c = c / na;
    double ss = 0;
    for (const Vec2& p : x) ss += length_sq(p - c);
    frame.centroid = c;
    frame.spread = std::max(std::sqrt(ss / na), s.def.min_spread);
  }

  // Command record: world means and affine maps per step.
  Impl::CommandRec r;
  r.id = s.next_id++;
  if (s.next_id == 0) s.next_id = 1;
  r.t0 = s.time;
  r.dur = motion.duration / params.playback_speed;
  r.blend = params.blend_time;
  r.steps = motion.steps;
  const int ng = motion.num_groups();
  r.groups.resize(ng);
  std::vector<Vec2> start(ng), end(ng);
  std::vector<double> weights(ng);
  for (int g = 0; g < ng; ++g) {
    const MotionGroup& mg = motion.groups[g];
    Impl::GroupTrack& tr = r.groups[g];
    tr.mean.resize(r.steps);
    tr.a.resize(r.steps);
    const M22 s0_inv = inverse(sqrtm(floor_cov(mg.steps[0].cov)));
    for (int i = 0; i < r.steps; ++i) {
      tr.mean[i] = frame.to_world(mg.steps[i].mean);
      M22 a = mat_mul(sqrtm(floor_cov(mg.steps[i].cov)), s0_inv);
      const double fn = std::sqrt(a.a * a.a + a.b * a.b + a.c * a.c + a.d * a.d);
      if (!(fn <= kMaxAffineNorm)) {
        const double k = std::isfinite(fn) ? kMaxAffineNorm / fn : 0;
        a = {a.a * k, a.b * k, a.c * k, a.d * k};
      }
      tr.a[i] = a;
    }
    start[g] = tr.mean[0];
    end[g] = tr.mean[r.steps - 1];
    weights[g] = mg.weight;
  }

  // Assignment: proportional counts, minimal travel (+ a small end-position term).
  std::vector<double> cost(static_cast<size_t>(na) * ng);
  for (int k = 0; k < na; ++k) {
    for (int g = 0; g < ng; ++g) {
      cost[static_cast<size_t>(k) * ng + g] =
          length(x[k] - start[g]) + s.def.assign_end_weight * length(x[k] - end[g]);
    }
  }
  const std::vector<int> assign =
      detail::min_cost_assignment(cost, na, ng, detail::proportional_counts(weights, na));

  // Garbage-collect unreferenced records (indices of live ones are remapped).
  for (int a : agents) s.release_rec(a);
  {
    std::vector<int> remap(s.recs.size(), -1);
    std::vector<Impl::CommandRec> kept;
    for (size_t k = 0; k < s.recs.size(); ++k) {
      if (s.recs[k].refs > 0) {
        remap[k] = static_cast<int>(kept.size());
        kept.push_back(std::move(s.recs[k]));
      }
    }
    s.recs = std::move(kept);
    for (int i = 0; i < s.n(); ++i)
      if (s.mode[i] == Impl::kCommand && s.rec[i] >= 0) s.rec[i] = remap[s.rec[i]];
  }
  // Routes: each group whose straight way is blocked or too narrow for its formation follows
  // the mesh (route.h); its motion then plays at least at route_speed along the route.
  r.dur_all = r.dur;
  s.last_routes.assign(ng, GroupRouteInfo());
  if (s.nav && s.nav->ready()) {
    const double cruise = std::max(1e-3, s.def.route_speed * s.def.max_speed);
    for (int g = 0; g < ng; ++g) {
      detail::RouteInput in;
      in.start = start[g];
      in.end = end[g];
      in.mean_track = r.groups[g].mean;
      in.agent_radius = s.def.radius;
      for (int k = 0; k < na; ++k)
        if (assign[k] == g) in.offsets.push_back(x[k] - start[g]);
      if (in.offsets.empty()) continue;
      GroupRouteInfo& info = s.last_routes[g];
      Impl::GroupTrack& tr = r.groups[g];
      tr.route = detail::plan_group_route(*s.nav, in, &info.route, &info.note);
      info.routed = tr.route != nullptr;
      info.duration = r.dur;
      if (tr.route) {
        info.min_width = tr.route->min_width;
        tr.dur = std::max(r.dur, tr.route->length / cruise);
        info.duration = tr.dur;
        r.dur_all = std::max(r.dur_all, tr.dur);
      }
    }
  }
  const int ri = static_cast<int>(s.recs.size());
  r.refs = na;
  s.recs.push_back(std::move(r));
  const Impl::CommandRec& rr = s.recs.back();
  for (int k = 0; k < na; ++k) {
    const int a = agents[k];
    const int g = assign[k];
    s.mode[a] = Impl::kCommand;
    s.rec[a] = ri;
    s.group[a] = g;
    s.offset[a] = x[k] - rr.groups[g].mean[0];
    // eval at t0 == x[k]; the blend absorbs the gap to the previous target.
    s.blend_off[a] =
        rr.blend > 0 ? cur_tgt[k] - s.eval_rec(rr, g, s.offset[a], s.time) : Vec2(0, 0);
  }
  if (id) *id = rr.id;
  return Status::Ok();
}

void CrowdSim::step(double dt) {
  Impl& s = *impl_;
  if (!(dt > 0) || !std::isfinite(dt)) return;  // zero, negative or NaN dt: ignored
  dt = std::min(dt, s.def.max_frame);           // huge dt: clamped
  const int sub = std::max(1, static_cast<int>(std::ceil(dt / s.def.max_step - 1e-9)));
  const double h = dt / sub;
  for (int k = 0; k < sub; ++k) s.substep(h);
  // Targets as of the new time (what the commands want now).
  for (int i = 0; i < s.n(); ++i) s.tgt[i] = s.target_at(i, s.time);
}

const std::vector<Vec2>& CrowdSim::positions() const {
  return impl_->pos;
}
const std::vector<Vec2>& CrowdSim::velocities() const {
  return impl_->vel;
}
const std::vector<Vec2>& CrowdSim::targets() const {
  return impl_->tgt;
}
const std::vector<int>& CrowdSim::agent_groups() const {
  return impl_->group;
}
const std::vector<int>& CrowdSim::squads() const {
  return impl_->squad;
}

void CrowdSim::set_squad(int agent, int squad) {
  assert(agent >= 0 && agent < impl_->n() && "set_squad: agent index out of range");
  if (agent >= 0 && agent < impl_->n()) impl_->squad[agent] = squad;
}

int CrowdSim::squads_from_groups(const std::vector<int>& agents) {
  Impl& s = *impl_;
  // New squad ids in group order; agents without a group keep their squad.
  std::vector<int> group_squad;
  int made = 0;
  for (int a : agents) {
    if (a < 0 || a >= s.n() || s.group[a] < 0) continue;
    const int g = s.group[a];
    if (g >= static_cast<int>(group_squad.size())) group_squad.resize(g + 1, -1);
  }
  for (size_t g = 0; g < group_squad.size(); ++g) {
    bool used = false;
    for (int a : agents) used = used || (a >= 0 && a < s.n() && s.group[a] == static_cast<int>(g));
    if (used) {
      group_squad[g] = s.next_squad++;
      ++made;
    }
  }
  for (int a : agents) {
    if (a < 0 || a >= s.n() || s.group[a] < 0) continue;
    s.squad[a] = group_squad[s.group[a]];
  }
  return made;
}

std::vector<int> CrowdSim::last_neighbors(int agent) const {
  const Impl& s = *impl_;
  if (agent < 0 || agent >= s.n() || s.prev_nnb.empty()) return {};
  const int* p = s.prev_nb.data() + static_cast<size_t>(agent) * s.nb_stride;
  return std::vector<int>(p, p + s.prev_nnb[agent]);
}

bool CrowdSim::busy() const {
  const Impl& s = *impl_;
  const double tol_sq = s.def.radius * s.def.radius;
  for (int i = 0; i < s.n(); ++i) {
    if (s.mode[i] == Impl::kCommand) {
      const auto& r = s.recs[s.rec[i]];
      if (s.time < r.t0 + std::max(r.dur_all, r.blend)) return true;
    }
    if (s.mode[i] != Impl::kHold && length_sq(s.tgt[i] - s.pos[i]) > tol_sq) return true;
  }
  return false;
}

double CrowdSim::time() const {
  return impl_->time;
}
const CrowdSimDef& CrowdSim::def() const {
  return impl_->def;
}

bool point_in_obstacle(const Obstacle& o, Vec2 p) {
  const auto& v = o.vertices;
  const size_t m = v.size();
  if (m < 3) return false;
  bool inside = false;
  for (size_t i = 0, j = m - 1; i < m; j = i++) {
    if ((v[i].y > p.y) != (v[j].y > p.y)) {
      const double xi = v[j].x + (p.y - v[j].y) * (v[i].x - v[j].x) / (v[i].y - v[j].y);
      if (p.x < xi) inside = !inside;
    }
  }
  return inside;
}

}  // namespace sim
