// main.cpp - crowdctl-boxing-viewer: the interactive boxing skill-graph viewer (issue #5).
// A thin SDL2 + OpenGL 3.3 + Dear ImGui shell over mocap/ (viewer.h holds the model):
// the Fat Graph (nodes at the figures' 2-D PCA layout, edges as curves of width ~ members)
// and the action graph; click or list-select a node -> its edges highlight and its counts
// show; select an edge -> its member actions play one after another on a 3-D skeleton (FK of
// the BVH frames) with play/pause/speed and the frame numbers. Headless mode for tests.
//
// [SECTION] Window, GL, ImGui
// [SECTION] Drawing helpers
// [SECTION] Fat Graph / action graph canvases
// [SECTION] Skeleton canvas
// [SECTION] Panels
// [SECTION] main
#include <GL/glcorearb.h>
#include <SDL.h>
#include <backends/imgui_impl_opengl3.h>
#include <backends/imgui_impl_sdl.h>
#include <imgui.h>
#include <stb_image_write.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "cli_numbers.h"
#include "gl_window.h"
#include "sim/file_io.h"
#include "viewer.h"

namespace bv = boxing_viewer;

namespace {

// [SECTION] Window, GL, ImGui

struct Options {
  std::vector<std::string> files;
  bool headless = false;
  int frames = 0;
  std::string screenshot, report;
  int take = 0, node = -1, edge = -1;
  double speed = 1.0;
  double zoom = 1.0;  ///< x the fit [0.25, 8]
  bool paused = false;
  std::string tab = "fat";
  int width = 1280, height = 720;
};

SDL_Window* g_window = nullptr;
SDL_GLContext g_gl = nullptr;

bool try_window(const Options& o, std::string* err) {
  if (!cli::open_gl_window("crowdctl boxing viewer", o.width, o.height, !o.headless, -1, &g_window,
                           &g_gl, err))
    return false;
  SDL_GL_SetSwapInterval(o.headless ? 0 : 1);
  return true;
}

/// Headless: SDL's offscreen driver (EGL, no X server) first, then SDL's default (Xvfb).
bool create_window(const Options& o) {
  std::string err;
  if (o.headless && !std::getenv("SDL_VIDEODRIVER")) {
    setenv("SDL_VIDEODRIVER", "offscreen", 1);
    if (try_window(o, &err)) return true;
    unsetenv("SDL_VIDEODRIVER");
  }
  if (try_window(o, &err)) return true;
  std::fprintf(stderr,
               "crowdctl-boxing-viewer: cannot open an OpenGL 3.3 window: %s\n"
               "  (no display? use --headless, or run under `xvfb-run -a -s \"-screen 0 "
               "1280x720x24\"`)\n",
               err.c_str());
  return false;
}

bool write_screenshot(const std::string& path, int w, int h) {
  std::vector<unsigned char> px(static_cast<size_t>(w) * h * 3), flip(px.size());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, px.data());
  const size_t row = static_cast<size_t>(w) * 3;
  for (int y = 0; y < h; ++y)
    std::copy(px.begin() + static_cast<long>(y * row),
              px.begin() + static_cast<long>((y + 1) * row),
              flip.begin() + static_cast<long>((h - 1 - y) * row));
  sim::AtomicFile out;  // complete or absent, never a cut PNG
  return out.open(path) &&
         stbi_write_png(out.temp_path().c_str(), w, h, 3, flip.data(), static_cast<int>(row)) !=
             0 &&
         out.commit();
}

// [SECTION] Drawing helpers

const float kPalette[8][3] = {{0.12f, 0.47f, 0.71f}, {0.84f, 0.15f, 0.16f}, {0.17f, 0.63f, 0.17f},
                              {0.58f, 0.40f, 0.74f}, {1.00f, 0.50f, 0.05f}, {0.55f, 0.34f, 0.29f},
                              {0.89f, 0.47f, 0.76f}, {0.50f, 0.50f, 0.50f}};
ImU32 pal(int i, float alpha, float shade = 1.0f) {
  const float* c = kPalette[((i % 8) + 8) % 8];
  return ImGui::ColorConvertFloat4ToU32(ImVec4(c[0] * shade, c[1] * shade, c[2] * shade, alpha));
}

/// Figure space -> canvas pixels (uniform scale, centred).
struct Xform {
  ImVec2 origin;
  float k = 1;
  ImVec2 operator()(bv::P2 p) const {
    return ImVec2(origin.x + k * static_cast<float>(p.x), origin.y + k * static_cast<float>(p.y));
  }
  bv::P2 inverse(ImVec2 q) const { return {(q.x - origin.x) / k, (q.y - origin.y) / k}; }
};
Xform fit(ImVec2 pos, ImVec2 size, double fw, double fh) {
  Xform x;
  x.k = std::min(size.x / static_cast<float>(fw), size.y / static_cast<float>(fh));
  x.origin = ImVec2(pos.x + 0.5f * (size.x - x.k * static_cast<float>(fw)),
                    pos.y + 0.5f * (size.y - x.k * static_cast<float>(fh)));
  return x;
}

