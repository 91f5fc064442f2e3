// play_tool.cpp - see play_tool.h.
#include "play_tool.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>

namespace game {
namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
constexpr double kPreviewPeriod = 0.05;  // s between live-preview queries
constexpr double kBannerTime = 3.0;      // s the answer stays on screen
}  // namespace

PlayTool::PlayTool(World* world, ExampleStore* store, const Camera* cam)
    : world_(world), store_(store), cam_(cam), capture_(cam) {
  capture_.set_begin([this](sim::Vec2 w) {
    // Sub-group control: starting on a squad commands it alone (when there are several).
    start_squads_.clear();
    if (world_->squad_ids().size() > 1) {
      double pick_m = std::max(1.2, 14.0 * cam_->world_per_px());
      int s = world_->squad_at(w, pick_m);
      if (s >= 0) start_squads_ = {s};
    }
    preview_.reset();
    last_preview_t_ = -1e9;
    preview_frame_ = world_->frame_of(world_->agents_of(start_squads_));
    return preview_frame_;
  });
}

void PlayTool::update(double t, int frame) {
  capture_.update(t);
  while (capture_.has_done()) finish_gesture(capture_.take(), frame);
  // Live preview of the partial gesture.
  if (capture_.active() && t - last_preview_t_ >= kPreviewPeriod) {
    last_preview_t_ = t;
    control::Gesture g = capture_.partial();
    size_t samples = 0;
    for (const auto& tr : g.tracks) samples += tr.p.size();
    if (samples >= 3 && g.duration > 0) {
      auto t0 = std::chrono::steady_clock::now();
      control::QueryAnswer a;
      if (store_->answer(g, &a)) preview_ = a;
      preview_ms_ = ms_since(t0);
    }
  }
}

void PlayTool::finish_gesture(CapturedGesture cg, int frame) {
  GestureLogEntry e;
  e.frame_end = frame;
  e.t_start = cg.t_start;
  e.t_end = cg.t_end;
  e.fingers = static_cast<int>(cg.gesture.tracks.size());
  std::vector<int> squads = start_squads_;
  sim::CrowdFrame fr = cg.frame;
  control::Gesture g = std::move(cg.gesture);
  if (squads.empty() && world_->squad_ids().size() > 1) {
    // Not started on a squad: the squads it encloses, together (if not all of them).
    std::vector<int> enc = world_->squads_enclosed(cg.world_points);
    if (!enc.empty() && enc.size() < world_->squad_ids().size()) {
      squads = enc;
      fr = world_->frame_of(world_->agents_of(squads));
      g = capture_.regesture(cg.raw, fr);
    }
  }
  e.squads = squads;
  e.crowd_start = fr;
  std::vector<int> agents = world_->agents_of(squads);
  e.agents = static_cast<int>(agents.size());
  auto t0 = std::chrono::steady_clock::now();
  control::QueryAnswer a;
  sim::Status s = store_->answer(g, &a);
  answer_ms_ = ms_since(t0);
  if (!s) {
    e.status = "error";
    e.message = s.message();
    a = control::QueryAnswer();
  } else {
    e.status = control::answer_status_name(a.status);
    if (!store_->ready()) e.message = store_->last_error();
  }
  last_ = a;
  has_last_ = true;
  last_t_ = cg.t_end;
  last_frame_ = fr;
  preview_.reset();
  if (s && a.status == control::AnswerStatus::Accepted && a.motion.valid() && !agents.empty())
    pending_ = Pending{std::move(agents), std::move(a.motion), log_.size(), squads};
  e.answer = std::move(a);
  e.answer.motion = sim::CrowdMotion();
  log_.push_back(std::move(e));
}

void PlayTool::reset() {
  capture_.finish();
  while (capture_.has_done()) capture_.take();
  pending_.reset();
  preview_.reset();
  start_squads_.clear();
  routes_shown_.clear();
}

