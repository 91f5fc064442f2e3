// test_game_gestures.cpp - natural gestures through the game's SDL path, per scene: long
// one-finger drags in several directions and at several zooms, a drag starting beside the
// crowd, a pinch, a split, and a designer's new gesture drawn again elsewhere and at another
// size. Each gesture is aimed with the camera mapping of the game's own report (a first run
// with --report), replayed as SDL finger events, and judged by the crowd's outcome.
//
// Tag [natural] (`tests_game "[natural]"`, about 8 min): CTest runs them in the Release build;
// the sanitizer build leaves them out (tests/CMakeLists.txt) for time.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "content/scenes.h"
#include "game_test_util.h"

using namespace game_test;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// The report of a 2-frame run: the camera and the crowd as a gesture will find them.
json probe(const std::string& scene, double zoom, const std::string& tag) {
  std::string report = (tmp_dir() / ("probe_" + tag + ".json")).string();
  char z[32];
  std::snprintf(z, sizeof z, "%.3f", zoom);
  REQUIRE(
      run_game("--headless --frames 2 --scene " + scene + " --zoom " + z + " --report " + q(report),
               (tmp_dir() / ("probe_" + tag + ".log")).string()) == 0);
  return read_report(report);
}

/// Replays `rec` on `scene` at `zoom` for `frames` frames; returns the report.
json play(const control::Recording& rec, const std::string& scene, double zoom, int frames,
          const std::string& tag, const std::string& db = "") {
  std::string file = (tmp_dir() / (tag + ".touch.jsonl")).string();
  REQUIRE(control::save_recording(file, rec));
  std::string report = (tmp_dir() / (tag + ".json")).string();
  char z[32];
  std::snprintf(z, sizeof z, "%.3f", zoom);
  std::string log = (tmp_dir() / (tag + ".log")).string();
  int rc =
      run_game("--headless --replay-delay 0.2 --frames " + std::to_string(frames) + " --scene " +
                   scene + " --zoom " + z + " --db " + q(db.empty() ? default_db() : db) +
                   " --replay " + q(file) + " --report " + q(report),
               log);
  INFO(slurp(log));
  REQUIRE(rc == 0);
  return read_report(report);
}

