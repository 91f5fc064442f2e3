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
  std::int64_t finger = 0;   ///< finger id from the device; may be reused after Up
  double t = 0;              ///< seconds since the session start [>= 0, non-decreasing]
  double x = 0, y = 0;       ///< screen pixels (origin top-left), may be NaN/inf from bad hardware
};

/// Session metadata of a recording (the first JSON line of a .touch.jsonl file).
struct RecordingMeta {
  std::string designer;      ///< designer id / name ("synthetic:<style>" for generated ones)
  std::string clip;          ///< crowd clip this gesture was drawn for (empty in play sessions)
  double screen_w = 1280, screen_h = 720;  ///< pixels [> 0]
  double screen_dpi = 96;    ///< pixels per inch [> 0]; device size = screen_w / dpi inches
  std::string created;       ///< ISO-8601 UTC time
  std::string source;        ///< "game", "synthetic", "mmg", ...
  /// Screen -> world mapping at recording time: world = world_origin + (px, py) * world_per_px
  /// with y flipped (screen y grows down, world y grows up).
  double world_per_px = 0.05;
  Vec2 world_origin;         ///< world position of screen pixel (0, 0)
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
  int slot = 0;                 ///< dense index within the gesture (ids may be reused)
  std::vector<double> t;        ///< seconds from gesture start, non-decreasing
  std::vector<Vec2> p;          ///< crowd-local coordinates
};

/// A finished or in-progress gesture.
struct Gesture {
  std::vector<FingerTrack> tracks;
  double duration = 0;          ///< seconds from first down to last up (or to now if partial)
  int dropped_samples = 0;      ///< NaN/inf samples dropped
  bool finished = false;
};

}  // namespace control
