// designer_tool.h - designer mode: choose a clip from the library, watch it play, draw the
// gesture you would use for it, save it to the SQLite database under your designer name (one
// transaction), undo the last one; per-clip example counts show which clips need more. The
// query engine is rebuilt after each save, so play mode uses the new example at once.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "capture.h"
#include "content/scenes.h"
#include "examples.h"
#include "input.h"
#include "renderer.h"
#include "sim/clip.h"

namespace game {

class DesignerTool {
 public:
  DesignerTool(ExampleStore* store, Camera* cam);
  GestureCapture& capture() { return capture_; }

  /// Shows library clip `name` with `clip_agents` characters; fits the camera to it.
  bool select_clip(const std::string& name);
  /// Shows a scene's crowd performing library clip `name`'s motion: the scene's spawn with
  /// `agents` characters [10, 5000] and its obstacles, driven by sim::CrowdSim following the
  /// clip's fitted motion (make_scene_crowd_clip). Saved recordings refer to this clip
  /// (named "<scene>_crowd_<clip>", added to the database on the first save).
  bool select_scene_crowd(const content::Scene& scene, const std::string& name, int agents);
  /// Restarts the playback and fits the camera to the current clip (mode switch).
  void refit();
  /// The scene whose crowd is shown, or nullptr for a library clip.
  const content::Scene* scene_crowd() const { return scene_; }
  const sim::CrowdClip& clip() const { return clip_; }
  /// After input: takes finished gestures (saved at once with autosave).
  void update(double t, double dt);
  void draw(Renderer& r, double t) const;
  /// The designer panel (ImGui), docked in `place` (window pixels: its width, at most its
  /// height); `rects` receives its rectangle.
  void panel(std::vector<PixelRect>* rects, const PixelRect& place);

  /// Saves the drawn gesture (if any). Returns false with a message.
  bool save(std::string* message);
  bool undo(std::string* message);
  void discard() { pending_.reset(); }
  bool has_pending() const { return pending_.has_value(); }

  std::string designer = "designer";
  bool autosave = false;
  int failed_saves = 0;  ///< saves the database refused (said on stderr; a headless run exits 1)
  int clip_agents = 60;  ///< characters in the shown clip [10, 500]
  const std::vector<std::int64_t>& saved_ids() const { return saved_; }
  const std::string& status() const { return status_; }
  /// The clip's characters at the current playback time (world metres).
  std::vector<sim::Vec2> positions_now() const { return positions_at(play_t_); }

 private:
  std::vector<sim::Vec2> positions_at(double t) const;
  void show(sim::CrowdClip c);
  ExampleStore* store_;
  const content::Scene* scene_ = nullptr;  // scene-crowd source, nullptr = library clip
  int scene_agents_ = 200;
  Camera* cam_;
  GestureCapture capture_;
  sim::CrowdClip clip_;
  sim::CrowdFrame clip_frame_;
  double play_t_ = 0;
  std::optional<control::Recording> pending_;
  std::optional<control::QueryAnswer> pending_answer_;
  std::vector<std::int64_t> saved_;
  std::string status_;
  int selected_ = 0;
};

/// A clip of `scene`'s crowd (spawn positions for `agents`, the scene's obstacles) following
/// the fitted motion of library clip `clip_name` in sim::CrowdSim, sampled at 30 Hz for the
/// clip's duration plus 1 s. Label and motion type are the library clip's. Errors: an unknown
/// clip name (named), a clip whose motion cannot be fitted or commanded.
sim::Status make_scene_crowd_clip(const content::Scene& scene, const std::string& clip_name,
                                  int agents, unsigned seed, sim::CrowdClip* out);

}  // namespace game
