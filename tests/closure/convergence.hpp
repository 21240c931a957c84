#pragma once
// Helpers shared by the closure tests: observed orders of convergence from errors on a
// sequence of resolutions refined by a constant factor.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace forceline::closure::test {

inline std::vector<double> observed_orders(const std::vector<double>& errors, double refinement) {
  std::vector<double> p;
  for (std::size_t i = 1; i < errors.size(); ++i)
    p.push_back(std::log(errors[i - 1] / errors[i]) / std::log(refinement));
  return p;
}

inline void print_orders(const std::string& name, const std::vector<double>& errors,
                         const std::vector<double>& orders) {
  std::printf("%-44s errors:", name.c_str());
  for (double e : errors) std::printf(" %.3e", e);
  std::printf("  orders:");
  for (double p : orders) std::printf(" %.3f", p);
  std::printf("\n");
}

}  // namespace forceline::closure::test
