// test_database.cpp - the SQLite example database: schema, migrations, refusal of foreign /
// damaged / newer files, transactions, export -> import, feature rebuild on version change.
#include <sqlite3.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "control/database.h"
#include "control_test_util.h"

namespace fs = std::filesystem;
using namespace control;

namespace {

std::string temp_path(const std::string& name) {
  return control_test::fresh_db_path("crowdctl_test_db_", name);
}

std::string read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

void raw_exec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  char* err = nullptr;
  int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  INFO((err ? err : ""));
  sqlite3_free(err);
  sqlite3_close(db);
  REQUIRE(rc == SQLITE_OK);
}

sim::CrowdClip small_clip(const std::string& name, const std::string& label, double dx) {
  sim::CrowdClip c;
  c.name = name;
  c.label = label;
  c.motion_type = label;
  c.provenance = "test";
  c.duration = 2;
  for (int i = 0; i < 3; ++i) {
    sim::Track t;
    t.id = i;
    for (int s = 0; s <= 4; ++s) {
      t.t.push_back(0.5 * s);
      t.p.push_back({i * 1.0 + dx * s / 4.0, 0.5 * i});
    }
    c.tracks.push_back(t);
  }
  return c;
}

Recording small_recording(const std::string& designer, const std::string& clip, double x0) {
  Recording r = control_test::drag_recording(designer, clip, x0);
  r.meta.crowd.spread = 2;
  return r;
}

// A featurizer that needs no gesture code: mean and extent of the event positions.
Status test_featurizer(const Recording& r, std::vector<float>* out) {
  double sx = 0, sy = 0, mn = 1e300, mx = -1e300;
  for (const auto& e : r.events)
    sx += e.x, sy += e.y, mn = std::min(mn, e.x), mx = std::max(mx, e.x);
  double n = std::max<std::size_t>(1, r.events.size());
  *out = {static_cast<float>(sx / n), static_cast<float>(sy / n), static_cast<float>(mx - mn)};
  return Status::Ok();
}

}  // namespace

TEST_CASE("A new database has the current schema and empty tables", "[database]") {
  std::string p = temp_path("new.db");
  Database db;
  REQUIRE(Database::open(p, OpenMode::Create, &db));
  DbMeta m;
  REQUIRE(db.meta(&m));
  CHECK(m.schema_version == kSchemaVersion);
  CHECK(m.feature_version == 0);
  CHECK_FALSE(m.synthetic);
  CHECK_FALSE(m.created.empty());
  std::int64_t d = -1, c = -1, r = -1, f = -1, mo = -1;
  REQUIRE(db.counts(&d, &c, &r, &f, &mo));
  CHECK(d + c + r + f + mo == 0);
  CHECK(db.integrity_check());
  SECTION("Should refuse to open a missing file without Create") {
    Database other;
    Status s = Database::open(temp_path("missing.db"), OpenMode::ReadWrite, &other);
    CHECK_FALSE(s);
    CHECK(s.message().find("no such") != std::string::npos);
  }
}

