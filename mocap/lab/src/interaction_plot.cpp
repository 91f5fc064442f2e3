// interaction_plot.cpp - cairo PNG figures (see interaction_plot.h).
#include "mocap_lab/interaction_plot.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "cairo_file.h"
#include "mocap/mesh.h"

namespace mocap::interaction {
namespace {

struct Rgb {
  double r, g, b;
};

Rgb heat(double t) {  // 0 white -> 1 red
  t = std::clamp(t, 0.0, 1.0);
  return {1.0, 1.0 - 0.85 * t, 1.0 - 0.95 * t};
}

const Rgb kPalette[] = {{0.12, 0.47, 0.71}, {1.0, 0.5, 0.05},  {0.17, 0.63, 0.17},
                        {0.84, 0.15, 0.16}, {0.58, 0.4, 0.74}, {0.55, 0.34, 0.29},
                        {0.89, 0.47, 0.76}, {0.5, 0.5, 0.5}};

sim::Status finish(cairo_surface_t* surf, cairo_t* cr, const std::string& path) {
  cairo_destroy(cr);
  sim::Status st = write_png_atomic(surf, path);  // complete or absent (cairo_file.h)
  cairo_surface_destroy(surf);
  return st;
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size = 12) {
  cairo_set_font_size(cr, size);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, s.c_str());
}

}  // namespace

sim::Status write_breakdown_png(const std::string& path, const PairMotion& m, int frame,
                                const FrameMesh& mesh, const PartBreakdown& b,
                                const std::string& title, int width, int height) {
  if (frame < 0 || frame >= m.frames())
    return sim::Status::Error("breakdown figure: frame " + std::to_string(frame) + " out of range");
  Pose ca, cb;
  canonical_frame(m.a[frame], m.b[frame], &ca, &cb);
  cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  cairo_t* cr = cairo_create(surf);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  // Projection: side view x (A -> B) horizontal, y up; fit both skeletons.
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (const Pose* p : {&ca, &cb})
    for (const Vec3& v : *p) {
      xmin = std::min(xmin, v.x()), xmax = std::max(xmax, v.x());
      ymin = std::min(ymin, v.y()), ymax = std::max(ymax, v.y());
    }
  const double plot_w = width * 0.62, plot_h = height - 70.0;
  const double s =
      std::min(plot_w / std::max(xmax - xmin, 0.1), plot_h / std::max(ymax - ymin, 0.1)) * 0.9;
  const double ox = 20 + plot_w / 2 - s * (xmin + xmax) / 2,
               oy = 45 + plot_h / 2 + s * (ymin + ymax) / 2;
  auto P = [&](const Vec3& v) { return std::pair<double, double>(ox + s * v.x(), oy - s * v.y()); };
  double maxv = 1e-12;
  for (int p = 0; p < kBodyPartCount; ++p) maxv = std::max({maxv, b.a[p], b.b[p]});
  cairo_set_source_rgba(cr, 0.55, 0.55, 0.55, 0.5);
  cairo_set_line_width(cr, 1.0);
  for (const MeshEdge& e : mesh.edges) {
    auto [x0, y0] = P(e.pa);
    auto [x1, y1] = P(e.pb);
    cairo_move_to(cr, x0, y0);
    cairo_line_to(cr, x1, y1);
  }
  cairo_stroke(cr);
  const Skeleton& sk = m.skeleton;
  const int head = std::max(0, sk.joint_index("head"));  // the big dot and the label
  for (int who = 0; who < 2; ++who) {
    const Pose& p = who == 0 ? ca : cb;
    const auto& vals = who == 0 ? b.a : b.b;
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    for (size_t bi = 0; bi < sk.bones.size(); ++bi) {
      const int part = static_cast<int>(sk.bone_part(static_cast<int>(bi)));
      auto [x0, y0] = P(p[sk.bones[bi][0]]);
      auto [x1, y1] = P(p[sk.bones[bi][1]]);
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      cairo_set_line_width(cr, 11);
      cairo_move_to(cr, x0, y0);
      cairo_line_to(cr, x1, y1);
      cairo_stroke(cr);
      const Rgb c = heat(vals[part] / maxv);
      cairo_set_source_rgb(cr, c.r, c.g, c.b);
      cairo_set_line_width(cr, 8);
      cairo_move_to(cr, x0, y0);
      cairo_line_to(cr, x1, y1);
      cairo_stroke(cr);
    }
    for (size_t j = 0; j < p.size(); ++j) {
      const Rgb c = heat(vals[static_cast<int>(sk.part[j])] / maxv);
      auto [x, y] = P(p[j]);
      cairo_arc(cr, x, y, static_cast<int>(j) == head ? 12 : 5, 0, 2 * M_PI);
      cairo_set_source_rgb(cr, c.r, c.g, c.b);
      cairo_fill_preserve(cr);
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      cairo_set_line_width(cr, 1.5);
      cairo_stroke(cr);
    }
    auto [lx, ly] = P(p[head]);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, lx - 30, ly - 20, who == 0 ? "person A" : "person B", 13);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, 12, 22, title, 14);
  // Legend: share of each part.
  const double total = std::max(b.total(), 1e-12);
  double y = 60;
  text(cr, width * 0.68, y, "share of distance", 13);
  y += 20;
  for (int who = 0; who < 2; ++who) {
    for (int p = 0; p < kBodyPartCount; ++p) {
      const double v = who == 0 ? b.a[p] : b.b[p];
      if (v <= 0 &&
          (p == static_cast<int>(BodyPart::RightLeg) || p == static_cast<int>(BodyPart::LeftLeg)))
        continue;
      const Rgb c = heat(v / maxv);
      cairo_rectangle(cr, width * 0.68, y - 10, 14, 12);
      cairo_set_source_rgb(cr, c.r, c.g, c.b);
      cairo_fill_preserve(cr);
      cairo_set_source_rgb(cr, 0, 0, 0);
      cairo_set_line_width(cr, 1);
      cairo_stroke(cr);
      char buf[96];
      std::snprintf(buf, sizeof buf, "%s %-10s %5.1f%%", who == 0 ? "A" : "B",
                    body_part_name(static_cast<BodyPart>(p)), 100.0 * v / total);
      text(cr, width * 0.68 + 20, y, buf, 11);
      y += 16;
    }
    y += 8;
  }
  return finish(surf, cr, path);
}

