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
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "crowd_internal.h"
#include "route.h"
#include "sim/parallel.h"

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
constexpr std::uint64_t kReorderSteps = 32;  // step() calls between spatial reorders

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

// Agents of one half-plane batch (see the velocity pass) and the lines they can have.
constexpr int kAgentBatch = 16;
constexpr int kMinChunk = 256;  // fewest agents in a chunk of a parallel loop
constexpr int kBatchLines = kAgentBatch * kMaxNeighborsCap + 4;  // + 4: vector kernel writes
// The neighbour filters may write this many entries past their counts.
constexpr std::uint32_t kFilterSlack = 4;

// A pair of agents (ids, a < b) close enough to touch during the sub-step.
struct Contact {
  int a, b;
};

// What one chunk of the velocity pass (a run of agents in grid order, see compute_velocities)
// works in: the buffers of one agent's search and of one half-plane batch, and what the chunk
// adds to the pass's shared results (its contact pairs, its rebuilt candidate lists). Each
// chunk has its own, so chunks can run on several threads; a chunk's results depend only on
// the previous state, and the chunks' contact pairs are joined in chunk order, so the pass
// gives the same bits however many chunks and threads there are.
struct ChunkScratch {
  // -- Candidate block of the current cell (structure of arrays): agents of the 3 x 3 cells
  // around it first, then the rest of the 5 x 5 cells.
  std::vector<double> block_x, block_y;
  std::vector<std::uint32_t> block_id;

  // -- One agent's search: what the filters kept (each at least kMaxList + kFilterSlack long).
  std::vector<std::uint32_t> found_contacts;         // contact partners of larger id
  std::vector<std::uint32_t> found_ids;              // candidates within the search range ...
  std::vector<double> found_dist_sq;                 // ... and their squared distances
  std::vector<std::uint32_t> found_list_rest;        // a rebuilt list's entries beyond the range
  std::uint32_t kept_rest[kMaxList + kFilterSlack];  // a kept list's entries beyond the range
  alignas(32) double kept_dist_sq[kMaxList + kFilterSlack];   // every kept-list entry's
  alignas(64) double neighbor_dist_sq[kMaxNeighborsCap + 4];  // + 4: kernel padding

  // -- Obstacle neighbours of one agent: the nearest visible edges, by squared distance.
  double obstacle_dist_sq[kMaxObstNeighbors + 1];
  int obstacle_edge[kMaxObstNeighbors + 1];

  // -- Half-plane batch: the lines of kAgentBatch agents' neighbours, computed in one call.
  // Inputs per line: the neighbour's position and velocity relative to the agent's, the
  // agent's own velocity and its LP start.
  alignas(64) double rel_pos_x[kBatchLines];
  alignas(64) double rel_pos_y[kBatchLines];
  alignas(64) double rel_vel_x[kBatchLines];
  alignas(64) double rel_vel_y[kBatchLines];
  alignas(64) double own_vel_x[kBatchLines];
  alignas(64) double own_vel_y[kBatchLines];
  alignas(64) double start_x[kBatchLines];
  alignas(64) double start_y[kBatchLines];
  alignas(64) OrcaLine agent_lines[kBatchLines];
  // Whether the agent's LP start violates the line (1 or 0), and the running count of those
  // over the batch (integers: a chain of double additions would wait on their latency).
  alignas(64) double start_violates[kBatchLines];
  std::uint32_t violated_before[kBatchLines + 1];
  // Per agent of the batch: its LP start, obstacle lines, and where its agent lines are.
  Vec2 batch_start[kAgentBatch];
  OrcaLine batch_obstacle_lines[kAgentBatch][kMaxObstNeighbors];
  int batch_num_obstacle_lines[kAgentBatch];
  int batch_num_neighbors[kAgentBatch];
  int batch_first_line[kAgentBatch];

  // -- One agent's linear program with obstacle lines (obstacle lines first), and the 3-D
  // program's room.
  alignas(64) OrcaLine lp_lines[kMaxLines];
  // The same for the agents with obstacle lines queued for the four-lane program (per lane).
  alignas(64) OrcaLine queued_lines[4][detail::kLp2x4MaxLines];
  alignas(64) OrcaLine lp3_scratch[kMaxLines];

  // -- What the chunk adds: its contact pairs (agents in grid order, partners by id), the
  // candidate lists it rebuilt (list_chunk / list_begin of an agent point here) and how many of
  // its agents' kept lists did not cover their search.
  std::vector<Contact> contacts;
  std::vector<std::uint32_t> list_ids;
  int list_misses = 0;
  int index = 0;  // which chunk (list_chunk of the lists it rebuilt)
};

// Everything the velocity pass (compute_velocities and its phases) keeps between sub-steps or
// reuses within one: sized once per agent count, so step() allocates nothing once the
// candidate block has reached its largest size.
struct StepScratch {
  // -- Grid order (build_grid). Agents sorted by grid cell (row-major key, then id), kept from
  // step to step: agents rarely change cell, so the order is repaired by insertion sort.
  struct SortRec {
    std::uint64_t key;
    int id;
  };
  std::vector<SortRec> sort_recs;
  std::vector<int> sorted_id;             // agent at sorted position k
  std::vector<std::uint64_t> sorted_key;  // its cell key; [count] = a sentinel above every key
  std::vector<Vec2> sorted_pos;           // its position
  std::vector<std::int32_t> sorted_cell_x, sorted_cell_y;  // its cell
  std::vector<std::uint32_t> cell_end;  // first sorted position after k's cell; [count] = count
  double cell = 1, inv_cell = 1;        // side of a grid cell, m, and its inverse

  // -- Candidate lists kept over several sub-steps (Verlet lists). At the last rebuild, agent i
  // listed (ids) every agent within list_radius[i] of it; see update_kept_lists.
  // Agent i's list is list_len[i] ids from list_begin[i] in chunk list_chunk[i]'s list_ids.
  std::vector<std::uint32_t> list_begin, list_len;
  std::vector<std::uint16_t> list_chunk;
  std::vector<double> list_radius;
  // Agent i's list starts with its previous neighbours (neighbor_ids), in order (a kept-list
  // search or a rebuild wrote both), so their distances come with the list's.
  std::vector<std::uint8_t> list_starts_with_neighbors;
  std::vector<Vec2> list_origin;  // positions at the last rebuild
  std::vector<double> moved;      // each agent's distance from its list_origin (this sub-step)
  std::vector<double> chunk_max;  // per chunk: the largest squared move (update_kept_lists)
  std::vector<int> chunk_stale;   // ... and its stale agents
  bool lists_built = false;
  int list_misses = 0;  // agents whose list did not cover their search (the latest pass)
  double skin = 1;      // extra radius of the lists, m (CrowdSimDef::list_skin)

  // -- Each agent's neighbours in the latest sub-step (ids, nearest first): their current
  // distances bound the next search from the start. Slots of neighbor_slot ids per agent:
  // max_neighbors + 1 rounded up to 4, so a slot holds the padding the half-plane input kernel
  // reads (whole groups of 4) and at least one entry of it.
  std::vector<int> neighbor_ids;
  std::vector<std::uint8_t> neighbor_count;
  int neighbor_slot = 0;

  // -- Pairs close enough to touch during this sub-step (found by the neighbour search,
  // whatever max_neighbors; each agent's partners by id); the separation pass works on these.
  std::vector<Contact> contacts;
  // -- The chunks of the velocity pass (at least one; more when it runs on several threads).
  std::vector<std::unique_ptr<ChunkScratch>> chunks;
  std::uint32_t separation_pass = 0;
};

// What the list upkeep decided for this pass (update_kept_lists).
struct ListUpkeep {
  bool rebuild;  // the kept lists are rebuilt in this pass
  double disp;   // the largest move of an agent since the lists were built, m
};

// Values of one velocity pass, computed once (see pass_constants).
struct PassConstants {
  const detail::FilterKernels* filter;  // detail::filter_kernels()
  double range_sq;                      // neighbour range, squared, m^2
  double obst_range_sq;                 // range of the obstacle edges, squared, m^2
  double inv_th, inv_th_obst, inv_dt;
  double combined_radius;  // 2 radius, m
  double radius, max_speed;
  int max_nb;
  double inner_sq;    // the 3 x 3 part of a candidate block holds this disc around the agent
  double contact_sq;  // pairs nearer than this become contacts (0: no separation pass)
  bool rebuild;       // the kept lists are rebuilt in this pass
  double disp;        // the largest move of an agent since the lists were built, m
};

// Where the candidate blocks of the velocity pass are gathered from (the agents are visited in
// cell order, so each block is gathered once per cell).
struct BlockCursor {
  std::uint32_t row_start[5] = {};  // per row of the 5 x 5 cells: first sorted position seen
  std::int32_t cx = 0, cy = 0;      // the block's centre cell
  bool valid = false;
  std::uint32_t n_inner = 0;  // block entries of the 3 x 3 cells
  std::uint32_t n_all = 0;    // all block entries
};

// One agent's neighbour search, from its inputs to its result.
struct AgentSearch {
  int si = 0;  // sorted position
  int id = 0;
  Vec2 p;
  int* slot = nullptr;  // its neighbor_ids slot
  // The search: range (bounded by the previous neighbours), with the contact distance, and
  // the range the candidates are kept within (0 when the agent has no neighbours to find).
  double range_sq = 0, need_sq = 0, keep_sq = 0;
  // The agent's kept list, when it is valid at all (list_len of it, else 0 and nullptr).
  bool list_live = false;
  std::uint32_t* list = nullptr;
  std::uint32_t len = 0;
  bool have_list_dist = false;  // kept_dist_sq holds the list's distances
  // Filter output: contacts and candidates in range (in found_*).
  std::uint32_t nc = 0, nr = 0;
  bool sorted = false;  // the candidates came from the kept list, sorted
  bool relist = false;  // a rebuilt list was stored: the ranking writes its head
  // Result: the nearest, in the agent's neighbor_ids slot, and their squared distances.
  int nnb = 0;
  double* nb_dist_sq = nullptr;
};

