// graph_layout.h - the geometry of the boxing skill-graph pictures (no drawing): shared by
// mocap's cairo figures (figures.h) and the interactive boxing viewer (tools/boxing_viewer), so
// both show the same picture.
//
// - Fat Graph: Fat Nodes at a 2-D PCA of their mean postures (one PCA shared by every take with
//   the same skeleton), spread apart and clamped to [-1, 1]^2, mapped to the figure canvas; Fat
//   Edges as quadratic Bezier curves bending to the side with fewer nodes/curves nearby (greedy,
//   heaviest edge first), self-loops as cubic loops whose angle is chosen the same way.
// - Action-based graph: action groups on a circle, arcs bent by 15 % of their length.
//
// [SECTION] Curve helpers
// [SECTION] Fat Graph
// [SECTION] Action-based graph
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "mocap/boxing.h"
#include "mocap/bvh.h"

namespace mocap {

// [SECTION] Curve helpers

struct Point2 {
  double x = 0, y = 0;
};

Point2 bezier2(Point2 a, Point2 c, Point2 b, double t);              ///< t in [0, 1]
Point2 bezier3(Point2 a, Point2 c1, Point2 c2, Point2 b, double t);  ///< t in [0, 1]
/// Distance from p to the segment [a, b].
double seg_dist(Point2 p, Point2 a, Point2 b);

/// 2-D PCA of vectors (all the same size); coordinates normalised to [-1, 1] (one scale for
/// both axes).
std::vector<Point2> pca2(const std::vector<Eigen::VectorXd>& v);
/// Spreads points apart so no two are closer than `min_d` (up to 60 relaxation sweeps).
void spread(std::vector<Point2>* pts, double min_d);

/// Joint names joined by "+" ("?" for an out-of-range index): edge and group labels.
std::string joints_label(const Skeleton& sk, const std::vector<int>& js);

struct Segment2 {
  Point2 a, b;
};
/// A posture as a stick figure seen from the front (heading frame: lateral axis right, up axis
/// up): one segment per bone of the joints under the posture model's root, `height_m` metres
/// drawn as `height_px` px, centred vertically (joint height range) and horizontally (root) on
/// `centre`. scale_to_m: the motion's unit_to_metre. Empty if the model has no joints.
std::vector<Segment2> stick_figure_segments(const Skeleton& sk, const PostureModel& pm,
                                            const Posture& p, double scale_to_m, Point2 centre,
                                            double height_px, double height_m);

// [SECTION] Fat Graph

constexpr int kCurvePoints = 41;  ///< points per edge curve (t = 0, 1/40, ..., 1)

/// Normalised Fat Node layout per take ([-1, 1]^2, index = node id): takes whose skeletons have
/// the same joint names (in order) share one PCA of their nodes' mean postures; then each
/// take's nodes are spread to >= 0.32 apart and clamped. motions[i] belongs to analyses[i].
std::vector<std::vector<Point2>> fat_node_layouts(
    const std::vector<const Motion*>& motions, const std::vector<const BoxingAnalysis*>& analyses);

struct FatEdgeCurve {
  std::vector<Point2> pts;  ///< kCurvePoints points along the curve (canvas px)
  double thickness = 1;     ///< px: 1 + 1.6 * members, capped at 24
};

struct FatGraphLayout {
  std::vector<Point2> node_px;      ///< node centres (canvas px)
  std::vector<double> node_size;    ///< stick-figure height (px); circle radius = 0.62 * size
  std::vector<FatEdgeCurve> edges;  ///< per Fat Edge (index = edge id)
  std::vector<int> order;           ///< edge ids, heaviest first (the greedy bending order)
};

/// Node positions, sizes and edge curves on a W x H canvas (px, the figures use 1100 x 900):
/// `layout` is the take's entry of fat_node_layouts (one point per node of `a`).
FatGraphLayout fat_graph_layout(const BoxingAnalysis& a, const std::vector<Point2>& layout,
                                double W, double H);

// [SECTION] Action-based graph

struct ActionGraphLayout {
  std::vector<Point2> node_px;  ///< groups on a circle (canvas px)
  std::vector<double> radius;   ///< px
  struct Arc {
    int from = -1, to = -1;
    double p = 0;             ///< T_ij
    std::vector<Point2> pts;  ///< kCurvePoints points
  };
  std::vector<Arc> arcs;  ///< every T_ij > 0, i-major
};

/// Group positions and transition arcs on a W x H canvas (px, the figures use 900 x 800).
ActionGraphLayout action_graph_layout(const BoxingAnalysis& a, double W, double H);

}  // namespace mocap
