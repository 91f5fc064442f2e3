// test_cli_reliability.cpp - commands that must never destroy or lock up a user's data, run
// as the real `crowdctl` program: an output that is one of the inputs is refused, an import
// stores only rows that can be rebuilt, `db rebuild` skips and lists a bad stored row and
// `db delete` removes it, an absurd boxing smoothing is refused at once.
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "content/library.h"
#include "control/database.h"
#include "control/synth.h"
#include "mocap/bvh.h"
#include "mocap/synth_bvh.h"
#include "program_run.h"
#include "scratch_dir.h"

namespace fs = std::filesystem;

namespace {

using namespace test_util;

/// Runs crowdctl with `args` (a shell-quoted string); stdout and stderr apart.
Run crowdctl(const std::string& args) {
  return run_in_scratch(q(kCrowdctl) + " " + args);
}

/// `text` without its last line (an export's end line).
std::string without_last_line(const std::string& text) {
  return text.substr(0, text.rfind('\n', text.size() - 2) + 1);
}

/// A small real database: one library clip and `n` synthetic gestures for it.
std::string small_db(const std::string& name, int n = 4) {
  const std::string path = scratch(name);
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(path + suffix);
  control::Database db;
  REQUIRE(control::Database::open(path, control::OpenMode::Create, &db));
  sim::CrowdClip clip;
  REQUIRE(content::make_clip("move_e_10m", 30, 3, &clip));
  std::int64_t cid = 0, id = 0;
  REQUIRE(db.add_clip(clip, &cid));
  const control::DesignerStyle& st = control::designer_styles().front();
  for (const auto& rec : control::synthesize_gestures(clip, clip.label, st, n, 7))
    REQUIRE(db.add_recording(rec, &id));
  return path;
}

std::int64_t recordings_in(const std::string& path) {
  control::Database db;
  REQUIRE(control::Database::open(path, control::OpenMode::ReadOnly, &db));
  REQUIRE(db.integrity_check());
  std::int64_t n = -1;
  REQUIRE(db.counts(nullptr, nullptr, &n, nullptr, nullptr));
  return n;
}

/// A recording reduced to its session line: it parses, but holds no touch sample.
control::Recording session_only(const std::string& clip) {
  control::Recording r;
  r.meta.designer = "empty-hand";
  r.meta.clip = clip;
  r.meta.source = "test";
  r.meta.created = "2026-12-12T10:00:00Z";
  r.meta.crowd.spread = 2;
  return r;
}

}  // namespace

TEST_CASE("db export refuses an output that is its own database", "[cli][severe]") {
  const std::string db = small_db("self_export.db");
  const std::string before = read_file(db);
  SECTION("Should refuse the same path") {
    Run r = crowdctl("db export --db " + q(db) + " --out " + q(db));
    CHECK(r.code != 0);
    CHECK(r.err.find("is the input") != std::string::npos);
  }
  SECTION("Should refuse another spelling, a symbolic link and a hard link to it") {
    const std::string link = scratch("self_export_link.db");
    const std::string hard = scratch("self_export_hard.db");
    fs::remove(link);
    fs::remove(hard);
    fs::create_symlink(db, link);
    fs::create_hard_link(db, hard);
    const std::string dotted =
        (fs::path(db).parent_path() / "." / fs::path(db).filename()).string();
    for (const std::string& out : {dotted, link, hard}) {
      Run r = crowdctl("db export --db " + q(db) + " --out " + q(out));
      INFO(out << ": " << r.err);
      CHECK(r.code != 0);
      CHECK(r.err.find("refusing to overwrite an input") != std::string::npos);
    }
  }
  CHECK(read_file(db) == before);
  CHECK(recordings_in(db) == 4);
}

