// test_boxing_viewer.cpp - end-to-end tests of crowdctl-boxing-viewer (issue #5's interactive
// viewer) on the real take Boxing_Toes.bvh: the viewer runs headless with a node / an edge
// selected, and its report and screenshot are checked against `crowdctl boxing analyze
// --json` (the same analysis with the same defaults, run by the other program).
#include <stb/stb_image.h>  // implementation compiled in test_game.cpp
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "game_test_util.h"
#include "real_data.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kViewer = CROWDCTL_BINARY_DIR "/tools/boxing_viewer/crowdctl-boxing-viewer";

/// A scratch directory per test process, removed at exit (kept with CROWDCTL_KEEP_TEST_FILES).
fs::path scratch() {
  static test_util::ScratchDir dir("crowdctl_viewer_test_");
  return dir.path;
}

using game_test::run_logged;
using game_test::slurp;
using test_util::kCrowdctl;

/// `crowdctl boxing analyze FILE --json --no-figures`, parsed (the first take).
json analysis_of(const std::string& bvh) {
  static std::map<std::string, json> cache;
  if (cache.count(bvh)) return cache[bvh];
  INFO("crowdctl binary: " << kCrowdctl << " (build the crowdctl target)");
  REQUIRE(fs::exists(kCrowdctl));
  const std::string out = (scratch() / "analysis.json").string();
  const std::string cmd = "'" + kCrowdctl + "' boxing analyze '" + bvh +
                          "' --json --no-figures --out '" + (scratch() / "an").string() + "' > '" +
                          out + "' 2>/dev/null";
  REQUIRE(std::system(cmd.c_str()) == 0);
  std::ifstream f(out);
  json j = json::parse(f);
  REQUIRE(j["takes"].size() == 1);
  cache[bvh] = j["takes"][0];
  return cache[bvh];
}

json run_viewer(const std::string& bvh, const std::string& args, const std::string& name) {
  INFO("viewer binary: " << kViewer << " (build crowdctl-boxing-viewer, CROWDCTL_BUILD_GAME=ON)");
  REQUIRE(fs::exists(kViewer));
  const std::string report = (scratch() / (name + ".json")).string();
  const std::string log = (scratch() / (name + ".log")).string();
  const int rc = run_logged(
      "'" + kViewer + "' '" + bvh + "' --headless " + args + " --report '" + report + "'", log);
  INFO(slurp(log));
  REQUIRE(rc == 0);
  std::ifstream f(report);
  REQUIRE(f.good());
  return json::parse(f);
}

}  // namespace

TEST_CASE("boxing viewer: selecting a Fat Node highlights exactly its edges and shows its counts",
          "[game][boxing_viewer][real]") {
  REQUIRE_REAL_DATA(data);
  const std::string bvh = data + "/boxing/assimp_boxing_toes/Boxing_Toes.bvh";
  REQUIRE_REAL_FILE(bvh);
  const json an = analysis_of(bvh);
  // The node touched by the most Fat Edges (ties: the lowest id).
  const json& edges = an["fat_edges"];
  int best = -1;
  size_t best_n = 0;
  for (size_t n = 0; n < an["fat_nodes"].size(); ++n) {
    size_t c = 0;
    for (const json& e : edges) c += e["from"] == n || e["to"] == n;
    if (c > best_n) best_n = c, best = static_cast<int>(n);
  }
  REQUIRE(best >= 0);
  std::vector<int> expect_out, expect_in, expect_all;
  for (const json& e : edges) {
    const int id = e["id"], from = e["from"], to = e["to"];
    if (from == best) expect_out.push_back(id);
    if (to == best) expect_in.push_back(id);
    if (from == best || to == best) expect_all.push_back(id);
  }
  const std::string png = (scratch() / "node.png").string();
  json r = run_viewer(
      bvh, "--frames 20 --select-node " + std::to_string(best) + " --screenshot '" + png + "'",
      "node");
  INFO(r["selection"].dump(2));
  // Same analysis as crowdctl (same defaults).
  CHECK(r["takes"][0]["fat_nodes"] == an["fat_nodes"].size());
  CHECK(r["takes"][0]["fat_edges"] == an["fat_edges"].size());
  CHECK(r["takes"][0]["actions"] == an["segments"].size());
  const json& node = r["selection"]["node"];
  REQUIRE(node.is_object());
  CHECK(node["id"] == best);
  CHECK(node["out_edges"].get<std::vector<int>>() == expect_out);
  CHECK(node["in_edges"].get<std::vector<int>>() == expect_in);
  CHECK(node["postures"] == an["fat_nodes"][best]["postures"]);
  CHECK(node["actions"] == an["fat_nodes"][best]["actions"]);
  // What the drawing code highlighted in its last frame.
  CHECK(r["highlighted_edges"].get<std::vector<int>>() == expect_all);
  CHECK(r["frames_shown"].empty());  // no edge selected: nothing plays
  // An id outside the graph is refused, naming the option.
  const std::string log = (scratch() / "badnode.log").string();
  CHECK(run_logged("'" + kViewer + "' '" + bvh + "' --headless --frames 2 --select-node 999",
                   log) == 1);
  CHECK(slurp(log).find("--select-node 999") != std::string::npos);

  // The screenshot is the window (1280 x 720), not blank: the white graph canvas with
  // coloured curves on it, and the dark skeleton panel.
  int w = 0, h = 0, ch = 0;
  unsigned char* px = stbi_load(png.c_str(), &w, &h, &ch, 3);
  REQUIRE(px != nullptr);
  CHECK(w == 1280);
  CHECK(h == 720);
  long white = 0, coloured = 0, dark = 0;
  for (int i = 0; i < w * h; ++i) {
    const int R = px[3 * i], G = px[3 * i + 1], B = px[3 * i + 2];
    if (R > 245 && G > 245 && B > 245) ++white;
    if (std::max({R, G, B}) - std::min({R, G, B}) > 60) ++coloured;
    if (R < 60 && G < 60 && B < 60) ++dark;
  }
  stbi_image_free(px);
  CHECK(white > w * h / 5);
  CHECK(coloured > 2000);
  CHECK(dark > w * h / 10);
}

