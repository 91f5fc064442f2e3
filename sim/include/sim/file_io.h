// file_io.h - the one rule for output files of every program: an output never replaces one
// of the program's inputs, and it appears complete or not at all (written to a unique
// temporary file in the same directory, fsync'ed, renamed over the target).
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include "sim/status.h"

namespace sim {

/// Refuses an output path that is, or resolves to (symbolic links, hard links, `..`), one of
/// `inputs`. `what` names the output in the message (usually the option, "--out").
/// Empty strings in `inputs` are ignored.
Status check_output_not_input(const std::string& output, const std::vector<std::string>& inputs,
                              const std::string& what = "output");

/// A file being written: `temp_path()` is a unique new file next to `path` (created empty,
/// mode 0644 minus the umask); write it, then commit() fsyncs it, renames it over `path` and
/// fsyncs the directory. Destroyed without a successful commit(), the temporary is removed
/// and `path` is untouched.
class AtomicFile {
 public:
  AtomicFile() = default;
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  /// Creates the temporary file for `path`; the message names the directory on failure.
  Status open(const std::string& path);
  const std::string& temp_path() const { return temp_; }
  const std::string& path() const { return path_; }
  /// Makes the written temporary file the file at `path` (see above).
  Status commit();
  /// Removes the temporary file (also done by the destructor).
  void discard();

 private:
  std::string path_, temp_;
};

/// Writes `data` to `path` through an AtomicFile: on any failure (full disk, no permission)
/// `path` keeps its previous content and the message names the path and the system error.
Status write_file_atomic(const std::string& path, std::string_view data);

}  // namespace sim
