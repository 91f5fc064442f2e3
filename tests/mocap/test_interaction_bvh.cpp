// test_interaction_bvh.cpp - two-person input from a pair of BVH files: the skeleton
// definition found by joint names, forward kinematics to metres, resampling of differing
// frame rates, truncation of differing lengths, errors naming the file; a smoke check on the
// real boxing BVH files used as two "persons".
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "mocap/interaction.h"
#include "mocap/retrieval.h"
#include "real_data.h"

namespace mi = mocap::interaction;

namespace {
// A small upper body + legs in centimetres, CMU-style names, small Z offsets so no frame is
// coplanar. `frames` frames at `fps`; the root starts at (x0, 95, x0 / 4), moves along +X by
// `dx` cm per frame, the right shoulder (RightArm; LeftArm if `rotate_left`) rotates by `rot`
// degrees per frame about Z. `head` = false leaves the head out.
std::string small_bvh(int frames, double fps, double x0, double dx, double rot, bool head = true,
                      bool rotate_left = false) {
  std::string s =
      "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition "
      "Zrotation Xrotation Yrotation\n JOINT Spine\n {\n  OFFSET 0 20 3\n  CHANNELS 3 Zrotation "
      "Xrotation Yrotation\n";
  if (head)
    s += "  JOINT Neck\n  {\n   OFFSET 0 25 -2\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
         "   JOINT Head\n   {\n    OFFSET 1 10 2\n    CHANNELS 3 Zrotation Xrotation "
         "Yrotation\n    End Site\n    {\n     OFFSET 0 15 0\n    }\n   }\n  }\n";
  for (const char* side : {"Right", "Left"}) {
    const double sx = side[0] == 'R' ? -1 : 1;
    s += std::string("  JOINT ") + side + "Arm\n  {\n   OFFSET " + std::to_string(18 * sx) +
         " 22 3\n   CHANNELS 3 Zrotation Xrotation Yrotation\n   JOINT " + side +
         "ForeArm\n   {\n    OFFSET " + std::to_string(28 * sx) +
         " 0 5\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    JOINT " + side +
         "Hand\n    {\n     OFFSET " + std::to_string(25 * sx) +
         " 2 -4\n     CHANNELS 3 Zrotation Xrotation Yrotation\n     End Site\n     {\n      "
         "OFFSET " +
         std::to_string(8 * sx) + " 0 0\n     }\n    }\n   }\n  }\n";
  }
  s += " }\n";
  for (const char* side : {"Right", "Left"}) {
    const double sx = side[0] == 'R' ? -1 : 1;
    s += std::string(" JOINT ") + side + "UpLeg\n {\n  OFFSET " + std::to_string(10 * sx) +
         " -5 1\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  JOINT " + side +
         "Leg\n  {\n   OFFSET 0 -45 3\n   CHANNELS 3 Zrotation Xrotation Yrotation\n   JOINT " +
         side +
         "Foot\n   {\n    OFFSET 0 -45 -4\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
         "    End Site\n    {\n     OFFSET 0 -5 10\n    }\n   }\n  }\n }\n";
  }
  s += std::string("}\nMOTION\nFrames: ") + std::to_string(frames) +
       "\nFrame Time: " + std::to_string(1.0 / fps) + "\n";
  const int rot_joints = head ? 15 : 13;  // joints with 3 rotation channels, after the root
  for (int f = 0; f < frames; ++f) {
    s += std::to_string(x0 + dx * f) + " 95 " + std::to_string(x0 / 4) + " 0 0 0";
    for (int j = 0; j < rot_joints; ++j) {
      // Joint order: Spine, [Neck, Head], RightArm, RightForeArm, RightHand, Left..., legs.
      const bool rotated = j == (head ? 3 : 1) + (rotate_left ? 3 : 0);
      if (rotated) {  // appended piece by piece: GCC 12 warns falsely (-Wrestrict) on a + chain
        s += ' ';
        s += std::to_string(rot * f);
        s += " 0 0";
      } else {
        s += " 0 0 0";
      }
    }
    s += "\n";
  }
  return s;
}

mi::PairMotion pair(const std::string& ta, const std::string& tb, std::vector<std::string>& w) {
  mocap::Motion a, b;
  REQUIRE(mocap::parse_bvh(ta, &a, {}, "a.bvh"));
  REQUIRE(mocap::parse_bvh(tb, &b, {}, "b.bvh"));
  mi::PairMotion m;
  const auto s = mi::pair_from_bvh(a, b, &m, &w);
  INFO(s.message());
  REQUIRE(s);
  return m;
}
}  // namespace

