#pragma once
// Elemental volumes (paper section 2.1): cuboid bins in x-z (silos, 2-D) or toroidal bins in
// r-z (axisymmetric piles, cylindrical silos), default 2 d_p x 2 d_p.
#include <cmath>
#include <cstddef>

namespace forceline::ensemble::reducers {

struct BinGrid {
  bool axisymmetric = false;
  double axis_x = 0, axis_y = 0;  // the axis (r = 0) or the centre plane x = axis_x
  double c0 = 0, dc = 2;          // lateral coordinate (x, or r) of the first edge, width
  double z0 = 0, dz = 2;
  int nc = 1, nz = 1;
  double thickness = 1;  // Cartesian bins' length along y: 1 in 2-D (per d_p), the period in 3-D

  std::size_t size() const { return static_cast<std::size_t>(nc) * static_cast<std::size_t>(nz); }
  // Lateral coordinate of a point: r (axisymmetric) or x - axis_x.
  double lateral(double x, double y) const {
    return axisymmetric ? std::hypot(x - axis_x, y - axis_y) : x - axis_x;
  }
  // Lateral unit vector at a point: e_r (toroidal bins; e_x on the axis) or e_x.
  void lateral_axis(double x, double y, double& ex, double& ey) const {
    const double r = axisymmetric ? std::hypot(x - axis_x, y - axis_y) : 0.0;
    ex = r > 0 ? (x - axis_x) / r : 1.0;
    ey = r > 0 ? (y - axis_y) / r : 0.0;
  }
  // Bin of (lateral, z), or -1 outside.
  long index(double c, double z) const {
    const double i = std::floor((c - c0) / dc), k = std::floor((z - z0) / dz);
    if (i < 0 || k < 0 || i >= nc || k >= nz) return -1;
    return static_cast<long>(k) * nc + static_cast<long>(i);
  }
  double centre_c(int i) const { return c0 + (i + 0.5) * dc; }
  // Volume of a bin of column i: toroid (annulus x dz) or cuboid dc x dz x thickness.
  double volume(int i) const {
    if (!axisymmetric) return dc * dz * thickness;
    const double r0 = std::fmax(0.0, c0 + i * dc), r1 = c0 + (i + 1) * dc;
    return M_PI * (r1 * r1 - r0 * r0) * dz;
  }
  double centre_z(int k) const { return z0 + (k + 0.5) * dz; }
};

}  // namespace forceline::ensemble::reducers