double dist_to_segment(sim::Vec2 p, sim::Vec2 a, sim::Vec2 b) {
  const sim::Vec2 ab = b - a;
  const double l2 = sim::length_sq(ab);
  const double t = l2 > 0 ? std::clamp(sim::dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
  return sim::length(p - (a + ab * t));
}

/// Open ground between a and b: no obstacle vertex or edge within `clearance` of the
/// segment (obstacles are convex polygons larger than the clearance here, so checking the
/// vertices and the segment's end points against the edges is enough for these scenes).
bool open_ground(const content::Scene& s, sim::Vec2 a, sim::Vec2 b, double clearance) {
  for (sim::Vec2 p : {a, b})
    if (p.x < s.world_min.x + clearance || p.x > s.world_max.x - clearance ||
        p.y < s.world_min.y + clearance || p.y > s.world_max.y - clearance)
      return false;
  for (const sim::Obstacle& o : s.obstacles) {
    const auto& v = o.vertices;
    for (size_t i = 0; i < v.size(); ++i) {
      const sim::Vec2 p = v[i], q2 = v[(i + 1) % v.size()];
      if (dist_to_segment(p, a, b) < clearance) return false;
      if (dist_to_segment(a, p, q2) < clearance || dist_to_segment(b, p, q2) < clearance)
        return false;
      // The segment crossing an edge.
      const double d1 = sim::cross(b - a, p - a), d2 = sim::cross(b - a, q2 - a);
      const double d3 = sim::cross(q2 - p, a - p), d4 = sim::cross(q2 - p, b - p);
      if (d1 * d2 < 0 && d3 * d4 < 0) return false;
    }
  }
  return true;
}

/// A point a crowd can stand on: inside the world, outside every obstacle and at least
/// `clearance` from its edges.
bool clear_point(const content::Scene& s, sim::Vec2 p, double clearance) {
  if (!open_ground(s, p, p, clearance)) return false;
  for (const sim::Obstacle& o : s.obstacles) {
    bool inside = false;
    const auto& v = o.vertices;
    for (size_t i = 0, j = v.size() - 1; i < v.size(); j = i++)
      if ((v[i].y > p.y) != (v[j].y > p.y) &&
          p.x < (v[j].x - v[i].x) * (p.y - v[i].y) / (v[j].y - v[i].y) + v[i].x)
        inside = !inside;
    if (inside) return false;
  }
  return true;
}

struct Drag {
  sim::Vec2 from, to;  // world
  double length = 0;   // m
};

struct DragResult {
  int tried = 0, passed = 0;
  std::string lines;
};

/// A chain of drags: each starts where the last one lifted (where the crowd should now be)
/// and goes the k-th direction, as far as the k-th length (or the longest shorter one that
/// stays on screen and on open ground). Each drag's outcome is where the next gesture found
/// the crowd (its `crowd_start`), the last one's the crowd at the end.
DragResult drags(const std::string& scene_name, double zoom, const std::vector<double>& dirs_deg,
                 const std::vector<double>& lengths) {
  const content::Scene* scene = content::find_scene(scene_name);
  REQUIRE(scene != nullptr);
  char tag[96];
  std::snprintf(tag, sizeof tag, "drags_%s_%.1f", scene_name.c_str(), zoom);
  json pr = probe(scene_name, zoom, tag);
  control::Recording rec = aimed_recording(pr);
  const json& cam = pr["start"]["camera"];
  const double wpp = cam["world_per_px"].get<double>();
  const sim::Vec2 origin = vec(cam["world_origin"]);
  const double W = cam["width"].get<double>(), H = cam["height"].get<double>();
  auto to_px = [&](sim::Vec2 w) {
    return sim::Vec2((w.x - origin.x) / wpp, (origin.y - w.y) / wpp);
  };
  const double radius = rec.meta.crowd.spread * std::sqrt(2.0);
  sim::Vec2 cur = rec.meta.crowd.centroid;
  std::vector<Drag> plan;
  for (size_t k = 0; k < dirs_deg.size(); ++k) {
    const double a = dirs_deg[k] * kPi / 180;
    const sim::Vec2 d(std::cos(a), std::sin(a));
    const double want = lengths[k % lengths.size()];
    double best = 0;
    for (double L : lengths) {
      if (L > want || L <= best) continue;
      const sim::Vec2 p = cur + d * L, px = to_px(p);
      if (px.x < 20 || px.x > W - 20 || px.y < 60 || px.y > H - 20) continue;
      if (L / wpp < 20) continue;  // shorter than 20 px: a tap, not a drag
      if (!open_ground(*scene, cur, p, radius + 1.0)) continue;
      best = L;
    }
    if (best == 0) continue;
    plan.push_back({cur, cur + d * best, best});
    cur = plan.back().to;
  }
  REQUIRE(!plan.empty());
  double t = 0;
  for (size_t i = 0; i < plan.size(); ++i) {
    const sim::Vec2 a = to_px(plan[i].from), b = to_px(plan[i].to);
    const double dur = std::clamp(sim::length(b - a) / 700.0, 0.3, 1.4);  // a hand's pace
    add_strokes(&rec, {a}, {b}, t, dur, 1 + 10 * static_cast<int>(i));
    t += dur + 4.0 + plan[i].length / 1.1;  // room for the crowd to walk there
  }
  json r = play(rec, scene_name, zoom, static_cast<int>((t + 2) * 60), tag);
  const json& g = r["gestures"];
  DragResult out;
  char line[256];
  for (size_t i = 0; i < plan.size(); ++i) {
    ++out.tried;
    if (i >= g.size()) {
      std::snprintf(line, sizeof line, "  drag %zu: no gesture logged\n", i);
      out.lines += line;
      continue;
    }
    const sim::Vec2 got =
        i + 1 < g.size() ? vec(g[i + 1]["crowd_start"]["centroid"]) : vec(r["centroid_end"]);
    const double err = sim::length(got - plan[i].to);
    const double tol = std::max(1.5, 0.1 * plan[i].length);
    const bool ok = err <= tol && g[i]["status"] == "accepted";
    out.passed += ok;
    std::snprintf(line, sizeof line,
                  "  %s zoom %.1f drag %zu: %.1f m from (%.1f, %.1f) to (%.1f, %.1f): %s %s, "
                  "ended %.2f m from the lift point (tolerance %.2f) %s\n",
                  scene_name.c_str(), zoom, i, plan[i].length, plan[i].from.x, plan[i].from.y,
                  plan[i].to.x, plan[i].to.y, g[i]["status"].get<std::string>().c_str(),
                  g[i]["label"].get<std::string>().c_str(), err, tol, ok ? "ok" : "FAIL");
    out.lines += line;
  }
  return out;
}

}  // namespace