// The phases of the velocity pass are functions for the reader, inlined into the pass: the
// machine code is that of one loop nest, and the per-agent values stay in registers between
// the phases.
#if defined(__GNUC__) || defined(__clang__)
#define SIM_PHASE __attribute__((always_inline)) inline
#else
#define SIM_PHASE inline
#endif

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
  // Where a group of a command record stands at one time (pose_at): the same for all of its
  // agents, so an agent's target is one placement of its offset (place).
  struct GroupPose {
    Vec2 mean;                                  // world
    M22 a;                                      // the motion's affine map
    const detail::GroupRoute* route = nullptr;  // routed (and more than one motion step)
    detail::RoutePose on_route;                 // routed: the group's place on the route
  };
  // The poses of every live record's groups at one time, and each record's blend weight.
  struct PoseTable {
    std::vector<GroupPose> group;      // record k's group g at [first[k] + g]
    std::vector<int> first;            // per record
    std::vector<std::uint8_t> blends;  // per record: the blend is still running
    std::vector<double> blend_keep;    // ... and the share of blend_off still added
  };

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
  long swaps = 0;                         // places swapped (swap_places) since construction
  std::vector<Vec2> nav_anchor;           // where the agent was when it last made progress
  std::vector<double> nav_anchor_t;       // ... and when, s
  std::vector<std::vector<Vec2>> nav_wp;  // its own remaining way (reversed: back() is next)
  std::vector<double> nav_plan_t;         // when it last planned its own way, s
  std::vector<std::uint8_t> nav_tries;    // re-plans since it last made progress
  bool nav_pref(int i, Vec2 target, double cap, bool may_plan, Vec2* p);
  // The mesh's posts (trees, pillars) in a grid for steer_posts: each cell lists the posts
  // whose circle, grown by the agent radius and the look-ahead, reaches into it.
  struct PostGrid {
    Vec2 lo{0, 0};
    double inv_cell = 0;
    int nx = 0, ny = 0;
    std::vector<int> cell_begin;  // nx * ny + 1 offsets into ids
    std::vector<int> ids;         // post indices
    std::vector<Vec2> centre;
    std::vector<double> reach;  // post radius + agent radius, m
  } post_grid;
  std::vector<std::int32_t> post_side;  // per agent: post it last went round * 2 + side
  void build_post_grid();               // for `nav`: set_navmesh
  void swap_places();
  Vec2 steer_posts(int i, Vec2 p, double aim_dist);
  // Agents whose preferred velocity waits for a route query (compute_pref), per chunk.
  struct DeferredPref {
    int i;
    Vec2 p;  // the command's preferred velocity, before nav_pref
  };
  std::vector<std::vector<DeferredPref>> deferred_pref;

  // Per-step arrays (sized once per agent count; no allocation in step()).
  std::vector<Vec2> pref, new_vel, prev_pos;
  // Targets ahead: compute_pref's targets at time + dt (ahead_time). While ahead_valid and
  // time == ahead_time (the next sub-step or step), they are the targets now: each target is
  // placed once per sub-step, not twice. Whatever changes the targets (a command, a goal, the
  // agents) clears ahead_valid.
  std::vector<Vec2> tgt_ahead;
  double ahead_time = 0;
  bool ahead_valid = false;
  PoseTable poses_now, poses_ahead;
  std::uint64_t step_count = 0;
  // The velocity pass's state and buffers (large: kept out of the stack).
  StepScratch scratch;
  // Threads of the step (CrowdSimDef::threads > 1), or null: one thread.
  std::unique_ptr<ThreadPool> pool;

  // Spatial order. Every per-agent array above is indexed by an internal index that follows
  // the grid order (reorder() every kReorderSteps calls of step()), so agents side by side in
  // space are side by side in memory and the velocity and separation passes read neighbours
  // from nearby cache lines. Public ids stay those add_agent returned: ext_of[i] is the public
  // id of internal agent i, int_of[a] the internal index of public agent a (empty: identity).
  // The public arrays (pos_pub ...) are the per-agent state in public order, refreshed after
  // every change (sync_public); the seeded jitter and the coincident-pair directions hash
  // public ids, so an agent's perturbation does not depend on where it sits in memory.
  std::vector<int> ext_of, int_of;
  std::vector<Vec2> pos_pub, vel_pub, tgt_pub;
  std::vector<int> group_pub, squad_pub;
  std::uint64_t steps_since_reorder = 0;
  bool permuted() const { return !ext_of.empty(); }
  int to_int(int a) const { return permuted() ? int_of[a] : a; }
  int to_ext(int i) const { return permuted() ? ext_of[i] : i; }
  void reorder();
  void sync_public();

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
    if (!(def.assign_velocity_time >= 0)) def.assign_velocity_time = 0;
    def.assign_velocity_time = std::min(def.assign_velocity_time, 10.0);
    if (!(def.route_speed > 0 && def.route_speed <= 1)) def.route_speed = 0.75;
    if (!(def.stuck_time > 0 && std::isfinite(def.stuck_time))) def.stuck_time = 2.0;
    if (!(def.post_look >= 0)) def.post_look = 2.5;  // NaN or negative: the default
    def.post_look = std::min(def.post_look, 10.0);
    if (def.threads <= 0) def.threads = static_cast<int>(hardware_threads());
    def.threads = std::clamp(def.threads, 1, 64);
    if (def.threads > 1) pool = std::make_unique<ThreadPool>(def.threads);
    // The grid's reach (kCellsPerRange cells) covers the neighbour range and the contact
    // distance of the separation pass, plus the skin of the kept candidate lists (see
    // update_kept_lists).
    // The cells follow the largest skin whatever list_skin is: the cell order sets the order of
    // the agents and so of the separation pass, which must not depend on list_skin.
    StepScratch& s = scratch;
    const double max_skin = 0.3 * def.neighbor_dist;
    s.skin = def.list_skin >= 0 ? std::min(def.list_skin, max_skin) : max_skin;
    s.cell = (std::max(def.neighbor_dist, 3 * def.radius + 2 * def.max_speed * def.max_step) +
              max_skin) /
             kCellsPerRange;
    s.inv_cell = 1 / s.cell;
  }

  int n() const { return static_cast<int>(pos.size()); }
  // Seeded unit direction for a coincident pair; pair_direction(a, b) == -pair_direction(b, a).
  Vec2 pair_direction(int ia, int ib) const {
    const int a = to_ext(ia), b = to_ext(ib);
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
  static GroupPose pose_at(const CommandRec& r, int g, double t);
  static Vec2 place(const GroupPose& q, Vec2 d) {
    return q.route ? detail::route_place(*q.route, q.on_route, q.a.mul(d)) : q.mean + q.a.mul(d);
  }
  void fill_poses(double t, PoseTable* table) const;
  Vec2 placed_target(const PoseTable& table, int i) const {
    const int ri = rec[i];
    Vec2 x = place(table.group[table.first[ri] + group[i]], offset[i]);
    if (table.blends[ri]) x += blend_off[i] * table.blend_keep[ri];
    return x;
  }
  void compute_pref(double dt);
  void build_grid();
  void build_edge_grid();
  // The edges an agent at p can see or reach in a sub-step (its edge-grid cell's), count of
  // them in *count. (Inline, like constrain_move: most agents are far from every edge.)
  const int* edge_candidates(Vec2 p, int* count) const {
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
  Vec2 constrain_move(Vec2 p0, Vec2 p1) const {
    int ne = 0;
    const int* edges = edge_candidates(p0, &ne);
    return ne == 0 ? p1 : constrain_near_edges(edges, ne, p0, p1);
  }
  Vec2 constrain_near_edges(const int* edges, int ne, Vec2 p0, Vec2 p1) const;
  Vec2 project_out(Vec2 p) const;
  // The velocity pass and its phases (in the order they run; see the Step section).
  void compute_velocities(double dt);
  void velocity_chunk(ChunkScratch& w, const PassConstants& c, int begin, int end);
  std::size_t chunk_grain(int count) const;
  void for_chunks(int count, std::size_t grain,
                  const std::function<void(std::size_t, std::size_t)>& body);
  SIM_PHASE ListUpkeep update_kept_lists();
  SIM_PHASE PassConstants pass_constants(double dt, const ListUpkeep& lists) const;
  SIM_PHASE int obstacle_lines(ChunkScratch& w, Vec2 p, Vec2 v, const PassConstants& c,
                               OrcaLine* out);
  SIM_PHASE void find_neighbors(ChunkScratch& w, const PassConstants& c, BlockCursor* block,
                                AgentSearch* a);
  SIM_PHASE void bound_search(ChunkScratch& w, const PassConstants& c, AgentSearch* a);
  SIM_PHASE void search_kept_list(ChunkScratch& w, const PassConstants& c, AgentSearch* a);
  SIM_PHASE void gather_block(ChunkScratch& w, BlockCursor* block, std::int32_t cx,
                              std::int32_t cy);
  SIM_PHASE void search_block(ChunkScratch& w, const PassConstants& c, const BlockCursor& block,
                              AgentSearch* a);
  SIM_PHASE void add_contacts(ChunkScratch& w, const AgentSearch& a);
  SIM_PHASE void select_nearest(ChunkScratch& w, const PassConstants& c, AgentSearch* a);
  SIM_PHASE int add_half_plane_inputs(ChunkScratch& w, const PassConstants& c, const AgentSearch& a,
                                      Vec2 v, int slot, int first_line);
  SIM_PHASE void build_half_planes(ChunkScratch& w, const PassConstants& c, int num_lines);
  SIM_PHASE void solve_linear_programs(ChunkScratch& w, const PassConstants& c, int b0, int b1);
  // (Not inlined: called from two places, like the lambda it was; inlining it twice made the
  // pass longer, not faster.)
  void solve_four(ChunkScratch& w, double max_speed, int b0, const int* slots, int count);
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

CrowdSim::Impl::GroupPose CrowdSim::Impl::pose_at(const CommandRec& r, int g, double t) {
  const GroupTrack& tr = r.groups[g];
  GroupPose q;
  if (r.steps == 1) {
    q.mean = tr.mean[0];
    q.a = tr.a[0];
    return q;
  }
  const double u = std::clamp((t - r.t0) / (tr.route ? tr.dur : r.dur), 0.0, 1.0);
  const double f = u * (r.steps - 1);
  const int i = std::min(static_cast<int>(f), r.steps - 2);
  const double w = f - i;
  q.mean = tr.mean[i] * (1 - w) + tr.mean[i + 1] * w;
  const M22& a0 = tr.a[i];
  const M22& a1 = tr.a[i + 1];
  q.a = {a0.a * (1 - w) + a1.a * w, a0.b * (1 - w) + a1.b * w, a0.c * (1 - w) + a1.c * w,
         a0.d * (1 - w) + a1.d * w};
  if (tr.route) {
    q.route = tr.route.get();
    q.on_route = detail::route_pose(*tr.route, i, w);
  }
  return q;
}

Vec2 CrowdSim::Impl::eval_rec(const CommandRec& r, int g, Vec2 d, double t) const {
  return place(pose_at(r, g, t), d);
}

// The poses at time t of the groups of every record that agents still follow.
void CrowdSim::Impl::fill_poses(double t, PoseTable* table) const {
  table->group.clear();
  table->first.assign(recs.size(), 0);
  table->blends.assign(recs.size(), 0);
  table->blend_keep.assign(recs.size(), 0.0);
  for (size_t k = 0; k < recs.size(); ++k) {
    const CommandRec& r = recs[k];
    if (r.refs <= 0) continue;
    table->first[k] = static_cast<int>(table->group.size());
    for (size_t g = 0; g < r.groups.size(); ++g)
      table->group.push_back(pose_at(r, static_cast<int>(g), t));
    if (r.blend > 0 && t < r.t0 + r.blend) {
      table->blends[k] = 1;
      table->blend_keep[k] = 1 - smoothstep((t - r.t0) / r.blend);
    }
  }
}

// [SECTION] Targets and preferred velocities ---------------------------------------------------

Vec2 CrowdSim::Impl::target_at(int i, double t) const {
  if (mode[i] != kCommand) return goal[i];
  const CommandRec& r = recs[rec[i]];
  Vec2 x = eval_rec(r, group[i], offset[i], t);
  if (r.blend > 0 && t < r.t0 + r.blend) x += blend_off[i] * (1 - smoothstep((t - r.t0) / r.blend));
  return x;
}

// A routed agent that made no progress toward its target for stuck_time, with a wall (not only
// other agents) on the straight way, re-plans its own way to its target on the mesh and walks
// it (at cruise speed, corner by corner). Progress is distance gained the way the agent wants
// to go (toward its own way's next corner, else along the command's pull), so sliding or
// jittering along a wall face is not progress. The own way is kept until the straight way to
// the (moving) target is open or the target is reached, and re-planned from where the agent
// is every stuck_time while it is followed; a re-plan after no progress since the previous one
// goes round the other side of what is in the way (the shorter side may be where a stream of
// agents never lets it in). The mesh's queries run one at a time: without may_plan
// (compute_pref's parallel part), an agent that follows its own way or would query the mesh
// returns false having changed nothing but what a second call with may_plan does again (its
// anchor), and is finished later on one thread.
namespace {
constexpr double kNavProgress = 0.5;  // m gained the way the agent wants to go: progress
constexpr int kNavOpenEvery = 8;      // an own way's straight-way test: every 8th sub-step
}  // namespace

bool CrowdSim::Impl::nav_pref(int i, Vec2 target, double cap, bool may_plan, Vec2* p) {
  std::vector<Vec2>& wp = nav_wp[i];
  const bool near = length_sq(target - pos[i]) <= 1.0;
  // An agent on its own way queries the mesh (is the straight way open yet?) every
  // kNavOpenEvery sub-steps, staggered by index, and when a re-plan is due.
  const bool check_open =
      !wp.empty() && (near || (step_count + static_cast<std::uint64_t>(i)) % kNavOpenEvery == 0 ||
                      time - nav_plan_t[i] >= def.stuck_time);
  if (check_open && !may_plan) return false;
  const Vec2 want = wp.empty() ? *p : wp.back() - pos[i];
  const double want_l = length(want);
  if (near || (want_l > 1e-9 && dot(pos[i] - nav_anchor[i], want) > kNavProgress * want_l)) {
    nav_anchor[i] = pos[i];
    nav_anchor_t[i] = time;
    nav_tries[i] = 0;
  }
  if (check_open && (near || nav->straight_walkable(pos[i], target))) {
    wp.clear();  // the command's own velocity takes over
    return true;
  }
  const bool stalled = time - nav_anchor_t[i] > def.stuck_time;
  const bool due = (stalled || !wp.empty()) && time - nav_plan_t[i] >= def.stuck_time;
  if (due && !near) {
    if (!may_plan) return false;
    // No progress since the previous re-plan: try the other side this time.
    const bool flip = nav_anchor_t[i] <= nav_plan_t[i] && (nav_tries[i] & 1);
    nav_plan_t[i] = time;
    if (stalled) nav_tries[i] = static_cast<std::uint8_t>(std::min(nav_tries[i] + 1, 255));
    NavRoute r;
    // Held up by other agents only (the straight way is open): waiting is right.
    if (!nav->straight_walkable(pos[i], target) && nav->route(pos[i], target, &r) &&
        r.points.size() > 2) {
      ++replans;
      std::vector<Vec2> way = std::move(r.points);
      if (flip) {
        // The first corner mirrored across the line to the target, if that way round exists
        // and is not much longer.
        const Vec2 d = target - pos[i];
        const double dl = length(d);
        const Vec2 n = dl > 1e-9 ? Vec2(-d.y, d.x) / dl : Vec2(0, 0);
        const double lat = dot(way[1] - pos[i], n);
        NavRoute a, b;
        if (std::fabs(lat) > 0.1 && nav->route(pos[i], way[1] - n * (2 * lat), &a) &&
            a.points.size() >= 2 && nav->route(a.points.back(), target, &b) &&
            a.length + b.length < 3 * r.length) {
          way = std::move(a.points);
          way.insert(way.end(), b.points.begin() + 1, b.points.end());
        }
      }
      wp.assign(way.rbegin(), way.rend() - 1);  // without the start
    } else {
      wp.clear();
    }
  }
  while (wp.size() > 1 && length_sq(wp.back() - pos[i]) < 0.16) wp.pop_back();
  if (wp.size() > 2 && time - nav_anchor_t[i] > def.stuck_time &&
      length_sq(wp.back() - pos[i]) < 1.0)
    wp.pop_back();       // stalled within 1 m of its next corner: it aims past it, with the stream
  if (wp.size() <= 1) {  // only the target itself left: the command's own velocity
    wp.clear();
    return true;
  }
  const Vec2 d = wp.back() - pos[i];
  const double l = length(d);
  if (l > 1e-9) *p = d * (cap / l);
  return true;
}

// A routed agent whose next post_look metres toward its aim run into a post turns, before it
// touches it, to the post's tangent on the side it is already on (kept while the same post is
// in the way, so it does not swing from side to side), at the same speed. ORCA alone would let
// it walk into the post and slide along it, and where the target lies right behind the post
// (an agent lagging behind its formation, or one whose lane just closed) it presses there with
// the agents beside it: a jam that stands for seconds. Walls are left to the route and
// re-planning.
namespace {
constexpr double kPostMargin = 0.1;  // m beyond the agent's radius kept from the post's circle
}  // namespace

void CrowdSim::Impl::build_post_grid() {
  PostGrid& g = post_grid;
  g = PostGrid();
  if (!nav || nav->posts().empty() || !(def.post_look > 0)) return;
  const std::vector<NavPost>& posts = nav->posts();
  Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const NavPost& q : posts) {
    const double e = q.radius + def.radius + kPostMargin + def.post_look;
    lo = Vec2(std::min(lo.x, q.centre.x - e), std::min(lo.y, q.centre.y - e));
    hi = Vec2(std::max(hi.x, q.centre.x + e), std::max(hi.y, q.centre.y + e));
    g.centre.push_back(q.centre);
    g.reach.push_back(q.radius + def.radius + kPostMargin);
  }
  const double cell = 2.0;
  g.lo = lo;
  g.inv_cell = 1 / cell;
  g.nx = std::max(1, static_cast<int>(std::ceil((hi.x - lo.x) / cell)));
  g.ny = std::max(1, static_cast<int>(std::ceil((hi.y - lo.y) / cell)));
  if (static_cast<double>(g.nx) * g.ny > 4e6) {  // a world of posts too big to grid: none
    g = PostGrid();
    return;
  }
  std::vector<std::vector<int>> cells(static_cast<size_t>(g.nx) * g.ny);
  for (int k = 0; k < static_cast<int>(posts.size()); ++k) {
    const double e = g.reach[k] + def.post_look;
    const int x0 = std::max(0, static_cast<int>((g.centre[k].x - e - lo.x) * g.inv_cell));
    const int x1 = std::min(g.nx - 1, static_cast<int>((g.centre[k].x + e - lo.x) * g.inv_cell));
    const int y0 = std::max(0, static_cast<int>((g.centre[k].y - e - lo.y) * g.inv_cell));
    const int y1 = std::min(g.ny - 1, static_cast<int>((g.centre[k].y + e - lo.y) * g.inv_cell));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) cells[static_cast<size_t>(y) * g.nx + x].push_back(k);
  }
  g.cell_begin.reserve(cells.size() + 1);
  for (const std::vector<int>& c : cells) {
    g.cell_begin.push_back(static_cast<int>(g.ids.size()));
    g.ids.insert(g.ids.end(), c.begin(), c.end());
  }
  g.cell_begin.push_back(static_cast<int>(g.ids.size()));
}

