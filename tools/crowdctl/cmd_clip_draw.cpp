// cmd_clip_draw.cpp - `crowdctl clip draw` (a clip with its fitted groups, PNG + SVG) and
// `crowdctl clip play` (the headless demo: a library clip played on a CrowdSim crowd, PNG
// frames), both drawn with cairo.
//
// [SECTION] Drawing helpers (view transform, palette, ellipses)
// [SECTION] clip draw
// [SECTION] clip play
// [SECTION] Registration
#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "commands.h"
#include "content/library.h"
#include "sim/clip.h"
#include "sim/clip_eval.h"
#include "sim/crowd.h"
#include "sim/file_io.h"
#include "sim/motion.h"

namespace crowdctl {

// From cmd_clip.cpp.
sim::Status load_any_clip(const std::string& what, int agents, std::uint64_t seed,
                          sim::CrowdClip* out);
[[noreturn]] void fail(const std::string& message);

namespace {

// [SECTION] Drawing helpers (view transform, palette, ellipses)

struct Rgb {
  double r, g, b;
};
const Rgb kPalette[12] = {{0.12, 0.47, 0.71}, {0.90, 0.45, 0.05}, {0.17, 0.60, 0.17},
                          {0.80, 0.15, 0.16}, {0.55, 0.38, 0.74}, {0.55, 0.34, 0.29},
                          {0.85, 0.40, 0.72}, {0.45, 0.45, 0.45}, {0.70, 0.70, 0.10},
                          {0.09, 0.75, 0.81}, {0.10, 0.20, 0.50}, {0.50, 0.05, 0.30}};
Rgb group_colour(int g) {
  return g < 0 ? Rgb{0.6, 0.6, 0.6} : kPalette[g % 12];
}
void set(cairo_t* cr, Rgb c, double a = 1) {
  cairo_set_source_rgba(cr, c.r, c.g, c.b, a);
}

/// World metres -> pixels (y up in the world, down on the page), aspect preserved.
struct View {
  double sx = 1, ox = 0, oy = 0;
  double px(double x) const { return ox + x * sx; }
  double py(double y) const { return oy - y * sx; }
};

struct Bounds {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  void add(sim::Vec2 p) {
    if (!sim::is_finite(p)) return;
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  }
  bool empty() const { return x0 > x1; }
  void pad(double m) { x0 -= m, y0 -= m, x1 += m, y1 += m; }
};

View fit_view(Bounds b, double left, double top, double w, double h) {
  if (b.empty()) b = Bounds{-1, -1, 1, 1};
  const double bw = std::max(1e-3, b.x1 - b.x0), bh = std::max(1e-3, b.y1 - b.y0);
  View v;
  v.sx = std::min(w / bw, h / bh);
  v.ox = left + (w - bw * v.sx) / 2 - b.x0 * v.sx;
  v.oy = top + (h - bh * v.sx) / 2 + b.y1 * v.sx;
  return v;
}

/// Axes of the k-sigma ellipse of a 2x2 covariance: half-lengths and angle.
void ellipse_axes(const sim::Mat2& c, double k, double* a, double* b, double* angle) {
  const double tr = c.trace(), det = c.det();
  const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
  const double l1 = std::max(0.0, tr / 2 + disc), l2 = std::max(0.0, tr / 2 - disc);
  *a = k * std::sqrt(l1);
  *b = k * std::sqrt(l2);
  *angle = std::fabs(c.xy) < 1e-15 ? (c.xx >= c.yy ? 0.0 : M_PI / 2) : std::atan2(l1 - c.xx, c.xy);
}

void path_ellipse(cairo_t* cr, const View& v, sim::Vec2 m, const sim::Mat2& cov, double k) {
  double a, b, ang;
  ellipse_axes(cov, k, &a, &b, &ang);
  cairo_save(cr);
  cairo_translate(cr, v.px(m.x), v.py(m.y));
  cairo_rotate(cr, -ang);
  cairo_scale(cr, std::max(a * v.sx, 0.5), std::max(b * v.sx, 0.5));
  cairo_new_sub_path(cr);
  cairo_arc(cr, 0, 0, 1, 0, 2 * M_PI);
  cairo_restore(cr);
}

// A filled arrow head at tip pointing away from `from`: sides length_px long at half_angle
// (radians) to the shaft.
void arrow_head(cairo_t* cr, const View& v, sim::Vec2 from, sim::Vec2 tip, double length_px,
                double half_angle) {
  const double a = std::atan2(-(tip.y - from.y), tip.x - from.x);  // screen y points down
  const double x = v.px(tip.x), y = v.py(tip.y);
  cairo_new_path(cr);
  cairo_move_to(cr, x, y);
  for (const double side : {a - half_angle, a + half_angle})
    cairo_line_to(cr, x - length_px * std::cos(side), y - length_px * std::sin(side));
  cairo_close_path(cr);
  cairo_fill(cr);
}

void draw_obstacles(cairo_t* cr, const View& v, const std::vector<sim::Obstacle>& obs) {
  for (const auto& o : obs) {
    if (o.vertices.empty()) continue;
    cairo_new_path(cr);
    for (const auto& p : o.vertices) cairo_line_to(cr, v.px(p.x), v.py(p.y));
    cairo_close_path(cr);
    cairo_set_source_rgb(cr, 0.55, 0.53, 0.50);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.30, 0.28, 0.26);
    cairo_set_line_width(cr, 1.2);
    cairo_stroke(cr);
  }
}

/// Light metric grid with labels, spacing chosen for ~8 lines.
void draw_grid(cairo_t* cr, const View& v, const Bounds& b) {
  const double span = std::max(b.x1 - b.x0, b.y1 - b.y0);
  double step = 1;
  for (double s : {1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0})
    if (span / s <= 10) {
      step = s;
      break;
    }
  cairo_set_line_width(cr, 0.6);
  cairo_select_font_face(cr, "Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 10);
  char buf[32];
  for (double x = std::ceil(b.x0 / step) * step; x <= b.x1; x += step) {
    cairo_set_source_rgb(cr, 0.90, 0.90, 0.90);
    cairo_move_to(cr, v.px(x), v.py(b.y0));
    cairo_line_to(cr, v.px(x), v.py(b.y1));
    cairo_stroke(cr);
    std::snprintf(buf, sizeof buf, "%g", x + 0.0);  // + 0.0: no "-0"
    cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
    cairo_move_to(cr, v.px(x) + 2, v.py(b.y0) - 3);
    cairo_show_text(cr, buf);
  }
  for (double y = std::ceil(b.y0 / step) * step; y <= b.y1; y += step) {
    cairo_set_source_rgb(cr, 0.90, 0.90, 0.90);
    cairo_move_to(cr, v.px(b.x0), v.py(y));
    cairo_line_to(cr, v.px(b.x1), v.py(y));
    cairo_stroke(cr);
    std::snprintf(buf, sizeof buf, "%g", y + 0.0);
    cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
    cairo_move_to(cr, v.px(b.x0) + 2, v.py(y) - 2);
    cairo_show_text(cr, buf);
  }
  cairo_set_source_rgb(cr, 0.75, 0.75, 0.75);
  cairo_rectangle(cr, v.px(b.x0), v.py(b.y1), (b.x1 - b.x0) * v.sx, (b.y1 - b.y0) * v.sx);
  cairo_stroke(cr);
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size, bool bold = false,
          double grey = 0.1) {
  cairo_select_font_face(cr, "Sans", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_set_source_rgb(cr, grey, grey, grey);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, s.c_str());
}

/// World-frame Gaussian of a local-frame one.
sim::Gaussian2 to_world(const sim::CrowdFrame& f, const sim::Gaussian2& g) {
  const double s2 = f.spread * f.spread;
  return {f.to_world(g.mean), sim::Mat2{g.cov.xx * s2, g.cov.xy * s2, g.cov.yy * s2}};
}

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

// [SECTION] clip draw

void draw_clip_figure(cairo_t* cr, double W, double H, const sim::CrowdClip& clip,
                      const sim::CrowdMotion& m, const std::vector<int>& assign,
                      const sim::CrowdFrame& frame, bool synthetic,
                      const std::vector<std::vector<sim::Vec2>>& recon = {}) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  const double legend_w = 250, left = 30, top = 78, bottom = 30;
  Bounds b;
  for (const auto& tr : clip.tracks)
    for (const auto& p : tr.p) b.add(p);
  for (const auto& o : clip.obstacles)
    for (const auto& p : o.vertices) b.add(p);
  for (const auto& g : m.groups)
    for (const auto& s : g.steps) {
      const auto w = to_world(frame, s);
      double a, bb, ang;
      ellipse_axes(w.cov, 2, &a, &bb, &ang);
      b.add(w.mean + sim::Vec2(a, a));
      b.add(w.mean - sim::Vec2(a, a));
    }
  b.pad(1.0);
  const View v = fit_view(b, left, top, W - legend_w - left - 20, H - top - bottom);
  draw_grid(cr, v, b);
  draw_obstacles(cr, v, clip.obstacles);

  // Trajectories, coloured by fitted group.
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  const double traj_alpha = clip.tracks.size() > 300 ? 0.18 : 0.35;
  for (size_t c = 0; c < clip.tracks.size(); ++c) {
    const auto& tr = clip.tracks[c];
    const int g = c < assign.size() ? assign[c] : -1;
    set(cr, group_colour(g), traj_alpha);
    cairo_set_line_width(cr, 1.0);
    cairo_new_path(cr);
    for (const auto& p : tr.p) cairo_line_to(cr, v.px(p.x), v.py(p.y));
    cairo_stroke(cr);
  }
  const double dot = std::clamp(0.25 * v.sx, 1.5, 4.0);
  for (size_t c = 0; c < clip.tracks.size(); ++c) {
    const auto& tr = clip.tracks[c];
    if (tr.p.empty()) continue;
    const int g = c < assign.size() ? assign[c] : -1;
    set(cr, group_colour(g), 0.8);
    cairo_set_line_width(cr, 0.8);
    cairo_new_path(cr);
    cairo_arc(cr, v.px(tr.p.front().x), v.py(tr.p.front().y), dot, 0, 2 * M_PI);
    cairo_stroke(cr);
    cairo_new_path(cr);
    cairo_arc(cr, v.px(tr.p.back().x), v.py(tr.p.back().y), dot, 0, 2 * M_PI);
    cairo_fill(cr);
  }
  // The reconstruction (the simulator playing the fitted motion): thin dashed black paths.
  if (!recon.empty()) {
    const double dash[] = {4.0, 3.0};
    cairo_set_dash(cr, dash, 2, 0);
    cairo_set_source_rgba(cr, 0, 0, 0, 0.75);
    cairo_set_line_width(cr, 0.9);
    for (const auto& path : recon) {
      cairo_new_path(cr);
      for (const auto& p : path) cairo_line_to(cr, v.px(p.x), v.py(p.y));
      cairo_stroke(cr);
    }
    cairo_set_dash(cr, nullptr, 0, 0);
  }
  // Each group's start velocity: an arrow from its start mean, 2 s long.
  for (int g = 0; g < m.num_groups() && m.steps >= 2; ++g) {
    const auto& st = m.groups[g].steps;
    const sim::Vec2 p0 = frame.to_world(st[0].mean);
    const sim::Vec2 vel = (frame.to_world(st[1].mean) - p0) * ((m.steps - 1) / m.duration);
    const sim::Vec2 p1 = p0 + vel * 2.0;
    if (sim::length(p1 - p0) * v.sx < 3) continue;
    set(cr, group_colour(g), 1.0);
    cairo_set_line_width(cr, 2.5);
    cairo_new_path(cr);
    cairo_move_to(cr, v.px(p0.x), v.py(p0.y));
    cairo_line_to(cr, v.px(p1.x), v.py(p1.y));
    cairo_stroke(cr);
    arrow_head(cr, v, p0, p1, 9, 0.5);
  }
  // Covariance ellipses over time (2 sigma) and the group mean paths.
  for (int g = 0; g < m.num_groups(); ++g) {
    const auto& steps = m.groups[g].steps;
    const int S = static_cast<int>(steps.size());
    const int every = std::max(1, (S + 7) / 8);
    for (int i = 0; i < S; ++i) {
      if (i % every != 0 && i != S - 1) continue;
      const double u = S > 1 ? static_cast<double>(i) / (S - 1) : 1;
      const auto w = to_world(frame, steps[i]);
      path_ellipse(cr, v, w.mean, w.cov, 2.0);
      set(cr, group_colour(g), 0.05 + 0.07 * u);
      cairo_fill_preserve(cr);
      set(cr, group_colour(g), 0.30 + 0.65 * u);
      cairo_set_line_width(cr, 1.0 + 1.2 * u);
      cairo_stroke(cr);
    }
    set(cr, group_colour(g), 0.95);
    cairo_set_line_width(cr, 3.0);
    cairo_new_path(cr);
    for (const auto& s : steps) {
      const auto w = frame.to_world(s.mean);
      cairo_line_to(cr, v.px(w.x), v.py(w.y));
    }
    cairo_stroke(cr);
    if (S >= 2) {  // arrow head at the end of the mean path
      const auto p1 = frame.to_world(steps[S - 1].mean);
      sim::Vec2 p0 = p1;
      for (int i = S - 2; i >= 0; --i) {
        p0 = frame.to_world(steps[i].mean);
        if (sim::length(p1 - p0) * v.sx > 4) break;
      }
      if (sim::length(p1 - p0) * v.sx > 1) arrow_head(cr, v, p0, p1, 12, 0.4);
    }
  }

  // Title and legend.
  text(cr, left, 30, clip.name + (clip.label.empty() ? "" : "  (label: " + clip.label + ")"), 20,
       true);
  text(cr, left, 52,
       fmt("%.0f characters, %.1f s, ", static_cast<double>(clip.tracks.size()), clip.duration) +
           std::to_string(m.num_groups()) + " fitted group(s); " +
           (synthetic ? "synthetic clip from the project's library" : "source: " + clip.provenance),
       13, false, 0.35);
  text(cr, left, 68,
       std::string("trajectories coloured by group; ellipses: 2-sigma of each group over time "
                   "(darker = later); thick line: group mean") +
           (recon.empty() ? "" : "; arrows: group start velocity x 2 s; dashed: reconstruction"),
       11, false, 0.45);
  double lx = W - legend_w, ly = top + 10;
  text(cr, lx, ly, "Groups", 14, true);
  ly += 22;
  for (int g = 0; g < m.num_groups(); ++g) {
    int count = 0;
    for (int a : assign) count += a == g;
    set(cr, group_colour(g));
    cairo_rectangle(cr, lx, ly - 11, 14, 14);
    cairo_fill(cr);
    text(cr, lx + 22, ly, fmt("group %.0f: weight %.2f, %.0f chars", g, m.groups[g].weight, count),
         12);
    ly += 22;
  }
  ly += 10;
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_set_line_width(cr, 1);
  cairo_new_path(cr);
  cairo_arc(cr, lx + 7, ly - 4, 4, 0, 2 * M_PI);
  cairo_stroke(cr);
  text(cr, lx + 22, ly, "start position", 12);
  ly += 20;
  cairo_new_path(cr);
  cairo_arc(cr, lx + 7, ly - 4, 4, 0, 2 * M_PI);
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_fill(cr);
  text(cr, lx + 22, ly, "end position", 12);
  ly += 20;
  if (!clip.obstacles.empty()) {
    cairo_set_source_rgb(cr, 0.55, 0.53, 0.50);
    cairo_rectangle(cr, lx, ly - 11, 14, 14);
    cairo_fill(cr);
    text(cr, lx + 22, ly, "obstacle", 12);
    ly += 20;
  }
  ly += 10;
  text(cr, lx, ly,
       fmt("crowd frame: centroid (%.1f, %.1f) m,", frame.centroid.x + 0.0, frame.centroid.y + 0.0),
       11, false, 0.4);
  ly += 16;
  text(cr, lx, ly, fmt("spread %.2f m; grid in metres", frame.spread), 11, false, 0.4);
}

void run_draw(const std::string& what, int agents, std::uint64_t seed, const std::string& prefix,
              int width, int height, double t0, double window_s) {
  sim::CrowdClip clip;
  if (sim::Status s = load_any_clip(what, agents, seed, &clip); !s) fail(s.message());
  const bool synthetic = clip.provenance.rfind("content::", 0) == 0;
  sim::MotionFitParams fp;
  std::vector<std::vector<sim::Vec2>> recon;
  const sim::RealEvalParams ep = sim::default_real_eval_params();
  if (t0 >= 0) {  // one evaluation window: its characters, phase-space groups, reconstruction
    if (t0 + window_s > clip.duration + 1e-9)
      fail(what + ": --t0 " + std::to_string(t0) + " + --window " + std::to_string(window_s) +
           " s is past the clip's end (" + std::to_string(clip.duration) + " s)");
    const std::string name = clip.name;
    clip = sim::present_window(clip, t0, t0 + window_s, ep.max_gap);
    if (clip.tracks.size() < 2)
      fail(what + ": fewer than 2 characters are present throughout the window at " +
           std::to_string(t0) + " s");
    clip.name = name + fmt(" [%.1f, %.1f] s", t0, t0 + window_s);
    fp = ep.fit;
    fp.steps = std::clamp(static_cast<int>(std::lround(window_s / 0.4)) + 1, 2, 256);
    fp.trajectory_samples = std::min(fp.trajectory_samples, fp.steps);
  }
  sim::CrowdMotion m;
  std::vector<int> assign;
  if (sim::Status s = sim::fit_crowd_motion(clip, fp, &m, &assign); !s) fail(s.message());
  const sim::CrowdFrame frame = sim::start_frame(clip);
  if (t0 >= 0) {
    const sim::ResampledClip real = sim::resample(clip, fp.steps);
    const double edt = window_s / (fp.steps - 1);
    const int kv = std::clamp(static_cast<int>(std::lround(ep.cv_fit_time / edt)), 1, fp.steps - 1);
    std::vector<sim::Vec2> vel0;
    for (const auto& p : real.pos) vel0.push_back((p[kv] - p[0]) / (kv * edt));
    if (sim::Status s = sim::play_motion_on(real, vel0, m, ep, &recon); !s) fail(s.message());
  }
  const std::string png = prefix + ".png", svg = prefix + ".svg";
  for (const std::string& out : {png, svg})
    if (sim::Status s = sim::check_output_not_input(out, {what}, "--out"); !s) fail(s.message());
  // Each figure is written to a temporary file and renamed into place when complete.
  sim::AtomicFile png_file, svg_file;
  if (sim::Status s = png_file.open(png); !s) fail(s.message());
  if (sim::Status s = svg_file.open(svg); !s) fail(s.message());
  {
    cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height);
    cairo_t* cr = cairo_create(surf);
    draw_clip_figure(cr, width, height, clip, m, assign, frame, synthetic, recon);
    cairo_destroy(cr);
    const cairo_status_t st = cairo_surface_write_to_png(surf, png_file.temp_path().c_str());
    cairo_surface_destroy(surf);
    if (st != CAIRO_STATUS_SUCCESS)
      fail(png + ": cannot write PNG (" + cairo_status_to_string(st) + ")");
  }
  {
    cairo_surface_t* surf = cairo_svg_surface_create(svg_file.temp_path().c_str(), width, height);
    cairo_t* cr = cairo_create(surf);
    draw_clip_figure(cr, width, height, clip, m, assign, frame, synthetic, recon);
    cairo_destroy(cr);
    cairo_surface_finish(surf);
    const cairo_status_t st = cairo_surface_status(surf);
    cairo_surface_destroy(surf);
    if (st != CAIRO_STATUS_SUCCESS)
      fail(svg + ": cannot write SVG (" + cairo_status_to_string(st) + ")");
  }
  if (sim::Status s = png_file.commit(); !s) fail(s.message());
  if (sim::Status s = svg_file.commit(); !s) fail(s.message());
  std::printf("wrote %s and %s: %s, %zu characters, %d group(s)\n", png.c_str(), svg.c_str(),
              clip.name.c_str(), clip.tracks.size(), m.num_groups());
}

