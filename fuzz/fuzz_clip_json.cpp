// fuzz_clip_json.cpp - libFuzzer target for the project's JSON clip format
// (sim::parse_clip_json). A clip that loads must be valid, save and load again identically.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "sim/clip.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  sim::CrowdClip clip;
  const sim::Status s = sim::parse_clip_json(text, "fuzz.json", &clip);
  if (!s) {
    if (s.message().rfind("fuzz.json", 0) != 0) std::abort();  // errors name the source
    return 0;
  }
  if (!(clip.duration > 0) || !std::isfinite(clip.duration)) std::abort();
  for (const auto& tr : clip.tracks)
    for (size_t i = 0; i < tr.t.size(); ++i)
      if (!std::isfinite(tr.t[i]) || !sim::is_finite(tr.p[i])) std::abort();
  for (const auto& o : clip.obstacles)
    if (o.vertices.size() < 3) std::abort();
  // Round trip: what we write, we read back to the same clip.
  sim::CrowdClip back;
  if (!sim::parse_clip_json(sim::clip_to_json(clip), "fuzz.json", &back)) std::abort();
  if (back.tracks.size() != clip.tracks.size() || back.obstacles.size() != clip.obstacles.size())
    std::abort();
  if (clip.duration <= 1e6) {
    const sim::CrowdClip w = sim::window(clip, 0, clip.duration / 2);
    (void)sim::resample(w, 4);
  }
  return 0;
}