TEST_CASE("db export writes a complete file that imports back, and a cut one is refused",
          "[cli][severe]") {
  const std::string db = small_db("roundtrip.db", 3);
  const std::string out = scratch("roundtrip.jsonl");
  Run e = crowdctl("db export --db " + q(db) + " --out " + q(out));
  INFO(e.err);
  REQUIRE(e.code == 0);
  const std::string text = read_file(out);
  CHECK(
      text.find("{\"clips\":1,\"designers\":1,\"motions\":0,\"recordings\":3,\"type\":\"end\"}") !=
      std::string::npos);
  // No temporary file is left next to the output.
  for (const auto& entry : fs::directory_iterator(fs::path(out).parent_path()))
    CHECK(entry.path().filename().string().find(".tmp-") == std::string::npos);
  // Cut after the last whole line in the first half: the end line is missing.
  const std::string cut = scratch("cut.jsonl");
  {
    std::ofstream f(cut, std::ios::binary);
    f << text.substr(0, text.rfind('\n', text.size() / 2) + 1);
  }
  const std::string target = scratch("cut_target.db");
  Run c = crowdctl("db import --db " + q(target) + " " + q(cut));
  CHECK(c.code != 0);
  CHECK(c.err.find("cut short") != std::string::npos);
  CHECK_FALSE(fs::exists(target));  // the failed import's new database is removed
  Run i = crowdctl("db import --db " + q(target) + " " + q(out));
  INFO(i.err);
  CHECK(i.code == 0);
  CHECK(recordings_in(target) == 3);
}

TEST_CASE("db import rejects recordings and clips that cannot be rebuilt, keeping the rest",
          "[cli][severe]") {
  const std::string src = small_db("import_src.db", 3);
  const std::string exported = scratch("import_src.jsonl");
  REQUIRE(crowdctl("db export --db " + q(src) + " --out " + q(exported)).code == 0);
  std::string text = read_file(exported);
  // Drop the end line, append the bad rows, and a new end line counting them.
  REQUIRE(text.find("\"type\":\"end\"", text.rfind('\n', text.size() - 2)) != std::string::npos);
  text = without_last_line(text);
  const int lines_before = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
  nlohmann::json bad_rec = {{"type", "recording"},
                            {"designer", "empty-hand"},
                            {"clip", "move_e_10m"},
                            {"events", control::recording_to_jsonl(session_only("move_e_10m"))}};
  nlohmann::json empty_clip;
  {
    std::istringstream lines(text);
    for (std::string line; std::getline(lines, line);) {
      nlohmann::json j = nlohmann::json::parse(line);
      if (j["type"] == "clip") empty_clip = j;
    }
  }
  REQUIRE(empty_clip.is_object());
  empty_clip["name"] = "hollow";
  empty_clip["clip"]["name"] = "hollow";
  empty_clip["clip"]["tracks"] = nlohmann::json::array();
  text += bad_rec.dump() + "\n" + empty_clip.dump() + "\n";
  text +=
      nlohmann::json{
          {"type", "end"}, {"designers", 1}, {"clips", 2}, {"motions", 0}, {"recordings", 4}}
          .dump() +
      "\n";
  const std::string in = scratch("import_bad.jsonl");
  {
    std::ofstream f(in, std::ios::binary);
    f << text;
  }
  const std::string db = scratch("import_dst.db");
  Run r = crowdctl("db import --db " + q(db) + " " + q(in));
  INFO(r.out << r.err);
  CHECK(r.code == 1);
  CHECK(r.err.find("import_bad.jsonl:" + std::to_string(lines_before + 1)) != std::string::npos);
  CHECK(r.err.find("import_bad.jsonl:" + std::to_string(lines_before + 2)) != std::string::npos);
  CHECK(r.err.find("hollow") != std::string::npos);
  CHECK(r.out.find("imported 3 recordings") != std::string::npos);
  CHECK(r.out.find("2 rows rejected") != std::string::npos);
  CHECK(recordings_in(db) == 3);
  // What was stored can always be rebuilt and queried.
  Run rb = crowdctl("db rebuild --force --db " + q(db));
  INFO(rb.err);
  CHECK(rb.code == 0);
  const std::string probe = scratch("probe.touch.jsonl");
  {
    control::Database d;
    REQUIRE(control::Database::open(db, control::OpenMode::ReadOnly, &d));
    control::Recording rec;
    REQUIRE(d.get_recording(1, &rec));
    REQUIRE(control::save_recording(probe, rec));
  }
  Run qr = crowdctl("db query --db " + q(db) + " " + q(probe));
  INFO(qr.err);
  CHECK(qr.code == 0);
  CHECK(qr.out.find("1 files: 1 accepted") != std::string::npos);
}

