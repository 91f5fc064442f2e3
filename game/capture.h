// capture.h - one gesture at a time from the touch events: control's TouchStream (grace
// period, crowd frame, robustness) plus the raw events and the finger ink the game draws.
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <vector>

#include "camera.h"
#include "control/touch.h"

namespace game {

/// A finished gesture with what the game needs besides control's Gesture.
struct CapturedGesture {
  control::Gesture gesture;              ///< in the crowd frame given at its start
  sim::CrowdFrame frame;                 ///< that frame (world)
  std::vector<control::TouchEvent> raw;  ///< its raw events (window pixels, game time)
  std::vector<sim::Vec2> world_points;   ///< every sample, world metres
  sim::Vec2 start_world;                 ///< first finger down, world metres
  double t_start = 0, t_end = 0;         ///< game time, s
  sim::Vec2 world_origin;                ///< camera mapping at its start
  double world_per_px = 0.1;
};

class GestureCapture {
 public:
  /// Called on the Down that starts a gesture with its world position; returns the frame of
  /// the crowd the gesture controls.
  using BeginFn = std::function<sim::CrowdFrame(sim::Vec2 world)>;

  explicit GestureCapture(const Camera* cam);
  void set_begin(BeginFn fn) { begin_ = std::move(fn); }
  /// Feeds one touch (game time, window pixels).
  void feed(const control::TouchEvent& e);
  /// Advances the clock (the grace period may end the gesture).
  void update(double t);
  /// Ends any gesture in progress now (end of a replay, mode change).
  void finish();
  bool has_done() const { return !done_.empty(); }
  CapturedGesture take();
  bool active() const { return stream_->in_gesture(); }
  control::Gesture partial() const { return stream_->partial(); }
  /// Ink of the gesture in progress (or the last one), world metres, per finger.
  const std::map<std::int64_t, std::vector<sim::Vec2>>& ink() const { return ink_; }
  double last_end_time() const { return last_end_; }
  const sim::CrowdFrame& frame() const { return cur_.frame; }
  const control::TouchStream& stream() const { return *stream_; }

  /// The same raw events as a gesture in another crowd frame (used when the controlled squads
  /// are only known at the end: a gesture enclosing several groups).
  control::Gesture regesture(const std::vector<control::TouchEvent>& raw,
                             const sim::CrowdFrame& frame) const;

 private:
  void complete();
  const Camera* cam_;
  std::unique_ptr<control::TouchStream> stream_;
  BeginFn begin_;
  CapturedGesture cur_;
  bool cur_open_ = false;
  std::vector<CapturedGesture> done_;
  std::map<std::int64_t, std::vector<sim::Vec2>> ink_;
  double last_end_ = -1e9;
};

}  // namespace game
