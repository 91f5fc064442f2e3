// test_game_view.cpp - what the game shows and tells an outside harness: the report's camera
// mapping, squads and zones (world and screen), and panels that never cover the crowd or the
// objective zones when a scene starts.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "content/scenes.h"
#include "game_test_util.h"

using namespace game_test;

namespace {

/// Convex polygon (>= 1 point, window pixels) and axis-aligned rectangle overlap (separating
/// axis test on the rectangle's axes and the polygon's edge normals); touching is no overlap.
bool overlaps(const std::vector<sim::Vec2>& poly, sim::Vec2 lo, sim::Vec2 hi) {
  if (poly.empty()) return false;
  std::vector<sim::Vec2> rect = {lo, {hi.x, lo.y}, hi, {lo.x, hi.y}};
  std::vector<sim::Vec2> axes = {{1, 0}, {0, 1}};
  for (size_t i = 0; i < poly.size() && poly.size() > 1; ++i) {
    sim::Vec2 e = poly[(i + 1) % poly.size()] - poly[i];
    if (sim::length_sq(e) > 0) axes.push_back({-e.y, e.x});
  }
  for (sim::Vec2 a : axes) {
    double p0 = 1e18, p1 = -1e18, r0 = 1e18, r1 = -1e18;
    for (sim::Vec2 p : poly) {
      p0 = std::min(p0, sim::dot(p, a));
      p1 = std::max(p1, sim::dot(p, a));
    }
    for (sim::Vec2 p : rect) {
      r0 = std::min(r0, sim::dot(p, a));
      r1 = std::max(r1, sim::dot(p, a));
    }
    if (p1 <= r0 || r1 <= p0) return false;
  }
  return true;
}

std::vector<sim::Vec2> points(const json& a) {
  std::vector<sim::Vec2> out;
  for (const json& p : a) out.push_back(vec(p));
  return out;
}

}  // namespace

TEST_CASE("the report gives the camera mapping, squads and zones at the start and the end",
          "[game]") {
  // A one-finger drag east, aimed from a first run's report: the mapping must mean what the
  // game draws, so pixels taken from it land on the crowd.
  std::string r0 = (tmp_dir() / "view0.json").string();
  REQUIRE(run_game("--headless --frames 3 --scene open_field --report " + q(r0),
                   (tmp_dir() / "view0.log").string()) == 0);
  json a = read_report(r0);
  const content::Scene* scene = content::find_scene("open_field");
  REQUIRE(scene != nullptr);
  for (const char* when : {"start", "end"}) {
    INFO(when);
    const json& v = a[when];
    const json& cam = v["camera"];
    CHECK(cam["width"] == 1280);
    CHECK(cam["height"] == 720);
    const double wpp = cam["world_per_px"].get<double>();
    REQUIRE(wpp > 0);
    const sim::Vec2 origin = vec(cam["world_origin"]);
    auto to_screen = [&](sim::Vec2 w) {
      return sim::Vec2((w.x - origin.x) / wpp, (origin.y - w.y) / wpp);
    };
    REQUIRE(v["squads"].size() == 1);
    const json& s = v["squads"][0];
    CHECK(s["agents"] == scene->default_agents);
    const sim::Vec2 cw = vec(s["centroid"]["world"]), cs = vec(s["centroid"]["screen"]);
    CHECK(sim::length(to_screen(cw) - cs) < 1e-6);
    CHECK(sim::length(cw - scene->spawn_center) < 1.0);
    CHECK(s["hull"]["world"].size() >= 3);
    CHECK(s["hull"]["world"].size() == s["hull"]["screen"].size());
    for (size_t i = 0; i < s["hull"]["world"].size(); ++i)
      CHECK(sim::length(to_screen(vec(s["hull"]["world"][i])) - vec(s["hull"]["screen"][i])) <
            1e-6);
    REQUIRE(v["zones"].size() == scene->zones.size());
    for (size_t z = 0; z < scene->zones.size(); ++z) {
      const json& zj = v["zones"][z];
      CHECK(zj["name"] == scene->zones[z].name);
      sim::Vec2 lo = vec(zj["world"]["min"]), hi = vec(zj["world"]["max"]);
      for (sim::Vec2 p : scene->zones[z].polygon) {
        CHECK(p.x >= lo.x);
        CHECK(p.x <= hi.x);
        CHECK(p.y >= lo.y);
        CHECK(p.y <= hi.y);
      }
      // Screen y runs down: the world rectangle's top-left corner is the screen minimum.
      CHECK(sim::length(to_screen({lo.x, hi.y}) - vec(zj["screen"]["min"])) < 1e-6);
      CHECK(sim::length(to_screen({hi.x, lo.y}) - vec(zj["screen"]["max"])) < 1e-6);
      CHECK(zj["objectives"].size() >= 1);
    }
  }
  CHECK(a["camera"] == a["start"]["camera"]);
  CHECK(a["panels"].size() >= 3);

  // Run 2: a one-finger drag from the crowd's centroid (as the report puts it on screen)
  // 150 px east. The end snapshot shows the crowd moved east; the start one where it was.
  control::Recording rec = aimed_recording(a);
  const sim::Vec2 c = vec(a["start"]["squads"][0]["centroid"]["screen"]);
  add_strokes(&rec, {c}, {c + sim::Vec2(150, 0)}, 0, 0.8);
  std::string file = (tmp_dir() / "view_drag.touch.jsonl").string();
  REQUIRE(control::save_recording(file, rec));
  std::string r1 = (tmp_dir() / "view1.json").string();
  REQUIRE(run_game("--headless --frames 500 --scene open_field --db " + q(default_db()) +
                       " --replay " + q(file) + " --report " + q(r1),
                   (tmp_dir() / "view1.log").string()) == 0);
  json b = read_report(r1);
  INFO(b["gestures"].dump(2));
  REQUIRE(b["gestures"].size() == 1);
  // The same camera (to rounding: the replay sets the mapping it was retargeted to).
  CHECK(b["start"]["camera"]["world_per_px"].get<double>() ==
        Approx(a["start"]["camera"]["world_per_px"].get<double>()).epsilon(1e-12));
  CHECK(sim::length(vec(b["start"]["camera"]["world_origin"]) -
                    vec(a["start"]["camera"]["world_origin"])) < 1e-9);
  const sim::Vec2 s0 = vec(b["start"]["squads"][0]["centroid"]["world"]);
  CHECK(sim::length(s0 - vec(a["start"]["squads"][0]["centroid"]["world"])) < 1e-9);
  double moved = 0;
  for (const json& s : b["end"]["squads"])
    moved = std::max(moved, vec(s["centroid"]["world"]).x - s0.x);
  CHECK(moved > 3.0);
  CHECK(sim::length(vec(b["centroid_end"]) - vec(b["centroid_start"])) > 3.0);
}

