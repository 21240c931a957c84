#include "interop/dump_simulation.hpp"

#include <stdexcept>

#include "interop/lammps_dump.hpp"

namespace forceline::interop {

core::Simulation simulation_from_dump(const ensemble::Experiment& e, const std::string& dump,
                                      const std::vector<int>& frozen_types,
                                      std::int64_t* timestep) {
  const auto frames = read_dump(dump);
  if (frames.empty()) throw std::runtime_error(dump + ": no frame in the dump");
  const auto& f = frames.back();
  if (timestep) *timestep = f.timestep;
  return core::Simulation(e.model, particles_from_frame(f, dump, frozen_types));
}

}  // namespace forceline::interop