void PlayTool::apply_pending(int frame) {
  if (!pending_) return;
  Pending p = std::move(*pending_);
  pending_.reset();
  for (int a : p.agents)
    if (a < 0 || a >= world_->num_agents()) return;  // stale (the scene changed)
  GestureLogEntry& e = log_[p.log_index];
  sim::Status s = world_->sim().command(p.agents, p.motion, params_);
  if (!s) {
    e.message = "command refused: " + s.message();
    return;
  }
  e.frame_command = frame;
  e.groups = p.motion.num_groups();
  e.routes = world_->sim().last_routes();
  // The overlay: these agents now follow this command's groups, not an earlier one's.
  std::vector<char> mine(world_->num_agents(), 0);
  for (int a : p.agents) mine[a] = 1;
  for (RouteShown& rs : routes_shown_)
    rs.agents.erase(
        std::remove_if(rs.agents.begin(), rs.agents.end(),
                       [&](int a) { return a >= 0 && a < int(mine.size()) && mine[a]; }),
        rs.agents.end());
  routes_shown_.erase(std::remove_if(routes_shown_.begin(), routes_shown_.end(),
                                     [](const RouteShown& rs) { return rs.agents.empty(); }),
                      routes_shown_.end());
  const std::vector<int>& grp = world_->sim().agent_groups();
  for (size_t g = 0; g < e.routes.size(); ++g) {
    RouteShown rs;
    rs.info = e.routes[g];
    for (int a : p.agents)
      if (grp[a] == static_cast<int>(g)) rs.agents.push_back(a);
    if (!rs.agents.empty()) routes_shown_.push_back(std::move(rs));
  }
  if (p.motion.num_groups() > 1) world_->sim().squads_from_groups(p.agents);
}

void PlayTool::mark_shown(int step_frame, int frame) {
  for (GestureLogEntry& e : log_)
    if (e.frame_command >= 0 && e.frame_shown < 0 && step_frame >= e.frame_command)
      e.frame_shown = frame;
}

void draw_motion_preview(Renderer& r, const sim::CrowdMotion& m, const sim::CrowdFrame& frame,
                         std::uint8_t alpha) {
  if (m.steps < 1) return;
  const double s2 = frame.spread * frame.spread;
  for (int gi = 0; gi < m.num_groups(); ++gi) {
    const sim::MotionGroup& g = m.groups[gi];
    Rgba col = squad_color(gi + 1);
    std::vector<sim::Vec2> path;
    for (const sim::Gaussian2& st : g.steps) path.push_back(frame.to_world(st.mean));
    r.polyline(path, 2.0f, with_alpha(col, alpha), false);
    const int n = static_cast<int>(g.steps.size());
    const int every = std::max(1, n / 5);
    for (int i = 0; i < n; i += every) {
      const sim::Gaussian2& st = g.steps[i];
      double u = n > 1 ? double(i) / (n - 1) : 1.0;
      auto a = static_cast<std::uint8_t>(alpha * (0.25 + 0.5 * u));
      r.gaussian_ellipse(frame.to_world(st.mean), st.cov.xx * s2, st.cov.xy * s2, st.cov.yy * s2,
                         1.0, with_alpha(col, a / 4), with_alpha(col, a), 1.5f);
    }
    const sim::Gaussian2& last = g.steps.back();
    r.gaussian_ellipse(frame.to_world(last.mean), last.cov.xx * s2, last.cov.xy * s2,
                       last.cov.yy * s2, 1.0, with_alpha(col, alpha / 3), with_alpha(col, alpha),
                       2.5f);
  }
}

void PlayTool::draw(Renderer& r, double t) const {
  if (capture_.active() && preview_ && preview_->status == control::AnswerStatus::Accepted)
    draw_motion_preview(r, preview_->motion, preview_frame_, 200);
  else if (!capture_.active() && has_last_ && last_.status == control::AnswerStatus::Accepted &&
           t - last_t_ < kBannerTime)
    draw_motion_preview(r, last_.motion, last_frame_,
                        static_cast<std::uint8_t>(200 * (1 - (t - last_t_) / kBannerTime)));
  // Finger ink: bright while drawing, fading after release.
  double fade = capture_.active() ? 1.0 : std::max(0.0, 1.0 - (t - capture_.last_end_time()) / 1.5);
  if (fade > 0) {
    for (const auto& [finger, pts] : capture_.ink()) {
      r.polyline(pts, 5.0f, Rgba{255, 255, 255, static_cast<std::uint8_t>(220 * fade)});
      if (!pts.empty())
        r.disc(pts.back(), 9 * cam_->world_per_px(),
               Rgba{255, 230, 120, static_cast<std::uint8_t>(230 * fade)});
    }
  }
}

