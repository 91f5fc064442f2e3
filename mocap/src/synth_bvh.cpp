// synth_bvh.cpp - synthetic boxing takes with planted actions (see synth_bvh.h).
#include "mocap/synth_bvh.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace mocap {

const char* synth_kind_name(SynthKind k) {
  switch (k) {
    case SynthKind::kStep:
      return "step";
    case SynthKind::kJabLeft:
      return "jab_left";
    case SynthKind::kCrossRight:
      return "cross_right";
    case SynthKind::kCombo:
      return "combo";
    case SynthKind::kHook:
      return "hook_left";
    case SynthKind::kCrouch:
      return "crouch";
    case SynthKind::kRise:
      return "rise";
  }
  return "?";
}

namespace {

enum J {
  kHips,
  kSpine,
  kChest,
  kNeck,
  kHead,
  kHeadEnd,
  kLSh,
  kLArm,
  kLFore,
  kLHand,
  kLHandEnd,
  kRSh,
  kRArm,
  kRFore,
  kRHand,
  kRHandEnd,
  kLUp,
  kLLeg,
  kLFoot,
  kLToe,
  kLToeEnd,
  kRUp,
  kRLeg,
  kRFoot,
  kRToe,
  kRToeEnd,
  kNumJ
};

Skeleton make_skeleton() {
  struct Def {
    const char* name;
    int parent;
    double x, y, z;
    bool end;
  };
  const Def defs[kNumJ] = {
      {"Hips", -1, 0, 0, 0, false},
      {"Spine", kHips, 0, 10, 0, false},
      {"Chest", kSpine, 0, 20, 0, false},
      {"Neck", kChest, 0, 20, 0, false},
      {"Head", kNeck, 0, 8, 0, false},
      {"Head_End", kHead, 0, 15, 0, true},
      {"LeftShoulder", kChest, 5, 18, 0, false},
      {"LeftArm", kLSh, 12, 0, 0, false},
      {"LeftForeArm", kLArm, 0, -28, 0, false},
      {"LeftHand", kLFore, 0, -25, 0, false},
      {"LeftHand_End", kLHand, 0, -8, 0, true},
      {"RightShoulder", kChest, -5, 18, 0, false},
      {"RightArm", kRSh, -12, 0, 0, false},
      {"RightForeArm", kRArm, 0, -28, 0, false},
      {"RightHand", kRFore, 0, -25, 0, false},
      {"RightHand_End", kRHand, 0, -8, 0, true},
      {"LeftUpLeg", kHips, 9, -5, 0, false},
      {"LeftLeg", kLUp, 0, -42, 0, false},
      {"LeftFoot", kLLeg, 0, -42, 0, false},
      {"LeftToeBase", kLFoot, 0, -6, 12, false},
      {"LeftToeBase_End", kLToe, 0, 0, 5, true},
      {"RightUpLeg", kHips, -9, -5, 0, false},
      {"RightLeg", kRUp, 0, -42, 0, false},
      {"RightFoot", kRLeg, 0, -42, 0, false},
      {"RightToeBase", kRFoot, 0, -6, 12, false},
      {"RightToeBase_End", kRToe, 0, 0, 5, true},
  };
  Skeleton sk;
  for (const Def& d : defs) {
    Joint j;
    j.name = d.name;
    j.parent = d.parent;
    j.offset = Eigen::Vector3d(d.x, d.y, d.z);
    j.end_site = d.end;
    j.first_channel = sk.num_channels;
    if (!d.end) {
      if (d.parent < 0) j.channels = {Channel::kXpos, Channel::kYpos, Channel::kZpos};
      j.channels.insert(j.channels.end(), {Channel::kZrot, Channel::kXrot, Channel::kYrot});
    }
    sk.num_channels += static_cast<int>(j.channels.size());
    sk.joints.push_back(j);
  }
  return sk;
}

/// Smooth bump on [0, 1]: 0 at the ends, 1 in the middle (sin^2).
double bump(double u) {
  if (u <= 0 || u >= 1) return 0;
  const double s = std::sin(3.14159265358979323846 * u);
  return s * s;
}
double smoothstep(double u) {
  if (u <= 0) return 0;
  if (u >= 1) return 1;
  return u * u * (3 - 2 * u);
}

/// Channel index of a rotation (0 = Z, 1 = X, 2 = Y) of joint j (ZXY order; root has 3 first).
int rot(const Skeleton& sk, int j, int zxy) {
  return sk.joints[j].first_channel + (j == kHips ? 3 : 0) + zxy;
}
constexpr int Z = 0, X = 1, Y = 2;

}  // namespace

