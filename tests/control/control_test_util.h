// control_test_util.h - what the control tests share: removing a database with its WAL files,
// a path for a new one, a fresh default database, and a one-finger drag to store or answer.
// Header-only.
#pragma once
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

#include "control/database.h"
#include "control/default_db.h"
#include "control/touch.h"

namespace control_test {

/// Removes the SQLite database at `path` with its -wal and -shm files (those that exist).
inline void remove_database_files(const std::string& path) {
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
}

/// The path of `name` in the directory `<tag><pid>` under the system temp dir (created if need
/// be, and kept), with no database there: an old one and its WAL files are removed.
inline std::string fresh_db_path(const std::string& tag, const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / (tag + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  remove_database_files(path);
  return path;
}

/// A new default database (control::build_default_database with `params`) at `path`, any
/// old one there removed first; left open in `db`.
inline void build_fresh_default_database(const std::string& path,
                                         const control::DefaultBuildParams& params,
                                         control::Database* db) {
  remove_database_files(path);
  REQUIRE(control::Database::open(path, control::OpenMode::Create, db));
  REQUIRE(control::build_default_database(*db, params));
}

/// One finger dragged 100 px to the right along y = 300 px from x = `x0` px in 0.2 s (11
/// events), by `designer` for library clip `clip`.
inline control::Recording drag_recording(const std::string& designer, const std::string& clip,
                                         double x0) {
  control::Recording r;
  r.meta.designer = designer;
  r.meta.clip = clip;
  r.meta.created = "2026-12-12T10:00:00Z";
  r.meta.source = "test";
  r.events.push_back({control::TouchType::Down, 0, 0.0, x0, 300});
  for (int i = 1; i < 10; ++i)
    r.events.push_back({control::TouchType::Move, 0, 0.02 * i, x0 + 10 * i, 300});
  r.events.push_back({control::TouchType::Up, 0, 0.2, x0 + 100, 300});
  return r;
}

}  // namespace control_test
