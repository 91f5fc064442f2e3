// figures.cpp - cairo figures of the boxing skill graphs (see figures.h).
//
// [SECTION] Drawing helpers
// [SECTION] Fat Graph (layout, curves: mocap/graph_layout.h)
// [SECTION] Action-based graph
// [SECTION] Signals
// [SECTION] Entry point
#include "mocap_lab/figures.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include "cairo_file.h"
#include "mocap/graph_layout.h"

namespace mocap {

namespace {

constexpr double kPi = 3.14159265358979323846;

// [SECTION] Drawing helpers

using Painter = std::function<void(cairo_t*)>;

/// Renders `paint` to a PNG and (if svg_path is non-empty) an SVG of the same size, each
/// written atomically (cairo_file.h).
sim::Status render(const std::string& png_path, const std::string& svg_path, int w, int h,
                   const Painter& paint) {
  cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h);
  cairo_t* cr = cairo_create(s);
  paint(cr);
  cairo_destroy(cr);
  sim::Status st = write_png_atomic(s, png_path);
  cairo_surface_destroy(s);
  if (!st) return st;
  if (!svg_path.empty()) return write_svg_atomic(svg_path, w, h, paint);
  return sim::Status::Ok();
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size, bool center = false,
          bool bold = false) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, center ? x - e.width / 2 - e.x_bearing : x, y);
  cairo_show_text(cr, s.c_str());
  cairo_new_path(cr);
}

/// Text extents as `text` draws them (cairo's toy font API on a scratch surface).
TextExtent cairo_measure(const std::string& s, double size, bool bold) {
  static cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 1, 1);
  cairo_t* cr = cairo_create(surf);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_destroy(cr);
  return {e.width, e.height, e.x_bearing, e.y_bearing};
}

/// Draws a placed label (with a thin leader line to its anchor when it sits far away).
void draw_label(cairo_t* cr, const PlacedLabel& l, double r, double g, double b) {
  if (l.leader) {
    const double qx = std::clamp(l.anchor.x, l.box.x0, l.box.x1),
                 qy = std::clamp(l.anchor.y, l.box.y0, l.box.y1);
    const double dx = l.anchor.x - qx, dy = l.anchor.y - qy, d = std::hypot(dx, dy);
    if (d > 1e-6) {
      const double stop = std::max(0.0, d - l.anchor_r);
      cairo_set_source_rgba(cr, r, g, b, 0.55);
      cairo_set_line_width(cr, 0.8);
      cairo_move_to(cr, qx, qy);
      cairo_line_to(cr, qx + dx / d * stop, qy + dy / d * stop);
      cairo_stroke(cr);
    }
  }
  cairo_set_source_rgb(cr, r, g, b);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         l.bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, l.size);
  cairo_move_to(cr, l.baseline.x, l.baseline.y);
  cairo_show_text(cr, l.text.c_str());
  cairo_new_path(cr);
}

void background(cairo_t* cr) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
}

/// Stick figure of a posture centred at (cx, cy), `height_px` tall for a body of `height_m`.
void stick_figure(cairo_t* cr, const Skeleton& sk, const PostureModel& pm, const Posture& p,
                  double scale_to_m, double cx, double cy, double height_px, double height_m,
                  double line_w, double r, double g, double b) {
  const std::vector<Segment2> segs =
      stick_figure_segments(sk, pm, p, scale_to_m, {cx, cy}, height_px, height_m);
  if (segs.empty()) return;
  cairo_set_source_rgb(cr, r, g, b);
  cairo_set_line_width(cr, line_w);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (const Segment2& s : segs) {
    cairo_move_to(cr, s.a.x, s.a.y);
    cairo_line_to(cr, s.b.x, s.b.y);
  }
  cairo_stroke(cr);
}

/// Arc colour of a transition first taken at `t` in [0, 1] of the take: blue -> purple -> orange.
void sequence_colour(double t, double rgb[3]) {
  static const double stops[3][3] = {{0.15, 0.35, 0.80}, {0.55, 0.25, 0.60}, {0.95, 0.50, 0.10}};
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 2;
  const int s = std::min(1, static_cast<int>(t));
  const double f = t - s;
  for (int c = 0; c < 3; ++c) rgb[c] = stops[s][c] * (1 - f) + stops[s + 1][c] * f;
}

