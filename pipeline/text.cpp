#include "pipeline/text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace forceline::pipeline {

std::string num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

std::string brief(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%g", x);
  return b;
}

std::string fixed(double x, int digits) {
  if (!std::isfinite(x)) return "-";
  char b[40];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}

std::string sci(double x) {
  if (!std::isfinite(x)) return "-";
  char b[40];
  std::snprintf(b, sizeof b, "%.2e", x);
  return b;
}

std::pair<double, double> mean_se(const std::vector<double>& v) {
  double s = 0, s2 = 0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      s += x;
      s2 += x * x;
      ++n;
    }
  if (n == 0) return {NAN, NAN};
  const double m = s / n;
  const double var = n > 1 ? (s2 - s * s / n) / (n - 1) : NAN;
  return {m, n > 1 ? std::sqrt(std::max(0.0, var) / n) : NAN};
}

std::string pm(std::pair<double, double> v, int digits) {
  return fixed(v.first, digits) + (std::isfinite(v.second) ? " ± " + fixed(v.second, digits) : "");
}

}  // namespace forceline::pipeline
