// test_crash.cpp - a writer process saving recordings is killed (SIGKILL) at random moments,
// many times; afterwards the database opens, passes SQLite's integrity check and holds every
// recording the writer reported saved (it reports an id only after the commit returned).
// A third of the kills land at a random moment after the fork (during the database's
// creation or opening, or among the first saves); the others at a random moment after the
// writer's first reported save, which the test waits for: on a loaded machine a writer may
// need far longer than the random delay to open the database, and timing from the fork alone
// would then kill every writer before it saved anything.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <set>
#include <thread>

#include "control/database.h"
#include "control_test_util.h"

namespace fs = std::filesystem;
using namespace control;

namespace {

Recording writer_recording(int n) {
  Recording r;
  r.meta.designer = n % 3 ? "ana" : "synthetic:fast";
  r.meta.source = "crash-test";
  r.meta.created = "2026-12-12T12:00:00Z";
  r.events.push_back({TouchType::Down, 0, 0.0, 100.0 + n, 200});
  for (int i = 1; i < 60; ++i)
    r.events.push_back({TouchType::Move, 0, i / 60.0, 100.0 + n + i, 200.0 + i});
  r.events.push_back({TouchType::Up, 0, 1.0, 160.0 + n, 260});
  return r;
}

/// The child: saves recordings forever, writing each committed id to `fd`.
[[noreturn]] void writer(const std::string& path, int fd, int round) {
  Database db;
  if (Status s = Database::open(path, OpenMode::Create, &db); !s) {
    std::fprintf(stderr, "crash-test writer: %s\n", s.message().c_str());
    _exit(3);
  }
  for (int n = 0;; ++n) {
    std::int64_t id = 0;
    Status s = db.add_recording(writer_recording(round * 100000 + n), &id);
    if (!s) {
      std::fprintf(stderr, "crash-test writer: %s\n", s.message().c_str());
      _exit(4);
    }
    if (write(fd, &id, sizeof id) != static_cast<ssize_t>(sizeof id)) _exit(5);
  }
}

}  // namespace

TEST_CASE("A writer killed at random moments never loses a saved recording", "[crash]") {
  const std::string path = control_test::fresh_db_path("crowdctl_test_crash_", "crash.db");
  std::mt19937 rng(12345);
  std::uniform_int_distribution<int> delay_us(0, 60000);
  std::set<std::int64_t> reported;
  const int rounds = 30;
  // How long a writer may take to open the database and save once (a loaded machine takes
  // well under a second; this only bounds a writer that hangs).
  const int kFirstSaveTimeoutMs = 60000;
  for (int round = 0; round < rounds; ++round) {
    int fds[2];
    REQUIRE(pipe(fds) == 0);
    pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      close(fds[0]);
      writer(path, fds[1], round);
    }
    close(fds[1]);
    const bool after_first_save = round % 3 != 0;
    bool first_save_seen = false;
    std::int64_t id;
    if (after_first_save) {
      // Wait for the first reported save (or the writer's end: then the exit check fails).
      pollfd pfd{fds[0], POLLIN, 0};
      if (poll(&pfd, 1, kFirstSaveTimeoutMs) == 1 &&
          read(fds[0], &id, sizeof id) == static_cast<ssize_t>(sizeof id)) {
        reported.insert(id);
        first_save_seen = true;
      }
    }
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us(rng)));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    INFO("round " << round << (after_first_save ? " (kill after the first save)" : "")
                  << ", writer exit code " << (WIFEXITED(status) ? WEXITSTATUS(status) : -1));
    CHECK(WIFSIGNALED(status));                    // killed, not failed on its own (exit codes 3-5)
    if (after_first_save) CHECK(first_save_seen);  // a save within kFirstSaveTimeoutMs
    // Every id the writer wrote before dying (8-byte pipe writes are atomic).
    while (read(fds[0], &id, sizeof id) == static_cast<ssize_t>(sizeof id)) reported.insert(id);
    close(fds[0]);
  }
  Database db;
  Status s = Database::open(path, OpenMode::ReadWrite, &db);
  INFO(s.message());
  REQUIRE(s);
  CHECK(db.integrity_check());
  std::vector<RecordingRow> rows;
  REQUIRE(db.list_recordings(&rows));
  std::set<std::int64_t> present;
  for (const auto& r : rows) present.insert(r.id);
  std::size_t missing = 0;
  for (std::int64_t id : reported) missing += present.count(id) ? 0 : 1;
  INFO(reported.size() << " recordings reported saved over " << rounds << " kills, "
                       << present.size() << " in the file");
  REQUIRE(reported.size() >= 20);  // at least one save in each of the 20 later-killed rounds
  CHECK(missing == 0);
  // At most one recording per kill was in flight (saved but not yet reported).
  CHECK(present.size() <= reported.size() + rounds);
  // The saved recordings read back intact.
  Recording r;
  REQUIRE(db.get_recording(*reported.rbegin(), &r));
  CHECK(r.events.size() == 61);
}
