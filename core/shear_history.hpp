#pragma once
// The shear history of a static state rebuilt from its tangential forces, so that a packing
// made elsewhere (a LAMMPS import, a state file) continues under forceline's DEM with its
// friction instead of every contact starting at s = 0 (which lets the grains slip until the
// springs have reloaded). s = -F_t / (h k_t) per contact (shear_from_tangential_force).
#include <cstddef>
#include <vector>

#include "core/simulation.hpp"

namespace forceline::core {

struct ShearRestore {
  std::size_t pairs = 0, walls = 0;  // contacts whose history was set
  std::size_t missing = 0;           // contacts not in the neighbour list (see below)
};

// Call after sim.setup(). `contacts` index `particles` (matched to the simulation's particles
// by id; j < 0: wall `wall` of the simulation); their tangential forces set the history of the
// same pairs in the neighbour list (oriented as the list holds them) and of the walls, and the
// forces are evaluated again with it (no history update), so the particle forces and the
// recorded contacts are those of the restored friction. A contact whose pair is not listed
// (the positions differ from the state's, or a frozen-frozen pair) is counted as missing.
ShearRestore restore_shear_history(Simulation& sim, const Particles& particles,
                                   const std::vector<Contact>& contacts);

}  // namespace forceline::core