void arrow_head(cairo_t* cr, double x, double y, double dx, double dy, double size) {
  const double n = std::hypot(dx, dy);
  if (n < 1e-9) return;
  dx /= n;
  dy /= n;
  cairo_move_to(cr, x, y);
  cairo_line_to(cr, x - size * dx + 0.5 * size * dy, y - size * dy - 0.5 * size * dx);
  cairo_line_to(cr, x - size * dx - 0.5 * size * dy, y - size * dy + 0.5 * size * dx);
  cairo_close_path(cr);
  cairo_fill(cr);
}

using P2 = Point2;

const double kPalette[8][3] = {{0.12, 0.47, 0.71}, {0.84, 0.15, 0.16}, {0.17, 0.63, 0.17},
                               {0.58, 0.40, 0.74}, {1.00, 0.50, 0.05}, {0.55, 0.34, 0.29},
                               {0.89, 0.47, 0.76}, {0.50, 0.50, 0.50}};

// [SECTION] Fat Graph (layout, curves: mocap/graph_layout.h)

std::string fat_caption(const BoxingAnalysis& a) {
  char buf[256];
  std::snprintf(
      buf, sizeof buf,
      "Fat Graph: %zu nodes, %zu edges, CI = %d/%d = %.2f.  Nodes at a 2-D PCA of mean postures "
      "(front view), body fatness ~ postures; edge width ~ actions; * = unintentional (1 action)",
      a.nodes.size(), a.edges.size(), a.ci.counted_edges, a.ci.counted_nodes, a.ci.value);
  return buf;
}

void draw_fat_graph(cairo_t* cr, const Motion& m, const BoxingAnalysis& a,
                    const FatGraphLayout& g) {
  background(cr);
  const Skeleton& sk = m.skeleton;
  const PostureModel& pm = a.posture_model;
  const std::vector<P2>& px = g.node_px;
  const std::vector<double> coords = landmark_coordinates(a);
  // Edges in the order fat_graph_layout bent them (heaviest first).
  for (int ei : g.order) {
    const double thick = g.edges[ei].thickness;  // capped at 24 px
    const double* col = kPalette[ei % 8];
    cairo_set_source_rgba(cr, col[0], col[1], col[2], 0.75);
    cairo_set_line_width(cr, thick);
    const std::vector<P2>& curve = g.edges[ei].pts;
    cairo_move_to(cr, curve[0].x, curve[0].y);
    for (const P2& q : curve) cairo_line_to(cr, q.x, q.y);
    cairo_stroke(cr);
    const P2 tip = curve[34], pre = curve[31];
    cairo_set_source_rgb(cr, col[0] * 0.7, col[1] * 0.7, col[2] * 0.7);
    arrow_head(cr, tip.x, tip.y, tip.x - pre.x, tip.y - pre.y, 10 + thick);
    // Landmark patterns: the members' highest-energy postures, placed along the curve by their
    // coordinate on the take's one global 1-D PCA (left = -1, right = +1).
    for (const EdgeLandmark& l : edge_landmarks(a, coords, ei)) {
      const P2 at = curve[kLandmarkPoints[l.slot]];
      cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
      cairo_new_sub_path(cr);
      cairo_arc(cr, at.x, at.y, kLandmarkRadius, 0, 2 * kPi);
      cairo_fill(cr);
      stick_figure(cr, sk, pm, a.postures[a.actions[l.action].peak_frame], m.unit_to_metre, at.x,
                   at.y, 26, a.options.span_m, 1.4, col[0] * 0.6, col[1] * 0.6, col[2] * 0.6);
    }
  }
  // Nodes on top.
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    const double s = g.node_size[i];
    cairo_set_source_rgba(cr, a.nodes[i].intentional ? 0.93 : 0.97, 0.95,
                          a.nodes[i].intentional ? 1.0 : 0.97, 0.95);
    cairo_new_sub_path(cr);
    cairo_arc(cr, px[i].x, px[i].y, fat_node_radius(g, i), 0, 2 * kPi);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.4);
    cairo_set_line_width(cr, 1.2);
    if (!a.nodes[i].intentional) {
      const double dash[] = {4, 3};
      cairo_set_dash(cr, dash, 2, 0);
    }
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    stick_figure(cr, sk, pm, a.nodes[i].mean, m.unit_to_metre, px[i].x, px[i].y, s,
                 a.options.span_m, g.node_fatness[i], 0.1, 0.1, 0.15);
  }
  // Labels last, where the placement pass put them.
  for (const PlacedLabel& l : g.labels) {
    if (l.kind == LabelKind::kEdge) {
      const double* col = kPalette[l.id % 8];
      draw_label(cr, l, col[0] * 0.6, col[1] * 0.6, col[2] * 0.6);
    } else {
      draw_label(cr, l, 0, 0, 0);
    }
  }
}

