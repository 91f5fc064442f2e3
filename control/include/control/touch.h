// touch.h - touch input: raw events, recordings, and the per-gesture touch stream.
// A gesture is the set of finger tracks from the first finger down until all fingers are up
// plus a grace period. Positions go into the controlled crowd's frame (centroid, spread)
// through a screen-to-world mapping the caller supplies.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sim/motion.h"
#include "sim/status.h"
#include "sim/types.h"

namespace control {

using sim::Status;
using sim::Vec2;

enum class TouchType : std::uint8_t { Down, Move, Up };

/// One raw touch event as a device (or SDL) reports it.
struct TouchEvent {
  TouchType type = TouchType::Move;
  std::int64_t finger = 0;  ///< finger id from the device; may be reused after Up
  double t = 0;             ///< seconds since the session start [>= 0, non-decreasing]
  double x = 0, y = 0;      ///< screen pixels (origin top-left), may be NaN/inf from bad hardware
};

/// Session metadata of a recording (the first JSON line of a .touch.jsonl file).
struct RecordingMeta {
  std::string designer;  ///< designer id / name ("synthetic:<style>" for generated ones)
  std::string clip;      ///< crowd clip this gesture was drawn for (empty in play sessions)
  double screen_w = 1280, screen_h = 720;  ///< pixels [> 0]
  double screen_dpi = 96;  ///< pixels per inch [> 0]; device size = screen_w / dpi inches
  std::string created;     ///< ISO-8601 UTC time
  std::string source;      ///< "game", "synthetic", "mmg", ...
  /// Screen -> world mapping at recording time: world = world_origin + (px, py) * world_per_px
  /// with y flipped (screen y grows down, world y grows up).
  double world_per_px = 0.05;
  Vec2 world_origin;  ///< world position of screen pixel (0, 0)
  /// The controlled crowd's frame at gesture start (world metres).
  sim::CrowdFrame crowd;
};

/// A touch recording: metadata and events, in time order.
struct Recording {
  RecordingMeta meta;
  std::vector<TouchEvent> events;
};

/// Touch recording format: one JSON object per line; the first is
/// {"type":"session", ...meta}, then {"type":"down"|"move"|"up","f":id,"t":s,"x":px,"y":py}.
Status parse_recording(const std::string& text, const std::string& source_name, Recording* out,
                       std::vector<std::string>* warnings = nullptr);
Status load_recording(const std::string& path, Recording* out,
                      std::vector<std::string>* warnings = nullptr);
std::string recording_to_jsonl(const Recording& rec);
Status save_recording(const std::string& path, const Recording& rec);

/// One finger's track within a gesture, in the crowd's local frame.
struct FingerTrack {
  int slot = 0;           ///< dense index within the gesture (ids may be reused)
  std::vector<double> t;  ///< seconds from gesture start, non-decreasing
  std::vector<Vec2> p;    ///< crowd-local coordinates
};

/// A finished or in-progress gesture.
struct Gesture {
  std::vector<FingerTrack> tracks;
  double duration = 0;      ///< seconds from first down to last up (or to now if partial)
  int dropped_samples = 0;  ///< NaN/inf samples dropped
  bool finished = false;
  /// Screen scale of the gesture (for what must be read in physical units, e.g. a tap):
  /// screen pixels per crowd-local unit (= crowd spread / world metres per pixel) and pixels
  /// per millimetre of the screen. 0 = unknown (a gesture built by hand).
  double px_per_local = 0;
  double px_per_mm = 96 / 25.4;
};

/// The screen -> world mapping of a recording's metadata (y flipped).
Vec2 screen_to_world(const RecordingMeta& meta, double px, double py);
/// Inverse of screen_to_world (world metres -> screen pixels).
Vec2 world_to_screen(const RecordingMeta& meta, Vec2 world);

/// Settings of a TouchStream.
struct TouchStreamParams {
  double grace = 0.15;             ///< s after the last finger is up before the gesture ends [>= 0]
  int max_points_per_track = 512;  ///< bounded memory: older samples merge uniformly in time
                                   ///< once a track grows past this [16, 1e6]
  int max_active_fingers =
      20;               ///< simultaneous fingers tracked; more are ignored (counted) [1, 64]
  int max_tracks = 64;  ///< tracks per gesture; later fingers are ignored (counted) [1, 1024]
};

/// Checks every field against its documented range; the error names the field, its value and
/// the range. TouchStream's constructor asserts it (README, Conventions).
Status validate(const TouchStreamParams& p);

/// Turns a raw event stream into gestures. A gesture starts at the first finger down and
/// ends `grace` seconds after all fingers are up (or at finish()). Robust to dt = 0,
/// duplicate points, finger ids reused after Up, a Move without Down (finger appearing),
/// a second Down for an active id (treated as Up + Down), NaN/inf (dropped, counted),
/// time going backwards (clamped, counted), more fingers than max_active_fingers.
class TouchStream {
 public:
  using ScreenToWorld = std::function<Vec2(double px, double py)>;

