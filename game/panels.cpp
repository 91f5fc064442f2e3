// panels.cpp - the ImGui panels: game (mode, scene, crowd size, objective), gesture answer
// (neighbours and weights, K and threshold), database, frame-time breakdown, controls help,
// and the answer banner. Every panel remembers its rectangle so presses there never become
// gestures.
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "app.h"
#include "content/scenes.h"
#include "ui_util.h"

namespace game {
namespace {

// The controls help (F1): at most 40 characters a line, so it fits the 300 px column.
constexpr const char* kHelp =
    "move: drag one finger from the crowd\n"
    "split: 2 fingers on the crowd's halves,\n"
    "  pulled apart past its edge\n"
    "spread out: 3+ fingers in the middle,\n"
    "  opened out; 3+ closing in = close up\n"
    "mouse: left drag = one finger\n"
    "  right drag = 2 mirrored fingers\n"
    "    along the drag: short = spread,\n"
    "    long = split (any direction)\n"
    "  Shift + right drag: the pair across,\n"
    "    drag up / down = rotate\n"
    "  Ctrl + right drag = 2 together\n"
    "  Shift + click = pin an extra finger\n"
    "start on a squad to command it alone\n"
    "camera: WASD, arrows, middle drag,\n"
    "  wheel\n"
    "F2 compact, Tab designer, N nav overlay";
constexpr const char* kHelpShort =
    "drag from crowd = move; 2 fingers on its halves pulled apart = split; 3+ fingers "
    "opened out / in = spread out / close up | mouse: left = 1 finger, right = 2 mirrored | "
    "N: routes";

constexpr ImGuiWindowFlags kDocked =
    ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoSavedSettings;

/// Places the next window at `r`'s top (pivot y 0) or bottom (pivot y 1), its width `r`'s and
/// its height at most `max_h`.
void dock_next(const PixelRect& r, bool bottom, float max_h) {
  ImGui::SetNextWindowPos(ImVec2(r.x0, bottom ? r.y1 : r.y0), ImGuiCond_Always,
                          ImVec2(0, bottom ? 1.f : 0.f));
  ImGui::SetNextWindowSizeConstraints(ImVec2(r.x1 - r.x0, 0),
                                      ImVec2(r.x1 - r.x0, std::max(40.f, max_h)));
}

/// The "all objectives done" line when the scene is won (and null); else the objective being
/// played (null if the scene has none).
const content::Objective* won_line_or_objective(const World& w) {
  if (w.won()) {
    ImGui::TextColored(ImVec4(0.4f, 1, 0.4f, 1), "All objectives done! Score %.0f", w.score());
    return nullptr;
  }
  const auto& objs = w.scene().objectives;
  return objs.empty() ? nullptr : &objs[w.objective()];
}

void game_panel(App& app, const PanelLayout& l) {
  const float help = app.show_help ? PanelLayout::kHelpHeight + PanelLayout::kMargin : 0;
  dock_next(l.left, false, l.left.y1 - l.left.y0 - help);
  ImGui::Begin("crowdctl", nullptr, ImGuiWindowFlags_AlwaysAutoResize | kDocked);
  remember_window_rect(&app.ui_rects);
  if (ImGui::Button("Collapse panels (F2)")) app.set_compact(true);
  int mode = app.mode == Mode::Play ? 0 : 1;
  if (ImGui::RadioButton("Play", &mode, 0)) app.set_mode(Mode::Play);
  ImGui::SameLine();
  if (ImGui::RadioButton("Designer (Tab)", &mode, 1)) app.set_mode(Mode::Designer);
  if (app.mode == Mode::Play) {
    const auto& scenes = content::scenes();
    if (ImGui::BeginCombo("scene", app.world.scene().title.c_str())) {
      for (const auto& s : scenes)
        if (ImGui::Selectable(s.title.c_str(), s.name == app.world.scene().name))
          app.load_scene(s.name, app.agents_setting);
      ImGui::EndCombo();
    }
    ImGui::SliderInt("crowd size", &app.agents_setting, kMinAgents, kMaxAgents, "%d",
                     ImGuiSliderFlags_Logarithmic);
    if (ImGui::IsItemDeactivatedAfterEdit())
      app.load_scene(app.world.scene().name, app.agents_setting);
    if (ImGui::Button("Restart (R)")) app.load_scene(app.world.scene().name, app.agents_setting);
    ImGui::SameLine();
    ImGui::Checkbox("pause (Space)", &app.paused);
    ImGui::Checkbox("navigation overlay (N)", &app.nav_overlay);
    ImGui::Separator();
    const World& w = app.world;
    const size_t objectives = w.scene().objectives.size();
    if (const content::Objective* o = won_line_or_objective(w)) {
      ImGui::TextWrapped("Objective %d/%zu: %s", w.objective() + 1, objectives, o->text.c_str());
      double left = o->time_limit - w.objective_time();
      if (w.failed())
        ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "Time is up - Restart to try again");
      else
        ImGui::Text("time left %d:%02d", int(left) / 60, int(left) % 60);
      ImGui::ProgressBar(static_cast<float>(std::min(1.0, w.progress())), ImVec2(-1, 0));
      // The squads drawn (the world's may be being stepped on the worker).
      ImGui::Text("score %.0f   squads %zu", w.score(),
                  World::distinct_squads(app.shown_squads).size());
    }
    if (!w.scene().tutorial.empty()) ImGui::TextWrapped("%s", w.scene().tutorial.c_str());
  }
  if (app.recording)
    ImGui::TextColored(ImVec4(1, 0.3f, 0.3f, 1), "REC %zu touches", app.session.events.size());
  if (app.replay.active()) ImGui::TextColored(ImVec4(0.5f, 0.8f, 1, 1), "replaying...");
  ImGui::End();
}

void gesture_panel(App& app, const PanelLayout& l) {
  dock_next(l.right, false,
            l.right.y1 - l.right.y0 - PanelLayout::kStatsHeight - PanelLayout::kMargin);
  ImGui::SetNextWindowSize(ImVec2(l.right.x1 - l.right.x0, 250), ImGuiCond_Always);
  ImGui::Begin("Gesture answer", nullptr, kDocked);
  remember_window_rect(&app.ui_rects);
  ImGui::PushItemWidth(ImGui::GetContentRegionAvail().x * 0.5f);  // room for the labels
  control::QueryParams& p = app.store.params();
  // AlwaysClamp: a value typed in (Ctrl+click) stays in the slider's range, which is inside
  // QueryParams' ranges (QueryEngine::build rejects values outside them).
  ImGui::SliderInt("K", &p.k, 1, 16, "%d", ImGuiSliderFlags_AlwaysClamp);
  bool k_done = ImGui::IsItemDeactivatedAfterEdit();
  float f = static_cast<float>(p.threshold_factor);
  if (ImGui::SliderFloat("threshold factor", &f, 0.2f, 5.0f, "%.2f", ImGuiSliderFlags_AlwaysClamp))
    p.threshold_factor = f;
  bool t_done = ImGui::IsItemDeactivatedAfterEdit();
  if (k_done || t_done) app.store.reload();
  ImGui::PopItemWidth();
  ImGui::Text("unknown if nearest > T = %.3f",
              app.store.ready() ? app.store.engine().threshold() : 0.0);
  ImGui::Separator();
  const auto& log = app.play->log();
  if (log.empty()) {
    ImGui::TextWrapped("Draw a gesture on the crowd (see Controls).");
  } else {
    const GestureLogEntry& e = log.back();
    if (e.status == "accepted")
      ImGui::Text("last: %s  confidence %.2f", e.answer.label.c_str(), e.answer.confidence);
    else
      ImGui::TextColored(ImVec4(1, 0.5f, 0.4f, 1), "last: %s gesture", e.status.c_str());
    ImGui::TextWrapped("nearest %.3f / T %.3f, %d finger(s), %d agents%s",
                       e.answer.nearest_distance, e.answer.threshold, e.fingers, e.agents,
                       e.squads.empty() ? " (all)" : "");
    ImGui::Text("answer %.2f ms, live preview %.2f ms", app.play->answer_ms(),
                app.play->preview_ms());
    if (ImGui::BeginTable("nb", 4, ImGuiTableFlags_RowBg | ImGuiTableFlags_Borders)) {
      ImGui::TableSetupColumn("example");
      ImGui::TableSetupColumn("clip / label");
      ImGui::TableSetupColumn("dist");
      ImGui::TableSetupColumn("weight");
      ImGui::TableHeadersRow();
      for (const auto& n : e.answer.neighbours) {
        ImGui::TableNextRow();
        ImGui::TableSetColumnIndex(0);
        ImGui::Text("#%lld%s", static_cast<long long>(n.recording_id), n.synthetic ? " syn" : "");
        ImGui::TableSetColumnIndex(1);
        ImGui::Text("%s", app.store.clip_name(n.clip_id).empty()
                              ? n.label.c_str()
                              : app.store.clip_name(n.clip_id).c_str());
        ImGui::TableSetColumnIndex(2);
        ImGui::Text("%.3f", n.distance);
        ImGui::TableSetColumnIndex(3);
        ImGui::ProgressBar(static_cast<float>(n.weight), ImVec2(-1, 0));
      }
      ImGui::EndTable();
    }
  }
  ImGui::End();
}

void stats_panel(App& app, const PanelLayout& l) {
  dock_next(l.right, true, PanelLayout::kStatsHeight);
  ImGui::SetNextWindowSize(ImVec2(l.right.x1 - l.right.x0, PanelLayout::kStatsHeight),
                           ImGuiCond_Always);
  ImGui::Begin("Database and frame time", nullptr, kDocked);
  remember_window_rect(&app.ui_rects);
  if (app.store.ready()) {
    ImGui::TextWrapped("%s", app.store.path().c_str());
    ImGui::TextWrapped("%d examples, %lld recordings, %lld designers%s", app.store.engine().size(),
                       static_cast<long long>(app.store.recordings()),
                       static_cast<long long>(app.store.designers()),
                       app.store.synthetic() ? " (synthetic content)" : "");
  } else {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1, 0.5f, 0.4f, 1));
    ImGui::TextWrapped("%s", app.store.last_error().c_str());
    ImGui::PopStyleColor();
  }
  const FrameTimes& t = app.avg;
  ImGui::Text("frame %.2f ms (%.0f FPS)  agents %zu", t.total, t.total > 0 ? 1000 / t.total : 0,
              app.mode == Mode::Play ? app.shown_positions.size() : size_t{0});
  ImGui::Text("input %.2f control %.2f sim %.2f render %.2f", t.input, t.control, t.sim, t.render);
  ImGui::Text("crowd step %.2f ms (%s)", t.sim_step,
              app.threaded_sim ? "worker thread" : "main thread");
  float parts[4] = {float(t.input), float(t.control), float(t.sim), float(t.render)};
  ImGui::PlotHistogram("##ft", parts, 4, 0, "input control sim render", 0,
                       std::max(1.0f, float(t.total)), ImVec2(-1, 24));
  ImGui::TextWrapped("%s / %s", app.video_driver.c_str(), app.gl_renderer.c_str());
  ImGui::End();
}