Vec2 CrowdSim::Impl::steer_posts(int i, Vec2 p, double aim_dist) {
  const PostGrid& g = post_grid;
  const Vec2 a = pos[i];
  const double fx = (a.x - g.lo.x) * g.inv_cell, fy = (a.y - g.lo.y) * g.inv_cell;
  if (g.ids.empty() || !(fx >= 0 && fy >= 0 && fx < g.nx && fy < g.ny)) return p;
  const size_t c = static_cast<size_t>(static_cast<int>(fy)) * g.nx + static_cast<int>(fx);
  if (g.cell_begin[c] == g.cell_begin[c + 1]) {
    post_side[i] = -1;
    return p;  // no post within reach
  }
  const double speed = length(p);
  if (!(speed > 1e-9)) return p;
  const Vec2 h = p / speed;
  const double look = std::min(def.post_look, aim_dist);
  // The nearest post in the way: its circle (grown) crosses the next `look` metres.
  int best = -1;
  double best_d = 1e300;
  for (int k = g.cell_begin[c]; k < g.cell_begin[c + 1]; ++k) {
    const int q = g.ids[k];
    const Vec2 v = g.centre[q] - a;
    const double along = dot(v, h);
    if (along <= 0) continue;  // behind
    const double R = g.reach[q];
    const double lat = cross(h, v);
    if (std::fabs(lat) >= R) continue;                        // passes beside it
    const double gap = along - std::sqrt(R * R - lat * lat);  // distance to the grown circle
    if (gap > look) continue;
    if (gap < best_d) {
      best_d = gap;
      best = q;
    }
  }
  if (best < 0) {
    post_side[i] = -1;
    return p;
  }
  const Vec2 v = g.centre[best] - a;
  const double D = length(v);
  if (!(D > 1e-9)) return p;
  const double R = g.reach[best];
  // The side: the one it went round this post last, else the side the post is not on.
  int side = cross(h, v) > 0 ? -1 : 1;  // -1: turn clockwise (the post is on the left)
  const std::int32_t mem = post_side[i];
  if (mem >= 0 && mem / 2 == best) side = (mem & 1) ? 1 : -1;
  post_side[i] = best * 2 + (side > 0 ? 1 : 0);
  const Vec2 u = v / D;
  Vec2 t;
  if (D > R) {
    const double sa = R / D, ca = std::sqrt(1 - sa * sa);  // the tangent's angle from u
    t = Vec2(u.x * ca - side * u.y * sa, u.y * ca + side * u.x * sa);
  } else {
    t = Vec2(-side * u.y, side * u.x);  // touching: along the circle
  }
  return t * speed;
}

// Preferred velocities and the targets now and ahead. Per agent, in chunks on the step's
// threads; the few agents whose re-planning queries the mesh are finished afterwards on this
// thread, in agent order (the same queries as one pass in order: the same bits).
void CrowdSim::Impl::compute_pref(double dt) {
  const int count = n();
  // Targets now: the ones placed ahead by the previous sub-step, else placed here.
  const bool have_now = ahead_valid && ahead_time == time;
  if (!have_now) fill_poses(time, &poses_now);
  fill_poses(time + dt, &poses_ahead);
  tgt_ahead.resize(count);
  const bool have_posts = !post_grid.ids.empty();
  if (static_cast<int>(post_side.size()) != count) post_side.assign(count, -1);
  // How far the agent's aim is: its own way's next corner, else its target.
  auto aim_distance = [&](int i, Vec2 target) {
    return length((!nav_wp[i].empty() ? nav_wp[i].back() : target) - pos[i]);
  };
  if (nav && static_cast<int>(nav_anchor.size()) != count) {
    nav_anchor = pos;
    nav_anchor_t.assign(count, time);
    nav_wp.assign(count, {});
    nav_plan_t.assign(count, -1e9);
    nav_tries.assign(count, 0);
  }
  const double goal_speed =
      def.goal_speed >= 0 ? std::min(def.goal_speed, def.max_speed) : def.max_speed;
  const double inv_arrive = 1 / def.arrive_time;
  // The cap, the seeded perturbation proportional to the preferred speed (breaks perfectly
  // symmetric standoffs: a ring converging on one point packs and stalls without it), and
  // nothing non-finite.
  auto finish = [&](int i, Vec2 p, double cap) {
    const double l2 = length_sq(p);
    if (l2 > cap * cap) p *= cap / std::sqrt(l2);
    const double jit = def.jitter * std::sqrt(length_sq(p));
    if (jit > 0) {
      const std::uint64_t h = mix64(def.seed ^ (step_count * 0x9e3779b97f4a7c15ULL) ^
                                    (static_cast<std::uint64_t>(to_ext(i)) << 1));
      const double jx = static_cast<double>(h & 0xffffffffu) * (2.0 / 4294967296.0) - 1.0;
      const double jy = static_cast<double>(h >> 32) * (2.0 / 4294967296.0) - 1.0;
      p += Vec2(jx, jy) * jit;
    }
    if (!is_finite(p)) p = {0, 0};
    pref[i] = p;
  };
  const std::size_t grain = chunk_grain(count);
  const std::size_t num_chunks = std::max<std::size_t>(1, static_cast<std::size_t>(count) / grain);
  if (deferred_pref.size() < num_chunks) deferred_pref.resize(num_chunks);
  for_chunks(count, grain, [&](std::size_t begin, std::size_t end) {
    std::vector<DeferredPref>& deferred = deferred_pref[begin / grain];
    deferred.clear();
    for (int i = static_cast<int>(begin); i < static_cast<int>(end); ++i) {
      Vec2 p;
      double cap = def.max_speed;
      if (mode[i] == kCommand) {
        const Vec2 t_now = have_now ? tgt_ahead[i] : placed_target(poses_now, i);
        const Vec2 t_next = placed_target(poses_ahead, i);
        tgt_ahead[i] = t_next;
        tgt[i] = t_now;
        p = (t_next - t_now) / dt + (t_now - pos[i]) * inv_arrive;
        if (nav && recs[rec[i]].groups[group[i]].route) {
          if (!nav_pref(i, t_now, goal_speed, false, &p)) {
            deferred.push_back({i, p});
            continue;
          }
          if (have_posts) p = steer_posts(i, p, aim_distance(i, t_now));
        }
      } else {
        tgt[i] = goal[i];
        p = (goal[i] - pos[i]) * inv_arrive;
        if (mode[i] == kGoal) cap = goal_speed;
      }
      finish(i, p, cap);
    }
  });
  for (std::size_t k = 0; k < num_chunks; ++k) {
    for (DeferredPref& d : deferred_pref[k]) {
      nav_pref(d.i, tgt[d.i], goal_speed, true, &d.p);
      finish(d.i, have_posts ? steer_posts(d.i, d.p, aim_distance(d.i, tgt[d.i])) : d.p,
             def.max_speed);
    }
  }
  ahead_time = time + dt;
  ahead_valid = true;
}

// [SECTION] Neighbour grid ---------------------------------------------------------------------

void CrowdSim::Impl::resize_scratch() {
  const size_t count = pos.size();
  StepScratch& s = scratch;
  ahead_valid = false;  // the agents changed
  pref.resize(count);
  new_vel.resize(count);
  prev_pos.resize(count);
  // Agents are only appended or all cleared: keep the sorted order and append new ids (the
  // next build_grid sorts them in), so adding n agents one by one stays O(n).
  if (s.sort_recs.size() > count) s.sort_recs.clear();
  for (size_t k = s.sort_recs.size(); k < count; ++k)
    s.sort_recs.push_back({0, static_cast<int>(k)});
  s.sorted_id.resize(count);
  s.cell_end.resize(count + 1);
  s.sorted_key.resize(count + 1);
  s.sorted_pos.resize(count);
  s.sorted_cell_x.resize(count);
  s.sorted_cell_y.resize(count);
  s.neighbor_slot = (def.max_neighbors + 1 + 3) & ~3;
  s.neighbor_ids.resize(count * static_cast<size_t>(s.neighbor_slot));
  s.neighbor_count.resize(count);
  s.list_begin.resize(count);
  s.list_len.resize(count);
  s.list_chunk.resize(count);
  s.list_radius.resize(count);
  s.list_starts_with_neighbors.assign(count, 0);
  s.list_origin.resize(count);
  s.moved.resize(count);
  s.lists_built = false;
}

