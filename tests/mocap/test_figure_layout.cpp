// test_figure_layout.cpp - the boxing figures are uncluttered: in the layout the figures draw
// (node discs, label boxes measured in the figure's font), no two nodes overlap, no label
// overlaps a node or another label, every label stays on the canvas - on every real boxing take
// and on a hand-built graph whose labels collide when put at their anchors.
#include <Eigen/Core>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "mocap/boxing.h"
#include "mocap/graph_layout.h"
#include "mocap/synth_bvh.h"
#include "mocap_lab/figures.h"
#include "real_data.h"

using mocap::PlacedLabel;
using mocap::Point2;
using mocap::Rect;

namespace {

struct Disc {
  Point2 c;
  double r = 0;
};

struct Overlaps {
  int node_node = 0, label_node = 0, label_label = 0, off_canvas = 0;
  int total() const { return node_node + label_node + label_label + off_canvas; }
};

// Own geometry (not the library's) so the check does not trust the placement pass's code.
bool boxes_cross(const Rect& a, const Rect& b) {
  return std::min(a.x1, b.x1) > std::max(a.x0, b.x0) && std::min(a.y1, b.y1) > std::max(a.y0, b.y0);
}
bool disc_hits_box(const Disc& d, const Rect& b) {
  const double dx = std::max({b.x0 - d.c.x, 0.0, d.c.x - b.x1});
  const double dy = std::max({b.y0 - d.c.y, 0.0, d.c.y - b.y1});
  return dx * dx + dy * dy < d.r * d.r;
}

Overlaps count_overlaps(const std::vector<Disc>& nodes, const std::vector<Rect>& labels, double W,
                        double H) {
  Overlaps o;
  for (size_t i = 0; i < nodes.size(); ++i)
    for (size_t j = i + 1; j < nodes.size(); ++j)
      if (std::hypot(nodes[i].c.x - nodes[j].c.x, nodes[i].c.y - nodes[j].c.y) <
          nodes[i].r + nodes[j].r)
        ++o.node_node;
  for (size_t i = 0; i < labels.size(); ++i) {
    const Rect& b = labels[i];
    if (b.x0 < 0 || b.y0 < 0 || b.x1 > W || b.y1 > H) ++o.off_canvas;
    for (const Disc& d : nodes) o.label_node += disc_hits_box(d, b);
    for (size_t j = i + 1; j < labels.size(); ++j) o.label_label += boxes_cross(b, labels[j]);
  }
  return o;
}

std::vector<Disc> fat_discs(const mocap::FatGraphLayout& g) {
  std::vector<Disc> d;
  for (size_t i = 0; i < g.node_px.size(); ++i) d.push_back({g.node_px[i], 0.62 * g.node_size[i]});
  return d;
}
std::vector<Disc> action_discs(const mocap::ActionGraphLayout& g) {
  std::vector<Disc> d;
  for (size_t i = 0; i < g.node_px.size(); ++i) d.push_back({g.node_px[i], g.radius[i]});
  return d;
}
std::vector<Rect> boxes(const std::vector<PlacedLabel>& ls) {
  std::vector<Rect> b;
  for (const PlacedLabel& l : ls) b.push_back(l.box);
  return b;
}

// Every node and edge has exactly one label whose box holds its text (non-empty box).
void check_label_set(const std::vector<PlacedLabel>& ls, size_t nodes, size_t edges) {
  std::vector<int> node_seen(nodes, 0), edge_seen(edges, 0);
  int captions = 0;
  for (const PlacedLabel& l : ls) {
    CHECK(l.box.x1 - l.box.x0 > 2 * mocap::kLabelPad);
    CHECK(l.box.y1 - l.box.y0 > 2 * mocap::kLabelPad);
    CHECK(std::isfinite(l.baseline.x + l.baseline.y));
    if (l.kind == mocap::LabelKind::kCaption) ++captions;
    if (l.kind == mocap::LabelKind::kNode) ++node_seen.at(l.id);
    if (l.kind == mocap::LabelKind::kEdge) ++edge_seen.at(l.id);
  }
  CHECK(captions == 2);
  CHECK(std::all_of(node_seen.begin(), node_seen.end(), [](int c) { return c == 1; }));
  CHECK(std::all_of(edge_seen.begin(), edge_seen.end(), [](int c) { return c == 1; }));
}

}  // namespace

