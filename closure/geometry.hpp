#pragma once
// The region the closure integrates over: at depth z (below the free surface or a pile's
// apex plane, 0 <= z <= depth) the material occupies left(z) < x < right(z), x the Cartesian
// lateral coordinate or the radius. Both bounds are piecewise linear in z, so a growing pile
// (R_z = z / tan(phi)), a peripheral silo's inner surface r_s(z), a measured surface table
// and a fixed silo are one representation, and cross-section areas integrate exactly.
#include <string>
#include <vector>

#include "closure/piecewise_linear.hpp"

namespace forceline::closure {

enum class Coordinates { cartesian, axisymmetric };

// What a lateral end of the region transmits.
// zero_flux: no load crosses it relative to its own motion: the symmetry axis (sigma_xz = 0),
//   a free vertical face, and a moving free surface, where it is the traction-free,
//   weight-conserving condition sigma_xz = sigma_zz dX/dz (SPEC section 6).
// wall: a fixed silo wall with eq. 2.6, -D dsigma_zz/dx / (u_x sigma_zz) = alpha.
// periodic: the two ends are one face (Cartesian, fixed ends only).
enum class BoundaryKind { zero_flux, wall, periodic };

struct Boundary {
  BoundaryKind kind = BoundaryKind::zero_flux;
  double alpha = 0.0;  // eq. 2.6, walls only: -1 frictionless, 0 bumpy frictional
};

// Which factory built a Geometry (below), for outputs and its JSON.
enum class GeometryKind {
  channel,
  silo,
  periodic,
  cone_pile,
  surface_pile,
  inward_sloping_silo,
  surface_inward_silo
};
const char* to_string(GeometryKind k);  // "channel", "silo", ... as the factories are named

struct Geometry {
  GeometryKind kind = GeometryKind::channel;  // what built it
  Coordinates coordinates = Coordinates::cartesian;
  double depth = 1.0;   // H: depth of the base below the free surface (or apex plane)
  double radius = 1.0;  // the R that fields may read (pile radius, silo radius or half-width)
  PiecewiseLinear left = PiecewiseLinear::constant(0.0);
  PiecewiseLinear right = PiecewiseLinear::constant(1.0);
  Boundary left_boundary, right_boundary;
  // What a pile or an inward silo was built from, to write it back as JSON (closure/config.hpp):
  // its angle, or its measured surface; neither is recovered bit for bit from the bounds.
  double angle_deg = 0;
  std::vector<double> surface_x, surface_h;

  // A fixed rectangular region [x_min, x_max] x [0, H] with the given ends.
  static Geometry channel(Coordinates c, double x_min, double x_max, double H, Boundary left,
                          Boundary right);
  // A silo of half-width (or radius) R and depth H with walls of eq. 2.6 parameter alpha;
  // symmetric: the half 0 < x < R with the axis at x = 0 (always so when axisymmetric),
  // otherwise the full width -R < x < R with two walls (Cartesian only).
  static Geometry silo(Coordinates c, double R, double H, double alpha, bool symmetric = true);
  // Periodic in x on [x_min, x_max], depth H (Cartesian).
  static Geometry periodic(double x_min, double x_max, double H);
  // A conical (or, Cartesian, wedge) pile of radius R and angle of repose phi: R_z = z/tan(phi),
  // H = R tan(phi). The symmetric half 0 < x < R_z.
  static Geometry cone_pile(Coordinates c, double R, double angle_deg);
  // A pile whose free surface is measured: heights h above the base at lateral positions x,
  // x[0] = 0 on the axis, h strictly decreasing; the base disk ends at x.back(). Depth is
  // measured from the top, H = h[0]; below depth h[0] - h.back() the edge is a fixed free face.
  static Geometry surface_pile(Coordinates c, const std::vector<double>& x,
                               const std::vector<double>& h);
  // A cylindrical silo of radius R and wall height H whose free surface slopes inwards at
  // angle_deg (peripheral filling): material in r_s(z) < r < R, r_s = R - z / tan(angle)
  // until it reaches the axis. Wall with eq. 2.6 parameter alpha.
  static Geometry inward_sloping_silo(double R, double H, double angle_deg, double alpha);
  // The same with a measured surface: heights above the base h strictly increasing with r,
  // the wall at x.back(), H = h.back(); the lowest point must be on the axis (x[0] = 0).
  static Geometry surface_inward_silo(const std::vector<double>& x, const std::vector<double>& h,
                                      double alpha);

  // Throws std::invalid_argument if inconsistent (walls that move, a periodic axisymmetric
  // region, an empty region below the top, ...).
  void validate() const;
  // The depths where a bound changes slope, sorted, with 0 and depth included.
  std::vector<double> breakpoints() const;
  // Measure of a lateral interval: x1 - x0 (Cartesian, per unit length in y) or
  // (x1^2 - x0^2)/2 (axisymmetric, per radian).
  double measure(double x0, double x1) const;
  double area(double z) const { return measure(left(z), right(z)); }
  // Integral of area(z) over [z0, z1], exact (Simpson on each linear piece of the bounds).
  double volume(double z0, double z1) const;
  // 2 pi for axisymmetric (per radian -> whole), 1 for Cartesian (per unit thickness).
  double azimuthal_factor() const;
};

}  // namespace forceline::closure
