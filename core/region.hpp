#pragma once
// Regions of space for deposition and deletion: cuboid (also the thin cuboid of the 2-D
// mode), cylinder and annulus along z (SPEC section 4).
#include <algorithm>
#include <array>
#include <cmath>
#include <random>

namespace forceline::core {

enum class RegionShape { cuboid, cylinder, annulus };

struct Region {
  RegionShape shape = RegionShape::cuboid;
  std::array<double, 3> lo{0, 0, 0}, hi{1, 1, 1};  // cuboid bounds; z range of all shapes
  double cx = 0, cy = 0;                           // axis of cylinder / annulus
  double r_in = 0, r_out = 1;                      // annulus radii (cylinder: r_out)

  double zlo() const { return lo[2]; }
  double zhi() const { return hi[2]; }

  // Is the point inside (for a sphere of radius r: the whole sphere inside)? In the 2-D
  // mode (planar) the thin cuboid's y extent bounds the centre only.
  bool contains(double x, double y, double z, double r = 0.0, bool planar = false) const {
    if (z - r < lo[2] || z + r > hi[2]) return false;
    const double ry = planar ? 0.0 : r;
    if (shape == RegionShape::cuboid)
      return x - r >= lo[0] && x + r <= hi[0] && y - ry >= lo[1] && y + ry <= hi[1];
    const double rho = std::hypot(x - cx, y - cy);
    return rho + r <= r_out && rho - r >= (shape == RegionShape::annulus ? r_in : -r);
  }
  bool contains_centre(double x, double y, double z) const { return contains(x, y, z, 0.0); }

  double volume() const {
    const double h = hi[2] - lo[2];
    if (shape == RegionShape::cuboid) return (hi[0] - lo[0]) * (hi[1] - lo[1]) * h;
    const double ri = shape == RegionShape::annulus ? r_in : 0.0;
    return M_PI * (r_out * r_out - ri * ri) * h;
  }

  // A uniform random centre such that a sphere of radius r lies inside (planar: y = 0).
  template <class Rng>
  std::array<double, 3> sample(Rng& rng, double r, bool planar) const {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double z = lo[2] + r + u(rng) * (hi[2] - lo[2] - 2 * r);
    if (shape == RegionShape::cuboid) {
      const double x = lo[0] + r + u(rng) * (hi[0] - lo[0] - 2 * r);
      const double y = planar ? 0.0 : lo[1] + r + u(rng) * (hi[1] - lo[1] - 2 * r);
      return {x, y, z};
    }
    // uniform in area between the shrunk radii
    const double a = shape == RegionShape::annulus ? r_in + r : 0.0;
    const double b = r_out - r;
    const double rho = std::sqrt(a * a + u(rng) * (b * b - a * a));
    const double phi = 2 * M_PI * u(rng);
    return {cx + rho * std::cos(phi), cy + rho * std::sin(phi), z};
  }
};

}  // namespace forceline::core