sim::Status write_map_png(const std::string& path, const Eigen::MatrixXd& xy,
                          const std::vector<std::string>& labels,
                          const std::vector<std::string>& names, const std::string& title,
                          int width, int height) {
  cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  cairo_t* cr = cairo_create(surf);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  std::map<std::string, int> colour;
  for (const auto& l : labels) colour.emplace(l, static_cast<int>(colour.size()));
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (int i = 0; i < xy.rows(); ++i) {
    xmin = std::min(xmin, xy(i, 0)), xmax = std::max(xmax, xy(i, 0));
    ymin = std::min(ymin, xy(i, 1)), ymax = std::max(ymax, xy(i, 1));
  }
  const double m = 60, sx = (width - 2 * m) / std::max(xmax - xmin, 1e-12),
               sy = (height - 2 * m - 30) / std::max(ymax - ymin, 1e-12), s = std::min(sx, sy);
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, 12, 22, title, 14);
  for (int i = 0; i < xy.rows(); ++i) {
    const double x = m + (xy(i, 0) - xmin) * s, y = height - m - (xy(i, 1) - ymin) * s;
    const Rgb c = kPalette[colour[labels[i]] % 8];
    cairo_arc(cr, x, y, 6, 0, 2 * M_PI);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_fill(cr);
    if (i < static_cast<int>(names.size())) {
      cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
      text(cr, x + 8, y + 4, names[i], 9);
    }
  }
  double ly = 44;
  for (const auto& [l, k] : colour) {
    const Rgb c = kPalette[k % 8];
    cairo_arc(cr, width - 110, ly - 4, 6, 0, 2 * M_PI);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, width - 98, ly, l, 12);
    ly += 18;
  }
  return finish(surf, cr, path);
}

sim::Status write_matrix_png(const std::string& path, const std::vector<std::vector<double>>& d,
                             const std::vector<std::string>& labels, const std::string& title,
                             int cell) {
  const int n = static_cast<int>(d.size());
  const int margin = 80, w = margin + n * cell + 20, h = margin + n * cell + 20;
  cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
  cairo_t* cr = cairo_create(surf);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  double maxv = 1e-12;
  for (const auto& r : d)
    for (double v : r)
      if (std::isfinite(v)) maxv = std::max(maxv, v);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double g = std::isfinite(d[i][j]) ? d[i][j] / maxv : 1.0;
      cairo_set_source_rgb(cr, g, g, g);
      cairo_rectangle(cr, margin + j * cell, margin + i * cell, cell, cell);
      cairo_fill(cr);
    }
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, 10, 20, title, 13);
  for (int i = 0; i < n && i < static_cast<int>(labels.size()); ++i) {
    if (i == 0 || labels[i] != labels[i - 1]) {
      text(cr, 4, margin + i * cell + cell - 2, labels[i], 10);
      cairo_save(cr);
      cairo_move_to(cr, margin + i * cell + cell - 2, margin - 4);
      cairo_rotate(cr, -M_PI / 2);
      cairo_set_font_size(cr, 10);
      cairo_show_text(cr, labels[i].c_str());
      cairo_restore(cr);
    }
  }
  return finish(surf, cr, path);
}

}  // namespace mocap::interaction
