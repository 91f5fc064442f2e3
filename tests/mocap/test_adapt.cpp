// test_adapt.cpp - interaction adaptation (mocap/adapt.h): bone lengths exact, contacts kept
// where the naive baseline loses them, identity at scale 1, smooth output, BVH output that
// loads back and follows the solved positions, bad input named; the goal table on the real
// two-person recordings.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "mocap/adapt.h"
#include "mocap/adapt_eval.h"
#include "mocap/synth_bvh.h"
#include "real_data.h"

namespace mi = mocap::interaction;

namespace {

// SYNTHETIC handshake (made here, not recorded): two 8-joint upper bodies (Butepage skeleton)
// 1 m apart facing each other; both right hands meet in the middle and shake up and down at
// 2 Hz while the left arms hang. A faces +X (its right is +Z), B faces -X (its right is -Z).
mi::PairMotion handshake(int frames = 90, double fps = 30) {
  mi::PairMotion m;
  m.skeleton = mi::butepage_skeleton();
  m.fps = fps;
  m.source = "synthetic handshake";
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps, shake = 0.04 * std::sin(2 * M_PI * 2 * t);
    for (int who = 0; who < 2; ++who) {
      const double x0 = who ? 0.5 : -0.5, fwd = who ? -1 : 1, right = who ? -1 : 1;
      mi::Pose p(8);
      p[0] = {x0, 1.2, 0};
      p[1] = {x0, 1.6, 0};
      p[2] = {x0, 1.45, 0.2 * right};
      p[3] = {x0, 1.45, -0.2 * right};
      p[6] = {fwd * -0.02, 1.0 + shake, 0.02 * right};  // right hand, near the middle
      p[4] = 0.5 * (p[2] + p[6]) + mi::Vec3(-0.05 * fwd, -0.12, 0.05 * right);
      p[5] = p[3] + mi::Vec3(0.03 * fwd, -0.26, 0);
      p[7] = p[5] + mi::Vec3(0.05 * fwd, -0.25, 0);
      (who ? m.b : m.a).push_back(p);
    }
  }
  return m;
}

double max_bone_error(const mi::PairMotion& m, const mi::AdaptResult& r) {
  double e = 0;
  for (int p = 0; p < 2; ++p)
    for (int f = 0; f < m.frames(); ++f)
      for (size_t b = 0; b < m.skeleton.bones.size(); ++b) {
        const mi::Pose& po = p ? r.motion.b[f] : r.motion.a[f];
        const auto& bn = m.skeleton.bones[b];
        e = std::max(e, std::abs((po[bn[1]] - po[bn[0]]).norm() - r.bone_length[p][f][b]));
      }
  return e;
}

bool all_finite(const mi::PairMotion& m) {
  for (const auto* v : {&m.a, &m.b})
    for (const auto& p : *v)
      for (const auto& x : p)
        if (!x.allFinite()) return false;
  return true;
}

// Two synthetic boxing takes (CMU-style 16-joint skeleton) as persons A and B, B moved 1.2 m
// along +X and turned to face A.
void boxing_pair(mocap::Motion& a, mocap::Motion& b, int seed = 1) {
  mocap::SynthOptions o;
  o.fps = 30;
  o.seed = seed;
  a = mocap::make_synthetic_take({mocap::SynthKind::kJabLeft, mocap::SynthKind::kCrossRight}, o)
          .motion;
  o.seed = seed + 7;
  b = mocap::make_synthetic_take({mocap::SynthKind::kCombo, mocap::SynthKind::kJabLeft}, o).motion;
  mocap::make_facing_pair(&a, &b);
  a.source = "synthetic_a.bvh";
  b.source = "synthetic_b.bvh";
}

}  // namespace

