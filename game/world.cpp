// world.cpp - see world.h.
#include "world.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace game {

void World::load(const content::Scene& scene, int agents, unsigned seed) {
  scene_ = &scene;
  seed_ = seed;
  agents = std::clamp(agents, 1, 20000);
  sim::CrowdSimDef def;
  def.seed = seed;
  sim_ = sim::CrowdSim(def);
  sim_.set_obstacles(scene.obstacles);
  // Commands follow routes on the scene's navigation mesh, rebuilt when the obstacles change.
  auto same = [](const std::vector<sim::Obstacle>& a, const std::vector<sim::Obstacle>& b) {
    if (a.size() != b.size()) return false;
    for (size_t k = 0; k < a.size(); ++k)
      if (a[k].vertices != b[k].vertices) return false;
    return true;
  };
  if (!nav_built_ || !same(nav_obstacles_, scene.obstacles) || !(nav_min_ == scene.world_min) ||
      !(nav_max_ == scene.world_max)) {
    auto nav = std::make_shared<sim::NavMesh>();
    sim::NavMeshDef nd;
    nd.agent_radius = def.radius;
    sim::NavBuildReport rep;
    const sim::Status st = nav->build(scene.obstacles, scene.world_min, scene.world_max, nd, &rep);
    nav_message_.clear();
    if (!st) nav_message_ = st.message();
    for (const std::string& w : rep.warnings)
      nav_message_ += (nav_message_.empty() ? "" : "; ") + w;
    nav_ = st ? std::move(nav) : nullptr;
    nav_obstacles_ = scene.obstacles;
    nav_min_ = scene.world_min;
    nav_max_ = scene.world_max;
    nav_built_ = true;
    ++nav_builds_;
  }
  sim_.set_navmesh(nav_);
  for (const sim::Vec2& p : content::spawn_positions(scene, agents, seed)) sim_.add_agent(p);
  for (int i = 0; i < sim_.num_agents(); ++i) sim_.set_squad(i, 0);
  objective_ = 0;
  obj_time_ = score_ = progress_ = elapsed_ = 0;
  met_at_.clear();
  failed_ = false;
}

void World::update_objectives(double dt) {
  elapsed_ += dt;
  if (won() || failed_) return;
  const content::Objective& o = scene_->objectives[objective_];
  obj_time_ += dt;
  const std::vector<sim::Vec2>& pos = sim_.positions();
  // Progress: fraction in the zones relative to what is needed (each zone separately if
  // each_zone, then the weakest zone counts).
  double need = std::max(o.fraction, 1e-6);
  if (o.zones.empty()) {
    progress_ = 1;
  } else if (o.each_zone) {
    double per = need / o.zones.size(), worst = 1e9;
    for (int z : o.zones) worst = std::min(worst, content::fraction_in_zone(*scene_, z, pos) / per);
    progress_ = worst;
  } else {
    double f = 0;
    for (int z : o.zones) f += content::fraction_in_zone(*scene_, z, pos);
    progress_ = f / need;
  }
  if (progress_ >= 1) {
    // Score: 100 per objective plus the seconds left on its timer.
    score_ += 100 + std::max(0.0, o.time_limit - obj_time_);
    met_at_.push_back(elapsed_);
    ++objective_;
    obj_time_ = 0;
    progress_ = 0;
  } else if (obj_time_ > o.time_limit) {
    failed_ = true;
  }
}

