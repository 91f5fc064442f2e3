// graph_layout.h - the geometry of the boxing skill-graph pictures (no drawing): shared by
// mocap_lab's cairo figures (mocap_lab/figures.h) and the interactive boxing viewer
// (tools/boxing_viewer), so both show the same picture.
//
// - Fat Graph: Fat Nodes at a 2-D PCA of their mean postures (one PCA shared by every take with
//   the same skeleton), spread apart and clamped to [-1, 1]^2, mapped to the figure canvas; Fat
//   Edges as quadratic Bezier curves bending to the side with fewer nodes/curves nearby (greedy,
//   heaviest edge first), self-loops as cubic loops whose angle is chosen the same way.
// - Action-based graph: action groups on a circle, arcs bent by 15 % of their length.
// - Labels: a placement pass puts every node and edge label where it overlaps no node, no
//   other label and the figure's caption (greedy, nodes' labels first, then edges' labels
//   heaviest first; candidates near the anchor first, then rings further out with a leader
//   line), preferring spots off the edge curves and landmark postures.
//
// [SECTION] Curve helpers
// [SECTION] Label placement
// [SECTION] Fat Graph
// [SECTION] Action-based graph
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <functional>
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

// [SECTION] Label placement

/// Axis-aligned rectangle (canvas px, y down); empty when x1 <= x0 or y1 <= y0.
struct Rect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};
bool rects_overlap(const Rect& a, const Rect& b);  ///< interiors intersect (touching is not)
/// The disc (centre c, radius r) and the rectangle's interiors intersect.
bool disc_rect_overlap(Point2 c, double r, const Rect& b);

/// Ink extents of a text at a font size (px), as cairo_text_extents reports them: the text
/// drawn at (x, y) covers [x + bx, x + bx + w] x [y + by, y + by + h].
struct TextExtent {
  double w = 0, h = 0, bx = 0, by = 0;
};
using TextMeasure = std::function<TextExtent(const std::string& text, double size_px, bool bold)>;
/// A font-free estimate (sans-serif: 0.58 em per character, 0.75 em ascent, 0.2 em descent) for
/// callers without a font engine.
TextExtent approx_text_extent(const std::string& text, double size_px, bool bold);

enum class LabelKind : uint8_t { kCaption, kNode, kEdge };

struct PlacedLabel {
  LabelKind kind = LabelKind::kEdge;
  int id = -1;  ///< node / edge / arc index (-1 for captions)
  std::string text;
  double size = 11;  ///< font size, px
  bool bold = false;
  Point2 anchor;        ///< the point it labels (a leader line is drawn when the box is far)
  double anchor_r = 0;  ///< px: radius of what it labels (a node's disc; 0 for a point)
  double prefer = 0;    ///< rad (y down): direction from the anchor tried first
  Point2 baseline;      ///< where the text is drawn (cairo_move_to point)
  Rect box;             ///< ink extents padded by kLabelPad on every side
  bool leader = false;  ///< box is further than kLeaderDistance from the anchor
};
constexpr double kLabelPad = 2;         ///< px around a label's ink
constexpr double kLeaderDistance = 24;  ///< px: label box to anchor beyond which a leader is drawn

/// What labels must not cover (hard) or should rather not cover (soft), canvas px.
struct LabelObstacles {
  std::vector<Point2> disc_c;  ///< nodes (hard)
  std::vector<double> disc_r;
  std::vector<Point2> soft_c;  ///< landmark postures, arrow heads (soft)
  std::vector<double> soft_r;
  std::vector<std::vector<Point2>> curves;  ///< edge polylines (soft)
};

/// Places `labels` (text, size, bold, anchor set; kind/id kept) one after another, in order:
/// each takes the cheapest candidate position on the W x H canvas, where a candidate that
/// overlaps a hard disc, an already placed label or the canvas border costs more than any that
/// does not, and soft overlaps and distance from the anchor break ties. Labels already in
/// `fixed` (captions) are obstacles. Returns the number of labels that could not be placed free
/// of hard overlaps (0 on every figure the tests draw).
int place_labels(std::vector<PlacedLabel>* labels, const std::vector<PlacedLabel>& fixed,
                 const LabelObstacles& obstacles, double W, double H, const TextMeasure& measure);

/// A caption label drawn at baseline (x, y) (not moved by place_labels).
PlacedLabel caption_label(const std::string& text, double size, bool bold, double x, double y,
                          const TextMeasure& measure);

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
  std::vector<Point2> node_px;    ///< node centres (canvas px)
  std::vector<double> node_size;  ///< stick-figure height (px); circle radius = 0.62 * size
  /// Stick-figure line width (px) of each node: the paper's body fatness, proportional to the
  /// node's member postures (kFatnessMin for one posture, kFatnessMax for the largest node).
  std::vector<double> node_fatness;
  std::vector<FatEdgeCurve> edges;  ///< per Fat Edge (index = edge id)
  std::vector<int> order;           ///< edge ids, heaviest first (the greedy bending order)
  std::vector<PlacedLabel> labels;  ///< captions, node labels, edge labels (fat_graph_labels)
};

inline constexpr double kFatNodeSize = 72;  ///< stick-figure height of every Fat Node (px)
inline constexpr double kFatnessMin = 1.5, kFatnessMax = 11;  ///< node fatness range (px)

