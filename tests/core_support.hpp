#pragma once
// Small builders shared by the core tests.
#include <doctest/doctest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <type_traits>

#include "core/simulation.hpp"

namespace forceline::test {

// Mass of a sphere of radius r at the solid density 6/pi (m_p = 1 for d_p = 1).
inline double sphere_mass(double r) {
  return 8.0 * r * r * r;
}

// Silbert 2001 parameters with the given law; gravity off unless asked.
inline core::SimulationConfig silbert_config(core::ContactLaw law = core::ContactLaw::hooke) {
  core::SimulationConfig c;  // its defaults are Silbert 2001, dt 1e-4, skin 0.1
  c.contact.law = law;
  c.gravity = {0, 0, 0};
  c.box.lo = {-50, -50, -50};
  c.box.hi = {50, 50, 50};
  return c;
}

// Index of the particle with a given id (the simulation reorders particles by cell).
inline std::size_t index_of(const core::Particles& p, std::int64_t id) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.id[i] == id) return i;
  return p.size();
}

// A loose random packing of n polydisperse spheres (d in [0.8, 1.2]) on a jittered cubic
// lattice of spacing `a` inside [lo, lo + extent) on each axis; velocities uniform in
// [-v, v].
inline core::Particles lattice_cluster(int nx, int ny, int nz, double a, double v,
                                       std::uint64_t seed, std::array<double, 3> lo = {0, 0, 0}) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> diam(0.8, 1.2), jit(-0.05, 0.05), vel(-v, v);
  core::Particles p;
  std::int64_t id = 1;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double r = 0.5 * diam(rng);
        const std::size_t q =
            p.add(id++, lo[0] + (i + 0.5) * a + jit(rng), lo[1] + (j + 0.5) * a + jit(rng),
                  lo[2] + (k + 0.5) * a + jit(rng), r, sphere_mass(r));
        p.vx[q] = vel(rng);
        p.vy[q] = vel(rng);
        p.vz[q] = vel(rng);
      }
  return p;
}

// Every particle array of a and b has the same bytes (a MESSAGE names each that differs).
inline bool bitwise_equal(const core::Particles& a, const core::Particles& b) {
  bool same = a.size() == b.size();
  if (!same) return false;
  const_cast<core::Particles&>(a).for_each_field([&](const char* name, auto& va, bool) {
    b.for_each_field([&](const char* nb, const auto& vb, bool) {
      if (std::strcmp(name, nb) != 0) return;
      if constexpr (std::is_same_v<std::decay_t<decltype(va)>, std::decay_t<decltype(vb)>>) {
        if (std::memcmp(va.data(), vb.data(), va.size() * sizeof(va[0])) != 0) {
          MESSAGE("field " << std::string(name) << " differs");
          same = false;
        }
      }
    });
  });
  return same;
}

}  // namespace forceline::test