TEST_CASE("boxing viewer: selecting a Fat Edge plays its member actions one after another",
          "[game][boxing_viewer][real]") {
  REQUIRE_REAL_DATA(data);
  const std::string bvh = data + "/boxing/assimp_boxing_toes/Boxing_Toes.bvh";
  REQUIRE_REAL_FILE(bvh);
  const json an = analysis_of(bvh);
  // The edge with the most members (ties: the lowest id).
  int best = -1;
  size_t best_n = 0;
  for (const json& e : an["fat_edges"])
    if (e["members"].size() > best_n) best_n = e["members"].size(), best = e["id"];
  REQUIRE(best >= 0);
  REQUIRE(best_n >= 2);
  const std::vector<int> members = an["fat_edges"][best]["members"].get<std::vector<int>>();
  // Frames to play every member once at x4 (100 fps take, 60 display frames per second), + 30.
  int frames_needed = 30;
  for (int m : members) {
    const json& s = an["segments"][m];
    frames_needed +=
        static_cast<int>((s["end"].get<int>() - s["start"].get<int>() + 1) / 100.0 / 4.0 * 60.0) +
        2;
  }
  json r = run_viewer(bvh,
                      "--frames " + std::to_string(frames_needed) + " --speed 4 --select-edge " +
                          std::to_string(best),
                      "edge");
  const json& e = r["selection"]["edge"];
  REQUIRE(e.is_object());
  CHECK(e["id"] == best);
  CHECK(e["from"] == an["fat_edges"][best]["from"]);
  CHECK(e["to"] == an["fat_edges"][best]["to"]);
  std::vector<int> got;
  for (const json& m : e["members"]) got.push_back(m["action"]);
  CHECK(got == members);
  // Every frame shown belongs to the action it was shown for, and that action is a member.
  const json& shown = r["frames_shown"];
  REQUIRE(shown.size() == static_cast<size_t>(frames_needed));
  std::vector<int> order;
  for (const json& s : shown) {
    const int f = s[0], a = s[1];
    INFO("frame " << f << " action " << a);
    REQUIRE(std::find(members.begin(), members.end(), a) != members.end());
    CHECK(f >= an["segments"][a]["start"].get<int>());
    CHECK(f <= an["segments"][a]["end"].get<int>());
    if (order.empty() || order.back() != a) order.push_back(a);
  }
  // The members play in order, one after another (each reached once in this many frames).
  REQUIRE(order.size() >= members.size());
  for (size_t i = 0; i < members.size(); ++i) CHECK(order[i] == members[i]);
  // Within a member the frames advance (x4 of 100 fps at 60 Hz: ~6.7 frames per step).
  CHECK(shown[1][0].get<int>() > shown[0][0].get<int>());
}

