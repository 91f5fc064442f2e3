// fuzz_eth_ucy.cpp - libFuzzer target for the ETH/UCY text loader (sim::parse_eth_ucy).
// Any input must give either a clip whose tracks are finite and strictly increasing in time,
// or an error naming the source; never a crash, a hang or NaN.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "sim/clip.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  sim::CrowdClip clip;
  std::vector<std::string> warnings;
  sim::EthUcyOptions opts;
  opts.swap_xy = size % 2 == 1;
  const sim::Status s = sim::parse_eth_ucy(text, "fuzz.txt", opts, &clip, &warnings);
  if (!s) {
    if (s.message().rfind("fuzz.txt", 0) != 0) std::abort();  // errors name the source
    return 0;
  }
  if (!(clip.duration > 0) || !std::isfinite(clip.duration)) std::abort();
  for (const auto& tr : clip.tracks) {
    if (tr.t.size() != tr.p.size() || tr.t.empty()) std::abort();
    for (size_t i = 0; i < tr.t.size(); ++i) {
      if (!std::isfinite(tr.t[i]) || !sim::is_finite(tr.p[i])) std::abort();
      if (i > 0 && !(tr.t[i] > tr.t[i - 1])) std::abort();
    }
  }
  const sim::ResampledClip r = sim::resample(clip, 8);
  for (const auto& row : r.pos)
    for (const auto& p : row)
      if (!sim::is_finite(p)) std::abort();
  return 0;
}