void PlayTool::draw_routes(Renderer& r, const std::vector<sim::Vec2>& tgt) const {
  const double px = cam_->world_per_px();
  for (const RouteShown& rs : routes_shown_) {
    const std::vector<sim::Vec2>& pts = rs.info.route.points;
    const Rgba col = rs.info.route.reachable ? Rgba{255, 70, 200, 235} : Rgba{255, 60, 40, 235};
    if (pts.size() >= 2) {
      r.polyline(pts, rs.info.routed ? 3.5f : 1.5f, col);
      for (const sim::Vec2& p : pts) r.disc(p, 4 * px, col, 12);
      if (rs.info.route.end_moved || !rs.info.route.reachable) {
        // Where the player asked to go, joined to where the group goes instead.
        r.line(rs.info.route.requested_end, pts.back(), 1.5f, Rgba{255, 255, 255, 200});
        r.disc(rs.info.route.requested_end, 6 * px, Rgba{255, 60, 40, 235}, 16);
      }
    }
    // The formation frame now: the box the agents' targets span, along the route's direction
    // at the point of the route nearest their centre.
    sim::Vec2 c;
    int n = 0;
    for (int a : rs.agents)
      if (a >= 0 && a < static_cast<int>(tgt.size())) {
        c += tgt[a];
        ++n;
      }
    if (n == 0) continue;
    c = c / static_cast<double>(n);
    sim::Vec2 d{1, 0};
    if (pts.size() >= 2) {
      double best = 1e300;
      for (size_t k = 1; k < pts.size(); ++k) {
        const sim::Vec2 ab = pts[k] - pts[k - 1];
        const double l2 = sim::length_sq(ab);
        if (l2 <= 1e-12) continue;
        const double u = std::clamp(sim::dot(c - pts[k - 1], ab) / l2, 0.0, 1.0);
        const double dist = sim::length_sq(c - (pts[k - 1] + ab * u));
        if (dist < best) {
          best = dist;
          d = ab / std::sqrt(l2);
        }
      }
    }
    const sim::Vec2 nrm{-d.y, d.x};
    double a0 = 1e300, a1 = -1e300, b0 = 1e300, b1 = -1e300;
    for (int a : rs.agents) {
      if (a < 0 || a >= static_cast<int>(tgt.size())) continue;
      const sim::Vec2 q = tgt[a] - c;
      a0 = std::min(a0, sim::dot(q, d));
      a1 = std::max(a1, sim::dot(q, d));
      b0 = std::min(b0, sim::dot(q, nrm));
      b1 = std::max(b1, sim::dot(q, nrm));
    }
    const Rgba fc{255, 240, 90, 230};
    r.polyline({c + d * a0 + nrm * b0, c + d * a1 + nrm * b0, c + d * a1 + nrm * b1,
                c + d * a0 + nrm * b1},
               2.0f, fc, true);
    const double ax = std::max(1.0, 0.5 * (a1 - a0) + 0.5);
    r.line(c, c + d * ax, 2.5f, fc);  // the direction of travel
    r.line(c + d * ax, c + d * (ax - 0.6) + nrm * 0.4, 2.5f, fc);
    r.line(c + d * ax, c + d * (ax - 0.6) - nrm * 0.4, 2.5f, fc);
    r.disc(c, 4 * px, fc, 12);
  }
}

std::string route_notes(const std::vector<sim::GroupRouteInfo>& routes, bool* unreachable) {
  *unreachable = false;
  std::string out;
  for (size_t g = 0; g < routes.size(); ++g) {
    const sim::GroupRouteInfo& ri = routes[g];
    if (!ri.route.reachable) *unreachable = true;
    if (ri.note.empty()) continue;
    std::string line = ri.note;
    if (!ri.route.reachable)
      line = "cannot get there: " + line;
    else if (ri.route.end_moved)
      line = "destination moved: " + line;
    if (routes.size() > 1) line = "group " + std::to_string(g + 1) + ": " + line;
    out += (out.empty() ? "" : "\n") + line;
  }
  return out;
}

