// fuzz_recording.cpp - libFuzzer target: the touch recording parser (.touch.jsonl), the MMG /
// Gester JSON loader, and everything downstream of a parsed recording (touch stream ->
// gesture -> features), which must never crash, hang or produce NaN.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "control/features.h"
#include "control/mmg.h"
#include "control/touch.h"
#include "fuzz_touch_common.h"

static void check_downstream(const control::Recording& rec) {
  fuzz_touch::check_gesture_features(rec);
  control::Gesture g;
  if (control::recording_to_gesture(rec, &g)) {
    std::vector<float> f;
    if (!control::extract_features(g, control::FeatureParams(), &f)) std::abort();  // has a sample
  }
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > (1 << 16)) return 0;  // keep runs fast; the parsers are line/JSON based
  const std::string text(reinterpret_cast<const char*>(data), size);
  control::Recording rec;
  std::vector<std::string> warnings;
  if (control::parse_recording(text, "fuzz", &rec, &warnings)) {
    check_downstream(rec);
    control::Recording back;
    if (!control::parse_recording(control::recording_to_jsonl(rec), "fuzz-roundtrip", &back))
      std::abort();
    if (back.events.size() != rec.events.size()) std::abort();
  }
  control::Recording m;
  if (control::parse_mmg(text, "fuzz", &m)) check_downstream(m);
  return 0;
}