namespace {
void check_drags(const char* scene, double zoom, const std::vector<double>& dirs) {
  // Lengths tried per direction (the k-th direction wants the k-th, or shorter to fit).
  const std::vector<double> lengths = {40, 2, 20, 5, 80, 10, 30, 15};
  DragResult r = drags(scene, zoom, dirs, lengths);
  INFO(r.lines);
  std::printf("%s", r.lines.c_str());
  CHECK(r.tried >= static_cast<int>(dirs.size()) / 2);
  CHECK(r.passed == r.tried);
}
const std::vector<double> kEight = {0, 135, 270, 45, 180, 315, 90, 225};
const std::vector<double> kFour = {0, 90, 180, 270};
}  // namespace

TEST_CASE("open field: long one-finger drags end the crowd at the lift point, 3 zooms",
          "[natural]") {
  check_drags("open_field", 1.0, kEight);
  check_drags("open_field", 0.5, kFour);
  check_drags("open_field", 2.0, kFour);
}

TEST_CASE("canyon, forest and two gates: one-finger drags end the crowd at the lift point",
          "[natural]") {
  check_drags("canyon", 1.0, {0, 180, 0, 180});
  check_drags("forest", 1.0, kEight);
  check_drags("two_gates", 1.0, kEight);
}

namespace {

/// The screen position and radius (pixels) of the crowd in a probe report.
struct CrowdOnScreen {
  sim::Vec2 c;           // centroid, pixels
  double radius_px = 0;  // largest hull distance from the centroid, pixels
  double px_per_m = 0;
  double spread_m = 0;
};
CrowdOnScreen crowd_on_screen(const json& pr) {
  CrowdOnScreen o;
  const json& s = pr["start"]["squads"][0];
  o.c = vec(s["centroid"]["screen"]);
  for (const json& p : s["hull"]["screen"])
    o.radius_px = std::max(o.radius_px, sim::length(vec(p) - o.c));
  o.px_per_m = pr["start"]["camera"]["px_per_m"].get<double>();
  o.spread_m = s["spread"].get<double>();
  return o;
}

}  // namespace

