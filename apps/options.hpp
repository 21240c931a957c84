#pragma once
// Option values of the command line, read whole: "--realisations 4x" is an error naming the
// option, never 4.
#include <stdexcept>
#include <string>

namespace forceline::apps {

inline double parse_number(const std::string& opt, const std::string& v) {
  std::size_t used = 0;
  double x = 0;
  try {
    x = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || v.empty())
    throw std::invalid_argument(opt + ": expected a number, got '" + v + "'");
  return x;
}

inline long long parse_integer(const std::string& opt, const std::string& v) {
  const double x = parse_number(opt, v);
  if (x != static_cast<double>(static_cast<long long>(x)))
    throw std::invalid_argument(opt + ": expected an integer, got '" + v + "'");
  return static_cast<long long>(x);
}

}  // namespace forceline::apps
