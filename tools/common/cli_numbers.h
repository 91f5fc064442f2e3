// cli_numbers.h - the numeric checks of every program's command line (crowdctl, crowdctl-game,
// crowdctl-boxing-viewer): a value is refused unless it is entirely a number, finite, and in
// its range; the message gives the range (and unit). Integers are refused when written as
// fractions or exponents or when out of range (never saturated).
//
//   app.add_option("--dt", dt, "time step, s")->check(cli::Real(1e-4, 1.0, "s"));
//   app.add_option("--seed", seed, "seed")->check(cli::Integer<unsigned>());
#pragma once
#include <CLI/CLI.hpp>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <system_error>
#include <type_traits>

namespace cli {

namespace detail {
inline std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}
inline std::string interval(double lo, double hi, bool open_lo, const std::string& unit) {
  return (open_lo ? "(" : "[") + num(lo) + ", " + num(hi) + "]" + (unit.empty() ? "" : " " + unit);
}
}  // namespace detail

/// A real number in [lo, hi] (in (lo, hi] with `open_lo`), finite.
inline CLI::Validator Real(double lo, double hi, const std::string& unit = "",
                           bool open_lo = false) {
  const std::string range = detail::interval(lo, hi, open_lo, unit);
  return CLI::Validator(
      [=](std::string& in) -> std::string {
        const char* s = in.c_str();
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(s, &end);
        if (end == s || *end != '\0') return "'" + in + "' is not a number; expected " + range;
        if (!std::isfinite(v) || errno == ERANGE)
          return "'" + in + "' is not a finite number; expected " + range;
        if (v < lo || v > hi || (open_lo && v == lo)) return "'" + in + "' is outside " + range;
        return std::string();
      },
      range);
}

/// An integer of type T in [lo, hi] (default: T's whole range), written in decimal digits
/// ("-" only for signed T): "2.5", "1e23", "-1" for an unsigned T and overflow are refused.
template <class T>
CLI::Validator Integer(T lo = std::numeric_limits<T>::min(), T hi = std::numeric_limits<T>::max(),
                       const std::string& unit = "") {
  static_assert(std::is_integral_v<T>, "cli::Integer is for integer options; use cli::Real");
  const std::string range =
      "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]" + (unit.empty() ? "" : " " + unit);
  return CLI::Validator(
      [=](std::string& in) -> std::string {
        T v{};
        const char* b = in.data();
        const char* e = b + in.size();
        auto [ptr, ec] = std::from_chars(b, e, v);
        if (ec == std::errc::result_out_of_range) return "'" + in + "' is outside " + range;
        if constexpr (std::is_unsigned_v<T>) {  // "-1" is a whole number, just out of range
          T mag{};
          if (in.size() > 1 && in[0] == '-' && std::from_chars(b + 1, e, mag).ptr == e)
            return "'" + in + "' is outside " + range;
        }
        if (ec != std::errc() || ptr != e || b == e)
          return "'" + in + "' is not an integer; expected " + range;
        if (v < lo || v > hi) return "'" + in + "' is outside " + range;
        return std::string();
      },
      range);
}

}  // namespace cli