TEST_CASE(
    "a drag starting just beside the crowd ends it at the lift point, or as near as the map allows",
    "[natural]") {
  for (const char* scene : {"open_field", "canyon", "forest", "two_gates"}) {
    INFO(scene);
    json pr = probe(scene, 1.0, std::string("beside_") + scene);
    control::Recording rec = aimed_recording(pr);
    const CrowdOnScreen cs = crowd_on_screen(pr);
    // 40 px beyond the crowd's edge, dragged parallel to it.
    const content::Scene* sc = content::find_scene(scene);
    REQUIRE(sc != nullptr);
    const json& cam0 = pr["start"]["camera"];
    const double wpp0 = cam0["world_per_px"].get<double>();
    const sim::Vec2 org0 = vec(cam0["world_origin"]);
    auto to_world = [&](sim::Vec2 px) {
      return sim::Vec2(org0.x + px.x * wpp0, org0.y - px.y * wpp0);
    };
    double L = 15;
    sim::Vec2 a, b;
    bool found = false;
    // Beside the crowd's edge (below, above, left, right), parallel to it either way or
    // straight out (a cramped start, as in the canyon), 15 m (10 m where 15 m ends in a
    // wall): the first whose lift point is clear ground.
    const sim::Vec2 sides[] = {{0, 1}, {0, -1}, {-1, 0}, {1, 0}};
    for (double len : {15.0, 10.0})
      for (const sim::Vec2& n : sides)
        for (double dir : {1.0, -1.0, 0.0}) {  // along the edge either way, or straight out
          if (found) break;
          const sim::Vec2 t = dir == 0 ? n : sim::Vec2(-n.y * dir, n.x * dir);
          a = cs.c + n * (cs.radius_px + 40);
          b = a + t * (len * cs.px_per_m);
          L = len;
          found = clear_point(*sc, to_world(b), 0.25 * cs.radius_px * wpp0 + 1.0);
        }
    REQUIRE(found);
    add_strokes(&rec, {a}, {b}, 0, 0.8);
    json r = play(rec, scene, 1.0, 60 * 22, std::string("beside_run_") + scene);
    REQUIRE(r["gestures"].size() == 1);
    const json& g = r["gestures"][0];
    INFO(g.dump(2));
    CHECK(g["status"] == "accepted");
    const json& cam = pr["start"]["camera"];
    const sim::Vec2 p{vec(cam["world_origin"]).x + b.x * cam["world_per_px"].get<double>(),
                      vec(cam["world_origin"]).y - b.y * cam["world_per_px"].get<double>()};
    // As near the lift point as the map allows: a crowd that would reach past the world's
    // edge there ends moved inside it (two agent radii from the edge).
    const double reach = cs.radius_px * wpp0 + 0.6;
    const sim::Vec2 fit{std::clamp(p.x, sc->world_min.x + reach, sc->world_max.x - reach),
                        std::clamp(p.y, sc->world_min.y + reach, sc->world_max.y - reach)};
    const double err = sim::length(vec(r["centroid_end"]) - fit);
    std::printf(
        "beside %s: ended %.2f m from the nearest place the crowd fits the map (the lift point "
        "%.2f m away, %.2f m from that place; tolerance %.2f)\n",
        scene, err, sim::length(vec(r["centroid_end"]) - p), sim::length(fit - p),
        std::max(1.5, 0.1 * L));
    CHECK(err <= std::max(1.5, 0.1 * L));
  }
}

namespace {

/// Two fingers mirrored about the crowd's centroid along x: from r0 to r1 pixels each side.
control::Recording two_fingers_apart(const json& pr, double r0, double r1, double dur = 0.8) {
  control::Recording rec = aimed_recording(pr);
  const CrowdOnScreen cs = crowd_on_screen(pr);
  add_strokes(&rec, {cs.c - sim::Vec2(r0, 0), cs.c + sim::Vec2(r0, 0)},
              {cs.c - sim::Vec2(r1, 0), cs.c + sim::Vec2(r1, 0)}, 0, dur);
  return rec;
}

}  // namespace

TEST_CASE("a pinch changes the crowd's spread by the fingers' ratio", "[natural]") {
  for (const char* scene : {"open_field", "canyon", "forest", "two_gates"}) {
    // Three fingers opened out from a quarter of the crowd's radius to half of it: ratio 2
    // (two fingers drawn apart read as a split).
    json pr = probe(scene, 1.0, std::string("pinch_") + scene);
    const CrowdOnScreen cs = crowd_on_screen(pr);
    control::Recording rec = aimed_recording(pr);
    std::vector<sim::Vec2> a, b;
    for (int k = 0; k < 3; ++k) {
      const sim::Vec2 d(std::cos(0.3 + 2 * kPi * k / 3), -std::sin(0.3 + 2 * kPi * k / 3));
      a.push_back(cs.c + d * (0.25 * cs.radius_px));
      b.push_back(cs.c + d * (0.5 * cs.radius_px));
    }
    add_strokes(&rec, a, b, 0, 0.8);
    json r = play(rec, scene, 1.0, 60 * 14, std::string("pinch_run_") + scene);
    REQUIRE(r["gestures"].size() == 1);
    const json& g = r["gestures"][0];
    INFO(g.dump(2));
    CHECK(g["status"] == "accepted");
    REQUIRE(r["end"]["squads"].size() == 1);
    const double ratio = r["end"]["squads"][0]["spread"].get<double>() / cs.spread_m;
    std::printf("pinch %s: label %s, spread ratio %.2f (fingers 2.00)\n", scene,
                g["label"].get<std::string>().c_str(), ratio);
    CHECK(ratio >= 2.0 * 0.75);
    CHECK(ratio <= 2.0 * 1.25);
  }
}

