// interaction.cpp - skeleton definitions and pair-motion utilities (see interaction.h).
#include "mocap/interaction.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace mocap::interaction {

const char* body_part_name(BodyPart p) {
  switch (p) {
    case BodyPart::Torso:
      return "torso";
    case BodyPart::Head:
      return "head";
    case BodyPart::RightArm:
      return "right_arm";
    case BodyPart::LeftArm:
      return "left_arm";
    case BodyPart::RightHand:
      return "right_hand";
    case BodyPart::LeftHand:
      return "left_hand";
    case BodyPart::RightLeg:
      return "right_leg";
    case BodyPart::LeftLeg:
      return "left_leg";
    default:
      return "?";
  }
}

sim::Status parse_part_mask(const std::string& text, uint32_t* out) {
  uint32_t mask = 0;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item.empty()) continue;
    if (item == "all") {
      mask |= kAllParts;
    } else if (item == "hands") {
      mask |= part_bit(BodyPart::RightHand) | part_bit(BodyPart::LeftHand);
    } else if (item == "arms") {
      mask |= part_bit(BodyPart::RightArm) | part_bit(BodyPart::LeftArm);
    } else if (item == "legs") {
      mask |= part_bit(BodyPart::RightLeg) | part_bit(BodyPart::LeftLeg);
    } else {
      bool found = false;
      for (int p = 0; p < kBodyPartCount; ++p) {
        if (item == body_part_name(static_cast<BodyPart>(p))) {
          mask |= 1u << p;
          found = true;
        }
      }
      if (!found) {
        return sim::Status::Error(
            "unknown body part '" + item +
            "' (expected torso, head, right_arm, left_arm, right_hand, left_hand, "
            "right_leg, left_leg, hands, arms, legs or all)");
      }
    }
  }
  if (mask == 0) return sim::Status::Error("empty body-part list");
  *out = mask;
  return sim::Status::Ok();
}

int Skeleton::joint_index(const std::string& n) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i] == n) return static_cast<int>(i);
  return -1;
}

const Skeleton& butepage_skeleton() {
  static const Skeleton s = [] {
    Skeleton k;
    k.name = "butepage8";
    k.joints = {"torso",   "head",    "r_shoulder", "l_shoulder",
                "r_elbow", "l_elbow", "r_hand",     "l_hand"};
    k.part = {BodyPart::Torso,    BodyPart::Head,    BodyPart::RightArm,  BodyPart::LeftArm,
              BodyPart::RightArm, BodyPart::LeftArm, BodyPart::RightHand, BodyPart::LeftHand};
    // torso-head, torso-shoulders, shoulder-elbow, elbow-hand.
    k.bones = {{0, 1}, {0, 2}, {0, 3}, {2, 4}, {3, 5}, {4, 6}, {5, 7}};
    return k;
  }();
  return s;
}

sim::Status validate(const PairMotion& m) {
  if (m.a.size() != m.b.size())
    return sim::Status::Error(m.source + ": person A has " + std::to_string(m.a.size()) +
                              " frames, person B " + std::to_string(m.b.size()));
  if (!(m.fps > 0) || !std::isfinite(m.fps))
    return sim::Status::Error(m.source + ": frame rate must be > 0, got " + std::to_string(m.fps));
  const size_t nj = m.skeleton.joints.size();
  for (size_t f = 0; f < m.a.size(); ++f) {
    for (int who = 0; who < 2; ++who) {
      const Pose& p = who == 0 ? m.a[f] : m.b[f];
      if (p.size() != nj)
        return sim::Status::Error(m.source + ": frame " + std::to_string(f) + " person " +
                                  (who ? "B" : "A") + " has " + std::to_string(p.size()) +
                                  " joints, skeleton has " + std::to_string(nj));
      for (size_t j = 0; j < nj; ++j)
        if (!p[j].allFinite())
          return sim::Status::Error(m.source + ": frame " + std::to_string(f) + " person " +
                                    (who ? "B" : "A") + " joint " + m.skeleton.joints[j] +
                                    " is not finite");
    }
  }
  return sim::Status::Ok();
}

PairMotion resample(const PairMotion& m, double fps) {
  PairMotion r;
  r.skeleton = m.skeleton;
  r.source = m.source;
  r.fps = fps;
  if (m.frames() == 0 || fps <= 0) return r;
  const double duration = (m.frames() - 1) / m.fps;
  const int n = static_cast<int>(std::floor(duration * fps + 1e-9)) + 1;
  r.a.resize(n);
  r.b.resize(n);
  for (int i = 0; i < n; ++i) {
    const double src = i / fps * m.fps;
    int f0 = std::min(static_cast<int>(std::floor(src)), m.frames() - 1);
    int f1 = std::min(f0 + 1, m.frames() - 1);
    const double t = src - f0;
    const size_t nj = m.a[f0].size();
    r.a[i].resize(nj);
    r.b[i].resize(nj);
    for (size_t j = 0; j < nj; ++j) {
      r.a[i][j] = (1 - t) * m.a[f0][j] + t * m.a[f1][j];
      r.b[i][j] = (1 - t) * m.b[f0][j] + t * m.b[f1][j];
    }
  }
  return r;
}

PairMotion slice(const PairMotion& m, int begin, int end) {
  PairMotion r;
  r.skeleton = m.skeleton;
  r.source = m.source;
  r.fps = m.fps;
  begin = std::clamp(begin, 0, m.frames());
  end = std::clamp(end, begin, m.frames());
  r.a.assign(m.a.begin() + begin, m.a.begin() + end);
  r.b.assign(m.b.begin() + begin, m.b.begin() + end);
  return r;
}

PairMotion swapped(const PairMotion& m) {
  PairMotion r = m;
  std::swap(r.a, r.b);
  return r;
}

}  // namespace mocap::interaction
