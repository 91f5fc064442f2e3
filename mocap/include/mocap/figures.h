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
#pragma once
#include <string>
#include <vector>

#include "mocap/boxing.h"
#include "mocap/bvh.h"

namespace mocap {

struct FigurePaths {
  std::string fat_graph_png, fat_graph_svg, action_graph_png, action_graph_svg, signals_png;
};

/// Writes the figures of each take to `<stem>_fat_graph.{png,svg}`,
/// `<stem>_action_graph.{png,svg}`, `<stem>_signals.png`. Takes whose skeletons have the same
/// joint names share one PCA layout. Errors name the file that could not be written.
Status write_boxing_figures(const std::vector<const Motion*>& motions,
                            const std::vector<const BoxingAnalysis*>& analyses,
                            const std::vector<std::string>& stems, std::vector<FigurePaths>* out);

}  // namespace mocap