TEST_CASE("boxing viewer: an unreadable take is refused naming the file, --help works",
          "[game][boxing_viewer]") {
  REQUIRE(fs::exists(kViewer));
  const std::string bad = (scratch() / "bad.bvh").string();
  {
    std::ofstream f(bad);
    f << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Yposition "
         "Zposition\n}\nMOTION\nFrames: x\n";
  }
  const std::string log = (scratch() / "bad.log").string();
  CHECK(run_logged("'" + kViewer + "' '" + bad + "' --headless --frames 2", log) == 1);
  CHECK(slurp(log).find("bad.bvh") != std::string::npos);
  CHECK(run_logged("'" + kViewer + "' --help", log) == 0);
  CHECK(slurp(log).find("--select-edge") != std::string::npos);
}

TEST_CASE(
    "boxing viewer: every graph label stays inside its canvas and clear of the others, at any "
    "window size",
    "[game][boxing_viewer][real]") {
  REQUIRE_REAL_DATA(data);
  const std::string bvh = data + "/boxing/assimp_boxing_toes/Boxing_Toes.bvh";
  REQUIRE_REAL_FILE(bvh);
  const json an = analysis_of(bvh);
  const size_t fat_labels = an["fat_nodes"].size() + an["fat_edges"].size();
  for (const std::string size : {"", "--width 640 --height 400", "--width 1920 --height 1080"}) {
    INFO("window " << (size.empty() ? "default 1280 x 720" : size));
    const json r = run_viewer(bvh, "--frames 3 " + size, "labels");
    // One label per Fat Node and per Fat Edge, placed by the figures' pass: none cut off by the
    // canvas edge, none overlapping another label or a node as drawn.
    CHECK(r["labels"]["drawn"] == fat_labels);
    CHECK(r["labels"]["outside"] == 0);
    CHECK(r["labels"]["overlaps"] == 0);
    const json ra = run_viewer(bvh, "--frames 3 --tab action " + size, "labels_action");
    CHECK(ra["labels"]["drawn"].get<int>() > 0);
    CHECK(ra["labels"]["outside"] == 0);
  }
}

TEST_CASE("boxing viewer: the Fat Graph fits its canvas and --zoom scales it about the centre",
          "[game][boxing_viewer][real]") {
  REQUIRE_REAL_DATA(data);
  const std::string bvh = data + "/boxing/assimp_boxing_toes/Boxing_Toes.bvh";
  REQUIRE_REAL_FILE(bvh);
  const json fit = run_viewer(bvh, "--frames 3", "view_fit");
  const json zoom = run_viewer(bvh, "--frames 3 --zoom 2", "view_zoom2");
  const json c = fit["fat_view"]["canvas"];  // x, y, w, h
  const double cx = c[0].get<double>() + 0.5 * c[2].get<double>();
  const double cy = c[1].get<double>() + 0.5 * c[3].get<double>();
  const json& n1 = fit["fat_view"]["node_centres_px"];
  const json& n2 = zoom["fat_view"]["node_centres_px"];
  REQUIRE(n1.size() == fit["takes"][0]["fat_nodes"].get<size_t>());
  REQUIRE(n2.size() == n1.size());
  for (size_t i = 0; i < n1.size(); ++i) {
    INFO("node " << i);
    const double x = n1[i][0].get<double>(), y = n1[i][1].get<double>();
    // Fitted: every node centre inside the canvas.
    CHECK(x > c[0].get<double>());
    CHECK(x < c[0].get<double>() + c[2].get<double>());
    CHECK(y > c[1].get<double>());
    CHECK(y < c[1].get<double>() + c[3].get<double>());
    // Zoom 2 about the canvas centre.
    CHECK(std::abs(n2[i][0].get<double>() - (cx + 2 * (x - cx))) < 0.5);
    CHECK(std::abs(n2[i][1].get<double>() - (cy + 2 * (y - cy))) < 0.5);
  }
  CHECK(zoom["fat_view"]["zoom"].get<double>() == 2.0);
  // The landmark postures along the edges are drawn (at the fit: every edge has at least one).
  CHECK(fit["landmarks_drawn"].get<size_t>() >= fit["takes"][0]["fat_edges"].get<size_t>());
  // Out of range: refused with the range.
  const std::string log = (scratch() / "zoom_bad.log").string();
  CHECK(run_logged("'" + kViewer + "' '" + bvh + "' --headless --frames 2 --zoom 9", log) != 0);
  CHECK(slurp(log).find("--zoom") != std::string::npos);
}
