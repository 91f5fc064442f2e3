// camera.h - the 2-D world camera: world metres (y up) <-> window pixels (y down).
// Pan with WASD/arrows or middle-drag, zoom with the mouse wheel (about the cursor); none of
// these produce touches, so the camera never conflicts with gestures.
#pragma once
#include <algorithm>
#include <cmath>

#include "sim/types.h"

namespace game {

struct Camera {
  sim::Vec2 center{0, 0};          ///< world point at the middle of the window, m
  double px_per_m = 12;            ///< zoom, pixels per metre [kMinZoom, kMaxZoom]
  int width = 1280, height = 720;  ///< window size, pixels
  /// The part of the window no panel covers (pixels; x0 < x1, y0 < y1): fit() centres the
  /// fitted rectangle in it. Empty (x1 <= x0) = the whole window.
  double view_x0 = 0, view_y0 = 0, view_x1 = 0, view_y1 = 0;

  static constexpr double kMinZoom = 1.0;
  static constexpr double kMaxZoom = 200.0;

  sim::Vec2 to_screen(sim::Vec2 w) const {
    return {(w.x - center.x) * px_per_m + width * 0.5, height * 0.5 - (w.y - center.y) * px_per_m};
  }
  sim::Vec2 to_world(sim::Vec2 s) const {
    return {center.x + (s.x - width * 0.5) / px_per_m, center.y - (s.y - height * 0.5) / px_per_m};
  }
  /// World position of pixel (0, 0) and metres per pixel: control's RecordingMeta mapping.
  sim::Vec2 world_origin() const { return to_world({0, 0}); }
  double world_per_px() const { return 1.0 / px_per_m; }
  /// Sets the camera from a RecordingMeta-style mapping (origin of pixel (0,0), m per px).
  void set_mapping(sim::Vec2 origin, double m_per_px) {
    px_per_m = std::clamp(1.0 / m_per_px, kMinZoom, kMaxZoom);
    center = {origin.x + width * 0.5 / px_per_m, origin.y - height * 0.5 / px_per_m};
  }
  /// Zooms by `factor` keeping the world point under screen pixel `pivot` fixed.
  void zoom_at(sim::Vec2 pivot, double factor) {
    sim::Vec2 before = to_world(pivot);
    px_per_m = std::clamp(px_per_m * factor, kMinZoom, kMaxZoom);
    sim::Vec2 after = to_world(pivot);
    center += before - after;
  }
  void pan_pixels(double dx, double dy) { center += sim::Vec2(-dx / px_per_m, dy / px_per_m); }
  /// Fits the world rectangle [lo, hi] into the free view (view_*, else the whole window)
  /// with a margin (fraction of the size).
  void fit(sim::Vec2 lo, sim::Vec2 hi, double margin = 0.05) {
    const bool has_view = view_x1 > view_x0 + 1 && view_y1 > view_y0 + 1;
    const double x0 = has_view ? view_x0 : 0, x1 = has_view ? view_x1 : width;
    const double y0 = has_view ? view_y0 : 0, y1 = has_view ? view_y1 : height;
    double w = std::max(hi.x - lo.x, 1.0), h = std::max(hi.y - lo.y, 1.0);
    px_per_m =
        std::clamp(std::min((x1 - x0) / w, (y1 - y0) / h) * (1 - 2 * margin), kMinZoom, kMaxZoom);
    // The rectangle's middle at the view's middle.
    const sim::Vec2 mid = (lo + hi) * 0.5;
    center = {mid.x - ((x0 + x1) * 0.5 - width * 0.5) / px_per_m,
              mid.y + ((y0 + y1) * 0.5 - height * 0.5) / px_per_m};
  }
  /// Column-major 4x4 world -> clip-space matrix for the shaders.
  void matrix(float out[16]) const {
    std::fill(out, out + 16, 0.0f);
    double sx = 2.0 * px_per_m / width, sy = 2.0 * px_per_m / height;
    out[0] = static_cast<float>(sx);
    out[5] = static_cast<float>(sy);
    out[10] = 1;
    out[12] = static_cast<float>(-center.x * sx);
    out[13] = static_cast<float>(-center.y * sy);
    out[15] = 1;
  }
};

}  // namespace game
