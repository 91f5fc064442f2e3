// test_game_reliability.cpp - crowdctl-game never destroys the recording it replays and
// never runs forever: an output path that is one of the inputs is refused before anything
// is written, and a replay whose timestamps would need an absurd number of headless frames
// (absolute clock times, t = 1e300) is refused with a message instead of looping.
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "control/touch.h"
#include "game_test_util.h"
#include "scratch_dir.h"

namespace fs = std::filesystem;

namespace {

using test_util::q;
using test_util::read_file;
using test_util::scratch;

const std::string kShipped = CROWDCTL_SOURCE_DIR "/game/replays/drag_east.touch.jsonl";

struct Run {
  int code = -1;
  std::string log;
  double seconds = 0;
};

/// Runs the game headless with `args`, killed after `limit_s` (exit code 124 then).
Run game(const std::string& args, int limit_s = 120) {
  static int n = 0;
  const std::string log = scratch("game" + std::to_string(++n) + ".log");
  auto t0 = std::chrono::steady_clock::now();
  Run r;
  r.code = game_test::run_logged(
      "timeout " + std::to_string(limit_s) + " " + q(game_test::game_binary()) + " " + args, log);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.log = read_file(log);
  return r;
}

}  // namespace

TEST_CASE("a --record onto the file being replayed is refused and the file is kept",
          "[game][severe]") {
  const std::string replay = scratch("mine.touch.jsonl");
  fs::copy_file(kShipped, replay, fs::copy_options::overwrite_existing);
  const std::string before = read_file(replay);
  REQUIRE(before.size() > 1000);
  const std::string link = scratch("mine_link.touch.jsonl");
  fs::remove(link);
  fs::create_symlink(replay, link);
  for (const std::string& out : {replay, link}) {
    Run r = game("--headless --frames 30 --replay " + q(replay) + " --record " + q(out));
    INFO(out << ":\n" << r.log);
    CHECK(r.code != 0);
    CHECK(r.log.find("--record") != std::string::npos);
    CHECK(r.log.find("refusing to overwrite an input") != std::string::npos);
    CHECK(read_file(replay) == before);
  }
  SECTION("Should refuse a report or screenshot onto the replay as well") {
    for (const char* opt : {"--report", "--screenshot"}) {
      Run r = game("--headless --frames 30 --replay " + q(replay) + " " + opt + " " + q(replay));
      INFO(opt << ":\n" << r.log);
      CHECK(r.code != 0);
      CHECK(read_file(replay) == before);
    }
  }
}

TEST_CASE("a replay with absolute or absurd timestamps ends with a message, not a hang",
          "[game][severe]") {
  control::Recording rec;
  REQUIRE(control::load_recording(kShipped, &rec));
  std::string expected;
  SECTION("Should refuse 1.7e9 s (a Unix clock) added to every t") {
    for (auto& e : rec.events) e.t += 1.7e9;
    expected = "--frames";  // loads, but would need an absurd number of frames
  }
  SECTION("Should refuse t = 1e300 on the last event") {
    rec.events.back().t = 1e300;
    expected = "outside [0, 1e+10] s";  // the loader's range for t
  }
  const std::string path = scratch("absolute.touch.jsonl");
  REQUIRE(control::save_recording(path, rec));
  Run r = game("--headless --replay " + q(path), 60);
  INFO(r.log);
  CHECK(r.code == 1);
  CHECK(r.log.find("absolute.touch.jsonl") != std::string::npos);
  CHECK(r.log.find(expected) != std::string::npos);
  CHECK(r.seconds < 50);
}

TEST_CASE("numeric options refuse NaN, infinity and out-of-range values with the range", "[game]") {
  for (const char* bad : {"--threshold-factor nan", "--threshold-factor inf", "--replay-delay nan",
                          "--seed -1", "--seed 1e23", "--seed 18446744073709551616", "--frames -5",
                          "--agents 2.5", "--agents 0", "--agents 19", "--agents 20001"}) {
    Run r = game(std::string("--headless ") + bad, 30);
    INFO(bad << ":\n" << r.log);
    CHECK(r.code != 0);
    CHECK(r.log.find("[") != std::string::npos);  // the range is in the message
  }
}

