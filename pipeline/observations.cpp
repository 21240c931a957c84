#include "pipeline/observations.hpp"

#include <cmath>

namespace forceline::pipeline {

std::vector<closure::Observation> observations(
    const std::vector<ensemble::reducers::NamedProfile>& profiles) {
  std::vector<closure::Observation> out;
  out.reserve(profiles.size());
  for (const auto& p : profiles)
    out.push_back({p.quantity, p.coordinate, p.value, p.standard_error});
  return out;
}

std::vector<closure::Observation> read_observations(const std::string& path) {
  const bool csv = path.size() >= 4 && path.substr(path.size() - 4) == ".csv";
  if (csv) return closure::read_observations(path);
  return observations(
      ensemble::reducers::read_comparison_profiles(path, closure::comparison_quantities()));
}

std::pair<double, double> l2_between(const closure::Observation& a, const closure::Observation& b) {
  double s = 0, s2 = 0;
  int n = 0;
  for (std::size_t k = 0; k < a.value.size() && k < b.value.size(); ++k)
    if (std::isfinite(a.value[k]) && std::isfinite(b.value[k])) {
      s += (a.value[k] - b.value[k]) * (a.value[k] - b.value[k]);
      s2 += b.value[k] * b.value[k];
      ++n;
    }
  if (n == 0) return {NAN, NAN};
  return {std::sqrt(s / n), std::sqrt(s2 / n)};
}

}  // namespace forceline::pipeline
