// crowd.h - the crowd simulator: agents follow a crowd motion (assignment to groups by
// minimal total travel, per-agent targets from each group's affine change), steered with
// ORCA-style local collision avoidance over a spatial grid, and static polygon obstacles.
// Any number of agents; deterministic for a given seed.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sim/clip.h"
#include "sim/motion.h"
#include "sim/nav.h"
#include "sim/status.h"
#include "sim/types.h"

namespace sim {

/// Simulator settings. Units: metres, seconds. Defaults suit people (0.3 m, 1.6 m/s) at 60 Hz.
struct CrowdSimDef {
  double radius = 0.3;             ///< agent radius, m [> 0]; usually 0.3 for people
  double max_speed = 1.6;          ///< maximum speed, m/s [>= 0]
  double max_accel = 4.0;          ///< maximum acceleration, m/s^2 [> 0]; infinity = none (RVO2)
  double neighbor_dist = 3.0;      ///< neighbours considered within this distance, m [> 0]
  int max_neighbors = 10;          ///< at most this many neighbours per agent [0, 64]
  double time_horizon = 2.0;       ///< ORCA horizon for other agents, s [> 0]
  double time_horizon_obst = 1.0;  ///< ORCA horizon for obstacles, s [> 0]
  std::uint64_t seed = 1;          ///< deterministic for a given seed (breaks exact coincidences)
  double goal_speed = -1;          ///< cruise speed toward set_goal() goals, m/s [0, max_speed];
                                   ///< < 0 = max_speed. (RVO2's circle example uses 1 with max 2.)
  double arrive_time = 0.5;        ///< arrive behaviour: preferred velocity = target velocity +
                                   ///< (target - position) / arrive_time, s [> 0]; RVO2 uses 1
  double max_step = 0.25;          ///< longest internal sub-step, s [> 0]; step(dt) splits dt
  double max_frame = 1.0;          ///< step(dt) simulates at most this much, s [> 0]; huge dt clamp
  double min_spread = 1.0;         ///< floor of a commanded crowd's RMS spread, m [> 0] (1 agent)
  double jitter = 0.05;            ///< seeded per-step perturbation of preferred velocities, as a
                                   ///< fraction of the preferred speed [0, 0.5]; breaks perfectly
                                   ///< symmetric standoffs (RVO2's examples perturb likewise)
  int separation_iters = 64;       ///< at most this many positional passes pushing overlapping
                                   ///< agents apart after each sub-step (stops early once overlaps
                                   ///< are < 0.2 % of 2 radius) [0, 64]; 0 = pure ORCA
  double assign_end_weight = 0.25;    ///< assignment cost = |x - group start| + this * |x - group
                                      ///< end| (breaks ties for splits from one blob) [>= 0]
  double assign_velocity_time = 1.0;  ///< s [0, 10]: the assignment cost also adds this * |agent
                                      ///< velocity - group start velocity| (an agent walking
                                      ///< east joins the eastward flow beside it); a crowd at
                                      ///< rest assigns as without it; 0 = positions only
  double list_skin = -1;      ///< extra radius of the candidate lists kept between sub-steps, m
                              ///< [0, 0.3 * neighbor_dist]; < 0 = that maximum. Speed only: the
                              ///< results are the same bits for every value (0 = search every step)
  double route_speed = 0.75;  ///< a routed group's frame travels its route at this fraction of
                              ///< max_speed at least (longer than the clip's own timing when
                              ///< the route is long) (0, 1]
  bool swap_places = true;    ///< two routed agents of a group swap places when that shortens
                              ///< their two straight ways by > 0.5 m and neither new way runs
                              ///< through a wall (their ways crossed); see CrowdSim::swaps
  double post_look = 2.5;     ///< m: a routed agent heading for a post (NavMesh::posts) within
                              ///< this distance turns to its tangent, on the side it is on
                              ///< [0, 10]; 0 = none (ORCA alone: it walks into the post and slides)
  double stuck_time = 2.0;    ///< s: a routed agent that gained < 0.5 m the way it wants to go
                              ///< for this long while its target is > 1 m away behind a wall
                              ///< re-plans its own way on the mesh, and re-plans it this often
                              ///< while it follows it [> 0]
  int reorder_min_agents = 2048;  ///< crowds of at least this many agents are kept in spatial
                                  ///< order in memory (re-sorted by grid cell every 32 steps;
                                  ///< public ids do not change) [>= 2]; smaller crowds fit in
                                  ///< the caches and keep the order they were added in. Speed
                                  ///< only, but ties between equally near agents then go by
                                  ///< the memory order, so other bits
  int threads = 1;  ///< threads that run the step, the calling one included [1, 64]; 0 = one
                    ///< per core (sim::hardware_threads()). The same bits for every count
                    ///< (each agent's new velocity depends only on the previous state). Where
                    ///< the step runs beside other work (the game renders while its worker
                    ///< thread steps), more threads compete with that work: docs/sim-navigation.md
};

/// How one group of the latest command travels (see CrowdSim::set_navmesh).
struct GroupRouteInfo {
  bool routed = false;   ///< the group's frame follows `route` (else: straight, as commanded)
  NavRoute route;        ///< its route on the mesh (points empty: no mesh, or a move in place)
  double duration = 0;   ///< s over which the group's motion plays
  double min_width = 0;  ///< narrowest corridor for bodies along the route, m
  std::string note;      ///< why the route differs from the command (for the player), or empty
};
/// How a crowd motion is played on a set of agents.
struct CommandParams {
  double playback_speed = 1.0;  ///< 1 = the clip's own timing [0.1, 10]
  double blend_time = 0.5;      ///< s over which targets blend from the current state [>= 0]
};

/// Identifies a command (for querying progress). 0 = none.
using CommandId = std::uint32_t;

/// How the crowd step was compiled: "native" (CROWDCTL_NATIVE_SIM: this machine's instruction
/// set) or "portable"; the results are the same bits either way.
const char* step_build();

class CrowdSim {
 public:
  explicit CrowdSim(const CrowdSimDef& def = CrowdSimDef());