/// Applies a canvas' zoom/pan to its fit transform and handles the mouse on the canvas (the
/// last item, an InvisibleButton taking all three buttons): the wheel zooms about the cursor,
/// a right or middle drag pans, a double click fits again.
void apply_view(bv::GraphView& view, ImVec2 pos, ImVec2 size, Xform* X) {
  const ImGuiIO& io = ImGui::GetIO();
  const double cx = pos.x + 0.5 * size.x, cy = pos.y + 0.5 * size.y;
  if (ImGui::IsItemHovered()) {
    if (io.MouseWheel != 0)
      view.zoom_about(io.MousePos.x, io.MousePos.y, cx, cy, std::pow(1.2, io.MouseWheel));
    if (ImGui::IsMouseDoubleClicked(ImGuiMouseButton_Left)) view.reset();
  }
  // From the second frame of the press on: the press frame's delta is the jump to where the
  // button went down, not a drag.
  for (ImGuiMouseButton btn : {ImGuiMouseButton_Right, ImGuiMouseButton_Middle})
    if (ImGui::IsItemActive() && io.MouseDown[btn] && io.MouseDownDuration[btn] > 0) {
      view.pan(io.MouseDelta.x, io.MouseDelta.y);
      break;
    }
  const bv::P2 o = view.apply(X->origin.x, X->origin.y, cx, cy);
  X->origin = ImVec2(static_cast<float>(o.x), static_cast<float>(o.y));
  X->k *= static_cast<float>(view.zoom);
}

constexpr ImGuiButtonFlags kCanvasButtons = ImGuiButtonFlags_MouseButtonLeft |
                                            ImGuiButtonFlags_MouseButtonRight |
                                            ImGuiButtonFlags_MouseButtonMiddle;

/// Claims the rest of the window (at least 50 x 50 px) as a canvas: an invisible button `id`
/// taking `buttons`; *pos is its top-left corner on the screen, *size its size.
void canvas_area(const char* id, ImGuiButtonFlags buttons, ImVec2* pos, ImVec2* size) {
  *pos = ImGui::GetCursorScreenPos();
  *size = ImGui::GetContentRegionAvail();
  size->x = std::max(size->x, 50.f);
  size->y = std::max(size->y, 50.f);
  ImGui::InvisibleButton(id, *size, buttons);
}

/// Draws a label inside the canvas [lo, hi]. `at` is where its top-left corner goes; one that
/// would run off the right side goes to the left of `flip_x` instead (edge labels, beside
/// their curve), and anything still outside is shifted in, so no label is cut off.
void label(ImDrawList* dl, ImVec2 lo, ImVec2 hi, ImVec2 at, float flip_x, ImU32 col,
           const char* text, bv::Viewer::LabelStats& st) {
  const ImVec2 ts = ImGui::CalcTextSize(text);
  // Zoomed in, what lies outside the canvas keeps its label outside too (not piled on the edge).
  if (at.x + ts.x < lo.x || at.x > hi.x || at.y + ts.y < lo.y || at.y > hi.y) return;
  const ImVec2 want = at;
  if (at.x + ts.x > hi.x - 2) at.x = flip_x - ts.x;
  at.x = std::max(lo.x + 2, std::min(at.x, hi.x - 2 - ts.x));
  at.y = std::max(lo.y + 2, std::min(at.y, hi.y - 2 - ts.y));
  dl->AddText(at, col, text);
  ++st.drawn;
  st.moved += at.x != want.x || at.y != want.y;
  st.outside += at.x < lo.x || at.y < lo.y || at.x + ts.x > hi.x || at.y + ts.y > hi.y;
}

void arrow(ImDrawList* dl, ImVec2 tip, ImVec2 from, float size, ImU32 col) {
  float dx = tip.x - from.x, dy = tip.y - from.y, n = std::hypot(dx, dy);
  if (n < 1e-4f) return;
  dx /= n, dy /= n;
  dl->AddTriangleFilled(
      tip, ImVec2(tip.x - size * dx + 0.5f * size * dy, tip.y - size * dy - 0.5f * size * dx),
      ImVec2(tip.x - size * dx - 0.5f * size * dy, tip.y - size * dy + 0.5f * size * dx), col);
}

/// A posture as a stick figure (front view of the heading frame), as mocap's figures draw it.
void stick_figure(ImDrawList* dl, const bv::Take& t, const mocap::Posture& p, ImVec2 c,
                  float height_px, float width, ImU32 col) {
  for (const mocap::Segment2& s : mocap::stick_figure_segments(
           t.motion.skeleton, t.analysis.posture_model, p, t.motion.unit_to_metre, {c.x, c.y},
           height_px, t.analysis.options.span_m))
    dl->AddLine(ImVec2(static_cast<float>(s.a.x), static_cast<float>(s.a.y)),
                ImVec2(static_cast<float>(s.b.x), static_cast<float>(s.b.y)), col, width);
}

using mocap::joints_label;

// [SECTION] Fat Graph / action graph canvases