// [SECTION] clip play

void run_play(const std::string& name, const std::string& dir, int agents, int frames,
              int fit_agents, std::uint64_t seed, int width, int height) {
  bool known = false;
  for (const auto& spec : content::clip_library()) known |= spec.name == name;
  if (!known) fail("unknown clip '" + name + "' (see `crowdctl clip list`)");
  // The motion is fitted on a designer-sized clip and played on a crowd of another size:
  // the feature lives in the crowd's frame, so it applies to any crowd.
  sim::CrowdClip ref, crowd_clip;
  content::make_clip(name, fit_agents, seed, &ref);
  content::make_clip(name, agents, seed + 1, &crowd_clip);
  sim::CrowdMotion motion;
  if (sim::Status s = sim::fit_crowd_motion(ref, sim::MotionFitParams{}, &motion); !s)
    fail(s.message());

  sim::CrowdSimDef def;
  sim::CrowdSim crowd(def);
  std::vector<int> ids;
  for (const auto& tr : crowd_clip.tracks) ids.push_back(crowd.add_agent(tr.p.front()));
  crowd.set_obstacles(crowd_clip.obstacles);
  sim::CommandParams cp;
  if (sim::Status s = crowd.command(ids, motion, cp); !s) fail(s.message());

  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) fail(dir + ": cannot create directory (" + ec.message() + ")");

  const double dt = 1.0 / 30;
  const double total = motion.duration / cp.playback_speed + 2.0;
  const int steps = static_cast<int>(std::ceil(total / dt));
  const int every = std::max(1, steps / std::max(1, frames - 1));

  // The crowd's frame at the command (as CrowdSim uses it) for drawing the Gaussians.
  sim::CrowdClip start_only;
  start_only.duration = 1;
  for (size_t i = 0; i < ids.size(); ++i)
    start_only.tracks.push_back(sim::Track{static_cast<int>(i), {0}, {crowd.positions()[ids[i]]}});
  const sim::CrowdFrame frame = sim::start_frame(start_only);

  // Fixed view over everything the crowd and the motion may cover.
  Bounds b;
  for (const auto& g : motion.groups)
    for (const auto& st : g.steps) {
      const auto w = to_world(frame, st);
      const double r = 2 * std::sqrt(std::max(w.cov.xx, w.cov.yy));
      b.add(w.mean + sim::Vec2(r, r));
      b.add(w.mean - sim::Vec2(r, r));
    }
  for (const auto& tr : crowd_clip.tracks)
    for (const auto& p : tr.p) b.add(p);
  for (const auto& o : crowd_clip.obstacles)
    for (const auto& p : o.vertices) b.add(p);
  b.pad(2.0);
  const double top = 60;
  const View v = fit_view(b, 20, top, width - 40, height - top - 20);

  std::vector<std::vector<sim::Vec2>> trail;
  int written = 0;
  double min_dist = 1e300;
  std::string first, last;
  for (int k = 0; k <= steps && written < frames; ++k) {
    if (k > 0) crowd.step(dt);
    const auto& pos = crowd.positions();
    if (k % 3 == 0) trail.push_back(pos);
    if (trail.size() > 20) trail.erase(trail.begin());
    if (pos.size() <= 3000 && k % 10 == 0) {
      for (size_t i = 0; i < pos.size(); ++i)
        for (size_t j = i + 1; j < pos.size(); ++j)
          min_dist = std::min(min_dist, sim::length(pos[i] - pos[j]));
    }
    if (k % every != 0 && k != steps) continue;

    cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height);
    cairo_t* cr = cairo_create(surf);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    draw_grid(cr, v, b);
    draw_obstacles(cr, v, crowd_clip.obstacles);
    // Commanded group Gaussians at the current normalised time.
    const double u = std::clamp(crowd.time() * cp.playback_speed / motion.duration, 0.0, 1.0);
    for (int g = 0; g < motion.num_groups(); ++g) {
      const auto& st = motion.groups[g].steps;
      const double x = u * (st.size() - 1);
      const size_t i0 = static_cast<size_t>(std::floor(x)), i1 = std::min(st.size() - 1, i0 + 1);
      const double a = x - i0;
      sim::Gaussian2 gs{st[i0].mean * (1 - a) + st[i1].mean * a,
                        sim::Mat2{st[i0].cov.xx * (1 - a) + st[i1].cov.xx * a,
                                  st[i0].cov.xy * (1 - a) + st[i1].cov.xy * a,
                                  st[i0].cov.yy * (1 - a) + st[i1].cov.yy * a}};
      const auto w = to_world(frame, gs);
      path_ellipse(cr, v, w.mean, w.cov, 2.0);
      set(cr, group_colour(g), 0.08);
      cairo_fill_preserve(cr);
      set(cr, group_colour(g), 0.7);
      cairo_set_line_width(cr, 1.5);
      const double dash[2] = {6, 4};
      cairo_set_dash(cr, dash, 2, 0);
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0);
    }
    const auto& groups = crowd.agent_groups();
    for (size_t i = 0; i < pos.size(); ++i) {
      const Rgb c = group_colour(i < groups.size() ? groups[i] : -1);
      set(cr, c, 0.25);
      cairo_set_line_width(cr, 1);
      cairo_new_path(cr);
      for (const auto& t : trail) cairo_line_to(cr, v.px(t[i].x), v.py(t[i].y));
      cairo_stroke(cr);
    }
    const double r_px = std::max(1.5, def.radius * v.sx);
    for (size_t i = 0; i < pos.size(); ++i) {
      const Rgb c = group_colour(i < groups.size() ? groups[i] : -1);
      cairo_new_path(cr);
      cairo_arc(cr, v.px(pos[i].x), v.py(pos[i].y), r_px, 0, 2 * M_PI);
      set(cr, c, 0.9);
      cairo_fill_preserve(cr);
      cairo_set_source_rgba(cr, 0, 0, 0, 0.5);
      cairo_set_line_width(cr, 0.6);
      cairo_stroke(cr);
    }
    text(cr, 20, 28, "crowdctl clip play: " + name, 18, true);
    text(cr, 20, 48,
         fmt("t = %5.2f s   %.0f agents (CrowdSim, ORCA), motion fitted on a %.0f-character "
             "library clip (synthetic); dashed: commanded group Gaussians (2 sigma)",
             crowd.time(), static_cast<double>(pos.size()), fit_agents),
         12, false, 0.35);
    cairo_destroy(cr);
    char fname[64];
    std::snprintf(fname, sizeof fname, "frame_%04d.png", written);
    const std::string path = (std::filesystem::path(dir) / fname).string();
    sim::AtomicFile frame_file;  // complete or absent, never a cut frame
    if (sim::Status s = frame_file.open(path); !s) fail(s.message());
    const cairo_status_t st = cairo_surface_write_to_png(surf, frame_file.temp_path().c_str());
    cairo_surface_destroy(surf);
    if (st != CAIRO_STATUS_SUCCESS)
      fail(path + ": cannot write PNG (" + cairo_status_to_string(st) + ")");
    if (sim::Status s = frame_file.commit(); !s) fail(s.message());
    if (written == 0) first = path;
    last = path;
    ++written;
    std::fprintf(stderr, "\r  frames: %d", written);
  }
  std::fprintf(stderr, "\n");
  // How far the crowd ended from where the motion wanted it.
  double err = 0;
  const auto& pos = crowd.positions();
  const auto& tg = crowd.targets();
  for (size_t i = 0; i < pos.size(); ++i) err += sim::length(pos[i] - tg[i]);
  err /= std::max<size_t>(1, pos.size());
  std::printf("wrote %d frames: %s .. %s\n", written, first.c_str(), last.c_str());
  std::printf(
      "clip %s: %d groups, %.1f s simulated at 1/30 s steps, %zu agents; mean distance to "
      "target at the end %.2f m",
      name.c_str(), motion.num_groups(), crowd.time(), pos.size(), err);
  if (min_dist < 1e300) std::printf(", min distance between agents %.2f m", min_dist);
  std::printf("\n");
}

}  // namespace