  /// Adds an agent at `pos`; returns its index (indices are dense, 0..num_agents()-1).
  int add_agent(Vec2 pos);
  void clear_agents();
  int num_agents() const;

  /// Static obstacles (replace any previous). Agents never pass through them.
  void set_obstacles(const std::vector<Obstacle>& obstacles);
  const std::vector<Obstacle>& obstacles() const;

  /// Navigation mesh for commands (nullptr = none: motions are played straight, with local
  /// avoidance only). With a mesh, each group of a commanded motion whose straight way is
  /// blocked or too narrow for its formation follows a route on the mesh from its centroid to
  /// its commanded end (an end off the mesh: the nearest reachable point); the formation
  /// narrows and lengthens where the corridor is narrow, and agents stuck for stuck_time
  /// re-plan their own way. The mesh should be built for this simulator's radius and
  /// obstacles; rebuild it (and set it again) when they change. Takes effect from the next
  /// command.
  void set_navmesh(std::shared_ptr<const NavMesh> nav);
  const std::shared_ptr<const NavMesh>& navmesh() const;
  /// Routes of the latest command, one per motion group (empty before any command).
  const std::vector<GroupRouteInfo>& last_routes() const;
  /// How many own ways agents planned since construction (stuck with a wall, not only other
  /// agents, between them and their target; and every stuck_time while following one).
  long replans() const;
  /// How many pairs of routed agents swapped places since construction (CrowdSimDef::swap_places).
  long swaps() const;

  /// Sets one agent's current velocity (m/s, capped at max_speed; non-finite ignored), e.g. to
  /// start a crowd in motion. Its command and target are unchanged.
  void set_velocity(int agent, Vec2 v);

  /// Direct goal for one agent (walks straight at max speed, stops there). Clears its command.
  void set_goal(int agent, Vec2 goal);

  /// Plays `motion` on `agents`, in the frame of those agents' current positions. Agents are
  /// assigned to the motion's groups in proportion to the weights with minimal total travel.
  /// A motion with NaN or invalid structure is rejected (the agents keep what they do).
  /// A new command on agents already moving blends from where they are, with no jump.
  Status command(const std::vector<int>& agents, const CrowdMotion& motion,
                 const CommandParams& params, CommandId* id = nullptr);

  /// Advances the simulation by dt seconds [> 0; usually 1/60].
  void step(double dt);

  const std::vector<Vec2>& positions() const;
  const std::vector<Vec2>& velocities() const;
  /// Current target of each agent (where its command wants it now).
  const std::vector<Vec2>& targets() const;
  /// The motion group each agent was assigned to in its latest command (-1 if none).
  const std::vector<int>& agent_groups() const;
  /// Squad id per agent: after a split, each group becomes a squad the game can command alone.
  const std::vector<int>& squads() const;
  void set_squad(int agent, int squad);
  /// Turns the latest command's groups into squads (new ids); returns the number of squads.
  int squads_from_groups(const std::vector<int>& agents);

  /// Diagnostics: the agents `agent` avoided in the latest sub-step (its at most max_neighbors
  /// nearest within neighbor_dist at the sub-step's start, nearest first). Empty before any step
  /// or for an index out of range.
  std::vector<int> last_neighbors(int agent) const;

  /// true while any agent still has command time left or is far from its target.
  bool busy() const;
  double time() const;
  const CrowdSimDef& def() const;

 private:
  struct Impl;
  Impl* impl_;  // owned; see crowd.cpp

 public:
  ~CrowdSim();
  CrowdSim(const CrowdSim&) = delete;
  CrowdSim& operator=(const CrowdSim&) = delete;
  CrowdSim(CrowdSim&&) noexcept;
  CrowdSim& operator=(CrowdSim&&) noexcept;
};

/// Minimal-travel assignment of `points` to groups with the given start positions and
/// weights (counts proportional to weights by largest-remainder rounding). Returns the group
/// index of each point. Exact (transport problem).
std::vector<int> assign_to_groups(const std::vector<Vec2>& points,
                                  const std::vector<Vec2>& group_pos,
                                  const std::vector<double>& weights);

/// Smallest distance between two of `points` that are closer than `cutoff` (m), found with a
/// uniform grid in O(n); returns `cutoff` if no pair is closer. For checks and benchmarks.
double min_pair_distance(const std::vector<Vec2>& points, double cutoff);

/// true if `p` lies strictly inside polygon `o` (even-odd rule).
bool point_in_obstacle(const Obstacle& o, Vec2 p);

}  // namespace sim