std::string label_words(const std::string& label) {
  static const std::map<std::string, std::string> dirs = {
      {"e", "east"}, {"ne", "north-east"}, {"n", "north"}, {"nw", "north-west"},
      {"w", "west"}, {"sw", "south-west"}, {"s", "south"}, {"se", "south-east"}};
  static const std::map<std::string, std::string> axes = {{"x", "east-west"},
                                                          {"y", "north-south"},
                                                          {"d1", "north-east to south-west"},
                                                          {"d2", "north-west to south-east"}};
  static const std::map<std::string, std::string> whole = {{"expand", "spread out"},
                                                           {"contract", "close up"},
                                                           {"rotate_cw", "turn clockwise"},
                                                           {"rotate_ccw", "turn counter-clockwise"},
                                                           {"turn_left", "walk and turn left"},
                                                           {"turn_right", "walk and turn right"},
                                                           {"turn_around", "walk and turn back"},
                                                           {"circle", "form a ring"},
                                                           {"scatter", "scatter"},
                                                           {"gather", "gather"},
                                                           {"gap", "open a gap"},
                                                           {"split3_fan", "split in three (fan)"}};
  if (auto it = whole.find(label); it != whole.end()) return it->second;
  const size_t us = label.rfind('_');
  if (us != std::string::npos) {
    const std::string head = label.substr(0, us), tail = label.substr(us + 1);
    auto dir = dirs.find(tail);
    auto axis = axes.find(tail);
    if (dir != dirs.end()) {
      if (head == "move") return "move " + dir->second;
      if (head == "column") return "form a column heading " + dir->second;
      if (head == "wedge") return "form a wedge pointing " + dir->second;
      if (head == "flank") return "flank " + dir->second;
    }
    if (axis != axes.end()) {
      if (head == "split2") return "split in two (" + axis->second + ")";
      if (head == "split3") return "split in three (" + axis->second + ")";
      if (head == "line") return "form a line (" + axis->second + ")";
      if (head == "merge") return "merge (" + axis->second + ")";
    }
  }
  std::string out = label;
  std::replace(out.begin(), out.end(), '_', ' ');
  return out;
}

std::string certainty_words(const GestureLogEntry& e) {
  if (e.status != "accepted") return "";
  if (e.answer.route) return "as drawn";
  return control::confidence_words(e.answer.confidence);
}

std::string PlayTool::banner(double t, bool* bad) const {
  *bad = false;
  if (capture_.active()) {
    if (preview_ && preview_->status == control::AnswerStatus::Accepted) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "drawing... looks like: %s",
                    label_words(preview_->label).c_str());
      return buf;
    }
    return "drawing...";
  }
  if (log_.empty() || t - last_t_ > kBannerTime) return "";
  const GestureLogEntry& e = log_.back();
  char buf[256];
  if (e.status == "accepted") {
    const std::string sure = certainty_words(e);
    if (e.answer.route)
      std::snprintf(buf, sizeof buf, "move along your drag - like no example, walked as drawn");
    else if (sure == "not sure" && !e.answer.runner_up.empty())
      std::snprintf(buf, sizeof buf, "%s - not sure: looked like %s or %s",
                    label_words(e.answer.label).c_str(), label_words(e.answer.label).c_str(),
                    label_words(e.answer.runner_up).c_str());
    else
      std::snprintf(buf, sizeof buf, "%s - %s", label_words(e.answer.label).c_str(), sure.c_str());
  } else if (e.status == "unknown") {
    *bad = true;
    if (e.answer.reason == "tap")
      std::snprintf(buf, sizeof buf,
                    "A tap says nothing - drag from the crowd to move it (see Controls)");
    else if (!store_->ready())
      std::snprintf(buf, sizeof buf, "Not understood (%s) - the crowd does not move",
                    store_->last_error().c_str());
    else if (!e.answer.guess.empty())
      std::snprintf(buf, sizeof buf, "Not understood - the crowd does not move (closest: %s)",
                    label_words(e.answer.guess).c_str());
    else
      std::snprintf(buf, sizeof buf, "Not understood - the crowd does not move");
  } else {
    *bad = true;
    std::snprintf(buf, sizeof buf, "Gesture error: %s", e.message.c_str());
  }
  std::string text = buf;
  bool unreachable = false;
  const std::string notes = route_notes(e.routes, &unreachable);
  if (!notes.empty()) text += "\n" + notes;
  if (unreachable) *bad = true;
  return text;
}

}  // namespace game
