// test_cli_adapt.cpp - `crowdctl interaction adapt` run as the real program: on a real hand
// shake it writes the adapted pair, the figure and the metrics, and brings the hands back
// together where scaling about the root leaves them apart; bad scales and an output directory
// that is a user's file are refused with the option named, and the file is kept.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "program_run.h"
#include "real_data.h"
#include "scratch_dir.h"

namespace fs = std::filesystem;

namespace {

using namespace test_util;

Run adapt(const std::string& args) {
  return run_in_scratch(q(kCrowdctl) + " interaction adapt " + args);
}

}  // namespace

TEST_CASE("interaction adapt: a real hand shake with person A at 0.7 meets again",
          "[tools][adapt][real]") {
  REQUIRE_REAL_DATA(root);
  const std::string data = root + "/interaction/butepage_hh";
  REQUIRE_REAL_FILE(data + "/annotation.txt");
  const std::string out = scratch("shake");
  const Run r = adapt("--data '" + data + "' --pair shaking/pair_1_rec_0 --scale-a 0.7 --out '" +
                      out + "' --json");
  INFO(r.err);
  REQUIRE(r.code == 0);
  for (const char* f : {"adapt.png", "metrics.json", "shaking_pair_1_rec_0_user_1.txt",
                        "shaking_pair_1_rec_0_user_2.txt"}) {
    INFO(f);
    CHECK(fs::file_size(out + "/" + f) > 100);
  }
  const nlohmann::json m = nlohmann::json::parse(test_util::read_file(out + "/metrics.json"));
  CHECK(nlohmann::json::parse(r.out) == m);  // --json prints what metrics.json holds
  CHECK(m["size_a"].get<double>() == 0.7);
  CHECK(m["bone_error_max_mm"]["adapted"].get<double>() < 1.0);
  CHECK(m["non_converged_frames"].empty());
  // The closest pair of the original (the right hands): off by more than 30 % when each person
  // is scaled about its root, within 15 % adapted.
  REQUIRE(!m["contacts"].empty());
  const nlohmann::json& c = m["contacts"][0];
  CHECK(c["baseline_error"].get<double>() > 0.3);
  CHECK(c["adapted_error"].get<double>() < 0.15);
}

TEST_CASE("interaction adapt: bad scales and an output that is a file are refused",
          "[tools][adapt]") {
  for (const char* bad : {"0", "-1", "6", "nan", "inf", "x"}) {
    INFO("--scale-a " << bad);
    const Run r =
        adapt(std::string("--pair 0 --scale-a ") + bad + " --out '" + scratch("bad") + "'");
    CHECK(r.code != 0);
    CHECK(r.err.find("--scale-a") != std::string::npos);
    CHECK(!fs::exists(scratch("bad")));
  }
  const std::string file = scratch("keep.txt");
  {
    std::ofstream f(file);
    f << "the user's notes\n";
  }
  REQUIRE_REAL_DATA(root);
  const std::string data = root + "/interaction/butepage_hh";
  REQUIRE_REAL_FILE(data + "/annotation.txt");
  const Run r = adapt("--data '" + data + "' --pair 0 --scale-a 0.8 --out '" + file + "'");
  CHECK(r.code != 0);
  CHECK(!r.err.empty());
  CHECK(test_util::read_file(file) == "the user's notes\n");
}
