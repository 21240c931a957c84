#pragma once
// Scalar measures of a deposited packing: free surface and angle of repose (SPEC section 4),
// solid fraction in a sampling volume, and the mean coordination number with and without
// rattlers. They read particles and the contact network only.
#include <vector>

#include "core/particles.hpp"
#include "core/simulation.hpp"

namespace forceline::ensemble {

struct SurfacePoint {
  double coord;   // bin centre: x (2-D, silos) or r (axisymmetric piles)
  double height;  // highest sphere top in the bin, smoothed
};

// The free surface: the highest mobile sphere top in bins of `bin` d_p along r = distance
// from the axis (axisymmetric) or along x (planar/Cartesian; |x| when `fold`), smoothed by
// a three-bin running mean. Bins without grains are left out.
std::vector<SurfacePoint> free_surface(const core::Particles& p, bool axisymmetric, double axis_x,
                                       double axis_y, double extent, double bin = 1.0,
                                       bool fold = true);

// Angle of repose in degrees: slope of a straight least-squares fit of the surface between
// 0.25 R and 0.8 R.
double angle_of_repose(const std::vector<SurfacePoint>& s, double R);

struct Coordination {
  double mean = 0;              // contacts per mobile particle (grain-grain, frozen, walls)
  double mean_no_rattlers = 0;  // the same with rattlers (fewer than 2 contacts) removed
  double rattler_fraction = 0;
  std::size_t contacts = 0;     // contacts involving at least one mobile particle
};

// Needs contacts recorded at the state (Simulation::evaluate_contacts()).
Coordination coordination(const core::Simulation& sim);

// Solid fraction (2-D: area fraction of the disks in the plane y = 0) of the mobile grains
// whose centres are in a vertical cylinder r < radius about the axis (3-D) or a strip
// |x - axis_x| < radius (2-D), between heights z0 and z1.
double solid_fraction(const core::Particles& p, bool planar, double axis_x, double axis_y,
                      double radius, double z0, double z1);

}  // namespace forceline::ensemble
