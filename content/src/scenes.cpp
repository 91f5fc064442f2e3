// scenes.cpp - the game's scenes, defined once (game, benchmarks and tests use these).
//
// [SECTION] Geometry helpers
// [SECTION] Scene definitions
// [SECTION] Spawning and zones
#include "content/scenes.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <utility>

namespace content {
namespace {

using sim::Obstacle;
using sim::Vec2;
constexpr double kPi = 3.14159265358979323846;

// [SECTION] Geometry helpers

Obstacle rect(double x0, double y0, double x1, double y1) {
  return Obstacle{{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
}
std::vector<Vec2> rect_poly(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}
/// Regular polygon (CCW), e.g. a tree trunk or a rock.
Obstacle ngon(Vec2 c, double r, int sides, double phase = 0) {
  Obstacle o;
  for (int k = 0; k < sides; ++k) {
    const double a = phase + 2 * kPi * k / sides;
    o.vertices.push_back({c.x + r * std::cos(a), c.y + r * std::sin(a)});
  }
  return o;
}

/// Deterministic hash noise in [0, 1).
double noise(unsigned a, unsigned b) {
  std::uint64_t z = (static_cast<std::uint64_t>(a) << 32 | b) + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);
}

bool point_in_polygon(Vec2 p, const std::vector<Vec2>& poly) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vec2 a = poly[i], b = poly[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) in = !in;
  }
  return in;
}

double dist_to_segment(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const double l2 = length_sq(ab);
  const double t = l2 > 0 ? std::clamp(dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
  return length(p - (a + ab * t));
}

/// true if a disc of `clearance` at p touches no obstacle.
bool clear_of(Vec2 p, const std::vector<Obstacle>& obstacles, double clearance) {
  for (const auto& o : obstacles) {
    if (point_in_polygon(p, o.vertices)) return false;
    const auto& v = o.vertices;
    for (size_t i = 0; i < v.size(); ++i)
      if (dist_to_segment(p, v[i], v[(i + 1) % v.size()]) < clearance) return false;
  }
  return true;
}

// [SECTION] Scene definitions

/// The obstacle mirrored about the x axis (its vertices reversed, so it stays CCW).
Obstacle mirrored(const Obstacle& o) {
  Obstacle m;
  for (auto it = o.vertices.rbegin(); it != o.vertices.rend(); ++it)
    m.vertices.push_back({it->x, -it->y});
  return m;
}

/// Trees on a jittered grid between x = -25 and 25, leaving paths of ~2-4 m.
std::vector<Obstacle> forest_trees() {
  std::vector<Obstacle> trees;
  unsigned k = 0;
  for (int gx = 0; gx < 11; ++gx)
    for (int gy = 0; gy < 12; ++gy, ++k) {
      const double x = -25 + gx * 5 + (noise(k, 1) - 0.5) * 2.4;
      const double y = -27.5 + gy * 5 + (noise(k, 2) - 0.5) * 2.4;
      if (noise(k, 3) < 0.2) continue;  // clearings
      const double r = 0.5 + 0.7 * noise(k, 4);
      trees.push_back(ngon({x, y}, r, 8, noise(k, 5)));
    }
  return trees;
}

/// One scene: the text, the world bounds, what stands in it, the zones and objectives, and
/// where (a disc of 6 m) and how many the crowd starts.
Scene scene(const char* name, const char* title, const char* tutorial, Vec2 world_min,
            Vec2 world_max, std::vector<Obstacle> obstacles, std::vector<Zone> zones,
            std::vector<Objective> objectives, Vec2 spawn_center, int default_agents) {
  Scene s{name,
          title,
          tutorial,
          world_min,
          world_max,
          std::move(obstacles),
          std::move(zones),
          std::move(objectives),
          spawn_center};
  s.spawn_radius = 6;
  s.default_agents = default_agents;
  return s;
}

// Each zone holds 500 people at 2 per m^2 (two_gates: each flag half of them) with room to
// spare; its area is given beside it.
std::vector<Scene> all_scenes() {
  const Obstacle canyon_wall{
      {{-30, 6}, {-10, 6}, {-4, 2}, {4, 2}, {10, 6}, {30, 6}, {30, 25}, {-30, 25}}};
  return {
      scene("open_field", "Open field (tutorial)",
            "Move: drag one finger from the crowd to where it should go.\n"
            "Spread out: three or more fingers in the middle of the crowd, opened out like a "
            "hand; close it up: three or more fingers closing in.\n"
            "Split: two fingers on the crowd's two halves, pulled apart out past its edge.\n"
            "Reach the green zone, then the blue one, then split the crowd to hold both at once.",
            {-40, -30}, {40, 30},
            {ngon({-5, 12}, 1.5, 7), ngon({8, -14}, 2.0, 6, 0.3), ngon({-20, -10}, 1.2, 5)},
            {{"east meadow", rect_poly(20, -9, 37, 9)},    // 306 m^2
             {"north hill", rect_poly(-11, 15, 11, 29)}},  // 308 m^2
            {{"Move 80 % of the crowd into the east meadow", {0}, 0.8, false, 90},
             {"Now move them to the north hill", {1}, 0.8, false, 90},
             {"Split the crowd: hold the meadow and the hill at once (40 % each)",
              {0, 1},
              0.8,
              true,
              120}},
            {-22, 0}, 120),
      // Canyon walls: two long rock masses leave a corridor that narrows to a 4 m pass at
      // x = 0; a boulder past the pass; the zone lies past the end of the walls (x = 30).
      scene("canyon", "Canyon: the narrow pass",
            "The only way through is a 4 m pass.\n"
            "Drag the crowd (one finger, starting on it) to the far side: it finds the pass, "
            "files through it and spreads out again.",
            {-50, -25}, {50, 25}, {canyon_wall, mirrored(canyon_wall), ngon({18, 0}, 1.0, 6)},
            {{"far side", rect_poly(33, -13, 48, 13)}},  // 390 m^2
            {{"Get 80 % of the crowd through the pass to the far side", {0}, 0.8, false, 150}},
            {-40, 0}, 150),
      scene("forest", "Forest",
            "Many trees: drag the crowd (one finger, starting on it) along the paths, or split "
            "it round the thickets (two fingers on its halves, pulled apart past its edge), or "
            "spread it out (three or more fingers opened out).\n"
            "Reach the clearing on the east side.",
            {-50, -30}, {50, 30}, forest_trees(),
            {{"clearing", rect_poly(32, -13, 48, 13)}},  // 416 m^2, east of the trees (x < 28)
            {{"Lead 80 % of the crowd through the forest to the clearing", {0}, 0.8, false, 150}},
            {-40, 0}, 200),
      // A wall at x in [0, 2] with gates of 5 m at y = +-15; each flag centred on its gate's
      // line, 12 m of open ground between them.
      scene("two_gates", "Two gates",
            "A wall with two gates. Two flags lie behind it, one behind each gate.\n"
            "Split the crowd north and south: two fingers on its upper and lower halves, pulled "
            "apart past its edge. Then drag each squad (start on it) through its gate to its flag.",
            {-45, -30}, {45, 30},
            {rect(0, 17.5, 2, 30), rect(0, -12.5, 2, 12.5), rect(0, -30, 2, -17.5)},
            {{"flag A", rect_poly(16, 6, 36, 24)},     // 360 m^2
             {"flag B", rect_poly(16, -24, 36, -6)}},  // 360 m^2
            {{"Hold both flags at once: 40 % of the crowd at each", {0, 1}, 0.8, true, 180}},
            {-25, 0}, 200),
      // A U of wall 2 m thick: the closed end at x in [6, 8], arms from x = -12 along
      // y = +-(10..12). The straight way east is blocked; the shortest way round is about 57 m
      // (the straight line 26).
      scene("u_wall", "The long wall",
            "The crowd stands inside a U of wall that is open to the west; the goal lies east, "
            "behind the U's closed end.\n"
            "Drag the crowd (one finger, starting on it) to the goal: it walks out of the U and "
            "round the wall's end.",
            {-35, -25}, {38, 25},
            {Obstacle{{{-12, -12},
                       {8, -12},
                       {8, 12},
                       {-12, 12},
                       {-12, 10},
                       {6, 10},
                       {6, -10},
                       {-12, -10}}}},
            {{"goal", rect_poly(16, -11, 34, 11)}},  // 396 m^2
            {{"Get 80 % of the crowd out of the U and round the wall to the goal",
              {0},
              0.8,
              false,
              150}},
            {-2, 0}, 150),
      // The wall at x in [10, 12] spans the whole world: the walkable area has two islands.
      scene("far_bank", "The far bank",
            "A wall runs from edge to edge of the map: the far (east) bank cannot be reached.\n"
            "A drag across the wall is answered \"cannot get there\" and the crowd walks to the "
            "nearest point it can reach. Lead the crowd to the meadow on this side.",
            {-40, -25}, {40, 25}, {rect(10, -25, 12, 25), ngon({-8, 12}, 1.5, 7)},
            {{"meadow", rect_poly(-14, -22, 6, -6)}},  // 320 m^2
            {{"Lead 80 % of the crowd to the meadow", {0}, 0.8, false, 90}}, {-25, 5}, 100),
  };
}

}  // namespace

const std::vector<Scene>& scenes() {
  static const std::vector<Scene> s = all_scenes();
  return s;
}

const Scene* find_scene(const std::string& name) {
  for (const auto& s : scenes())
    if (s.name == name) return &s;
  return nullptr;
}

// [SECTION] Spawning and zones

std::vector<Vec2> spawn_positions(const Scene& scene, int agents, unsigned seed) {
  assert(agents >= 0 && "spawn_positions: agents must be >= 0");
  std::vector<Vec2> out;
  if (agents <= 0) return out;
  out.reserve(agents);
  const double spacing = 0.8;     // m between neighbours
  const double clearance = 0.45;  // m from obstacles (agent radius 0.3 + margin)
  const double golden = kPi * (3 - std::sqrt(5.0));
  // Sunflower spiral from the spawn centre outwards: point i sits at radius
  // spacing*sqrt(0.866 i / pi); points that hit an obstacle or leave the world are skipped
  // and the spiral continues, so the crowd grows round obstacles instead of into them.
  for (unsigned i = 0; static_cast<int>(out.size()) < agents; ++i) {
    if (i > 200u * static_cast<unsigned>(agents) + 100000u) break;  // world too full
    const double r = spacing * std::sqrt(0.866 * (i + 0.5) / kPi);
    const double a = i * golden;
    Vec2 p{scene.spawn_center.x + r * std::cos(a), scene.spawn_center.y + r * std::sin(a)};
    p.x += (noise(seed, 2 * i) - 0.5) * 0.1;
    p.y += (noise(seed, 2 * i + 1) - 0.5) * 0.1;
    if (p.x < scene.world_min.x + clearance || p.x > scene.world_max.x - clearance ||
        p.y < scene.world_min.y + clearance || p.y > scene.world_max.y - clearance)
      continue;
    if (!clear_of(p, scene.obstacles, clearance)) continue;
    out.push_back(p);
  }
  return out;
}

double fraction_in_zone(const Scene& scene, int zone, const std::vector<Vec2>& positions) {
  assert(zone >= 0 && zone < static_cast<int>(scene.zones.size()) &&
         "fraction_in_zone: zone must index scene.zones");
  if (positions.empty() || zone < 0 || zone >= static_cast<int>(scene.zones.size())) return 0;
  int in = 0;
  for (const auto& p : positions) in += point_in_polygon(p, scene.zones[zone].polygon);
  return static_cast<double>(in) / static_cast<double>(positions.size());
}

}  // namespace content
