// schema.cpp - the example database's schema as a list of migrations. Version v's SQL takes a
// file from v-1 to v; a fresh file runs all of them. Never edit a released migration: add one.
#include "schema.h"

#include <cassert>
#include <vector>

#include "control/database.h"

namespace control {

namespace {
const std::vector<std::string>& migrations() {
  static const std::vector<std::string> m = {
      // 1: designers, clips (raw trajectories), recordings (raw touches), features.
      R"sql(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE designers(
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  synthetic INTEGER NOT NULL DEFAULT 0);
CREATE TABLE clips(
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  label TEXT NOT NULL,
  provenance TEXT NOT NULL DEFAULT '',
  clip_json TEXT NOT NULL);
CREATE TABLE recordings(
  id INTEGER PRIMARY KEY,
  designer_id INTEGER NOT NULL REFERENCES designers(id),
  clip_id INTEGER REFERENCES clips(id),
  created TEXT NOT NULL,
  screen_w REAL NOT NULL,
  screen_h REAL NOT NULL,
  screen_dpi REAL NOT NULL,
  jsonl TEXT NOT NULL);
CREATE INDEX recordings_by_clip ON recordings(clip_id);
CREATE INDEX recordings_by_designer ON recordings(designer_id);
CREATE TABLE features(
  recording_id INTEGER NOT NULL REFERENCES recordings(id),
  feature_version INTEGER NOT NULL,
  dim INTEGER NOT NULL,
  data BLOB NOT NULL,
  PRIMARY KEY(recording_id, feature_version));
)sql",
      // 2: fitted crowd motions per clip and fit version; designer priority (real > synthetic).
      R"sql(
ALTER TABLE designers ADD COLUMN priority REAL NOT NULL DEFAULT 1.0;
UPDATE designers SET priority = 0.25 WHERE synthetic != 0;
CREATE TABLE motions(
  clip_id INTEGER NOT NULL REFERENCES clips(id),
  fit_version INTEGER NOT NULL,
  motion_json TEXT NOT NULL,
  PRIMARY KEY(clip_id, fit_version));
)sql",
  };
  static_assert(kSchemaVersion == 2, "add the migration SQL for the new schema version here");
  return m;
}
}  // namespace

const std::string& schema_migration_sql(int version) {
  assert(version >= 1 && version <= kSchemaVersion && "migration version out of range");
  return migrations()[static_cast<std::size_t>(version - 1)];
}

}  // namespace control
