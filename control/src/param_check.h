// param_check.h - range checks of parameter structs for the validate() functions of control/
// (the rule: README, Conventions).
#pragma once
#include <cmath>
#include <cstdio>
#include <string>

#include "sim/status.h"

namespace control::detail {

/// Collects the first out-of-range field of a parameter struct, named "Struct.field".
class ParamCheck {
 public:
  explicit ParamCheck(const char* struct_name) : struct_name_(struct_name) {}

  /// value must be finite and in [lo, hi] (inclusive); `range` is how the header writes it.
  ParamCheck& in(const char* field, double value, double lo, double hi, const char* range) {
    if (status_ && !(std::isfinite(value) && value >= lo && value <= hi)) {
      char v[32];
      std::snprintf(v, sizeof v, "%.9g", value);
      status_ = sim::Status::Error(std::string(struct_name_) + "." + field + " = " + v +
                                   ", expected " + range);
    }
    return *this;
  }
  /// value must be >= lo (+infinity allowed, NaN not).
  ParamCheck& at_least(const char* field, double value, double lo, const char* range) {
    if (status_ && !(value >= lo)) return in(field, value, lo, lo - 1, range);
    return *this;
  }
  /// A nested struct's result (its message already names its own struct).
  ParamCheck& nested(const sim::Status& s) {
    if (status_ && !s) status_ = s;
    return *this;
  }
  const sim::Status& status() const { return status_; }

 private:
  const char* struct_name_;
  sim::Status status_;
};

}  // namespace control::detail
