// database.cpp - the SQLite example database (see database.h).
//
// [SECTION] SQLite helpers
// [SECTION] Open, checks, migrations (schema.cpp holds the SQL)
// [SECTION] Writes
// [SECTION] Reads
// [SECTION] Derived data
#include "control/database.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <unordered_map>

#include "schema.h"

namespace control {

const sim::CrowdMotion* ExampleSet::motion_of(std::int64_t clip_id) const {
  auto it = std::lower_bound(motions.begin(), motions.end(), clip_id,
                             [](const auto& p, std::int64_t id) { return p.first < id; });
  if (it == motions.end() || it->first != clip_id) return nullptr;
  return &it->second;
}

namespace {

// [SECTION] SQLite helpers

std::string now_iso8601() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

/// Prepared statements kept for the connection's lifetime, keyed by their SQL text (the hot
/// paths: add_recording and what it calls, run once per recording in `db build`).
class StmtCache {
 public:
  ~StmtCache() { clear(); }
  void clear() {
    for (auto& [sql, e] : map_) sqlite3_finalize(e.st);
    map_.clear();
  }
  /// The cached statement for `sql` (prepared on first use), or nullptr if it is already in
  /// use (a nested use of the same SQL then prepares its own).
  sqlite3_stmt* acquire(sqlite3* db, const char* sql, int* rc) {
    Entry& e = map_[sql];
    if (e.in_use) return nullptr;
    if (!e.st) {
      *rc = sqlite3_prepare_v3(db, sql, -1, SQLITE_PREPARE_PERSISTENT, &e.st, nullptr);
      if (*rc != SQLITE_OK) {
        sqlite3_finalize(e.st);
        e.st = nullptr;
        return nullptr;
      }
    }
    *rc = SQLITE_OK;
    e.in_use = true;
    return e.st;
  }
  void release(const char* sql) { map_[sql].in_use = false; }

