// viewer.cpp - see viewer.h.
//
// The layout, relaxation and greedy bending copy mocap/src/figures.cpp (whose helpers are
// private to that file), so the viewer shows the same picture as the cairo Fat Graph figure.
// [SECTION] Takes
// [SECTION] Graph geometry
// [SECTION] Selection and playback
// [SECTION] Report
#include "viewer.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

namespace boxing_viewer {
namespace {
constexpr double kPi = 3.14159265358979323846;

P2 bezier2(P2 a, P2 c, P2 b, double t) {
  const double u = 1 - t;
  return {u * u * a.x + 2 * u * t * c.x + t * t * b.x, u * u * a.y + 2 * u * t * c.y + t * t * b.y};
}
P2 bezier3(P2 a, P2 c1, P2 c2, P2 b, double t) {
  const double u = 1 - t;
  return {u * u * u * a.x + 3 * u * u * t * c1.x + 3 * u * t * t * c2.x + t * t * t * b.x,
          u * u * u * a.y + 3 * u * u * t * c1.y + 3 * u * t * t * c2.y + t * t * t * b.y};
}

/// 2-D PCA of posture vectors, normalised to [-1, 1] (figures.cpp's pca2).
std::vector<P2> pca2(const std::vector<Eigen::VectorXd>& v) {
  std::vector<P2> out(v.size());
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

/// Pushes points apart to at least min_d (figures.cpp's spread).
void spread(std::vector<P2>* pts, double min_d) {
  for (int it = 0; it < 60; ++it) {
    bool moved = false;
    for (size_t i = 0; i < pts->size(); ++i)
      for (size_t j = i + 1; j < pts->size(); ++j) {
        P2& a = (*pts)[i];
        P2& b = (*pts)[j];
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

double seg_dist(P2 p, P2 a, P2 b) {
  const double vx = b.x - a.x, vy = b.y - a.y, L2 = vx * vx + vy * vy;
  double t = L2 > 0 ? ((p.x - a.x) * vx + (p.y - a.y) * vy) / L2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(p.x - (a.x + t * vx), p.y - (a.y + t * vy));
}
}  // namespace

// [SECTION] Takes

mocap::Status load_takes(const std::vector<std::string>& files, const mocap::BoxingOptions& options,
                         std::vector<Take>* out) {
  out->clear();
  out->resize(files.size());
  for (size_t i = 0; i < files.size(); ++i) {
    Take& t = (*out)[i];
    t.file = files[i];
    std::fprintf(stderr, "[%zu/%zu] %s: loading\n", i + 1, files.size(), files[i].c_str());
    if (mocap::Status s = mocap::load_bvh(files[i], &t.motion); !s) return s;
    for (const auto& w : t.motion.warnings) std::fprintf(stderr, "  warning: %s\n", w.c_str());
    std::fprintf(stderr, "[%zu/%zu] %s: analysing %d frames\n", i + 1, files.size(),
                 files[i].c_str(), t.motion.num_frames);
    if (mocap::Status s = mocap::analyze_boxing(t.motion, options, &t.analysis); !s)
      return mocap::Status::Error(files[i] + ": " + s.message());
    t.positions = mocap::compute_positions(t.motion);
  }
  // One shared PCA layout per skeleton (identical joint names), as write_boxing_figures.
  std::map<std::string, std::vector<size_t>> groups;
  for (size_t i = 0; i < out->size(); ++i) {
    std::string key;
    for (const mocap::Joint& j : (*out)[i].motion.skeleton.joints) key += j.name + "|";
    groups[key].push_back(i);
  }
  for (const auto& [key, takes] : groups) {
    std::vector<Eigen::VectorXd> vecs;
    std::vector<std::pair<size_t, size_t>> owner;
    for (size_t t : takes)
      for (size_t k = 0; k < (*out)[t].analysis.nodes.size(); ++k) {
        vecs.push_back(mocap::posture_vector((*out)[t].analysis.nodes[k].mean));
        owner.push_back({t, k});
      }
    std::vector<P2> xy = pca2(vecs);
    for (size_t t : takes) (*out)[t].layout.resize((*out)[t].analysis.nodes.size());
    for (size_t i = 0; i < xy.size(); ++i) (*out)[owner[i].first].layout[owner[i].second] = xy[i];
    for (size_t t : takes) {
      spread(&(*out)[t].layout, 0.32);
      for (auto& p : (*out)[t].layout) p = {std::clamp(p.x, -1.0, 1.0), std::clamp(p.y, -1.0, 1.0)};
    }
  }
  return mocap::Status::Ok();
}

// [SECTION] Graph geometry

FatGraphGeometry fat_graph_geometry(const Take& t) {
  const mocap::BoxingAnalysis& a = t.analysis;
  FatGraphGeometry g;
  const double W = kFigW, H = kFigH, margin = 175;
  g.node_px.resize(a.nodes.size());
  g.node_size.resize(a.nodes.size());
  int max_members = 1;
  for (const auto& nd : a.nodes)
    max_members = std::max(max_members, static_cast<int>(nd.postures.size()));
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    g.node_px[i] = {W / 2.0 + t.layout[i].x * (W / 2.0 - margin),
                    H / 2.0 + 20 - t.layout[i].y * (H / 2.0 - margin)};
    g.node_size[i] =
        40 + 50 * std::sqrt(static_cast<double>(a.nodes[i].postures.size()) / max_members);
  }
  std::vector<P2> occupied(g.node_px.begin(), g.node_px.end());
  auto density = [&](P2 q) {
    double d = 0;
    for (const P2& o : occupied)
      d += 1.0 / (std::pow(q.x - o.x, 2) + std::pow(q.y - o.y, 2) + 400.0);
    if (q.x < 20 || q.x > W - 20 || q.y < 60 || q.y > H - 20) d += 1.0;
    return d;
  };
  std::vector<int> order(a.edges.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(),
            [&](int x, int y) { return a.edges[x].actions.size() > a.edges[y].actions.size(); });
  std::map<std::pair<int, int>, int> pair_count;
  g.edges.resize(a.edges.size());
  for (int ei : order) {
    const mocap::FatEdge& e = a.edges[ei];
    EdgeCurve& c = g.edges[ei];
    c.thickness = std::min(1.0 + 1.6 * static_cast<double>(e.actions.size()), 24.0);
    if (e.from != e.to) {
      const P2 A = g.node_px[e.from], B = g.node_px[e.to];
      const double dx = B.x - A.x, dy = B.y - A.y, L = std::max(1e-6, std::hypot(dx, dy));
      const P2 nrm{-dy / L, dx / L};
      const int k = pair_count[{std::min(e.from, e.to), std::max(e.from, e.to)}]++;
      const double bend = (0.18 + 0.12 * k) * L;
      const P2 mid{(A.x + B.x) / 2, (A.y + B.y) / 2};
      const P2 c1{mid.x + nrm.x * bend, mid.y + nrm.y * bend},
          c2{mid.x - nrm.x * bend, mid.y - nrm.y * bend};
      const P2 ctl = density(bezier2(A, c1, B, 0.5)) <= density(bezier2(A, c2, B, 0.5)) ? c1 : c2;
      for (int s = 0; s <= 40; ++s) c.pts.push_back(bezier2(A, ctl, B, s / 40.0));
    } else {
      const P2 A = g.node_px[e.from];
      const double R = g.node_size[e.from] * 1.6 + 18 * pair_count[{e.from, e.from}]++;
      double best_ang = 0, best_d = 1e18;
      for (int s = 0; s < 16; ++s) {
        const double ang = s * 2 * kPi / 16;
        const double d = density({A.x + R * std::cos(ang), A.y + R * std::sin(ang)});
        if (d < best_d) best_d = d, best_ang = ang;
      }
      const P2 c1{A.x + 1.3 * R * std::cos(best_ang - 0.45),
                  A.y + 1.3 * R * std::sin(best_ang - 0.45)};
      const P2 c2{A.x + 1.3 * R * std::cos(best_ang + 0.45),
                  A.y + 1.3 * R * std::sin(best_ang + 0.45)};
      for (int s = 0; s <= 40; ++s) c.pts.push_back(bezier3(A, c1, c2, A, s / 40.0));
    }
    occupied.push_back(c.pts[20]);
    occupied.push_back(c.pts[10]);
    occupied.push_back(c.pts[30]);
  }
  return g;
}

ActionGraphGeometry action_graph_geometry(const Take& t) {
  const mocap::BoxingAnalysis& a = t.analysis;
  ActionGraphGeometry g;
  const double W = kActW, H = kActH;
  const int n = static_cast<int>(a.groups.size());
  const double R = std::min(W, H) * 0.32;
  int maxm = 1;
  for (const auto& gr : a.groups) maxm = std::max(maxm, static_cast<int>(gr.actions.size()));
  for (int i = 0; i < n; ++i) {
    const double ang = -kPi / 2 + 2 * kPi * i / std::max(1, n);
    g.node_px.push_back({W / 2.0 + (n > 1 ? R * std::cos(ang) : 0),
                         H / 2.0 + 25 + (n > 1 ? R * std::sin(ang) : 0)});
    g.radius.push_back(18 + 22 * std::sqrt(static_cast<double>(a.groups[i].actions.size()) / maxm));
  }
  const Eigen::MatrixXd& T = a.strategy.transitions;
  const P2 centre{W / 2.0, H / 2.0 + 25};
  for (int i = 0; i < n && i < T.rows(); ++i)
    for (int j = 0; j < n && j < T.cols(); ++j) {
      if (T(i, j) <= 0) continue;
      ActionGraphGeometry::Arc arc;
      arc.from = i;
      arc.to = j;
      arc.p = T(i, j);
      if (i != j) {
        const P2 A = g.node_px[i], B = g.node_px[j];
        const double dx = B.x - A.x, dy = B.y - A.y, L = std::max(1e-6, std::hypot(dx, dy));
        const P2 ctl{(A.x + B.x) / 2 - dy / L * 0.15 * L, (A.y + B.y) / 2 + dx / L * 0.15 * L};
        for (int s = 0; s <= 40; ++s) arc.pts.push_back(bezier2(A, ctl, B, s / 40.0));
      } else {
        const P2 A = g.node_px[i];
        double ang = std::atan2(A.y - centre.y, A.x - centre.x);
        if (n == 1) ang = -kPi / 2;
        const double r = g.radius[i] * 2.6;
        const P2 c1{A.x + r * std::cos(ang - 0.5), A.y + r * std::sin(ang - 0.5)};
        const P2 c2{A.x + r * std::cos(ang + 0.5), A.y + r * std::sin(ang + 0.5)};
        for (int s = 0; s <= 40; ++s) arc.pts.push_back(bezier3(A, c1, c2, A, s / 40.0));
      }
      g.arcs.push_back(std::move(arc));
    }
  return g;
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
    for (size_t i = 1; i < pts.size(); ++i) d = std::min(d, seg_dist(q, pts[i - 1], pts[i]));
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
