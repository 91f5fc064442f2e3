// fuzz_butepage.cpp - libFuzzer target for the Butepage two-person text loader: person files
// and annotation files must never crash, hang or yield non-finite positions.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "mocap/butepage.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace mi = mocap::interaction;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  mi::ButepagePerson p;
  std::vector<std::string> warnings;
  if (mi::parse_butepage_person(text, "fuzz.txt", &p, &warnings)) {
    if (p.poses.empty() || p.poses.size() != p.dt.size()) std::abort();
    for (const auto& pose : p.poses) {
      if (pose.size() != 8) std::abort();
      for (const auto& v : pose)
        if (!v.allFinite()) std::abort();
    }
  }
  std::vector<mi::ButepageAnnotation> ann;
  if (mi::parse_butepage_annotations(text, "annotation.txt", &ann)) {
    for (const auto& a : ann)
      if (a.stop < a.start || a.class_name.empty()) std::abort();
  }
  return 0;
}
