// test_synth.cpp - synthetic-designer models: styles, determinism, realistic sampling,
// intentions derived from the clips' motion.
#include <catch2/catch.hpp>
#include <cmath>
#include <set>

#include "content/library.h"
#include "control/features.h"
#include "control/synth.h"

using namespace control;

namespace {
sim::CrowdClip clip(const std::string& name) {
  sim::CrowdClip c;
  REQUIRE(content::make_clip(name, 40, 7, &c));
  return c;
}
}  // namespace

TEST_CASE("synth: at least 8 distinct styles covering the required kinds", "[synth]") {
  const auto& st = designer_styles();
  REQUIRE(st.size() >= 8);
  std::set<std::string> names;
  bool one = false, two = false, hand = false, hands = false, fast = false, slow = false,
       mirrored = false, screens = false;
  for (const auto& s : st) {
    names.insert(s.name);
    one |= s.fingers == 1 && s.hands == 1;
    two |= s.fingers == 2 && s.hands == 1;
    hand |= s.fingers >= 4;
    hands |= s.hands == 2;
    fast |= s.speed >= 2;
    slow |= s.speed <= 0.5;
    mirrored |= s.mirrored;
    screens |= s.screen_dpi >= 250;
  }
  CHECK(names.size() == st.size());
  CHECK((one && two && hand && hands && fast && slow && mirrored && screens));
  CHECK(find_designer_style("sloppy") != nullptr);
  CHECK(find_designer_style("nope") == nullptr);
}

TEST_CASE("synth: deterministic for a seed, different across seeds", "[synth]") {
  const sim::CrowdClip c = clip("split2_x");
  const DesignerStyle& s = *find_designer_style("sloppy");
  auto a = synthesize_gestures(c, c.label, s, 3, 11), b = synthesize_gestures(c, c.label, s, 3, 11),
       d = synthesize_gestures(c, c.label, s, 3, 12);
  REQUIRE(a.size() == 3);
  for (int i = 0; i < 3; ++i) CHECK(recording_to_jsonl(a[i]) == recording_to_jsonl(b[i]));
  CHECK(recording_to_jsonl(a[0]) != recording_to_jsonl(d[0]));
  CHECK(recording_to_jsonl(a[0]) != recording_to_jsonl(a[1]));
}

TEST_CASE("synth: every style draws every library clip as a valid, realistic recording",
          "[synth]") {
  int zero_dt = 0, total_dt = 0;
  for (const auto& spec : content::clip_library()) {
    const sim::CrowdClip c = clip(spec.name);
    for (const DesignerStyle& s : designer_styles()) {
      auto recs = synthesize_gestures(c, spec.label, s, 1, 3);
      REQUIRE(recs.size() == 1);
      const Recording& r = recs[0];
      INFO(spec.name << " / " << s.name);
      CHECK(r.meta.designer == "synthetic:" + s.name);
      CHECK(r.meta.clip == spec.name);
      CHECK(r.meta.screen_w == s.screen_w);
      REQUIRE(r.events.size() >= 4);
      // Round trip through the file format.
      Recording q;
      REQUIRE(parse_recording(recording_to_jsonl(r), "synth", &q));
      Gesture g;
      REQUIRE(recording_to_gesture(q, &g));
      CHECK(g.dropped_samples == 0);
      CHECK(g.duration > 0.05);
      CHECK(g.duration < 10);
      int concurrent = 0;
      for (const auto& tr : g.tracks) concurrent += tr.t.front() < 0.1 * g.duration;
      if (s.hands == 2) CHECK(concurrent >= 4);
      std::vector<float> f;
      REQUIRE(extract_features(g, FeatureParams(), &f));
      for (float v : f) REQUIRE(std::isfinite(v));
      for (size_t i = 1; i < r.events.size(); ++i) {
        REQUIRE(r.events[i].t >= r.events[i - 1].t);
        REQUIRE(r.events[i].x >= 0);
        REQUIRE(r.events[i].x < s.screen_w);
      }
      // Sampling: distinct report times 1/240 .. 1/20 s apart, some repeated (dt = 0).
      // Between strokes the finger is up for less than the 150 ms grace period.
      int down = 0;
      double last_t = -1;
      for (const auto& e : r.events) {
        if (last_t >= 0 && e.t != last_t) {
          const double dt = e.t - last_t;
          CHECK(dt >= 0.4 / s.sample_hz);
          if (down > 0)
            CHECK(dt <= 8.0 / s.sample_hz);  // a few repeated reports in a row
          else
            CHECK(dt < 0.15);
        }
        if (e.type == TouchType::Down) ++down;
        if (e.type == TouchType::Up) --down;
        last_t = e.t;
      }
      CHECK(recording_to_gestures(q).size() == 1);
      for (size_t i = 1; i < r.events.size(); ++i)
        if (r.events[i].finger == r.events[i - 1].finger) {
          ++total_dt;
          zero_dt += r.events[i].t == r.events[i - 1].t;
        }
    }
  }
  CHECK(zero_dt > 0);
  CHECK(zero_dt < total_dt / 4);
}

