#pragma once
// The DEM model from JSON: contact law, time step, skin, gravity, box and walls (every key
// documented in docs/CONFIG.md). One config struct, one factory.
#include <string>

#include "core/simulation.hpp"
#include "io/json_reader.hpp"

namespace forceline::ensemble {

// Reads keys contact, dt, skin, gravity, box, walls, threads, max_overlap of `r`.
core::SimulationConfig read_simulation_config(io::JsonReader& r);

// Rejects a time step that resolves the contact of the lightest pair (m_eff = m_min / 2)
// with fewer than `min_steps` steps (20 by default: the restitution error is then ~1%).
void validate_time_step(const core::SimulationConfig& c, double min_mass, const std::string& file,
                        double min_steps = 20);

}  // namespace forceline::ensemble