void fat_graph_canvas(bv::Viewer& v) {
  v.labels = {};
  v.landmarks_drawn = 0;
  const bv::Take& t = v.take();
  const mocap::BoxingAnalysis& a = t.analysis;
  const bv::FatGraphGeometry& g = v.fat_geometry();
  ImVec2 pos, size;
  canvas_area("fat_canvas", kCanvasButtons, &pos, &size);
  // Fit the drawing's bounding box (nodes, curves, labels) rather than the whole figure page.
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  auto grow = [&](bv::P2 p, double r) {
    x0 = std::min(x0, p.x - r), y0 = std::min(y0, p.y - r);
    x1 = std::max(x1, p.x + r), y1 = std::max(y1, p.y + r);
  };
  for (size_t i = 0; i < g.node_px.size(); ++i) grow(g.node_px[i], 0.62 * g.node_size[i] + 22);
  for (const auto& c : g.edges)
    for (const bv::P2& p : c.pts) grow(p, c.thickness / 2 + 8);
  if (x0 > x1) x0 = 0, y0 = 0, x1 = bv::kFigW, y1 = bv::kFigH;
  const float top = 26;  // room for the caption
  auto fit_box = [&] {
    Xform f = fit(ImVec2(pos.x + 6, pos.y + top), ImVec2(size.x - 12, size.y - top - 6),
                  x1 - x0 + 20, y1 - y0 + 10);
    f.origin.x -= f.k * static_cast<float>(x0 - 10);
    f.origin.y -= f.k * static_cast<float>(y0 - 5);
    return f;
  };
  // Labels placed by the figures' pass (mocap::fat_graph_labels) in figure space, with the
  // text measured in this window's font at the fit's scale; the fit then grows to take them
  // in, twice, and they are placed a last time at the final scale.
  Xform X = fit_box();
  std::vector<mocap::PlacedLabel> placed;
  for (int pass = 0; pass < 3; ++pass) {
    const double k = std::max(1e-3f, X.k);
    const mocap::TextMeasure measure = [k](const std::string& text, double, bool) {
      const ImVec2 ts = ImGui::CalcTextSize(text.c_str());
      mocap::TextExtent e;
      e.w = ts.x / k;
      e.h = ts.y / k;
      e.by = -e.h;  // drawn from its baseline upwards
      return e;
    };
    mocap::FatGraphLayout gl = g;
    gl.labels.clear();
    mocap::fat_graph_labels(t.motion.skeleton, a, {}, bv::kFigW, bv::kFigH, measure, &gl);
    placed = std::move(gl.labels);
    if (pass == 2) break;  // placed at the final scale
    for (const auto& l : placed) {
      grow({l.box.x0, l.box.y0}, 0);
      grow({l.box.x1, l.box.y1}, 0);
    }
    X = fit_box();
  }
  apply_view(v.fat_view, pos, size, &X);
  v.canvas[0] = pos.x, v.canvas[1] = pos.y, v.canvas[2] = size.x, v.canvas[3] = size.y;
  v.drawn_nodes.clear();
  for (const bv::P2& p : g.node_px) {
    const ImVec2 q = X(p);
    v.drawn_nodes.push_back({q.x, q.y});
  }
  if (ImGui::IsItemClicked(ImGuiMouseButton_Left)) {
    const bv::P2 q = X.inverse(ImGui::GetIO().MousePos);
    const int n = bv::hit_node(g, q);
    if (n >= 0) {
      v.select_node(n == v.selected_node() ? -1 : n);
    } else {
      const int e = bv::hit_edge(g, q);
      if (e >= 0)
        v.select_edge(e);
      else
        v.select_node(-1);
    }
  }
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 hi(pos.x + size.x, pos.y + size.y);  // the canvas' far corner
  dl->PushClipRect(pos, hi, true);
  dl->AddRectFilled(pos, hi, IM_COL32(255, 255, 255, 255));
  const int sel_n = v.selected_node(), sel_e = v.selected_edge();
  std::vector<int> hl = sel_n >= 0 ? bv::node_edges(a, sel_n) : std::vector<int>();
  if (sel_e >= 0 && std::find(hl.begin(), hl.end(), sel_e) == hl.end()) hl.push_back(sel_e);
  v.highlighted_edges = hl;
  const bool any_sel = sel_n >= 0 || sel_e >= 0;
  auto draw_edge = [&](int e, bool strong) {
    const bv::EdgeCurve& c = g.edges[e];
    std::vector<ImVec2> pts;
    for (const bv::P2& p : c.pts) pts.push_back(X(p));
    const float th = std::max(1.0f, X.k * static_cast<float>(c.thickness));
    const ImU32 col = !any_sel ? pal(e, 0.75f)
                      : strong ? pal(e, 0.95f)
                               : IM_COL32(170, 170, 170, 70);
    if (e == sel_e)
      dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), IM_COL32(240, 150, 0, 255), 0,
                      th + 6);
    dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), col, 0, th);
    arrow(dl, pts[34], pts[31], X.k * (10 + static_cast<float>(c.thickness)),
          !any_sel || strong ? pal(e, 1.0f, 0.7f) : IM_COL32(150, 150, 150, 90));
    // Landmark postures along the curve, as the figures draw them (mocap::edge_landmarks).
    for (const mocap::EdgeLandmark& l : mocap::edge_landmarks(a, v.landmark_coords(), e)) {
      const ImVec2 at = pts[mocap::kLandmarkPoints[l.slot]];
      dl->AddCircleFilled(at, X.k * static_cast<float>(mocap::kLandmarkRadius),
                          IM_COL32(255, 255, 255, !any_sel || strong ? 220 : 120), 20);
      stick_figure(dl, t, a.postures[a.actions[l.action].peak_frame], at, X.k * 26.f,
                   std::max(1.0f, X.k * 1.4f),
                   !any_sel || strong ? pal(e, 1.0f, 0.6f) : IM_COL32(150, 150, 150, 120));
      ++v.landmarks_drawn;
    }
  };
  for (size_t e = 0; e < g.edges.size(); ++e)
    if (std::find(hl.begin(), hl.end(), static_cast<int>(e)) == hl.end())
      draw_edge(static_cast<int>(e), false);
  for (int e : hl) draw_edge(e, true);
  for (size_t i = 0; i < g.node_px.size(); ++i) {
    const ImVec2 c = X(g.node_px[i]);
    const float r = X.k * 0.62f * static_cast<float>(g.node_size[i]);
    const bool on = static_cast<int>(i) == sel_n;
    const bool touched = sel_e >= 0 && (a.edges[sel_e].from == static_cast<int>(i) ||
                                        a.edges[sel_e].to == static_cast<int>(i));
    dl->AddCircleFilled(
        c, r, a.nodes[i].intentional ? IM_COL32(237, 242, 255, 245) : IM_COL32(247, 242, 247, 245),
        40);
    dl->AddCircle(c, r,
                  on        ? IM_COL32(230, 150, 0, 255)
                  : touched ? IM_COL32(40, 40, 40, 255)
                            : IM_COL32(77, 77, 102, 255),
                  40,
                  on        ? 4.f
                  : touched ? 2.5f
                            : 1.2f);
    stick_figure(dl, t, a.nodes[i].mean, c, X.k * static_cast<float>(g.node_size[i]),
                 std::max(1.0f, X.k * static_cast<float>(g.node_fatness[i])),
                 IM_COL32(25, 25, 38, 255));
  }
  // Labels last, where the placement pass put them (a leader line to what a far one labels).
  std::vector<std::pair<ImVec2, ImVec2>> boxes;
  for (const mocap::PlacedLabel& l : placed) {
    const bool edge = l.kind == mocap::LabelKind::kEdge;
    const bool strong = !edge || !any_sel || std::find(hl.begin(), hl.end(), l.id) != hl.end();
    const ImU32 col = !edge    ? IM_COL32(0, 0, 0, 255)
                      : strong ? pal(l.id, 1.0f, 0.6f)
                               : IM_COL32(150, 150, 150, 120);
    const ImVec2 b0 = X({l.box.x0 + mocap::kLabelPad, l.box.y0 + mocap::kLabelPad});
    if (l.leader) {
      const double qx = std::clamp(l.anchor.x, l.box.x0, l.box.x1);
      const double qy = std::clamp(l.anchor.y, l.box.y0, l.box.y1);
      const double dx = l.anchor.x - qx, dy = l.anchor.y - qy, d = std::hypot(dx, dy);
      if (d > 1e-6) {
        const double stop = std::max(0.0, d - l.anchor_r);
        dl->AddLine(X({qx, qy}), X({qx + dx / d * stop, qy + dy / d * stop}),
                    (col & 0x00FFFFFFu) | 0x8C000000u, 1.0f);
      }
    }
    const ImVec2 ts = ImGui::CalcTextSize(l.text.c_str());
    label(dl, pos, hi, b0, b0.x, col, l.text.c_str(), v.labels);
    boxes.push_back({b0, ImVec2(b0.x + ts.x, b0.y + ts.y)});
  }
  // Overlaps as drawn (px): label with label, label with a node's disc.
  for (size_t p = 0; p < boxes.size(); ++p) {
    const auto& [a0, a1] = boxes[p];
    for (size_t q = p + 1; q < boxes.size(); ++q) {
      const auto& [c0, c1] = boxes[q];
      if (a0.x < c1.x && c0.x < a1.x && a0.y < c1.y && c0.y < a1.y) ++v.labels.overlaps;
    }
    for (size_t i = 0; i < g.node_px.size(); ++i) {
      const ImVec2 c = X(g.node_px[i]);
      const float r = X.k * 0.62f * static_cast<float>(g.node_size[i]);
      const float nx = std::clamp(c.x, a0.x, a1.x), ny = std::clamp(c.y, a0.y, a1.y);
      if (std::hypot(nx - c.x, ny - c.y) < r) ++v.labels.overlaps;
    }
  }
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "Fat Graph: %zu nodes, %zu edges, CI = %d/%d = %.2f  (click a node or an edge; * = "
                "unintentional)",
                a.nodes.size(), a.edges.size(), a.ci.counted_edges, a.ci.counted_nodes, a.ci.value);
  dl->AddText(ImVec2(pos.x + 8, pos.y + 6), IM_COL32(0, 0, 0, 255), buf);
  dl->PopClipRect();
}