std::vector<int> World::distinct_squads(const std::vector<int>& squads) {
  // Agents of a squad mostly stand in runs and there are few squads: a linear pass over the
  // runs (the panel counts them every frame, at up to 20,000 agents).
  std::vector<int> out;
  for (size_t i = 0; i < squads.size(); ++i) {
    if (i > 0 && squads[i] == squads[i - 1]) continue;
    if (std::find(out.begin(), out.end(), squads[i]) == out.end()) out.push_back(squads[i]);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<int> World::squad_ids() const {
  return distinct_squads(sim_.squads());
}

std::vector<int> World::agents_of(const std::vector<int>& squads) const {
  std::vector<int> out;
  const std::vector<int>& sq = sim_.squads();
  for (int i = 0; i < sim_.num_agents(); ++i)
    if (squads.empty() || std::find(squads.begin(), squads.end(), sq[i]) != squads.end())
      out.push_back(i);
  return out;
}

int World::squad_at(sim::Vec2 p, double radius_m) const {
  const std::vector<sim::Vec2>& pos = sim_.positions();
  double best = radius_m * radius_m;
  int squad = -1;
  for (int i = 0; i < sim_.num_agents(); ++i) {
    double d = sim::length_sq(pos[i] - p);
    if (d <= best) {
      best = d;
      squad = sim_.squads()[i];
    }
  }
  return squad;
}

std::vector<sim::Vec2> convex_hull(std::vector<sim::Vec2> p) {
  std::sort(p.begin(), p.end(),
            [](sim::Vec2 a, sim::Vec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  if (p.size() < 3) return p;
  std::vector<sim::Vec2> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && sim::cross(h[k - 1] - h[k - 2], p[i] - h[k - 2]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && sim::cross(h[k - 1] - h[k - 2], p[i - 1] - h[k - 2]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

namespace {
bool inside_convex(const std::vector<sim::Vec2>& hull, sim::Vec2 q) {
  if (hull.size() < 3) return false;
  for (size_t i = 0; i < hull.size(); ++i)
    if (sim::cross(hull[(i + 1) % hull.size()] - hull[i], q - hull[i]) < 0) return false;
  return true;
}
}  // namespace

std::vector<int> World::squads_enclosed(const std::vector<sim::Vec2>& pts) const {
  std::vector<int> out;
  std::vector<sim::Vec2> hull = convex_hull(pts);
  for (int s : squad_ids())
    if (inside_convex(hull, centroid_of(agents_of({s})))) out.push_back(s);
  return out;
}

sim::Vec2 World::centroid_of(const std::vector<int>& agents) const {
  sim::Vec2 c;
  if (agents.empty()) return c;
  for (int i : agents) c += sim_.positions()[i];
  return c / static_cast<double>(agents.size());
}

sim::CrowdFrame World::frame_of(const std::vector<int>& agents) const {
  sim::CrowdFrame f;
  f.centroid = centroid_of(agents);
  double s = 0;
  for (int i : agents) s += sim::length_sq(sim_.positions()[i] - f.centroid);
  f.spread = agents.empty() ? 1.0 : std::sqrt(s / agents.size());
  f.spread = std::max(f.spread, 0.5);  // floor, as sim's frames: one agent is still valid
  return f;
}

int World::spatial_clusters(double link_m, double min_fraction) const {
  const std::vector<sim::Vec2>& pos = sim_.positions();
  const int n = sim_.num_agents();
  if (n == 0) return 0;
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  auto cell = [&](sim::Vec2 p) {
    return std::pair<long, long>(std::lround(std::floor(p.x / link_m)),
                                 std::lround(std::floor(p.y / link_m)));
  };
  auto key = [](long x, long y) { return (static_cast<long long>(x) << 32) ^ (y & 0xffffffffLL); };
  std::unordered_map<long long, std::vector<int>> grid;
  for (int i = 0; i < n; ++i) {
    auto [cx, cy] = cell(pos[i]);
    grid[key(cx, cy)].push_back(i);
  }
  for (int i = 0; i < n; ++i) {
    auto [cx, cy] = cell(pos[i]);
    for (long dx = -1; dx <= 1; ++dx)
      for (long dy = -1; dy <= 1; ++dy) {
        auto it = grid.find(key(cx + dx, cy + dy));
        if (it == grid.end()) continue;
        for (int j : it->second)
          if (j > i && sim::length_sq(pos[i] - pos[j]) <= link_m * link_m)
            parent[find(i)] = find(j);
      }
  }
  std::unordered_map<int, int> sizes;
  for (int i = 0; i < n; ++i) sizes[find(i)]++;
  int count = 0;
  for (auto& [r, c] : sizes)
    if (c >= min_fraction * n) ++count;
  return count;
}

}  // namespace game
