#pragma once
// Scalar measures of a deposited packing: free surface and angle of repose (SPEC section 4),
// solid fraction in a sampling volume, and the mean coordination number with and without
// rattlers. They read particles and the contact network only. PackingReport gathers them
// as `forceline deposit` and `forceline measure` print them, for a run in memory or a state
// read from a dump (forceline's or LAMMPS').
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "core/simulation.hpp"
#include "ensemble/experiment.hpp"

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
  std::size_t contacts = 0;  // contacts involving at least one mobile particle
};

// Needs contacts recorded at the state (Simulation::evaluate_contacts()).
Coordination coordination(const core::Simulation& sim);

// Solid fraction (2-D: area fraction of the disks in the plane y = 0) of the mobile grains
// whose centres are in a vertical cylinder r < radius about the axis (3-D), or a strip
// |x - axis_x| < radius (2-D; and 3-D with slab_length > 0: a slab over the whole of a
// periodic y of that length, the section of a rectangular silo), between heights z0 and z1.
double solid_fraction(const core::Particles& p, bool planar, double axis_x, double axis_y,
                      double radius, double z0, double z1, double slab_length = 0);

// The measures of a packing as one experiment defines them: the solid fraction in a probe
// (centres within 0.3 R of the axis, a slab |x - axis_x| < 0.3 R over the period where y is
// periodic (the 3-D silo of rectangular section), from 2 d_p above the base's reference plane to 2
// d_p below the lowest point of the free surface inside 0.3 R; 1 d_p margins where that point is
// less than 7 d_p above the base; NaN where the band is under 1.5 d_p), the coordination
// and, for piles, the angle of repose with R the deletion radius (else the packing's extent).
struct PackingReport {
  std::size_t mobile = 0, frozen = 0;
  double solid_fraction = 0;  // NaN: not measured (see above)
  double probe_radius = 0, probe_z0 = 0, probe_z1 = 0;
  double probe_slab = 0;  // > 0: the probe is a slab over a periodic y of this length
  Coordination coordination;
  bool has_angle = false;  // piles only
  double angle_of_repose = 0, R = 0;
  std::vector<SurfacePoint> surface;
};

// Records the contact network of `sim` at its current state (evaluate_contacts(): no history
// update) and measures it.
PackingReport measure_packing(const Experiment& e, core::Simulation& sim);

// The report's lines (fraction, coordination, angle of repose), as both verbs print them.
std::string format_packing(const Experiment& e, const PackingReport& r);

}  // namespace forceline::ensemble