// [SECTION] Action-based graph

std::string action_caption(const BoxingAnalysis& a) {
  const int n = static_cast<int>(a.groups.size());
  char buf[256];
  if (a.strategy.asi_infinite)
    std::snprintf(buf, sizeof buf,
                  "Action-based graph: %d groups; disc ~ actions, arc width ~ T_ij, colour = first "
                  "taken; ASI = inf (all out-degrees equal)",
                  n);
  else
    std::snprintf(buf, sizeof buf,
                  "Action-based graph: %d groups; disc ~ actions, arc width ~ T_ij, colour = first "
                  "taken; ASI = 1/%.3f = %.3f",
                  n, a.strategy.out_degree_std, a.strategy.asi);
  return buf;
}

void draw_action_graph(cairo_t* cr, const BoxingAnalysis& a, const ActionGraphLayout& g) {
  background(cr);
  const int n = static_cast<int>(a.groups.size());
  const std::vector<P2>& px = g.node_px;
  auto rad = [&](int i) { return g.radius[i]; };
  for (const ActionGraphLayout::Arc& arc : g.arcs) {
    const int j = arc.to;
    const std::vector<P2>& c = arc.pts;
    const double w = 1 + 30 * arc.p;
    double rgb[3];
    sequence_colour(arc.sequence, rgb);
    cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], 0.7);
    cairo_set_line_width(cr, w);
    cairo_move_to(cr, c[0].x, c[0].y);
    for (const P2& q : c) cairo_line_to(cr, q.x, q.y);
    cairo_stroke(cr);
    // Arrow head just outside the target circle.
    int k = 40;
    while (k > 20 && std::hypot(c[k].x - px[j].x, c[k].y - px[j].y) < rad(j) + 2) --k;
    cairo_set_source_rgb(cr, rgb[0] * 0.7, rgb[1] * 0.7, rgb[2] * 0.7);
    arrow_head(cr, c[k].x, c[k].y, c[k].x - c[k - 2].x, c[k].y - c[k - 2].y, 9 + w * 0.6);
  }
  // Colour key of the arcs: when in the take each transition is first taken.
  if (!g.arcs.empty()) {
    const double kx = 20, ky = kActionGraphH - 34, kw = 160, kh = 10;
    for (int q = 0; q < 64; ++q) {
      double rgb[3];
      sequence_colour(q / 63.0, rgb);
      cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
      cairo_rectangle(cr, kx + kw * q / 64.0, ky, kw / 64.0 + 0.5, kh);
      cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 10);
    cairo_move_to(cr, kx, ky + kh + 12);
    cairo_show_text(cr, "arc colour: first taken at the take's start ... end");
  }
  for (int i = 0; i < n; ++i) {
    const double* col = kPalette[i % 8];
    cairo_set_source_rgb(cr, col[0], col[1], col[2]);
    cairo_new_sub_path(cr);
    cairo_arc(cr, px[i].x, px[i].y, rad(i), 0, 2 * kPi);
    cairo_fill(cr);
  }
  for (const PlacedLabel& l : g.labels) {
    if (l.kind == LabelKind::kEdge)
      draw_label(cr, l, 0.15, 0.2, 0.45);
    else
      draw_label(cr, l, 0, 0, 0);
  }
}

// [SECTION] Signals