TEST_CASE("a twist of two fingers turns the crowd by the fingers' angle", "[natural]") {
  for (const char* scene : {"open_field", "canyon", "forest", "two_gates"}) {
    for (double turn_deg : {90.0, -60.0}) {
      // Two fingers at half the crowd's radius either side of its centroid, turned about it
      // by turn_deg (counter-clockwise positive, as seen on screen with y up) over 1 s.
      json pr = probe(scene, 1.0, std::string("twist_") + scene);
      const CrowdOnScreen cs = crowd_on_screen(pr);
      control::Recording rec = aimed_recording(pr);
      // Fingertips at least 16 mm apart, as real fingers are (half the crowd's radius on a
      // zoomed-out view would put them 5 mm apart and read as a tap).
      const double r = std::max(0.5 * cs.radius_px, 8 * 96 / 25.4), a1 = turn_deg * kPi / 180;
      const int steps = 60;
      auto at = [&](int f, double u) {  // screen y grows down: counter-clockwise is -y
        const double a = (f == 0 ? 0.0 : kPi) + a1 * u;
        return cs.c + sim::Vec2(r * std::cos(a), -r * std::sin(a));
      };
      for (int f = 0; f < 2; ++f) add_event(&rec, control::TouchType::Down, 1 + f, 0.0, at(f, 0));
      for (int i = 1; i <= steps; ++i)
        for (int f = 0; f < 2; ++f)
          add_event(&rec, control::TouchType::Move, 1 + f, i / 60.0, at(f, double(i) / steps));
      for (int f = 0; f < 2; ++f)
        add_event(&rec, control::TouchType::Up, 1 + f, (steps + 1) / 60.0, at(f, 1));
      char tag[64];
      std::snprintf(tag, sizeof tag, "twist_run_%s_%+.0f", scene, turn_deg);
      json r2 = play(rec, scene, 1.0, 60 * 16, tag);
      REQUIRE(r2["gestures"].size() == 1);
      const json& g = r2["gestures"][0];
      INFO(g.dump(2));
      CHECK(g["status"] == "accepted");
      const double got = r2["crowd_rotation_deg"].get<double>();
      std::printf("twist %s %+.0f deg: label %s, crowd turned %+.1f deg\n", scene, turn_deg,
                  g["label"].get<std::string>().c_str(), got);
      CHECK(std::fabs(got - turn_deg) <= 20);
    }
  }
}

TEST_CASE("two fingers drawn apart from the crowd's halves out past its edge split it",
          "[natural]") {
  for (const char* scene : {"open_field", "canyon", "forest", "two_gates"}) {
    json pr = probe(scene, 1.0, std::string("split_") + scene);
    const CrowdOnScreen cs = crowd_on_screen(pr);
    // From the halves' centroids (0.42 of the radius) to 2.5 radii each side.
    control::Recording rec = two_fingers_apart(pr, 0.42 * cs.radius_px, 2.5 * cs.radius_px);
    json r = play(rec, scene, 1.0, 60 * 14, std::string("split_run_") + scene);
    REQUIRE(r["gestures"].size() == 1);
    const json& g = r["gestures"][0];
    INFO(g.dump(2));
    CHECK(g["status"] == "accepted");
    CHECK(g["label"].get<std::string>().rfind("split", 0) == 0);
    CHECK(r["groups_end"].get<int>() >= 2);
    CHECK(r["spatial_clusters_end"].get<int>() >= 2);
    std::printf("split %s: label %s, %d squads, %d clusters\n", scene,
                g["label"].get<std::string>().c_str(), r["groups_end"].get<int>(),
                r["spatial_clusters_end"].get<int>());
  }
}

