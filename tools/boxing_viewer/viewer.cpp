// viewer.cpp - see viewer.h.
//
// The layout, relaxation and greedy bending are mocap/graph_layout.h's, which the cairo figures
// (mocap/lab/src/figures.cpp) use too, so the viewer shows the same picture as the Fat Graph
// figure.
// [SECTION] Takes
// [SECTION] Graph geometry
// [SECTION] Selection and playback
// [SECTION] Report
#include "viewer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>

namespace boxing_viewer {
// [SECTION] Takes

sim::Status load_takes(const std::vector<std::string>& files, const mocap::BoxingOptions& options,
                       std::vector<Take>* out) {
  out->clear();
  out->resize(files.size());
  for (size_t i = 0; i < files.size(); ++i) {
    Take& t = (*out)[i];
    t.file = files[i];
    std::fprintf(stderr, "[%zu/%zu] %s: loading\n", i + 1, files.size(), files[i].c_str());
    if (sim::Status s = mocap::load_bvh(files[i], &t.motion); !s) return s;
    for (const auto& w : t.motion.warnings) std::fprintf(stderr, "  warning: %s\n", w.c_str());
    std::fprintf(stderr, "[%zu/%zu] %s: analysing %d frames\n", i + 1, files.size(),
                 files[i].c_str(), t.motion.num_frames);
    if (sim::Status s = mocap::analyze_boxing(t.motion, options, &t.analysis); !s)
      return sim::Status::Error(files[i] + ": " + s.message());
    t.positions = mocap::compute_positions(t.motion);
  }
  // One shared PCA layout per skeleton (identical joint names), as write_boxing_figures.
  std::vector<const mocap::Motion*> motions;
  std::vector<const mocap::BoxingAnalysis*> analyses;
  for (const Take& t : *out) {
    motions.push_back(&t.motion);
    analyses.push_back(&t.analysis);
  }
  std::vector<std::vector<P2>> layouts = mocap::fat_node_layouts(motions, analyses);
  for (size_t i = 0; i < out->size(); ++i) (*out)[i].layout = std::move(layouts[i]);
  return sim::Status::Ok();
}

// [SECTION] Graph geometry

FatGraphGeometry fat_graph_geometry(const Take& t) {
  return mocap::fat_graph_layout(t.analysis, t.layout, kFigW, kFigH);
}

ActionGraphGeometry action_graph_geometry(const Take& t) {
  return mocap::action_graph_layout(t.analysis, kActW, kActH);
}

int hit_node(const FatGraphGeometry& g, P2 q) {
  int best = -1;
  double bd = 1e18;
  for (size_t i = 0; i < g.node_px.size(); ++i) {
    const double d = std::hypot(q.x - g.node_px[i].x, q.y - g.node_px[i].y);
    if (d <= 0.62 * g.node_size[i] && d < bd) bd = d, best = static_cast<int>(i);
  }
  return best;
}

int hit_edge(const FatGraphGeometry& g, P2 q) {
  int best = -1;
  double bd = 1e18;
  for (size_t e = 0; e < g.edges.size(); ++e) {
    const auto& pts = g.edges[e].pts;
    double d = 1e18;
    for (size_t i = 1; i < pts.size(); ++i) d = std::min(d, mocap::seg_dist(q, pts[i - 1], pts[i]));
    if (d <= std::max(6.0, g.edges[e].thickness / 2 + 3) && d < bd)
      bd = d, best = static_cast<int>(e);
  }
  return best;
}

std::vector<int> out_edges(const mocap::BoxingAnalysis& a, int n) {
  std::vector<int> r;
  for (size_t e = 0; e < a.edges.size(); ++e)
    if (a.edges[e].from == n) r.push_back(static_cast<int>(e));
  return r;
}
std::vector<int> in_edges(const mocap::BoxingAnalysis& a, int n) {
  std::vector<int> r;
  for (size_t e = 0; e < a.edges.size(); ++e)
    if (a.edges[e].to == n) r.push_back(static_cast<int>(e));
  return r;
}
std::vector<int> node_edges(const mocap::BoxingAnalysis& a, int n) {
  std::vector<int> r;
  for (size_t e = 0; e < a.edges.size(); ++e)
    if (a.edges[e].from == n || a.edges[e].to == n) r.push_back(static_cast<int>(e));
  return r;
}

// [SECTION] Selection and playback

Viewer::Viewer(std::vector<Take> takes) : takes_(std::move(takes)) {
  // Programmer error: the caller must load at least one take (load_takes fails otherwise).
  select_take(0);
}

void Viewer::select_take(int t) {
  if (takes_.empty()) return;
  take_ = std::clamp(t, 0, static_cast<int>(takes_.size()) - 1);
  node_ = -1;
  pb_.edge = -1;
  pb_.member = 0;
  pb_.t = 0;
  pb_.frame = 0;
  fat_ = fat_graph_geometry(takes_[take_]);
  act_ = action_graph_geometry(takes_[take_]);
  coords_ = mocap::landmark_coordinates(takes_[take_].analysis);
}

bool Viewer::select_node(int n) {
  if (n < -1 || n >= static_cast<int>(take().analysis.nodes.size())) return false;
  node_ = n;
  return true;
}

bool Viewer::select_edge(int e) {
  if (e < -1 || e >= static_cast<int>(take().analysis.edges.size())) return false;
  pb_.edge = e;
  pb_.member = 0;
  pb_.t = 0;
  clamp_frame();
  return true;
}

int Viewer::current_action() const {
  if (pb_.edge < 0) return -1;
  const auto& m = take().analysis.edges[pb_.edge].actions;
  if (m.empty()) return -1;
  return m[std::clamp(pb_.member, 0, static_cast<int>(m.size()) - 1)];
}

void Viewer::clamp_frame() {
  const int a = current_action();
  if (a < 0) return;
  const mocap::Action& ac = take().analysis.actions[a];
  const double fps = take().motion.fps();
  pb_.frame =
      std::clamp(ac.start + static_cast<int>(std::floor(pb_.t * fps + 1e-9)), ac.start, ac.end);
}

void Viewer::step_member(int delta) {
  if (pb_.edge < 0) return;
  const int n = static_cast<int>(take().analysis.edges[pb_.edge].actions.size());
  if (n == 0) return;
  pb_.member = ((pb_.member + delta) % n + n) % n;
  pb_.t = 0;
  clamp_frame();
}

void Viewer::advance(double dt) {
  const int a = current_action();
  if (a < 0) return;
  if (pb_.playing) {
    pb_.t += dt * pb_.speed;
    const mocap::Action& ac = take().analysis.actions[a];
    const double len = (ac.end - ac.start + 1) / take().motion.fps();  // s of the member
    if (pb_.t >= len) {
      step_member(+1);  // next member (loops), from its first frame
      return;
    }
  }
  clamp_frame();
}

// [SECTION] View

void GraphView::zoom_about(double mx, double my, double cx, double cy, double factor) {
  if (!std::isfinite(mx) || !std::isfinite(my) || !std::isfinite(cx) || !std::isfinite(cy) ||
      !std::isfinite(factor) || factor <= 0)
    return;
  const double z = std::clamp(zoom * factor, kMinZoom, kMaxZoom);
  const double f = z / zoom;  // the factor actually applied
  // Keep the point under the mouse: m = c + z' (s - c) + pan' with s the fitted point under m.
  pan_x = mx - cx - f * (mx - cx - pan_x);
  pan_y = my - cy - f * (my - cy - pan_y);
  zoom = z;
}

void GraphView::pan(double dx, double dy) {
  if (!std::isfinite(dx) || !std::isfinite(dy)) return;
  pan_x += dx;
  pan_y += dy;
}

// [SECTION] Report

std::string report_json(const Viewer& v) {
  using nlohmann::json;
  json j;
  json takes = json::array();
  for (const Take& t : v.takes()) {
    const auto& a = t.analysis;
    takes.push_back({{"file", t.file},
                     {"frames", t.motion.num_frames},
                     {"fps", t.motion.fps()},
                     {"actions", a.actions.size()},
                     {"fat_nodes", a.nodes.size()},
                     {"fat_edges", a.edges.size()},
                     {"connectivity_index", a.ci.value},
                     {"action_groups", a.groups.size()}});
  }
  j["takes"] = takes;
  j["take"] = v.take_index();
  const mocap::BoxingAnalysis& a = v.take().analysis;
  json sel;
  if (v.selected_node() >= 0) {
    const int n = v.selected_node();
    sel["node"] = {{"id", n},
                   {"postures", a.nodes[n].postures.size()},
                   {"actions", a.nodes[n].actions},
                   {"intentional", a.nodes[n].intentional},
                   {"out_edges", out_edges(a, n)},
                   {"in_edges", in_edges(a, n)},
                   {"edges", node_edges(a, n)}};
  } else {
    sel["node"] = nullptr;
  }
  if (v.selected_edge() >= 0) {
    const mocap::FatEdge& e = a.edges[v.selected_edge()];
    json members = json::array();
    for (int k : e.actions)
      members.push_back({{"action", k}, {"start", a.actions[k].start}, {"end", a.actions[k].end}});
    sel["edge"] = {{"id", v.selected_edge()}, {"from", e.from}, {"to", e.to}, {"members", members}};
  } else {
    sel["edge"] = nullptr;
  }
  j["selection"] = sel;
  std::vector<int> hl = v.highlighted_edges;
  std::sort(hl.begin(), hl.end());
  j["highlighted_edges"] = hl;
  json nodes = json::array();
  for (const P2& p : v.drawn_nodes) nodes.push_back({p.x, p.y});
  j["fat_view"] = {{"zoom", v.fat_view.zoom},
                   {"pan", {v.fat_view.pan_x, v.fat_view.pan_y}},
                   {"canvas", {v.canvas[0], v.canvas[1], v.canvas[2], v.canvas[3]}},
                   {"node_centres_px", nodes}};
  j["landmarks_drawn"] = v.landmarks_drawn;
  j["labels"] = {{"drawn", v.labels.drawn},
                 {"moved_inside", v.labels.moved},
                 {"outside", v.labels.outside},
                 {"overlaps", v.labels.overlaps}};
  json shown = json::array();
  std::set<int> actions_shown;
  for (const auto& s : v.shown) {
    shown.push_back({s.frame, s.action});
    actions_shown.insert(s.action);
  }
  j["frames_shown"] = shown;  // [frame, action] per rendered frame while an edge played
  j["actions_shown"] = std::vector<int>(actions_shown.begin(), actions_shown.end());
  j["playback"] = {{"speed", v.playback().speed},
                   {"playing", v.playback().playing},
                   {"member", v.playback().member},
                   {"frame", v.playback().frame}};
  return j.dump(2);
}

}  // namespace boxing_viewer
