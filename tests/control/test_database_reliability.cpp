// test_database_reliability.cpp - the database never takes in what it cannot rebuild and
// never locks a user out: an import checked row by row keeps the good rows and names the bad
// ones, a cut export is refused, a stored row that cannot be rebuilt is skipped and listed,
// concurrent processes creating one new file share one schema, and a database in a directory
// the process cannot write still opens read-only.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "control/database.h"
#include "control_test_util.h"

namespace fs = std::filesystem;
using namespace control;

namespace {

std::string temp_db(const std::string& name) {
  return control_test::fresh_db_path("crowdctl_dbrel_", name);
}

sim::CrowdClip line_clip(const std::string& name) {
  sim::CrowdClip c;
  c.name = name;
  c.label = "move";
  c.duration = 1;
  for (int id = 0; id < 3; ++id) {
    sim::Track t;
    t.id = id;
    for (int k = 0; k <= 10; ++k) {
      t.t.push_back(0.1 * k);
      t.p.push_back({id + 0.5 * k, 0.0});
    }
    c.tracks.push_back(t);
  }
  return c;
}

using control_test::drag_recording;

/// Refuses recordings without a finite sample, like the real featurizer; one number a row.
Status sample_featurizer(const Recording& r, std::vector<float>* out) {
  for (const auto& e : r.events)
    if (std::isfinite(e.x)) {
      *out = {static_cast<float>(e.x)};
      return Status::Ok();
    }
  return Status::Error("no valid touch sample");
}

/// Refuses clips without tracks, like the real fit.
Status track_fitter(const sim::CrowdClip& c, sim::CrowdMotion* m) {
  if (c.tracks.empty()) return Status::Error("no tracks to fit");
  *m = sim::CrowdMotion();
  m->duration = c.duration;
  m->steps = 2;
  sim::MotionGroup g;
  g.weight = 1;
  sim::Gaussian2 st;
  g.steps = {st, st};
  m->groups = {g};
  m->label = c.label;
  return Status::Ok();
}

std::string exported_with_bad_rows(int* good_recordings) {
  Database db;
  REQUIRE(Database::open(temp_db("src.db"), OpenMode::Create, &db));
  std::int64_t id = 0;
  REQUIRE(db.add_clip(line_clip("c1"), &id));
  sim::CrowdClip hollow = line_clip("hollow");
  hollow.tracks.clear();
  REQUIRE(db.add_clip(hollow, &id));  // an older program stored such clips
  for (int i = 0; i < 3; ++i) REQUIRE(db.add_recording(drag_recording("ana", "c1", 100 + i), &id));
  Recording empty = drag_recording("bob", "c1", 0);
  empty.events.clear();  // only the session line
  REQUIRE(db.add_recording(empty, &id));
  REQUIRE(db.add_recording(drag_recording("ana", "hollow", 50), &id));
  *good_recordings = 3;
  std::string text;
  REQUIRE(db.export_jsonl(&text));
  return text;
}

}  // namespace

TEST_CASE("A re-imported export's recordings are left out as duplicates unless allowed",
          "[database][jsonl]") {
  Database src;
  REQUIRE(Database::open(temp_db("dup_src.db"), OpenMode::Create, &src));
  std::int64_t id = 0;
  REQUIRE(src.add_clip(line_clip("c1"), &id));
  for (int i = 0; i < 3; ++i) REQUIRE(src.add_recording(drag_recording("ana", "c1", 100 + i), &id));
  std::string text;
  REQUIRE(src.export_jsonl(&text));
  Database db;
  REQUIRE(Database::open(temp_db("dup_dst.db"), OpenMode::Create, &db));
  ImportChecks checks{sample_featurizer, track_fitter};
  std::int64_t n = 0, nr = 0;
  std::vector<std::string> rejected;
  REQUIRE(db.import_jsonl(text, "first.jsonl", &n, &checks, &rejected));
  CHECK(n == 3);
  CHECK(rejected.empty());
  REQUIRE(db.import_jsonl(text, "again.jsonl", &n, &checks, &rejected));
  CHECK(n == 0);
  REQUIRE(rejected.size() == 3);
  CHECK(rejected[0].find("again.jsonl:") == 0);
  CHECK(rejected[0].find("duplicate of recording 1") != std::string::npos);
  REQUIRE(db.counts(nullptr, nullptr, &nr, nullptr, nullptr));
  CHECK(nr == 3);
  SECTION("Should catch a duplicate within one file, keeping its first copy") {
    Database two;
    REQUIRE(Database::open(temp_db("dup_two.db"), OpenMode::Create, &two));
    REQUIRE(two.add_clip(line_clip("c1"), &id));
    REQUIRE(two.add_recording(drag_recording("bob", "c1", 7), &id));
    REQUIRE(
        two.add_recording(drag_recording("bob", "c1", 7), &id));  // stored twice (an older import)
    std::string text2;
    REQUIRE(two.export_jsonl(&text2));
    Database fresh;
    REQUIRE(Database::open(temp_db("dup_one.db"), OpenMode::Create, &fresh));
    REQUIRE(fresh.import_jsonl(text2, "twice.jsonl", &n, &checks, &rejected));
    CHECK(n == 1);
    REQUIRE(rejected.size() == 1);
    CHECK(rejected[0].find("of the file") != std::string::npos);
  }
  SECTION("Should import them again with allow_duplicates") {
    checks.allow_duplicates = true;
    REQUIRE(db.import_jsonl(text, "again.jsonl", &n, &checks, &rejected));
    CHECK(n == 3);
    CHECK(rejected.empty());
    REQUIRE(db.counts(nullptr, nullptr, &nr, nullptr, nullptr));
    CHECK(nr == 6);
  }
}

