// graph_layout.cpp - see graph_layout.h.
//
// [SECTION] Curve helpers
// [SECTION] Label placement
// [SECTION] Fat Graph
// [SECTION] Action-based graph
#include "mocap/graph_layout.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <string>

namespace mocap {

namespace {
constexpr double kPi = 3.14159265358979323846;

/// Pushes discs (radius = scale * size[i]) apart until no two are closer than the sum of their
/// radii plus `gap` px, keeping each inside [0, W] x [top, H] with a 10 px margin (up to 400
/// sweeps; each sweep moves both discs of a close pair by half the shortfall, then clamps).
void separate_discs(std::vector<Point2>* c, const std::vector<double>& size, double scale,
                    double gap, double W, double H, double top) {
  const size_t n = c->size();
  auto clamp_in = [&](size_t i) {
    const double r = scale * size[i] + 10;
    Point2& p = (*c)[i];
    p.x = std::clamp(p.x, std::min(r, W / 2), std::max(W - r, W / 2));
    p.y = std::clamp(p.y, std::min(top + r, (top + H) / 2), std::max(H - r, (top + H) / 2));
  };
  for (size_t i = 0; i < n; ++i) clamp_in(i);
  for (int it = 0; it < 400; ++it) {
    bool moved = false;
    for (size_t i = 0; i < n; ++i)
      for (size_t j = i + 1; j < n; ++j) {
        Point2& a = (*c)[i];
        Point2& b = (*c)[j];
        const double need = scale * (size[i] + size[j]) + gap;
        double dx = b.x - a.x, dy = b.y - a.y, d = std::hypot(dx, dy);
        if (d >= need) continue;
        if (d < 1e-9) dx = std::cos(double(i + j)), dy = std::sin(double(i + j)), d = 1;
        const double push = 0.5 * (need - d) / d * 1.001;
        a.x -= dx * push, a.y -= dy * push, b.x += dx * push, b.y += dy * push;
        moved = true;
      }
    for (size_t i = 0; i < n; ++i) clamp_in(i);
    if (!moved) break;
  }
}
}  // namespace

// [SECTION] Curve helpers

Point2 bezier2(Point2 a, Point2 c, Point2 b, double t) {
  const double u = 1 - t;
  return {u * u * a.x + 2 * u * t * c.x + t * t * b.x, u * u * a.y + 2 * u * t * c.y + t * t * b.y};
}

Point2 bezier3(Point2 a, Point2 c1, Point2 c2, Point2 b, double t) {
  const double u = 1 - t;
  return {u * u * u * a.x + 3 * u * u * t * c1.x + 3 * u * t * t * c2.x + t * t * t * b.x,
          u * u * u * a.y + 3 * u * u * t * c1.y + 3 * u * t * t * c2.y + t * t * t * b.y};
}

double seg_dist(Point2 p, Point2 a, Point2 b) {
  const double vx = b.x - a.x, vy = b.y - a.y, L2 = vx * vx + vy * vy;
  double t = L2 > 0 ? ((p.x - a.x) * vx + (p.y - a.y) * vy) / L2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(p.x - (a.x + t * vx), p.y - (a.y + t * vy));
}

std::vector<Point2> pca2(const std::vector<Eigen::VectorXd>& v) {
  std::vector<Point2> out(v.size());
  if (v.empty()) return out;
  const int d = static_cast<int>(v[0].size());
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(d);
  for (const auto& x : v) mean += x;
  mean /= static_cast<double>(v.size());
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(d, d);
  for (const auto& x : v) cov += (x - mean) * (x - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(cov);
  const Eigen::VectorXd e1 = es.eigenvectors().col(d - 1);
  const Eigen::VectorXd e2 =
      d >= 2 ? Eigen::VectorXd(es.eigenvectors().col(d - 2)) : Eigen::VectorXd::Zero(d);
  double m = 1e-9;
  for (size_t i = 0; i < v.size(); ++i) {
    out[i] = {(v[i] - mean).dot(e1), (v[i] - mean).dot(e2)};
    m = std::max({m, std::abs(out[i].x), std::abs(out[i].y)});
  }
  for (auto& p : out) p = {p.x / m, p.y / m};
  return out;
}

void spread(std::vector<Point2>* pts, double min_d) {
  for (int it = 0; it < 60; ++it) {
    bool moved = false;
    for (size_t i = 0; i < pts->size(); ++i)
      for (size_t j = i + 1; j < pts->size(); ++j) {
        Point2& a = (*pts)[i];
        Point2& b = (*pts)[j];
        double dx = b.x - a.x, dy = b.y - a.y, d = std::hypot(dx, dy);
        if (d >= min_d) continue;
        if (d < 1e-9) dx = std::cos(i + j), dy = std::sin(i + j), d = 1;
        const double push = 0.5 * (min_d - d) / d;
        a.x -= dx * push, a.y -= dy * push, b.x += dx * push, b.y += dy * push;
        moved = true;
      }
    if (!moved) break;
  }
}

std::string joints_label(const Skeleton& sk, const std::vector<int>& js) {
  std::string s;
  for (size_t i = 0; i < js.size(); ++i) {
    if (i) s += "+";
    s += js[i] >= 0 && js[i] < sk.size() ? sk.joints[js[i]].name : "?";
  }
  return s;
}

std::vector<Segment2> stick_figure_segments(const Skeleton& sk, const PostureModel& pm,
                                            const Posture& p, double scale_to_m, Point2 centre,
                                            double height_px, double height_m) {
  std::vector<Segment2> out;
  if (pm.joints.empty()) return out;
  const std::vector<Eigen::Vector3d> pos = posture_positions(sk, pm, p, scale_to_m);
  std::vector<uint8_t> in(sk.size(), 0);  // joints under the model's root
  in[pm.joints[0]] = 1;
  double ymin = 1e9, ymax = -1e9;
  for (int j = pm.joints[0]; j < sk.size(); ++j) {
    if (j != pm.joints[0]) {
      const int par = sk.joints[j].parent;
      if (par < 0 || !in[par]) continue;
      in[j] = 1;
    }
    ymin = std::min(ymin, pos[j].y());
    ymax = std::max(ymax, pos[j].y());
  }
  const double k = height_px / std::max(1e-6, height_m);
  const double ymid = 0.5 * (ymin + ymax);
  auto at = [&](int j) -> Point2 {
    return {centre.x + k * pos[j].x(), centre.y - k * (pos[j].y() - ymid)};
  };
  for (int j = pm.joints[0] + 1; j < sk.size(); ++j) {
    if (!in[j]) continue;
    out.push_back({at(sk.joints[j].parent), at(j)});
  }
  return out;
}

// [SECTION] Label placement

bool rects_overlap(const Rect& a, const Rect& b) {
  return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
}

bool disc_rect_overlap(Point2 c, double r, const Rect& b) {
  const double qx = std::clamp(c.x, b.x0, b.x1), qy = std::clamp(c.y, b.y0, b.y1);
  return std::hypot(c.x - qx, c.y - qy) < r;
}

TextExtent approx_text_extent(const std::string& text, double size_px, bool bold) {
  const double em = size_px * (bold ? 0.62 : 0.58);
  return {em * static_cast<double>(text.size()), 0.95 * size_px, 0, -0.75 * size_px};
}

namespace {

/// Label of `text` whose padded box has its centre at c.
void set_box(PlacedLabel* l, const TextExtent& e, Point2 c) {
  l->box = {c.x - e.w / 2 - kLabelPad, c.y - e.h / 2 - kLabelPad, c.x + e.w / 2 + kLabelPad,
            c.y + e.h / 2 + kLabelPad};
  l->baseline = {l->box.x0 + kLabelPad - e.bx, l->box.y0 + kLabelPad - e.by};
}

double rect_point_dist(const Rect& b, Point2 p) {
  const double qx = std::clamp(p.x, b.x0, b.x1), qy = std::clamp(p.y, b.y0, b.y1);
  return std::hypot(p.x - qx, p.y - qy);
}

}  // namespace

PlacedLabel caption_label(const std::string& text, double size, bool bold, double x, double y,
                          const TextMeasure& measure) {
  PlacedLabel l;
  l.kind = LabelKind::kCaption;
  l.text = text;
  l.size = size;
  l.bold = bold;
  l.anchor = l.baseline = {x, y};
  const TextExtent e = measure(text, size, bold);
  l.box = {x + e.bx - kLabelPad, y + e.by - kLabelPad, x + e.bx + e.w + kLabelPad,
           y + e.by + e.h + kLabelPad};
  return l;
}

int place_labels(std::vector<PlacedLabel>* labels, const std::vector<PlacedLabel>& fixed,
                 const LabelObstacles& ob, double W, double H, const TextMeasure& measure) {
  std::vector<Rect> placed;
  for (const PlacedLabel& f : fixed) placed.push_back(f.box);
  int unplaced = 0;
  for (PlacedLabel& l : *labels) {
    const TextExtent e = measure(l.text, l.size, l.bold);
    const double hw = e.w / 2 + kLabelPad, hh = e.h / 2 + kLabelPad;
    auto cost_at = [&](Point2 c, int* hard) {
      const Rect b{c.x - hw, c.y - hh, c.x + hw, c.y + hh};
      int h = 0;
      if (b.x0 < 2 || b.y0 < 2 || b.x1 > W - 2 || b.y1 > H - 2) ++h;
      for (size_t i = 0; i < ob.disc_c.size(); ++i)
        h += disc_rect_overlap(ob.disc_c[i], ob.disc_r[i], b);
      for (const Rect& r : placed) h += rects_overlap(r, b);
      double soft = 0;
      for (size_t i = 0; i < ob.soft_c.size(); ++i)
        soft += 40.0 * disc_rect_overlap(ob.soft_c[i], ob.soft_r[i], b);
      for (const auto& curve : ob.curves)
        for (size_t k = 0; k + 1 < curve.size(); ++k) {
          // Segment midpoints and ends within 3 px of the box.
          const Point2 m{(curve[k].x + curve[k + 1].x) / 2, (curve[k].y + curve[k + 1].y) / 2};
          if (rect_point_dist(b, curve[k]) < 3 || rect_point_dist(b, m) < 3) soft += 8.0;
        }
      soft += 0.3 * std::max(0.0, rect_point_dist(b, l.anchor) - l.anchor_r);
      *hard = h;
      return soft;
    };
    // Rings of candidates around the anchor: ring k at gap 3 + 10 k px from what it labels,
    // directions from `prefer` alternately to either side.
    int best_hard = 1 << 30;
    double best_soft = 1e300;
    Point2 best_c = l.anchor;
    const double max_gap = std::hypot(W, H);
    for (int k = 0;; ++k) {
      const double gap = 3 + 10.0 * k;
      if (gap > max_gap) break;
      if (best_hard == 0 && 0.3 * gap > best_soft) break;  // further rings cannot win
      const int nd = 16 + 4 * k;
      for (int s = 0; s < nd; ++s) {
        const int side = (s + 1) / 2 * (s % 2 ? 1 : -1);
        const double ang = l.prefer + side * 2 * kPi / nd;
        const double dx = std::cos(ang), dy = std::sin(ang);
        const double support = std::abs(dx) * hw + std::abs(dy) * hh;  // box half-extent along d
        const double d = l.anchor_r + gap + support;
        const Point2 c{l.anchor.x + dx * d, l.anchor.y + dy * d};
        int hard = 0;
        const double soft = cost_at(c, &hard);
        // Ties (within rounding) go to the earlier, more preferred direction.
        if (hard < best_hard || (hard == best_hard && soft < best_soft - 1e-6))
          best_hard = hard, best_soft = soft, best_c = c;
      }
    }
    set_box(&l, e, best_c);
    l.leader = rect_point_dist(l.box, l.anchor) - l.anchor_r > kLeaderDistance;
    if (best_hard > 0) ++unplaced;
    placed.push_back(l.box);
  }
  return unplaced;
}

// [SECTION] Fat Graph

std::vector<std::vector<Point2>> fat_node_layouts(
    const std::vector<const Motion*>& motions, const std::vector<const BoxingAnalysis*>& analyses) {
  // Programmer error: pass one analysis per motion.
  assert(motions.size() == analyses.size());
  std::map<std::string, std::vector<size_t>> groups;  // skeleton (joint names) -> takes
  for (size_t i = 0; i < motions.size(); ++i) {
    std::string key;
    for (const Joint& j : motions[i]->skeleton.joints) key += j.name + "|";
    groups[key].push_back(i);
  }
  std::vector<std::vector<Point2>> layouts(motions.size());
  for (const auto& [key, takes] : groups) {
    std::vector<Eigen::VectorXd> vecs;
    std::vector<std::pair<size_t, size_t>> owner;
    for (size_t t : takes)
      for (size_t k = 0; k < analyses[t]->nodes.size(); ++k) {
        vecs.push_back(posture_vector(analyses[t]->nodes[k].mean));
        owner.push_back({t, k});
      }
    const std::vector<Point2> xy = pca2(vecs);
    for (size_t t : takes) layouts[t].resize(analyses[t]->nodes.size());
    for (size_t i = 0; i < xy.size(); ++i) layouts[owner[i].first][owner[i].second] = xy[i];
    // Spread per take so node figures do not overlap, then keep inside.
    for (size_t t : takes) {
      spread(&layouts[t], 0.32);
      for (auto& p : layouts[t]) p = {std::clamp(p.x, -1.0, 1.0), std::clamp(p.y, -1.0, 1.0)};
    }
  }
  return layouts;
}

FatGraphLayout fat_graph_layout(const BoxingAnalysis& a, const std::vector<Point2>& layout,
                                double W, double H) {
  // Programmer error: `layout` must be this analysis's entry of fat_node_layouts.
  assert(layout.size() == a.nodes.size());
  FatGraphLayout g;
  const double margin = 175;
  g.node_px.resize(a.nodes.size());
  g.node_size.resize(a.nodes.size());
  g.node_fatness.resize(a.nodes.size());
  int max_members = 1;
  for (const auto& nd : a.nodes)
    max_members = std::max(max_members, static_cast<int>(nd.postures.size()));
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    g.node_px[i] = {W / 2.0 + layout[i].x * (W / 2.0 - margin),
                    H / 2.0 + 20 - layout[i].y * (H / 2.0 - margin)};
    // The paper's encoding: every node the same size, its body as fat as its membership.
    g.node_size[i] = kFatNodeSize;
    g.node_fatness[i] = kFatnessMin + (kFatnessMax - kFatnessMin) *
                                          static_cast<double>(a.nodes[i].postures.size()) /
                                          max_members;
  }
  separate_discs(&g.node_px, g.node_size, 0.62, 28, W, H, 70);
  // Density for the greedy bending choice: nodes and already placed curve points.
  std::vector<Point2> occupied(g.node_px.begin(), g.node_px.end());
  auto density = [&](Point2 q) {
    double d = 0;
    for (const Point2& o : occupied)
      d += 1.0 / (std::pow(q.x - o.x, 2) + std::pow(q.y - o.y, 2) + 400.0);
    if (q.x < 20 || q.x > W - 20 || q.y < 60 || q.y > H - 20) d += 1.0;  // leaving the canvas
    return d;
  };
  // Edges, heaviest first.
  std::vector<int>& order = g.order;
  order.resize(a.edges.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(),
            [&](int x, int y) { return a.edges[x].actions.size() > a.edges[y].actions.size(); });
  std::map<std::pair<int, int>, int> pair_count;
  g.edges.resize(a.edges.size());
  const int last = kCurvePoints - 1;
  for (int ei : order) {
    const FatEdge& e = a.edges[ei];
    FatEdgeCurve& c = g.edges[ei];
    c.thickness = std::min(1.0 + 1.6 * static_cast<double>(e.actions.size()), 24.0);
    if (e.from != e.to) {
      const Point2 A = g.node_px[e.from], B = g.node_px[e.to];
      const double dx = B.x - A.x, dy = B.y - A.y, L = std::max(1e-6, std::hypot(dx, dy));
      const Point2 nrm{-dy / L, dx / L};
      const int k = pair_count[{std::min(e.from, e.to), std::max(e.from, e.to)}]++;
      const double bend = (0.18 + 0.12 * k) * L;
      const Point2 mid{(A.x + B.x) / 2, (A.y + B.y) / 2};
      const Point2 c1{mid.x + nrm.x * bend, mid.y + nrm.y * bend},
          c2{mid.x - nrm.x * bend, mid.y - nrm.y * bend};
      const Point2 ctl =
          density(bezier2(A, c1, B, 0.5)) <= density(bezier2(A, c2, B, 0.5)) ? c1 : c2;
      for (int s = 0; s <= last; ++s) c.pts.push_back(bezier2(A, ctl, B, s / double(last)));
    } else {
      const Point2 A = g.node_px[e.from];
      const double R = g.node_size[e.from] * 1.6 + 18 * pair_count[{e.from, e.from}]++;
      double best_ang = 0, best_d = 1e18;
      for (int s = 0; s < 16; ++s) {
        const double ang = s * 2 * kPi / 16;
        const double d = density({A.x + R * std::cos(ang), A.y + R * std::sin(ang)});
        if (d < best_d) best_d = d, best_ang = ang;
      }
      const Point2 c1{A.x + 1.3 * R * std::cos(best_ang - 0.45),
                      A.y + 1.3 * R * std::sin(best_ang - 0.45)};
      const Point2 c2{A.x + 1.3 * R * std::cos(best_ang + 0.45),
                      A.y + 1.3 * R * std::sin(best_ang + 0.45)};
      for (int s = 0; s <= last; ++s) c.pts.push_back(bezier3(A, c1, c2, A, s / double(last)));
    }
    occupied.push_back(c.pts[20]);
    occupied.push_back(c.pts[10]);
    occupied.push_back(c.pts[30]);
  }
  return g;
}

int fat_graph_labels(const Skeleton& sk, const BoxingAnalysis& a,
                     const std::vector<PlacedLabel>& captions, double W, double H,
                     const TextMeasure& measure, FatGraphLayout* g) {
  LabelObstacles ob;
  for (size_t i = 0; i < g->node_px.size(); ++i) {
    ob.disc_c.push_back(g->node_px[i]);
    ob.disc_r.push_back(fat_node_radius(*g, i));
  }
  for (size_t ei = 0; ei < g->edges.size(); ++ei) {
    const FatEdgeCurve& c = g->edges[ei];
    ob.curves.push_back(c.pts);
    const bool several = a.edges[ei].actions.size() >= 2;
    for (int q = 0; q < 5; ++q) {
      if (!several && q != 2) continue;
      ob.soft_c.push_back(c.pts[kLandmarkPoints[q]]);
      ob.soft_r.push_back(kLandmarkRadius);
    }
    ob.soft_c.push_back(c.pts[34]);  // arrow head
    ob.soft_r.push_back(10 + c.thickness);
  }
  std::vector<PlacedLabel> labels;
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    PlacedLabel l;
    l.kind = LabelKind::kNode;
    l.id = static_cast<int>(i);
    char buf[64];
    std::snprintf(buf, sizeof buf, "N%zu (%zu)%s", i, a.nodes[i].postures.size(),
                  a.nodes[i].intentional ? "" : " *");
    l.text = buf;
    l.size = 12;
    l.bold = true;
    l.anchor = g->node_px[i];
    l.anchor_r = fat_node_radius(*g, i);
    l.prefer = kPi / 2;  // below
    labels.push_back(std::move(l));
  }
  for (int ei : g->order) {
    const FatEdge& e = a.edges[ei];
    PlacedLabel l;
    l.kind = LabelKind::kEdge;
    l.id = ei;
    char buf[200];
    std::snprintf(buf, sizeof buf, "E%d x%zu %s", ei, e.actions.size(),
                  joints_label(sk, e.effective_joints).c_str());
    l.text = buf;
    l.size = 11;
    l.anchor = g->edges[ei].pts[20];
    l.anchor_r = kLandmarkRadius;
    l.prefer = -kPi / 4;  // upper right
    labels.push_back(std::move(l));
  }
  const int bad = place_labels(&labels, captions, ob, W, H, measure);
  g->labels = captions;
  g->labels.insert(g->labels.end(), labels.begin(), labels.end());
  return bad;
}