TEST_CASE("db rebuild skips and lists a stored row it cannot rebuild, and db delete removes it",
          "[cli][severe]") {
  const std::string db = small_db("bad_row.db", 3);
  std::int64_t bad_id = 0, hollow_id = 0;
  {
    control::Database d;
    REQUIRE(control::Database::open(db, control::OpenMode::ReadWrite, &d));
    REQUIRE(d.add_recording(session_only("move_e_10m"), &bad_id));  // stored by an older import
    sim::CrowdClip hollow;
    hollow.name = "hollow";
    hollow.label = "move";
    hollow.duration = 2;
    REQUIRE(d.add_clip(hollow, &hollow_id));
  }
  Run rb = crowdctl("db rebuild --force --db " + q(db));
  INFO(rb.out << rb.err);
  CHECK(rb.code == 1);
  CHECK(rb.out.find("features of 3 recordings rebuilt") != std::string::npos);
  CHECK(rb.err.find("recording " + std::to_string(bad_id) + ":") != std::string::npos);
  CHECK(rb.err.find("clip " + std::to_string(hollow_id) + ":") != std::string::npos);
  CHECK(rb.err.find("db delete") != std::string::npos);
  // The good rows answer queries meanwhile.
  Run cal = crowdctl("db calibrate --negatives 10 --db " + q(db));
  INFO(cal.err);
  CHECK(cal.code == 0);
  Run del = crowdctl("db delete --db " + q(db) + " --recording " + std::to_string(bad_id) +
                     " --clip " + std::to_string(hollow_id));
  INFO(del.err);
  CHECK(del.code == 0);
  CHECK(recordings_in(db) == 3);
  Run again = crowdctl("db rebuild --force --db " + q(db));
  INFO(again.err);
  CHECK(again.code == 0);
  SECTION("Should refuse a missing id and a call without ids") {
    Run none = crowdctl("db delete --db " + q(db) + " --recording 999");
    CHECK(none.code != 0);
    CHECK(none.err.find("no recording with id 999") != std::string::npos);
    CHECK(crowdctl("db delete --db " + q(db)).code != 0);
    CHECK(crowdctl("db delete --db " + q(db) + " --recording -3").code != 0);
    CHECK(recordings_in(db) == 3);
  }
}

TEST_CASE("boxing analyze refuses absurd smoothing at once, naming the range", "[cli][severe]") {
  const std::string bvh = scratch("synth_box.bvh");
  {
    mocap::SynthTake take = mocap::make_synthetic_take(
        {mocap::SynthKind::kJabLeft, mocap::SynthKind::kStep, mocap::SynthKind::kCrossRight});
    std::ofstream f(bvh);
    f << mocap::write_bvh(take.motion);
  }
  for (const char* bad : {"5e6", "1e6", "1e7", "-1", "nan", "inf"}) {
    Run r = crowdctl("boxing analyze " + q(bvh) + " --no-figures --out " + q(scratch("box")) +
                     " --smoothing " + bad);
    INFO("--smoothing " << bad << ": " << r.err);
    CHECK(r.code != 0);
    CHECK(r.err.find("smoothing") != std::string::npos);
    CHECK(r.err.find("[0, 1]") != std::string::npos);
    CHECK(r.seconds < 20);
  }
  Run ok = crowdctl("boxing analyze " + q(bvh) + " --no-figures --out " + q(scratch("box")) +
                    " --smoothing 1");
  INFO(ok.err);
  CHECK(ok.code == 0);
}