void draw_signals(cairo_t* cr, int W, int H, const Motion& m, const BoxingAnalysis& a,
                  const std::string& title) {
  background(cr);
  const Skeleton& sk = m.skeleton;
  const int n = a.frames;
  const double x0 = 70, x1 = W - 20;
  auto X = [&](double f) { return x0 + (x1 - x0) * f / std::max(1, n - 1); };
  // Panel 1: log10 energy.
  const double e_top = 70, e_bot = H * 0.55;
  double emax = 1;
  for (double e : a.energy) emax = std::max(emax, e);
  const double lmin = 0, lmax = std::log10(emax) + 0.2;
  auto YE = [&](double e) {
    return e_bot - (e_bot - e_top) * (std::log10(std::max(1.0, e)) - lmin) / (lmax - lmin);
  };
  // Actions as shaded bands.
  for (size_t k = 0; k < a.actions.size(); ++k) {
    const Action& ac = a.actions[k];
    const double* col = kPalette[ac.kind == 1 ? 7 : (ac.kind == 2 ? 0 : 1)];
    cairo_set_source_rgba(cr, col[0], col[1], col[2], 0.15);
    cairo_rectangle(cr, X(ac.start), e_top, X(ac.end) - X(ac.start), H - 40 - e_top);
    cairo_fill(cr);
  }
  for (const ActivitySegment& s : a.activities) {
    cairo_set_source_rgba(cr, 1.0, 0.5, 0.0, 0.35);
    cairo_rectangle(cr, X(s.start), e_top, std::max(1.0, X(s.end) - X(s.start)), e_bot - e_top);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_set_line_width(cr, 1);
  for (int f = 0; f < n; ++f) {
    if (f == 0)
      cairo_move_to(cr, X(f), YE(a.energy[f]));
    else
      cairo_line_to(cr, X(f), YE(a.energy[f]));
  }
  cairo_stroke(cr);
  cairo_set_source_rgb(cr, 0.8, 0, 0);
  const double dash[] = {6, 4};
  cairo_set_dash(cr, dash, 2, 0);
  cairo_move_to(cr, x0, YE(a.activity_threshold));
  cairo_line_to(cr, x1, YE(a.activity_threshold));
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0);
  cairo_set_source_rgb(cr, 0, 0, 0);
  for (int d = 0; d <= static_cast<int>(lmax); ++d) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "1e%d", d);
    text(cr, 10, YE(std::pow(10.0, d)) + 4, buf, 10);
  }
  text(cr, x0, e_top - 6,
       "E(t) = sum_j |a_j|^2  (m^2/s^4, log scale); red dashed = activity threshold; orange = "
       "activity segments",
       11);
  // Effective joint labels on activity peaks.
  for (const ActivitySegment& s : a.activities) {
    cairo_set_source_rgb(cr, 0.5, 0.25, 0);
    const std::string& nm = sk.joints[s.effective_joint].name;
    text(cr, X(s.peak_frame) - 10, e_top + 12 + 11.0 * ((&s - a.activities.data()) % 3), nm, 9);
  }
  // Panel 2: foot heights.
  const double f_top = e_bot + 40, f_bot = H - 40;
  double hmax = 0.05;
  for (int f = 0; f < n; ++f) hmax = std::max({hmax, a.left_height[f], a.right_height[f]});
  hmax = std::min(hmax, 3 * a.options.foot_height + 0.3);
  auto YF = [&](double h) { return f_bot - (f_bot - f_top) * std::clamp(h, 0.0, hmax) / hmax; };
  for (const FrameRange& r : a.double_support_states) {
    cairo_set_source_rgba(cr, 0.2, 0.6, 0.2, 0.35);
    cairo_rectangle(cr, X(r.start), f_bot + 4, std::max(1.0, X(r.end) - X(r.start)), 8);
    cairo_fill(cr);
  }
  for (int side = 0; side < 2; ++side) {
    const auto& hv = side ? a.right_height : a.left_height;
    cairo_set_source_rgb(cr, side ? 0.8 : 0.1, 0.2, side ? 0.2 : 0.8);
    for (int f = 0; f < n; ++f) {
      if (f == 0)
        cairo_move_to(cr, X(f), YF(hv[f]));
      else
        cairo_line_to(cr, X(f), YF(hv[f]));
    }
    cairo_stroke(cr);
  }
  cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
  cairo_set_dash(cr, dash, 2, 0);
  cairo_move_to(cr, x0, YF(a.options.foot_height));
  cairo_line_to(cr, x1, YF(a.options.foot_height));
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0);
  cairo_set_source_rgb(cr, 0, 0, 0);
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "foot height above floor (m, 0..%.2f): blue left, red right; dashed = contact "
                "height; green = double-support states",
                hmax);
  text(cr, x0, f_top - 6, buf, 11);
  // Frame axis.
  const int step = n > 2000 ? 250 : (n > 600 ? 100 : 30);
  for (int f = 0; f < n; f += step) {
    std::snprintf(buf, sizeof buf, "%d", f);
    text(cr, X(f), H - 12, buf, 10, true);
  }
  text(cr, x1 - 40, H - 12, "frame", 10);
  text(cr, 16, 28, title, 16, false, true);
  std::snprintf(
      buf, sizeof buf,
      "%zu actions (bands: grey case 1, blue case 2, red case 3), %zu activity segments, %.0f fps",
      a.actions.size(), a.activities.size(), a.fps);
  text(cr, 16, 48, buf, 11);
}