TEST_CASE("BVH pairs map joints by name to a labelled skeleton", "[interaction][bvh]") {
  std::vector<std::string> w;
  const mi::PairMotion m = pair(small_bvh(10, 30, 0, 1, 0), small_bvh(10, 30, 120, -1, 0), w);
  CHECK(w.empty());
  REQUIRE(m.skeleton.joints.size() == 16);
  CHECK(m.frames() == 10);
  CHECK(m.fps == Approx(30));
  const int head = m.skeleton.joint_index("head"), rh = m.skeleton.joint_index("right_hand");
  const int lh = m.skeleton.joint_index("left_hand"), lk = m.skeleton.joint_index("left_knee");
  REQUIRE(head >= 0);
  REQUIRE(rh >= 0);
  CHECK(m.skeleton.part[head] == mi::BodyPart::Head);
  CHECK(m.skeleton.part[rh] == mi::BodyPart::RightHand);
  CHECK(m.skeleton.part[lh] == mi::BodyPart::LeftHand);
  CHECK(m.skeleton.part[lk] == mi::BodyPart::LeftLeg);
  CHECK(m.skeleton.bones.size() == 15);  // a tree over the 16 joints
  // Forward kinematics in metres: head at hips + (0, 20 + 25 + 10, 0) cm, root at y = 0.95 m.
  CHECK(m.a[0][head].y() == Approx(0.95 + 0.55));
  CHECK(m.a[0][rh].x() == Approx(-(0.18 + 0.28 + 0.25)));
  CHECK(m.b[3][0].x() == Approx(1.20 - 0.03));  // B's pelvis moves -1 cm a frame
  // Any bone's child end carries the child's part.
  for (size_t k = 0; k < m.skeleton.bones.size(); ++k)
    CHECK(m.skeleton.bone_part(static_cast<int>(k)) == m.skeleton.part[m.skeleton.bones[k][1]]);
}

TEST_CASE("BVH pairs resample a differing frame rate and truncate differing lengths",
          "[interaction][bvh]") {
  std::vector<std::string> w;
  // B at 60 Hz for the same 1 s (61 frames) moving 0.5 cm a frame = 30 cm/s, like A at 30 Hz.
  const mi::PairMotion m = pair(small_bvh(31, 30, 0, 1, 0), small_bvh(61, 60, 100, 0.5, 0), w);
  REQUIRE(!w.empty());
  CHECK(w[0].find("b.bvh") != std::string::npos);
  CHECK(w[0].find("resampled") != std::string::npos);
  CHECK(m.frames() == 31);
  for (int f = 0; f < 31; f += 5) CHECK(m.b[f][0].x() == Approx(1.0 + 0.01 * f).margin(1e-9));
  w.clear();
  const mi::PairMotion t = pair(small_bvh(20, 30, 0, 1, 0), small_bvh(14, 30, 100, 0, 0), w);
  CHECK(t.frames() == 14);
  REQUIRE(w.size() == 1);
  CHECK(w[0].find("20 vs 14 frames; truncated to 14") != std::string::npos);
}

