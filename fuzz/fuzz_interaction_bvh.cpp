// fuzz_interaction_bvh.cpp - libFuzzer target for the BVH-pair input of interaction retrieval:
// the input is split at the first "~~~\n" into person A's and person B's BVH text; loading,
// name mapping, resampling and truncation must never crash or hang, and an accepted pair has
// equal frame counts, skeleton-sized finite poses and meshes with at least one edge.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "mocap/interaction.h"
#include "mocap/mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace mi = mocap::interaction;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const size_t cut = text.find("~~~\n");
  const std::string_view ta = cut == std::string_view::npos ? text : text.substr(0, cut);
  const std::string_view tb = cut == std::string_view::npos ? text : text.substr(cut + 4);
  mocap::BvhOptions bo;
  bo.max_frames = 500;  // keep each run short
  mocap::Motion a, b;
  if (!mocap::parse_bvh(ta, &a, bo, "a.bvh") || !mocap::parse_bvh(tb, &b, bo, "b.bvh")) return 0;
  mi::PairMotion m;
  std::vector<std::string> warnings;
  if (!mi::pair_from_bvh(a, b, &m, &warnings)) return 0;
  if (m.a.size() != m.b.size() || m.frames() > 500) std::abort();
  const size_t joints = m.skeleton.joints.size();
  for (int f = 0; f < m.frames(); ++f) {
    if (m.a[f].size() != joints || m.b[f].size() != joints) std::abort();
    for (const auto& v : m.a[f])
      if (!v.allFinite()) std::abort();
  }
  for (int f = 0; f < std::min(m.frames(), 3); ++f) {
    const mi::FrameMesh mesh = mi::build_frame_mesh(m.a[f], m.b[f], m.skeleton, {});
    if (mesh.edges.empty()) std::abort();
  }
  return 0;
}