TEST_CASE("the crowd size (--agents): help, check and game agree on [20, 20000]", "[game]") {
  Run help = game("--help", 30);
  CHECK(help.code == 0);
  CHECK(help.log.find("crowd size [20, 20000]") != std::string::npos);
  Run low = game("--headless --agents 19", 30);
  CHECK(low.code != 0);
  CHECK(low.log.find("outside [20, 20000]") != std::string::npos);
  // The largest crowd runs (the scene places what its spawn area fits, and says so).
  Run big = game("--headless --frames 3 --scene open_field --agents 20000", 120);
  INFO(big.log);
  CHECK(big.code == 0);
  CHECK(big.log.find("20000 asked") != std::string::npos);
}

TEST_CASE("the boxing viewer refuses a NaN or out-of-range speed with the range", "[game]") {
  const std::string viewer = CROWDCTL_BINARY_DIR "/tools/boxing_viewer/crowdctl-boxing-viewer";
  if (!fs::exists(viewer)) {
    WARN("crowdctl-boxing-viewer not built; skipped");
    return;
  }
  for (const char* bad : {"nan", "inf", "0", "1e9"}) {
    const std::string log = scratch(std::string("viewer_") + bad + ".log");
    const std::string cmd = "ASAN_OPTIONS=detect_leaks=0 timeout 30 '" + viewer + "' '" + kShipped +
                            "' --speed " + bad + " > '" + log + "' 2>&1";
    int rc = std::system(cmd.c_str());
    INFO("--speed " << bad << ": " << read_file(log));
    CHECK((WIFEXITED(rc) && WEXITSTATUS(rc) != 0));
    CHECK(read_file(log).find("[0.05, 4]") != std::string::npos);
  }
}

TEST_CASE("an output that cannot be written stops the game with exit code 1 at once", "[game]") {
  const std::string missing = scratch("no_such_dir") + "/out";
  Run rec = game("--headless --frames 600 --replay " + q(kShipped) + " --record " +
                 q(missing + ".touch.jsonl"));
  INFO(rec.log);
  CHECK(rec.code == 1);
  CHECK(rec.log.find("--record") != std::string::npos);
  Run shot = game("--headless --frames 5 --screenshot " + q(missing + ".png"));
  INFO(shot.log);
  CHECK(shot.code == 1);
  CHECK(shot.log.find("screenshot") != std::string::npos);
}

TEST_CASE("a --db that does not exist is an error unless --create-db", "[game]") {
  const std::string typo = scratch("typo.db");
  fs::remove(typo);
  Run r = game("--headless --frames 5 --db " + q(typo), 30);
  INFO(r.log);
  CHECK(r.code == 2);
  CHECK(r.log.find("typo.db: no such file") != std::string::npos);
  CHECK_FALSE(fs::exists(typo));
  SECTION("Should refuse a zero-byte file without turning it into a database") {
    { std::ofstream f(typo); }
    Run z = game("--headless --frames 5 --db " + q(typo), 30);
    INFO(z.log);
    CHECK(z.code == 1);
    CHECK(z.log.find("empty file") != std::string::npos);
    CHECK(fs::file_size(typo) == 0);
  }
  SECTION("Should create it with --create-db") {
    Run c = game("--headless --frames 5 --create-db --db " + q(typo), 60);
    INFO(c.log);
    CHECK(c.code == 0);
    CHECK(fs::file_size(typo) > 0);
  }
}

TEST_CASE("asking for more agents than the scene fits is said on stderr", "[game]") {
  Run r = game("--headless --frames 3 --scene canyon --agents 5000", 120);
  INFO(r.log);
  CHECK(r.code == 0);
  CHECK(r.log.find("fits") != std::string::npos);
  CHECK(r.log.find("5000 asked") != std::string::npos);
}

TEST_CASE("a database another process keeps locked stops the game at start-up with the message",
          "[game]") {
  // Another process holds the write lock for the whole run (longer than the 5 s busy
  // timeout): the game cannot bring the examples up to date, says so and exits 1 at once
  // instead of running without its database (where designer saves would fail).
  const std::string db = scratch("locked.db");
  fs::copy_file(game_test::default_db(), db, fs::copy_options::overwrite_existing);
  sqlite3* lock = nullptr;
  REQUIRE(sqlite3_open(db.c_str(), &lock) == SQLITE_OK);
  REQUIRE(sqlite3_exec(lock, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr) == SQLITE_OK);
  Run r = game("--headless --frames 900 --designer locked_out --clip move_e_10m --autosave --db " +
                   q(db) + " --replay " + q(kShipped),
               120);
  sqlite3_exec(lock, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(lock);
  INFO(r.log);
  CHECK(r.code == 1);
  CHECK(r.log.find("database is locked") != std::string::npos);
  CHECK(r.seconds < 60);
}
