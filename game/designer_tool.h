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
#include "examples.h"
#include "input.h"
#include "renderer.h"
#include "sim/clip.h"

namespace game {

class DesignerTool {
 public:
  DesignerTool(ExampleStore* store, Camera* cam);
  GestureCapture& capture() { return capture_; }

  /// Shows library clip `name` with `agents` characters; fits the camera to it.
  bool select_clip(const std::string& name);
  const sim::CrowdClip& clip() const { return clip_; }
  /// After input: takes finished gestures (saved at once with autosave).
  void update(double t, double dt);
  void draw(Renderer& r, double t) const;
  /// The designer panel (ImGui); `rects` receives its rectangle.
  void panel(std::vector<PixelRect>* rects);

  /// Saves the drawn gesture (if any). Returns false with a message.
  bool save(std::string* message);
  bool undo(std::string* message);
  void discard() { pending_.reset(); }
  bool has_pending() const { return pending_.has_value(); }

  std::string designer = "designer";
  bool autosave = false;
  int clip_agents = 60;          ///< characters in the shown clip [10, 500]
  const std::vector<std::int64_t>& saved_ids() const { return saved_; }
  const std::string& status() const { return status_; }
  /// The clip's characters at the current playback time (world metres).
  std::vector<sim::Vec2> positions_now() const { return positions_at(play_t_); }

 private:
  std::vector<sim::Vec2> positions_at(double t) const;
  ExampleStore* store_;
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

}  // namespace game
