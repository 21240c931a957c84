#pragma once
// Deposition (SPEC section 4, paper Appendix A): a region is filled with randomly placed,
// non-overlapping particles to a target solid fraction, released at rest under gravity, and
// refilled each time it has drained (no particle left in it) until the requested number has
// been inserted. Placement is seeded and reproducible; its RNG state is checkpointable.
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

}  // namespace forceline::core
