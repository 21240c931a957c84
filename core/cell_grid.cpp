#include "core/cell_grid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace forceline::core {

void CellGrid::build(const Box& box, double min_cell, std::span<const double> x,
                     std::span<const double> y, std::span<const double> z, int threads) {
  const std::size_t np = x.size();
  for (int a = 0; a < 3; ++a) {
    const double L = box.length(a);
    if (!(L > 0))
      throw std::invalid_argument("box length must be positive on axis " + std::to_string(a));
    // cap the grid at ~2^21 cells per axis product; wider cells are always correct
    int n = std::max(1, static_cast<int>(std::floor(L / min_cell)));
    n = std::min(n, 1 << 12);
    n_[a] = n;
    lo_[a] = box.lo[a];
    inv_[a] = n / L;
    periodic_[a] = box.periodic[a];
    stencil_[a].clear();
    if (periodic_[a] && n == 1)
      stencil_[a] = {0};
    else if (periodic_[a] && n == 2)
      stencil_[a] = {0, 1};
    else
      stencil_[a] = {-1, 0, 1};
  }
  while (cell_count() > (std::int64_t{1} << 24)) {
    // very large sparse boxes: coarsen the longest axis rather than exhaust memory
    const int a = static_cast<int>(std::max_element(n_.begin(), n_.end()) - n_.begin());
    n_[a] = std::max(1, n_[a] / 2);
    inv_[a] = n_[a] / box.length(a);
    if (periodic_[a] && n_[a] <= 2)
      stencil_[a] = n_[a] == 1 ? std::vector<int>{0} : std::vector<int>{0, 1};
  }

  // the slowest axis: z, or for several threads the axis whose threads - 1 cuts (and one
  // more where a periodic axis wraps) cross the fewest cells, ties kept on z, then y; an
  // axis with fewer than two cells per thread is not cut
  slowest_ = 2;
  if (threads > 1) {
    std::int64_t best = -1;
    for (int a : {2, 1, 0}) {
      if (a != 2 && n_[a] < 2 * threads) continue;
      const std::int64_t across = cell_count() / n_[a];
      const std::int64_t cuts = threads - 1 + (periodic_[a] && stencil_[a].size() == 3 ? 1 : 0);
      if (best < 0 || across * cuts < best) {
        best = across * cuts;
        slowest_ = a;
      }
    }
  }
  // the other two as before: the higher axis the slower
  std::int32_t stride = 1;
  for (int a : {0, 1, 2})
    if (a != slowest_) {
      stride_[a] = stride;
      stride *= n_[a];
    }
  stride_[slowest_] = stride;

  const auto ncell = static_cast<std::size_t>(cell_count());
  cell_.resize(np);
  start_.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < np; ++i) {
    const double p[3] = {x[i], y[i], z[i]};
    int c[3];
    for (int a = 0; a < 3; ++a) {
      // clamped as a double: a grain far outside the box (or NaN) must not overflow the
      // conversion to int (undefined behaviour)
      const double k = std::floor((p[a] - lo_[a]) * inv_[a]);
      c[a] = k > 0 ? static_cast<int>(std::min(k, static_cast<double>(n_[a] - 1))) : 0;
    }
    const std::int32_t cell = flat(c[0], c[1], c[2]);
    cell_[i] = cell;
    ++start_[static_cast<std::size_t>(cell) + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start_[c + 1] += start_[c];
  order_.resize(np);
  cell_sorted_.resize(np);
  // stable placement: particles keep their relative order inside a cell
  fill_.assign(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < np; ++i) {
    const auto k = static_cast<std::size_t>(fill_[static_cast<std::size_t>(cell_[i])]++);
    order_[k] = static_cast<std::int32_t>(i);
    cell_sorted_[k] = cell_[i];
  }
}

}  // namespace forceline::core