TEST_CASE("Designers, clips and recordings are added, listed and deleted", "[database]") {
  std::string p = temp_path("crud.db");
  Database db;
  REQUIRE(Database::open(p, OpenMode::Create, &db));
  std::int64_t c1 = 0, c2 = 0;
  REQUIRE(db.add_clip(small_clip("c1", "move", 4), &c1));
  REQUIRE(db.add_clip(small_clip("c2", "rotate", -4), &c2));
  SECTION("Should refuse a duplicate clip name") {
    std::int64_t x;
    Status s = db.add_clip(small_clip("c1", "move", 1), &x);
    CHECK_FALSE(s);
    CHECK(s.message().find("already exists") != std::string::npos);
  }
  std::int64_t r1 = 0, r2 = 0, r3 = 0;
  REQUIRE(db.add_recording(small_recording("alice", "c1", 100), &r1));
  REQUIRE(db.add_recording(small_recording("synthetic:one_finger", "c2", 200), &r2));
  REQUIRE(db.add_recording(small_recording("alice", "", 300), &r3));
  SECTION("Should refuse a recording for an unknown clip") {
    std::int64_t x;
    Status s = db.add_recording(small_recording("bob", "nope", 1), &x);
    CHECK_FALSE(s);
    CHECK(s.message().find("nope") != std::string::npos);
    std::vector<DesignerRow> ds;
    REQUIRE(db.list_designers(&ds));
    CHECK(ds.size() == 2);  // bob was not added: the transaction rolled back
  }
  std::vector<DesignerRow> ds;
  REQUIRE(db.list_designers(&ds));
  REQUIRE(ds.size() == 2);
  CHECK(ds[0].name == "alice");
  CHECK_FALSE(ds[0].synthetic);
  CHECK(ds[0].priority == Approx(kRealDesignerPriority));
  CHECK(ds[1].synthetic);
  CHECK(ds[1].priority == Approx(kSyntheticDesignerPriority));
  std::vector<RecordingRow> rs;
  REQUIRE(db.list_recordings(&rs));
  REQUIRE(rs.size() == 3);
  CHECK(rs[0].clip_id == c1);
  CHECK(rs[2].clip_id == 0);
  Recording back;
  REQUIRE(db.get_recording(r1, &back));
  CHECK(back.meta.designer == "alice");
  CHECK(back.events.size() == 11);
  CHECK(back.events.back().x == Approx(200));
  sim::CrowdClip clip;
  REQUIRE(db.get_clip(c2, &clip));
  CHECK(clip.label == "rotate");
  CHECK(clip.tracks.size() == 3);

  REQUIRE(db.delete_recording(r3));
  CHECK_FALSE(db.delete_recording(r3));
  REQUIRE(db.delete_clip(c1));  // takes r1 with it
  std::int64_t nr = 0, nc = 0;
  REQUIRE(db.counts(nullptr, &nc, &nr, nullptr, nullptr));
  CHECK(nc == 1);
  CHECK(nr == 1);
  REQUIRE(db.delete_designer(ds[1].id));
  REQUIRE(db.counts(nullptr, nullptr, &nr, nullptr, nullptr));
  CHECK(nr == 0);
}

TEST_CASE("An older schema is migrated forward, keeping its data", "[database][migration]") {
  std::string p = temp_path("v1.db");
  REQUIRE(Database::create_at_version(p, 1));
  raw_exec(p, "INSERT INTO designers(name, synthetic) VALUES('synthetic:slow', 1), ('ana', 0)");
  SECTION("Should refuse to migrate when opened read-only") {
    Database db;
    Status s = Database::open(p, OpenMode::ReadOnly, &db);
    CHECK_FALSE(s);
    CHECK(s.message().find("migration") != std::string::npos);
  }
  SECTION("Should migrate to the current version read-write") {
    Database db;
    REQUIRE(Database::open(p, OpenMode::ReadWrite, &db));
    DbMeta m;
    REQUIRE(db.meta(&m));
    CHECK(m.schema_version == kSchemaVersion);
    std::vector<DesignerRow> ds;
    REQUIRE(db.list_designers(&ds));
    REQUIRE(ds.size() == 2);
    CHECK(ds[0].priority == Approx(kSyntheticDesignerPriority));  // v2 migration sets it
    CHECK(ds[1].priority == Approx(kRealDesignerPriority));
    std::vector<std::pair<std::int64_t, std::string>> motions;
    CHECK(db.list_motions(1, &motions));  // table exists now
    CHECK(db.integrity_check());
  }
}