TEST_CASE(
    "Adaptation: a handshake keeps its hands together where scaling about the roots "
    "pulls them apart",
    "[adapt]") {
  const mi::PairMotion m = handshake();
  for (double scale : {0.7, 0.85, 1.2}) {
    mi::AdaptOptions o;
    o.a.scale = scale;
    mi::AdaptResult r;
    REQUIRE(mi::adapt_interaction(m, o, &r));
    CHECK(r.non_converged.empty());
    REQUIRE(all_finite(r.motion));
    CHECK(max_bone_error(m, r) < 1e-9);
    const mi::AdaptMetrics mt = mi::adapt_metrics(m, r, o);
    REQUIRE(!mt.contacts.empty());
    // The closest pair is the two right hands.
    CHECK(mt.contacts[0].joint_a == 6);
    CHECK(mt.contacts[0].joint_b == 6);
    INFO("scale " << scale << ": baseline " << mt.contacts[0].baseline_error << ", adapted "
                  << mt.contacts[0].adapted_error);
    CHECK(mt.contacts[0].baseline_error > 0.3);
    CHECK(mt.contacts[0].adapted_error < 0.15);
    CHECK(mt.bone_error_mm[1] < 1e-6);
    CHECK(mt.new_penetration_frames[1] == 0);
    CHECK(r.size[0] == Approx(scale));
    CHECK(r.size[1] == Approx(1.0));
  }
}

TEST_CASE("Adaptation: scale 1 leaves the motion as it was, and the output is smooth", "[adapt]") {
  const mi::PairMotion m = handshake();
  mi::AdaptOptions o;
  mi::AdaptResult r;
  REQUIRE(mi::adapt_interaction(m, o, &r));
  double dev = 0;
  for (int f = 0; f < m.frames(); ++f)
    for (int j = 0; j < 8; ++j) {
      dev = std::max(dev, (r.motion.a[f][j] - m.a[f][j]).norm());
      dev = std::max(dev, (r.motion.b[f][j] - m.b[f][j]).norm());
    }
  CHECK(dev < 1e-4);
  o.a.scale = 0.8;
  REQUIRE(mi::adapt_interaction(m, o, &r));
  const mi::AdaptMetrics mt = mi::adapt_metrics(m, r, o);
  // Jerk of the adapted motion stays of the order of the original's (no frame-to-frame noise).
  CHECK(mt.jerk[2] < 2 * mt.jerk[0] + 1.0);
  // The smaller person's torso is lowered towards the floor by its scale.
  CHECK(r.motion.a[0][0].y() < m.a[0][0].y() - 0.05);
}

TEST_CASE("Adaptation: a per-bone scale changes only that bone's length", "[adapt]") {
  const mi::PairMotion m = handshake(30);
  mi::AdaptOptions o;
  o.b.bone_scale.assign(m.skeleton.bones.size(), 1.0);
  o.b.bone_scale[5] = 1.3;  // right forearm (elbow - hand)
  mi::AdaptResult r;
  REQUIRE(mi::adapt_interaction(m, o, &r));
  for (int f = 0; f < m.frames(); ++f) {
    const double orig = (m.b[f][6] - m.b[f][4]).norm();
    CHECK((r.motion.b[f][6] - r.motion.b[f][4]).norm() == Approx(1.3 * orig).margin(1e-9));
    const double upper = (m.b[f][4] - m.b[f][2]).norm();
    CHECK((r.motion.b[f][4] - r.motion.b[f][2]).norm() == Approx(upper).margin(1e-9));
  }
}

TEST_CASE("Adaptation: bad scales and options are rejected with the field and range", "[adapt]") {
  const mi::PairMotion m = handshake(10);
  for (double bad : {0.0, -1.0, 5.5, std::nan("")}) {
    mi::AdaptOptions o;
    o.b.scale = bad;
    mi::AdaptResult r;
    const sim::Status s = mi::adapt_interaction(m, o, &r);
    REQUIRE_FALSE(s);
    CHECK_THAT(s.message(), Catch::Contains("person B scale") && Catch::Contains("(0, 5]"));
  }
  mi::AdaptOptions o;
  o.a.bone_scale = {1.0, 1.0};
  mi::AdaptResult r;
  sim::Status s = mi::adapt_interaction(m, o, &r);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("2 bone scales") && Catch::Contains("7 bones"));
  o = {};
  o.a.bone_scale.assign(7, 1.0);
  o.a.bone_scale[3] = 6;
  s = mi::adapt_interaction(m, o, &r);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("r_shoulder-r_elbow"));
  o = {};
  o.tolerance = 0;
  s = mi::adapt_interaction(m, o, &r);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("tolerance"));
}

