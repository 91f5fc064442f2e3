// fuzz_touch_common.h - what the touch-recording fuzz targets share: a parsed recording goes
// through the touch stream into gestures and features, which must never produce NaN.
#pragma once
#include <cmath>
#include <cstdlib>
#include <vector>

#include "control/features.h"
#include "control/touch.h"

namespace fuzz_touch {

/// Aborts if a gesture of `rec` (touch stream, at most 64 points a track) yields a feature
/// that is not finite.
inline void check_gesture_features(const control::Recording& rec) {
  control::TouchStreamParams p;
  p.max_points_per_track = 64;
  for (const control::Gesture& g : control::recording_to_gestures(rec, p)) {
    std::vector<float> f;
    if (control::extract_features(g, control::FeatureParams(), &f))
      for (float v : f)
        if (!std::isfinite(v)) std::abort();
  }
}

}  // namespace fuzz_touch
