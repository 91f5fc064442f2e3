// touch_util.h - touch recordings the control and game tests build by hand. Header-only.
#pragma once
#include "control/touch.h"

namespace test_util {

/// An empty test recording on the default 1280 x 720 screen at 20 px/m with world (0, 0) at
/// pixel (640, 360), drawn for a crowd at the world origin with spread `spread` m.
inline control::Recording centred_recording(double spread) {
  control::Recording r;
  r.meta.designer = "test";
  r.meta.source = "test";
  r.meta.world_per_px = 0.05;
  r.meta.world_origin = {-32, 18};
  r.meta.crowd.centroid = {0, 0};
  r.meta.crowd.spread = spread;
  return r;
}

}  // namespace test_util
