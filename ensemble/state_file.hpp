#pragma once
// A realisation on disk (schema in docs/FORMATS.md): static states and deposition snapshots
// (particles, the full contact network, wall loads, provenance) with an XDMF sidecar for
// ParaView; checkpoints are in ensemble/checkpoint_file.hpp. Files are
// written atomically (temporary file in the same folder, close, fsync, rename) and read with
// validation: format and schema version, required datasets with consistent sizes, Fletcher32
// checksums; a truncated, corrupt or foreign file throws io::h5::Error naming the file and what
// is wrong.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/simulation.hpp"
#include "ensemble/experiment.hpp"
#include "io/hdf5_file.hpp"

namespace forceline::ensemble {

// Version of the state and checkpoint layout; a reader rejects files from a newer one.
inline constexpr std::int64_t kSchemaVersion = 1;

// Stored with every file: which experiment, realisation and code produced it.
struct Provenance {
  nlohmann::json experiment;  // the experiment JSON as read
  std::uint64_t seed = 0;     // realisation_seed(experiment seed, realisation)
  std::int64_t realisation = 0;
  int threads = 1;           // OpenMP threads inside the realisation (bitwise results depend on it)
  std::string code_version;  // "0.1.0 (abc1234)"; the writer fills it when empty
};

// forceline's version and git revision, as compiled in.
std::string code_version();

// Measures of a finished realisation, stored as attributes of its state.
struct RunRecord {
  std::int64_t inserted = 0, removed = 0, retained = 0, steps = 0;
  double wall_seconds = 0;      // summed over every process that worked on it
  double packing_fraction = 0;  // solid (2-D: area) fraction in a probe volume, see FORMATS.md
  double angle_of_repose = 0;   // degrees, piles only (NaN otherwise)
  double coordination = 0, coordination_no_rattlers = 0, rattler_fraction = 0;
  std::int64_t contacts = 0;
  std::string phase_timers;  // time per phase of a step (the last process's share), as a table
  // the energy the static test read ("total" or "translational"; "" in snapshots and in
  // states written before it was recorded) and the time from which it did (RunProgress)
  std::string static_energy;
  double static_energy_since = 0;
};

// Particles and contact network at one instant: a final static state ("state") or a
// snapshot during deposition ("snapshot").
struct ParticleState {
  std::string kind = "state";
  Provenance provenance;
  core::Particles particles;
  std::vector<core::Contact> contacts;  // i, j: indices into particles; j = -1 for a wall
  std::vector<core::Wall> walls;
  std::vector<std::array<double, 3>> wall_forces;  // force of wall w on the grains
  core::Box box;
  bool planar = false;
  double time = 0;
  std::int64_t step = 0;
  bool is_static = false;
  std::string message;
  RunRecord record;  // final states only
};

// The state of a simulation whose contacts were just recorded (Simulation::evaluate_contacts()).
ParticleState capture_state(const core::Simulation& sim, bool planar);

void write_state(const std::string& path, const ParticleState& s);
ParticleState read_state(const std::string& path);
// Attributes only (no payload read, so checksums are not verified): for summaries.
ParticleState read_state_header(const std::string& path);

// XDMF 3 sidecar describing the particles of an HDF5 state as points with their fields.
void write_xdmf(const std::string& xdmf_path, const std::string& h5_path, const ParticleState& s);

}  // namespace forceline::ensemble