TEST_CASE("numeric options refuse NaN, infinity, out-of-range and saturating values", "[cli]") {
  const std::string db = small_db("numbers.db", 2);
  const std::string bvh = scratch("numbers.bvh");
  {
    mocap::SynthTake take = mocap::make_synthetic_take({mocap::SynthKind::kJabLeft});
    std::ofstream f(bvh);
    f << mocap::write_bvh(take.motion);
  }
  const std::string boxing = "boxing analyze " + q(bvh) + " --no-figures --out " + q(scratch("nb"));
  const struct {
    std::string args, range;
  } cases[] = {
      {"bench sim --agents 10 --max-steps 1 --dt nan", "[0.0001, 1]"},
      {"bench sim --agents 10 --max-steps 1 --dt inf", "[0.0001, 1]"},
      {"db query --db " + q(db) + " --threshold-factor nan " + q(db), "(0, 100]"},
      {"db query --db " + q(db) + " --threshold-factor -1 " + q(db), "(0, 100]"},
      {"db query --db " + q(db) + " --k 1e1 " + q(db), "[1, 64]"},
      {boxing + " --activity-k nan", "[0.001, 1000]"},
      {boxing + " --smoothing -1", "[0, 1] s"},
      {boxing + " --min-edge-members -5", "[1, 1000000]"},
      {"db build --out " + q(scratch("never.db")) + " --seed -1", "[0, 18446744073709551615]"},
      {"db build --out " + q(scratch("never.db")) + " --seed 1e23", "[0, 18446744073709551615]"},
      {"db build --out " + q(scratch("never.db")) + " --seed 18446744073709551616",
       "[0, 18446744073709551615]"},
  };
  for (const auto& c : cases) {
    Run r = crowdctl(c.args);
    INFO(c.args << ": " << r.err);
    CHECK(r.code != 0);
    CHECK(r.err.find(c.range) != std::string::npos);
  }
  CHECK_FALSE(fs::exists(scratch("never.db")));
}

TEST_CASE("an export that cannot be completed (disk full, killed) leaves the previous file",
          "[cli]") {
  const std::string db = small_db("full.db", 6);
  const std::string out = scratch("full.jsonl");
  {
    std::ofstream f(out);
    f << "previous export\n";
  }
  // A file-size limit of 64 KiB (above SQLite's 32 KiB -shm file) stands in for a full disk: with
  // SIGXFSZ ignored the write fails with EFBIG; with the default action the process is killed in
  // the middle of it.
  for (const char* trap : {"trap '' XFSZ; ", ""}) {
    const std::string cmd = std::string("sh -c \"") + trap + "ulimit -f 64; exec '" + kCrowdctl +
                            "' db export --db '" + db + "' --out '" + out + "'\" 2> '" +
                            scratch("full.err") + "'";
    int rc = std::system(cmd.c_str());
    INFO(cmd << "\n" << read_file(scratch("full.err")));
    CHECK(!(WIFEXITED(rc) && WEXITSTATUS(rc) == 0));
    CHECK(read_file(out) == "previous export\n");
    if (*trap) CHECK(read_file(scratch("full.err")).find("write failed") != std::string::npos);
  }
}

TEST_CASE("concurrent and killed db builds never leave a mixed, half or missing database",
          "[cli]") {
  const std::string out = scratch("race_build.db");
  SECTION("Should give one complete database from two builds of the same output at once") {
    const std::string a = "'" + kCrowdctl +
                          "' db build --force --max-recordings 40 --seed 1 --out '" + out +
                          "' > /dev/null 2>&1";
    const std::string b = "'" + kCrowdctl +
                          "' db build --force --max-recordings 60 --seed 2 --out '" + out +
                          "' > /dev/null 2>&1";
    int rc = std::system(("(" + a + ") & (" + b + ") & wait").c_str());
    CHECK(rc == 0);
    const std::int64_t n = recordings_in(out);
    CHECK((n == 40 || n == 60));
  }
  SECTION("Should keep the old database when a --force build is killed") {
    REQUIRE(crowdctl("db build --force --max-recordings 20 --out " + q(out)).code == 0);
    const std::string before = read_file(out);
    pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      ::execl(kCrowdctl.c_str(), kCrowdctl.c_str(), "db", "build", "--force", "--out", out.c_str(),
              static_cast<char*>(nullptr));
      _exit(127);
    }
    ::usleep(300000);
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    CHECK(WIFSIGNALED(status));
    CHECK(read_file(out) == before);
    CHECK(recordings_in(out) == 20);
  }
}

