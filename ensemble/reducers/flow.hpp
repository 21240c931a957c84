#pragma once
// The flow during deposition (paper section 2.1 and Appendix B, figs. 7 and 8) from the
// snapshots of every realisation (snapshot_SSSS.h5), one snapshot in memory at a time: per
// snapshot index, binned ensemble means of the velocity (mass weighted; toroidal bins:
// (v_r, v_z)), the speed, the magnitude of the displacement s up to the next snapshot (grains
// paired by id, binned where they are at this one), the solid fraction and the release
// time, and the force lines of the snapshot's contact network (the static reducer; a
// snapshot is not static, so no weight balance is expected). Per-realisation sums are merged
// in realisation order, so any sharding of an ensemble gives bitwise the same fields.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "ensemble/experiment.hpp"
#include "ensemble/reducers/bins.hpp"
#include "ensemble/reducers/fields.hpp"
#include "ensemble/reducers/network.hpp"
#include "io/hdf5_file.hpp"

namespace forceline::ensemble::reducers {

// Per-bin sums of one snapshot index (over the realisations added so far).
struct FlowFields {
  BinGrid grid;
  std::vector<double> mass, mom_c, mom_z;              // velocity = momentum / mass
  std::vector<double> mass_sq, mom_sq;                 // sum m^2, sum m (v_c^2 + v_z^2) over grains
  std::vector<double> real_c, real_z, real_sq, reals;  // realisations' bin means, |.|^2, count
  std::vector<double> particles, speed, solid;         // speed sum, grain volume sum
  std::vector<double> displacement, displaced;         // |x(next) - x(this)| sums and grains paired
  std::vector<double> release, released;       // release times of grains that left the region
  std::vector<double> line_c, line_z, line_n;  // force lines, as Fields
  int states = 0;                              // realisations with this snapshot
  double time = 0;                             // sum of the snapshots' times
  int paired = 0;                              // of them, with a next snapshot
  double interval = 0;                         // sum of t(next) - t(this) over those

  // Every per-bin sum, listed once (allocation and merging iterate it).
  template <class Self>
  static auto sums(Self& s) {
    return std::array{&s.mass,     &s.mom_c,  &s.mom_z,        &s.mass_sq,   &s.mom_sq,
                      &s.real_c,   &s.real_z, &s.real_sq,      &s.reals,     &s.particles,
                      &s.speed,    &s.solid,  &s.displacement, &s.displaced, &s.release,
                      &s.released, &s.line_c, &s.line_z,       &s.line_n};
  }

  explicit FlowFields(const BinGrid& g);
  // One realisation's snapshot (particles with velocities and release times, contacts).
  void add(const ContactNetwork& n, ForceChoice line_force, double t);
  void merge(const FlowFields& o);

  // Ensemble means per bin (NaN where empty).
  std::vector<double> velocity_c() const { return Fields::mean(mom_c, mass); }
  std::vector<double> velocity_z() const { return Fields::mean(mom_z, mass); }
  std::vector<double> solid_fraction() const;  // grain volume / (states x bin volume)
  // Standard error of the mean velocity vector (c, z): from the spread of the realisations'
  // own bin means where at least 2 realisations have grains there (they are independent;
  // grains of one bin move together), else from the grains' spread taken as independent
  // (sqrt(weighted variance x sum m^2) / sum m); NaN with fewer than 2 grains.
  std::vector<double> velocity_stderr() const;
};

// Positions of one snapshot's mobile grains by id, for the displacement to the next one.
struct GrainPositions {
  std::vector<std::int64_t> id;  // sorted
  std::vector<double> x, y, z;
  double time = 0;
};
GrainPositions grain_positions(const ContactNetwork& n, double t);

// Adds |x_after - x_before| of every grain present in both (minimum image on periodic axes)
// to f's displacement sums, binned at the grain's position before.
void add_displacement(FlowFields& f, const GrainPositions& before, const ContactNetwork& after,
                      double t_after, const core::Box& box);

// The flow of an ensemble: FlowFields per snapshot index (index S = the S-th requested time).
struct Flow {
  BinGrid grid;
  std::vector<FlowFields> snapshots;
  double every = 0;           // the experiment's "snapshots": {"every": dt} ...
  std::vector<double> times;  // ... or {"times": [...]}
  ForceChoice line_force = ForceChoice::normal;

  Flow(const BinGrid& g, const Experiment& e, ForceChoice line_force);
  // The snapshots of one realisation folder (snapshot_*.h5, in index order, one at a time).
  // Returns how many were read.
  std::size_t add_realisation(const std::string& dir);
  void merge(const Flow& o);
  bool empty() const;
  double requested_time(std::size_t index) const;  // NaN when the experiment has no such time
};

// snapshot_*.h5 files of a realisation folder with their indices, sorted by index.
std::vector<std::pair<std::int64_t, std::string>> snapshot_files(const std::string& dir);

// Streamlines of a velocity field (NaN: no data), as matplotlib's streamplot draws them:
// seeded at every bin centre no line has passed through yet (top row first), traced
// forwards and backwards by trace_line, each ending where it enters a bin another line took,
// so that lines are about a bin apart.
std::vector<Line> streamlines(const BinGrid& g, const std::vector<double>& vc,
                              const std::vector<double>& vz, int max_steps);

// Streamlines of the mean velocity and force lines (seeded at the top of each column) of
// one snapshot index, in its dense part (solid fraction >= `dense`); streamlines only where
// the mean velocity is resolved, abs(v) > 2 standard errors (in a packing at rest the mean
// of the grains' jitter has no direction worth drawing).
struct FlowLines {
  std::vector<Line> streamlines, force_lines;
};
FlowLines flow_lines(const FlowFields& f, double dense);

// Lines as n x 2 tables (c, height above z0), datasets "0", "1", ... of group `name`.
void write_lines(io::h5::Group& parent, const std::string& name, const std::vector<Line>& lines,
                 double z0);

// Writes group `flow` under `root` (schema in docs/FORMATS.md, "Analysis"); heights above
// the base (grid z0). `deposition_end` is T of paper fig. 7 (mean last release time of the
// static states) for the scaled deposition time.
void write_flow(io::h5::Group& root, const Flow& flow, double dense, double deposition_end);

}  // namespace forceline::ensemble::reducers