/// Node circle radius (px) of node i: 0.62 * node_size.
inline double fat_node_radius(const FatGraphLayout& g, size_t i) {
  return 0.62 * g.node_size[i];
}
/// Where along an edge curve the landmark postures sit (curve point index; kCurvePoints = 41)
/// and their disc radius (px).
inline constexpr int kLandmarkPoints[5] = {8, 14, 20, 26, 32};
inline constexpr double kLandmarkRadius = 15;

/// The paper's landmark patterns: one global 1-D PCA of the highest-energy posture of every
/// action (posture vectors, mocap/boxing.h), each action's coordinate on its first axis divided
/// by the largest |coordinate|, so in [-1, 1] (all 0 when fewer than two actions or no spread).
/// One coordinate per action; the same axis for every edge, so positions compare across edges.
std::vector<double> landmark_coordinates(const BoxingAnalysis& a);

/// A landmark drawn along a Fat Edge: the member action whose peak posture it shows, its global
/// coordinate, and the landmark slot (index into kLandmarkPoints) it sits at.
struct EdgeLandmark {
  int action = -1;
  double coord = 0;
  int slot = 2;
};
/// The landmarks of edge `e`: at most 5 of its members (all when <= 5, else the ones at evenly
/// spaced ranks of the coordinate), each at the free slot nearest to (coord + 1) / 2 along the
/// curve's landmark stretch; slots are distinct and follow the coordinates' order.
std::vector<EdgeLandmark> edge_landmarks(const BoxingAnalysis& a, const std::vector<double>& coords,
                                         int e);

/// Node positions, sizes and edge curves on a W x H canvas (px, the figures use 1100 x 900):
/// `layout` is the take's entry of fat_node_layouts (one point per node of `a`).
/// Nodes are pushed apart on the canvas until no two circles (plus a 28 px gap for labels)
/// overlap, inside the canvas below the 70 px caption band.
FatGraphLayout fat_graph_layout(const BoxingAnalysis& a, const std::vector<Point2>& layout,
                                double W, double H);

/// Adds the figure's labels to `g` (from fat_graph_layout of the same analysis): `captions`
/// (fixed, drawn as given), node labels "N<i> (<postures>)[ *]" (bold 12 px) and edge labels
/// "E<i> x<members> <joints>" (11 px), placed by place_labels. Returns place_labels' count.
int fat_graph_labels(const Skeleton& sk, const BoxingAnalysis& a,
                     const std::vector<PlacedLabel>& captions, double W, double H,
                     const TextMeasure& measure, FatGraphLayout* g);

// [SECTION] Action-based graph

struct ActionGraphLayout {
  std::vector<Point2> node_px;  ///< group centres (canvas px), see action_graph_layout
  std::vector<double> radius;   ///< px, grows with the group's size (the seed's node fatness)
  struct Arc {
    int from = -1, to = -1;
    double p = 0;             ///< T_ij
    int first = -1;           ///< k of the first consecutive pair (action k, k+1) taking it
    double sequence = 0;      ///< first / (transitions - 1): 0 = at the take's start, 1 = end
    std::vector<Point2> pts;  ///< kCurvePoints points
  };
  std::vector<Arc> arcs;  ///< every T_ij > 0, i-major
  /// Captions, group labels ("G<i> x<actions>", bold 11 px, inside the disc when it fits),
  /// group details ("<joints>  out <d>  H <h> b", 11 px), arc labels (T_ij, 11 px).
  std::vector<PlacedLabel> labels;
};

/// Group positions and transition arcs on a W x H canvas (px, the figures use 900 x 800).
/// Positions are optimised, as the paper lays the action graph out by optimisation: stress
/// majorisation (Gansner, Koren and North, "Graph drawing by stress majorization", Graph
/// Drawing 2004) of the shortest-path distances of the undirected transition graph, an edge
/// of probability p being 1 / sqrt(p / p_max) long (frequent transitions short), groups in
/// different components 2 x the longest distance apart; started from the groups on a circle,
/// deterministic. Then scaled into the canvas and pushed apart until discs do not overlap.
ActionGraphLayout action_graph_layout(const BoxingAnalysis& a, double W, double H);

/// Stress majorisation of the target distances `d` (n x n, symmetric, > 0 off the diagonal)
/// from `start` (n points): `iterations` rounds of the SMACOF update with weights 1 / d^2.
/// Returns the final points; stress(d, points) never rises from round to round.
std::vector<Point2> stress_layout(const std::vector<std::vector<double>>& d,
                                  std::vector<Point2> start, int iterations);
/// The weighted stress sum_{i<j} (|x_i - x_j| - d_ij)^2 / d_ij^2.
double layout_stress(const std::vector<std::vector<double>>& d, const std::vector<Point2>& x);

/// Adds the figure's labels to `g` (from action_graph_layout of the same analysis), placed by
/// place_labels with the discs as hard obstacles. Returns place_labels' count.
int action_graph_labels(const Skeleton& sk, const BoxingAnalysis& a,
                        const std::vector<PlacedLabel>& captions, double W, double H,
                        const TextMeasure& measure, ActionGraphLayout* g);

}  // namespace mocap