namespace {

/// Runs crowdctl with `args` under a file-size limit of `kib` KiB (a full disk): with SIGXFSZ
/// ignored a write past the limit fails with EFBIG. Returns the exit code; stderr in `err`.
int crowdctl_limited(const std::string& args, int kib, std::string* err) {
  const std::string errf = scratch("limited.err");
  const std::string cmd =
      on_full_disk(q(kCrowdctl) + " " + args, kib) + " > /dev/null 2> '" + errf + "'";
  int rc = std::system(cmd.c_str());
  *err = read_file(errf);
  return test_util::exit_code(rc);
}

std::string synthetic_bvh(const std::string& name) {
  const std::string bvh = scratch(name);
  mocap::SynthTake take = mocap::make_synthetic_take(
      {mocap::SynthKind::kJabLeft, mocap::SynthKind::kStep, mocap::SynthKind::kCrossRight});
  std::ofstream f(bvh);
  f << mocap::write_bvh(take.motion);
  return bvh;
}

}  // namespace

TEST_CASE("boxing figures are complete or keep the previous file, and never replace an input",
          "[cli]") {
  const std::string bvh = synthetic_bvh("figs.bvh");
  const std::string dir = scratch("figs_out");
  fs::create_directories(dir);
  Run ok = crowdctl("boxing analyze " + q(bvh) + " --out " + q(dir));
  INFO(ok.err);
  REQUIRE(ok.code == 0);
  const std::vector<std::string> names = files_in(dir);
  REQUIRE(names.size() == 6);  // five figures and boxing_report.json
  const std::string png = dir + "/figs_fat_graph.png";
  REQUIRE(read_file(png).compare(1, 3, "PNG") == 0);
  SECTION("Should keep every previous figure when the disk fills up") {
    for (const std::string& n : names) {
      std::ofstream f(dir + "/" + n);
      f << "previous " << n << "\n";
    }
    std::string err;
    const int code = crowdctl_limited("boxing analyze " + q(bvh) + " --out " + q(dir), 16, &err);
    INFO(err);
    CHECK(code == 1);
    CHECK(err.find("figs_fat_graph.png") != std::string::npos);
    for (const std::string& n : names) CHECK(read_file(dir + "/" + n) == "previous " + n + "\n");
    CHECK(files_in(dir) == names);  // no temporary file left behind
  }
  SECTION("Should refuse a figure path that is another input") {
    const std::string other = dir + "/figs_fat_graph.png";
    fs::copy_file(bvh, other, fs::copy_options::overwrite_existing);  // a BVH under that name
    const std::string before = read_file(other);
    Run r = crowdctl("boxing analyze " + q(bvh) + " " + q(other) + " --out " + q(dir));
    INFO(r.err);
    CHECK(r.code == 1);
    CHECK(r.err.find("refusing to overwrite an input") != std::string::npos);
    CHECK(read_file(other) == before);
  }
  SECTION("Should refuse two takes whose figures would overwrite each other") {
    fs::create_directories(scratch("figs_b"));
    const std::string twin = scratch("figs_b") + "/figs.bvh";
    fs::copy_file(bvh, twin, fs::copy_options::overwrite_existing);
    Run r = crowdctl("boxing analyze " + q(bvh) + " " + q(twin) + " --out " + q(dir));
    INFO(r.err);
    CHECK(r.code == 1);
    CHECK(r.err.find("same name") != std::string::npos);
  }
}