SynthTake make_synthetic_take(const std::vector<SynthKind>& script, const SynthOptions& o) {
  SynthTake take;
  Motion& m = take.motion;
  m.skeleton = make_skeleton();
  const Skeleton& sk = m.skeleton;
  m.frame_time = 1.0 / o.fps;
  m.units = Units::kCentimetres;
  m.unit_to_metre = 0.01;
  m.source = "<synthetic>";
  const double sp = o.speed > 0 ? o.speed : 1.0;
  auto dur = [&](SynthKind k) {
    switch (k) {
      case SynthKind::kStep:
        return 0.9 / sp;
      case SynthKind::kJabLeft:
      case SynthKind::kCrossRight:
        return 0.35 / sp;
      case SynthKind::kHook:
        return 0.45 / sp;
      case SynthKind::kCombo:
        return (0.35 + 0.15 + 0.35) / sp;
      case SynthKind::kCrouch:
      case SynthKind::kRise:
        return 0.9 / sp;
    }
    return 0.5;
  };
  // Timeline.
  struct Item {
    SynthKind kind;
    double t0, t1;
  };
  std::vector<Item> items;
  double t = o.rest;
  bool low = false;  // in the low stance
  for (SynthKind k : script) {
    if ((k == SynthKind::kCrouch && low) || (k == SynthKind::kRise && !low)) continue;  // no-op
    if (k == SynthKind::kCrouch || k == SynthKind::kRise) low = k == SynthKind::kCrouch;
    items.push_back({k, t, t + dur(k)});
    t += dur(k) + o.rest;
  }
  const int n = static_cast<int>(std::ceil(t * o.fps)) + 1;
  m.num_frames = n;
  m.values.assign(static_cast<size_t>(n) * sk.num_channels, 0.0);
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double hips_y = 5 + 42 + 42 + 6;
  const int nk = static_cast<int>(std::ceil(t * 30.0)) + 3;
  std::vector<std::vector<double>> knots(nk, std::vector<double>(sk.num_channels, 0.0));
  for (auto& kn : knots)
    for (int j = 0; j < sk.size(); ++j) {
      const Joint& jt = sk.joints[j];
      for (size_t c = 0; c < jt.channels.size(); ++c) {
        const bool is_pos = jt.channels[c] == Channel::kXpos || jt.channels[c] == Channel::kYpos ||
                            jt.channels[c] == Channel::kZpos;
        kn[jt.first_channel + c] = gauss(rng) * (is_pos ? o.noise_cm : o.noise_deg);
      }
    }
  for (int f = 0; f < n; ++f) {
    const double tf = f / o.fps;
    double* v = m.frame(f);
    // Guard stance.
    double root_z = 0;
    v[0] = 0;
    v[1] = hips_y;
    v[rot(sk, kLArm, X)] = -40;
    v[rot(sk, kLFore, X)] = -110;
    v[rot(sk, kRArm, X)] = -40;
    v[rot(sk, kRFore, X)] = -110;
    v[rot(sk, kLArm, Z)] = 10;
    v[rot(sk, kRArm, Z)] = -10;
    // Steps so far move the root forward 15 cm each; the stance's knee bend lowers the root.
    double bend = 0;  // 0 upright .. 1 low stance
    for (const Item& it : items) {
      const double u = (tf - it.t0) / (it.t1 - it.t0);
      switch (it.kind) {
        case SynthKind::kStep: {
          root_z += 15 * smoothstep(u);
          const double b = bump(u);
          v[rot(sk, kLUp, X)] += -45 * b;
          v[rot(sk, kLLeg, X)] += 80 * b;
          v[rot(sk, kLFoot, X)] += -15 * b;
          break;
        }
        case SynthKind::kJabLeft:
        case SynthKind::kCrossRight: {
          const bool left = it.kind == SynthKind::kJabLeft;
          const double b = bump(u);
          v[rot(sk, left ? kLArm : kRArm, X)] += -45 * b;
          v[rot(sk, left ? kLFore : kRFore, X)] += 105 * b;
          v[rot(sk, kChest, Y)] += (left ? -10 : 10) * b;
          break;
        }
        case SynthKind::kHook: {
          const double b = bump(u);
          v[rot(sk, kLArm, Z)] += 70 * b;
          v[rot(sk, kLArm, X)] += -40 * b;
          v[rot(sk, kLFore, X)] += 20 * b;
          v[rot(sk, kChest, Y)] += 30 * b;
          break;
        }
        case SynthKind::kCombo: {
          const double T = it.t1 - it.t0;
          const double a = 0.35 / sp / T, g = 0.15 / sp / T;
          const double b1 = bump(u / a), b2 = bump((u - a - g) / a);
          v[rot(sk, kLArm, X)] += -45 * b1;
          v[rot(sk, kLFore, X)] += 105 * b1;
          v[rot(sk, kRArm, X)] += -45 * b2;
          v[rot(sk, kRFore, X)] += 105 * b2;
          v[rot(sk, kChest, Y)] += -10 * b1 + 10 * b2;
          break;
        }
        case SynthKind::kCrouch:
        case SynthKind::kRise: {
          // A step on the spot (the left foot lifts and lands where it was) while the knees
          // bend or straighten, so the stance changes between two double-support states.
          const double b = bump(u);
          v[rot(sk, kLUp, X)] += -45 * b;
          v[rot(sk, kLLeg, X)] += 80 * b;
          v[rot(sk, kLFoot, X)] += -15 * b;
          bend += (it.kind == SynthKind::kCrouch ? 1 : -1) * smoothstep((u - 0.3) / 0.4);
          break;
        }
      }
    }
    // Hip and ankle flex by the same angle, the knee by twice it: the shank's forward lean
    // cancels the thigh's, so the feet stay flat where they were and the pelvis drops by
    // (thigh + shank) * (1 - cos).
    const double kLowDeg = 40;
    const double th = kLowDeg * bend;
    for (int up : {kLUp, kRUp}) v[rot(sk, up, X)] += -th;
    for (int leg : {kLLeg, kRLeg}) v[rot(sk, leg, X)] += 2 * th;
    for (int ft : {kLFoot, kRFoot}) v[rot(sk, ft, X)] += -th;
    v[1] -= 84 * (1 - std::cos(th * 3.14159265358979323846 / 180));
    v[2] = root_z;
    // Noise: smooth (knots every 1/30 s, smoothstep between), so its size is the same at any fps.
    const double kt = tf * 30.0;
    const int k0 = static_cast<int>(std::floor(kt));
    const double w = smoothstep(kt - k0);
    for (int c = 0; c < sk.num_channels; ++c) v[c] += (1 - w) * knots[k0][c] + w * knots[k0 + 1][c];
  }
  for (const Item& it : items) {
    PlantedAction p;
    p.kind = it.kind;
    p.start = static_cast<int>(std::lround(it.t0 * o.fps));
    p.end = static_cast<int>(std::lround(it.t1 * o.fps));
    switch (it.kind) {
      case SynthKind::kStep:
        p.effective_joints = {"Hips"};
        break;
      case SynthKind::kJabLeft:
      case SynthKind::kHook:
        p.effective_joints = {"LeftHand"};
        break;
      case SynthKind::kCrossRight:
        p.effective_joints = {"RightHand"};
        break;
      case SynthKind::kCombo:
        p.effective_joints = {"LeftHand", "RightHand"};
        break;
      case SynthKind::kCrouch:
      case SynthKind::kRise:
        p.effective_joints = {"LeftFoot"};  // the lifted foot moves against the pelvis
        break;
    }
    take.planted.push_back(p);
  }
  return take;
}

void make_facing_pair(Motion* a, Motion* b, int max_frames) {
  const int n = std::min({a->num_frames, b->num_frames, max_frames});
  for (Motion* m : {a, b}) {
    m->num_frames = n;
    m->values.resize(static_cast<size_t>(n) * m->skeleton.num_channels);
  }
  const Joint& root = b->skeleton.joints[0];
  for (int f = 0; f < n; ++f)
    for (size_t c = 0; c < root.channels.size(); ++c) {
      double& v = b->frame(f)[root.first_channel + c];
      if (root.channels[c] == Channel::kXpos) v += 120;
      if (root.channels[c] == Channel::kYrot) v += 180;
    }
}

}  // namespace mocap