TEST_CASE("no panel covers the crowd or an objective zone when a scene starts", "[game]") {
  for (const content::Scene& scene : content::scenes())
    for (auto [w, h] : {std::pair{1280, 720}, std::pair{1920, 1080}})
      for (bool compact : {false, true})
        for (int agents : {0, 2000}) {  // 0: no --agents (the scene's default crowd)
          const std::string tag = scene.name + "_" + std::to_string(w) + (compact ? "_c" : "") +
                                  "_" + std::to_string(agents);
          INFO(tag);
          std::string report = (tmp_dir() / ("panels_" + tag + ".json")).string();
          REQUIRE(run_game("--headless --frames 4 --scene " + scene.name + " --width " +
                               std::to_string(w) + " --height " + std::to_string(h) +
                               (agents ? " --agents " + std::to_string(agents) : "") +
                               (compact ? " --compact" : "") + " --report " + q(report),
                           (tmp_dir() / ("panels_" + tag + ".log")).string()) == 0);
          json r = read_report(report);
          CHECK(r["compact_panels"] == compact);
          const json& v = r["end"];
          REQUIRE(v["camera"]["width"] == w);
          REQUIRE(v["camera"]["height"] == h);
          // Panels: the game panel or the strip, at least; each inside the window.
          REQUIRE(r["panels"].size() >= 1);
          std::vector<std::pair<sim::Vec2, sim::Vec2>> rects;
          for (const json& p : r["panels"]) rects.push_back({vec(p["min"]), vec(p["max"])});
          std::vector<std::pair<std::string, std::vector<sim::Vec2>>> shown;
          for (const json& s : v["squads"]) shown.push_back({"crowd", points(s["hull"]["screen"])});
          for (const json& z : v["zones"]) {
            sim::Vec2 lo = vec(z["screen"]["min"]), hi = vec(z["screen"]["max"]);
            shown.push_back(
                {"zone " + z["name"].get<std::string>(), {lo, {hi.x, lo.y}, hi, {lo.x, hi.y}}});
          }
          REQUIRE(shown.size() == 1 + scene.zones.size());
          for (const auto& [what, poly] : shown) {
            INFO(what);
            for (sim::Vec2 p : poly) {  // on screen
              CHECK(p.x >= 0);
              CHECK(p.x <= w);
              CHECK(p.y >= 0);
              CHECK(p.y <= h);
            }
            for (size_t i = 0; i < rects.size(); ++i) {
              INFO("panel " << r["panels"][i].dump());
              CHECK_FALSE(overlaps(poly, rects[i].first, rects[i].second));
            }
          }
          // Big enough to see: the crowd spans at least 40 px.
          const json& sr = v["squads"][0]["screen_rect"];
          CHECK(vec(sr["max"]).x - vec(sr["min"]).x > 40);
        }
}