namespace {

/// A one-finger zigzag (4 strokes, 3 turns) starting at `a` (pixels), each stroke `step` px
/// along x and alternately `amp` px up and down.
void add_zigzag(control::Recording* rec, sim::Vec2 a, double step, double amp, double t0,
                int finger) {
  std::vector<sim::Vec2> corners = {a};
  for (int i = 1; i <= 4; ++i) corners.push_back(a + sim::Vec2(step * i, i % 2 ? -amp : 0));
  const int per = 12;
  add_event(rec, control::TouchType::Down, finger, t0, a);
  double t = t0;
  for (size_t k = 1; k < corners.size(); ++k)
    for (int i = 1; i <= per; ++i) {
      t += 1.0 / 60;
      const double u = double(i) / per;
      add_event(rec, control::TouchType::Move, finger, t,
                corners[k - 1] + (corners[k] - corners[k - 1]) * u);
    }
  add_event(rec, control::TouchType::Up, finger, t + 1.0 / 60, corners.back());
}

}  // namespace

TEST_CASE("a designer's new gesture is recognised elsewhere and at another size", "[natural]") {
  // Designer mode: three zigzags saved for `scatter` under a new designer's name.
  std::string db = (tmp_dir() / "zigzag.db").string();
  fs::copy_file(default_db(), db, fs::copy_options::overwrite_existing);
  json pr = probe("open_field", 1.0, "zigzag_probe");
  const CrowdOnScreen cs = crowd_on_screen(pr);
  control::Recording teach = aimed_recording(pr);
  const double step = 0.5 * cs.radius_px, amp = 0.6 * cs.radius_px;
  for (int k = 0; k < 3; ++k)
    add_zigzag(&teach, cs.c - sim::Vec2(step * 2, -amp * 0.5) + sim::Vec2(0, 4.0 * k), step, amp,
               1.0 * k * 1.5, 1 + k);
  std::string teach_file = (tmp_dir() / "zigzag_teach.touch.jsonl").string();
  REQUIRE(control::save_recording(teach_file, teach));
  std::string rd = (tmp_dir() / "zigzag_designer.json").string();
  REQUIRE(run_game("--headless --frames 500 --designer tester --clip scatter --autosave --db " +
                       q(db) + " --replay " + q(teach_file) + " --report " + q(rd),
                   (tmp_dir() / "zigzag_designer.log").string()) == 0);
  json d = read_report(rd);
  INFO(d["designer"].dump(2));
  REQUIRE(d["designer"]["saved_recordings"].size() == 3);
  // Play mode: the same zigzag elsewhere on the crowd, and at 1.7x and 0.6x its size.
  struct Variant {
    const char* name;
    sim::Vec2 offset;  // of the start, in crowd radii
    double size;
  };
  int recognised = 0;
  for (const Variant& v : {Variant{"elsewhere", {0.4, 0.5}, 1.0}, Variant{"1.7x", {-0.6, 0.3}, 1.7},
                           Variant{"0.6x", {-0.2, -0.2}, 0.6}}) {
    control::Recording rec = aimed_recording(pr);
    add_zigzag(&rec, cs.c + v.offset * cs.radius_px - sim::Vec2(2 * step * v.size, 0),
               step * v.size, amp * v.size, 0, 1);
    json r = play(rec, "open_field", 1.0, 300, std::string("zigzag_") + v.name, db);
    REQUIRE(r["gestures"].size() == 1);
    const json& g = r["gestures"][0];
    bool own = false;
    for (const json& n : g["neighbours"])
      for (const json& id : d["designer"]["saved_recordings"]) own |= n["recording_id"] == id;
    const bool ok = g["status"] == "accepted" && g["label"] == "scatter" && own;
    recognised += ok;
    std::printf("zigzag %s: %s %s (nearest %.2f, T %.2f)%s\n", v.name,
                g["status"].get<std::string>().c_str(), g["label"].get<std::string>().c_str(),
                g["nearest_distance"].get<double>(), g["threshold"].get<double>(),
                own ? ", the designer's own example among the neighbours" : "");
    INFO(v.name << ": " << g.dump(2));
    CHECK(ok);
  }
  CHECK(recognised == 3);
}
