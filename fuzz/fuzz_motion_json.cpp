// fuzz_motion_json.cpp - libFuzzer target for sim::motion_from_json (crowdmotion v1 JSON).
// Any input must either be rejected with a message or give a valid motion that round-trips.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "sim/motion.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  sim::CrowdMotion m;
  const sim::Status s = sim::motion_from_json(text, &m);
  if (!s) {
    if (s.message().empty()) std::abort();  // every rejection names its reason
    return 0;
  }
  if (!m.valid()) std::abort();
  sim::CrowdMotion back;
  if (!sim::motion_from_json(sim::motion_to_json(m), &back)) std::abort();
  if (sim::motion_to_json(back) != sim::motion_to_json(m)) std::abort();
  return 0;
}
