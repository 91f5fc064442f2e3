// evemu.h - loader for evemu-record text files (Linux multi-touch protocol B): the recording a
// Linux user gets from `evemu-record /dev/input/eventN > gesture.events` on a touch screen or
// touch tablet, turned into a touch recording (Down/Move/Up events in screen pixels).
//
// Read: `N:` device name; `A: CODE MIN MAX FUZZ FLAT [RESOLUTION]` axis lines (hex code);
// the `#` header evemu writes above them (`#     Event code 53 (ABS_MT_POSITION_X)` followed
// by `#       Min`, `Max`, `Resolution` lines), used where the `A:` lines lack a value; and
// `E: SECONDS TYPE CODE VALUE` events (type and code hex, value decimal, an optional trailing
// `# ...` comment). Only EV_ABS ABS_MT_SLOT (0x2f), ABS_MT_TRACKING_ID (0x39, -1 = lift),
// ABS_MT_POSITION_X/Y (0x35/0x36) and EV_SYN SYN_REPORT (type 0 code 0, the end of a frame)
// are used; other events are ignored. Each frame emits, for every slot that holds a finger, a
// Down (new tracking id), a Move (finger still down) or an Up (tracking id -1 or replaced).
// Protocol-A files (SYN_MT_REPORT) and files without position axes or position events are
// rejected with an error naming the file and the line.
//
// Units: device units become screen pixels with
//   px = (value - min) / units_per_mm * screen_dpi / 25.4.
// units_per_mm is the axis resolution when it is known (> 0); otherwise the x range spans
// `device_width_mm` (and y uses the same units per mm). With no range at all (a file of bare
// `E:` lines) the range is [0, observed maximum rounded up to the next 2^k - 1] and a warning
// says so.
#pragma once
#include <string>
#include <vector>

#include "control/touch.h"

namespace control {

struct EvemuOptions {
  /// Pixels per inch of the screen the converted recording is shown on [1, 2000].
  double screen_dpi = 96;
  /// Width of the device's touch area in millimetres, used only when an axis has no
  /// resolution [1, 5000]. 250 mm is about an 11.6" 16:9 screen, the size of the touch
  /// screens and tablets evemu recordings usually come from.
  double device_width_mm = 250;
  /// The crowd the recording is drawn over (it has none): its centroid at the centroid of
  /// the gesture's first touch-down positions, with this spread in metres [> 0] ...
  double crowd_spread = 2.5;
  /// ... and this world scale, metres per screen pixel [> 0] (0.05 = 20 px per metre).
  double world_per_px = 0.05;
};

/// What the loader found besides the events.
struct EvemuInfo {
  std::string device_name;      ///< from `N:` (empty if the file has none)
  double x_min = 0, x_max = 0;  ///< ABS_MT_POSITION_X range, device units
  double y_min = 0, y_max = 0;  ///< ABS_MT_POSITION_Y range, device units
  double x_res = 0, y_res = 0;  ///< resolution, units per mm (0 = unknown)
  bool range_declared = false;  ///< ranges came from `A:` lines or the `#` header
  double px_per_unit_x = 0;     ///< the conversion used (screen pixels per device unit)
  double px_per_unit_y = 0;
  int frames = 0;          ///< SYN_REPORT frames read
  int fingers = 0;         ///< touches (tracking ids) seen
  int ignored_events = 0;  ///< E: lines of other types/codes
};

/// Parses evemu text. meta.source = "evemu", meta.designer = "evemu:<device name>" (or
/// "evemu"), meta.screen_w/h = the device extent in pixels, meta.screen_dpi = opts.screen_dpi,
/// times relative to the first event. Warnings (may be null): the fallback range, frames
/// without SYN_REPORT at the end, fingers still down at the end (lifted at the last time).
Status parse_evemu(const std::string& text, const std::string& source_name, Recording* out,
                   const EvemuOptions& opts = EvemuOptions(), EvemuInfo* info = nullptr,
                   std::vector<std::string>* warnings = nullptr);
Status load_evemu(const std::string& path, Recording* out,
                  const EvemuOptions& opts = EvemuOptions(), EvemuInfo* info = nullptr,
                  std::vector<std::string>* warnings = nullptr);

/// true if the text looks like an evemu recording (a line starting "E: ", "A: ", "N: ",
/// or "# EVEMU" before any other content).
bool looks_like_evemu(const std::string& text);

}  // namespace control