void action_graph_canvas(bv::Viewer& v) {
  v.labels = {};
  const bv::Take& t = v.take();
  const mocap::BoxingAnalysis& a = t.analysis;
  const bv::ActionGraphGeometry& g = v.action_geometry();
  ImVec2 pos, size;
  canvas_area("act_canvas", kCanvasButtons, &pos, &size);
  Xform X = fit(pos, size, bv::kActW, bv::kActH);
  apply_view(v.action_view, pos, size, &X);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 hi(pos.x + size.x, pos.y + size.y);  // the canvas' far corner
  dl->PushClipRect(pos, hi, true);
  dl->AddRectFilled(pos, hi, IM_COL32(255, 255, 255, 255));
  // The group of the action playing now, if any.
  const int act = v.current_action();
  const int cur_group = act >= 0 ? a.actions[act].group : -1;
  for (const auto& arc : g.arcs) {
    std::vector<ImVec2> pts;
    for (const bv::P2& p : arc.pts) pts.push_back(X(p));
    const float w = X.k * static_cast<float>(1 + 30 * arc.p);
    dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), IM_COL32(51, 77, 153, 150), 0, w);
    int k = 40;
    while (k > 20 && std::hypot(arc.pts[k].x - g.node_px[arc.to].x,
                                arc.pts[k].y - g.node_px[arc.to].y) < g.radius[arc.to] + 2)
      --k;
    arrow(dl, pts[k], pts[k - 2], X.k * static_cast<float>(9 + (1 + 30 * arc.p) * 0.6),
          IM_COL32(38, 51, 115, 255));
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", arc.p);
    label(dl, pos, hi, ImVec2(pts[20].x + 4, pts[20].y - 14), pts[20].x - 4, IM_COL32(0, 0, 0, 255),
          buf, v.labels);
  }
  for (size_t i = 0; i < g.node_px.size(); ++i) {
    const ImVec2 c = X(g.node_px[i]);
    const float r = X.k * static_cast<float>(g.radius[i]);
    dl->AddCircleFilled(c, r, pal(static_cast<int>(i), 1.0f), 40);
    if (static_cast<int>(i) == cur_group)
      dl->AddCircle(c, r + 3, IM_COL32(230, 150, 0, 255), 40, 4.f);
    char buf[200];
    std::snprintf(buf, sizeof buf, "G%zu x%zu", i, a.groups[i].actions.size());
    ImVec2 ts = ImGui::CalcTextSize(buf);
    label(dl, pos, hi, ImVec2(c.x - ts.x / 2, c.y - ts.y / 2), c.x - ts.x / 2,
          IM_COL32(0, 0, 0, 255), buf, v.labels);
    std::snprintf(buf, sizeof buf, "%s out %d H %.2f b",
                  joints_label(t.motion.skeleton, a.groups[i].effective_joints).c_str(),
                  a.strategy.out_degree[i], a.strategy.entropy[i]);
    ts = ImGui::CalcTextSize(buf);
    label(dl, pos, hi, ImVec2(c.x - ts.x / 2, c.y + r + 2), c.x - ts.x / 2,
          IM_COL32(40, 40, 40, 255), buf, v.labels);
  }
  char buf[200];
  if (a.strategy.asi_infinite)
    std::snprintf(buf, sizeof buf,
                  "Action graph: %zu groups; width ~ T_ij; ASI = inf (equal out-degrees)",
                  a.groups.size());
  else
    std::snprintf(buf, sizeof buf, "Action graph: %zu groups; width ~ T_ij; ASI = %.3f",
                  a.groups.size(), a.strategy.asi);
  dl->AddText(ImVec2(pos.x + 8, pos.y + 6), IM_COL32(0, 0, 0, 255), buf);
  dl->PopClipRect();
}

