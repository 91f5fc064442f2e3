// status.h - error values for data errors (bad files, bad input). Programmer errors assert.
#pragma once
#include <string>
#include <utility>

namespace sim {

/// Result of an operation that can fail on user data. Usually checked with `if (!s) ...`.
/// The message names the file/line or field and what was expected, ready to show a user.
class Status {
 public:
  Status() = default;
  static Status Ok() { return Status(); }
  static Status Error(std::string message) { return Status(std::move(message), false); }
  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const std::string& message() const { return message_; }

 private:
  Status(std::string m, bool ok) : ok_(ok), message_(std::move(m)) {}
  bool ok_ = true;
  std::string message_;
};

}  // namespace sim
