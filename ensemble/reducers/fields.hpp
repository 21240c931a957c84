#pragma once
// Binned fields of one static state, merged over an ensemble by exact sums (paper section
// 2.1, SPEC section 5): force lines (the unit vector of the force each particle exerts on its
// contacts below, normal part by default), random-walk lines (sum_j n_ij F_ij / sum_j F_ij,
// n_ij from i to j), coarse-grained stress (compression positive, symmetric part of
// (1/V) sum f (x) l over contacts whose contact point is in the bin), fabric (contact-normal
// tensor), coordination and the mean release time (when the grains left the deposition
// region: the deposition-time colouring of paper figs. 7d-f, 8d-f). Toroidal bins rotate every
// vector into the local (e_r, e_z) frame before averaging. Lateral component "c" is x - axis_x
// (Cartesian) or r.
#include <array>
#include <vector>

#include "ensemble/reducers/bins.hpp"
#include "ensemble/reducers/network.hpp"
#include "ensemble/reducers/random_walks.hpp"

namespace forceline::ensemble::reducers {

struct Fields {
  BinGrid grid;
  // per bin sums
  std::vector<double> line_c, line_z, line_n;  // force-line unit vectors and their count
  std::vector<double> rw_c, rw_z, rw_n;        // random-walk-line unit vectors
  std::vector<double> s_cc, s_cz, s_zz;        // stress sums (divided by the bin volume)
  std::vector<double> fab_cc, fab_cz, fab_zz, contacts;
  std::vector<double> particles, particle_contacts;  // for the coordination per bin
  std::vector<double> release, released;  // release-time sums over grains that left the region
  double deposition_end = 0;  // sum over states of the last release time (T of paper fig. 7)
  int states = 0;

  // Every per-bin sum, listed once (allocation and merging iterate it).
  template <class Self>
  static auto sums(Self& s) {
    return std::array{&s.line_c,  &s.line_z,  &s.line_n,   &s.rw_c,      &s.rw_z,
                      &s.rw_n,    &s.s_cc,    &s.s_cz,     &s.s_zz,      &s.fab_cc,
                      &s.fab_cz,  &s.fab_zz,  &s.contacts, &s.particles, &s.particle_contacts,
                      &s.release, &s.released};
  }

  explicit Fields(const BinGrid& g);
  void add(const ContactNetwork& n, const SweepResult& sweep, const WalkGraph& g,
           const NetworkOptions& opt);
  void merge(const Fields& o);

  // Mean direction per bin (sum / count; NaN where empty) for a field's sums.
  static std::vector<double> mean(const std::vector<double>& sum, const std::vector<double>& count);
};

// a[q] += b[q]: merging per-bin sums (in the order of the calls, so merges are reproducible).
inline void add_sums(std::vector<double>& a, const std::vector<double>& b) {
  for (std::size_t q = 0; q < a.size(); ++q) a[q] += b[q];
}

// Adds the force-line unit vector f_a / |f_a| of every mobile grain (force_below, in its
// bin's (c, z) frame) to per-bin sums c, z and their count: the static fields and the
// deposition snapshots share it.
void add_force_lines(const ContactNetwork& n, const Incidence& inc, const BinGrid& grid,
                     ForceChoice which, std::vector<double>& c, std::vector<double>& z,
                     std::vector<double>& count);

using Line = std::vector<std::pair<double, double>>;  // (c, z) points

// Traces a line tangent to the field (c, z components, bilinear interpolation between bin
// centres) from a seed, by RK4 with step h (d_p) along the unit direction, oriented
// downwards (force lines) or along the field (`downwards` false: streamlines of a velocity);
// stops where the field is undefined, leaves the grid, or after max_steps.
Line trace_line(const BinGrid& g, const std::vector<double>& vc, const std::vector<double>& vz,
                double c0, double z0, double h = 0.25, int max_steps = 20000,
                bool downwards = true);

// One line per column, seeded at the centre of the top bin of the column's highest run of
// bins with count > 0 (the top of the packing there), traced by trace_line.
std::vector<Line> trace_from_top(const BinGrid& g, const std::vector<double>& count,
                                 const std::vector<double>& vc, const std::vector<double>& vz,
                                 int max_steps = 20000, bool downwards = true);

// Boundary tractions from the DEM (forces on frozen particles and walls) and from the random
// walks (the weight arriving there), in lateral strips of the base (x or r) and height strips
// of side walls. Stresses in m_p g / d_p^2: base sigma_zz (compression positive), base
// sigma_cz (>0 where the base pushes the grains inwards, towards the axis / centre plane),
// wall sigma_xz (>0 where the wall carries weight: it pushes the grains up).
struct Tractions {
  double base_top = 0;   // frozen particles with centre below this are the base
  BinGrid base_grid;     // lateral strips (nz = 1)
  double wall_dz = 2.0;  // height strips of the side walls
  int wall_nz = 1;
  double perimeter = 2.0;  // side-wall length across: 2 walls x (period or 1 in 2-D), or 2 pi R
  std::vector<double> base_zz, base_cz, base_rw;  // force sums per strip
  std::vector<double> wall_xz, wall_rw;           // per height strip, both walls together
  int states = 0;

  void resize();
  void add(const ContactNetwork& n, const SweepResult& sweep);
  void merge(const Tractions& o);
  double period = 1.0;  // length along y of a 3-D rectangular silo (1 in 2-D)
  // Areas: strip area of the base (annulus, or strip x period), wall strip area.
  double base_area(int i, bool planar) const;
  double wall_area() const { return wall_dz * perimeter; }
};

// DEM weight balance with the residual accelerations (SPEC section 2): the load the
// boundaries carry minus sum_i m_i a_z,i equals the weight to round-off.
struct WeightBalance {
  double weight = 0, boundary = 0, residual = 0;  // residual = sum_i m_i a_z,i
  double error() const { return (boundary - residual - weight) / weight; }
  double residual_fraction() const { return std::fabs(residual) / weight; }
};
WeightBalance weight_balance(const ContactNetwork& n);

}  // namespace forceline::ensemble::reducers