TEST_CASE("Figure layout: a crowded hand-built graph is uncluttered after placement",
          "[boxing][layout]") {
  // Nine nodes at one PCA point, many parallel edges and self-loops between them: without the
  // passes every node sits on the canvas centre and the edge labels pile up.
  const mocap::SynthTake take = mocap::make_synthetic_take({mocap::SynthKind::kJabLeft});
  mocap::BoxingAnalysis a;
  REQUIRE(mocap::analyze_boxing(take.motion, {}, &a));
  const int n = 9;
  a.nodes.assign(n, mocap::FatNode());
  for (int i = 0; i < n; ++i) {
    a.nodes[i].mean = a.postures[0];
    a.nodes[i].postures.assign(i == 0 ? 30 : 2 + i, 0);
    a.nodes[i].intentional = i % 3 != 2;
  }
  a.edges.clear();
  const std::vector<int> long_joints = {1, 2, 3};  // a long "+"-joined label
  for (int k = 0; k < 26; ++k) {
    mocap::FatEdge e;
    e.from = k % n;
    e.to = k < 8 ? e.from : (k * 5) % n;  // eight self-loops, then parallel and crossing edges
    e.actions.assign(1 + k % 4, 0);
    e.effective_joints = k % 2 ? long_joints : std::vector<int>{0};
    a.edges.push_back(e);
  }
  const std::vector<Point2> same(n, Point2{0, 0});
  const std::string title = mocap::figure_title(take.motion);
  int unplaced = -1;
  const mocap::FatGraphLayout g =
      mocap::fat_graph_figure_layout(take.motion, a, same, title, &unplaced);
  const double W = mocap::kFatGraphW, H = mocap::kFatGraphH;

  SECTION("Should collide when nodes and labels stay at their anchors") {
    // The picture without the passes: nodes where the PCA put them, labels at their anchors.
    std::vector<Disc> naive_nodes = fat_discs(g);
    for (Disc& d : naive_nodes) d.c = {W / 2, H / 2 + 20};
    std::vector<Rect> naive_labels;
    for (const PlacedLabel& l : g.labels) {
      if (l.kind == mocap::LabelKind::kCaption) {
        naive_labels.push_back(l.box);
        continue;
      }
      const double w = l.box.x1 - l.box.x0, h = l.box.y1 - l.box.y0;
      const Point2 at = l.kind == mocap::LabelKind::kNode ? naive_nodes[l.id].c : l.anchor;
      naive_labels.push_back({at.x - w / 2, at.y - h / 2, at.x + w / 2, at.y + h / 2});
    }
    const Overlaps o = count_overlaps(naive_nodes, naive_labels, W, H);
    CHECK(o.node_node > 0);
    CHECK(o.label_node > 0);
    CHECK(o.label_label > 0);
  }
  SECTION("Should leave no overlap after the passes") {
    // The figure to look at: build/test_boxing_figures/crowded_fat_graph.png.
    const std::string dir = std::string(CROWDCTL_BINARY_DIR) + "/test_boxing_figures";
    std::filesystem::create_directories(dir);
    std::vector<mocap::FigurePaths> f;
    // write_boxing_figures lays the nodes out by PCA of their (here identical) mean postures.
    CHECK(mocap::write_boxing_figures({&take.motion}, {&a}, {dir + "/crowded"}, &f));
    check_label_set(g.labels, a.nodes.size(), a.edges.size());
    const Overlaps o = count_overlaps(fat_discs(g), boxes(g.labels), W, H);
    INFO("node-node " << o.node_node << ", label-node " << o.label_node << ", label-label "
                      << o.label_label << ", off canvas " << o.off_canvas);
    CHECK(o.total() == 0);
    CHECK(unplaced == 0);
  }
  SECTION("Should keep the action graph of many groups uncluttered too") {
    const int groups = 14;
    a.groups.assign(groups, mocap::ActionGroup());
    Eigen::MatrixXi counts = Eigen::MatrixXi::Zero(groups, groups);
    for (int i = 0; i < groups; ++i) {
      a.groups[i].actions.assign(1 + (i * 7) % 5, 0);
      a.groups[i].effective_joints = i % 2 ? long_joints : std::vector<int>{0};
      counts(i, (i + 1) % groups) = 2;
      counts(i, (i + 5) % groups) = 1;
      counts(i, i) = i % 3 == 0 ? 3 : 0;
    }
    a.counts = counts;
    a.strategy = mocap::strategy_index(counts);
    int bad = -1;
    const mocap::ActionGraphLayout ag =
        mocap::action_graph_figure_layout(take.motion, a, title, &bad);
    check_label_set(ag.labels, groups, ag.arcs.size());
    const Overlaps o = count_overlaps(action_discs(ag), boxes(ag.labels), mocap::kActionGraphW,
                                      mocap::kActionGraphH);
    INFO("node-node " << o.node_node << ", label-node " << o.label_node << ", label-label "
                      << o.label_label << ", off canvas " << o.off_canvas);
    CHECK(o.total() == 0);
    CHECK(bad == 0);
  }
}

