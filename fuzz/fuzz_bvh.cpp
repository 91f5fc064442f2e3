// fuzz_bvh.cpp - libFuzzer target for the BVH parser (mocap/bvh.h): parse, then run forward
// kinematics and joint-role lookup on whatever parsed, checking the invariants callers rely on.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "mocap/bvh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > (1u << 20)) return 0;
  mocap::Motion m;
  mocap::BvhOptions opt;
  opt.max_frames = 2000;
  const sim::Status st =
      mocap::parse_bvh(std::string_view(reinterpret_cast<const char*>(data), size), &m, opt);
  if (!st) {
    if (st.message().empty()) std::abort();  // errors must say something
    return 0;
  }
  if (m.values.size() != static_cast<size_t>(m.num_frames) * m.skeleton.num_channels) std::abort();
  if (!(m.frame_time > 0)) std::abort();
  for (const mocap::Joint& j : m.skeleton.joints)
    if (j.first_channel + static_cast<int>(j.channels.size()) > m.skeleton.num_channels)
      std::abort();
  std::vector<Eigen::Vector3d> p;
  for (int f = 0; f < std::min(m.num_frames, 4); ++f)
    mocap::forward_kinematics(m.skeleton, m.frame(f), m.unit_to_metre, &p);
  mocap::JointRoles roles;
  (void)mocap::find_joint_roles(m.skeleton, &roles);
  (void)mocap::write_bvh(m);
  return 0;
}
