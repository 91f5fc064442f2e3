// world.h - play mode: a scene from content/, the crowd (sim::CrowdSim) with its squads, the
// objectives (timer, score), and squad selection for gestures (RTS-style sub-group control).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "content/scenes.h"
#include "sim/crowd.h"

namespace game {

/// Convex hull of `p` (monotone chain), counter-clockwise; fewer than 3 points come back as given.
std::vector<sim::Vec2> convex_hull(std::vector<sim::Vec2> p);

class World {
 public:
  /// Loads `scene` with `agents` characters [20, 20000] (spawn positions from content/).
  void load(const content::Scene& scene, int agents, unsigned seed);
  void reset() { load(*scene_, num_agents(), seed_); }

  /// Advances the crowd and the objectives by dt seconds (step_crowd + update_objectives).
  void step(double dt) {
    step_crowd(dt);
    update_objectives(dt);
  }
  /// The crowd's part of a step (sim::CrowdSim::step): may run on a worker thread while the
  /// main thread reads only squads, the scene and the objective state.
  void step_crowd(double dt) { sim_.step(dt); }
  /// The objectives' part of a step (timer, zone fractions, score): main thread, after
  /// step_crowd has finished.
  void update_objectives(double dt);

  const content::Scene& scene() const { return *scene_; }
  sim::CrowdSim& sim() { return sim_; }
  const sim::CrowdSim& sim() const { return sim_; }
  int num_agents() const { return sim_.num_agents(); }
  /// The scene's navigation mesh (sim/nav.h; nullptr if its build failed, see nav_message).
  const sim::NavMesh* navmesh() const { return nav_.get(); }
  /// Why the mesh could not be built, or its warnings (islands, overlaps); empty if none.
  const std::string& nav_message() const { return nav_message_; }
  /// Counts the mesh builds: a change says the mesh was rebuilt (for caches of its drawing).
  int nav_builds() const { return nav_builds_; }

  // --- squads ---
  /// Squad ids present (sorted).
  std::vector<int> squad_ids() const;
  /// The distinct ids of `squads` (one per agent), sorted; squad_ids() of the world's.
  static std::vector<int> distinct_squads(const std::vector<int>& squads);
  /// Agents of the given squads (all agents if `squads` is empty).
  std::vector<int> agents_of(const std::vector<int>& squads) const;
  /// The squad of the agent nearest to `p` within `radius_m`; -1 if none.
  int squad_at(sim::Vec2 p, double radius_m) const;
  /// Squads whose centroid lies inside the convex hull of `pts` (world).
  std::vector<int> squads_enclosed(const std::vector<sim::Vec2>& pts) const;
  sim::Vec2 centroid_of(const std::vector<int>& agents) const;
  sim::CrowdFrame frame_of(const std::vector<int>& agents) const;
  sim::Vec2 centroid() const { return centroid_of(agents_of({})); }
  /// Clusters of agents closer than `link_m` (union-find over a grid), counting only those
  /// holding at least `min_fraction` of the crowd.
  int spatial_clusters(double link_m = 1.5, double min_fraction = 0.05) const;

  // --- objectives ---
  int objective() const { return objective_; }         ///< current index (== size when all done)
  double objective_time() const { return obj_time_; }  ///< s spent on the current one
  double score() const { return score_; }
  bool won() const { return objective_ >= static_cast<int>(scene_->objectives.size()); }
  bool failed() const { return failed_; }
  /// Current progress towards the current objective, [0, 1+] (1 = met).
  double progress() const { return progress_; }
  double elapsed() const { return elapsed_; }
  /// When each objective met so far was met, s since the scene was loaded (in order).
  const std::vector<double>& objectives_met_at() const { return met_at_; }

 private:
  const content::Scene* scene_ = nullptr;
  sim::CrowdSim sim_;
  std::shared_ptr<const sim::NavMesh> nav_;   // rebuilt when the obstacles change
  std::vector<sim::Obstacle> nav_obstacles_;  // the obstacles and world nav_ was built from
  sim::Vec2 nav_min_, nav_max_;
  bool nav_built_ = false;
  int nav_builds_ = 0;
  std::string nav_message_;
  unsigned seed_ = 1;
  int objective_ = 0;
  double obj_time_ = 0, score_ = 0, progress_ = 0, elapsed_ = 0;
  std::vector<double> met_at_;
  bool failed_ = false;
};

}  // namespace game
