// fuzz_evemu.cpp - libFuzzer target: the evemu-record parser (multi-touch protocol B) and
// everything downstream of a parsed recording (touch stream -> gesture -> features, the
// recording round trip), which must never crash, hang or produce NaN.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "control/evemu.h"
#include "control/features.h"
#include "control/touch.h"
#include "fuzz_touch_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > (1 << 16)) return 0;  // keep runs fast; the parser is line based
  const std::string text(reinterpret_cast<const char*>(data), size);
  control::Recording rec;
  control::EvemuInfo info;
  std::vector<std::string> warnings;
  (void)control::looks_like_evemu(text);
  if (!control::parse_evemu(text, "fuzz", &rec, control::EvemuOptions(), &info, &warnings))
    return 0;
  if (rec.events.empty()) std::abort();  // success means at least one touch
  if (!(rec.meta.screen_w > 0) || !(rec.meta.screen_h > 0) || !std::isfinite(rec.meta.screen_w) ||
      !std::isfinite(rec.meta.screen_h))
    std::abort();
  double last = 0;
  int down = 0;
  for (const control::TouchEvent& e : rec.events) {
    if (!std::isfinite(e.x) || !std::isfinite(e.y) || !std::isfinite(e.t)) std::abort();
    if (e.t < last) std::abort();  // times never go back
    last = e.t;
    down += e.type == control::TouchType::Down ? 1 : e.type == control::TouchType::Up ? -1 : 0;
    if (down < 0) std::abort();  // an Up always follows its Down
  }
  if (down != 0) std::abort();  // every finger is lifted by the end
  fuzz_touch::check_gesture_features(rec);
  control::Recording back;
  if (!control::parse_recording(control::recording_to_jsonl(rec), "fuzz-roundtrip", &back))
    std::abort();
  return 0;
}