TEST_CASE("db query --png: a figure that cannot be written is an error, never a cut file",
          "[cli]") {
  const std::string db = small_db("png.db", 4);
  REQUIRE(crowdctl("db rebuild --db " + q(db)).code == 0);  // features and the clip's motion
  sim::CrowdClip clip;
  REQUIRE(content::make_clip("move_e_10m", 30, 3, &clip));
  const control::DesignerStyle& st = control::designer_styles().back();
  const std::string probe = scratch("png_probe.touch.jsonl");
  REQUIRE(
      control::save_recording(probe, control::synthesize_gestures(clip, clip.label, st, 1, 9)[0]));
  const std::string dir = scratch("png_out");
  fs::create_directories(dir);
  const std::string args = "db query --db " + q(db) + " --png " + q(dir) + " " + q(probe);
  Run ok = crowdctl(args);
  INFO(ok.err);
  REQUIRE(ok.code == 0);
  const std::string png = dir + "/png_probe.touch.png";
  REQUIRE(read_file(png).compare(1, 3, "PNG") == 0);
  // A directory where the PNG goes: the figure is written to its temporary file, the rename
  // fails (a file-size limit cannot stand in here: SQLite's -shm of the database it reads
  // needs room). The run says so and exits 1, leaving no temporary file behind.
  fs::remove(png);
  fs::create_directories(png);
  Run r = crowdctl(args);
  INFO(r.err);
  CHECK(r.code == 1);
  CHECK(r.err.find("png_probe.touch.png") != std::string::npos);
  CHECK(fs::is_directory(png));
  CHECK(fs::is_empty(png));
  CHECK(files_in(dir) == std::vector<std::string>{"png_probe.touch.png"});
}

TEST_CASE("db import: a re-imported export adds nothing, and a failed import leaves no new file",
          "[cli]") {
  const std::string src = small_db("dup_src.db", 3);
  const std::string exported = scratch("dup.jsonl");
  fs::remove(exported);
  REQUIRE(crowdctl("db export --db " + q(src) + " --out " + q(exported)).code == 0);
  const std::string dst = scratch("dup_dst.db");
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(dst + suffix);
  Run first = crowdctl("db import --db " + q(dst) + " " + q(exported));
  INFO(first.err);
  REQUIRE(first.code == 0);
  CHECK(recordings_in(dst) == 3);
  SECTION("Should list the second import's recordings as duplicates, exit 1, add none") {
    Run again = crowdctl("db import --db " + q(dst) + " " + q(exported));
    INFO(again.err);
    CHECK(again.code == 1);
    CHECK(again.err.find("duplicate of recording") != std::string::npos);
    CHECK(recordings_in(dst) == 3);
    Run allowed = crowdctl("db import --allow-duplicates --db " + q(dst) + " " + q(exported));
    INFO(allowed.err);
    CHECK(allowed.code == 0);
    CHECK(recordings_in(dst) == 6);
  }
  SECTION("Should remove the new database of an import that fails") {
    const std::string cut = scratch("dup_cut.jsonl");
    {
      std::ofstream f(cut);
      f << without_last_line(read_file(exported));  // no end line: a cut export imports nothing
    }
    const std::string fresh = scratch("never_created.db");
    for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(fresh + suffix);
    Run r = crowdctl("db import --db " + q(fresh) + " " + q(cut));
    INFO(r.err);
    CHECK(r.code == 1);
    CHECK(r.err.find("was removed") != std::string::npos);
    CHECK_FALSE(fs::exists(fresh));
    CHECK_FALSE(fs::exists(fresh + "-wal"));
    // An existing database is never removed, whatever happens to the import.
    Run kept = crowdctl("db import --db " + q(dst) + " " + q(cut));
    CHECK(kept.code == 1);
    CHECK(recordings_in(dst) == 3);
  }
}
