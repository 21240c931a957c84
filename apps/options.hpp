#pragma once
// Values of command-line options, checked whole: "--bin 2x" or "--walks 1e9" is an error
// naming the option and the text, never std::stod's bare "stod" or a silent wrap-around.
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

namespace forceline::apps {

// A finite number; `opt` names the option in the message.
inline double option_number(const std::string& opt, const std::string& v) {
  std::size_t used = 0;
  double x = 0;
  try {
    x = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (v.empty() || used != v.size() || !std::isfinite(x))
    throw std::invalid_argument(opt + ": expected a number, got '" + v + "'");
  return x;
}

// A whole number within [lo, hi].
inline std::int64_t option_integer(const std::string& opt, const std::string& v,
                                   std::int64_t lo = std::numeric_limits<std::int32_t>::min(),
                                   std::int64_t hi = std::numeric_limits<std::int32_t>::max()) {
  const double x = option_number(opt, v);
  if (x != std::floor(x) || std::fabs(x) > 9e15)
    throw std::invalid_argument(opt + ": expected an integer, got '" + v + "'");
  const auto i = static_cast<std::int64_t>(x);
  if (i < lo || i > hi)
    throw std::invalid_argument(opt + ": " + v + " is out of range (" + std::to_string(lo) +
                                " to " + std::to_string(hi) + ")");
  return i;
}

}  // namespace forceline::apps
