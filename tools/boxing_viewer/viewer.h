// viewer.h - the boxing viewer's model, free of SDL/OpenGL/ImGui: takes (BVH + mocap's boxing
// analysis with the defaults of `crowdctl boxing analyze`), the Fat Graph layout and edge
// curves (the same 2-D PCA layout, relaxation and greedy bending as mocap_lab's cairo figures:
// both call mocap/graph_layout.h), the action-graph layout, hit tests, the selection and the
// playback of an edge's members.
//
// [SECTION] Takes
// [SECTION] Graph geometry (figure space: the cairo figure's 1100 x 900 canvas)
// [SECTION] Selection and playback
// [SECTION] Report
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "mocap/boxing.h"
#include "mocap/bvh.h"
#include "mocap/graph_layout.h"

namespace boxing_viewer {

using P2 = mocap::Point2;

// [SECTION] Takes

struct Take {
  std::string file;
  mocap::Motion motion;
  mocap::Positions positions;  ///< world positions, metres, every frame (FK of the BVH)
  mocap::BoxingAnalysis analysis;
  std::vector<P2> layout;  ///< per Fat Node, [-1, 1]^2 (shared PCA per skeleton, spread)
};

/// Loads each file and runs mocap::analyze_boxing with `options` (the defaults are those of
/// `crowdctl boxing analyze`), then lays out the Fat Nodes as mocap's figures do. Errors name
/// the file. Progress on stderr.
sim::Status load_takes(const std::vector<std::string>& files, const mocap::BoxingOptions& options,
                       std::vector<Take>* out);

// [SECTION] Graph geometry

constexpr double kFigW = 1100, kFigH = 900;  ///< figure canvas (px), as mocap/lab/src/figures.cpp

using EdgeCurve = mocap::FatEdgeCurve;
using FatGraphGeometry = mocap::FatGraphLayout;
/// Node positions, sizes and edge curves of take `t` in the figure's 1100 x 900 space.
FatGraphGeometry fat_graph_geometry(const Take& t);

using ActionGraphGeometry = mocap::ActionGraphLayout;
constexpr double kActW = 900, kActH = 800;
ActionGraphGeometry action_graph_geometry(const Take& t);

/// Index of the node whose circle contains q (figure space), else -1.
int hit_node(const FatGraphGeometry& g, P2 q);
/// Index of the edge whose curve passes within max(6, thickness/2 + 3) px of q, else -1.
int hit_edge(const FatGraphGeometry& g, P2 q);

/// Edges leaving / entering node n (a self-loop is in both), ids ascending.
std::vector<int> out_edges(const mocap::BoxingAnalysis& a, int n);
std::vector<int> in_edges(const mocap::BoxingAnalysis& a, int n);
/// Every edge touching node n (union of the above), ids ascending.
std::vector<int> node_edges(const mocap::BoxingAnalysis& a, int n);

// [SECTION] View (zoom and pan of a graph canvas)

/// Zoom and pan applied on top of the fit-to-panel transform of a graph canvas: a point the fit
/// puts at screen s is drawn at centre + zoom * (s - centre) + pan (px). zoom 1 and pan 0 show
/// the whole graph fitted to the panel.
struct GraphView {
  static constexpr double kMinZoom = 0.25, kMaxZoom = 8.0;  ///< zoom range (x the fit)
  double zoom = 1.0;                                        ///< [kMinZoom, kMaxZoom]
  double pan_x = 0, pan_y = 0;                              ///< px
  /// Multiplies the zoom by `factor` (> 0; the result clamped to the range) keeping the point
  /// under (mx, my) fixed on screen; (cx, cy) is the canvas centre. Non-finite input is ignored.
  void zoom_about(double mx, double my, double cx, double cy, double factor);
  void pan(double dx, double dy);
  void reset() { *this = GraphView(); }
  /// Screen position of a fitted point (sx, sy) (see above).
  P2 apply(double sx, double sy, double cx, double cy) const {
    return {cx + zoom * (sx - cx) + pan_x, cy + zoom * (sy - cy) + pan_y};
  }
};

// [SECTION] Selection and playback

/// Plays the member actions of one Fat Edge one after another, looping, at `speed` times the
/// take's frame rate.
struct Playback {
  int edge = -1;
  int member = 0;      ///< index into the edge's members
  double t = 0;        ///< s into the current member
  double speed = 1.0;  ///< [0.05, 4]
  bool playing = true;
  int frame = 0;  ///< BVH frame shown now
};

class Viewer {
 public:
  explicit Viewer(std::vector<Take> takes);
  const std::vector<Take>& takes() const { return takes_; }
  int take_index() const { return take_; }
  const Take& take() const { return takes_[take_]; }
  void select_take(int t);

  int selected_node() const { return node_; }
  int selected_edge() const { return pb_.edge; }
  /// -1 clears. Out-of-range ids are refused (false).
  bool select_node(int n);
  bool select_edge(int e);

  Playback& playback() { return pb_; }
  const Playback& playback() const { return pb_; }
  /// Advances the playback by dt seconds of wall/game time (no-op when paused or no edge).
  void advance(double dt);
  /// Action (index into analysis.actions) being played, or -1.
  int current_action() const;
  /// Restarts the current member / steps to the previous or next member.
  void step_member(int delta);

  const FatGraphGeometry& fat_geometry() const { return fat_; }
  const ActionGraphGeometry& action_geometry() const { return act_; }

  /// Log of the frames displayed (one per rendered frame while an edge plays): frame and
  /// the action it belongs to. For the report and tests.
  struct Shown {
    int frame, action;
  };
  std::vector<Shown> shown;
  /// Edges drawn highlighted in the last rendered frame (the drawing code fills this).
  std::vector<int> highlighted_edges;
  /// Labels of the graph drawn in the last rendered frame: how many, how many had to be moved
  /// to stay inside the canvas, how many are still (partly) outside it (wider than the canvas).
  struct LabelStats {
    int drawn = 0, moved = 0, outside = 0;
    int overlaps = 0;  ///< Fat Graph: label-label and label-node pairs that overlap, as drawn
  };
  LabelStats labels;
  /// Zoom/pan of the Fat Graph and action-graph canvases (mouse wheel zooms about the cursor,
  /// right or middle drag pans, F or a double click fits the graph again).
  GraphView fat_view, action_view;
  /// Screen centres (px) of the Fat Nodes drawn in the last rendered frame, and the canvas
  /// rectangle they were drawn in (x, y, w, h). For the report and tests.
  std::vector<P2> drawn_nodes;
  double canvas[4] = {0, 0, 0, 0};
  /// Landmark postures drawn along the Fat Edges in the last rendered frame.
  int landmarks_drawn = 0;
  /// The current take's global landmark coordinates (mocap::landmark_coordinates), per action.
  const std::vector<double>& landmark_coords() const { return coords_; }

 private:
  void clamp_frame();
  std::vector<Take> takes_;
  int take_ = 0;
  int node_ = -1;
  Playback pb_;
  FatGraphGeometry fat_;
  ActionGraphGeometry act_;
  std::vector<double> coords_;
};

// [SECTION] Report

/// JSON text: per take the counts; the selection (node: postures, actions, in/out edges,
/// highlighted edges; edge: from, to, members with their frames); the frames shown.
std::string report_json(const Viewer& v);

}  // namespace boxing_viewer
