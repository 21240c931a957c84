#include "closure/table.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace forceline::closure {

namespace {

void check_increasing(const std::vector<double>& v, const char* name) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) throw std::invalid_argument(std::string(name) + ": not finite");
    if (i > 0 && !(v[i] > v[i - 1]))
      throw std::invalid_argument(std::string(name) + ": must be strictly increasing");
  }
}

// Index of the left node of the interval holding t and the weight of the right node, clamped.
void locate(const std::vector<double>& nodes, double t, std::size_t& i, double& w) {
  if (nodes.size() == 1 || t <= nodes.front()) {
    i = 0;
    w = 0;
    return;
  }
  if (t >= nodes.back()) {
    i = nodes.size() - 2;
    w = 1;
    return;
  }
  i = static_cast<std::size_t>(std::upper_bound(nodes.begin(), nodes.end(), t) - nodes.begin()) - 1;
  w = (t - nodes[i]) / (nodes[i + 1] - nodes[i]);
}

}  // namespace

void Table::validate() const {
  if (x.empty()) throw std::invalid_argument("table: x is empty");
  check_increasing(x, "table x");
  check_increasing(z, "table z");
  const std::size_t nz = std::max<std::size_t>(1, z.size());
  if (values.size() != x.size() * nz)
    throw std::invalid_argument("table: values has " + std::to_string(values.size()) +
                                " entries, expected " + std::to_string(x.size() * nz));
  for (double v : values)
    if (!std::isfinite(v)) throw std::invalid_argument("table: a value is not finite");
}

double Table::operator()(double lateral, double depth) const {
  const std::size_t nx = x.size();
  std::size_t ix = 0;
  double wx = 0;
  locate(x, lateral, ix, wx);
  const std::size_t ix1 = nx > 1 ? ix + 1 : ix;
  auto row = [&](std::size_t iz) {
    return (1 - wx) * values[iz * nx + ix] + wx * values[iz * nx + ix1];
  };
  if (z.size() <= 1) return row(0);
  std::size_t iz = 0;
  double wz = 0;
  locate(z, depth, iz, wz);
  return (1 - wz) * row(iz) + wz * row(iz + 1);
}

}  // namespace forceline::closure