  TouchStream(ScreenToWorld to_world, const sim::CrowdFrame& crowd,
              const TouchStreamParams& params = TouchStreamParams());

  /// The crowd frame used from the next gesture on (a gesture keeps its start frame).
  void set_crowd(const sim::CrowdFrame& crowd) { crowd_ = crowd; }
  /// Pixels per inch of the screen the events come from [> 0]; usually 96 on a desktop.
  void set_screen_dpi(double dpi) {
    if (dpi > 0 && dpi < 1e5) dpi_ = dpi;
  }
  /// Feeds one event. Returns true if a gesture was completed by it (an event after the
  /// grace period ends the previous gesture first); take it with take_gesture().
  bool feed(const TouchEvent& e);
  /// Advances the clock to `t` seconds (no event); true if a gesture ended (grace expired).
  bool update(double t);
  /// Ends the current gesture now (end of a recording); true if there was one.
  bool finish();

  bool has_gesture() const { return !done_.empty(); }
  /// The oldest completed gesture (asserts has_gesture()).
  Gesture take_gesture();
  /// The gesture in progress (for the live preview); empty tracks if none.
  Gesture partial() const;
  bool in_gesture() const { return active_; }
  int fingers_down() const;
  /// Counters since construction.
  int dropped_samples() const { return dropped_total_; }
  int ignored_samples() const { return ignored_total_; }  ///< too many fingers/tracks
  int clamped_times() const { return clamped_total_; }

 private:
  struct Live {
    std::int64_t finger;
    int track;
  };
  void start(double t);
  void end_gesture();
  void add_point(int track, double t, Vec2 local);
  int open_track(std::int64_t finger, double t);

  ScreenToWorld to_world_;
  sim::CrowdFrame crowd_, gesture_crowd_;
  TouchStreamParams params_;
  double dpi_ = 96;
  bool active_ = false;
  double t0_ = 0, last_t_ = 0, all_up_t_ = -1;
  Gesture cur_;
  std::vector<double> min_dt_;  // per track: current merge spacing (s)
  std::vector<Live> live_;      // fingers currently down
  std::vector<Gesture> done_;
  int dropped_total_ = 0, ignored_total_ = 0, clamped_total_ = 0;
  bool any_time_ = false;
};

/// The whole recording as one gesture (grace = infinity: recordings in the database hold one
/// gesture each), in the crowd frame of its metadata. Errors if no valid sample.
Status recording_to_gesture(const Recording& rec, Gesture* out,
                            const TouchStreamParams& params = TouchStreamParams());
/// The recording split into gestures with the stream's grace rule.
std::vector<Gesture> recording_to_gestures(const Recording& rec,
                                           const TouchStreamParams& params = TouchStreamParams());

}  // namespace control
