// replay.h - plays a touch recording back through the SDL event queue (SDL_PushEvent of
// SDL_FINGERDOWN/MOTION/UP with touchId kReplayTouchId), at the recording's timestamps against
// the game clock, so a replay exercises exactly the input path of a real touch screen.
#pragma once
#include <cstdint>
#include <string>

#include "camera.h"
#include "control/evemu.h"
#include "control/touch.h"
#include "sim/status.h"

namespace game {

class Replayer {
 public:
  /// Loads `path`: control's touch recording format, an evemu-record file (converted with
  /// `evemu`: screen DPI, device width) or an MMG/Gester JSON file (control::load_any_recording).
  /// Errors name the file and line.
  sim::Status load(const std::string& path,
                   const control::EvemuOptions& evemu = control::EvemuOptions());
  /// Uses an in-memory recording (the demo).
  void set(control::Recording rec);
  /// Starts at game time `t0` (the recording's t = 0 plays at t0 + its first event's t).
  /// Sets the camera to the recording's screen->world mapping, so the same pixels mean the
  /// same world points as when it was recorded.
  void start(double t0, Camera* cam);
  /// Pushes every event due by game time `t` (s). Returns the number pushed.
  int push_due(double t, int window_w, int window_h);
  bool active() const { return started_ && next_ < rec_.events.size(); }
  bool finished() const { return started_ && next_ >= rec_.events.size(); }
  bool loaded() const { return !rec_.events.empty(); }
  /// Replays the recording's first finger as the mouse instead (SDL_MOUSEBUTTONDOWN/MOTION/UP
  /// with `button`, e.g. SDL_BUTTON_LEFT = one finger, SDL_BUTTON_RIGHT = two mirrored fingers),
  /// to exercise the mouse emulation; other fingers are skipped. 0 = finger events (default).
  void set_mouse_button(int button) { mouse_button_ = button; }
  /// Game time of the last event (s), valid after start().
  double end_time() const;
  const control::Recording& recording() const { return rec_; }

 private:
  control::Recording rec_;
  size_t next_ = 0;
  double t0_ = 0;
  bool started_ = false;
  int mouse_button_ = 0;
  std::int64_t mouse_finger_ = -1;
};

}  // namespace game
