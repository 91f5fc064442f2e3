// test_mmg.cpp - the MMG / Gester-like loader, on small inputs, on a generated large file (its
// memory) and on all 480 real samples.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "control/features.h"
#include "control/mmg.h"
#include "real_data.h"

using namespace control;

TEST_CASE("mmg: strokes become finger down..up, nulls are dropped, dt = 0 kept", "[mmg]") {
  const std::string text = R"({"name":"T","subject":"75","paths":{"Finger":{"strokes":[
    {"x":10,"y":10,"w":null,"t":1000,"stroke_id":0},
    {"x":20,"y":10,"t":1000,"stroke_id":0},
    {"x":null,"y":10,"t":1016,"stroke_id":0},
    {"x":30,"y":10,"t":1016,"stroke_id":0},
    {"x":20,"y":10,"t":1200,"stroke_id":1},
    {"x":20,"y":40,"t":1250,"stroke_id":1}]}}})";
  Recording r;
  std::string label;
  int dropped = -1;
  REQUIRE(parse_mmg(text, "t.json", &r, &label, MmgOptions(), &dropped));
  CHECK(label == "T");
  CHECK(dropped == 1);
  CHECK(r.meta.designer == "mmg:75");
  CHECK(r.meta.source == "mmg");
  REQUIRE(r.events.size() == 7);  // 3 + up, 2 + up
  CHECK(r.events[0].type == TouchType::Down);
  CHECK(r.events[0].t == 0);
  CHECK(r.events[1].t == 0);  // dt = 0 kept
  CHECK(r.events[3].type == TouchType::Up);
  CHECK(r.events[4].type == TouchType::Down);
  CHECK(r.events[4].t == Approx(0.2));
  Gesture g;
  REQUIRE(recording_to_gesture(r, &g));
  CHECK(g.tracks.size() == 2);
  // The crowd sits at the drawing's centre: its local coordinates straddle 0.
  double xmin = 1e9, xmax = -1e9;
  for (const auto& tr : g.tracks)
    for (Vec2 p : tr.p) {
      xmin = std::min(xmin, p.x);
      xmax = std::max(xmax, p.x);
    }
  CHECK(xmin == Approx(-10 / 7.5));  // box 20 x 30 px: spread = 0.25 * 30 = 7.5 px
  CHECK(xmax == Approx(-xmin));
}

TEST_CASE("mmg: Gester-like strokes as arrays", "[mmg]") {
  Recording r;
  REQUIRE(parse_mmg(R"({"strokes":[[[0,0,0],[10,0,16]],[{"x":5,"y":5,"t":40}]]})", "g.json", &r));
  CHECK(r.events.size() == 5);
}

TEST_CASE("mmg: bad files fail with a message", "[mmg]") {
  Recording r;
  auto msg = [&](const std::string& t) {
    Status s = parse_mmg(t, "bad.json", &r);
    return s ? std::string("OK") : s.message();
  };
  CHECK(msg("{").find("bad.json: not valid JSON") == 0);
  CHECK(msg("[]").find("expected a JSON object") != std::string::npos);
  CHECK(msg("{\"paths\":{}}").find("no device with \"strokes\"") != std::string::npos);
  CHECK(msg("{\"paths\":{\"Finger\":{\"strokes\":{}}}}").find("must be an array") !=
        std::string::npos);
  CHECK(msg("{\"strokes\":[{\"x\":null,\"y\":1}]}").find("no point with numeric") !=
        std::string::npos);
  CHECK(msg("{\"strokes\":[1]}").find("holds a number") != std::string::npos);
}

TEST_CASE("mmg: what the reader takes from odd but valid files", "[mmg]") {
  Recording r;
  std::string label;
  SECTION("Should take the last of duplicate keys, as a JSON document does") {
    REQUIRE(parse_mmg(R"({"name":"A","name":"B","strokes":[{"x":1,"x":5,"y":2}]})", "d.json", &r,
                      &label));
    CHECK(label == "B");
    REQUIRE(r.events.size() == 2);
    CHECK(r.events[0].x == 5);
  }
  SECTION("Should read nested or non-numeric coordinates as missing, skipping what they hold") {
    int dropped = -1;
    REQUIRE(parse_mmg(R"({"strokes":[{"x":{"deep":[1,{"x":9}]},"y":2},{"x":"3","y":4},
                        {"x":7,"y":8,"extra":[[1,2],{"y":0}]}]})",
                      "n.json", &r, nullptr, MmgOptions(), &dropped));
    CHECK(dropped == 2);
    REQUIRE(r.events.size() == 2);
    CHECK(r.events[0].x == 7);
    CHECK(r.events[0].y == 8);
  }
  SECTION("Should prefer the Finger device, else take the first device by name") {
    REQUIRE(parse_mmg(R"({"paths":{"Stylus":{"strokes":[{"x":1,"y":1}]},
                        "Finger":{"strokes":[{"x":2,"y":2},{"x":3,"y":3}]}}})",
                      "f.json", &r));
    CHECK(r.events.size() == 3);
    CHECK(r.events[0].x == 2);
    REQUIRE(parse_mmg(R"({"paths":{"zeta":{"strokes":[{"x":1,"y":1}]},"beta":{"nope":1},
                        "alpha":{"strokes":[{"x":4,"y":4},{"x":5,"y":5}]}}})",
                      "o.json", &r));
    CHECK(r.events[0].x == 4);
  }
  SECTION("Should split [x, y, t] strokes and keep a floating stroke_id's integer part") {
    REQUIRE(parse_mmg(R"({"strokes":[{"x":0,"y":0,"stroke_id":1.7},{"x":1,"y":0,"stroke_id":1},
                        {"x":2,"y":0,"stroke_id":1e300}]})",
                      "s.json", &r));
    CHECK(r.events.size() == 5);  // stroke 1: 2 points + up; the absurd id: 1 point + up
  }
  SECTION("Should name the line of a syntax error") {
    Status s = parse_mmg("{\n\"strokes\": [\n{\"x\": 1,, \"y\": 2}]}", "l.json", &r);
    REQUIRE(!s);
    CHECK(s.message().find("l.json: not valid JSON (line 3") == 0);
  }
  SECTION("Should refuse a stroke point that is a short array") {
    Status s = parse_mmg(R"({"strokes":[[[1,2],[3]]]})", "a.json", &r);
    REQUIRE(!s);
    CHECK(s.message().find("a stroke point must be") != std::string::npos);
  }
}