void CrowdSim::Impl::build_grid() {
  const int count = n();
  StepScratch& s = scratch;
  using SortRec = StepScratch::SortRec;
  std::vector<SortRec>& order = s.sort_recs;
  // Keys in the previous order, then repair the order: insertion sort while few agents changed
  // cell (the usual case), a full sort if that would cost more than a few passes.
  const std::size_t grain = chunk_grain(count);
  for_chunks(count, grain, [&](std::size_t begin, std::size_t end) {
    for (int k = static_cast<int>(begin); k < static_cast<int>(end); ++k) {
      const Vec2 p = pos[order[k].id];
      order[k].key = cell_key(cell_coord(p.x, s.inv_cell), cell_coord(p.y, s.inv_cell));
    }
  });
  // Bitwise, not short-circuit: whether two neighbours in the order share a cell is
  // unpredictable, a branch on it mispredicts.
  auto before = [](const SortRec& a, const SortRec& b) {
    return (a.key < b.key) | ((a.key == b.key) & (a.id < b.id));
  };
  std::int64_t budget = 8 * static_cast<std::int64_t>(count) + 64;
  for (int k = 1; k < count && budget >= 0; ++k) {
    if (!before(order[k], order[k - 1])) continue;
    const SortRec r = order[k];
    int q = k;
    while (q > 0 && before(r, order[q - 1])) {
      order[q] = order[q - 1];
      --q;
    }
    order[q] = r;
    budget -= k - q;
  }
  if (budget < 0) std::sort(order.begin(), order.end(), before);
  for_chunks(count, grain, [&](std::size_t begin, std::size_t end) {
    for (int k = static_cast<int>(begin); k < static_cast<int>(end); ++k) {
      const int i = order[k].id;
      const std::uint64_t key = order[k].key;
      s.sorted_id[k] = i;
      s.sorted_key[k] = key;
      s.sorted_pos[k] = pos[i];
      // The cell back from the key (no second floor per agent).
      s.sorted_cell_x[k] = static_cast<std::int32_t>(static_cast<std::uint32_t>(key) ^ 0x80000000u);
      s.sorted_cell_y[k] =
          static_cast<std::int32_t>(static_cast<std::uint32_t>(key >> 32) ^ 0x80000000u);
    }
  });
  // Sentinel: a key above every cell's, so the scans below need no bounds checks.
  s.sorted_key[count] = ~std::uint64_t{0};
  s.cell_end[count] = static_cast<std::uint32_t>(count);
  for (int k = count - 1; k >= 0; --k) {
    s.cell_end[k] = select_u32(s.sorted_key[k + 1] == s.sorted_key[k], s.cell_end[k + 1],
                               static_cast<std::uint32_t>(k + 1));
  }
}

// Spatial reorder: the internal indices become the grid order of the latest build_grid
// (agents sorted by cell, row-major, ties by the old index), so the next passes read
// neighbours from nearby memory. Every per-agent array moves with its agent; ids stored in
// arrays (the neighbour slots, the sort records) are renamed; the kept candidate lists are
// dropped and rebuilt by the next pass (their contents do not change the results).
void CrowdSim::Impl::reorder() {
  const int count = n();
  StepScratch& s = scratch;
  if (count < std::max(2, def.reorder_min_agents) || static_cast<int>(s.sort_recs.size()) != count)
    return;
  // new_of_old[old] = new index; old_of_new[new] = old index (the grid order).
  std::vector<int> old_of_new(count), new_of_old(count);
  bool identity = true;
  for (int k = 0; k < count; ++k) {
    old_of_new[k] = s.sort_recs[k].id;
    new_of_old[s.sort_recs[k].id] = k;
    identity = identity && s.sort_recs[k].id == k;
  }
  if (identity) return;
  auto move_all = [&](auto& v) {
    using V = std::decay_t<decltype(v)>;
    if (static_cast<int>(v.size()) != count) return;  // not in use (sized lazily)
    V out(count);
    for (int k = 0; k < count; ++k) out[k] = std::move(v[old_of_new[k]]);
    v = std::move(out);
  };
  move_all(pos);
  move_all(vel);
  move_all(tgt);
  move_all(group);
  move_all(squad);
  move_all(mode);
  move_all(goal);
  move_all(rec);
  move_all(offset);
  move_all(blend_off);
  move_all(nav_anchor);
  move_all(nav_anchor_t);
  move_all(nav_wp);
  move_all(nav_plan_t);
  move_all(nav_tries);
  move_all(post_side);
  move_all(tgt_ahead);
  move_all(pref);
  move_all(new_vel);
  move_all(prev_pos);
  move_all(s.neighbor_count);
  // Neighbour slots: moved with their agent, and the ids in them renamed.
  {
    const int slot = s.neighbor_slot;
    std::vector<int> ids(s.neighbor_ids.size());
    for (int k = 0; k < count; ++k) {
      const int* src = s.neighbor_ids.data() + static_cast<size_t>(old_of_new[k]) * slot;
      int* dst = ids.data() + static_cast<size_t>(k) * slot;
      for (int q = 0; q < slot; ++q) dst[q] = new_of_old[std::clamp(src[q], 0, count - 1)];
    }
    s.neighbor_ids = std::move(ids);
  }
  // The grid order in the new names is the identity (the keys stay: the cells did not move).
  for (int k = 0; k < count; ++k) s.sort_recs[k].id = k;
  s.lists_built = false;
  std::fill(s.list_starts_with_neighbors.begin(), s.list_starts_with_neighbors.end(), 0);
  // Public ids.
  if (ext_of.empty()) {
    ext_of = old_of_new;
  } else {
    std::vector<int> e(count);
    for (int k = 0; k < count; ++k) e[k] = ext_of[old_of_new[k]];
    ext_of = std::move(e);
  }
  int_of.resize(count);
  for (int k = 0; k < count; ++k) int_of[ext_of[k]] = k;
}