TEST_CASE("Newer, foreign and damaged files are refused and left unchanged", "[database]") {
  SECTION("Should refuse a newer schema") {
    std::string p = temp_path("newer.db");
    {
      Database db;
      REQUIRE(Database::open(p, OpenMode::Create, &db));
    }
    raw_exec(p, "UPDATE meta SET value = '99' WHERE key = 'schema_version'");
    raw_exec(p, "PRAGMA wal_checkpoint(TRUNCATE)");
    std::string before = read_bytes(p);
    Database db;
    Status s = Database::open(p, OpenMode::ReadWrite, &db);
    CHECK_FALSE(s);
    CHECK(s.message().find("newer") != std::string::npos);
    CHECK(read_bytes(p) == before);
  }
  SECTION("Should initialise an SQLite file without any table (a creation that was killed)") {
    std::string p = temp_path("half_created.db");
    raw_exec(p, "PRAGMA journal_mode = WAL");
    Database ro;
    CHECK_FALSE(Database::open(p, OpenMode::ReadOnly, &ro));
    Database db;
    REQUIRE(Database::open(p, OpenMode::ReadWrite, &db));
    DbMeta m;
    REQUIRE(db.meta(&m));
    CHECK(m.schema_version == kSchemaVersion);
  }
  SECTION("Should refuse a text file") {
    std::string p = temp_path("text.db");
    { std::ofstream(p) << "hello, I am not a database\n"; }
    std::string before = read_bytes(p);
    Database db;
    Status s = Database::open(p, OpenMode::Create, &db);
    CHECK_FALSE(s);
    CHECK(s.message().find("not an SQLite") != std::string::npos);
    CHECK(read_bytes(p) == before);
  }
  SECTION("Should refuse somebody else's SQLite file") {
    std::string p = temp_path("foreign.db");
    raw_exec(p, "CREATE TABLE users(id INTEGER, name TEXT); INSERT INTO users VALUES(1, 'x')");
    std::string before = read_bytes(p);
    Database db;
    Status s = Database::open(p, OpenMode::ReadWrite, &db);
    CHECK_FALSE(s);
    CHECK(s.message().find("not a crowdctl") != std::string::npos);
    CHECK(read_bytes(p) == before);
  }
  SECTION("Should refuse or detect a damaged file, never crash") {
    std::string p = temp_path("damaged.db");
    {
      Database db;
      REQUIRE(Database::open(p, OpenMode::Create, &db));
      std::int64_t id;
      REQUIRE(db.add_clip(small_clip("c1", "move", 4), &id));
      for (int i = 0; i < 50; ++i) REQUIRE(db.add_recording(small_recording("a", "c1", i), &id));
    }
    raw_exec(p, "PRAGMA wal_checkpoint(TRUNCATE)");
    std::string bytes = read_bytes(p);
    REQUIRE(bytes.size() > 8192);
    for (std::size_t i = 4096 + 100; i < bytes.size(); i += 7) bytes[i] = static_cast<char>(i * 31);
    { std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes; }
    Database db;
    Status s = Database::open(p, OpenMode::ReadOnly, &db);
    if (s) {
      std::vector<RecordingRow> rs;
      Status l = db.list_recordings(&rs, true);
      Status ic = db.integrity_check();
      CHECK((!l || !ic));  // the damage is reported by one of them
    } else {
      CHECK_FALSE(s.message().empty());
    }
  }
}

TEST_CASE("A failed transaction leaves no trace", "[database]") {
  std::string p = temp_path("txn.db");
  Database db;
  REQUIRE(Database::open(p, OpenMode::Create, &db));
  std::int64_t id;
  REQUIRE(db.add_clip(small_clip("c1", "move", 4), &id));
  Status s = db.transaction([&] {
    std::int64_t rid;
    Status a = db.add_recording(small_recording("a", "c1", 1), &rid);
    if (!a) return a;
    return Status::Error("deliberate failure");
  });
  CHECK_FALSE(s);
  std::int64_t nr = -1, nd = -1;
  REQUIRE(db.counts(&nd, nullptr, &nr, nullptr, nullptr));
  CHECK(nr == 0);
  CHECK(nd == 0);
  // And the database keeps working afterwards.
  REQUIRE(db.add_recording(small_recording("a", "c1", 1), &id));
}