// [SECTION] Skeleton canvas

struct SkeletonView {
  float yaw = 0.6f, pitch = 0.25f;  ///< rad
};

void skeleton_canvas(bv::Viewer& v, SkeletonView& sv) {
  const bv::Take& t = v.take();
  const mocap::BoxingAnalysis& a = t.analysis;
  ImVec2 pos, size;
  canvas_area("skel_canvas", 0, &pos, &size);
  if (ImGui::IsItemActive() && ImGui::IsMouseDragging(ImGuiMouseButton_Left)) {
    sv.yaw += ImGui::GetIO().MouseDelta.x * 0.01f;
    sv.pitch = std::clamp(sv.pitch + ImGui::GetIO().MouseDelta.y * 0.01f, -1.2f, 1.2f);
  }
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->PushClipRect(pos, ImVec2(pos.x + size.x, pos.y + size.y), true);
  dl->AddRectFilled(pos, ImVec2(pos.x + size.x, pos.y + size.y), IM_COL32(30, 32, 38, 255));
  const int act = v.current_action();
  const int f = act >= 0 ? v.playback().frame : 0;
  const mocap::Positions& P = t.positions;
  if (P.num_frames == 0) {
    dl->PopClipRect();
    return;
  }
  // Centre: the pelvis at the member's first frame (the action's own displacement shows).
  const int f0 = act >= 0 ? a.actions[act].start : f;
  const Eigen::Vector3d c0 = P.at(f0, a.roles.pelvis);
  double floor_y = 1e18;
  for (int j = 0; j < P.num_joints; ++j) floor_y = std::min(floor_y, P.at(f0, j).y());
  const double span = std::max(0.5, a.options.span_m);
  const float k = std::min(size.x, size.y) / static_cast<float>(1.7 * span);
  const ImVec2 mid(pos.x + size.x * 0.5f, pos.y + size.y * 0.82f);
  const float cy = std::cos(sv.yaw), sy = std::sin(sv.yaw), cp = std::cos(sv.pitch),
              sp = std::sin(sv.pitch);
  auto proj = [&](const Eigen::Vector3d& p) {
    const float dx = static_cast<float>(p.x() - c0.x()), dy = static_cast<float>(p.y() - floor_y),
                dz = static_cast<float>(p.z() - c0.z());
    const float x1 = cy * dx - sy * dz, z1 = sy * dx + cy * dz;
    const float y2 = cp * dy - sp * z1;
    return ImVec2(mid.x + k * x1, mid.y - k * y2);
  };
  // Floor grid (0.5 m).
  for (int i = -4; i <= 4; ++i) {
    const double s = 0.5 * i;
    dl->AddLine(proj({c0.x() + s, floor_y, c0.z() - 2}), proj({c0.x() + s, floor_y, c0.z() + 2}),
                IM_COL32(255, 255, 255, 30));
    dl->AddLine(proj({c0.x() - 2, floor_y, c0.z() + s}), proj({c0.x() + 2, floor_y, c0.z() + s}),
                IM_COL32(255, 255, 255, 30));
  }
  const mocap::Skeleton& sk = t.motion.skeleton;
  std::vector<int> eff = act >= 0 ? a.actions[act].effective_joints : std::vector<int>();
  // Effective joints' paths over the whole member action.
  if (act >= 0)
    for (int j : eff) {
      std::vector<ImVec2> path;
      for (int q = a.actions[act].start; q <= a.actions[act].end; ++q)
        path.push_back(proj(P.at(q, j)));
      dl->AddPolyline(path.data(), static_cast<int>(path.size()), IM_COL32(255, 120, 80, 110), 0,
                      1.5f);
    }
  for (int j = 0; j < sk.size(); ++j) {
    const int par = sk.joints[j].parent;
    if (par < 0) continue;
    dl->AddLine(proj(P.at(f, par)), proj(P.at(f, j)), IM_COL32(230, 230, 235, 255), 3.0f);
  }
  for (int j = 0; j < sk.size(); ++j)
    if (!sk.joints[j].end_site)
      dl->AddCircleFilled(proj(P.at(f, j)), 2.5f, IM_COL32(160, 200, 255, 255));
  for (int j : eff) dl->AddCircleFilled(proj(P.at(f, j)), 6.f, IM_COL32(255, 90, 60, 255));
  char buf[240];
  if (act >= 0) {
    const auto& e = a.edges[v.selected_edge()];
    std::snprintf(buf, sizeof buf, "E%d member %d/%zu: action %d, frames %d-%d   frame %d   (%s)",
                  v.selected_edge(), v.playback().member + 1, e.actions.size(), act,
                  a.actions[act].start, a.actions[act].end, f, joints_label(sk, eff).c_str());
    v.shown.push_back({f, act});
  } else {
    std::snprintf(buf, sizeof buf, "select a Fat Edge to play its member actions (frame 0 shown)");
  }
  dl->AddText(ImVec2(pos.x + 8, pos.y + 6), IM_COL32(255, 255, 255, 255), buf);
  dl->AddText(ImVec2(pos.x + 8, pos.y + size.y - 20), IM_COL32(180, 180, 180, 255),
              "drag to turn; red = effective joints and their path over the action");
  dl->PopClipRect();
}

