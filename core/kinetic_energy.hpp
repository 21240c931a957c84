#pragma once
// Kinetic energies of particles: what the static test reads, from a running simulation or
// from a checkpoint's particles.
#include <array>
#include <cstddef>

#include "core/particles.hpp"

namespace forceline::core {

// Solid sphere: I = 2/5 m r^2 (fix nve/sphere).
inline constexpr double kSphereInertia = 0.4;

// Particle i's {translational, rotational} kinetic energy.
std::array<double, 2> particle_kinetic_energy(const Particles& p, std::size_t i);

// Kinetic energy of the mobile (not frozen) particles of p, translational plus rotational
// (translational only if asked: LAMMPS' `compute ke`), and how many they are: what the
// static test reads, from a running simulation or from a checkpoint's particles.
double mobile_kinetic_energy(const Particles& p, bool translational_only = false);
std::size_t mobile_count(const Particles& p);

// The mobile particle holding the most kinetic energy, and its share: where one grain holds
// nearly all of it, the static test waits on that grain, not on the packing (a grain
// spinning about the line of two nearly opposite contacts is undamped with gamma_t = 0 and
// no rolling or twisting resistance; docs/DEPOSITION.md).
// Ranked by the energy a static test reads: translational plus rotational, or translational
// only (`"stop": {"energy": "translational"}`).
struct EnergyHolder {
  std::size_t index = 0;
  double share = 0;             // of the mobile particles' energy of that kind (0: none)
  double rotational_share = 0;  // of its own kinetic energy, translational plus rotational
};
EnergyHolder most_energetic(const Particles& p, bool translational_only = false);

}  // namespace forceline::core
