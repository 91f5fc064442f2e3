// designer_tool.cpp - see designer_tool.h.
#include "designer_tool.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "content/library.h"
#include "sim/crowd.h"
#include "sim/motion.h"
#include "ui_util.h"

namespace game {
namespace {
std::string iso_now() {
  std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}
constexpr double kPause = 1.0;  // s of stillness between loops of the clip
}  // namespace

DesignerTool::DesignerTool(ExampleStore* store, Camera* cam)
    : store_(store), cam_(cam), capture_(cam) {
  capture_.set_begin([this](sim::Vec2) { return clip_frame_; });
}

bool DesignerTool::select_clip(const std::string& name) {
  sim::CrowdClip c;
  if (!content::make_clip(name, clip_agents, 1, &c)) {
    status_ = "unknown clip '" + name + "'";
    return false;
  }
  scene_ = nullptr;
  const auto& lib = content::clip_library();
  for (size_t i = 0; i < lib.size(); ++i)
    if (lib[i].name == name) selected_ = static_cast<int>(i);
  show(std::move(c));
  status_ = "watch the clip, then draw the gesture you would use for it";
  return true;
}

bool DesignerTool::select_scene_crowd(const content::Scene& scene, const std::string& name,
                                      int agents) {
  sim::CrowdClip c;
  scene_agents_ = std::clamp(agents, 10, 5000);
  if (sim::Status s = make_scene_crowd_clip(scene, name, scene_agents_, 1, &c); !s) {
    status_ = s.message();
    return false;
  }
  scene_ = &scene;
  const auto& lib = content::clip_library();
  for (size_t i = 0; i < lib.size(); ++i)
    if (lib[i].name == name) selected_ = static_cast<int>(i);
  show(std::move(c));
  status_ = "the " + scene.name + " crowd performs '" + name +
            "': watch it, then draw the gesture you would use for it";
  return true;
}

void DesignerTool::show(sim::CrowdClip c) {
  clip_ = std::move(c);
  clip_frame_ = sim::start_frame(clip_);
  pending_.reset();
  refit();
}

void DesignerTool::refit() {
  play_t_ = 0;
  // Fit the camera to everything the clip covers.
  sim::Vec2 lo{1e18, 1e18}, hi{-1e18, -1e18};
  for (const auto& tr : clip_.tracks)
    for (const auto& p : tr.p) {
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
    }
  if (lo.x <= hi.x) {
    cam_->fit(lo - sim::Vec2(3, 3), hi + sim::Vec2(3, 3), 0.2);
    cam_->pan_pixels(-0.16 * cam_->width, 0);  // keep the clip clear of the designer panel
  }
}

sim::Status make_scene_crowd_clip(const content::Scene& scene, const std::string& clip_name,
                                  int agents, unsigned seed, sim::CrowdClip* out) {
  sim::CrowdClip src;
  if (!content::make_clip(clip_name, 80, 1, &src))
    return sim::Status::Error("unknown clip '" + clip_name + "'");
  sim::CrowdMotion motion;
  if (sim::Status s = sim::fit_crowd_motion(src, sim::MotionFitParams(), &motion); !s)
    return sim::Status::Error("clip '" + clip_name + "': " + s.message());
  sim::CrowdSimDef def;
  def.seed = seed;
  sim::CrowdSim cs(def);
  cs.set_obstacles(scene.obstacles);
  for (const sim::Vec2& p : content::spawn_positions(scene, agents, seed)) cs.add_agent(p);
  std::vector<int> all(cs.num_agents());
  for (int i = 0; i < cs.num_agents(); ++i) all[i] = i;
  if (sim::Status s = cs.command(all, motion, sim::CommandParams()); !s)
    return sim::Status::Error("scene " + scene.name + ": " + s.message());
  sim::CrowdClip c;
  c.name = scene.name + "_crowd_" + clip_name;
  c.label = src.label;
  c.motion_type = src.motion_type;
  c.provenance = "crowdctl-game designer: the " + scene.name + " scene's crowd (" +
                 std::to_string(cs.num_agents()) +
                 " agents, its obstacles) following library clip " + clip_name +
                 " in sim::CrowdSim";
  c.obstacles = scene.obstacles;
  c.tracks.resize(cs.num_agents());
  const double dt = 1.0 / 30.0;
  const int steps = static_cast<int>(std::ceil((src.duration + 1.0) / dt));
  for (int i = 0; i < cs.num_agents(); ++i) c.tracks[i].id = i;
  for (int k = 0; k <= steps; ++k) {
    if (k > 0) cs.step(dt);
    for (int i = 0; i < cs.num_agents(); ++i) {
      c.tracks[i].t.push_back(k * dt);
      c.tracks[i].p.push_back(cs.positions()[i]);
    }
  }
  c.duration = steps * dt;
  *out = std::move(c);
  return sim::Status::Ok();
}

std::vector<sim::Vec2> DesignerTool::positions_at(double t) const {
  std::vector<sim::Vec2> out;
  for (const auto& tr : clip_.tracks) {
    if (tr.t.empty() || t < tr.t.front() || t > tr.t.back()) continue;
    auto it = std::upper_bound(tr.t.begin(), tr.t.end(), t);
    size_t j = std::min<size_t>(static_cast<size_t>(it - tr.t.begin()), tr.t.size() - 1);
    size_t i = j == 0 ? 0 : j - 1;
    double span = tr.t[j] - tr.t[i];
    double u = span > 0 ? (t - tr.t[i]) / span : 0;
    out.push_back(tr.p[i] + (tr.p[j] - tr.p[i]) * u);
  }
  return out;
}

void DesignerTool::update(double t, double dt) {
  if (clip_.duration > 0) {
    play_t_ += dt;
    if (play_t_ > clip_.duration + kPause) play_t_ = 0;
  }
  capture_.update(t);
  while (capture_.has_done()) {
    CapturedGesture cg = capture_.take();
    if (cg.raw.empty()) continue;
    control::Recording rec;
    rec.meta.designer = designer;
    rec.meta.clip = clip_.name;
    rec.meta.screen_w = cam_->width;
    rec.meta.screen_h = cam_->height;
    rec.meta.screen_dpi = 96;
    rec.meta.created = iso_now();
    rec.meta.source = "game";
    rec.meta.world_per_px = cg.world_per_px;
    rec.meta.world_origin = cg.world_origin;
    rec.meta.crowd = clip_frame_;
    for (control::TouchEvent e : cg.raw) {
      e.t -= cg.t_start;  // recordings start at t = 0
      rec.events.push_back(e);
    }
    control::QueryAnswer a;
    if (store_->answer(cg.gesture, &a))
      pending_answer_ = a;
    else
      pending_answer_.reset();
    pending_ = std::move(rec);
    status_ = "gesture drawn: Save it, or draw again to replace it";
    if (autosave) {
      std::string msg;
      save(&msg);
    }
  }
}

bool DesignerTool::save(std::string* message) {
  if (!pending_) {
    *message = status_ = "nothing to save: draw a gesture first";
    return false;
  }
  if (designer.empty()) {
    *message = status_ = "enter a designer name first";
    return false;
  }
  pending_->meta.designer = designer;
  std::int64_t id = 0;
  sim::Status s = store_->save(*pending_, &clip_, &id);
  if (!s) {
    *message = status_ = "save failed: " + s.message();
    ++failed_saves;
    std::fprintf(stderr, "crowdctl-game: designer: %s\n", status_.c_str());
    return false;
  }
  saved_.push_back(id);
  pending_.reset();
  char buf[200];
  std::snprintf(buf, sizeof buf, "saved recording #%lld for '%s' (index rebuilt in %.0f ms)",
                static_cast<long long>(id), clip_.name.c_str(), store_->reload_ms());
  *message = status_ = buf;
  return true;
}

bool DesignerTool::undo(std::string* message) {
  if (saved_.empty()) {
    *message = status_ = "nothing to undo";
    return false;
  }
  std::int64_t id = saved_.back();
  sim::Status s = store_->remove(id);
  if (!s) {
    *message = status_ = "undo failed: " + s.message();
    return false;
  }
  saved_.pop_back();
  *message = status_ = "removed recording #" + std::to_string(id);
  return true;
}

void DesignerTool::draw(Renderer& r, double t) const {
  for (const sim::Obstacle& o : clip_.obstacles) {
    r.polygon(o.vertices, Rgba{95, 90, 85, 255});
    r.polyline(o.vertices, 1.5f, Rgba{150, 140, 130, 255}, true);
  }
  // Faint full trajectories, then the characters now (drawn by the caller as agents).
  for (const auto& tr : clip_.tracks) r.polyline(tr.p, 1.0f, Rgba{120, 140, 170, 70});
  double fade = capture_.active() ? 1.0 : std::max(0.0, 1.0 - (t - capture_.last_end_time()) / 4.0);
  if (pending_) fade = std::max(fade, 0.6);
  for (const auto& [finger, pts] : capture_.ink())
    r.polyline(pts, 5.0f, Rgba{255, 255, 255, static_cast<std::uint8_t>(220 * fade)});
}

void DesignerTool::panel(std::vector<PixelRect>* rects, const PixelRect& place) {
  ImGui::SetNextWindowPos(ImVec2(place.x0, place.y0), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(place.x1 - place.x0, std::min(520.f, place.y1 - place.y0)),
                           ImGuiCond_Always);
  ImGui::Begin(
      "Designer mode", nullptr,
      ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoSavedSettings);
  remember_window_rect(rects);
  char name[64];
  std::snprintf(name, sizeof name, "%s", designer.c_str());
  if (ImGui::InputText("designer", name, sizeof name)) designer = name;
  const auto& lib = content::clip_library();
  // Source: a library clip as it is, or a scene's crowd performing the clip's motion.
  const auto& scenes = content::scenes();
  std::string src_name = scene_ ? scene_->title + " crowd" : std::string("library clip");
  if (ImGui::BeginCombo("crowd", src_name.c_str())) {
    if (ImGui::Selectable("library clip", scene_ == nullptr) && !lib.empty())
      select_clip(lib[std::clamp(selected_, 0, static_cast<int>(lib.size()) - 1)].name);
    for (const auto& sc : scenes)
      if (ImGui::Selectable((sc.title + " crowd").c_str(), scene_ == &sc) && !lib.empty())
        select_scene_crowd(sc, lib[std::clamp(selected_, 0, static_cast<int>(lib.size()) - 1)].name,
                           sc.default_agents);
    ImGui::EndCombo();
  }
  if (!lib.empty()) {
    selected_ = std::clamp(selected_, 0, static_cast<int>(lib.size()) - 1);
    if (ImGui::BeginCombo("clip", lib[selected_].name.c_str())) {
      for (size_t i = 0; i < lib.size(); ++i) {
        auto it = store_->counts_per_clip().find(lib[i].name);
        int n = it == store_->counts_per_clip().end() ? 0 : it->second;
        char item[160];
        std::snprintf(item, sizeof item, "%s  (%d)", lib[i].name.c_str(), n);
        if (ImGui::Selectable(item, static_cast<int>(i) == selected_)) {
          if (scene_)
            select_scene_crowd(*scene_, lib[i].name, scene_agents_);
          else
            select_clip(lib[i].name);
        }
      }
      ImGui::EndCombo();
    }
    ImGui::TextWrapped("%s", lib[selected_].description.c_str());
  }
  if (scene_) {
    ImGui::SliderInt("characters", &scene_agents_, 10, 2000, "%d", ImGuiSliderFlags_Logarithmic);
    if (ImGui::IsItemDeactivatedAfterEdit())
      select_scene_crowd(*scene_, lib[selected_].name, scene_agents_);
  } else {
    ImGui::SliderInt("characters", &clip_agents, 10, 500);
    if (ImGui::IsItemDeactivatedAfterEdit()) select_clip(clip_.name);
  }
  ImGui::ProgressBar(
      clip_.duration > 0 ? static_cast<float>(std::min(1.0, play_t_ / clip_.duration)) : 0.f,
      ImVec2(-1, 0), "clip playing");
  ImGui::Separator();
  std::string msg;
  ImGui::BeginDisabled(!pending_);
  if (ImGui::Button("Save gesture")) save(&msg);
  ImGui::SameLine();
  if (ImGui::Button("Discard")) discard();
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(saved_.empty());
  if (ImGui::Button("Undo last save")) undo(&msg);
  ImGui::EndDisabled();
  ImGui::Checkbox("save every gesture at once", &autosave);
  ImGui::TextWrapped("%s", status_.c_str());
  if (pending_answer_ && pending_) {
    if (pending_answer_->status == control::AnswerStatus::Accepted)
      ImGui::Text("database reads it now as: %s (%.2f)", pending_answer_->label.c_str(),
                  pending_answer_->confidence);
    else
      ImGui::Text("database reads it now as: unknown gesture");
  }
  ImGui::Separator();
  // Which clips need more examples: the fewest first.
  std::vector<std::pair<int, std::string>> need;
  for (const auto& c : lib) {
    auto it = store_->counts_per_clip().find(c.name);
    need.push_back({it == store_->counts_per_clip().end() ? 0 : it->second, c.name});
  }
  std::sort(need.begin(), need.end());
  int median = need.empty() ? 0 : need[need.size() / 2].first;
  ImGui::Text("examples per clip (median %d); fewest first:", median);
  if (ImGui::BeginTable("counts", 2, ImGuiTableFlags_ScrollY | ImGuiTableFlags_RowBg,
                        ImVec2(0, 170))) {
    for (const auto& [n, c] : need) {
      ImGui::TableNextRow();
      ImGui::TableSetColumnIndex(0);
      if (n < std::max(3, median / 2))
        ImGui::TextColored(ImVec4(1, 0.5f, 0.3f, 1), "%s (needs more)", c.c_str());
      else
        ImGui::TextUnformatted(c.c_str());
      ImGui::TableSetColumnIndex(1);
      ImGui::Text("%d", n);
    }
    ImGui::EndTable();
  }
  ImGui::End();
}

}  // namespace game