TEST_CASE("Export then import gives back the same content", "[database][jsonl]") {
  std::string p = temp_path("export.db");
  Database db;
  REQUIRE(Database::open(p, OpenMode::Create, &db));
  REQUIRE(db.set_provenance(true, "unit test"));
  std::int64_t c1, c2, id;
  REQUIRE(db.add_clip(small_clip("c1", "move", 4), &c1));
  REQUIRE(db.add_clip(small_clip("c2", "rotate", -2), &c2));
  for (int i = 0; i < 5; ++i)
    REQUIRE(db.add_recording(small_recording("ana", i % 2 ? "c1" : "c2", i), &id));
  REQUIRE(db.add_designer("bob", false, &id, 2.0));
  std::string text;
  REQUIRE(db.export_jsonl(&text));

  std::string q = temp_path("import.db");
  Database db2;
  REQUIRE(Database::open(q, OpenMode::Create, &db2));
  std::int64_t n = 0;
  REQUIRE(db2.import_jsonl(text, "export.jsonl", &n));
  CHECK(n == 5);
  std::string text2;
  REQUIRE(db2.export_jsonl(&text2));
  // Same lines except the meta line (created time of the new file).
  CHECK(text.substr(text.find('\n')) == text2.substr(text2.find('\n')));
  DbMeta m;
  REQUIRE(db2.meta(&m));
  CHECK(m.synthetic);
  CHECK(m.provenance == "unit test");
  std::vector<DesignerRow> ds;
  REQUIRE(db2.list_designers(&ds));
  REQUIRE(ds.size() == 2);
  CHECK(ds[1].priority == Approx(2.0));

  SECTION("Should merge identical clips when imported twice, appending recordings") {
    REQUIRE(db2.import_jsonl(text, "export.jsonl", &n));
    std::int64_t nc, nr;
    REQUIRE(db2.counts(nullptr, &nc, &nr, nullptr, nullptr));
    CHECK(nc == 2);
    CHECK(nr == 10);
  }
}

TEST_CASE("Import rejects bad lines, naming the line, and imports nothing", "[database][jsonl]") {
  std::string p = temp_path("badimport.db");
  Database db;
  REQUIRE(Database::open(p, OpenMode::Create, &db));
  const std::string meta = R"({"type":"meta","format":"crowdctl-db","version":1})";
  auto fails_at = [&](const std::string& text, const std::string& needle) {
    Status s = db.import_jsonl(text, "in.jsonl");
    INFO(s.message());
    CHECK_FALSE(s);
    CHECK(s.message().find(needle) != std::string::npos);
    std::int64_t nd, nr;
    REQUIRE(db.counts(&nd, nullptr, &nr, nullptr, nullptr));
    CHECK(nd == 0);
    CHECK(nr == 0);
  };
  fails_at("", "no meta");
  fails_at(R"({"type":"designer","name":"a"})", "in.jsonl:1");
  fails_at(meta + "\n" + R"({"type":"designer","name":"a"})" + "\n{not json\n", "in.jsonl:3");
  fails_at(meta + "\n" + R"({"type":"designer","name":"a","priority":-1})", "priority");
  fails_at(meta + "\n" + R"({"type":"martian"})", "martian");
  fails_at(meta + "\n" + R"({"type":"recording","designer":"a","events":"garbage"})", "in.jsonl:2");
  fails_at(R"({"type":"meta","format":"crowdctl-db","version":7})", "version");
  int lines = 0;
  CHECK_FALSE(validate_jsonl("[1,2]", "x", &lines));
}