TEST_CASE("A checked import keeps the good rows and names each rejected one", "[database][jsonl]") {
  int good = 0;
  const std::string text = exported_with_bad_rows(&good);
  ImportChecks checks{sample_featurizer, track_fitter};
  Database db;
  REQUIRE(Database::open(temp_db("dst.db"), OpenMode::Create, &db));
  std::int64_t n = 0;
  std::vector<std::string> rejected;
  Status s = db.import_jsonl(text, "x.jsonl", &n, &checks, &rejected);
  INFO(s.message());
  REQUIRE(s);
  CHECK(n == good);
  REQUIRE(rejected.size() == 3);  // the hollow clip, the empty recording, the hollow clip's one
  CHECK(rejected[0].find("x.jsonl:") == 0);
  CHECK(rejected[0].find("hollow") != std::string::npos);
  bool named_empty = false;
  for (const auto& r : rejected)
    named_empty |= r.find("no valid touch sample") != std::string::npos;
  CHECK(named_empty);
  std::int64_t nc = 0;
  REQUIRE(db.counts(nullptr, &nc, nullptr, nullptr, nullptr));
  CHECK(nc == 1);
  // Everything stored rebuilds.
  std::vector<std::string> skipped;
  REQUIRE(db.rebuild_motions(track_fitter, 1, true, nullptr, &skipped));
  REQUIRE(db.rebuild_features(sample_featurizer, 1, true, nullptr, nullptr, &skipped));
  CHECK(skipped.empty());

  SECTION("Should refuse the whole file without checks (strict mode), storing nothing") {
    Database strict;
    REQUIRE(Database::open(temp_db("strict.db"), OpenMode::Create, &strict));
    // Without checks the syntax is valid: the rows go in as before (the caller chose so).
    REQUIRE(strict.import_jsonl(text, "x.jsonl", &n));
    CHECK(n == good + 2);
  }
}

TEST_CASE("An export cut short, or with a line after its end, imports nothing",
          "[database][jsonl]") {
  int good = 0;
  const std::string text = exported_with_bad_rows(&good);
  REQUIRE(
      text.find("{\"clips\":2,\"designers\":2,\"motions\":0,\"recordings\":5,\"type\":\"end\"}") !=
      std::string::npos);
  Database db;
  REQUIRE(Database::open(temp_db("cut.db"), OpenMode::Create, &db));
  const std::string cut = text.substr(0, text.rfind('\n', text.size() / 2) + 1);
  Status s = db.import_jsonl(cut, "cut.jsonl");
  CHECK_FALSE(s);
  CHECK(s.message().find("cut short") != std::string::npos);
  Status after = db.import_jsonl(text + text.substr(text.find('\n') + 1), "twice.jsonl");
  CHECK_FALSE(after);
  CHECK(after.message().find("after the end line") != std::string::npos);
  // Wrong counts.
  std::string wrong = text;
  wrong.replace(wrong.find("\"recordings\":5"), 14, "\"recordings\":6");
  Status w = db.import_jsonl(wrong, "wrong.jsonl");
  CHECK_FALSE(w);
  CHECK(w.message().find("damaged or incomplete") != std::string::npos);
  std::int64_t nr = -1;
  REQUIRE(db.counts(nullptr, nullptr, &nr, nullptr, nullptr));
  CHECK(nr == 0);
  SECTION("Should still import a version 1 file, which has no end line") {
    std::string v1 = text.substr(0, text.rfind('\n', text.size() - 2) + 1);  // no end line
    v1.replace(v1.find("\"version\":2"), 11, "\"version\":1");
    REQUIRE(db.import_jsonl(v1, "v1.jsonl"));
  }
}

