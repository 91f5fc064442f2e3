// synth.h - synthetic-designer models: for a crowd clip, the touch gesture a designer would
// draw for it, in a given style (finger count, hands, speed, precision, handedness, device).
// Used to generate the default example database (which says it is synthetic) and the tests.
//
// The intended gesture is derived from the clip's motion (trajectories + motion type): the
// centroid displacement, the rotation about the centroid, the change of spread, the split
// axis, the final formation's shape. Each style then draws that intention with its own hand.
// Deterministic for a given seed.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "control/touch.h"
#include "sim/clip.h"

namespace control {

/// How one synthetic designer draws.
struct DesignerStyle {
  std::string name;            ///< e.g. "one_finger"; designer name is "synthetic:<name>"
  int fingers = 1;             ///< fingers per hand [1, 5]
  int hands = 1;               ///< hands [1, 2]
  double speed = 1.0;          ///< drawing speed multiplier (2 = twice as fast) [0.25, 4]
  double noise_px = 0.5;       ///< per-sample position jitter, std in pixels [>= 0]
  double wobble = 0.0;         ///< low-frequency path wobble, fraction of gesture size [0, 0.5]
  double overshoot = 0.0;      ///< goes this fraction past the end, then back [0, 0.5]
  double size_jitter = 0.05;   ///< per-gesture relative size variation (std) [0, 0.5]
  double angle_jitter = 0.05;  ///< per-gesture direction variation, radians (std) [0, 0.5]
  bool mirrored = false;       ///< left-handed: finger layout and lift order mirrored
  double screen_w = 1280, screen_h = 720;  ///< device pixels [> 0]
  double screen_dpi = 96;                  ///< pixels per inch [> 0]
  double sample_hz = 60;                   ///< touch sampling rate [30, 240]
  double timing_jitter = 0.1;              ///< sample period jitter, fraction [0, 0.5]
  double repeat_prob = 0.05;  ///< probability a sample repeats the previous timestamp [0, 0.5]
};

/// The built-in styles (at least 8): one_finger, two_fingers, whole_hand, two_hands,
/// fast, slow, precise, sloppy, left_handed, phone, tablet_hidpi.
const std::vector<DesignerStyle>& designer_styles();
/// The style with that name, or null.
const DesignerStyle* find_designer_style(const std::string& name);

/// What a designer means for a clip, in the crowd's start frame (local units: 1 = spread).
struct IntendedGesture {
  std::string kind;     ///< drag, spread, pinch, split, twist, line, column, circle,
                        ///< wedge, scatter, flank, gap, turn, merge
  Vec2 translation;     ///< centroid displacement over the clip (local units)
  double rotation = 0;  ///< rotation of the crowd about its centroid (radians, ccw +)
  double scale = 1;     ///< end spread / start spread [> 0]
  Vec2 axis{1, 0};      ///< main axis (split axis, line direction, ...), unit
  int parts = 1;        ///< groups the crowd ends in (split2 = 2, split3 = 3)
  double duration = 1;  ///< seconds a designer takes to draw it (before style speed)
};

/// Derives the intention from the clip's trajectories and motion type (label as fallback).
IntendedGesture intended_gesture(const sim::CrowdClip& clip, const std::string& label);

/// `count` recordings of a designer with `style` drawing the gesture for `clip` (whose label
/// is `label`). Recording meta: designer "synthetic:<style>", clip = clip.name, source
/// "synthetic", the screen of the style, a mapping that shows the crowd around the screen
/// centre, crowd = start frame of the clip. Deterministic for (clip, label, style, count, seed).
std::vector<Recording> synthesize_gestures(const sim::CrowdClip& clip, const std::string& label,
                                           const DesignerStyle& style, int count,
                                           std::uint64_t seed);

}  // namespace control