TEST_CASE("Features are rebuilt when the feature version changes", "[database][features]") {
  std::string p = temp_path("features.db");
  Database db;
  REQUIRE(Database::open(p, OpenMode::Create, &db));
  std::int64_t id;
  REQUIRE(db.add_clip(small_clip("c1", "move", 4), &id));
  for (int i = 0; i < 6; ++i) REQUIRE(db.add_recording(small_recording("a", "c1", 10.0 * i), &id));
  int calls = 0;
  Featurizer f = [&](const Recording& r, std::vector<float>* out) {
    ++calls;
    return test_featurizer(r, out);
  };
  std::int64_t rebuilt = 0;
  REQUIRE(db.rebuild_features(f, 1, false, nullptr, &rebuilt));
  CHECK(rebuilt == 6);
  CHECK(calls == 6);
  REQUIRE(db.rebuild_features(f, 1, false, nullptr, &rebuilt));
  CHECK(rebuilt == 0);  // up to date
  // A new recording added with a featurizer gets its features at once.
  REQUIRE(db.add_recording(small_recording("a", "c1", 99), &id, &f));
  CHECK(calls == 7);
  REQUIRE(db.rebuild_features(f, 2, false, nullptr, &rebuilt));
  CHECK(rebuilt == 7);  // version changed: all recomputed
  std::int64_t nf = 0;
  REQUIRE(db.counts(nullptr, nullptr, nullptr, &nf, nullptr));
  CHECK(nf == 7);  // old version dropped
  DbMeta m;
  REQUIRE(db.meta(&m));
  CHECK(m.feature_version == 2);
  REQUIRE(db.rebuild_features(f, 2, true, nullptr, &rebuilt));
  CHECK(rebuilt == 7);  // forced

  sim::CrowdMotion motion;
  motion.steps = 2;
  motion.duration = 2;
  motion.label = "move";
  motion.groups.push_back({1.0, {sim::Gaussian2{}, sim::Gaussian2{{1, 0}, {}}}, {}});
  REQUIRE(db.set_motion(1, motion));
  ExampleSet set;
  REQUIRE(db.load_examples(2, kMotionFitVersion, &set));
  REQUIRE(set.examples.size() == 7);
  CHECK(set.examples[0].features.size() == 3);
  CHECK(set.examples[0].label == "move");
  REQUIRE(set.motion_of(1));
  CHECK(set.motion_of(1)->groups[0].steps[1].mean.x == Approx(1));
  CHECK(set.motion_of(42) == nullptr);
  REQUIRE(db.load_examples(1, kMotionFitVersion, &set));
  CHECK(set.examples.empty());
}

// Regression (fuzz_motion_json found it): sim::motion_from_json let nlohmann's out_of_range
// escape on a number like 3e871. A database holding such a motion must be refused with a
// message naming the clip, and an import line with one must be refused naming the line.
TEST_CASE("An out-of-range number in a stored or imported motion is an error, not a crash",
          "[database][fuzz]") {
  std::string p = temp_path("overflow.db");
  {
    Database db;
    REQUIRE(Database::open(p, OpenMode::Create, &db));
    std::int64_t cid = 0;
    REQUIRE(db.add_clip(small_clip("c", "move_e", 2), &cid));
  }
  raw_exec(p, "INSERT INTO motions(clip_id, fit_version, motion_json) VALUES(1, " +
                  std::to_string(kMotionFitVersion) + ", '3e871')");
  Database db;
  REQUIRE(Database::open(p, OpenMode::ReadWrite, &db));
  ExampleSet ex;
  Status s = db.load_examples(1, kMotionFitVersion, &ex);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("motion of clip 1") != std::string::npos);
  std::string out;
  Status e = db.export_jsonl(&out);  // the export reads the stored motion too
  CHECK_FALSE(e);
  CHECK_FALSE(e.message().empty());
  db.close();
  // Import: a clean export of the clip, then a motion line with the overflowing number.
  std::string clean = temp_path("overflow_clean.db");
  {
    Database c;
    REQUIRE(Database::open(clean, OpenMode::Create, &c));
    std::int64_t cid = 0;
    REQUIRE(c.add_clip(small_clip("c", "move_e", 2), &cid));
    REQUIRE(c.export_jsonl(&out));
  }
  const int lines = static_cast<int>(std::count(out.begin(), out.end(), '\n'));
  const std::string line =
      "{\"type\":\"motion\",\"clip\":\"c\",\"fit_version\":1,\"motion\":{\"duration\":3e871}}";
  Database fresh;
  REQUIRE(Database::open(temp_path("overflow_import.db"), OpenMode::Create, &fresh));
  std::int64_t n = 0;
  Status i = fresh.import_jsonl(out + line + "\n", "bad.jsonl", &n);
  REQUIRE_FALSE(i);
  CHECK(i.message().find("bad.jsonl:" + std::to_string(lines + 1)) != std::string::npos);
}