// [SECTION] Action-based graph

std::vector<double> landmark_coordinates(const BoxingAnalysis& a) {
  const size_t n = a.actions.size();
  std::vector<double> c(n, 0.0);
  if (n < 2) return c;
  std::vector<Eigen::VectorXd> v;
  for (const Action& ac : a.actions) {
    const int f = std::clamp(ac.peak_frame, 0, static_cast<int>(a.postures.size()) - 1);
    v.push_back(posture_vector(a.postures[f]));
  }
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(v[0].size());
  for (const auto& x : v) mean += x;
  mean /= static_cast<double>(n);
  Eigen::MatrixXd X(n, mean.size());
  for (size_t i = 0; i < n; ++i) X.row(i) = (v[i] - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(X.transpose() * X);
  const Eigen::VectorXd dir = es.eigenvectors().col(mean.size() - 1);
  double mx = 0;
  for (size_t i = 0; i < n; ++i) {
    c[i] = X.row(i).dot(dir);
    mx = std::max(mx, std::abs(c[i]));
  }
  if (!(mx > 1e-12) || !std::isfinite(mx)) return std::vector<double>(n, 0.0);
  // The axis' sign is arbitrary: fix it so the first action with a non-zero coordinate is < 0.
  double sign = 1;
  for (double x : c)
    if (std::abs(x) > 1e-9 * mx) {
      sign = x < 0 ? 1 : -1;
      break;
    }
  for (double& x : c) x = std::clamp(sign * x / mx, -1.0, 1.0);
  return c;
}

std::vector<EdgeLandmark> edge_landmarks(const BoxingAnalysis& a, const std::vector<double>& coords,
                                         int e) {
  std::vector<EdgeLandmark> out;
  if (e < 0 || e >= static_cast<int>(a.edges.size())) return out;
  std::vector<int> m;
  for (int k : a.edges[e].actions)
    if (k >= 0 && k < static_cast<int>(coords.size())) m.push_back(k);
  std::stable_sort(m.begin(), m.end(), [&](int x, int y) { return coords[x] < coords[y]; });
  std::vector<int> pick;
  if (m.size() <= 5) {
    pick = m;
  } else {
    for (int q = 0; q < 5; ++q)
      pick.push_back(m[static_cast<size_t>(std::lround(q * (m.size() - 1) / 4.0))]);
  }
  // Slots in coordinate order: the wanted slot, pushed right past the previous one, and kept
  // left enough for the ones still to come.
  const int count = static_cast<int>(pick.size());
  int prev = -1;
  for (int i = 0; i < count; ++i) {
    const double c = coords[pick[i]];
    int s = static_cast<int>(std::lround((c + 1) / 2 * 4));
    s = std::clamp(s, prev + 1, 5 - (count - i));
    out.push_back({pick[i], c, s});
    prev = s;
  }
  return out;
}

double layout_stress(const std::vector<std::vector<double>>& d, const std::vector<Point2>& x) {
  double s = 0;
  for (size_t i = 0; i < x.size(); ++i)
    for (size_t j = i + 1; j < x.size(); ++j) {
      const double e = std::hypot(x[i].x - x[j].x, x[i].y - x[j].y) - d[i][j];
      s += e * e / (d[i][j] * d[i][j]);
    }
  return s;
}

std::vector<Point2> stress_layout(const std::vector<std::vector<double>>& d, std::vector<Point2> x,
                                  int iterations) {
  const size_t n = x.size();
  if (n < 2) return x;
  // SMACOF with w_ij = d_ij^-2, solved by the localized update (Gansner et al., Eq. 9): each
  // point moves to the weighted mean of where its neighbours say it should be. Every round
  // does not increase the stress.
  for (int it = 0; it < iterations; ++it) {
    std::vector<Point2> nx(n);
    for (size_t i = 0; i < n; ++i) {
      double wx = 0, wy = 0, ws = 0;
      for (size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        const double dij = d[i][j], w = 1 / (dij * dij);
        const double dx = x[i].x - x[j].x, dy = x[i].y - x[j].y;
        const double len = std::hypot(dx, dy);
        const double k = len > 1e-12 ? dij / len : 0;
        wx += w * (x[j].x + k * dx);
        wy += w * (x[j].y + k * dy);
        ws += w;
      }
      nx[i] = {wx / ws, wy / ws};
    }
    x = std::move(nx);
  }
  return x;
}

ActionGraphLayout action_graph_layout(const BoxingAnalysis& a, double W, double H) {
  ActionGraphLayout g;
  const int n = static_cast<int>(a.groups.size());
  const double R = std::min(W, H) * 0.32;
  int maxm = 1;
  for (const auto& gr : a.groups) maxm = std::max(maxm, static_cast<int>(gr.actions.size()));
  const Eigen::MatrixXd& T = a.strategy.transitions;
  // Target distances: shortest paths over the undirected transition graph.
  double pmax = 0;
  for (int i = 0; i < n && i < T.rows(); ++i)
    for (int j = 0; j < n && j < T.cols(); ++j) pmax = std::max(pmax, T(i, j));
  const double kInf = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> d(n, std::vector<double>(n, kInf));
  for (int i = 0; i < n; ++i) d[i][i] = 0;
  for (int i = 0; i < n && i < T.rows(); ++i)
    for (int j = 0; j < n && j < T.cols(); ++j) {
      const double p = std::max(T(i, j), j < T.rows() && i < T.cols() ? T(j, i) : 0.0);
      if (i == j || !(p > 0)) continue;
      const double len = 1 / std::sqrt(p / pmax);
      d[i][j] = std::min(d[i][j], len);
      d[j][i] = std::min(d[j][i], len);
    }
  for (int k = 0; k < n; ++k)  // Floyd-Warshall: n is the number of action groups (tens)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) d[i][j] = std::min(d[i][j], d[i][k] + d[k][j]);
  double dmax = 1;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (std::isfinite(d[i][j])) dmax = std::max(dmax, d[i][j]);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (i != j && !std::isfinite(d[i][j])) d[i][j] = 2 * dmax;
  std::vector<Point2> start;
  for (int i = 0; i < n; ++i) {
    const double ang = -kPi / 2 + 2 * kPi * i / std::max(1, n);
    start.push_back({dmax * std::cos(ang), dmax * std::sin(ang)});
  }
  const std::vector<Point2> x = stress_layout(d, start, 200);
  // Into the canvas: centred, the larger extent scaled to 2 R.
  double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf;
  for (const Point2& p : x) {
    x0 = std::min(x0, p.x), x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
  }
  const double ext = std::max({x1 - x0, y1 - y0, 1e-9});
  const double k = n > 1 ? 2 * R / ext : 0;
  for (int i = 0; i < n; ++i) {
    g.node_px.push_back(
        {W / 2.0 + k * (x[i].x - (x0 + x1) / 2), H / 2.0 + 25 + k * (x[i].y - (y0 + y1) / 2)});
    g.radius.push_back(18 + 22 * std::sqrt(static_cast<double>(a.groups[i].actions.size()) / maxm));
  }
  separate_discs(&g.node_px, g.radius, 1.0, 24, W, H, 70);
  // When each transition first happens in the take (the arcs' colour: the sequence).
  std::map<std::pair<int, int>, int> first;
  for (size_t q = 0; q + 1 < a.actions.size(); ++q) {
    const int gi = a.actions[q].group, gj = a.actions[q + 1].group;
    if (gi >= 0 && gj >= 0) first.emplace(std::pair{gi, gj}, static_cast<int>(q));
  }
  const int last_pair = static_cast<int>(a.actions.size()) - 2;
  const Point2 centre{W / 2.0, H / 2.0 + 25};
  const int last = kCurvePoints - 1;
  for (int i = 0; i < n && i < T.rows(); ++i)
    for (int j = 0; j < n && j < T.cols(); ++j) {
      if (T(i, j) <= 0) continue;
      ActionGraphLayout::Arc arc;
      arc.from = i;
      arc.to = j;
      arc.p = T(i, j);
      if (auto f = first.find({i, j}); f != first.end()) {
        arc.first = f->second;
        arc.sequence = last_pair > 0 ? static_cast<double>(f->second) / last_pair : 0;
      }
      if (i != j) {
        const Point2 A = g.node_px[i], B = g.node_px[j];
        const double dx = B.x - A.x, dy = B.y - A.y, L = std::max(1e-6, std::hypot(dx, dy));
        const Point2 ctl{(A.x + B.x) / 2 - dy / L * 0.15 * L, (A.y + B.y) / 2 + dx / L * 0.15 * L};
        for (int s = 0; s <= last; ++s) arc.pts.push_back(bezier2(A, ctl, B, s / double(last)));
      } else {
        const Point2 A = g.node_px[i];
        double ang = std::atan2(A.y - centre.y, A.x - centre.x);
        if (n == 1) ang = -kPi / 2;
        const double r = g.radius[i] * 2.6;
        const Point2 c1{A.x + r * std::cos(ang - 0.5), A.y + r * std::sin(ang - 0.5)};
        const Point2 c2{A.x + r * std::cos(ang + 0.5), A.y + r * std::sin(ang + 0.5)};
        for (int s = 0; s <= last; ++s) arc.pts.push_back(bezier3(A, c1, c2, A, s / double(last)));
      }
      g.arcs.push_back(std::move(arc));
    }
  return g;
}

int action_graph_labels(const Skeleton& sk, const BoxingAnalysis& a,
                        const std::vector<PlacedLabel>& captions, double W, double H,
                        const TextMeasure& measure, ActionGraphLayout* g) {
  LabelObstacles ob;
  ob.disc_c = g->node_px;
  ob.disc_r = g->radius;
  for (const auto& arc : g->arcs) ob.curves.push_back(arc.pts);
  std::vector<PlacedLabel> labels;
  const Point2 centre{W / 2.0, H / 2.0 + 25};
  for (size_t i = 0; i < g->node_px.size(); ++i) {
    PlacedLabel l;
    l.kind = LabelKind::kNode;
    l.id = static_cast<int>(i);
    char buf[240];
    std::snprintf(buf, sizeof buf, "G%zu x%zu  %s  out %d  H %.2f b", i, a.groups[i].actions.size(),
                  joints_label(sk, a.groups[i].effective_joints).c_str(),
                  i < a.strategy.out_degree.size() ? a.strategy.out_degree[i] : 0,
                  i < a.strategy.entropy.size() ? a.strategy.entropy[i] : 0.0);
    l.text = buf;
    l.size = 11;
    l.anchor = g->node_px[i];
    l.anchor_r = g->radius[i];
    // Outwards from the circle's centre (self-loops point outwards too, so prefer below/above).
    const double out = std::atan2(l.anchor.y - centre.y, l.anchor.x - centre.x);
    l.prefer = g->node_px.size() > 1 ? (std::sin(out) >= 0 ? kPi / 2 : -kPi / 2) : kPi / 2;
    labels.push_back(std::move(l));
  }
  for (size_t k = 0; k < g->arcs.size(); ++k) {
    PlacedLabel l;
    l.kind = LabelKind::kEdge;
    l.id = static_cast<int>(k);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", g->arcs[k].p);
    l.text = buf;
    l.size = 11;
    l.anchor = g->arcs[k].pts[20];
    l.prefer = -kPi / 4;
    labels.push_back(std::move(l));
  }
  const int bad = place_labels(&labels, captions, ob, W, H, measure);
  g->labels = captions;
  g->labels.insert(g->labels.end(), labels.begin(), labels.end());
  return bad;
}

}  // namespace mocap