void help_panel(App& app, const PanelLayout& l) {
  if (!app.show_help) return;
  dock_next(l.left, true, PanelLayout::kHelpHeight);
  ImGui::Begin("Controls (F1)", &app.show_help, ImGuiWindowFlags_AlwaysAutoResize | kDocked);
  remember_window_rect(&app.ui_rects);
  ImGui::TextUnformatted(kHelp);
  ImGui::End();
}

/// The compact strip: the objective on one line, the button that brings the panels back,
/// and (F1) a line of controls.
void strip_panel(App& app, const PanelLayout& l) {
  ImGui::SetNextWindowPos(ImVec2(l.strip.x0, l.strip.y0), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(l.strip.x1 - l.strip.x0, l.strip.y1 - l.strip.y0),
                           ImGuiCond_Always);
  ImGui::Begin("##strip", nullptr,
               ImGuiWindowFlags_NoDecoration | kDocked | ImGuiWindowFlags_NoFocusOnAppearing);
  remember_window_rect(&app.ui_rects);
  if (ImGui::Button("Panels (F2)")) app.set_compact(false);
  ImGui::SameLine();
  if (app.mode == Mode::Designer) {
    ImGui::TextUnformatted("Designer mode (Tab = play)");
  } else {
    const World& w = app.world;
    const size_t objectives = w.scene().objectives.size();
    if (const content::Objective* o = won_line_or_objective(w)) {
      const double left = std::max(0.0, o->time_limit - w.objective_time());
      ImGui::Text("%d/%zu: %s  |  %s%d:%02d  |  %.0f %%  |  score %.0f", w.objective() + 1,
                  objectives, o->text.c_str(), w.failed() ? "time up (R) " : "", int(left) / 60,
                  int(left) % 60, 100 * std::min(1.0, w.progress()), w.score());
    }
  }
  if (app.show_help) ImGui::TextUnformatted(kHelpShort);
  ImGui::End();
}