// The public arrays from the internal ones (after every change of the agents' state).
void CrowdSim::Impl::sync_public() {
  const int count = n();
  if (!permuted()) {
    pos_pub = pos;
    vel_pub = vel;
    tgt_pub = tgt;
    group_pub = group;
    squad_pub = squad;
    return;
  }
  pos_pub.resize(count);
  vel_pub.resize(count);
  tgt_pub.resize(count);
  group_pub.resize(count);
  squad_pub.resize(count);
  for_chunks(count, chunk_grain(count), [&](std::size_t begin, std::size_t end) {
    for (int i = static_cast<int>(begin); i < static_cast<int>(end); ++i) {
      const int a = ext_of[i];
      pos_pub[a] = pos[i];
      vel_pub[a] = vel[i];
      tgt_pub[a] = tgt[i];
      group_pub[a] = group[i];
      squad_pub[a] = squad[i];
    }
  });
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

// constrain_move near edges: `edges` [0, ne) the candidates of p0's cell (ne > 0).
Vec2 CrowdSim::Impl::constrain_near_edges(const int* edges, int ne, Vec2 p0, Vec2 p1) const {
  auto first_hit = [&](Vec2 a0, Vec2 a1) {
    const Vec2 r = a1 - a0;
    double t_min = 2;
    for (int k = 0; k < ne; ++k) {
      const ObstacleVertex& v = verts[edges[k]];
      const Vec2 a = v.point, s = verts[v.next].point - a;
      if (cross(s, a0 - a) > 0) continue;  // start is on the inner side of this edge
      const double denom = cross(r, s);
      if (denom <= 1e-300 && denom >= -1e-300) continue;
      if (!(cross(s, r) > 0)) continue;  // moving out of the edge (before the divisions)
      const double t = cross(a - a0, s) / denom;
      const double u = cross(a - a0, r) / denom;
      if (t >= 0 && t <= 1 && u >= -1e-9 && u <= 1 + 1e-9) {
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
  // Disc push-out. An edge is skipped when its distance is >= r; where the squared distance is
  // at least r_sq_up (not below the exact r^2) that holds without the square root (the rounded
  // root of a number >= r^2 is >= r, r being a double).
  const double r = def.radius;
  const double r_sq_up = r * r * (1 + 0x1p-50);
  for (int k = 0; k < ne; ++k) {
    const ObstacleVertex& v = verts[edges[k]];
    const Vec2 a = v.point, b = verts[v.next].point, s = b - a;
    if (cross(s, p - a) > 0) continue;  // inner side
    const double l2 = length_sq(s);
    const double u = std::clamp(dot(p - a, s) / l2, 0.0, 1.0);
    const Vec2 q = a + s * u;
    const Vec2 d = p - q;
    const double d2 = length_sq(d);
    if (d2 >= r_sq_up) continue;
    const double dl = std::sqrt(d2);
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
//
// A sub-step (substep): preferred velocities (compute_pref), the grid order (build_grid), the
// velocity pass (compute_velocities), the moves (acceleration limit, hard obstacle constraint),
// then the separation pass (separate) over the contact pairs the velocity pass found.
//
// The velocity pass gives every agent the velocity nearest its preferred one that ORCA allows
// against its nearest neighbours and obstacle edges. Its phases, in the order they run:
//   once per pass     update_kept_lists (whether the kept lists are rebuilt), pass_constants
//   per agent         obstacle_lines; find_neighbors = bound_search, then search_kept_list
//   (in grid order)     or gather_block + search_block, add_contacts, select_nearest;
//                       add_half_plane_inputs
//   per batch of 16   build_half_planes (every line of the batch in one call), then
//                       solve_linear_programs (four agents at once in solve_four)
// Every phase writes the same values in the same order whichever path it takes (kept list or
// block, vector or scalar kernel, four lanes or one), so the results are the same bits.

// List upkeep: decides whether the kept candidate lists (Verlet lists) still serve, and how
// far they can be trusted. d_i = agent i's move since the lists were built, D = the largest
// d_j. An agent j not in i's list was farther than list_radius[i] then, so it is farther than
// list_radius[i] - d_i - D now: the list holds everything within that. An agent is stale once
// d_i + D exceeds two thirds of the skin (the rest is room for its search radius to grow); the
// lists are rebuilt when a quarter of the agents are stale or fell back to the block search.
// (For agents that move with the rest, d_i = D: the usual rule, D > skin / 3. Agents standing
// still go stale only at D > 2 skin / 3, twice as late.) The lists are what makes the search
// fast: between rebuilds an agent filters its own short list, not its cell's candidate block.
ListUpkeep CrowdSim::Impl::update_kept_lists() {
  StepScratch& s = scratch;
  const int count = n();
  double disp = 0;
  int stale = 0;
  if (s.lists_built) {
    // (Per chunk on the step's threads; a maximum and a count do not depend on the order.)
    const std::size_t grain = chunk_grain(count);
    const std::size_t num_chunks =
        std::max<std::size_t>(1, static_cast<std::size_t>(count) / grain);
    s.chunk_max.assign(num_chunks, 0.0);
    s.chunk_stale.assign(num_chunks, 0);
    double* const moved = s.moved.data();
    for_chunks(count, grain, [&](std::size_t begin, std::size_t end) {
      double d2max = 0;
      for (int i = static_cast<int>(begin); i < static_cast<int>(end); ++i) {
        const double d2 = length_sq(pos[i] - s.list_origin[i]);
        moved[i] = d2;
        d2max = std::max(d2max, d2);
      }
      s.chunk_max[begin / grain] = d2max;
    });
    disp = std::sqrt(*std::max_element(s.chunk_max.begin(), s.chunk_max.end()));
    const double stale_at = 2.0 / 3.0 * s.skin - disp;
    for_chunks(count, grain, [&](std::size_t begin, std::size_t end) {
      int st = 0;
      for (int i = static_cast<int>(begin); i < static_cast<int>(end); ++i) {
        moved[i] = std::sqrt(moved[i]);
        st += moved[i] > stale_at;
      }
      s.chunk_stale[begin / grain] = st;
    });
    for (const int st : s.chunk_stale) stale += st;
  }
  const bool rebuild = !s.lists_built || stale * 4 > count || s.list_misses * 4 > count;
  if (rebuild) {
    s.list_origin = pos;
    disp = 0;
    s.lists_built = true;
  }
  return {rebuild, disp};
}

// The values every phase reads, once per pass.
PassConstants CrowdSim::Impl::pass_constants(double dt, const ListUpkeep& lists) const {
  PassConstants c;
  c.filter = &detail::filter_kernels();
  c.range_sq = def.neighbor_dist * def.neighbor_dist;
  const double range_obst = def.time_horizon_obst * def.max_speed + def.radius;
  c.obst_range_sq = range_obst * range_obst;
  c.inv_th = 1 / def.time_horizon;
  c.inv_th_obst = 1 / def.time_horizon_obst;
  c.inv_dt = 1 / dt;
  c.combined_radius = 2 * def.radius;
  c.radius = def.radius;
  c.max_speed = def.max_speed;
  c.max_nb = def.max_neighbors;
  // The 3 x 3 block holds the disc of radius `cell` around any point of the centre cell
  // (less a hair for the rounding of the cell coordinate).
  c.inner_sq = scratch.cell * scratch.cell * (1 - 1e-9);
  // Contact distance: touching now, or able to touch after this sub-step's moves (both agents
  // at max_speed) and the separation pushes (up to half a radius more; the 1,000-, 10,000- and
  // 100,000-agent circles give the same bits with no margin at all, so pushes into a pair
  // farther apart than this never happened there; a full radius cost 2-3 % more time).
  const double contact_d = 2.5 * def.radius + 2 * def.max_speed * dt;
  c.contact_sq = def.separation_iters > 0 ? contact_d * contact_d : 0;
  c.rebuild = lists.rebuild;
  c.disp = lists.disp;
  return c;
}

// Obstacle half-planes of one agent: the visible edges (agent on their outer side) within
// range, the nearest kMaxObstNeighbors of them by distance (insertion into a short sorted
// array), then RVO2's obstacle lines. Returns the number of lines written to `out`. Only the
// edges of the agent's edge-grid cell are looked at.
int CrowdSim::Impl::obstacle_lines(ChunkScratch& w, Vec2 p, Vec2 v, const PassConstants& c,
                                   OrcaLine* out) {
  if (eg_nx <= 0) return 0;
  double* const od = w.obstacle_dist_sq;
  int* const oe = w.obstacle_edge;
  int ne = 0;
  const int* edges = edge_candidates(p, &ne);
  int nob = 0;
  for (int k = 0; k < ne; ++k) {
    const ObstacleVertex& o1 = verts[edges[k]];
    const Vec2 a = o1.point, b = verts[o1.next].point;
    if (cross(a - p, b - a) >= 0) continue;  // RVO2 leftOf(a, b, p) >= 0: not visible
    const double d = detail::dist_sq_point_segment(a, b, p);
    if (d >= c.obst_range_sq) continue;
    int q;
    if (nob < kMaxObstNeighbors) {
      q = nob++;
    } else {
      if (d >= od[kMaxObstNeighbors - 1]) continue;
      q = kMaxObstNeighbors - 1;
    }
    while (q > 0 && od[q - 1] > d) {
      od[q] = od[q - 1];
      oe[q] = oe[q - 1];
      --q;
    }
    od[q] = d;
    oe[q] = edges[k];
  }
  return detail::obstacle_orca_lines(verts, oe, nob, p, v, c.radius, c.inv_th_obst, out, 0);
}

// Neighbour search of one agent: the max_nb nearest within neighbor_dist (nearest first, ties
// by id) into its neighbor_ids slot, and its contact pairs. From its kept candidate list when
// that provably holds every candidate, else from its cell's candidate block.
void CrowdSim::Impl::find_neighbors(ChunkScratch& w, const PassConstants& c, BlockCursor* block,
                                    AgentSearch* a) {
  StepScratch& s = scratch;
  const int id = a->id;
  a->slot = s.neighbor_ids.data() + static_cast<size_t>(id) * s.neighbor_slot;
  a->nb_dist_sq = w.neighbor_dist_sq;
  a->range_sq = c.range_sq;
  const double have_r = s.list_radius[id] - c.disp - s.moved[id];
  a->list_live = !c.rebuild && have_r > 0;
  a->list = a->list_live ? s.chunks[s.list_chunk[id]]->list_ids.data() + s.list_begin[id] : nullptr;
  a->len = a->list_live ? s.list_len[id] : 0;  // <= kMaxList: the buffers are larger
  bound_search(w, c, a);
  a->need_sq = std::max(a->range_sq, c.contact_sq);
  a->keep_sq = c.max_nb > 0 ? a->range_sq : 0;
  if (a->list_live && have_r * have_r >= a->need_sq) {
    search_kept_list(w, c, a);
  } else {
    w.list_misses += c.rebuild ? 0 : 1;
    const std::int32_t cx = s.sorted_cell_x[a->si], cy = s.sorted_cell_y[a->si];
    if (!block->valid || cx != block->cx || cy != block->cy) gather_block(w, block, cx, cy);
    search_block(w, c, *block, a);
  }
  if (a->nc > 0) add_contacts(w, *a);
  select_nearest(w, c, a);
  // The list now starts with the neighbours just found (kept-list search or a rebuilt list);
  // after a block search it does not.
  s.list_starts_with_neighbors[id] = a->sorted || a->relist;
}

// Search bound: when the agent had max_nb neighbours, their current distances bound this
// search (exact: only agents farther than max_nb known ones are dropped). Narrows range_sq;
// in a dense crowd it is what lets the search stay in the 3 x 3 cells.
void CrowdSim::Impl::bound_search(ChunkScratch& w, const PassConstants& c, AgentSearch* a) {
  StepScratch& s = scratch;
  if (!(c.max_nb > 0 && s.neighbor_count[a->id] == c.max_nb)) return;
  double bound = 0;
  if (a->list_live && s.list_starts_with_neighbors[a->id]) {
    // They head the list (len >= max_nb): measure the whole list once (search_kept_list
    // splits it by these distances).
    if (a->len < kVectorFilterMin) {
      detail::list_dist_scalar(a->list, a->len, pos.data(), a->p, w.kept_dist_sq);
    } else {
      c.filter->list_dist(a->list, a->len, pos.data(), a->p, w.kept_dist_sq);
    }
    for (int k = 0; k < c.max_nb; ++k) bound = std::max(bound, w.kept_dist_sq[k]);
    a->have_list_dist = true;
  } else {
    // (The slot holds valid ids up to neighbor_slot, a multiple of 4.)
    bound = c.filter->bound(a->slot, c.max_nb, pos.data(), a->p);
  }
  // Strictly above the bound: the farthest known agent itself must still be accepted.
  a->range_sq = std::min(a->range_sq, bound * (1 + 1e-12) + 1e-300);
}

// Kept-list search: the list holds every candidate; one branch-free pass (positions by id)
// splits it into contacts, candidates in range and the rest. The list is kept in the order of
// the last sub-step's distances (in range first, nearest first), so the candidates arrive
// nearly sorted and an insertion sort rarely moves anything (its branches are then predicted);
// the new order is written back.
void CrowdSim::Impl::search_kept_list(ChunkScratch& w, const PassConstants& c, AgentSearch* a) {
  const detail::FilterKernels& filter = *c.filter;
  std::uint32_t* const ct = w.found_contacts.data();
  std::uint32_t* const cj = w.found_ids.data();
  double* const cd = w.found_dist_sq.data();
  std::uint32_t* const rest = w.kept_rest;
  const std::uint32_t self = static_cast<std::uint32_t>(a->id);
  // Short lists (sparse crowds) are not worth a call and the vector set-up.
  const bool short_list = a->len < kVectorFilterMin;
  detail::FilterCounts fc;
  if (a->have_list_dist) {
    fc = short_list ? detail::split_list_scalar(a->list, w.kept_dist_sq, a->len, c.contact_sq,
                                                a->keep_sq, self, ct, cj, cd, rest)
                    : filter.split_list(a->list, w.kept_dist_sq, a->len, c.contact_sq, a->keep_sq,
                                        self, ct, cj, cd, rest);
  } else {
    fc = short_list ? detail::filter_list_scalar(a->list, a->len, pos.data(), a->p, c.contact_sq,
                                                 a->keep_sq, self, ct, cj, cd, rest)
                    : filter.list(a->list, a->len, pos.data(), a->p, c.contact_sq, a->keep_sq, self,
                                  ct, cj, cd, rest);
  }
  a->nc = fc.a;
  a->nr = fc.b;
  const std::uint32_t no = fc.c;
  for (std::uint32_t t = 1; t < a->nr; ++t) {
    const double d = cd[t];
    const std::uint32_t j = cj[t];
    std::uint32_t q = t;
    // Equal distances: the lower id first (as in the other sorts, so the order does not
    // depend on which search found the candidates).
    while (q > 0 && (cd[q - 1] > d || (cd[q - 1] == d && cj[q - 1] > j))) {
      cd[q] = cd[q - 1];
      cj[q] = cj[q - 1];
      --q;
    }
    cd[q] = d;
    cj[q] = j;
  }
  if (a->len > 0) {  // (memcpy needs valid pointers even for 0 bytes)
    std::memcpy(a->list, cj, a->nr * sizeof(std::uint32_t));
    std::memcpy(a->list + a->nr, rest, no * sizeof(std::uint32_t));
  }
  a->sorted = true;
}

namespace {
// Past the cell `key` if sorted position `at` is in it (branch-free: whether a cell is empty
// is unpredictable).
inline std::uint32_t skip_cell(const std::uint64_t* sorted_key, const std::uint32_t* cell_end,
                               std::uint32_t at, std::uint64_t key) {
  return select_u32(sorted_key[at] == key, cell_end[at], at);
}
// Appends sorted positions [from, to) to the candidate block at entry m; returns the new end.
inline std::uint32_t append_run(const Vec2* sorted_pos, const int* sorted_id, std::uint32_t from,
                                std::uint32_t to, double* bx, double* by, std::uint32_t* bid,
                                std::uint32_t m) {
  for (std::uint32_t j = from; j < to; ++j, ++m) {
    bx[m] = sorted_pos[j].x;
    by[m] = sorted_pos[j].y;
    bid[m] = static_cast<std::uint32_t>(sorted_id[j]);
  }
  return m;
}
}  // namespace

// Candidate gathering, once per cell (agents are visited in cell order): the agents of the
// 5 x 5 cells around (cx, cy) into the structure-of-arrays block, the 3 x 3 cells first. Each
// row of cells is one run of the sorted order: its start comes from a per-row cursor that only
// moves forward, the cell boundaries inside it from the run ends (cell_end), so gathering
// costs a few steps per row plus the copy.
void CrowdSim::Impl::gather_block(ChunkScratch& w, BlockCursor* block, std::int32_t cx,
                                  std::int32_t cy) {
  static_assert(kCellsPerRange == 2, "the candidate block is 5 x 5 cells");
  StepScratch& s = scratch;
  const std::uint64_t* const sk = s.sorted_key.data();
  const std::uint32_t* const end = s.cell_end.data();
  const bool first = !block->valid;
  block->valid = true;
  block->cx = cx;
  block->cy = cy;
  // Per row r: [row_begin, inner_begin) the cells cx - 2 .. cx - 1, [inner_begin, inner_end)
  // cx - 1 .. cx + 1, [inner_end, row_end) cx + 2.
  std::uint32_t row_begin[5], inner_begin[5], inner_end[5], row_end[5];
  for (int r = 0; r < 5; ++r) {
    const std::int32_t qy = cy + r - 2;
    const std::uint64_t k0 = cell_key(cx - 2, qy);
    // (A chunk's first block: the row's start found by bisection, not walked from the start.)
    std::uint32_t k = !first ? block->row_start[r]
                             : static_cast<std::uint32_t>(
                                   std::lower_bound(sk, sk + scratch.sorted_id.size(), k0) - sk);
    while (sk[k] < k0) k = end[k];
    block->row_start[r] = k;
    row_begin[r] = k;
    k = skip_cell(sk, end, k, k0);
    inner_begin[r] = k;
    for (int dx = -1; dx <= 1; ++dx) k = skip_cell(sk, end, k, cell_key(cx + dx, qy));
    inner_end[r] = k;
    row_end[r] = skip_cell(sk, end, k, cell_key(cx + 2, qy));
  }
  std::uint32_t total = 0;
  for (int r = 0; r < 5; ++r) total += row_end[r] - row_begin[r];
  if (w.block_x.size() < total + kFilterSlack) {
    const size_t cap = std::max<size_t>(total + kFilterSlack, 2 * w.block_x.size());
    for (auto* v : {&w.block_x, &w.block_y, &w.found_dist_sq}) v->resize(cap);
    for (auto* v : {&w.block_id, &w.found_contacts, &w.found_ids, &w.found_list_rest})
      v->resize(cap);
  }
  const Vec2* const sp = s.sorted_pos.data();
  const int* const sid = s.sorted_id.data();
  double* const bx = w.block_x.data();
  double* const by = w.block_y.data();
  std::uint32_t* const bid = w.block_id.data();
  std::uint32_t m = 0;
  for (int r = 1; r <= 3; ++r)
    m = append_run(sp, sid, inner_begin[r], inner_end[r], bx, by, bid, m);
  block->n_inner = m;
  for (int r = 1; r <= 3; ++r) {
    m = append_run(sp, sid, row_begin[r], inner_begin[r], bx, by, bid, m);
    m = append_run(sp, sid, inner_end[r], row_end[r], bx, by, bid, m);
  }
  m = append_run(sp, sid, row_begin[0], row_end[0], bx, by, bid, m);
  m = append_run(sp, sid, row_begin[4], row_end[4], bx, by, bid, m);
  block->n_all = m;
}

// Block search: one branch-free pass over the candidate block (its comparisons are
// unpredictable; mispredicted branches were about half the cost of a plain loop) keeps the
// contact pairs (each once: the larger id), the candidates in range and, on a rebuild, the
// agent's new list (everything within the needed radius + skin). When the needed radius fits
// in one cell (dense crowds), only the 3 x 3 part is scanned.
void CrowdSim::Impl::search_block(ChunkScratch& w, const PassConstants& c, const BlockCursor& block,
                                  AgentSearch* a) {
  StepScratch& s = scratch;
  const double list_r = std::sqrt(a->need_sq) + s.skin;
  const double list_sq = c.rebuild ? list_r * list_r : 0;
  const double scan_sq = std::max(a->need_sq, list_sq);
  const bool inner_only = scan_sq <= c.inner_sq;
  const std::uint32_t n_scan = inner_only ? block.n_inner : block.n_all;
  const std::uint32_t self = static_cast<std::uint32_t>(a->id);
  // (After gather_block: it may have grown the buffers.)
  std::uint32_t* const ct = w.found_contacts.data();
  std::uint32_t* const cj = w.found_ids.data();
  double* const cd = w.found_dist_sq.data();
  // The new list's entries beyond the kept range (those in it follow from select_nearest).
  // Not a rebuild: list_sq is 0, so nothing is counted.
  std::uint32_t* const rest = c.rebuild ? w.found_list_rest.data() : w.kept_rest;
  const detail::FilterCounts fc =
      n_scan < kVectorFilterMin
          ? detail::filter_block_scalar(w.block_x.data(), w.block_y.data(), w.block_id.data(),
                                        n_scan, a->p, c.contact_sq, a->keep_sq, list_sq, self, ct,
                                        cj, cd, rest)
          : c.filter->block(w.block_x.data(), w.block_y.data(), w.block_id.data(), n_scan, a->p,
                            c.contact_sq, a->keep_sq, list_sq, self, ct, cj, cd, rest);
  a->nc = fc.a;
  a->nr = fc.b;
  const std::uint32_t nl = fc.c;
  if (c.rebuild) {
    // A list covers at most the scanned block (radius cell or 2 cell). (By the radius
    // scanned, not by the counts: with the outer cells empty, n_all equals n_inner, and the
    // list still covers 2 cell.)
    const double covered = inner_only ? s.cell : 2 * s.cell;
    const std::uint32_t len_new = a->nr + nl;
    const bool keep = len_new <= kMaxList;
    // The list in the kept-list order: the candidates in range, nearest first (written by
    // select_nearest), then the rest; the next sub-step finds it nearly sorted.
    const std::uint32_t base = static_cast<std::uint32_t>(w.list_ids.size());
    w.list_ids.resize(base + (keep ? len_new : 0));
    if (keep && nl > 0)
      std::memcpy(w.list_ids.data() + base + a->nr, rest, nl * sizeof(std::uint32_t));
    s.list_begin[a->id] = base;
    s.list_chunk[a->id] = static_cast<std::uint16_t>(w.index);
    s.list_len[a->id] = keep ? len_new : 0;
    s.list_radius[a->id] = keep ? std::min(list_r, covered * (1 - 1e-9)) : 0;
    a->relist = keep;
  }
}

// Contact pairs of the agent, by partner id (the list and the block find them in different
// orders; the separation pass must see one order).
void CrowdSim::Impl::add_contacts(ChunkScratch& w, const AgentSearch& a) {
  std::uint32_t* const ct = w.found_contacts.data();
  for (std::uint32_t t = 1; t < a.nc; ++t) {
    const std::uint32_t partner = ct[t];
    std::uint32_t q = t;
    for (; q > 0 && ct[q - 1] > partner; --q) ct[q] = ct[q - 1];
    ct[q] = partner;
  }
  const size_t c0 = w.contacts.size();
  w.contacts.resize(c0 + a.nc);
  Contact* const out = w.contacts.data() + c0;
  for (std::uint32_t t = 0; t < a.nc; ++t) out[t] = {a.id, static_cast<int>(ct[t])};
}

namespace {
// Orders candidates (indices into found_ids / found_dist_sq) nearest first, ties by id.
struct NearerCandidate {
  const double* dist_sq;
  const std::uint32_t* ids;
  bool operator()(std::uint32_t u, std::uint32_t w) const {
    return dist_sq[u] < dist_sq[w] || (dist_sq[u] == dist_sq[w] && ids[u] < ids[w]);
  }
};
}  // namespace

// The max_nb nearest candidates, sorted by distance (ties: lower id first), into the agent's
// slot, and on a rebuild the head of its new list in the same order: a kept list is sorted
// already; else small candidate sets by rank (branch-free, O(nr^2), one loop of fixed trip
// count), long ones (no bound yet in a dense crowd) by partial sort.
void CrowdSim::Impl::select_nearest(ChunkScratch& w, const PassConstants& c, AgentSearch* a) {
  StepScratch& s = scratch;
  int* const nj = a->slot;
  std::uint32_t* const cj = w.found_ids.data();
  double* const cd = w.found_dist_sq.data();
  const std::uint32_t nr = a->nr;
  if (a->sorted) {
    a->nnb = std::min(static_cast<int>(nr), c.max_nb);
    // The whole slot (a trip count fixed for the run, so no mispredicted exit; the entries past
    // nnb are ignored; found_ids is longer than any slot).
    copy_id_groups(nj, cj, s.neighbor_slot);
    a->nb_dist_sq = cd;
  } else if (nr <= kRankSortMax) {
    double* const nd = w.neighbor_dist_sq;
    std::uint32_t* const new_list = a->relist ? w.list_ids.data() + s.list_begin[a->id] : nullptr;
    for (std::uint32_t t = 0; t < nr; ++t) {
      const double d = cd[t];
      // Nearer candidates plus equal ones of lower id; the same trip count for every t, so
      // the loop exit is predicted.
      const std::uint32_t jt = cj[t];
      std::int64_t rank = 0;
      for (std::uint32_t u = 0; u < nr; ++u) rank += (cd[u] < d) | ((cd[u] == d) & (cj[u] < jt));
      if (a->relist) new_list[rank] = jt;  // (ranks are distinct: ids are)
      if (rank < c.max_nb) {
        nd[rank] = d;
        nj[rank] = static_cast<int>(cj[t]);
      }
    }
    a->nnb = std::min(static_cast<int>(nr), c.max_nb);
  } else {
    double* const nd = w.neighbor_dist_sq;
    std::uint32_t* const ord = w.found_contacts.data();  // contacts are already stored
    for (std::uint32_t t = 0; t < nr; ++t) ord[t] = t;
    const std::uint32_t k = std::min<std::uint32_t>(nr, static_cast<std::uint32_t>(c.max_nb));
    const NearerCandidate nearer{cd, cj};
    if (a->relist) {
      std::sort(ord, ord + nr, nearer);
      std::uint32_t* const new_list = w.list_ids.data() + s.list_begin[a->id];
      for (std::uint32_t t = 0; t < nr; ++t) new_list[t] = cj[ord[t]];
    } else {
      std::partial_sort(ord, ord + k, ord + nr, nearer);
    }
    for (std::uint32_t t = 0; t < k; ++t) {
      nd[t] = cd[ord[t]];
      nj[t] = static_cast<int>(cj[ord[t]]);
    }
    a->nnb = static_cast<int>(k);
  }
}

// Half-plane inputs of one agent (batch slot `slot`, its lines from `first_line`): each
// neighbour's position and velocity relative to the agent's, the agent's velocity and LP start
// (the preferred velocity clamped to the speed disc) per line, so the lines of the whole batch
// go in one call. Coincident neighbours get a seeded antisymmetric direction. Returns the
// batch's line count after this agent.
int CrowdSim::Impl::add_half_plane_inputs(ChunkScratch& w, const PassConstants& c,
                                          const AgentSearch& a, Vec2 v, int slot, int first_line) {
  StepScratch& s = scratch;
  const int id = a.id;
  const int nnb = a.nnb;
  int* const nj = a.slot;
  double* const nd = a.nb_dist_sq;
  s.neighbor_count[id] = static_cast<std::uint8_t>(nnb);
  w.batch_num_neighbors[slot] = nnb;
  w.batch_first_line[slot] = first_line;
  // Padding up to the next multiple of 4, read by the vector kernel: 3 fixed stores, the ones
  // past the slot clamped to its last entry (nnb < neighbor_slot, so never a neighbour).
  for (int q = 0; q < 3; ++q) {
    nj[std::min(nnb + q, s.neighbor_slot - 1)] = id;
    nd[nnb + q] = 1;  // (nb_dist_sq has at least 4 entries past any nnb)
  }
  const Vec2 start = detail::lp2_start(pref[id], c.max_speed);
  w.batch_start[slot] = start;
  const int f = first_line;
  std::uint64_t coincident =
      c.filter->rel(nj, nd, nnb, pos.data(), vel.data(), a.p, v, start, w.rel_pos_x + f,
                    w.rel_pos_y + f, w.rel_vel_x + f, w.rel_vel_y + f, w.own_vel_x + f,
                    w.own_vel_y + f, w.start_x + f, w.start_y + f);
  while (coincident != 0) {
    const int k = __builtin_ctzll(coincident);
    coincident &= coincident - 1;
    const Vec2 rel_pos = pair_direction(id, nj[k]) * 1e-6;
    w.rel_pos_x[f + k] = rel_pos.x;
    w.rel_pos_y[f + k] = rel_pos.y;
  }
  return first_line + nnb;
}

// Half-plane batch: the ORCA lines of every neighbour of the batch's agents in one call (a few
// lines per call leave the vector units waiting on sqrt and division latency; a batch keeps
// them busy), with the flags of the lines each agent's LP start violates, counted up.
void CrowdSim::Impl::build_half_planes(ChunkScratch& w, const PassConstants& c, int num_lines) {
  detail::agent_orca_lines(w.rel_pos_x, w.rel_pos_y, w.rel_vel_x, w.rel_vel_y, w.own_vel_x,
                           w.own_vel_y, w.start_x, w.start_y, num_lines, c.combined_radius,
                           c.inv_th, c.inv_dt, w.agent_lines, w.start_violates);
  w.violated_before[0] = 0;
  for (int k = 0; k < num_lines; ++k)
    w.violated_before[k + 1] = w.violated_before[k] + (w.start_violates[k] > 0);
}

// Linear programs of the batch's agents (sorted positions [b0, b1)): an agent with no obstacle
// lines and no violated line keeps its start (linear_program2 would return it unchanged; the
// usual case outside a jam); agents with at most kLp2x4MaxLines lines go through the 2-D
// program four at a time (solve_four), the others one at a time; obstacle lines come first
// (the 3-D fallback keeps them hard).
void CrowdSim::Impl::solve_linear_programs(ChunkScratch& w, const PassConstants& c, int b0,
                                           int b1) {
  StepScratch& s = scratch;
  int queued[4];
  int num_queued = 0;
  for (int si = b0; si < b1; ++si) {
    const int slot = si - b0;
    const int id = s.sorted_id[si];
    const int num_obst_lines = w.batch_num_obstacle_lines[slot];
    const int nnb = w.batch_num_neighbors[slot];
    const int first = w.batch_first_line[slot];
    const int num_lines = num_obst_lines + nnb;
    const bool start_ok =
        num_obst_lines == 0 && w.violated_before[first + nnb] == w.violated_before[first];
    // Without obstacle lines, the batch's lines in place; with them, a copy (obstacle lines
    // first) in the lane's or the single program's buffer.
    const OrcaLine* ln = w.agent_lines + first;
    const bool four = !start_ok && num_lines <= detail::kLp2x4MaxLines;
    if (num_obst_lines > 0) {
      OrcaLine* const buf = four ? w.queued_lines[num_queued] : w.lp_lines;
      for (int k = 0; k < num_obst_lines; ++k) buf[k] = w.batch_obstacle_lines[slot][k];
      for (int k = 0; k < nnb; ++k) buf[num_obst_lines + k] = ln[k];
      ln = buf;
    }
    Vec2 result = w.batch_start[slot];
    if (four) {
      queued[num_queued++] = slot;
      if (num_queued == 4) {
        solve_four(w, c.max_speed, b0, queued, 4);
        num_queued = 0;
      }
      continue;
    }
    if (!start_ok) {
      const int fail =
          detail::linear_program2(ln, num_lines, c.max_speed, pref[id], false, &result);
      if (fail < num_lines) {
        detail::linear_program3(ln, num_lines, num_obst_lines, fail, c.max_speed, &result,
                                w.lp3_scratch);
      }
    }
    if (!is_finite(result)) result = {0, 0};
    new_vel[id] = result;
  }
  if (num_queued > 0) solve_four(w, c.max_speed, b0, queued, num_queued);
}

// Four agents' 2-D programs at once, one per vector lane (the same results as one at a time;
// see linear_program2_x4): the scalar program's cost was mostly the mispredicted test of each
// line and the latency of the 1-D programs. `count` [1, 4] batch slots; unused lanes are empty.
// Lane k of an agent with obstacle lines reads them, then its agent lines, from queued_lines[k].
void CrowdSim::Impl::solve_four(ChunkScratch& w, double max_speed, int b0, const int* slots,
                                int count) {
  StepScratch& s = scratch;
  const OrcaLine* lines[4];
  int num_lines[4], num_obst[4];
  Vec2 lane_pref[4], lane_start[4], lane_result[4];
  int fail[4];
  for (int k = 0; k < 4; ++k) {
    const bool used = k < count;
    const int slot = slots[used ? k : 0];
    num_obst[k] = used ? w.batch_num_obstacle_lines[slot] : 0;
    lines[k] = num_obst[k] > 0 ? w.queued_lines[k] : w.agent_lines + w.batch_first_line[slot];
    num_lines[k] = used ? num_obst[k] + w.batch_num_neighbors[slot] : 0;
    lane_pref[k] = pref[s.sorted_id[b0 + slot]];
    lane_start[k] = w.batch_start[slot];
  }
  detail::linear_program2_x4(lines, num_lines, max_speed, lane_pref, lane_start, lane_result, fail);
  for (int k = 0; k < count; ++k) {
    Vec2 result = lane_result[k];
    if (fail[k] < num_lines[k]) {
      detail::linear_program3(lines[k], num_lines[k], num_obst[k], fail[k], max_speed, &result,
                              w.lp3_scratch);
    }
    if (!is_finite(result)) result = {0, 0};
    new_vel[s.sorted_id[b0 + slots[k]]] = result;
  }
}

// One chunk of the velocity pass: new_vel of the agents at sorted positions [begin, end), in
// batches of kAgentBatch (the phases above).
void CrowdSim::Impl::velocity_chunk(ChunkScratch& w, const PassConstants& c, int begin, int end) {
  StepScratch& s = scratch;
  if (w.found_dist_sq.size() < kMaxList + kFilterSlack) {  // a kept list is filtered into these
    for (auto* v : {&w.block_x, &w.block_y, &w.found_dist_sq}) v->resize(kMaxList + kFilterSlack);
    for (auto* v : {&w.block_id, &w.found_contacts, &w.found_ids, &w.found_list_rest})
      v->resize(kMaxList + kFilterSlack);
  }
  w.contacts.clear();
  w.list_misses = 0;
  if (c.rebuild) w.list_ids.clear();  // every list is rebuilt in this pass
  BlockCursor block;
  for (int b0 = begin; b0 < end; b0 += kAgentBatch) {
    const int b1 = std::min(end, b0 + kAgentBatch);
    int num_lines = 0;
    for (int si = b0; si < b1; ++si) {
      const int slot = si - b0;
      AgentSearch a;
      a.si = si;
      a.id = s.sorted_id[si];
      a.p = s.sorted_pos[si];
      const Vec2 v = vel[a.id];
      w.batch_num_obstacle_lines[slot] = obstacle_lines(w, a.p, v, c, w.batch_obstacle_lines[slot]);
      find_neighbors(w, c, &block, &a);
      num_lines = add_half_plane_inputs(w, c, a, v, slot, num_lines);
    }
    build_half_planes(w, c, num_lines);
    solve_linear_programs(w, c, b0, b1);
  }
}

// Agents per chunk of a parallel loop over `count` agents: about four chunks per thread (a
// thread that the busy machine holds up leaves its chunks to the others), whole batches, and
// at least kMinChunk agents. One chunk when the step runs on one thread.
std::size_t CrowdSim::Impl::chunk_grain(int count) const {
  const int threads = pool ? static_cast<int>(pool->threads()) : 1;
  if (threads <= 1) return static_cast<std::size_t>(std::max(count, 1));
  const int g = (count / (4 * threads)) & ~(kAgentBatch - 1);
  return static_cast<std::size_t>(std::max(g, kMinChunk));
}

// Runs body(begin, end) over [0, count) in chunks of `grain` (chunk_grain): on the pool's
// threads, or in one call on this thread.
void CrowdSim::Impl::for_chunks(int count, std::size_t grain,
                                const std::function<void(std::size_t, std::size_t)>& body) {
  if (count <= 0) return;
  if (!pool || static_cast<std::size_t>(count) <= grain) {
    body(0, static_cast<std::size_t>(count));
  } else {
    pool->parallel_for(static_cast<std::size_t>(count), grain, body);
  }
}

// The velocity pass: new_vel of every agent. The agents (in grid order) are cut into chunks
// (parallel.h: chunk k holds [k grain, (k + 1) grain), the last one the rest), each with its
// own scratch; each agent's result depends only on the state before the pass, and the
// chunks' contact pairs are joined in chunk order, i.e. in grid order as from one chunk: the
// same bits for any thread count.
void CrowdSim::Impl::compute_velocities(double dt) {
  const int count = n();
  StepScratch& s = scratch;
  const PassConstants c = pass_constants(dt, update_kept_lists());
  const std::size_t grain = chunk_grain(count);
  const std::size_t num_chunks = std::max<std::size_t>(1, static_cast<std::size_t>(count) / grain);
  while (s.chunks.size() < num_chunks) {
    s.chunks.push_back(std::make_unique<ChunkScratch>());
    s.chunks.back()->index = static_cast<int>(s.chunks.size() - 1);
  }
  for_chunks(count, grain, [&](std::size_t begin, std::size_t end) {
    velocity_chunk(*s.chunks[begin / grain], c, static_cast<int>(begin), static_cast<int>(end));
  });
  s.contacts.clear();
  s.list_misses = 0;
  for (std::size_t k = 0; k < num_chunks; ++k) {
    const ChunkScratch& w = *s.chunks[k];
    s.contacts.insert(s.contacts.end(), w.contacts.begin(), w.contacts.end());
    s.list_misses += w.list_misses;
  }
}

// Two routed agents of one group whose straight ways to their places cross (they were
// swapped round by the flow: round a post on the other side, past a slower one) take each
// other's places when that shortens the pair's two ways by more than kSwapGain. Without it
// they cross back through each other, and where a post stands between, the pair and those
// beside them press against it. Each sub-step looks at every kSwapEvery-th agent and its
// neighbours of the latest velocity pass, one at a time in agent order (the same bits for any
// thread count). An agent more than kSwapReach from its place (the tail of a crowd filing
// through a pass) follows a route whose bends the straight ways do not see: it keeps its place.
namespace {
constexpr double kSwapGain = 0.5;  // m the pair's two ways must shorten by
constexpr int kSwapEvery = 8;      // sub-steps between two looks at one agent
constexpr double kSwapReach = 20;  // m: an agent farther from its place does not swap
}  // namespace

void CrowdSim::Impl::swap_places() {
  const int count = n();
  const StepScratch& sc = scratch;
  if (!nav || static_cast<int>(sc.neighbor_count.size()) != count ||
      static_cast<int>(tgt_ahead.size()) != count || static_cast<int>(nav_wp.size()) != count ||
      !(ahead_valid && ahead_time == time))
    return;
  // The places now (placed by the previous sub-step; a new command or new agents drop them).
  const std::vector<Vec2>& place = tgt_ahead;
  auto routed = [&](int i) {
    return mode[i] == kCommand && recs[rec[i]].groups[group[i]].route != nullptr;
  };
  const int phase = static_cast<int>(step_count % kSwapEvery);
  for (int i = phase; i < count; i += kSwapEvery) {
    if (!routed(i)) continue;
    const double di = length(place[i] - pos[i]);
    if (di > kSwapReach) continue;
    const int* nb = sc.neighbor_ids.data() + static_cast<size_t>(i) * sc.neighbor_slot;
    int best = -1;
    double best_gain = kSwapGain;
    for (int q = 0; q < sc.neighbor_count[i]; ++q) {
      const int j = nb[q];
      if (j < 0 || j >= count || j == i || rec[j] != rec[i] || group[j] != group[i] ||
          mode[j] != kCommand)
        continue;
      const double dj = length(place[j] - pos[j]);
      if (dj > kSwapReach) continue;
      const double gain = di + dj - length(place[j] - pos[i]) - length(place[i] - pos[j]);
      if (gain > best_gain) {
        best_gain = gain;
        best = j;
      }
    }
    // A way through a wall (the other arm of a hairpin) is not shorter.
    if (best < 0 || !nav->straight_walkable_walls(pos[i], place[best]) ||
        !nav->straight_walkable_walls(pos[best], place[i]))
      continue;
    const int j = best;
    std::swap(offset[i], offset[j]);
    std::swap(blend_off[i], blend_off[j]);
    std::swap(tgt[i], tgt[j]);
    std::swap(tgt_ahead[i], tgt_ahead[j]);
    nav_wp[i].clear();  // their own ways led to the other places
    nav_wp[j].clear();
    ++swaps;
  }
}

void CrowdSim::Impl::substep(double dt) {
  const int count = n();
  if (def.swap_places) swap_places();
  compute_pref(dt);
  build_grid();
  compute_velocities(dt);
  const double max_dv = std::isfinite(def.max_accel) ? def.max_accel * dt : -1;
  const bool have_obst = eg_nx > 0;
  const std::size_t grain = chunk_grain(count);
  // The moves: each agent's own (on the step's threads).
  for_chunks(count, grain, [&](std::size_t begin, std::size_t end) {
    for (int i = static_cast<int>(begin); i < static_cast<int>(end); ++i) {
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
  });
  if (def.separation_iters > 0) {
    // Gauss-Seidel passes until the worst overlap is below 0.2 % of the contact distance.
    for (int it = 0; it < def.separation_iters; ++it) {
      if (separate() < 0.002 * 2 * def.radius) break;
    }
    // Velocities follow the corrected motion (position-based dynamics), so agents stop pushing
    // into each other; capped at max_speed.
    const double inv_dt = 1 / dt;
    const double vmax_sq = def.max_speed * def.max_speed;
    for_chunks(count, grain, [&](std::size_t begin, std::size_t end) {
      for (int i = static_cast<int>(begin); i < static_cast<int>(end); ++i) {
        Vec2 v = (pos[i] - prev_pos[i]) * inv_dt;
        const double l2 = length_sq(v);
        if (l2 > vmax_sq) v *= def.max_speed / std::sqrt(l2);
        vel[i] = v;
      }
    });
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
  const bool backward = (scratch.separation_pass++ & 1) != 0;
  const std::vector<Contact>& contacts = scratch.contacts;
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
  // The new agent's public id is its internal index (both the agent count so far).
  const int id = s.n() - 1;
  if (s.permuted()) {
    s.ext_of.push_back(id);
    s.int_of.push_back(id);
  }
  s.pos_pub.push_back(p);
  s.vel_pub.push_back({0, 0});
  s.tgt_pub.push_back(p);
  s.group_pub.push_back(-1);
  s.squad_pub.push_back(0);
  return id;
}

void CrowdSim::clear_agents() {
  Impl& s = *impl_;
  for (auto* v : {&s.pos, &s.vel, &s.tgt, &s.goal, &s.offset, &s.blend_off}) v->clear();
  s.group.clear();
  s.squad.clear();
  s.mode.clear();
  s.rec.clear();
  s.recs.clear();
  s.ext_of.clear();
  s.int_of.clear();
  s.nav_anchor.clear();  // re-sized at the next step
  s.resize_scratch();
  s.sync_public();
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
  s.sync_public();
}

const std::vector<Obstacle>& CrowdSim::obstacles() const {
  return impl_->obstacles;
}

void CrowdSim::set_navmesh(std::shared_ptr<const NavMesh> nav) {
  impl_->nav = std::move(nav);
  impl_->build_post_grid();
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
long CrowdSim::swaps() const {
  return impl_->swaps;
}

void CrowdSim::set_velocity(int public_id, Vec2 v) {
  Impl& s = *impl_;
  assert(public_id >= 0 && public_id < s.n() && "set_velocity: agent index out of range");
  if (public_id < 0 || public_id >= s.n() || !is_finite(v)) return;
  const int agent = s.to_int(public_id);
  const double sp = length(v);
  s.vel[agent] = sp > s.def.max_speed && sp > 0 ? v * (s.def.max_speed / sp) : v;
  s.vel_pub[public_id] = s.vel[agent];
}

void CrowdSim::set_goal(int public_id, Vec2 goal) {
  Impl& s = *impl_;
  assert(public_id >= 0 && public_id < s.n() && "set_goal: agent index out of range");
  if (public_id < 0 || public_id >= s.n() || !is_finite(goal)) return;
  const int agent = s.to_int(public_id);
  s.release_rec(agent);
  s.ahead_valid = false;
  s.mode[agent] = Impl::kGoal;
  s.goal[agent] = goal;
  s.group[agent] = -1;
  s.group_pub[public_id] = -1;
}

Status CrowdSim::command(const std::vector<int>& public_ids, const CrowdMotion& motion,
                         const CommandParams& params, CommandId* id) {
  Impl& s = *impl_;
  std::vector<int> agents = public_ids;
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
  for (int& a : agents) a = s.to_int(a);

  // Current targets (before this command), so the blend starts exactly there (target_at's
  // values, each group's pose computed once). Between steps (the usual case in play) the last
  // sub-step has placed them already, for this very time: the same values, not placed again.
  const int na = static_cast<int>(agents.size());
  std::vector<Vec2> cur_tgt(na), x(na);
  const bool placed =
      s.ahead_valid && s.ahead_time == s.time && s.tgt_ahead.size() == static_cast<size_t>(s.n());
  if (!placed) s.fill_poses(s.time, &s.poses_now);
  for (int k = 0; k < na; ++k) {
    const int i = agents[k];
    cur_tgt[k] = s.mode[i] != Impl::kCommand ? s.goal[i]
                 : placed                    ? s.tgt_ahead[i]
                                             : s.placed_target(s.poses_now, i);
    x[k] = s.pos[i];
  }
  s.ahead_valid = false;  // the commanded agents' targets change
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
  std::vector<Vec2> start(ng), end(ng), start_vel(ng);
  std::vector<double> weights(ng);
  for (int g = 0; g < ng; ++g) {
    const MotionGroup& mg = motion.groups[g];
    Impl::GroupTrack& tr = r.groups[g];
    tr.mean.resize(r.steps);
    tr.a.resize(r.steps);
    const M22 s0_inv = inverse(sqrtm(floor_cov(mg.steps[0].cov)));
    for (int i = 0; i < r.steps; ++i) {
      tr.mean[i] = frame.to_world(mg.steps[i].mean);
      // S_i R(turn_i) S_0^-1: takes the start's formation to step i's covariance, turned.
      const double th = mg.turn_at(i);
      const M22 rot{std::cos(th), -std::sin(th), std::sin(th), std::cos(th)};
      M22 a = mat_mul(mat_mul(sqrtm(floor_cov(mg.steps[i].cov)), rot), s0_inv);
      const double fn = std::sqrt(a.a * a.a + a.b * a.b + a.c * a.c + a.d * a.d);
      if (!(fn <= kMaxAffineNorm)) {
        const double k = std::isfinite(fn) ? kMaxAffineNorm / fn : 0;
        a = {a.a * k, a.b * k, a.c * k, a.d * k};
      }
      tr.a[i] = a;
    }
    start[g] = tr.mean[0];
    end[g] = tr.mean[r.steps - 1];
    // The group's velocity over its first step interval (world, m/s at this playback speed).
    start_vel[g] =
        r.steps > 1 && r.dur > 0 ? (tr.mean[1] - tr.mean[0]) * ((r.steps - 1) / r.dur) : Vec2(0, 0);
    weights[g] = mg.weight;
  }

  // Assignment: proportional counts, minimal travel (+ a small end-position term, + the
  // velocity mismatch times assign_velocity_time: for agents at rest that term is |group
  // velocity|, the same for every agent of a group, so with fixed counts it changes nothing).
  std::vector<double> cost(static_cast<size_t>(na) * ng);
  const double tv = s.def.assign_velocity_time;
  for (int k = 0; k < na; ++k) {
    const Vec2 vk = s.vel[agents[k]];
    for (int g = 0; g < ng; ++g) {
      double c = length(x[k] - start[g]) + s.def.assign_end_weight * length(x[k] - end[g]);
      if (tv > 0) c += tv * length(vk - start_vel[g]);
      cost[static_cast<size_t>(k) * ng + g] = c;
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
    // Each group's agents' offsets from its start mean (one pass over the agents).
    std::vector<std::vector<Vec2>> offsets(ng);
    for (int k = 0; k < na; ++k) offsets[assign[k]].push_back(x[k] - start[assign[k]]);
    std::vector<char> has_agents(ng);
    for (int g = 0; g < ng; ++g) has_agents[g] = !offsets[g].empty();
    // An end formation that reaches past the map's edge (a long column commanded near it)
    // moves inside, whole: with no wall at the world's edge its agents would walk off the map.
    std::vector<double> end_moved_m(ng, 0.0);
    {
      const double m = 2 * s.def.radius;  // m kept from the edge (centres, then one body)
      const Vec2 wlo = s.nav->world_min() + Vec2(m, m), whi = s.nav->world_max() - Vec2(m, m);
      for (int g = 0; g < ng && whi.x > wlo.x && whi.y > wlo.y; ++g) {
        if (offsets[g].empty()) continue;
        Impl::GroupTrack& tr = r.groups[g];
        const M22& a = tr.a[r.steps - 1];
        Vec2 lo = end[g], hi = end[g];
        for (const Vec2& d : offsets[g]) {
          const Vec2 q = end[g] + a.mul(d);
          lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)};
          hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
        }
        auto fit = [](double l, double h, double wl, double wh) {
          if (h - l >= wh - wl) return 0.5 * (wl + wh) - 0.5 * (l + h);  // wider: centred
          return l < wl ? wl - l : h > wh ? wh - h : 0.0;
        };
        const Vec2 shift{fit(lo.x, hi.x, wlo.x, whi.x), fit(lo.y, hi.y, wlo.y, whi.y)};
        if (!is_finite(shift) || length_sq(shift) < 1e-6) continue;
        end[g] += shift;
        tr.mean[r.steps - 1] += shift;
        end_moved_m[g] = length(shift);
      }
    }
    // The groups' routes, one group per chunk on the step's threads (the mesh's queries may
    // run at once; each group's plan depends only on its own input).
    s.for_chunks(ng, 1, [&](std::size_t begin, std::size_t end_g) {
      for (int g = static_cast<int>(begin); g < static_cast<int>(end_g); ++g) {
        detail::RouteInput in;
        in.start = start[g];
        in.end = end[g];
        in.mean_track = r.groups[g].mean;
        in.agent_radius = s.def.radius;
        in.offsets = std::move(offsets[g]);
        if (in.offsets.empty()) continue;
        GroupRouteInfo& info = s.last_routes[g];
        r.groups[g].route = detail::plan_group_route(*s.nav, in, &info.route, &info.note);
        if (end_moved_m[g] > 0) {
          char buf[96];
          std::snprintf(buf, sizeof buf, "the end formation moved %.1f m to fit inside the map",
                        end_moved_m[g]);
          info.note = info.note.empty() ? buf : info.note + "; " + buf;
        }
      }
    });
    for (int g = 0; g < ng; ++g) {
      if (!has_agents[g]) continue;
      GroupRouteInfo& info = s.last_routes[g];
      Impl::GroupTrack& tr = r.groups[g];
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
  std::vector<Impl::GroupPose> pose_now(rr.blend > 0 ? ng : 0);
  for (size_t g = 0; g < pose_now.size(); ++g)
    pose_now[g] = Impl::pose_at(rr, static_cast<int>(g), s.time);
  // Each agent's own (the agents are distinct), in chunks on the step's threads.
  s.for_chunks(na, s.chunk_grain(na), [&](std::size_t begin, std::size_t end_k) {
    for (int k = static_cast<int>(begin); k < static_cast<int>(end_k); ++k) {
      const int a = agents[k];
      const int g = assign[k];
      s.mode[a] = Impl::kCommand;
      s.rec[a] = ri;
      if (static_cast<int>(s.nav_wp.size()) > a) {  // a new command: no own way of the last
        s.nav_wp[a].clear();
        s.nav_anchor[a] = s.pos[a];
        s.nav_anchor_t[a] = s.time;
        s.nav_tries[a] = 0;
      }
      s.group[a] = g;
      s.offset[a] = x[k] - rr.groups[g].mean[0];
      // eval at t0 == x[k]; the blend absorbs the gap to the previous target.
      s.blend_off[a] =
          rr.blend > 0 ? cur_tgt[k] - Impl::place(pose_now[g], s.offset[a]) : Vec2(0, 0);
      s.group_pub[s.to_ext(a)] = g;
    }
  });
  if (id) *id = rr.id;
  return Status::Ok();
}

void CrowdSim::step(double dt) {
  Impl& s = *impl_;
  if (!(dt > 0) || !std::isfinite(dt)) return;  // zero, negative or NaN dt: ignored
  dt = std::min(dt, s.def.max_frame);           // huge dt: clamped
  const int sub = std::max(1, static_cast<int>(std::ceil(dt / s.def.max_step - 1e-9)));
  const double h = dt / sub;
  if (++s.steps_since_reorder >= kReorderSteps) {
    s.steps_since_reorder = 0;
    s.reorder();
  }
  for (int k = 0; k < sub; ++k) s.substep(h);
  // Targets as of the new time (what the commands want now): the last sub-step placed them.
  const bool have_now = s.ahead_valid && s.ahead_time == s.time;
  s.for_chunks(s.n(), s.chunk_grain(s.n()), [&](std::size_t begin, std::size_t end) {
    for (int i = static_cast<int>(begin); i < static_cast<int>(end); ++i)
      s.tgt[i] = have_now && s.mode[i] == Impl::kCommand ? s.tgt_ahead[i] : s.target_at(i, s.time);
  });
  s.sync_public();
}

const std::vector<Vec2>& CrowdSim::positions() const {
  return impl_->pos_pub;
}
const std::vector<Vec2>& CrowdSim::velocities() const {
  return impl_->vel_pub;
}
const std::vector<Vec2>& CrowdSim::targets() const {
  return impl_->tgt_pub;
}
const std::vector<int>& CrowdSim::agent_groups() const {
  return impl_->group_pub;
}
const std::vector<int>& CrowdSim::squads() const {
  return impl_->squad_pub;
}

void CrowdSim::set_squad(int agent, int squad) {
  assert(agent >= 0 && agent < impl_->n() && "set_squad: agent index out of range");
  if (agent >= 0 && agent < impl_->n()) {
    impl_->squad[impl_->to_int(agent)] = squad;
    impl_->squad_pub[agent] = squad;
  }
}

int CrowdSim::squads_from_groups(const std::vector<int>& public_ids) {
  Impl& s = *impl_;
  std::vector<int> agents;
  agents.reserve(public_ids.size());
  for (int a : public_ids) agents.push_back(a >= 0 && a < s.n() ? s.to_int(a) : -1);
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
    s.squad_pub[s.to_ext(a)] = s.squad[a];
  }
  return made;
}

std::vector<int> CrowdSim::last_neighbors(int agent) const {
  const Impl& s = *impl_;
  const StepScratch& sc = s.scratch;
  if (agent < 0 || agent >= s.n() || sc.neighbor_count.empty()) return {};
  const int i = s.to_int(agent);
  const int* p = sc.neighbor_ids.data() + static_cast<size_t>(i) * sc.neighbor_slot;
  std::vector<int> out(p, p + sc.neighbor_count[i]);
  for (int& j : out) j = s.to_ext(j);
  return out;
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
