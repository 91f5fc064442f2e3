// synth_bvh.h - synthetic boxing takes with planted actions (steps, punches, combos) whose
// segmentation, effective joints and graphs are known in advance. For tests and demos only:
// every figure made from these says "synthetic".
//
// The skeleton is CMU-style (Hips, Spine, Chest, Neck, Head, Left/RightShoulder, *Arm,
// *ForeArm, *Hand, *UpLeg, *Leg, *Foot, *ToeBase), in cm, Y up, ZXY rotation channels, 6 on the
// root. Between actions the boxer stands in guard, both feet on the floor, for `rest` seconds,
// upright or (after a kCrouch) in a low stance.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "mocap/bvh.h"

namespace mocap {

enum class SynthKind : uint8_t {
  kStep,        ///< a step forward with the left foot, then the right foot joins (pelvis moves)
  kJabLeft,     ///< left straight punch, feet planted
  kCrossRight,  ///< right straight punch, feet planted
  kCombo,       ///< left then right punch with a 0.15 s pause, feet planted
  kHook,        ///< left hook: the punch arm swings sideways, body turns
  kCrouch,      ///< a step on the spot into a low stance (40 degrees at hip and ankle, 80 at the
                ///< knee, pelvis lowered so the feet stay flat); later actions start and end in it
                ///< until a kRise (no-op when already low)
  kRise,        ///< a step on the spot back to the upright guard (no-op when upright)
};
const char* synth_kind_name(SynthKind k);

struct SynthOptions {
  double fps = 60;         ///< frames per second [> 0]
  double rest = 0.6;       ///< s of guard stance before, between and after actions [>= 0.3]
  double noise_deg = 0.3;  ///< smooth (30 Hz) Gaussian noise on rotations, degrees [>= 0]
  double noise_cm = 0.1;   ///< Gaussian noise on the root position, cm [>= 0]
  double speed = 1.0;      ///< time scale of every action (2 = twice as fast) [> 0]
  uint64_t seed = 1;
};

/// A planted action: frames (inclusive) of its movement and the joints that drive it.
struct PlantedAction {
  SynthKind kind;
  int start = 0, end = 0;  ///< first/last frame of the movement
  /// "LeftHand", "RightHand"; "Hips" for steps; "LeftFoot" for a crouch / rise
  std::vector<std::string> effective_joints;
};

struct SynthTake {
  Motion motion;
  std::vector<PlantedAction> planted;
};

/// Builds a take doing `script` in order (rest between actions).
SynthTake make_synthetic_take(const std::vector<SynthKind>& script,
                              const SynthOptions& options = {});

/// Two takes as the two people of an interaction: both cut to the shorter one's frames (and
/// to max_frames), b's root moved 120 units (cm: 1.2 m) along +X and turned 180 degrees about
/// Y, so the two stand facing each other.
void make_facing_pair(Motion* a, Motion* b, int max_frames = 1 << 30);

}  // namespace mocap