/// The caption lines of a graph figure: its title, then what the graph shows.
std::vector<PlacedLabel> graph_captions(const std::string& title, const std::string& caption) {
  return {caption_label(title, 16, true, 16, 28, cairo_measure),
          caption_label(caption, 11, false, 16, 48, cairo_measure)};
}

}  // namespace

// [SECTION] Entry point

FatGraphLayout fat_graph_figure_layout(const Motion& m, const BoxingAnalysis& a,
                                       const std::vector<Point2>& layout, const std::string& title,
                                       int* unplaced) {
  FatGraphLayout g = fat_graph_layout(a, layout, kFatGraphW, kFatGraphH);
  const int bad = fat_graph_labels(m.skeleton, a, graph_captions(title, fat_caption(a)), kFatGraphW,
                                   kFatGraphH, cairo_measure, &g);
  if (unplaced) *unplaced = bad;
  return g;
}

ActionGraphLayout action_graph_figure_layout(const Motion& m, const BoxingAnalysis& a,
                                             const std::string& title, int* unplaced) {
  ActionGraphLayout g = action_graph_layout(a, kActionGraphW, kActionGraphH);
  const int bad = action_graph_labels(m.skeleton, a, graph_captions(title, action_caption(a)),
                                      kActionGraphW, kActionGraphH, cairo_measure, &g);
  if (unplaced) *unplaced = bad;
  return g;
}

std::string figure_title(const Motion& m) {
  std::string name = m.source;
  if (auto s = name.find_last_of('/'); s != std::string::npos) name = name.substr(s + 1);
  if (name == "<synthetic>") name = "SYNTHETIC take (generated, not real data)";
  return name;
}

sim::Status write_boxing_figures(const std::vector<const Motion*>& motions,
                                 const std::vector<const BoxingAnalysis*>& analyses,
                                 const std::vector<std::string>& stems,
                                 std::vector<FigurePaths>* out) {
  out->assign(stems.size(), FigurePaths());
  // Takes with the same skeleton share one PCA layout.
  const std::vector<std::vector<P2>> layouts = fat_node_layouts(motions, analyses);
  for (size_t i = 0; i < motions.size(); ++i) {
    FigurePaths& f = (*out)[i];
    const Motion& m = *motions[i];
    const BoxingAnalysis& a = *analyses[i];
    const std::string name = figure_title(m);
    f.fat_graph_png = stems[i] + "_fat_graph.png";
    f.fat_graph_svg = stems[i] + "_fat_graph.svg";
    f.action_graph_png = stems[i] + "_action_graph.png";
    f.action_graph_svg = stems[i] + "_action_graph.svg";
    f.signals_png = stems[i] + "_signals.png";
    const FatGraphLayout fg = fat_graph_figure_layout(m, a, layouts[i], name);
    if (sim::Status s = render(f.fat_graph_png, f.fat_graph_svg, kFatGraphW, kFatGraphH,
                               [&](cairo_t* cr) { draw_fat_graph(cr, m, a, fg); });
        !s)
      return s;
    const ActionGraphLayout ag = action_graph_figure_layout(m, a, name);
    if (sim::Status s = render(f.action_graph_png, f.action_graph_svg, kActionGraphW, kActionGraphH,
                               [&](cairo_t* cr) { draw_action_graph(cr, a, ag); });
        !s)
      return s;
    if (sim::Status s = render(f.signals_png, "", 1600, 560,
                               [&](cairo_t* cr) { draw_signals(cr, 1600, 560, m, a, name); });
        !s)
      return s;
  }
  return sim::Status::Ok();
}

}  // namespace mocap
