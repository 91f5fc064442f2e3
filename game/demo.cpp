// demo.cpp - synthesised gesture recordings for the demo and the benchmark, and retargeting
// of a recording onto another crowd (see app.h).
//
// make_gesture() uses control's synthetic-designer models (control/synth.h) on a library clip
// of the wanted motion type when available - the same models that generated the default
// database - so the demo's gestures are drawn the way the database's designers draw. The
// "scribble" kind is deliberately unlike any command (a test of the unknown-gesture rule).
#include <cmath>
#include <random>

#include "app.h"
#include "content/library.h"
#include "control/synth.h"

namespace game {
namespace {

control::Recording blank(const Camera& cam, const sim::CrowdFrame& crowd) {
  control::Recording rec;
  rec.meta.designer = "demo";
  rec.meta.source = "game-demo";
  rec.meta.screen_w = cam.width;
  rec.meta.screen_h = cam.height;
  rec.meta.world_per_px = cam.world_per_px();
  rec.meta.world_origin = cam.world_origin();
  rec.meta.crowd = crowd;
  return rec;
}

void add(control::Recording* rec, control::TouchType type, int finger, double t, sim::Vec2 px) {
  rec->events.push_back(control::TouchEvent{type, finger, t, px.x, px.y});
}

/// Fingers moving along straight lines from a[i] to b[i] over `dur` seconds at 60 Hz.
void strokes(control::Recording* rec, const std::vector<sim::Vec2>& a,
             const std::vector<sim::Vec2>& b, double t0, double dur) {
  const int n = std::max(2, static_cast<int>(dur * 60));
  for (size_t f = 0; f < a.size(); ++f) add(rec, control::TouchType::Down, int(f) + 1, t0, a[f]);
  for (int i = 1; i <= n; ++i) {
    double u = double(i) / n, s = u * u * (3 - 2 * u);  // ease in/out like a hand
    for (size_t f = 0; f < a.size(); ++f)
      add(rec, control::TouchType::Move, int(f) + 1, t0 + dur * u, a[f] + (b[f] - a[f]) * s);
  }
  for (size_t f = 0; f < a.size(); ++f)
    add(rec, control::TouchType::Up, int(f) + 1, t0 + dur, b[f]);
}

/// A synthetic designer's recording (style index `style`) for library clip `name`.
bool synthetic(const std::string& name, int style, control::Recording* out) {
  for (const content::ClipSpec& spec : content::clip_library()) {
    if (spec.name != name) continue;
    sim::CrowdClip clip;
    if (!content::make_clip(spec.name, 80, 1, &clip)) return false;
    const auto& styles = control::designer_styles();
    if (styles.empty()) return false;
    auto recs = control::synthesize_gestures(clip, spec.label, styles[style % styles.size()], 1, 7);
    if (recs.empty() || recs[0].events.empty()) return false;
    *out = std::move(recs[0]);
    return true;
  }
  return false;
}

}  // namespace

control::Recording make_gesture(const std::string& kind, const sim::CrowdFrame& crowd,
                                const Camera& cam, double t0) {
  control::Recording rec = blank(cam, crowd);
  const sim::Vec2 c = cam.to_screen(crowd.centroid);
  const double r = std::max(crowd.spread * cam.px_per_m, 10.0);  // crowd spread, pixels
  control::Recording syn;
  if (kind == "drag_e" && synthetic("move_e_10m", 0, &syn)) {
    retarget_recording(&syn, crowd, cam);
    return syn;
  }
  if (kind == "split" && synthetic("split2_y", 1, &syn)) {  // north and south, as two gates asks
    retarget_recording(&syn, crowd, cam);
    return syn;
  }
  if (kind == "drag_e" || kind == "drag_n") {
    sim::Vec2 d = kind == "drag_e" ? sim::Vec2(3 * r, 0) : sim::Vec2(0, -3 * r);
    strokes(&rec, {c}, {c + d}, t0, 0.8);
  } else if (kind == "split") {  // screen y points down: the fingers part north and south
    strokes(&rec, {c - sim::Vec2(0, 0.3 * r), c + sim::Vec2(0, 0.3 * r)},
            {c - sim::Vec2(0, 2.5 * r), c + sim::Vec2(0, 2.5 * r)}, t0, 0.7);
  } else {  // scribble: three fingers zig-zagging far from the crowd, unlike any command
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1, 1);
    sim::Vec2 base = c + sim::Vec2(6 * r, -4 * r);
    base.x = std::clamp(base.x, 100.0, cam.width - 100.0);
    base.y = std::clamp(base.y, 100.0, cam.height - 100.0);
    std::vector<sim::Vec2> p = {base, base + sim::Vec2(40, 10), base + sim::Vec2(-30, 35)};
    for (size_t f = 0; f < p.size(); ++f) add(&rec, control::TouchType::Down, int(f) + 1, t0, p[f]);
    for (int i = 1; i <= 150; ++i) {
      double t = t0 + i / 60.0;
      for (size_t f = 0; f < p.size(); ++f) {
        p[f] += sim::Vec2(u(rng) * 60, u(rng) * 60) * ((i / 8) % 2 ? 1.0 : -1.0);
        p[f].x = std::clamp(p[f].x, 5.0, cam.width - 5.0);
        p[f].y = std::clamp(p[f].y, 5.0, cam.height - 5.0);
        add(&rec, control::TouchType::Move, int(f) + 1, t, p[f]);
      }
    }
    for (size_t f = 0; f < p.size(); ++f)
      add(&rec, control::TouchType::Up, int(f) + 1, t0 + 2.5, p[f]);
  }
  return rec;
}

