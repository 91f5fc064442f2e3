// test_butepage.cpp - the Butepage two-person text loader on generated text and the real files.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "mocap/butepage.h"
#include "real_data.h"

namespace mi = mocap::interaction;

namespace {
std::string frame_line(double dt, double base) {
  std::ostringstream s;
  s << dt << " 8";
  for (int j = 0; j < 8; ++j) s << " " << base + j << " " << 1000 + j << " " << 2000 + j;
  return s.str();
}
std::string temp_dir(const std::string& name) {
  auto p = std::filesystem::temp_directory_path() / ("crowdctl_butepage_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}
void write(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}
}  // namespace

TEST_CASE("Butepage person files parse to metres and skip truncated lines", "[butepage]") {
  const std::string text = frame_line(0.033, 10) + "\n" + frame_line(0.034, 20) + "\n" +
                           frame_line(0.033, 30).substr(0, 60);
  mi::ButepagePerson p;
  std::vector<std::string> warnings;
  REQUIRE(mi::parse_butepage_person(text, "u1.txt", &p, &warnings));
  REQUIRE(p.poses.size() == 2);
  CHECK(p.skipped_lines == 1);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("u1.txt:3") != std::string::npos);
  CHECK(p.poses[1][3].x() == Approx(0.023));
  CHECK(p.poses[1][3].y() == Approx(1.003));
  CHECK(p.dt[0] == Approx(0.033));
}

TEST_CASE("Butepage loader rejects NaN, bad joint counts and extra fields naming the line",
          "[butepage]") {
  mi::ButepagePerson p;
  std::vector<std::string> w;
  const std::string good = frame_line(0.03, 1);
  const size_t at = good.find(" 1001 ");
  const std::string nan_line = good.substr(0, at) + " nan " + good.substr(at + 6);
  auto s = mi::parse_butepage_person(frame_line(0.03, 0) + "\n" + nan_line + "\n", "f.txt", &p, &w);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("f.txt:2") != std::string::npos);
  CHECK(s.message().find("nan") != std::string::npos);

  const std::string line0 = frame_line(0.03, 0);
  const size_t at8 = line0.find(" 8 ");
  const std::string bad_count = line0.substr(0, at8) + " 7 " + line0.substr(at8 + 3);
  s = mi::parse_butepage_person(bad_count, "g.txt", &p, &w);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("g.txt:1") != std::string::npos);

  s = mi::parse_butepage_person(frame_line(0.03, 0) + " 5", "h.txt", &p, &w);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("27 fields") != std::string::npos);

  s = mi::parse_butepage_person("abcd" + line0.substr(4), "i.txt", &p, &w);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("dt") != std::string::npos);

  s = mi::parse_butepage_person("", "empty.txt", &p, &w);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("empty.txt") != std::string::npos);
}

TEST_CASE("a short Butepage line in the middle of a file is an error naming its line, not a skip",
          "[butepage]") {
  // Skipping it would pair every later frame with the partner's next one.
  const std::string text = frame_line(0.033, 10) + "\n" + frame_line(0.033, 20).substr(0, 60) +
                           "\n" + frame_line(0.033, 30) + "\n";
  mi::ButepagePerson p;
  std::vector<std::string> w;
  auto s = mi::parse_butepage_person(text, "mid.txt", &p, &w);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("mid.txt:2") != std::string::npos);
  CHECK(s.message().find("expected 26") != std::string::npos);
  SECTION("Should still accept a cut last line followed by blank lines") {
    REQUIRE(mi::parse_butepage_person(
        frame_line(0.033, 10) + "\n" + frame_line(0.033, 20).substr(0, 60) + "\n\n  \n", "end.txt",
        &p, &w));
    CHECK(p.poses.size() == 1);
    CHECK(p.skipped_lines == 1);
  }
  SECTION("Should refuse an absurd dt with the range") {
    const std::string line = frame_line(0.033, 10);
    s = mi::parse_butepage_person("1e300" + line.substr(line.find(' ')), "dt.txt", &p, &w);
    REQUIRE_FALSE(s);
    CHECK(s.message().find("dt.txt:1") != std::string::npos);
    CHECK(s.message().find("[0, 3600]") != std::string::npos);
  }
}

TEST_CASE("Butepage recordings truncate mismatched frame counts and report a missing person",
          "[butepage]") {
  const std::string dir = temp_dir("rec");
  write(dir + "/u1.txt",
        frame_line(0.033, 0) + "\n" + frame_line(0.033, 1) + "\n" + frame_line(0.033, 2) + "\n");
  write(dir + "/u2.txt", frame_line(0.033, 5) + "\n" + frame_line(0.033, 6) + "\n");
  mi::PairMotion m;
  std::vector<std::string> w;
  REQUIRE(mi::load_butepage_recording(dir + "/u1.txt", dir + "/u2.txt", &m, &w));
  CHECK(m.frames() == 2);
  CHECK(m.b.size() == 2);
  CHECK(m.fps == Approx(1 / 0.033));
  bool warned = false;
  for (const auto& s : w) warned = warned || s.find("truncated both to 2") != std::string::npos;
  CHECK(warned);
  CHECK(mi::validate(m));

  auto s = mi::load_butepage_recording(dir + "/u1.txt", dir + "/missing.txt", &m, &w);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("missing.txt") != std::string::npos);
  CHECK(s.message().find("person 2") != std::string::npos);
}