TEST_CASE("synth: finger counts follow the style", "[synth]") {
  const sim::CrowdClip c = clip("move_e_10m");
  auto fingers = [&](const char* style) {
    auto r = synthesize_gestures(c, c.label, *find_designer_style(style), 1, 5)[0];
    Gesture g;
    REQUIRE(recording_to_gesture(r, &g));
    return static_cast<int>(g.tracks.size());
  };
  CHECK(fingers("one_finger") == 1);
  CHECK(fingers("two_fingers") == 2);
  CHECK(fingers("whole_hand") >= 4);
  CHECK(fingers("two_hands") == 6);
}

TEST_CASE("synth: the intention comes from the clip's motion", "[synth]") {
  SECTION("Should drag east for a crowd walking east") {
    auto g = intended_gesture(clip("move_e_10m"), "move_e");
    CHECK(g.kind == "drag");
    CHECK(g.translation.x > 1);
    CHECK(std::abs(g.translation.y) < 0.3 * g.translation.x);
  }
  SECTION("Should spread for an expansion and pinch for a contraction") {
    auto e = intended_gesture(clip("expand_2x"), "expand");
    CHECK(e.kind == "spread");
    CHECK(e.scale == Approx(2).epsilon(0.2));
    auto c = intended_gesture(clip("contract_half"), "contract");
    CHECK(c.kind == "pinch");
    CHECK(c.scale < 0.8);
  }
  SECTION("Should twist with the rotation's sign") {
    CHECK(intended_gesture(clip("rotate_ccw_90"), "rotate_ccw").rotation ==
          Approx(M_PI / 2).epsilon(0.25));
    CHECK(intended_gesture(clip("rotate_cw_90"), "rotate_cw").rotation ==
          Approx(-M_PI / 2).epsilon(0.25));
  }
  SECTION("Should split along the split axis into the right number of parts") {
    auto x = intended_gesture(clip("split2_x"), "split2_x");
    CHECK(x.parts == 2);
    CHECK(std::abs(x.axis.x) > 0.9);
    auto y = intended_gesture(clip("split2_y"), "split2_y");
    CHECK(std::abs(y.axis.y) > 0.9);
    CHECK(intended_gesture(clip("split3_fan"), "split3_fan").parts == 3);
  }
  SECTION("Should fall back to the label when the motion type is unknown") {
    sim::CrowdClip c = clip("expand_2x");
    c.motion_type = "";
    CHECK(intended_gesture(c, "expand").kind == "spread");
  }
}

TEST_CASE("synth: different screens give different pixels but the same local gesture", "[synth]") {
  const sim::CrowdClip c = clip("move_n_10m");
  DesignerStyle a = *find_designer_style("two_fingers");
  DesignerStyle b = a;
  b.screen_w = 1080;
  b.screen_h = 1920;
  b.screen_dpi = 420;
  auto ra = synthesize_gestures(c, c.label, a, 1, 9)[0],
       rb = synthesize_gestures(c, c.label, b, 1, 9)[0];
  CHECK(ra.meta.world_per_px != rb.meta.world_per_px);
  Gesture ga, gb;
  REQUIRE(recording_to_gesture(ra, &ga));
  REQUIRE(recording_to_gesture(rb, &gb));
  std::vector<float> fa, fb;
  REQUIRE(extract_features(ga, FeatureParams(), &fa));
  REQUIRE(extract_features(gb, FeatureParams(), &fb));
  const auto tr = feature_layout().groups[0];  // a copy: the layout is a temporary
  // Final centroid displacement (in units of the gesture's size) agrees: a drag north.
  CHECK(fa[tr.end - 1] == Approx(fb[tr.end - 1]).margin(0.1));
  CHECK(fa[tr.end - 1] > 0.9);
  CHECK(std::fabs(fa[tr.end - 2]) < 0.3);
}