TEST_CASE("mmg: a large file loads in a small multiple of its size", "[mmg][memory]") {
  // A compact MMG file of ~24 MB (every point with the real files' ten fields, the densest
  // form: a JSON document of it takes ~20 times its size). Loaded in a child process whose
  // peak resident memory, less its memory at the fork, is compared with the file's size.
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("crowdctl_mmg_large_" + std::to_string(::getpid()) + ".json"))
                               .string();
  const int points = 240000;
  {
    std::ofstream f(path, std::ios::binary);
    f << R"({"name":"D","subject":"75","date":null,"paths":{"Finger":{"strokes":[)";
    char buf[256];
    for (int i = 0; i < points; ++i) {
      std::snprintf(buf, sizeof buf,
                    R"(%s{"x":%d,"y":%d,"w":null,"z":null,"alpha":null,"beta":null,)"
                    R"("gamma":null,"t":%lld,"stroke_id":%d})",
                    i ? "," : "", 100 + i % 300, 200 + (i * 7) % 250, 1302551050940LL + i * 8LL,
                    i / 40);
      f << buf;
    }
    f << "]}}}\n";
    REQUIRE(f.good());
  }
  const double size_mb = std::filesystem::file_size(path) / 1e6;
  int fds[2];
  REQUIRE(pipe(fds) == 0);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    close(fds[0]);
    rusage before{}, after{};
    getrusage(RUSAGE_SELF, &before);
    Recording r;
    const bool ok = static_cast<bool>(load_any_recording(path, &r));
    getrusage(RUSAGE_SELF, &after);
    const double result[3] = {ok ? 1.0 : 0.0, static_cast<double>(r.events.size()),
                              (after.ru_maxrss - before.ru_maxrss) / 1e3};  // kB -> MB
    const bool sent = write(fds[1], result, sizeof result) == static_cast<ssize_t>(sizeof result);
    _exit(sent ? 0 : 1);
  }
  close(fds[1]);
  double result[3] = {0, 0, 0};
  const bool got = read(fds[0], result, sizeof result) == static_cast<ssize_t>(sizeof result);
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  std::filesystem::remove(path);
  REQUIRE(got);
  REQUIRE(result[0] == 1.0);
  CHECK(result[1] == points + points / 40);  // every point, and an Up per 40-point stroke
  const double ratio = result[2] / size_mb;
  INFO("file " << size_mb << " MB, peak growth " << result[2] << " MB, ratio " << ratio);
#if defined(__SANITIZE_ADDRESS__)
  WARN("AddressSanitizer build: redzones and quarantine inflate memory; ratio " << ratio
                                                                                << " not checked");
#else
  CHECK(ratio < 3.0);
#endif
}

TEST_CASE("mmg: every real MMG finger sample loads and gives finite features", "[mmg][real]") {
  REQUIRE_REAL_DATA(dir);
  const std::filesystem::path root = std::filesystem::path(dir) / "touch/mmg/Finger/75";
  REQUIRE_REAL_FILE(root);
  int files = 0, dropped_total = 0, multi_stroke = 0;
  std::map<std::string, int> per_label;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    if (!e.is_regular_file() || e.path().extension() != ".json") continue;
    Recording r;
    std::string label;
    int dropped = 0;
    Status s = load_mmg(e.path().string(), &r, &label, MmgOptions(), &dropped);
    INFO(e.path().string() << ": " << s.message());
    REQUIRE(s);
    ++files;
    dropped_total += dropped;
    ++per_label[label];
    Recording any;
    REQUIRE(load_any_recording(e.path().string(), &any));
    CHECK(any.events.size() == r.events.size());
    Gesture g;
    REQUIRE(recording_to_gesture(r, &g));
    if (g.tracks.size() > 1) ++multi_stroke;
    std::vector<float> f;
    REQUIRE(extract_features(g, FeatureParams(), &f));
    for (float v : f) REQUIRE(std::isfinite(v));
  }
  CHECK(files == 480);
  CHECK(per_label.size() == 16);
  CHECK(multi_stroke > 100);  // D, H, N, X, ... are multi-stroke symbols
  WARN("MMG: " << files << " files, " << per_label.size() << " symbols, " << multi_stroke
               << " multi-stroke, " << dropped_total << " points dropped");
}