TEST_CASE("Adaptation: mismatched people and broken skeletons are named", "[adapt]") {
  mi::PairMotion m = handshake(10);
  m.b.pop_back();
  mi::AdaptResult r;
  sim::Status s = mi::adapt_interaction(m, {}, &r);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("person A has 10 frames, person B 9"));
  m = handshake(10);
  m.a[4][6].x() = std::nan("");
  s = mi::adapt_interaction(m, {}, &r);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("frame 4") && Catch::Contains("r_hand"));
  m = handshake(10);
  m.skeleton.bones.erase(m.skeleton.bones.begin() + 1);  // torso - r_shoulder: arm detached
  s = mi::adapt_interaction(m, {}, &r);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("tree rooted at joint 0"));
}

TEST_CASE("Adaptation: frames that do not converge are named, output stays finite", "[adapt]") {
  const mi::PairMotion m = handshake(12);
  mi::AdaptOptions o;
  o.a.scale = 0.6;
  o.max_iterations = 1;
  o.tolerance = 1e-12;
  mi::AdaptResult r;
  REQUIRE(mi::adapt_interaction(m, o, &r));
  REQUIRE_FALSE(r.non_converged.empty());
  CHECK(r.non_converged[0] == 0);
  CHECK_THAT(r.message, Catch::Contains("did not converge") && Catch::Contains("frames 0"));
  CHECK(all_finite(r.motion));
  CHECK(max_bone_error(m, r) < 1e-9);  // the projection still makes the lengths exact
}

TEST_CASE("Adaptation: BVH pairs with different rates or lengths, or no head, are refused",
          "[adapt]") {
  mocap::Motion a, b;
  boxing_pair(a, b);
  mi::BvhPairInput in;
  std::vector<std::string> w;
  REQUIRE(mi::bvh_pair_for_adapt(a, b, &in, &w));
  CHECK(in.pair.skeleton.joints.size() == 16);
  mocap::Motion c = b;
  c.frame_time = 1.0 / 60;
  sim::Status s = mi::bvh_pair_for_adapt(a, c, &in, &w);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("frame rates differ") && Catch::Contains("60 Hz"));
  c = b;
  c.num_frames -= 5;
  c.values.resize(static_cast<size_t>(c.num_frames) * c.skeleton.num_channels);
  s = mi::bvh_pair_for_adapt(a, c, &in, &w);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("frame counts differ"));
  c = b;
  for (auto& j : c.skeleton.joints)
    if (j.name == "Head") j.name = "Skull";
  s = mi::bvh_pair_for_adapt(a, c, &in, &w);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("synthetic_b.bvh") && Catch::Contains("head"));
}

