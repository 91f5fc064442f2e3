// input.h - SDL events -> touches (control::TouchEvent, window pixels, game-clock seconds),
// and camera controls.
//
// Touch: SDL_FINGERDOWN/MOTION/UP (normalised per device, times the window size). Replayed
// recordings arrive as pushed SDL finger events with touchId == kReplayTouchId.
// Mouse emulation (documented on screen by the help panel):
//   left drag            one finger
//   right drag           two fingers mirrored about the press point, the pair laid along the
//                        drag's first 6 px (so any drag pulls them apart: split or spread in
//                        its direction; curving the drag rotates the pair)
//   Shift + right drag   the same pair laid across the screen at the press (drag along x to
//                        spread/pinch, along y to rotate)
//   Ctrl + right drag    two fingers side by side moving together
//   Shift + left click   pins an extra finger there (held until the next drag ends; Esc drops)
//   middle drag / WASD / arrows: pan; wheel: zoom (never touches)
// Mouse events synthesised by SDL from touches (which == SDL_TOUCH_MOUSEID) are ignored, so a
// touch is never counted twice. A press that starts over an ImGui panel never becomes a
// touch; a touch that started on the world stays a touch even if it crosses a panel.
#pragma once
#include <SDL.h>

#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "camera.h"
#include "control/touch.h"

namespace game {

/// Touch id used for replayed finger events (SDL_PushEvent): not a real device.
inline constexpr SDL_TouchID kReplayTouchId = 0x7265706c6179LL;  // "replay"

/// A rectangle in window pixels (an ImGui panel).
struct PixelRect {
  float x0, y0, x1, y1;
  bool contains(float x, float y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};

class InputMapper {
 public:
  /// Handles one event at game time `t` (s). `ui_wants_mouse` is io.WantCaptureMouse now;
  /// `ui_rects` the panels' rectangles of the last frame. Appends touches to `out`; moves `cam`
  /// for pan/zoom. Returns true if the event was used as input to the world.
  bool handle(const SDL_Event& e, double t, bool ui_wants_mouse,
              const std::vector<PixelRect>& ui_rects, Camera* cam,
              std::vector<control::TouchEvent>* out);
  /// Continuous keyboard panning (call once per frame); `ui_wants_keyboard` blocks it.
  void update_keys(double dt, bool ui_wants_keyboard, Camera* cam);
  /// Releases every emulated or real finger still down (window lost focus, Esc, mode change).
  void release_all(double t, std::vector<control::TouchEvent>* out);
  /// Number of fingers down now (real + emulated + pinned).
  int fingers_down() const { return static_cast<int>(down_.size()); }

 private:
  using Key = std::pair<std::int64_t, std::int64_t>;  // (touch device, finger)
  void emit(control::TouchType type, Key key, double t, double x, double y,
            std::vector<control::TouchEvent>* out);
  void release_mouse_fingers(double t, std::vector<control::TouchEvent>* out);
  // Puts the right drag's two fingers down about the press point along the axis.
  void lay_pair(double t, std::vector<control::TouchEvent>* out);
  /// Last position of a finger that is down (window pixels); the mouse's if unknown.
  std::pair<double, double> position_of(Key key) const;

  std::map<Key, std::int64_t> down_;                   // finger down -> id given to control
  std::map<Key, std::pair<double, double>> last_pos_;  // where each finger is now, pixels
  std::int64_t next_id_ = 1;
  bool left_ = false, right_ = false, right_ctrl_ = false, middle_ = false;
  // A right drag's pair goes down once the drag has a direction (right_pending_ until then),
  // laid along (axis_x_, axis_y_).
  bool right_pending_ = false;
  double axis_x_ = 1, axis_y_ = 0;
  double press_x_ = 0, press_y_ = 0, last_mx_ = 0, last_my_ = 0;
  int pins_ = 0;
};

}  // namespace game