TEST_CASE("BVH pairs reject a person without a head, naming the file and the names tried",
          "[interaction][bvh]") {
  mocap::Motion a, b;
  REQUIRE(mocap::parse_bvh(small_bvh(5, 30, 0, 1, 0), &a, {}, "a.bvh"));
  REQUIRE(mocap::parse_bvh(small_bvh(5, 30, 0, 1, 0, false), &b, {}, "nohead.bvh"));
  mi::PairMotion m;
  std::vector<std::string> w;
  const auto s = mi::pair_from_bvh(a, b, &m, &w);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("nohead.bvh") != std::string::npos);
  CHECK(s.message().find("head") != std::string::npos);
  // A missing file and a NaN value are the BVH loader's errors, naming the file.
  CHECK(mi::load_bvh_pair("/nonexistent/a.bvh", "/nonexistent/b.bvh", &m, &w)
            .message()
            .find("/nonexistent/a.bvh") != std::string::npos);
  std::string bad = small_bvh(3, 30, 0, 1, 0);
  bad.replace(bad.rfind("95"), 2, "nan");
  mocap::Motion c;
  const auto sn = mocap::parse_bvh(bad, &c, {}, "nan.bvh");
  CHECK_FALSE(sn);
  CHECK(sn.message().find("nan.bvh") != std::string::npos);
}

TEST_CASE("BVH pair clips compare like Butepage clips: self 0, people order invariant",
          "[interaction][bvh]") {
  std::vector<std::string> w;
  // A (at x = 0) faces B (at x = 1.1 m) with its left side; its left arm swings.
  const mi::PairMotion m =
      pair(small_bvh(40, 30, 0, 1, 2, true, true), small_bvh(40, 30, 110, -1, 0), w);
  const mi::PairMotion n = pair(small_bvh(40, 30, 0, 1, 0), small_bvh(40, 30, 110, -1, 0), w);
  mi::ClipOptions co;
  co.fps = 5;
  const mi::Clip a = mi::make_clip(m, "a", "", -1, co), b = mi::make_clip(n, "b", "", -1, co);
  const mi::Clip as = mi::make_clip(mi::swapped(m), "as", "", -1, co);
  mi::ClipDistanceOptions o;
  auto dist = [&](const mi::Clip& x, const mi::Clip& y) {
    return mi::clip_distance(x, mi::prepare_clip(x, o.frame), y, mi::prepare_clip(y, o.frame), o);
  };
  CHECK(dist(a, a) == Approx(0).margin(1e-12));
  const double d = dist(a, b);
  CHECK(d > 0.005);  // the left arm rotates in a, not in b
  CHECK(dist(as, b) == Approx(d).epsilon(1e-9));
  // The breakdown sums to the distance and puts more of it on A's swinging left arm and hand
  // than on A's right ones.
  const mi::PartBreakdown br = mi::explain_clip_distance(a, b, o);
  CHECK(br.total() == Approx(d).epsilon(1e-9));
  const double left = br.a[static_cast<int>(mi::BodyPart::LeftArm)] +
                      br.a[static_cast<int>(mi::BodyPart::LeftHand)];
  CHECK(left > br.a[static_cast<int>(mi::BodyPart::RightArm)] +
                   br.a[static_cast<int>(mi::BodyPart::RightHand)]);
}

TEST_CASE("Real data: two boxing BVH files (different rates and skeletons) as a pair",
          "[interaction][bvh][real]") {
  REQUIRE_REAL_DATA(root);
  mi::PairMotion m;
  std::vector<std::string> w;
  const auto s =
      mi::load_bvh_pair(root + "/boxing/assimp_boxing_toes/Boxing_Toes.bvh",
                        root + "/boxing/bandai_namco_ds1/dataset-1_punch_normal_001.bvh", &m, &w);
  INFO(s.message());
  REQUIRE(s);
  CHECK(m.skeleton.joints.size() == 16);
  bool resampled = false;
  for (const auto& x : w) resampled = resampled || x.find("resampled") != std::string::npos;
  CHECK(resampled);  // 100 Hz and 30 Hz
  CHECK(m.fps == Approx(100));
  REQUIRE(m.frames() > 100);
  mi::ClipOptions co;
  const mi::Clip c = mi::make_clip(mi::slice(m, 0, 300), "boxing", "", -1, co);
  REQUIRE(!c.meshes.empty());
  for (const auto& fm : c.meshes) CHECK(!fm.edges.empty());
}
