#include "core/bumpy_wall.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace forceline::core {

namespace {
// Positions y0 + d/2 + k * pitch along y: up to y1 - d/2 at the close-packed pitch, or, over a
// whole period (wrap), `count` rows (rounded to an even number when `even`) at the pitch that
// tiles it, so the gap where the period wraps is a pitch like any other.
std::vector<double> rows_along_y(double y0, double y1, double d, double pitch, bool wrap,
                                 bool even) {
  std::vector<double> ys;
  if (wrap) {
    const double L = y1 - y0;
    auto n = static_cast<long>(even ? 2 * std::lround(L / (2 * pitch)) : std::lround(L / pitch));
    n = std::max(n, even ? 2L : 1L);
    for (long k = 0; k < n; ++k)
      ys.push_back(y0 + 0.5 * d + static_cast<double>(k) * L / static_cast<double>(n));
    return ys;
  }
  for (double y = y0 + 0.5 * d; y <= y1 - 0.5 * d + 1e-12; y += pitch) ys.push_back(y);
  return ys;
}
}  // namespace

void add_bumpy_base(Particles& p, double top, double x0, double x1, double y0, double y1,
                    double disk_radius, bool planar, std::int64_t& next_id, double d,
                    std::int32_t type, bool wrap_y) {
  const double r = 0.5 * d;
  const double z = top - r;
  if (planar) {
    for (double x = x0 + r; x <= x1 - r + 1e-12; x += d) {
      const std::size_t i = p.add(next_id++, x, 0.0, z, r, d * d * d, type, kFrozen | kPlanar);
      p.release_time[i] = 0;
    }
    return;
  }
  const double row = d * std::sqrt(3.0) / 2;  // close-packed triangular rows
  int k = 0;
  for (const double y : rows_along_y(y0, y1, d, row, wrap_y, true)) {
    const double shift = (k++ % 2) ? r : 0.0;
    for (double x = x0 + r + shift; x <= x1 - r + 1e-12; x += d) {
      if (disk_radius > 0 && std::hypot(x, y) > disk_radius) continue;
      const std::size_t i = p.add(next_id++, x, y, z, r, d * d * d, type, kFrozen);
      p.release_time[i] = 0;
    }
  }
}

void add_bumpy_side_wall(Particles& p, double inner, int side, double y0, double y1, double z0,
                         double z1, bool planar, std::int64_t& next_id, double d, std::int32_t type,
                         bool wrap_y) {
  const double r = 0.5 * d;
  const double x = inner + side * r;
  if (planar) {
    for (double z = z0 + r; z <= z1 - r + 1e-12; z += d) {
      const std::size_t i = p.add(next_id++, x, 0.0, z, r, d * d * d, type, kFrozen | kPlanar);
      p.release_time[i] = 0;
    }
    return;
  }
  const double row = d * std::sqrt(3.0) / 2;
  // along y: spheres at the pitch d, the alternate rows shifted by half of it; over a whole
  // period the pitch tiles it, and every row holds all the positions (the shift wraps)
  const std::vector<double> ys =
      wrap_y ? rows_along_y(y0, y1, d, d, true, false) : std::vector<double>{};
  const double pitch = ys.size() > 1 ? ys[1] - ys[0] : d;
  int k = 0;
  for (double z = z0 + r; z <= z1 - r + 1e-12; z += row, ++k) {
    if (wrap_y) {
      for (const double y_row : ys) {
        double y = y_row + ((k % 2) ? 0.5 * pitch : 0.0);
        if (y >= y1) y -= y1 - y0;  // inside the period, as a rebuild would wrap it
        const std::size_t i = p.add(next_id++, x, y, z, r, d * d * d, type, kFrozen);
        p.release_time[i] = 0;
      }
      continue;
    }
    const double shift = (k % 2) ? r : 0.0;
    for (double y = y0 + r + shift; y <= y1 - r + 1e-12; y += d) {
      const std::size_t i = p.add(next_id++, x, y, z, r, d * d * d, type, kFrozen);
      p.release_time[i] = 0;
    }
  }
}

}  // namespace forceline::core
