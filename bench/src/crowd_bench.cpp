// crowd_bench.cpp - see crowd_bench.h.
#include "crowd_bench.h"

#include <DetourCrowd.h>
#include <DetourNavMesh.h>
#include <DetourNavMeshQuery.h>
#include <time.h>

#include <algorithm>
#include <numeric>

namespace crowdctl {

namespace {
double clock_ms(clockid_t id) {
  timespec ts;
  clock_gettime(id, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
}  // namespace

double thread_cpu_ms() {
  return clock_ms(CLOCK_THREAD_CPUTIME_ID);
}
double process_cpu_ms() {
  return clock_ms(CLOCK_PROCESS_CPUTIME_ID);
}

TimeSummary summarize(const std::vector<double>& ms) {
  TimeSummary t;
  if (ms.empty()) return t;
  t.mean = std::accumulate(ms.begin(), ms.end(), 0.0) / ms.size();
  const size_t w = std::min<size_t>(100, ms.size());
  double sum = std::accumulate(ms.begin(), ms.begin() + w, 0.0), worst = sum;
  for (size_t i = w; i < ms.size(); ++i) {
    sum += ms[i] - ms[i - w];
    worst = std::max(worst, sum);
  }
  t.worst_window = worst / w;
  std::vector<double> s = ms;
  std::sort(s.begin(), s.end());
  t.median = s[s.size() / 2];
  t.p95 = s[std::min(s.size() - 1, static_cast<size_t>(0.95 * s.size()))];
  t.max = s.back();
  return t;
}

void EngineRun::set_times(const StepTimes& t) {
  steps = static_cast<int>(t.wall_ms.size());
  const TimeSummary wall = summarize(t.wall_ms);
  mean_ms = wall.mean;
  median_ms = wall.median;
  p95_ms = wall.p95;
  cpu_mean_ms = summarize(t.cpu_ms).mean;
}

void EngineRun::set_min_distance(double d, double radius) {
  min_distance = d;
  overlap_failure = d < 2 * radius - 0.01 * radius;
}

nlohmann::json to_json(const EngineRun& r) {
  nlohmann::json j = {{"engine", r.engine}, {"agents", r.agents}, {"steps", r.steps}};
  j["mean_ms"] = r.mean_ms;
  j["median_ms"] = r.median_ms;
  j["p95_ms"] = r.p95_ms;
  j["cpu_mean_ms"] = r.cpu_mean_ms;
  if (!r.note.empty()) j["note"] = r.note;
  j["min_distance"] = r.min_distance;
  j["overlap_failure"] = r.overlap_failure;
  return j;
}

std::string DetourRun::init(unsigned char* tile, int size, int max_agents, const Agent& agent) {
  agent_ = agent;
  nav_ = dtAllocNavMesh();
  if (dtStatusFailed(nav_->init(tile, size, DT_TILE_FREE_DATA))) return "dtNavMesh::init failed";
  crowd_ = dtAllocCrowd();
  crowd_->init(max_agents, static_cast<float>(agent_.radius), nav_);
  // The Recast demo's settings for type 3.
  dtObstacleAvoidanceParams oap = *crowd_->getObstacleAvoidanceParams(0);
  oap.velBias = 0.5f;
  oap.adaptiveDivs = 7;
  oap.adaptiveRings = 3;
  oap.adaptiveDepth = 3;
  crowd_->setObstacleAvoidanceParams(3, &oap);
  return "";
}

DetourRun::~DetourRun() {
  dtFreeCrowd(crowd_);
  dtFreeNavMesh(nav_);
}

int DetourRun::add(sim::Vec2 start, sim::Vec2 target) {
  dtCrowdAgentParams ap{};
  ap.radius = static_cast<float>(agent_.radius);
  ap.height = 2.0f;
  ap.maxAcceleration = static_cast<float>(agent_.max_accel);
  ap.maxSpeed = static_cast<float>(agent_.max_speed);
  ap.collisionQueryRange = static_cast<float>(agent_.query_range);
  ap.pathOptimizationRange = 30.0f;
  ap.separationWeight = 2.0f;
  ap.updateFlags = DT_CROWD_ANTICIPATE_TURNS | DT_CROWD_OBSTACLE_AVOIDANCE | DT_CROWD_SEPARATION |
                   DT_CROWD_OPTIMIZE_VIS | DT_CROWD_OPTIMIZE_TOPO;
  ap.obstacleAvoidanceType = 3;
  ap.queryFilterType = 0;
  const float p[3] = {static_cast<float>(start.x), 0, static_cast<float>(start.y)};
  const int index = crowd_->addAgent(p, &ap);
  if (index < 0) return -1;
  const float t[3] = {static_cast<float>(target.x), 0, static_cast<float>(target.y)};
  const float ext[3] = {2, 4, 2};
  dtPolyRef ref = 0;
  float near[3];
  crowd_->getNavMeshQuery()->findNearestPoly(t, ext, crowd_->getFilter(0), &ref, near);
  if (ref) crowd_->requestMoveTarget(index, ref, near);
  return index;
}

void DetourRun::step(double dt) {
  crowd_->update(static_cast<float>(dt), nullptr);
}

sim::Vec2 DetourRun::position(int index) const {
  const dtCrowdAgent* a = crowd_->getAgent(index);
  return {a->npos[0], a->npos[2]};
}

}  // namespace crowdctl
