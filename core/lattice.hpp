#pragma once
// Initial states on a jittered simple-cubic lattice: polydisperse spheres (diameters
// uniform in a range, mass proportional to d^3 at the solid density 6/pi), seeded.
#include <array>
#include <cstdint>
#include <random>

#include "core/particles.hpp"

namespace forceline::core {

struct LatticeSpec {
  std::array<int, 3> n{10, 10, 10};
  double spacing = 1.25;                  // lattice constant, > largest diameter
  std::array<double, 3> origin{0, 0, 0};  // centre of the first site is origin + spacing/2
  double d_min = 0.8, d_max = 1.2;
  double jitter = 0.0;  // uniform displacement of each site, +-jitter
  double speed = 0.0;   // initial velocities uniform in +-speed
  std::uint64_t seed = 1;
  std::int64_t first_id = 1;
};

inline Particles make_lattice(const LatticeSpec& s) {
  std::mt19937_64 rng(s.seed);
  std::uniform_real_distribution<double> diam(s.d_min, s.d_max), jit(-s.jitter, s.jitter),
      vel(-s.speed, s.speed);
  Particles p;
  p.reserve(static_cast<std::size_t>(s.n[0]) * s.n[1] * s.n[2]);
  std::int64_t id = s.first_id;
  for (int k = 0; k < s.n[2]; ++k)
    for (int j = 0; j < s.n[1]; ++j)
      for (int i = 0; i < s.n[0]; ++i) {
        const double d = diam(rng);
        const double px = s.origin[0] + (i + 0.5) * s.spacing + (s.jitter > 0 ? jit(rng) : 0);
        const double py = s.origin[1] + (j + 0.5) * s.spacing + (s.jitter > 0 ? jit(rng) : 0);
        const double pz = s.origin[2] + (k + 0.5) * s.spacing + (s.jitter > 0 ? jit(rng) : 0);
        const std::size_t q = p.add(id++, px, py, pz, 0.5 * d, d * d * d);
        if (s.speed > 0) {
          p.vx[q] = vel(rng);
          p.vy[q] = vel(rng);
          p.vz[q] = vel(rng);
        }
      }
  return p;
}

}  // namespace forceline::core
