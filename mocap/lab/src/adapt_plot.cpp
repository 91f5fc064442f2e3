// adapt_plot.cpp - the adaptation figure (see adapt_plot.h): key frames before/after
// and the critical inter-person distances over time.
#include "mocap_lab/adapt_plot.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "cairo_file.h"

namespace mocap::interaction {
namespace {

void text(cairo_t* cr, double x, double y, const std::string& s, double size = 12) {
  cairo_set_font_size(cr, size);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, s.c_str());
}

// The canonical placement of an original frame (mesh.h: canonical_frame), applied to any pose.
struct Placement {
  Vec3 centre = Vec3::Zero();
  double c = 1, s = 0;
  Vec3 operator()(const Vec3& p) const {
    const Vec3 q = p - centre;
    return Vec3(c * q.x() + s * q.z(), q.y(), -s * q.x() + c * q.z());
  }
};

Placement placement(const Pose& a, const Pose& b) {
  Placement pl;
  Vec3 ma = Vec3::Zero(), mb = Vec3::Zero();
  for (const Vec3& p : a) ma += p;
  for (const Vec3& p : b) mb += p;
  ma /= std::max<size_t>(a.size(), 1);
  mb /= std::max<size_t>(b.size(), 1);
  pl.centre = 0.5 * (ma + mb);
  const Vec3 d = mb - ma;
  const double h = std::hypot(d.x(), d.z());
  if (h > 1e-9) pl.c = d.x() / h, pl.s = d.z() / h;
  return pl;
}

}  // namespace

