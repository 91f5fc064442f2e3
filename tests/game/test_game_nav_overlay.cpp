// test_game_nav_overlay.cpp - the navigation overlay (N, --nav-overlay) in the headless
// screenshot: the commanded group's route is drawn where the report says it runs, and only
// with the overlay on; a destination inside a wall is moved to the nearest walkable point and
// the banner says so; a drag to another island (the far bank) says the crowd cannot get there.
#include <catch2/catch.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "content/scenes.h"
#include "game_test_util.h"

#define STBI_ONLY_PNG
#include <stb/stb_image.h>

using namespace game_test;

namespace {

struct Image {
  int w = 0, h = 0;
  std::vector<unsigned char> rgb;
  /// The route's colour (magenta, 255/70/200 over the dark ground).
  bool route_pixel(int x, int y) const {
    if (x < 0 || y < 0 || x >= w || y >= h) return false;
    const unsigned char* p = &rgb[3 * (static_cast<size_t>(y) * w + x)];
    return p[0] > 200 && p[1] < 120 && p[2] > 150;
  }
};

Image load_png(const std::string& path) {
  Image im;
  int n = 0;
  unsigned char* px = stbi_load(path.c_str(), &im.w, &im.h, &n, 3);
  REQUIRE(px != nullptr);
  im.rgb.assign(px, px + static_cast<size_t>(im.w) * im.h * 3);
  stbi_image_free(px);
  return im;
}

/// A one-finger drag on u_wall from the crowd's centroid to `to` (world), 3 s of play from
/// it; returns the report (and the screenshot at `png` if given).
json drag_on_u_wall(sim::Vec2 to, const std::string& tag, bool overlay, const std::string& png) {
  std::string probe = (tmp_dir() / (tag + "_probe.json")).string();
  REQUIRE(run_game("--headless --frames 2 --scene u_wall --agents 60 --report " + q(probe),
                   (tmp_dir() / (tag + "_probe.log")).string()) == 0);
  const json pr = read_report(probe);
  control::Recording rec = aimed_recording(pr);
  const double wpp = pr["start"]["camera"]["world_per_px"].get<double>();
  const sim::Vec2 o = vec(pr["start"]["camera"]["world_origin"]);
  auto px = [&](sim::Vec2 w) { return sim::Vec2((w.x - o.x) / wpp, (o.y - w.y) / wpp); };
  add_strokes(&rec, {px(rec.meta.crowd.centroid)}, {px(to)}, 0, 0.5);
  std::string file = (tmp_dir() / (tag + ".touch.jsonl")).string();
  REQUIRE(control::save_recording(file, rec));
  std::string report = (tmp_dir() / (tag + ".json")).string();
  std::string log = (tmp_dir() / (tag + ".log")).string();
  std::string args = "--headless --frames 180 --scene u_wall --agents 60 --replay-delay 0.2 --db " +
                     q(default_db()) + " --replay " + q(file) + " --report " + q(report);
  if (overlay) args += " --nav-overlay";
  if (!png.empty()) args += " --screenshot " + q(png);
  const int rc = run_game(args, log);
  INFO(slurp(log));
  REQUIRE(rc == 0);
  return read_report(report);
}

}  // namespace

TEST_CASE("the navigation overlay draws the group's route in the screenshot, only when on",
          "[game]") {
  const sim::Vec2 goal{25, 0};  // the u_wall goal's centre: the route goes round the U
  const std::string on_png = (tmp_dir() / "overlay_on.png").string();
  const std::string off_png = (tmp_dir() / "overlay_off.png").string();
  const json on = drag_on_u_wall(goal, "overlay_on", true, on_png);
  const json off = drag_on_u_wall(goal, "overlay_off", false, off_png);
  CHECK(on["nav_overlay"] == true);
  CHECK(off["nav_overlay"] == false);
  REQUIRE(on["gestures"].size() == 1);
  const json& g = on["gestures"][0];
  INFO(g.dump(2));
  REQUIRE(g["status"] == "accepted");
  REQUIRE(g["routes"].size() == 1);
  const json& route = g["routes"][0];
  CHECK(route["routed"] == true);
  REQUIRE(route["points"].size() >= 3);  // round the arm's end: corners
  // Sample the route every 0.5 m on screen (the end camera) and count samples with the
  // route's colour within 2 px.
  const Image a = load_png(on_png), b = load_png(off_png);
  const json& cam = on["end"]["camera"];
  const double wpp = cam["world_per_px"].get<double>();
  const sim::Vec2 o = vec(cam["world_origin"]);
  int samples = 0, hit_on = 0, hit_off = 0;
  const json& pts = route["points"];
  for (size_t k = 1; k < pts.size(); ++k) {
    const sim::Vec2 p0 = vec(pts[k - 1]), p1 = vec(pts[k]);
    const int n = std::max(1, static_cast<int>(sim::length(p1 - p0) / 0.5));
    for (int i = 0; i < n; ++i) {
      const sim::Vec2 w = p0 + (p1 - p0) * (static_cast<double>(i) / n);
      const int x = static_cast<int>((w.x - o.x) / wpp), y = static_cast<int>((o.y - w.y) / wpp);
      if (x < 0 || y < 0 || x >= a.w || y >= a.h) continue;
      ++samples;
      bool ha = false, hb = false;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          ha = ha || a.route_pixel(x + dx, y + dy);
          hb = hb || b.route_pixel(x + dx, y + dy);
        }
      hit_on += ha;
      hit_off += hb;
    }
  }
  std::printf("overlay: %d of %d route samples drawn with the overlay, %d without\n", hit_on,
              samples, hit_off);
  REQUIRE(samples > 50);
  // Agents and panels may cover some of it.
  CHECK(hit_on >= 0.6 * samples);
  CHECK(hit_off <= 0.05 * samples);
}