TEST_CASE("Butepage annotations parse and bad lines are rejected", "[butepage]") {
  std::vector<mi::ButepageAnnotation> a;
  REQUIRE(mi::parse_butepage_annotations("w 1 0 29 270 0\n\ns 2 1 41 350 1\n", "ann", &a));
  REQUIRE(a.size() == 2);
  CHECK(a[1].class_name == "shaking");
  CHECK(a[1].line == 3);
  CHECK(a[1].leader == 1);
  auto s = mi::parse_butepage_annotations("x 1 0 29 270 0\n", "ann", &a);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("ann:1") != std::string::npos);
  s = mi::parse_butepage_annotations("w 1 0 300 270 0\n", "ann", &a);
  REQUIRE_FALSE(s);
  s = mi::parse_butepage_annotations("w 1 0 29 270 2\n", "ann", &a);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("leader") != std::string::npos);
}

TEST_CASE("Butepage data sets load segments and clamp stops beyond the recording", "[butepage]") {
  const std::string dir = temp_dir("set");
  std::string u;
  for (int f = 0; f < 10; ++f) u += frame_line(0.033, f) + "\n";
  write(dir + "/waving/pair_1_rec_0_user_1.txt", u);
  write(dir + "/waving/pair_1_rec_0_user_2.txt", u);
  write(dir + "/annotation.txt", "w 1 0 2 5 0\nw 1 0 3 20 1\n");
  std::vector<mi::ButepageSegment> segs;
  std::vector<std::string> w;
  REQUIRE(mi::load_butepage_dataset(dir, &segs, &w));
  REQUIRE(segs.size() == 2);
  CHECK(segs[0].motion.frames() == 4);
  CHECK(segs[1].motion.frames() == 7);
  CHECK(segs[0].motion.a[0][0].x() == Approx(0.002));
  CHECK_FALSE(w.empty());
  write(dir + "/annotation.txt", "s 1 0 2 5 0\n");
  auto s = mi::load_butepage_dataset(dir, &segs, &w);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("shaking/pair_1_rec_0_user_1.txt") != std::string::npos);
}

TEST_CASE("Butepage real data: every annotated segment loads, warnings are counted",
          "[butepage][real]") {
  REQUIRE_REAL_DATA(root);
  const std::string dir = root + "/interaction/butepage_hh";
  std::vector<mi::ButepageSegment> segs;
  std::vector<std::string> w;
  auto s = mi::load_butepage_dataset(dir, &segs, &w);
  INFO(s.message());
  REQUIRE(s);
  CHECK(segs.size() == 24);
  for (const auto& seg : segs) {
    CHECK(mi::validate(seg.motion));
    CHECK(seg.motion.fps == Approx(30).margin(2));
    CHECK(seg.motion.frames() >= 100);
  }
  // Pair 0's shaking recording 1 (not annotated) has different counts and truncated last lines.
  mi::PairMotion m;
  std::vector<std::string> w2;
  REQUIRE(mi::load_butepage_recording(dir + "/shaking/pair_0_rec_1_user_1.txt",
                                      dir + "/shaking/pair_0_rec_1_user_2.txt", &m, &w2));
  CHECK(m.frames() == 44);
  CHECK(w2.size() == 3);  // two truncated lines + the frame-count truncation
}

TEST_CASE("Butepage skeleton joints match the data's geometry", "[butepage][real]") {
  REQUIRE_REAL_DATA(root);
  // The inferred identities: head highest, shoulders symmetric about the torso joint, hands at
  // the ends of the arm chains (shoulder-elbow-hand bone lengths plausible for adults).
  mi::PairMotion m;
  std::vector<std::string> w;
  const std::string d = root + "/interaction/butepage_hh/waving/pair_1_rec_0_user_";
  REQUIRE_REAL_FILE(d + "1.txt");
  REQUIRE_REAL_FILE(d + "2.txt");
  REQUIRE(mi::load_butepage_recording(d + "1.txt", d + "2.txt", &m, &w));
  const auto& sk = m.skeleton;
  double head_up = 0, sym = 0, upper = 0, fore = 0;
  for (int f = 0; f < m.frames(); ++f) {
    const auto& p = m.a[f];
    head_up += p[1].y() > p[0].y() && p[1].y() > p[2].y() && p[1].y() > p[3].y();
    sym += std::abs((p[2] - p[0]).norm() - (p[3] - p[0]).norm());
    upper += (p[4] - p[2]).norm();
    fore += (p[6] - p[4]).norm();
  }
  const int n = m.frames();
  CHECK(head_up / n > 0.99);
  CHECK(sym / n < 0.03);
  CHECK(upper / n == Approx(0.25).margin(0.07));
  CHECK(fore / n == Approx(0.27).margin(0.08));
  CHECK(sk.joints[6] == "r_hand");
}
