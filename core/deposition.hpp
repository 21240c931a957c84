#pragma once
// Deposition (SPEC section 4, paper Appendix A): a region is filled with randomly placed,
// non-overlapping particles to a target solid fraction, released at rest under gravity, and
// refilled each time it has drained (no particle left in it) until the requested number has
// been inserted. Placement is seeded and reproducible; its RNG state is checkpointable.
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "core/region.hpp"
#include "core/simulation.hpp"

namespace forceline::core {

struct DepositionSpec {
  Region region;
  double solid_fraction = 0.01;  // placed sphere volume / region volume (2-D: area fraction)
  double d_min = 0.8, d_max = 1.2;
  std::int64_t count = 1000;  // total particles to insert
  bool planar = false;        // 2-D: monolayer at y = 0, flagged kPlanar
  std::int32_t type = 1;
  int attempts_per_particle = 200;
};

class Depositor {
 public:
  Depositor(DepositionSpec spec, std::uint64_t seed) : spec_(std::move(spec)), rng_(seed) {}

  // Fills the region if it has drained; returns the number inserted now.
  std::size_t step(Simulation& sim);
  // Marks the release time of particles that have left the region since the last call.
  void update_release(Simulation& sim) const;

  bool done() const { return inserted_ >= spec_.count; }
  std::int64_t inserted() const { return inserted_; }
  std::int64_t fills() const { return fills_; }
  double last_insert_time() const { return last_time_; }
  const DepositionSpec& spec() const { return spec_; }

  // Solid fraction reached by the last fill (placed volume / region volume).
  double last_fill_fraction() const { return last_fraction_; }

  // Checkpoint state: counters and the RNG as text.
  std::string rng_state() const;
  void restore(std::int64_t inserted, std::int64_t fills, std::int64_t next_id, double last_time,
               const std::string& rng_state);
  std::int64_t next_id() const { return next_id_; }
  void set_next_id(std::int64_t id) { next_id_ = id; }

  // Whether any mobile particle's centre is inside the region.
  bool region_occupied(const Simulation& sim) const;

 private:
  std::size_t fill(Simulation& sim);

  DepositionSpec spec_;
  std::mt19937_64 rng_;
  std::int64_t inserted_ = 0, fills_ = 0, next_id_ = 1;
  double last_time_ = 0, last_fraction_ = 0;
  std::vector<std::int64_t> hash_head_;
  std::vector<std::int64_t> hash_next_;
};

// Bumpy walls: frozen spheres of diameter d in a close-packed triangular monolayer.
// A base in the plane z = top - d/2 (the reference plane is the spheres' tops, z = top),
// over the rectangle [x0, x1] x [y0, y1] (or a disk of radius `disk_radius` about the origin
// when > 0). In 2-D (planar) a close-packed row along x at y = 0.
// `wrap_y`: [y0, y1] is a whole period of a periodic y. The rows along y are then spaced to
// tile it (an even number of them, for the alternate rows' shift to match across the wrap)
// instead of stopping where the close-packed spacing runs out, which left a seam wider than
// a row, through which small grains fell (6 of 9310 in the 3-D bumpy silo, session 12).
void add_bumpy_base(Particles& p, double top, double x0, double x1, double y0, double y1,
                    double disk_radius, bool planar, std::int64_t& next_id, double d = 1.0,
                    std::int32_t type = 2, bool wrap_y = false);
// A bumpy side wall normal to x whose inner surface is the plane x = inner (spheres on the
// far side: centres at inner + side * d/2, side = +1 for a wall at the right), triangular in
// (y, z) over [y0, y1] x [z0, z1]; planar: a column along z at y = 0. `wrap_y` as for the
// base: the spheres along y spaced to tile the period.
void add_bumpy_side_wall(Particles& p, double inner, int side, double y0, double y1, double z0,
                         double z1, bool planar, std::int64_t& next_id, double d = 1.0,
                         std::int32_t type = 2, bool wrap_y = false);

// Deletion (SPEC section 3): mobile particles outside a vertical cylinder (r > radius about
// (cx, cy): grains falling off a raised disk) or below a height are removed.
struct DeletionRule {
  bool radial = false;
  double cx = 0, cy = 0, radius = 0;
  double z_below = -1e300;
  bool removes(double x, double y, double z) const {
    return (radial && std::hypot(x - cx, y - cy) > radius) || z < z_below;
  }
};
// Applies the rule; returns how many particles were removed.
std::size_t apply_deletion(Simulation& sim, const DeletionRule& rule);
// Removes the mobile particles below the box's lower z face when z is not periodic and
// gravity points down (-z): nothing brings them back (they fell past the base, e.g. through
// a gap between a bumpy disk and a silo wall), and a grain falling for ever would hold the
// static test open to max_time. Returns how many were removed.
std::size_t remove_fallen_below_box(Simulation& sim);

// The static state (SPEC section 2): kinetic energy per mobile particle below a threshold
// over a whole window after the last insertion.
class StaticStateDetector {
 public:
  StaticStateDetector(double threshold = 1e-10, double window = 1.0)
      : threshold_(threshold), window_(window) {}
  // Call with the time, the kinetic energy per mobile particle, and whether insertion is
  // finished; returns true once the criterion holds.
  bool update(double time, double ke_per_particle, bool insertion_done) {
    if (!insertion_done || !(ke_per_particle < threshold_)) {
      below_since_ = -1;
      return false;
    }
    if (below_since_ < 0) below_since_ = time;
    return time - below_since_ >= window_;
  }
  double below_since() const { return below_since_; }
  void set_below_since(double t) { below_since_ = t; }
  double threshold() const { return threshold_; }
  double window() const { return window_; }

 private:
  double threshold_, window_;
  double below_since_ = -1;
};

}  // namespace forceline::core
