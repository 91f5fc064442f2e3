// figures.h - cairo figures (PNG + SVG) of the boxing skill graphs (mocap/boxing.h).
//
// - Fat Graph: Fat Nodes placed by a 2-D PCA of their mean postures (shared by every take with
//   the same skeleton), each drawn as its mean posture - a stick figure seen from the front
//   (heading frame: lateral axis to the right, up axis up; the thesis's X-Z plane for its Z-up
//   data) - whose size grows with the node's member count; Fat Edges as quadratic curves whose
//   thickness is the member count, bending to the side with fewer nodes/curves nearby (greedy,
//   heaviest edge first; self-loops as loops whose angle is chosen the same way); along each
//   curve five landmark postures from a 1-D PCA of the member actions' highest-energy postures
//   (at -1, -0.5, 0, 0.5, 1 standard deviations).
// - Action-based graph: action groups on a circle, edges with width = transition probability.
// - Signals: energy with the activity threshold, foot heights, and the segment marks.
// - Labels of both graphs go where the placement pass of graph_layout.h puts them (no label
//   overlaps a node, another label or the caption); the layouts the figures draw, with every
//   node disc and label box, are available without drawing (fat_graph_figure_layout,
//   action_graph_figure_layout).
#pragma once
#include <string>
#include <vector>

#include "mocap/boxing.h"
#include "mocap/bvh.h"
#include "mocap/graph_layout.h"

namespace mocap {

struct FigurePaths {
  std::string fat_graph_png, fat_graph_svg, action_graph_png, action_graph_svg, signals_png;
};

constexpr int kFatGraphW = 1100, kFatGraphH = 900;       ///< Fat Graph figure size, px
constexpr int kActionGraphW = 900, kActionGraphH = 800;  ///< action graph figure size, px

/// The figure title of a take: its file name (or a "SYNTHETIC take" notice).
std::string figure_title(const Motion& m);

/// The Fat Graph figure exactly as write_boxing_figures draws it: nodes, edge curves and every
/// label (captions, nodes, edges) with its box measured in the figure's font. `layout` is the
/// take's entry of fat_node_layouts. *unplaced (optional): labels the placement pass could not
/// keep clear of nodes, labels and the canvas border.
FatGraphLayout fat_graph_figure_layout(const Motion& m, const BoxingAnalysis& a,
                                       const std::vector<Point2>& layout, const std::string& title,
                                       int* unplaced = nullptr);
/// The action graph figure exactly as write_boxing_figures draws it (see above).
ActionGraphLayout action_graph_figure_layout(const Motion& m, const BoxingAnalysis& a,
                                             const std::string& title, int* unplaced = nullptr);

/// Writes the figures of each take to `<stem>_fat_graph.{png,svg}`,
/// `<stem>_action_graph.{png,svg}`, `<stem>_signals.png`. Takes whose skeletons have the same
/// joint names share one PCA layout. Errors name the file that could not be written.
sim::Status write_boxing_figures(const std::vector<const Motion*>& motions,
                                 const std::vector<const BoxingAnalysis*>& analyses,
                                 const std::vector<std::string>& stems,
                                 std::vector<FigurePaths>* out);

}  // namespace mocap