// [SECTION] Panels

void panels(bv::Viewer& v, SkeletonView& sv, const std::string& tab_first) {
  const ImVec2 ds = ImGui::GetIO().DisplaySize;
  const float lw = std::floor(ds.x * 0.58f);
  const ImGuiWindowFlags fixed =
      ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse;
  ImGui::SetNextWindowPos(ImVec2(0, 0));
  ImGui::SetNextWindowSize(ImVec2(lw, ds.y));
  ImGui::Begin("Graphs", nullptr, fixed);
  static bool first = true;
  if (ImGui::BeginTabBar("graphs")) {
    ImGuiTabItemFlags ff = first && tab_first == "fat" ? ImGuiTabItemFlags_SetSelected : 0;
    ImGuiTabItemFlags fa = first && tab_first == "action" ? ImGuiTabItemFlags_SetSelected : 0;
    if (ImGui::BeginTabItem("Fat Graph", nullptr, ff)) {
      fat_graph_canvas(v);
      ImGui::EndTabItem();
    }
    if (ImGui::BeginTabItem("Action graph", nullptr, fa)) {
      action_graph_canvas(v);
      ImGui::EndTabItem();
    }
    ImGui::EndTabBar();
  }
  first = false;
  ImGui::End();

  const float sh = std::floor(ds.y * 0.56f);
  ImGui::SetNextWindowPos(ImVec2(lw, 0));
  ImGui::SetNextWindowSize(ImVec2(ds.x - lw, sh));
  ImGui::Begin("Skeleton (FK of the BVH frames)", nullptr, fixed);
  bv::Playback& pb = v.playback();
  if (ImGui::Button(pb.playing ? "Pause" : "Play")) pb.playing = !pb.playing;
  ImGui::SameLine();
  if (ImGui::Button("<")) v.step_member(-1);
  ImGui::SameLine();
  if (ImGui::Button(">")) v.step_member(+1);
  ImGui::SameLine();
  float sp = static_cast<float>(pb.speed);
  ImGui::SetNextItemWidth(140);
  if (ImGui::SliderFloat("speed", &sp, 0.05f, 4.0f, "x%.2f", ImGuiSliderFlags_Logarithmic))
    pb.speed = sp;
  ImGui::SameLine();
  ImGui::SetNextItemWidth(120);
  ImGui::SliderAngle("yaw", &sv.yaw, -180, 180);
  skeleton_canvas(v, sv);
  ImGui::End();

  ImGui::SetNextWindowPos(ImVec2(lw, sh));
  ImGui::SetNextWindowSize(ImVec2(ds.x - lw, ds.y - sh));
  ImGui::Begin("Selection", nullptr, fixed);
  const bv::Take& t = v.take();
  const mocap::BoxingAnalysis& a = t.analysis;
  if (v.takes().size() > 1) {
    std::string cur = v.take().file.substr(v.take().file.find_last_of('/') + 1);
    if (ImGui::BeginCombo("take", cur.c_str())) {
      for (size_t i = 0; i < v.takes().size(); ++i) {
        std::string nm = v.takes()[i].file.substr(v.takes()[i].file.find_last_of('/') + 1);
        if (ImGui::Selectable(nm.c_str(), static_cast<int>(i) == v.take_index()))
          v.select_take(static_cast<int>(i));
      }
      ImGui::EndCombo();
    }
  }
  ImGui::Text("%d frames @ %.0f fps, %zu actions; nodes %zu, edges %zu, CI %.2f, groups %zu",
              t.motion.num_frames, t.motion.fps(), a.actions.size(), a.nodes.size(), a.edges.size(),
              a.ci.value, a.groups.size());
  const float half = (ImGui::GetContentRegionAvail().x - 8) * 0.5f;
  const float lh = ImGui::GetContentRegionAvail().y;
  ImGui::BeginChild("lists", ImVec2(half, lh), true);
  ImGui::TextDisabled("Fat Nodes");
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    char b[64];
    std::snprintf(b, sizeof b, "N%zu  postures %zu%s", i, a.nodes[i].postures.size(),
                  a.nodes[i].intentional ? "" : " *");
    if (ImGui::Selectable(b, v.selected_node() == static_cast<int>(i)))
      v.select_node(v.selected_node() == static_cast<int>(i) ? -1 : static_cast<int>(i));
  }
  ImGui::TextDisabled("Fat Edges");
  for (size_t e = 0; e < a.edges.size(); ++e) {
    char b[96];
    std::snprintf(b, sizeof b, "E%zu  N%d->N%d  x%zu", e, a.edges[e].from, a.edges[e].to,
                  a.edges[e].actions.size());
    if (ImGui::Selectable(b, v.selected_edge() == static_cast<int>(e)))
      v.select_edge(static_cast<int>(e));
  }
  ImGui::EndChild();
  ImGui::SameLine();
  ImGui::BeginChild("details", ImVec2(0, lh), true);
  auto ids = [](const std::vector<int>& v) {
    std::string s;
    for (int x : v) s += (s.empty() ? "E" : ", E") + std::to_string(x);
    return s.empty() ? std::string("none") : s;
  };
  if (v.selected_node() >= 0) {
    const int n = v.selected_node();
    ImGui::Text("Node N%d%s", n, a.nodes[n].intentional ? "" : " (unintentional)");
    ImGui::Text("members: %zu postures, %d actions", a.nodes[n].postures.size(),
                a.nodes[n].actions);
    const auto out = bv::out_edges(a, n), in = bv::in_edges(a, n);
    ImGui::TextWrapped("out edges (%zu): %s", out.size(), ids(out).c_str());
    ImGui::TextWrapped("in edges (%zu): %s", in.size(), ids(in).c_str());
    ImGui::Separator();
  }
  if (v.selected_edge() >= 0) {
    const mocap::FatEdge& e = a.edges[v.selected_edge()];
    ImGui::Text("Edge E%d: N%d -> N%d, %zu members", v.selected_edge(), e.from, e.to,
                e.actions.size());
    ImGui::TextWrapped("effective joints: %s",
                       joints_label(t.motion.skeleton, e.effective_joints).c_str());
    for (size_t m = 0; m < e.actions.size(); ++m) {
      const mocap::Action& ac = a.actions[e.actions[m]];
      char b[96];
      std::snprintf(b, sizeof b, "%s action %d: frames %d-%d (case %d)",
                    static_cast<int>(m) == pb.member ? ">" : " ", e.actions[m], ac.start, ac.end,
                    ac.kind);
      if (ImGui::Selectable(b, static_cast<int>(m) == pb.member)) {
        pb.member = static_cast<int>(m);
        v.step_member(0);
      }
    }
  }
  if (v.selected_node() < 0 && v.selected_edge() < 0)
    ImGui::TextWrapped(
        "Click a node (its edges highlight, its counts show here) or an edge (its member actions "
        "play on the skeleton). Keys: Space play/pause, Left/Right member, Esc clear. Wheel zooms, "
        "right or middle drag pans, F or "
        "a double click fits the graph.");
  ImGui::EndChild();
  ImGui::End();
}

}  // namespace