control::Recording make_drag_to(const sim::CrowdFrame& crowd, sim::Vec2 to, const Camera& cam,
                                double t0, double dur) {
  control::Recording rec = blank(cam, crowd);
  strokes(&rec, {cam.to_screen(crowd.centroid)}, {cam.to_screen(to)}, t0, dur);
  return rec;
}

void retarget_recording(control::Recording* rec, const sim::CrowdFrame& crowd, const Camera& cam) {
  control::RecordingMeta& m = rec->meta;
  // 1. Into this window's pixels: uniform scale, centred (no distortion of another aspect).
  const double sw = m.screen_w > 0 ? m.screen_w : cam.width,
               sh = m.screen_h > 0 ? m.screen_h : cam.height;
  const double s = std::min(cam.width / sw, cam.height / sh);
  const double offx = (cam.width - sw * s) / 2, offy = (cam.height - sh * s) / 2;
  for (control::TouchEvent& e : rec->events) {
    e.x = e.x * s + offx;
    e.y = e.y * s + offy;
  }
  double wpp = (m.world_per_px > 0 ? m.world_per_px : 0.05) / s;
  sim::Vec2 origin = m.world_origin + sim::Vec2(-offx * wpp, offy * wpp);
  m.screen_w = cam.width;
  m.screen_h = cam.height;
  // 2. Onto `crowd`: the same crowd-local gesture (pixels fixed, mapping scaled and shifted).
  const double old_spread = m.crowd.spread > 0 ? m.crowd.spread : 1.0;
  const double k = crowd.spread / old_spread;
  m.world_per_px = wpp * k;
  m.world_origin = crowd.centroid + (origin - m.crowd.centroid) * k;
  m.crowd = crowd;
  // 3. Into the current camera's pixels (the view stays where the player has it): every
  // event keeps its world position, hence its crowd-local position.
  for (control::TouchEvent& e : rec->events) {
    if (!std::isfinite(e.x) || !std::isfinite(e.y)) continue;  // bad samples stay bad
    sim::Vec2 px = cam.to_screen(control::screen_to_world(m, e.x, e.y));
    e.x = px.x;
    e.y = px.y;
  }
  m.world_per_px = cam.world_per_px();
  m.world_origin = cam.world_origin();
}

}  // namespace game