sim::Status write_adapt_png(const std::string& path, const PairMotion& original,
                            const AdaptResult& r, const AdaptMetrics& mt, const std::string& title,
                            int width, int height) {
  const int nf = original.frames();
  if (nf < 1) return sim::Status::Error("adaptation figure: no frames");
  cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  cairo_t* cr = cairo_create(surf);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  const Skeleton& sk = original.skeleton;
  // Key frames: the frame where the first critical pair is closest, and three spread frames.
  int closest = 0;
  if (!mt.contacts.empty()) {
    const auto& ref = mt.contacts[0].reference;
    closest = static_cast<int>(std::min_element(ref.begin(), ref.end()) - ref.begin());
  }
  std::vector<int> keys = {nf / 6, closest, nf / 2, (5 * nf) / 6};
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  const int nk = static_cast<int>(keys.size());
  const double top = 40, panel_h = height * 0.5, panel_w = static_cast<double>(width) / nk;
  // One scale for all panels: the largest extent of any key frame.
  double xext = 0.3, yext = 0.3;
  for (int f : keys) {
    const Placement pl = placement(original.a[f], original.b[f]);
    for (const PairMotion* m : {&original, &r.baseline, &r.motion})
      for (const Pose* p : {&m->a[f], &m->b[f]})
        for (const Vec3& v : *p) {
          const Vec3 q = pl(v);
          xext = std::max(xext, std::abs(q.x()));
          yext = std::max(yext, std::abs(q.y()));
        }
  }
  const double sc = std::min(0.46 * panel_w / xext, 0.42 * panel_h / yext);
  for (int k = 0; k < nk; ++k) {
    const int f = keys[k];
    const Placement pl = placement(original.a[f], original.b[f]);
    const double ox = panel_w * (k + 0.5), oy = top + panel_h / 2;
    auto draw = [&](const Pose& p, double rr, double gg, double bb, double lw, bool dashed) {
      cairo_set_source_rgb(cr, rr, gg, bb);
      cairo_set_line_width(cr, lw);
      const double dash[] = {5, 4};
      cairo_set_dash(cr, dash, dashed ? 2 : 0, 0);
      for (const auto& bn : sk.bones) {
        const Vec3 a = pl(p[bn[0]]), b = pl(p[bn[1]]);
        cairo_move_to(cr, ox + sc * a.x(), oy - sc * a.y());
        cairo_line_to(cr, ox + sc * b.x(), oy - sc * b.y());
      }
      cairo_stroke(cr);
      cairo_set_dash(cr, dash, 0, 0);
    };
    draw(original.a[f], 0.8, 0.8, 0.8, 5, false);
    draw(original.b[f], 0.8, 0.8, 0.8, 5, false);
    draw(r.baseline.a[f], 0.35, 0.35, 0.35, 1.5, true);
    draw(r.baseline.b[f], 0.35, 0.35, 0.35, 1.5, true);
    draw(r.motion.a[f], 0.12, 0.47, 0.71, 2.5, false);
    draw(r.motion.b[f], 0.9, 0.45, 0.05, 2.5, false);
    for (const auto& c : mt.contacts) {
      const Vec3 a = pl(r.motion.a[f][c.joint_a]), b = pl(r.motion.b[f][c.joint_b]);
      cairo_set_source_rgb(cr, 0.84, 0.15, 0.16);
      cairo_arc(cr, ox + sc * a.x(), oy - sc * a.y(), 3, 0, 2 * M_PI);
      cairo_fill(cr);
      cairo_arc(cr, ox + sc * b.x(), oy - sc * b.y(), 3, 0, 2 * M_PI);
      cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    char buf[64];
    std::snprintf(buf, sizeof buf, "frame %d%s", f, f == closest ? " (closest contact)" : "");
    text(cr, panel_w * k + 10, top + 14, buf, 12);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, 12, 22, title, 14);
  text(cr, 12, top + panel_h - 4,
       "light grey: original   dashed: baseline (scaled about each root)   blue/orange: adapted "
       "A/B   red dots: critical joints",
       11);
  // Distances over time, one plot per critical pair.
  const int nc = std::max<int>(1, static_cast<int>(mt.contacts.size()));
  const double py = top + panel_h + 20, ph = height - py - 40, pw = static_cast<double>(width) / nc;
  for (int k = 0; k < static_cast<int>(mt.contacts.size()); ++k) {
    const ContactTrack& c = mt.contacts[k];
    const double x0 = pw * k + 50, x1 = pw * (k + 1) - 15, y0 = py + ph, y1 = py + 18;
    double dmax = 0.05;
    for (const auto* v : {&c.reference, &c.baseline, &c.adapted})
      for (double d : *v) dmax = std::max(dmax, d);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    cairo_move_to(cr, x0, y1);
    cairo_line_to(cr, x0, y0);
    cairo_line_to(cr, x1, y0);
    cairo_stroke(cr);
    char buf[160];
    std::snprintf(buf, sizeof buf, "A %s - B %s: error base %.0f%%, ours %.0f%%",
                  sk.joints[c.joint_a].c_str(), sk.joints[c.joint_b].c_str(),
                  100 * c.baseline_error, 100 * c.adapted_error);
    text(cr, x0, py + 10, buf, 11);
    std::snprintf(buf, sizeof buf, "%.0f cm", 100 * dmax);
    text(cr, x0 - 45, y1 + 4, buf, 10);
    text(cr, x0 - 20, y0, "0", 10);
    text(cr, x1 - 60, y0 + 14, "frames", 10);
    auto line = [&](const std::vector<double>& v, double rr, double gg, double bb, bool dashed) {
      cairo_set_source_rgb(cr, rr, gg, bb);
      cairo_set_line_width(cr, 1.6);
      const double dash[] = {5, 4};
      cairo_set_dash(cr, dash, dashed ? 2 : 0, 0);
      for (size_t f = 0; f < v.size(); ++f) {
        const double x = x0 + (x1 - x0) * f / std::max<size_t>(v.size() - 1, 1);
        const double y = y0 - (y0 - y1) * v[f] / dmax;
        f ? cairo_line_to(cr, x, y) : cairo_move_to(cr, x, y);
      }
      cairo_stroke(cr);
      cairo_set_dash(cr, dash, 0, 0);
    };
    line(c.reference, 0, 0, 0, false);
    line(c.baseline, 0.45, 0.45, 0.45, true);
    line(c.adapted, 0.12, 0.47, 0.71, false);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, 12, height - 10,
       "distances: black = original x mean size (reference), dashed grey = baseline, blue = "
       "adapted",
       11);
  cairo_destroy(cr);
  sim::Status st = write_png_atomic(surf, path);
  cairo_surface_destroy(surf);
  return st;
}

}  // namespace mocap::interaction