// [SECTION] main
int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "crowdctl-boxing-viewer: interactive boxing skill graphs of BVH takes (mocap's analysis with "
      "the defaults of `crowdctl boxing analyze`). Click a Fat Node: its edges highlight and its "
      "counts show; click a Fat Edge: its member actions play on the skeleton. See "
      "docs/boxing.md."};
  app.add_option("files", o.files, "BVH takes (several share one PCA layout per skeleton)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_flag("--headless", o.headless,
               "no visible window (SDL offscreen driver, else Xvfb); fixed 1/60 s step");
  app.add_option("--frames", o.frames,
                 "stop after N frames (0 = until closed; headless default 120)")
      ->check(cli::Integer<int>(0));
  app.add_option("--screenshot", o.screenshot, "write a PNG of the last frame");
  app.add_option("--report", o.report, "write a JSON report of the selection and the frames shown");
  app.add_option("--take", o.take, "take shown first (index into the files)")
      ->check(cli::Integer<int>(0));
  app.add_option("--select-node", o.node, "select Fat Node I at start")
      ->check(cli::Integer<int>(-1));
  app.add_option("--select-edge", o.edge, "select Fat Edge J at start (its members play)")
      ->check(cli::Integer<int>(-1));
  app.add_option("--speed", o.speed, "playback speed (x the take's frame rate)")
      ->check(cli::Real(0.05, 4.0));
  app.add_flag("--paused", o.paused, "start with the playback paused");
  app.add_option("--tab", o.tab, "graph shown first: fat or action")
      ->check(CLI::IsMember({"fat", "action"}));
  app.add_option("--zoom", o.zoom,
                 "start with the graphs zoomed by Z about their canvas centre (x the fit)")
      ->check(cli::Real(bv::GraphView::kMinZoom, bv::GraphView::kMaxZoom));
  app.add_option("--width", o.width, "window width")->check(cli::Integer(640, 7680));
  app.add_option("--height", o.height, "window height")->check(cli::Integer(400, 4320));
  CLI11_PARSE(app, argc, argv);
  for (const auto& [out, what] :
       {std::pair{o.screenshot, "--screenshot"}, std::pair{o.report, "--report"}}) {
    std::vector<std::string> inputs = o.files;
    inputs.push_back(out == o.report ? o.screenshot : o.report);
    if (sim::Status s = sim::check_output_not_input(out, inputs, what); !s) {
      std::fprintf(stderr, "crowdctl-boxing-viewer: %s\n", s.message().c_str());
      return 2;
    }
  }

  std::vector<bv::Take> takes;
  if (sim::Status s = bv::load_takes(o.files, mocap::BoxingOptions(), &takes); !s) {
    std::fprintf(stderr, "crowdctl-boxing-viewer: %s\n", s.message().c_str());
    return 1;
  }
  if (o.take >= static_cast<int>(takes.size())) {
    std::fprintf(stderr, "crowdctl-boxing-viewer: --take %d: only %zu take(s) given\n", o.take,
                 takes.size());
    return 1;
  }
  bv::Viewer v(std::move(takes));
  v.select_take(o.take);
  if (!v.select_node(o.node)) {
    std::fprintf(stderr, "crowdctl-boxing-viewer: --select-node %d: the take has Fat Nodes 0..%d\n",
                 o.node, static_cast<int>(v.take().analysis.nodes.size()) - 1);
    return 1;
  }
  if (!v.select_edge(o.edge)) {
    std::fprintf(stderr, "crowdctl-boxing-viewer: --select-edge %d: the take has Fat Edges 0..%d\n",
                 o.edge, static_cast<int>(v.take().analysis.edges.size()) - 1);
    return 1;
  }
  v.fat_view.zoom = v.action_view.zoom = o.zoom;
  v.playback().speed = o.speed;
  v.playback().playing = !o.paused;

  if (!create_window(o)) return 2;
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  ImGui::StyleColorsDark();
  ImGui_ImplSDL2_InitForOpenGL(g_window, g_gl);
  ImGui_ImplOpenGL3_Init("#version 330 core");

  SkeletonView sv;
  int frames = o.frames;
  if (o.headless && frames == 0) frames = 120;
  int frame = 0;
  bool quit = false;
  Uint64 prev = SDL_GetPerformanceCounter();
  while (!quit) {
    SDL_Event e;
    while (SDL_PollEvent(&e)) {
      ImGui_ImplSDL2_ProcessEvent(&e);
      if (e.type == SDL_QUIT) quit = true;
      if (e.type == SDL_KEYDOWN && !ImGui::GetIO().WantCaptureKeyboard) {
        if (e.key.keysym.sym == SDLK_SPACE) v.playback().playing = !v.playback().playing;
        if (e.key.keysym.sym == SDLK_LEFT) v.step_member(-1);
        if (e.key.keysym.sym == SDLK_RIGHT) v.step_member(+1);
        if (e.key.keysym.sym == SDLK_f || e.key.keysym.sym == SDLK_HOME) {
          v.fat_view.reset();
          v.action_view.reset();
        }
        if (e.key.keysym.sym == SDLK_ESCAPE) {
          v.select_node(-1);
          v.select_edge(-1);
        }
      }
    }
    const Uint64 now = SDL_GetPerformanceCounter();
    const double dt =
        o.headless ? 1.0 / 60.0
                   : std::clamp(static_cast<double>(now - prev) / SDL_GetPerformanceFrequency(),
                                1e-4, 0.1);
    prev = now;
    if (frame > 0) v.advance(dt);  // frame 0 shows the first frame of the first member
    int w = 0, h = 0;
    SDL_GL_GetDrawableSize(g_window, &w, &h);
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplSDL2_NewFrame();
    ImGui::NewFrame();
    panels(v, sv, o.tab);
    ImGui::Render();
    glViewport(0, 0, w, h);
    glClearColor(0.1f, 0.1f, 0.12f, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    ++frame;
    const bool last = frames > 0 && frame >= frames;
    if (last && !o.screenshot.empty() && !write_screenshot(o.screenshot, w, h)) {
      std::fprintf(stderr, "crowdctl-boxing-viewer: cannot write PNG '%s'\n", o.screenshot.c_str());
      quit = true;
      frames = -1;
    }
    SDL_GL_SwapWindow(g_window);
    if (last) quit = true;
  }
  int code = frames < 0 ? 1 : 0;
  if (!o.report.empty()) {
    if (sim::Status s = sim::write_file_atomic(o.report, bv::report_json(v) + "\n"); !s) {
      std::fprintf(stderr, "crowdctl-boxing-viewer: report: %s\n", s.message().c_str());
      code = 1;
    }
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplSDL2_Shutdown();
  ImGui::DestroyContext();
  SDL_GL_DeleteContext(g_gl);
  SDL_DestroyWindow(g_window);
  SDL_Quit();
  return code;
}