TEST_CASE(
    "Adaptation: a BVH pair comes out as a BVH pair that loads back and follows the "
    "solved positions",
    "[adapt]") {
  mocap::Motion a, b;
  boxing_pair(a, b);
  mi::BvhPairInput in;
  std::vector<std::string> w;
  REQUIRE(mi::bvh_pair_for_adapt(a, b, &in, &w));
  mi::AdaptOptions o;
  o.a.scale = 0.8;
  o.rigid_pairs = mi::bvh_rigid_pairs(in.a.skeleton, in.pair.skeleton, in.joints_a);
  CHECK_FALSE(o.rigid_pairs.empty());  // the two hips hang off the pelvis
  mi::AdaptResult r;
  REQUIRE(mi::adapt_interaction(in.pair, o, &r));
  CHECK(r.non_converged.empty());
  for (int who = 0; who < 2; ++who) {
    const mocap::Motion& src = who ? in.b : in.a;
    const std::vector<double> scales(in.pair.skeleton.bones.size(), who ? 1.0 : 0.8);
    mocap::Motion out;
    double err = 1;
    REQUIRE(mi::adapted_bvh(src, in.pair.skeleton, who ? in.joints_b : in.joints_a,
                            who ? r.motion.b : r.motion.a, scales, &out, &err));
    // The BVH is stiffer than the solved points (fixed offsets round the CMU clavicles, whose
    // joints are not solved for): the shoulders follow within centimetres, the rest closer.
    INFO("person " << who << ": largest joint error " << err * 1000 << " mm");
    CHECK(err < 0.025);
    // Written and read back: the same hierarchy, the same frames, the same positions.
    mocap::Motion back;
    REQUIRE(mocap::parse_bvh(mocap::write_bvh(out), &back, {}, "adapted.bvh"));
    REQUIRE(back.skeleton.size() == src.skeleton.size());
    for (int j = 0; j < src.skeleton.size(); ++j) {
      CHECK(back.skeleton.joints[j].name == src.skeleton.joints[j].name);
      CHECK(back.skeleton.joints[j].channels == src.skeleton.joints[j].channels);
    }
    REQUIRE(back.num_frames == src.num_frames);
    back.unit_to_metre = src.unit_to_metre;
    std::vector<Eigen::Vector3d> x;
    double reload = 0;
    const std::vector<int>& js = who ? in.joints_b : in.joints_a;
    for (int f = 0; f < back.num_frames; ++f) {
      mocap::forward_kinematics(back.skeleton, back.frame(f), back.unit_to_metre, &x);
      for (size_t k = 0; k < js.size(); ++k)
        reload = std::max(reload, (x[js[k]] - (who ? r.motion.b : r.motion.a)[f][k]).norm());
    }
    CHECK(reload < err + 1e-4);  // %.6g text loses at most a fraction of a millimetre
    // The hands, where the two people meet, follow the solved positions within 2 mm.
    double hands = 0;
    for (int f = 0; f < back.num_frames; ++f) {
      mocap::forward_kinematics(back.skeleton, back.frame(f), back.unit_to_metre, &x);
      for (const char* h : {"right_hand", "left_hand"}) {
        const int k = in.pair.skeleton.joint_index(h);
        hands = std::max(hands, (x[js[k]] - (who ? r.motion.b : r.motion.a)[f][k]).norm());
      }
    }
    CHECK(hands < 0.002);
  }
}

TEST_CASE("Adaptation: a target skeleton gives person A its bone lengths", "[adapt]") {
  mocap::Motion a, b;
  boxing_pair(a, b);
  mi::BvhPairInput in;
  std::vector<std::string> w;
  REQUIRE(mi::bvh_pair_for_adapt(a, b, &in, &w));
  mocap::Motion target = a;
  target.source = "target.bvh";
  for (auto& j : target.skeleton.joints) j.offset *= 1.15;
  std::vector<double> scales;
  REQUIRE(mi::target_skeleton_scales(in, false, target, &scales));
  REQUIRE(scales.size() == in.pair.skeleton.bones.size());
  for (double s : scales) CHECK(s == Approx(1.15).epsilon(0.02));
  for (auto& j : target.skeleton.joints)
    if (j.name == "LeftHand") j.name = "LeftPaw";
  const sim::Status s = mi::target_skeleton_scales(in, false, target, &scales);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("target.bvh") && Catch::Contains("left_hand"));
}

TEST_CASE("Real data: adapted two-person recordings keep contacts, bone lengths and class",
          "[adapt][real][release]") {
  REQUIRE_REAL_DATA(root);
  const std::string dir = root + "/interaction/butepage_hh";
  REQUIRE_REAL_FILE(dir + "/annotation.txt");
  std::vector<mi::ButepageSegment> segs;
  std::vector<std::string> w;
  REQUIRE(mi::load_butepage_dataset(dir, &segs, &w));
  REQUIRE(segs.size() == 24);
  mi::AdaptEvalOptions o;
  mi::AdaptEvalReport rep;
  REQUIRE(mi::evaluate_adaptation(segs, o, &rep));
  REQUIRE(rep.rows.size() == 72);
  for (const auto& r : rep.rows) {
    INFO(r.id << " x" << r.scale << ": worst critical-pair error baseline "
              << r.metrics.worst_baseline_error() << ", adapted "
              << r.metrics.worst_adapted_error());
    CHECK(r.contact_goal_met);
    CHECK(r.metrics.bone_error_mm[1] <= 1.0);
  }
  CHECK(rep.contact_rows > 0);  // the goal is tested somewhere
  CHECK(rep.precision_at_1 >= 0.9);
  CHECK(rep.goals_met());
}
