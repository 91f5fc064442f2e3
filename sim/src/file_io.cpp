// file_io.cpp - see file_io.h.
#include "sim/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>

namespace sim {

namespace fs = std::filesystem;

namespace {

/// The same file: equivalent() when both exist (hard links, symbolic links), else the same
/// normalised absolute path (an output not yet created cannot replace an input, but an input
/// named twice in different spellings is still caught).
bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (fs::equivalent(a, b, ec) && !ec) return true;
  fs::path ca = fs::weakly_canonical(fs::absolute(a, ec), ec);
  if (ec) return false;
  fs::path cb = fs::weakly_canonical(fs::absolute(b, ec), ec);
  if (ec) return false;
  return ca == cb;
}

std::string errno_text(int err) {
  return std::strerror(err);
}

Status fsync_path(const std::string& path, int flags, const std::string& what) {
  int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return Status::Error(what + ": cannot open for fsync: " + errno_text(errno));
  int rc = ::fsync(fd);
  int err = errno;
  ::close(fd);
  // Some file systems do not sync directories (EINVAL); the rename itself has happened.
  if (rc != 0 && !(flags & O_DIRECTORY && (err == EINVAL || err == EROFS)))
    return Status::Error(what + ": fsync failed: " + errno_text(err));
  return Status::Ok();
}

}  // namespace

Status check_output_not_input(const std::string& output, const std::vector<std::string>& inputs,
                              const std::string& what) {
  if (output.empty()) return Status::Ok();
  for (const std::string& in : inputs) {
    if (in.empty()) continue;
    if (same_file(output, in))
      return Status::Error(what + " '" + output + "' is the input '" + in +
                           "': refusing to overwrite an input (choose another output path)");
  }
  return Status::Ok();
}

AtomicFile::~AtomicFile() {
  discard();
}

Status AtomicFile::open(const std::string& path) {
  discard();
  if (path.empty()) return Status::Error("output path is empty");
  std::error_code ec;
  if (fs::is_directory(path, ec))
    return Status::Error(path + ": is a directory (expected a file path)");
  const fs::path p(path);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  // Unique per process, thread and call: two programs writing the same output never share a
  // temporary file; O_EXCL guarantees it even across machines on a shared file system.
  static std::atomic<unsigned> counter{0};
  const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::string name(1, '.');  // appended piecewise (GCC 12 warns falsely on "." + string)
    name.append(p.filename().string()).append(".tmp-").append(std::to_string(::getpid()));
    name.append("-").append(std::to_string(counter.fetch_add(1))).append("-");
    name.append(std::to_string(static_cast<unsigned long long>(stamp) % 1000000007ULL));
    std::string tmp = (dir / name).string();
    int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd >= 0) {
      ::close(fd);
      path_ = path;
      temp_ = tmp;
      return Status::Ok();
    }
    if (errno != EEXIST)
      return Status::Error(path + ": cannot create a temporary file in '" + dir.string() +
                           "': " + errno_text(errno));
  }
  return Status::Error(path + ": cannot create a unique temporary file in '" + dir.string() + "'");
}

Status AtomicFile::commit() {
  if (temp_.empty()) return Status::Error(path_ + ": nothing to commit (no temporary file)");
  if (Status s = fsync_path(temp_, O_RDONLY, path_); !s) {
    discard();
    return s;
  }
  if (::rename(temp_.c_str(), path_.c_str()) != 0) {
    Status s =
        Status::Error(path_ + ": cannot rename the written file into place: " + errno_text(errno));
    discard();
    return s;
  }
  temp_.clear();
  const fs::path p(path_);
  const std::string dir = p.has_parent_path() ? p.parent_path().string() : std::string(".");
  return fsync_path(dir, O_RDONLY | O_DIRECTORY, dir);
}

void AtomicFile::discard() {
  if (!temp_.empty()) ::unlink(temp_.c_str());
  temp_.clear();
}

Status write_file_atomic(const std::string& path, std::string_view data) {
  AtomicFile f;
  if (Status s = f.open(path); !s) return s;
  int fd = ::open(f.temp_path().c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0) return Status::Error(path + ": cannot open for writing: " + errno_text(errno));
  const char* p = data.data();
  std::size_t left = data.size();
  while (left > 0) {
    ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      int err = n < 0 ? errno : ENOSPC;
      ::close(fd);
      return Status::Error(path + ": write failed: " + errno_text(err) +
                           " (the previous file, if any, is unchanged)");
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0)
    return Status::Error(path + ": write failed: " + errno_text(errno) +
                         " (the previous file, if any, is unchanged)");
  return f.commit();
}

}  // namespace sim