 private:
  struct Entry {
    sqlite3_stmt* st = nullptr;
    bool in_use = false;
  };
  std::unordered_map<std::string, Entry> map_;
};

class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    rc_ = sqlite3_prepare_v2(db, sql, -1, &st_, nullptr);
  }
  /// Borrows the cache's statement for `sql` (reset and unbound when this Stmt ends).
  Stmt(StmtCache& cache, sqlite3* db, const char* sql) : db_(db) {
    st_ = cache.acquire(db, sql, &rc_);
    if (st_) {
      cache_ = &cache;
      sql_ = sql;
    } else if (rc_ == SQLITE_OK) {
      rc_ = sqlite3_prepare_v2(db, sql, -1, &st_, nullptr);
    }
  }
  ~Stmt() {
    if (cache_) {
      sqlite3_reset(st_);
      sqlite3_clear_bindings(st_);
      cache_->release(sql_);
    } else {
      sqlite3_finalize(st_);
    }
  }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  bool ok() const { return rc_ == SQLITE_OK && st_; }
  Status prepared(const char* what) const {
    if (ok()) return Status::Ok();
    return Status::Error(std::string(what) + ": " + sqlite3_errmsg(db_));
  }
  Stmt& bind(int i, std::int64_t v) {
    sqlite3_bind_int64(st_, i, v);
    return *this;
  }
  Stmt& bind(int i, int v) {
    sqlite3_bind_int64(st_, i, v);
    return *this;
  }
  Stmt& bind(int i, double v) {
    sqlite3_bind_double(st_, i, v);
    return *this;
  }
  Stmt& bind(int i, const std::string& v) {
    sqlite3_bind_text(st_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  /// Binds without copying: `v` must outlive the statement's step (and this Stmt).
  Stmt& bind_static(int i, const std::string& v) {
    sqlite3_bind_text(st_, i, v.data(), static_cast<int>(v.size()), SQLITE_STATIC);
    return *this;
  }
  Stmt& bind_blob(int i, const void* p, int n) {
    sqlite3_bind_blob(st_, i, p, n, SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& bind_null(int i) {
    sqlite3_bind_null(st_, i);
    return *this;
  }
  /// SQLITE_ROW, SQLITE_DONE or an error code.
  int step() { return sqlite3_step(st_); }
  void reset() {
    sqlite3_reset(st_);
    sqlite3_clear_bindings(st_);
  }
  std::int64_t i64(int c) const { return sqlite3_column_int64(st_, c); }
  double f64(int c) const { return sqlite3_column_double(st_, c); }
  std::string text(int c) const {
    const unsigned char* p = sqlite3_column_text(st_, c);
    int n = sqlite3_column_bytes(st_, c);
    return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(n))
             : std::string();
  }
  const void* blob(int c) const { return sqlite3_column_blob(st_, c); }
  int bytes(int c) const { return sqlite3_column_bytes(st_, c); }
  bool is_null(int c) const { return sqlite3_column_type(st_, c) == SQLITE_NULL; }

 private:
  sqlite3* db_;
  sqlite3_stmt* st_ = nullptr;
  int rc_ = SQLITE_OK;
  StmtCache* cache_ = nullptr;
  const char* sql_ = nullptr;
};

Status exec(sqlite3* db, const std::string& sql, const char* what) {
  char* err = nullptr;
  int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  if (rc == SQLITE_OK) return Status::Ok();
  std::string msg = std::string(what) + ": " + (err ? err : sqlite3_errstr(rc));
  sqlite3_free(err);
  return Status::Error(msg);
}

/// PRAGMA journal_mode = WAL, retried while another process holds the file (switching to WAL
/// needs the file to itself for a moment; SQLite reports "database is locked" at once, without
/// its busy handler, while a concurrent creator is in its first transaction). Up to ~5 s.
Status set_wal(sqlite3* db) {
  Status s = exec(db, "PRAGMA journal_mode = WAL", "journal mode");
  for (int i = 0; !s && i < 250; ++i) {
    const int code = sqlite3_errcode(db) & 0xff;
    if (code != SQLITE_BUSY && code != SQLITE_LOCKED &&
        s.message().find("locked") == std::string::npos)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    s = exec(db, "PRAGMA journal_mode = WAL", "journal mode");
  }
  return s;
}

/// sim::motion_from_json, but never throws: sim's parser lets nlohmann's out_of_range (a number
/// like 3e871, found by fuzz_motion_json) escape, and a damaged database must not crash us.
Status motion_from_json_safe(const std::string& text, sim::CrowdMotion* m) {
  try {
    return sim::motion_from_json(text, m);
  } catch (const std::exception& e) {
    return Status::Error(std::string("crowdmotion JSON: ") + e.what());
  }
}

Status step_done(Stmt& s, sqlite3* db, const char* what) {
  int rc = s.step();
  if (rc == SQLITE_DONE || rc == SQLITE_ROW) return Status::Ok();
  return Status::Error(std::string(what) + ": " + sqlite3_errmsg(db));
}

}  // namespace

struct Database::Impl {
  sqlite3* db = nullptr;
  std::string path;
  std::string notice;  // how the file was opened, when that is worth telling the user
  bool read_only = false;
  int txn_depth = 0;
  mutable StmtCache cache;

  ~Impl() {
    cache.clear();
    if (db) sqlite3_close_v2(db);
  }

  Status begin() {
    if (txn_depth++ > 0) return Status::Ok();
    Status s = exec(db, "BEGIN IMMEDIATE", "begin transaction");
    if (!s) txn_depth = 0;
    return s;
  }
  Status commit() {
    if (--txn_depth > 0) return Status::Ok();
    Status s = exec(db, "COMMIT", "commit");
    if (!s) {
      exec(db, "ROLLBACK", "rollback");
    }
    return s;
  }
  void rollback() {
    if (--txn_depth > 0) return;  // the outermost transaction rolls back
    exec(db, "ROLLBACK", "rollback");
  }
  /// Runs fn in a transaction (joins an open one).
  Status txn(const std::function<Status()>& fn) {
    if (read_only) return Status::Error(path + ": database opened read-only");
    Status s = begin();
    if (!s) return s;
    s = fn();
    if (!s) {
      rollback();
      return s;
    }
    return commit();
  }

  Status get_meta(const std::string& key, std::string* value, bool* found) const {
    Stmt s(cache, db, "SELECT value FROM meta WHERE key = ?1");
    if (Status p = s.prepared("read meta"); !p) return p;
    s.bind(1, key);
    int rc = s.step();
    *found = rc == SQLITE_ROW;
    if (*found)
      *value = s.text(0);
    else if (rc != SQLITE_DONE)
      return Status::Error(std::string("read meta: ") + sqlite3_errmsg(db));
    return Status::Ok();
  }
  Status set_meta(const std::string& key, const std::string& value) {
    Stmt s(db,
           "INSERT INTO meta(key, value) VALUES(?1, ?2) "
           "ON CONFLICT(key) DO UPDATE SET value = excluded.value");
    if (Status p = s.prepared("write meta"); !p) return p;
    s.bind(1, key).bind(2, value);
    return step_done(s, db, "write meta");
  }

  Status designer_id(const std::string& name, bool create, bool synthetic, double priority,
                     std::int64_t* id) {
    {
      Stmt s(cache, db, "SELECT id FROM designers WHERE name = ?1");
      if (Status p = s.prepared("find designer"); !p) return p;
      s.bind(1, name);
      if (s.step() == SQLITE_ROW) {
        *id = s.i64(0);
        return Status::Ok();
      }
    }
    if (!create) return Status::Error("no designer named '" + name + "'");
    if (priority < 0) priority = synthetic ? kSyntheticDesignerPriority : kRealDesignerPriority;
    if (!(priority > 0) || !std::isfinite(priority))
      return Status::Error("designer '" + name + "': priority must be > 0");
    Stmt s(db, "INSERT INTO designers(name, synthetic, priority) VALUES(?1, ?2, ?3)");
    if (Status p = s.prepared("add designer"); !p) return p;
    s.bind(1, name).bind(2, synthetic ? 1 : 0).bind(3, priority);
    if (Status st = step_done(s, db, "add designer"); !st) return st;
    *id = sqlite3_last_insert_rowid(db);
    return Status::Ok();
  }
};

// [SECTION] Open, checks, migrations

Database::Database() = default;
Database::~Database() = default;
Database::Database(Database&&) noexcept = default;
Database& Database::operator=(Database&&) noexcept = default;

bool Database::is_open() const {
  return impl_ && impl_->db;
}
void Database::close() {
  impl_.reset();
}
const std::string& Database::notice() const {
  static const std::string empty;
  return impl_ ? impl_->notice : empty;
}
const std::string& Database::path() const {
  static const std::string empty;
  return impl_ ? impl_->path : empty;
}

namespace {

/// True when this process cannot write the file or its directory (where SQLite puts the
/// -wal and -shm files).
bool read_only_location(const std::string& path) {
  std::filesystem::path p(path);
  std::string dir = p.has_parent_path() ? p.parent_path().string() : std::string(".");
  return ::access(dir.c_str(), W_OK) != 0 || ::access(path.c_str(), W_OK) != 0;
}

/// file: URI of `path` opened immutable (percent-encodes what a URI path cannot hold).
std::string immutable_uri(const std::string& path) {
  std::string abs = std::filesystem::absolute(path).string(), out = "file:";
  for (unsigned char c : abs) {
    if (c == '%' || c == '?' || c == '#' || c < 0x20) {
      char b[4];
      std::snprintf(b, sizeof b, "%%%02X", c);
      out += b;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "?immutable=1";
}

/// Reads the first 100 bytes: the SQLite header, or why it is not one.
Status check_header(const std::string& path, bool* empty) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Status::Error(path + ": cannot open for reading");
  char buf[100] = {};
  f.read(buf, sizeof buf);
  std::streamsize n = f.gcount();
  *empty = n == 0;
  if (n == 0) return Status::Ok();
  if (n < 100 || std::memcmp(buf, "SQLite format 3\0", 16) != 0)
    return Status::Error(path + ": not an SQLite database (bad header); refusing to open it");
  return Status::Ok();
}

Status apply_migrations(sqlite3* db, int from, int to) {
  for (int v = from + 1; v <= to; ++v) {
    Status s = exec(db, schema_migration_sql(v), "migration to schema version");
    if (!s) return Status::Error(s.message() + " " + std::to_string(v));
  }
  return Status::Ok();
}

/// Creates the schema in one write transaction. `raced` (optional) is set when another
/// process created it first (between our check and our write lock): nothing is written then
/// and the caller opens the file as an existing database.
Status create_fresh(sqlite3* db, int version, bool* raced = nullptr) {
  Status s = exec(db, "BEGIN IMMEDIATE", "begin");
  if (!s) return s;
  if (raced) {
    {
      Stmt c(db, "SELECT count(*) FROM sqlite_schema");
      *raced = c.ok() && c.step() == SQLITE_ROW && c.i64(0) > 0;
    }
    if (*raced) return exec(db, "ROLLBACK", "rollback");
  }
  s = apply_migrations(db, 0, version);
  if (s) {
    std::string sql = "INSERT INTO meta(key, value) VALUES ('application', '" +
                      std::string(kSchemaApplication) + "'), ('schema_version', '" +
                      std::to_string(version) +
                      "'), ('feature_version', '0'), ('synthetic', '0'), ('provenance', ''), "
                      "('created', '" +
                      now_iso8601() + "')";
    s = exec(db, sql, "write meta");
  }
  if (s) s = exec(db, "PRAGMA application_id = " + std::to_string(kSchemaApplicationId), "app id");
  if (s) s = exec(db, "PRAGMA user_version = " + std::to_string(version), "user version");
  if (!s) {
    exec(db, "ROLLBACK", "rollback");
    return s;
  }
  return exec(db, "COMMIT", "commit");
}

}  // namespace

Status Database::create_at_version(const std::string& path, int version) {
  if (version < 1 || version > kSchemaVersion)
    return Status::Error("create_at_version: version must be in [1, " +
                         std::to_string(kSchemaVersion) + "]");
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) return Status::Error(path + ": already exists");
  sqlite3* db = nullptr;
  int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  if (rc != SQLITE_OK) {
    std::string m = path + ": " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
    sqlite3_close_v2(db);
    return Status::Error(m);
  }
  Status s = set_wal(db);
  if (s) s = create_fresh(db, version);
  sqlite3_close_v2(db);
  return s;
}

Status Database::open(const std::string& path, OpenMode mode, Database* out) {
  out->close();
  std::error_code ec;
  bool exists = std::filesystem::exists(path, ec);
  if (exists && std::filesystem::is_directory(path, ec))
    return Status::Error(path + ": is a directory, not a database file");
  if (!exists && mode != OpenMode::Create)
    return Status::Error(path +
                         ": no such database file (use `crowdctl db build --out` to create one)");
  bool empty = !exists;
  if (exists) {
    Status h = check_header(path, &empty);
    if (!h) return h;
    if (empty && mode != OpenMode::Create)
      return Status::Error(path + ": empty file, not a crowdctl gesture database");
  }
  int flags = mode == OpenMode::ReadOnly ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE;
  if (mode == OpenMode::Create) flags |= SQLITE_OPEN_CREATE;
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->read_only = mode == OpenMode::ReadOnly;
  std::string target = path;
  if (mode == OpenMode::ReadOnly && exists && !empty && read_only_location(path)) {
    // SQLite reads a WAL database only if it can create FILE-shm next to it; with no
    // write-ahead log to read, the file alone is the database and opens as immutable.
    std::error_code wec;
    if (!std::filesystem::exists(path + "-wal", wec)) {
      target = immutable_uri(path);
      flags |= SQLITE_OPEN_URI;
      impl->notice = path + ": opened read-only (immutable): its directory is not writable";
    }
  }
  int rc = sqlite3_open_v2(target.c_str(), &impl->db, flags, nullptr);
  if (rc != SQLITE_OK) {
    return Status::Error(
        path + ": cannot open: " + (impl->db ? sqlite3_errmsg(impl->db) : sqlite3_errstr(rc)));
  }
  sqlite3_extended_result_codes(impl->db, 1);
  sqlite3_busy_timeout(impl->db, 5000);
  sqlite3* db = impl->db;

  if (!empty) {
    // A valid SQLite file without a single table holds nobody's data: it is what a process
    // killed while creating a database leaves behind (journal mode set, schema not yet
    // committed). Initialise it rather than refusing it.
    Stmt s(db, "SELECT count(*) FROM sqlite_schema");
    if (s.ok() && s.step() == SQLITE_ROW && s.i64(0) == 0) {
      if (mode == OpenMode::ReadOnly)
        return Status::Error(
            path + ": an empty SQLite file (no tables), not a crowdctl gesture database yet");
      empty = true;
    }
  }
  if (empty) {
    // A new file: create the current schema (unless a concurrent process just did).
    bool raced = false;
    Status s = set_wal(db);
    if (s) s = create_fresh(db, kSchemaVersion, &raced);
    if (!s) return Status::Error(path + ": cannot create database: " + s.message());
    empty = !raced;
  }
  if (!empty) {
    // Checks before any write: is it SQLite, is it ours, which schema.
    int app_id = 0;
    {
      Stmt s(db, "PRAGMA application_id");
      if (!s.ok() || s.step() != SQLITE_ROW)
        return Status::Error(path + ": damaged or not a database (" + sqlite3_errmsg(db) +
                             "); left unchanged");
      app_id = static_cast<int>(s.i64(0));
    }
    {
      Stmt s(db, "SELECT count(*) FROM sqlite_schema WHERE type = 'table' AND name = 'meta'");
      int step = s.ok() ? s.step() : SQLITE_ERROR;
      if (step != SQLITE_ROW)
        return Status::Error(path + ": damaged database, cannot read its schema (" +
                             sqlite3_errmsg(db) + "); left unchanged");
      if (s.i64(0) == 0 || app_id != kSchemaApplicationId)
        return Status::Error(path +
                             ": an SQLite file but not a crowdctl gesture database "
                             "(no crowdctl meta table / application id); left unchanged");
    }
    std::string app, ver;
    bool found = false;
    if (Status s = impl->get_meta("application", &app, &found);
        !s || !found || app != kSchemaApplication)
      return Status::Error(path + ": meta table is not crowdctl's; left unchanged");
    if (Status s = impl->get_meta("schema_version", &ver, &found); !s || !found)
      return Status::Error(path + ": meta has no schema_version; left unchanged");
    int version = 0;
    try {
      version = std::stoi(ver);
    } catch (...) {
      return Status::Error(path + ": meta schema_version '" + ver + "' is not a number");
    }
    if (version > kSchemaVersion)
      return Status::Error(path + ": schema version " + std::to_string(version) +
                           " is newer than this program's " + std::to_string(kSchemaVersion) +
                           "; upgrade crowdctl (file left unchanged)");
    if (version < 1) return Status::Error(path + ": bad schema version " + ver);
    if (version < kSchemaVersion) {
      if (mode == OpenMode::ReadOnly)
        return Status::Error(path + ": schema version " + std::to_string(version) +
                             " needs a migration to " + std::to_string(kSchemaVersion) +
                             "; open it read-write (e.g. `crowdctl db rebuild`)");
      Status s = exec(db, "BEGIN IMMEDIATE", "begin migration");
      if (s) {  // under the write lock: another process may have migrated it meanwhile
        std::string now;
        if (Status m = impl->get_meta("schema_version", &now, &found); m && found) {
          try {
            version = std::stoi(now);
          } catch (...) {
          }
        }
      }
      if (s && version < kSchemaVersion) s = apply_migrations(db, version, kSchemaVersion);
      if (s) s = impl->set_meta("schema_version", std::to_string(kSchemaVersion));
      if (s)
        s = exec(db, "PRAGMA user_version = " + std::to_string(kSchemaVersion), "user version");
      if (!s) {
        exec(db, "ROLLBACK", "rollback");
        return Status::Error(path + ": migration failed, file left at version " +
                             std::to_string(version) + ": " + s.message());
      }
      if (Status c = exec(db, "COMMIT", "commit migration"); !c) return c;
    }
    if (mode != OpenMode::ReadOnly) {
      if (Status s = set_wal(db); !s) return Status::Error(path + ": " + s.message());
    }
  }
  exec(db, "PRAGMA synchronous = FULL", "synchronous");
  exec(db, "PRAGMA foreign_keys = ON", "foreign keys");
  out->impl_ = std::move(impl);
  return Status::Ok();
}

Status Database::meta(DbMeta* out) const {
  if (!is_open()) return Status::Error("database not open");
  auto get = [&](const char* key, std::string* v) {
    bool found = false;
    Status s = impl_->get_meta(key, v, &found);
    if (s && !found) v->clear();
    return s;
  };
  std::string sv, fv, syn;
  Status s = get("schema_version", &sv);
  if (s) s = get("feature_version", &fv);
  if (s) s = get("synthetic", &syn);
  if (s) s = get("provenance", &out->provenance);
  if (s) s = get("created", &out->created);
  if (!s) return s;
  out->schema_version = std::atoi(sv.c_str());
  out->feature_version = std::atoi(fv.c_str());
  out->synthetic = syn == "1";
  return Status::Ok();
}

Status Database::set_provenance(bool synthetic, const std::string& provenance) {
  if (!is_open()) return Status::Error("database not open");
  return impl_->txn([&] {
    Status s = impl_->set_meta("synthetic", synthetic ? "1" : "0");
    if (s) s = impl_->set_meta("provenance", provenance);
    return s;
  });
}

Status Database::transaction(const std::function<Status()>& fn) {
  if (!is_open()) return Status::Error("database not open");
  return impl_->txn(fn);
}

Status Database::set_bulk_load(bool on) {
  if (!is_open()) return Status::Error("database not open");
  if (impl_->read_only) return Status::Error(impl_->path + ": database opened read-only");
  if (impl_->txn_depth > 0) return Status::Error("set_bulk_load: not inside a transaction");
  sqlite3* db = impl_->db;
  if (on) {
    Status s = exec(db, "PRAGMA journal_mode = MEMORY", "bulk journal mode");
    if (s) s = exec(db, "PRAGMA synchronous = OFF", "bulk synchronous");
    if (s) s = exec(db, "PRAGMA cache_size = -65536", "bulk cache size");
    return s;
  }
  Status s = exec(db, "PRAGMA cache_size = -2000", "cache size");
  if (s) s = exec(db, "PRAGMA synchronous = FULL", "synchronous");
  if (s) s = exec(db, "PRAGMA journal_mode = WAL", "journal mode");
  if (!s) return s;
  // Nothing was synced during the bulk load: flush the file before anyone relies on it.
  int fd = ::open(impl_->path.c_str(), O_RDONLY);
  if (fd < 0)
    return Status::Error(impl_->path + ": cannot reopen to sync: " + std::strerror(errno));
  int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) return Status::Error(impl_->path + ": fsync failed: " + std::strerror(errno));
  return Status::Ok();
}

Status Database::integrity_check() const {
  if (!is_open()) return Status::Error("database not open");
  Stmt s(impl_->db, "PRAGMA integrity_check");
  if (Status p = s.prepared("integrity check"); !p) return p;
  std::string all;
  while (s.step() == SQLITE_ROW) {
    std::string r = s.text(0);
    if (r == "ok") return Status::Ok();
    all += r + "; ";
  }
  return Status::Error(impl_->path + ": integrity check failed: " + all);
}

// [SECTION] Writes

Status Database::add_designer(const std::string& name, bool synthetic, std::int64_t* id,
                              double priority) {
  if (!is_open()) return Status::Error("database not open");
  if (name.empty()) return Status::Error("designer name must not be empty");
  std::int64_t tmp = 0;
  Status s = impl_->txn([&] { return impl_->designer_id(name, true, synthetic, priority, &tmp); });
  if (s && id) *id = tmp;
  return s;
}

Status Database::add_clip(const sim::CrowdClip& clip, std::int64_t* id) {
  if (!is_open()) return Status::Error("database not open");
  if (clip.name.empty()) return Status::Error("clip name must not be empty");
  std::string json = sim::clip_to_json(clip);
  std::int64_t tmp = 0;
  Status s = impl_->txn([&] {
    Stmt st(impl_->db, "INSERT INTO clips(name, label, provenance, clip_json) VALUES(?1,?2,?3,?4)");
    if (Status p = st.prepared("add clip"); !p) return p;
    st.bind(1, clip.name).bind(2, clip.label).bind(3, clip.provenance).bind(4, json);
    int rc = st.step();
    if (rc == SQLITE_CONSTRAINT_UNIQUE)
      return Status::Error("clip '" + clip.name + "' already exists");
    if (rc != SQLITE_DONE)
      return Status::Error(std::string("add clip: ") + sqlite3_errmsg(impl_->db));
    tmp = sqlite3_last_insert_rowid(impl_->db);
    return Status::Ok();
  });
  if (s && id) *id = tmp;
  return s;
}

namespace {
Status insert_features(StmtCache& cache, sqlite3* db, std::int64_t rec_id, int version,
                       const std::vector<float>& f) {
  Stmt st(cache, db,
          "INSERT OR REPLACE INTO features(recording_id, feature_version, dim, data) "
          "VALUES(?1, ?2, ?3, ?4)");
  if (Status p = st.prepared("store features"); !p) return p;
  st.bind(1, rec_id).bind(2, version).bind(3, static_cast<int>(f.size()));
  st.bind_blob(4, f.data(), static_cast<int>(f.size() * sizeof(float)));
  return step_done(st, db, "store features");
}
}  // namespace

Status Database::add_recording(const Recording& rec, std::int64_t* id,
                               const Featurizer* featurizer) {
  if (!is_open()) return Status::Error("database not open");
  if (rec.meta.designer.empty()) return Status::Error("recording has no designer");
  std::vector<float> feat;
  int fversion = 0;
  if (featurizer) {
    DbMeta m;
    if (Status s = meta(&m); !s) return s;
    fversion = m.feature_version;
    if (fversion > 0) {
      if (Status s = (*featurizer)(rec, &feat); !s)
        return Status::Error("recording features: " + s.message());
    }
  }
  std::string jsonl = recording_to_jsonl(rec);
  std::int64_t tmp = 0;
  Status s = impl_->txn([&] {
    std::int64_t did = 0;
    bool synthetic = rec.meta.designer.rfind("synthetic:", 0) == 0;
    if (Status d = impl_->designer_id(rec.meta.designer, true, synthetic, -1, &did); !d) return d;
    Stmt st(impl_->cache, impl_->db,
            "INSERT INTO recordings(designer_id, clip_id, created, screen_w, screen_h, "
            "screen_dpi, jsonl) VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7)");
    if (Status p = st.prepared("add recording"); !p) return p;
    st.bind(1, did);
    if (rec.meta.clip.empty()) {
      st.bind_null(2);
    } else {
      std::int64_t cid = 0;
      if (Status c = find_clip(rec.meta.clip, &cid); !c)
        return Status::Error("recording refers to clip '" + rec.meta.clip +
                             "', which is not in the database");
      st.bind(2, cid);
    }
    st.bind(3, rec.meta.created.empty() ? now_iso8601() : rec.meta.created);
    st.bind(4, rec.meta.screen_w).bind(5, rec.meta.screen_h).bind(6, rec.meta.screen_dpi);
    st.bind_static(7, jsonl);  // jsonl outlives this statement
    if (Status r = step_done(st, impl_->db, "add recording"); !r) return r;
    tmp = sqlite3_last_insert_rowid(impl_->db);
    if (fversion > 0 && !feat.empty())
      return insert_features(impl_->cache, impl_->db, tmp, fversion, feat);
    return Status::Ok();
  });
  if (s && id) *id = tmp;
  return s;
}

namespace {
Status delete_where(sqlite3* db, const char* sql, std::int64_t id, const char* what, bool* any) {
  Stmt st(db, sql);
  if (Status p = st.prepared(what); !p) return p;
  st.bind(1, id);
  Status s = step_done(st, db, what);
  if (any) *any = sqlite3_changes(db) > 0;
  return s;
}

/// `out` = the rows of `st`, each made by `read(st)`; an error is named `what`.
template <class Row, class Read>
Status read_rows(Stmt& st, sqlite3* db, const char* what, std::vector<Row>* out, Read read) {
  out->clear();
  if (Status p = st.prepared(what); !p) return p;
  int rc;
  while ((rc = st.step()) == SQLITE_ROW) out->push_back(read(st));
  if (rc != SQLITE_DONE) return Status::Error(std::string(what) + ": " + sqlite3_errmsg(db));
  return Status::Ok();
}

/// One statement of a cascade: the DELETE (?1 = the id) and what its error calls it.
struct Deletion {
  const char* sql;
  const char* what;
};

/// Runs `steps` in order, stopping at the first error; the last step deletes the row itself
/// and, when it deletes nothing, the answer is "no <noun> with id <id>".
Status delete_cascade(sqlite3* db, std::int64_t id, const std::string& noun,
                      const std::vector<Deletion>& steps) {
  bool any = false;
  Status s = Status::Ok();
  for (size_t i = 0; i < steps.size() && s; ++i)
    s = delete_where(db, steps[i].sql, id, steps[i].what, i + 1 == steps.size() ? &any : nullptr);
  if (s && !any) return Status::Error("no " + noun + " with id " + std::to_string(id));
  return s;
}

/// Deletes the <noun> `id` (a clip or a designer: table <noun>s), the recordings that name it
/// (<noun>_id) with their features and, with `motions`, the motions fitted to it.
Status delete_with_recordings(sqlite3* db, std::int64_t id, const std::string& noun, bool motions) {
  const std::string owned = " WHERE " + noun + "_id = ?1";
  const std::string features =
      "DELETE FROM features WHERE recording_id IN (SELECT id FROM recordings" + owned + ")";
  const std::string recordings = "DELETE FROM recordings" + owned;
  const std::string fitted = "DELETE FROM motions" + owned;
  const std::string row = "DELETE FROM " + noun + "s WHERE id = ?1";
  const std::string what = "delete " + noun;
  std::vector<Deletion> steps = {{features.c_str(), "delete features"},
                                 {recordings.c_str(), "delete recordings"}};
  if (motions) steps.push_back({fitted.c_str(), "delete motions"});
  steps.push_back({row.c_str(), what.c_str()});
  return delete_cascade(db, id, noun, steps);
}
}  // namespace

Status Database::delete_recording(std::int64_t id) {
  if (!is_open()) return Status::Error("database not open");
  return impl_->txn([&] {
    return delete_cascade(impl_->db, id, "recording",
                          {{"DELETE FROM features WHERE recording_id = ?1", "delete features"},
                           {"DELETE FROM recordings WHERE id = ?1", "delete recording"}});
  });
}

Status Database::delete_clip(std::int64_t id) {
  if (!is_open()) return Status::Error("database not open");
  return impl_->txn([&] { return delete_with_recordings(impl_->db, id, "clip", true); });
}

Status Database::delete_designer(std::int64_t id) {
  if (!is_open()) return Status::Error("database not open");
  return impl_->txn([&] { return delete_with_recordings(impl_->db, id, "designer", false); });
}

Status Database::set_motion(std::int64_t clip_id, const sim::CrowdMotion& m, int fit_version) {
  if (!is_open()) return Status::Error("database not open");
  if (!m.valid())
    return Status::Error("set_motion: crowd motion is not valid (NaN or bad weights)");
  std::string json = sim::motion_to_json(m);
  return impl_->txn([&] {
    Stmt st(impl_->db,
            "INSERT OR REPLACE INTO motions(clip_id, fit_version, motion_json) "
            "VALUES(?1, ?2, ?3)");
    if (Status p = st.prepared("store motion"); !p) return p;
    st.bind(1, clip_id).bind(2, fit_version).bind(3, json);
    return step_done(st, impl_->db, "store motion");
  });
}

// [SECTION] Reads

Status Database::list_designers(std::vector<DesignerRow>* out) const {
  if (!is_open()) return Status::Error("database not open");
  Stmt st(impl_->db, "SELECT id, name, synthetic, priority FROM designers ORDER BY id");
  return read_rows(st, impl_->db, "list designers", out, [](Stmt& r) {
    return DesignerRow{r.i64(0), r.text(1), r.i64(2) != 0, r.f64(3)};
  });
}

Status Database::list_clips(std::vector<ClipRow>* out) const {
  if (!is_open()) return Status::Error("database not open");
  Stmt st(impl_->db, "SELECT id, name, label, provenance, clip_json FROM clips ORDER BY id");
  return read_rows(st, impl_->db, "list clips", out, [](Stmt& r) {
    return ClipRow{r.i64(0), r.text(1), r.text(2), r.text(3), r.text(4)};
  });
}

Status Database::list_recordings(std::vector<RecordingRow>* out, bool with_events) const {
  if (!is_open()) return Status::Error("database not open");
  Stmt st(impl_->db, with_events ? "SELECT id, designer_id, clip_id, created, screen_w, screen_h, "
                                   "screen_dpi, jsonl FROM recordings ORDER BY id"
                                 : "SELECT id, designer_id, clip_id, created, screen_w, screen_h, "
                                   "screen_dpi FROM recordings ORDER BY id");
  return read_rows(st, impl_->db, "list recordings", out, [&](Stmt& r) {
    return RecordingRow{r.i64(0),
                        r.i64(1),
                        r.is_null(2) ? 0 : r.i64(2),
                        r.text(3),
                        r.f64(4),
                        r.f64(5),
                        r.f64(6),
                        with_events ? r.text(7) : std::string()};
  });
}

Status Database::get_recording(std::int64_t id, Recording* out) const {
  if (!is_open()) return Status::Error("database not open");
  Stmt st(impl_->db, "SELECT jsonl FROM recordings WHERE id = ?1");
  if (Status p = st.prepared("get recording"); !p) return p;
  st.bind(1, id);
  if (st.step() != SQLITE_ROW) return Status::Error("no recording with id " + std::to_string(id));
  return parse_recording(st.text(0), impl_->path + ": recording " + std::to_string(id), out);
}

Status Database::get_clip(std::int64_t id, sim::CrowdClip* out) const {
  if (!is_open()) return Status::Error("database not open");
  Stmt st(impl_->db, "SELECT clip_json FROM clips WHERE id = ?1");
  if (Status p = st.prepared("get clip"); !p) return p;
  st.bind(1, id);
  if (st.step() != SQLITE_ROW) return Status::Error("no clip with id " + std::to_string(id));
  return sim::parse_clip_json(st.text(0), impl_->path + ": clip " + std::to_string(id), out);
}

Status Database::find_clip(const std::string& name, std::int64_t* id) const {
  if (!is_open()) return Status::Error("database not open");
  Stmt st(impl_->cache, impl_->db, "SELECT id FROM clips WHERE name = ?1");
  if (Status p = st.prepared("find clip"); !p) return p;
  st.bind(1, name);
  if (st.step() != SQLITE_ROW) return Status::Error("no clip named '" + name + "'");
  *id = st.i64(0);
  return Status::Ok();
}

Status Database::list_motions(int fit_version,
                              std::vector<std::pair<std::int64_t, std::string>>* out) const {
  if (!is_open()) return Status::Error("database not open");
  out->clear();
  Stmt st(impl_->db,
          "SELECT clip_id, motion_json FROM motions WHERE fit_version = ?1 ORDER BY clip_id");
  if (Status p = st.prepared("list motions"); !p) return p;
  st.bind(1, fit_version);
  int rc;
  while ((rc = st.step()) == SQLITE_ROW) out->emplace_back(st.i64(0), st.text(1));
  if (rc != SQLITE_DONE)
    return Status::Error(std::string("list motions: ") + sqlite3_errmsg(impl_->db));
  return Status::Ok();
}

Status Database::counts(std::int64_t* designers, std::int64_t* clips, std::int64_t* recordings,
                        std::int64_t* features, std::int64_t* motions) const {
  if (!is_open()) return Status::Error("database not open");
  auto count = [&](const char* sql, std::int64_t* out) {
    if (!out) return Status::Ok();
    Stmt st(impl_->db, sql);
    if (Status p = st.prepared("count"); !p) return p;
    if (st.step() != SQLITE_ROW)
      return Status::Error(std::string("count: ") + sqlite3_errmsg(impl_->db));
    *out = st.i64(0);
    return Status::Ok();
  };
  Status s = count("SELECT count(*) FROM designers", designers);
  if (s) s = count("SELECT count(*) FROM clips", clips);
  if (s) s = count("SELECT count(*) FROM recordings", recordings);
  if (s) s = count("SELECT count(*) FROM features", features);
  if (s) s = count("SELECT count(*) FROM motions", motions);
  return s;
}

// [SECTION] Derived data

Status Database::rebuild_features(const Featurizer& featurizer, int feature_version, bool force,
                                  const Progress& progress, std::int64_t* rebuilt,
                                  std::vector<std::string>* skipped) {
  if (!is_open()) return Status::Error("database not open");
  if (feature_version < 1) return Status::Error("feature version must be >= 1");
  std::int64_t done = 0, seen = 0;
  Status s = impl_->txn([&]() -> Status {
    sqlite3* db = impl_->db;
    Stmt del(db, "DELETE FROM features WHERE feature_version != ?1");
    if (Status p = del.prepared("drop old features"); !p) return p;
    del.bind(1, feature_version);
    if (Status d = step_done(del, db, "drop old features"); !d) return d;
    if (force) {
      if (Status d = exec(db, "DELETE FROM features", "drop features"); !d) return d;
    }
    std::int64_t total = 0;
    {
      Stmt c(db,
             "SELECT count(*) FROM recordings WHERE id NOT IN (SELECT recording_id FROM features)");
      if (c.ok() && c.step() == SQLITE_ROW) total = c.i64(0);
    }
    Stmt sel(db,
             "SELECT id, jsonl FROM recordings WHERE id NOT IN "
             "(SELECT recording_id FROM features) ORDER BY id");
    if (Status p = sel.prepared("read recordings"); !p) return p;
    std::vector<std::pair<std::int64_t, std::vector<float>>> batch;
    int rc;
    std::int64_t step = std::max<std::int64_t>(1, total / 100);
    while ((rc = sel.step()) == SQLITE_ROW) {
      std::int64_t id = sel.i64(0);
      Recording rec;
      const std::string name = "recording " + std::to_string(id);
      std::vector<float> f;
      Status p = parse_recording(sel.text(1), name, &rec);
      if (p) {
        p = featurizer(rec, &f);
        if (!p) p = Status::Error(name + ": " + p.message());
      }
      ++seen;
      if (progress && seen % step == 0) progress(seen, total);
      if (!p) {  // one unusable row never blocks the others: skip it and say which
        if (skipped) skipped->push_back(p.message());
        continue;
      }
      batch.emplace_back(id, std::move(f));
      ++done;
    }
    if (rc != SQLITE_DONE)
      return Status::Error(std::string("read recordings: ") + sqlite3_errmsg(db));
    for (const auto& [id, f] : batch)
      if (Status w = insert_features(impl_->cache, db, id, feature_version, f); !w) return w;
    if (progress && seen % step != 0) progress(seen, total);
    return impl_->set_meta("feature_version", std::to_string(feature_version));
  });
  if (s && rebuilt) *rebuilt = done;
  return s;
}

Status Database::rebuild_motions(const MotionFitter& fitter, int fit_version, bool force,
                                 const Progress& progress, std::vector<std::string>* skipped) {
  if (!is_open()) return Status::Error("database not open");
  return impl_->txn([&]() -> Status {
    sqlite3* db = impl_->db;
    if (force) {
      Stmt d(db, "DELETE FROM motions WHERE fit_version = ?1");
      if (Status p = d.prepared("drop motions"); !p) return p;
      d.bind(1, fit_version);
      if (Status x = step_done(d, db, "drop motions"); !x) return x;
    }
    std::vector<std::pair<std::int64_t, std::string>> todo;
    {
      Stmt sel(db,
               "SELECT id, clip_json FROM clips WHERE id NOT IN "
               "(SELECT clip_id FROM motions WHERE fit_version = ?1) ORDER BY id");
      if (Status p = sel.prepared("read clips"); !p) return p;
      sel.bind(1, fit_version);
      while (sel.step() == SQLITE_ROW) todo.emplace_back(sel.i64(0), sel.text(1));
    }
    std::int64_t done = 0;
    for (const auto& [id, json] : todo) {
      sim::CrowdClip clip;
      const std::string name = "clip " + std::to_string(id);
      sim::CrowdMotion m;
      Status p = sim::parse_clip_json(json, name, &clip);
      if (p) {
        p = fitter(clip, &m);
        if (!p) p = Status::Error(name + ": fit: " + p.message());
      }
      ++done;
      if (progress) progress(done, static_cast<std::int64_t>(todo.size()));
      if (!p) {  // skipped and listed; its recordings are left out of the examples
        if (skipped) skipped->push_back(p.message());
        continue;
      }
      if (m.label.empty()) m.label = clip.label;
      if (Status w = set_motion(id, m, fit_version); !w) return w;
    }
    return Status::Ok();
  });
}

Status Database::load_examples(int feature_version, int fit_version, ExampleSet* out) const {
  if (!is_open()) return Status::Error("database not open");
  out->examples.clear();
  out->motions.clear();
  out->feature_version = feature_version;
  sqlite3* db = impl_->db;
  Stmt st(db,
          "SELECT r.id, r.clip_id, r.designer_id, c.label, d.synthetic, d.priority, f.dim, f.data "
          "FROM features f JOIN recordings r ON r.id = f.recording_id "
          "JOIN designers d ON d.id = r.designer_id JOIN clips c ON c.id = r.clip_id "
          "WHERE f.feature_version = ?1 AND r.clip_id IN "
          "(SELECT clip_id FROM motions WHERE fit_version = ?2) ORDER BY r.id");
  if (Status p = st.prepared("load examples"); !p) return p;
  st.bind(1, feature_version);
  st.bind(2, fit_version);
  int rc;
  int dim = -1;
  while ((rc = st.step()) == SQLITE_ROW) {
    Example e;
    e.recording_id = st.i64(0);
    e.clip_id = st.i64(1);
    e.designer_id = st.i64(2);
    e.label = st.text(3);
    e.synthetic = st.i64(4) != 0;
    e.priority = st.f64(5);
    std::int64_t d = st.i64(6);
    if (d <= 0 || d > 100000 || st.bytes(7) != d * static_cast<std::int64_t>(sizeof(float)))
      return Status::Error(impl_->path + ": recording " + std::to_string(e.recording_id) +
                           ": feature blob size does not match its dimension");
    if (dim >= 0 && d != dim)
      return Status::Error(impl_->path +
                           ": feature dimensions differ between recordings "
                           "(run `crowdctl db rebuild --force`)");
    dim = static_cast<int>(d);
    e.features.resize(static_cast<std::size_t>(d));
    std::memcpy(e.features.data(), st.blob(7), static_cast<std::size_t>(d) * sizeof(float));
    bool finite =
        std::all_of(e.features.begin(), e.features.end(), [](float v) { return std::isfinite(v); });
    if (!finite)
      return Status::Error(impl_->path + ": recording " + std::to_string(e.recording_id) +
                           ": stored features contain NaN/inf");
    if (!(e.priority > 0) || !std::isfinite(e.priority)) e.priority = 1;
    out->examples.push_back(std::move(e));
  }
  if (rc != SQLITE_DONE) return Status::Error(std::string("load examples: ") + sqlite3_errmsg(db));
  Stmt ms(db, "SELECT clip_id, motion_json FROM motions WHERE fit_version = ?1 ORDER BY clip_id");
  if (Status p = ms.prepared("load motions"); !p) return p;
  ms.bind(1, fit_version);
  while ((rc = ms.step()) == SQLITE_ROW) {
    sim::CrowdMotion m;
    std::int64_t cid = ms.i64(0);
    if (Status p = motion_from_json_safe(ms.text(1), &m); !p)
      return Status::Error(impl_->path + ": motion of clip " + std::to_string(cid) + ": " +
                           p.message());
    out->motions.emplace_back(cid, std::move(m));
  }
  if (rc != SQLITE_DONE) return Status::Error(std::string("load motions: ") + sqlite3_errmsg(db));
  return Status::Ok();
}

}  // namespace control