TEST_CASE("a destination inside a wall goes to the nearest walkable point and the banner says so",
          "[game]") {
  // Inside the U's closed end (x in [6, 8]), nearer its outer face: the nearest walkable
  // point lies outside the U, so the crowd is routed round the wall.
  const json r = drag_on_u_wall({7.4, 0}, "inside_wall", false, "");
  REQUIRE(r["gestures"].size() == 1);
  const json& g = r["gestures"][0];
  INFO(g.dump(2));
  REQUIRE(g["status"] == "accepted");
  REQUIRE(g["routes"].size() == 1);
  const json& route = g["routes"][0];
  CHECK(route["end_moved"] == true);
  CHECK(route["reachable"] == true);
  const sim::Vec2 end = vec(route["points"].back());
  CHECK(end.x > 8.0);  // outside the U's closed end
  CHECK(std::abs(end.y) < 1.0);
  const std::string notes = g["route_notes"].get<std::string>();
  CHECK(notes.find("destination moved") != std::string::npos);
  const std::string banner = r["banner"].get<std::string>();
  INFO(banner);
  CHECK(banner.find("not walkable") != std::string::npos);
  CHECK(banner.find("nearest walkable point") != std::string::npos);
}

TEST_CASE(
    "a drag to the far bank (another island) says the crowd cannot get there, and the "
    "crowd walks to the nearest reachable point",
    "[game]") {
  // far_bank: a wall from edge to edge at x in [10, 12]; the crowd starts west of it.
  std::string probe = (tmp_dir() / "far_bank_probe.json").string();
  REQUIRE(run_game("--headless --frames 2 --scene far_bank --agents 60 --report " + q(probe),
                   (tmp_dir() / "far_bank_probe.log").string()) == 0);
  const json pr = read_report(probe);
  control::Recording rec = aimed_recording(pr);
  const double wpp = pr["start"]["camera"]["world_per_px"].get<double>();
  const sim::Vec2 o = vec(pr["start"]["camera"]["world_origin"]);
  auto px = [&](sim::Vec2 w) { return sim::Vec2((w.x - o.x) / wpp, (o.y - w.y) / wpp); };
  const sim::Vec2 far{25, 5};  // on the far bank
  add_strokes(&rec, {px(rec.meta.crowd.centroid)}, {px(far)}, 0, 0.5);
  const std::string file = (tmp_dir() / "far_bank.touch.jsonl").string();
  REQUIRE(control::save_recording(file, rec));
  auto play = [&](int frames) {
    const std::string tag = "far_bank_" + std::to_string(frames);
    const std::string report = (tmp_dir() / (tag + ".json")).string();
    const std::string log = (tmp_dir() / (tag + ".log")).string();
    const int rc = run_game("--headless --frames " + std::to_string(frames) +
                                " --scene far_bank --agents 60 --replay-delay 0.2 --db " +
                                q(default_db()) + " --replay " + q(file) + " --report " + q(report),
                            log);
    INFO(slurp(log));
    REQUIRE(rc == 0);
    return read_report(report);
  };
  // 3 s of play: the answer and its banner, still shown.
  const json r = play(180);
  REQUIRE(r["gestures"].size() == 1);
  const json& g = r["gestures"][0];
  INFO(g.dump(2));
  REQUIRE(g["status"] == "accepted");
  CHECK(g["unreachable"] == true);
  REQUIRE(g["routes"].size() >= 1);
  CHECK(g["routes"][0]["reachable"] == false);
  const std::string notes = g["route_notes"].get<std::string>();
  CHECK(notes.find("cannot get there") != std::string::npos);
  CHECK(notes.find("another island") != std::string::npos);
  const std::string banner = r["banner"].get<std::string>();
  INFO(banner);
  CHECK(banner.find("cannot get there") != std::string::npos);
  CHECK(r["banner_warning"] == true);
  // 20 s of play: the crowd does not freeze; it walks east toward the wall (the nearest
  // reachable point) and none of it crosses.
  const json l = play(1200);
  const sim::Vec2 c0 = vec(l["centroid_start"]), c1 = vec(l["centroid_end"]);
  INFO("centroid " << c0.x << ", " << c0.y << " -> " << c1.x << ", " << c1.y);
  CHECK(c1.x - c0.x > 5.0);
  CHECK(c1.x < 10.0);
  for (const json& sq : l["end"]["squads"])
    for (const json& p : sq["hull"]["world"]) CHECK(p[0].get<double>() < 10.0);
}