TEST_CASE("Figure layout: the synthetic takes' figures have no overlaps", "[boxing][layout]") {
  using K = mocap::SynthKind;
  // One stance with four self-loops; two stances with parallel edges both ways.
  const std::vector<std::vector<K>> scripts = {
      {K::kJabLeft, K::kStep, K::kJabLeft, K::kCombo, K::kJabLeft, K::kStep, K::kCombo, K::kJabLeft,
       K::kStep, K::kCombo, K::kCrossRight},
      {K::kJabLeft, K::kCrossRight, K::kCrouch, K::kJabLeft, K::kCrossRight, K::kJabLeft, K::kRise,
       K::kJabLeft, K::kCrouch, K::kCrossRight, K::kRise, K::kJabLeft}};
  for (size_t s = 0; s < scripts.size(); ++s) {
    INFO("script " << s);
    const mocap::SynthTake take = mocap::make_synthetic_take(scripts[s]);
    mocap::BoxingOptions o;
    o.posture_threshold = 1.5;  // rad: separates the two stances (see test_boxing.cpp)
    mocap::BoxingAnalysis a;
    REQUIRE(mocap::analyze_boxing(take.motion, o, &a));
    const auto layouts = mocap::fat_node_layouts({&take.motion}, {&a});
    const std::string title = mocap::figure_title(take.motion);
    int bad = -1;
    const mocap::FatGraphLayout g =
        mocap::fat_graph_figure_layout(take.motion, a, layouts[0], title, &bad);
    check_label_set(g.labels, a.nodes.size(), a.edges.size());
    CHECK(count_overlaps(fat_discs(g), boxes(g.labels), mocap::kFatGraphW, mocap::kFatGraphH)
              .total() == 0);
    CHECK(bad == 0);
    const mocap::ActionGraphLayout ag =
        mocap::action_graph_figure_layout(take.motion, a, title, &bad);
    check_label_set(ag.labels, a.groups.size(), ag.arcs.size());
    CHECK(count_overlaps(action_discs(ag), boxes(ag.labels), mocap::kActionGraphW,
                         mocap::kActionGraphH)
              .total() == 0);
    CHECK(bad == 0);
  }
}

TEST_CASE("Figure layout real data: no overlaps in the figures of every real boxing take",
          "[boxing][layout][real]") {
  REQUIRE_REAL_DATA(dir);
  std::vector<std::string> paths;
  for (const auto& f : std::filesystem::recursive_directory_iterator(dir + "/boxing"))
    if (f.is_regular_file() && f.path().extension() == ".bvh") paths.push_back(f.path().string());
  std::sort(paths.begin(), paths.end());
  REQUIRE(paths.size() >= 4);  // Boxing_Toes and the three Bandai Namco takes
  std::vector<mocap::Motion> motions(paths.size());
  std::vector<mocap::BoxingAnalysis> analyses(paths.size());
  std::vector<const mocap::Motion*> mp;
  std::vector<const mocap::BoxingAnalysis*> ap;
  for (size_t i = 0; i < paths.size(); ++i) {
    INFO(paths[i]);
    REQUIRE(mocap::load_bvh(paths[i], &motions[i]));
    REQUIRE(mocap::analyze_boxing(motions[i], {}, &analyses[i]));
    mp.push_back(&motions[i]);
    ap.push_back(&analyses[i]);
  }
  // As `crowdctl boxing analyze` does: all takes in one call share the PCA layout.
  const auto layouts = mocap::fat_node_layouts(mp, ap);
  for (size_t i = 0; i < paths.size(); ++i) {
    INFO(paths[i]);
    const std::string title = mocap::figure_title(motions[i]);
    int bad = -1;
    const mocap::FatGraphLayout g =
        mocap::fat_graph_figure_layout(motions[i], analyses[i], layouts[i], title, &bad);
    check_label_set(g.labels, analyses[i].nodes.size(), analyses[i].edges.size());
    Overlaps o =
        count_overlaps(fat_discs(g), boxes(g.labels), mocap::kFatGraphW, mocap::kFatGraphH);
    INFO("Fat Graph: node-node " << o.node_node << ", label-node " << o.label_node
                                 << ", label-label " << o.label_label << ", off canvas "
                                 << o.off_canvas);
    CHECK(o.total() == 0);
    CHECK(bad == 0);
    const mocap::ActionGraphLayout ag =
        mocap::action_graph_figure_layout(motions[i], analyses[i], title, &bad);
    check_label_set(ag.labels, analyses[i].groups.size(), ag.arcs.size());
    o = count_overlaps(action_discs(ag), boxes(ag.labels), mocap::kActionGraphW,
                       mocap::kActionGraphH);
    INFO("action graph: node-node " << o.node_node << ", label-node " << o.label_node
                                    << ", label-label " << o.label_label << ", off canvas "
                                    << o.off_canvas);
    CHECK(o.total() == 0);
    CHECK(bad == 0);
  }
}