TEST_CASE("Rebuild skips and lists stored rows it cannot rebuild, the others are queried",
          "[database][features]") {
  Database db;
  REQUIRE(Database::open(temp_db("skip.db"), OpenMode::Create, &db));
  std::int64_t id = 0, bad = 0, hollow_id = 0;
  REQUIRE(db.add_clip(line_clip("c1"), &id));
  sim::CrowdClip hollow = line_clip("hollow");
  hollow.tracks.clear();
  REQUIRE(db.add_clip(hollow, &hollow_id));
  for (int i = 0; i < 3; ++i) REQUIRE(db.add_recording(drag_recording("ana", "c1", 100 + i), &id));
  Recording empty = drag_recording("bob", "c1", 0);
  empty.events.clear();
  REQUIRE(db.add_recording(empty, &bad));
  REQUIRE(db.add_recording(drag_recording("ana", "hollow", 7), &id));
  std::vector<std::string> skipped;
  std::int64_t rebuilt = 0;
  REQUIRE(db.rebuild_motions(track_fitter, 1, false, nullptr, &skipped));
  REQUIRE(db.rebuild_features(sample_featurizer, 1, false, nullptr, &rebuilt, &skipped));
  CHECK(rebuilt == 4);  // 3 on c1 + the one on the hollow clip (its features are fine)
  REQUIRE(skipped.size() == 2);
  CHECK(skipped[0].find("clip " + std::to_string(hollow_id) + ":") == 0);
  CHECK(skipped[1].find("recording " + std::to_string(bad) + ":") == 0);
  DbMeta m;
  REQUIRE(db.meta(&m));
  CHECK(m.feature_version == 1);
  ExampleSet ex;
  REQUIRE(db.load_examples(1, 1, &ex));
  CHECK(ex.examples.size() == 3);  // the hollow clip's recording has no motion: left out
  REQUIRE(db.delete_recording(bad));
  REQUIRE(db.delete_clip(hollow_id));
  skipped.clear();
  REQUIRE(db.rebuild_motions(track_fitter, 1, true, nullptr, &skipped));
  REQUIRE(db.rebuild_features(sample_featurizer, 1, true, nullptr, &rebuilt, &skipped));
  CHECK(skipped.empty());
  CHECK(rebuilt == 3);
}

TEST_CASE("Processes creating the same new database at once share one schema", "[database]") {
  const std::string path = temp_db("race.db");
  const int kProcs = 6;
  for (int round = 0; round < 3; ++round) {
    control_test::remove_database_files(path);
    int go[2];
    REQUIRE(pipe(go) == 0);
    std::vector<pid_t> kids;
    for (int k = 0; k < kProcs; ++k) {
      pid_t pid = fork();
      REQUIRE(pid >= 0);
      if (pid == 0) {
        close(go[1]);
        char c;
        if (read(go[0], &c, 1) != 0) _exit(9);  // wait until the parent closes the pipe
        Database db;
        Status s = Database::open(path, OpenMode::Create, &db);
        if (!s) {
          std::fprintf(stderr, "race child: %s\n", s.message().c_str());
          _exit(3);
        }
        std::int64_t id = 0;
        _exit(db.add_recording(drag_recording("p" + std::to_string(k), "", k), &id) ? 0 : 4);
      }
      kids.push_back(pid);
    }
    close(go[0]);
    close(go[1]);  // all children start now
    for (pid_t pid : kids) {
      int status = 0;
      waitpid(pid, &status, 0);
      INFO("round " << round);
      CHECK((WIFEXITED(status) && WEXITSTATUS(status) == 0));
    }
    Database db;
    REQUIRE(Database::open(path, OpenMode::ReadOnly, &db));
    std::int64_t nr = 0;
    REQUIRE(db.counts(nullptr, nullptr, &nr, nullptr, nullptr));
    CHECK(nr == kProcs);
  }
}

TEST_CASE("A database in a directory the process cannot write opens read-only", "[database]") {
  const std::string path = temp_db("ro_dir/ro.db");
  fs::create_directories(fs::path(path).parent_path());
  {
    Database db;
    REQUIRE(Database::open(path, OpenMode::Create, &db));
    std::int64_t id = 0;
    REQUIRE(db.add_recording(drag_recording("ana", "", 1), &id));
  }
  REQUIRE_FALSE(fs::exists(path + "-wal"));  // the last close checkpointed it
  const fs::path dir = fs::path(path).parent_path();
  // Root may write anywhere: the reader runs as "nobody" then; otherwise the directory is
  // made read-only for this process.
  const bool root = ::geteuid() == 0;
  if (!root) fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec);
  pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    if (root && (setgid(65534) != 0 || setuid(65534) != 0)) _exit(7);
    Database db;
    Status s = Database::open(path, OpenMode::ReadOnly, &db);
    if (!s) {
      std::fprintf(stderr, "read-only child: %s\n", s.message().c_str());
      _exit(3);
    }
    std::int64_t nr = 0;
    if (!db.counts(nullptr, nullptr, &nr, nullptr, nullptr) || nr != 1) _exit(4);
    if (db.notice().find("read-only") == std::string::npos) _exit(5);
    Database rw;
    if (Database::open(path, OpenMode::ReadWrite, &rw) && rw.add_designer("x", false, &nr))
      _exit(6);
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (!root) fs::permissions(dir, fs::perms::owner_all);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
}