void banner(App& app, const PanelLayout& l) {
  if (app.mode != Mode::Play) return;
  bool bad = false;
  std::string text = app.play->banner(app.clock, &bad);
  if (text.empty()) return;
  // At most the band's width (the text wraps), centred in it.
  const float pad = 8, wrap = std::max(100.f, l.banner.x1 - l.banner.x0 - 2 * pad - 16);
  ImVec2 sz = ImGui::CalcTextSize(text.c_str(), nullptr, false, wrap);
  ImGui::SetNextWindowPos(
      ImVec2(std::max(l.banner.x0 + pad, (l.banner.x0 + l.banner.x1 - sz.x) * 0.5f - pad),
             l.banner.y0 + 4));
  ImGui::SetNextWindowBgAlpha(0.75f);
  ImGui::Begin("##banner", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoInputs |
                   ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings |
                   ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav);
  ImGui::PushTextWrapPos(ImGui::GetCursorPosX() + wrap);
  ImGui::TextColored(bad ? ImVec4(1, 0.45f, 0.35f, 1) : ImVec4(0.6f, 1, 0.6f, 1), "%s",
                     text.c_str());
  ImGui::PopTextWrapPos();
  ImGui::End();  // NoInputs: not remembered as a panel, touches pass through
}

}  // namespace

void draw_panels(App& app) {
  const PanelLayout l = app.layout();
  if (l.compact) {
    strip_panel(app, l);
    banner(app, l);
    return;
  }
  game_panel(app, l);
  if (app.mode == Mode::Play) {
    gesture_panel(app, l);
  } else {
    PixelRect r = l.right;
    r.y1 -= PanelLayout::kStatsHeight + PanelLayout::kMargin;
    app.designer->panel(&app.ui_rects, r);
  }
  stats_panel(app, l);
  help_panel(app, l);
  banner(app, l);
}

}  // namespace game
