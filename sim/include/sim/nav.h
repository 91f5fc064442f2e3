// nav.h - navigation mesh of a scene's walkable area (Recast/Detour, kept inside sim/src):
// built from the scene's polygon obstacles and world rectangle with the agent radius taken
// off every wall, rebuilt whenever the obstacles change. Queries: nearest walkable point,
// routes (polygon corridor + string pulling), corridor width along a route.
//
// The const queries may run on several threads at once (each borrows a Detour query object of
// its own); build() must not run while any query does.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sim/clip.h"
#include "sim/status.h"
#include "sim/types.h"

namespace sim {

/// How the navigation mesh is built. Units: metres.
struct NavMeshDef {
  double agent_radius = 0.3;  ///< walls are pushed back by this much, m [0.05, 5]
  double cell_size = -1;      ///< rasterisation cell, m [0.02, 2]; < 0 = agent_radius / 2
                              ///< (coarsened so that the grid has at most max_cells cells)
  int max_cells = 4000000;    ///< largest rasterisation grid, cells [1e4, 5e7]
  int max_path_polys = 2048;  ///< longest polygon corridor a route may use [16, 65535]
  /// Obstacles whose bounding circle (about their vertices' mean) is at most this wide are
  /// posts (trees, pillars) that a crowd flows round: a routed formation spreads round them
  /// in lanes instead of filing into a column between them. m [0, 50]; 0 = no posts.
  double post_size = 3.0;
};

/// A post's bounding circle (see NavMeshDef::post_size).
struct NavPost {
  Vec2 centre;        ///< mean of the obstacle's vertices
  double radius = 0;  ///< farthest vertex from the centre, m
};

/// What a build found (besides errors).
struct NavBuildReport {
  int polygons = 0;          ///< navigation polygons
  int islands = 0;           ///< connected walkable areas (1 = everything reachable)
  double walkable_area = 0;  ///< m^2 of agent-centre positions (after the radius is taken off)
  double cell_size = 0;      ///< m, as used
  double build_ms = 0;       ///< wall time of the build
  std::vector<std::string> warnings;  ///< e.g. overlapping obstacles, islands
};

/// A route between two points on the mesh.
struct NavRoute {
  std::vector<Vec2> points;  ///< string-pulled polyline, first = start, last = end reached
  Vec2 requested_end;        ///< where the route was asked to go
  bool end_moved = false;    ///< the requested end was off the mesh (inside an obstacle, off the
                             ///< map) and the route goes to the nearest walkable point instead
  bool reachable = true;     ///< false: the end lies on another island; the route ends at the
                             ///< nearest point the start can reach
  double length = 0;         ///< m along points
  std::string note;          ///< empty, or why the route differs from the request (for a player)
};

/// Free room across a route at one sample.
struct CorridorSample {
  double s = 0;      ///< m along the route
  Vec2 p;            ///< point on the route
  Vec2 normal;       ///< unit normal (left of the route's direction)
  double left = 0;   ///< free distance for an agent centre to the left, m (capped)
  double right = 0;  ///< ... and to the right, m (capped)
  /// Full corridor width for bodies: left + right + 2 agent radii, m.
  double width(double agent_radius) const { return left + right + 2 * agent_radius; }
};

class NavMesh {
 public:
  NavMesh();
  ~NavMesh();
  NavMesh(const NavMesh&) = delete;
  NavMesh& operator=(const NavMesh&) = delete;

  /// Builds (or rebuilds, replacing the previous mesh) the walkable area of the rectangle
  /// [world_min, world_max] minus `obstacles`. Errors (the previous mesh is then dropped): a
  /// bad rectangle or definition, an obstacle with a non-finite vertex or one that crosses
  /// itself (named by index), no walkable area left, a failed Recast/Detour step. Overlapping
  /// obstacles are merged and reported in report->warnings, as are islands.
  Status build(const std::vector<Obstacle>& obstacles, Vec2 world_min, Vec2 world_max,
               const NavMeshDef& def = NavMeshDef(), NavBuildReport* report = nullptr);
  bool ready() const;
  const NavBuildReport& report() const;
  const NavMeshDef& def() const;
  double agent_radius() const;
  /// The world rectangle of the last build (the mesh covers it minus the obstacles).
  Vec2 world_min() const;
  Vec2 world_max() const;

  /// Nearest walkable point to `p` (p itself if walkable). Error: no mesh.
  Status nearest_walkable(Vec2 p, Vec2* out) const;
  /// true if p is on the walkable area (within 1 cm).
  bool walkable(Vec2 p) const;
  /// Route from `from` to `to`: both snapped to the mesh first (end_moved says so for the
  /// end); if `to` cannot be reached the route ends at the nearest reachable point
  /// (reachable = false, note says why). Error: no mesh, or `from` has no walkable point
  /// near it.
  Status route(Vec2 from, Vec2 to, NavRoute* out) const;
  /// true if an agent centre can walk straight from a to b (both on the mesh).
  bool straight_walkable(Vec2 a, Vec2 b) const;
  /// Free distance from p to the nearest wall (obstacle or world edge) for an agent centre,
  /// searched up to max_dist m; returns max_dist when nothing is nearer, 0 off the mesh.
  double wall_distance(Vec2 p, double max_dist) const;
  /// Samples the free room across `polyline` every `step` m (and at its end): perpendicular
  /// rays to both sides, each capped at `cap` m. step [> 0], cap [> 0].
  std::vector<CorridorSample> corridor(const std::vector<Vec2>& polyline, double step,
                                       double cap) const;
  /// corridor() on the mesh without the posts: the free room between walls alone. The same
  /// as corridor() when the scene has no posts.
  std::vector<CorridorSample> wall_corridor(const std::vector<Vec2>& polyline, double step,
                                            double cap) const;
  /// straight_walkable() on the mesh without the posts: no wall in the way (posts may be).
  bool straight_walkable_walls(Vec2 a, Vec2 b) const;
  /// The posts of the last build (obstacles no wider than def().post_size), in obstacle order.
  const std::vector<NavPost>& posts() const;

  /// The mesh's polygons as world polylines (for drawing).
  std::vector<std::vector<Vec2>> polygons() const;
  /// The Detour tile data (dtCreateNavMeshData's output, copied) for tools that run their own
  /// Detour on the same mesh; empty without a mesh. Detour's y is up: world (x, y) = (x, z).
  std::vector<unsigned char> detour_tile_data() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Checks polygon obstacles for what a mesh build cannot take: a non-finite vertex, fewer
/// than 3 distinct vertices with area, or edges crossing each other. Returns the first problem
/// with the obstacle's index. `overlaps`, if given, receives "a and b" pairs that overlap.
Status check_obstacles(const std::vector<Obstacle>& obstacles,
                       std::vector<std::pair<int, int>>* overlaps = nullptr);

}  // namespace sim
