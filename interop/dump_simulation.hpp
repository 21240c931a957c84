#pragma once
// A packing given as a LAMMPS dump, set up as a simulation to be measured (`forceline
// measure DUMP`).
#include <cstdint>
#include <string>
#include <vector>

#include "core/simulation.hpp"
#include "ensemble/experiment.hpp"

namespace forceline::interop {

// A simulation with the experiment's model (box, walls, contact law) around the particles of
// the last frame of a LAMMPS dump; atoms of `frozen_types` are the frozen bodies. The frame's
// timestep goes to *timestep when given. No shear history: the tangential forces of the
// first evaluation are zero, the contact network (overlaps) is exact.
core::Simulation simulation_from_dump(const ensemble::Experiment& e, const std::string& dump,
                                      const std::vector<int>& frozen_types,
                                      std::int64_t* timestep = nullptr);

}  // namespace forceline::interop