// [SECTION] Registration

void register_clip_figures(CLI::App& clip) {
  {
    auto* c = clip.add_subcommand(
        "draw",
        "Draw a clip with its fitted groups (trajectories, covariance ellipses over time, "
        "obstacles) to PREFIX.png and PREFIX.svg");
    static std::string what, prefix;
    static int agents = 60, width = 1200, height = 800;
    static std::uint64_t seed = 1;
    c->add_option("clip", what, "A clip file (.json or ETH/UCY .txt) or a library clip name")
        ->required();
    c->add_option("--out", prefix, "Output prefix: writes PREFIX.png and PREFIX.svg")->required();
    c->add_option("--agents", agents, "Characters for a library clip [1, 100000]")
        ->check(cli::Integer(1, 100000));
    c->add_option("--seed", seed, "Seed for a library clip")->check(cli::Integer<std::uint64_t>());
    c->add_option("--width", width, "Figure width, px [400, 4000]")->check(cli::Integer(400, 4000));
    c->add_option("--height", height, "Figure height, px [300, 4000]")
        ->check(cli::Integer(300, 4000));
    static double t0 = -1, window_s = 8;
    c->add_option("--t0", t0,
                  "Draw one evaluation window starting here, s (its characters present "
                  "throughout, phase-space groups, the reconstruction); < 0 = the whole clip")
        ->check(cli::Real(-1, 1e6, "s"));
    c->add_option("--window", window_s, "Window length with --t0, s")
        ->check(cli::Real(0.8, 3600, "s"));
    c->callback([] { run_draw(what, agents, seed, prefix, width, height, t0, window_s); });
  }
  {
    auto* c = clip.add_subcommand(
        "play", "Headless demo: play a library clip on a simulated crowd and write PNG frames");
    static std::string name = "split2_x", dir;
    static int agents = 120, frames = 60, fit_agents = 40, width = 1000, height = 700;
    static std::uint64_t seed = 1;
    c->add_option("name", name, "Library clip name (default split2_x; see `clip list`)");
    c->add_option("--out", dir, "Directory for frame_NNNN.png")->required();
    c->add_option("--agents", agents, "Agents in the simulated crowd [1, 20000]")
        ->check(cli::Integer(1, 20000));
    c->add_option("--frames", frames, "Number of PNG frames [1, 10000]")
        ->check(cli::Integer(1, 10000));
    c->add_option("--fit-agents", fit_agents,
                  "Characters of the library clip the motion is fitted on [1, 5000]")
        ->check(cli::Integer(1, 5000));
    c->add_option("--seed", seed, "Seed (deterministic)")->check(cli::Integer<std::uint64_t>());
    c->add_option("--width", width, "Frame width, px [320, 4000]")->check(cli::Integer(320, 4000));
    c->add_option("--height", height, "Frame height, px [240, 4000]")
        ->check(cli::Integer(240, 4000));
    c->callback([] { run_play(name, dir, agents, frames, fit_agents, seed, width, height); });
  }
}

}  // namespace crowdctl
