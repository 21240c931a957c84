#pragma once
// Where an ensemble folder stands (`forceline status DIR`): for every realisation whether it
// ended (static or not), is being run by a process now, waits at a checkpoint, has an
// unreadable checkpoint or has not started; with its time, steps, grains and kinetic energy
// per grain against the static threshold. Reads only: no file in DIR is written.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace forceline::ensemble {

struct RealisationStatus {
  enum class Kind { static_state, not_static, running, paused, unreadable, not_started };
  std::int64_t index = 0;
  Kind kind = Kind::not_started;
  bool has_checkpoint = false;  // the figures below come from a checkpoint (else a state)
  double time = 0;              // simulated time of the state or the checkpoint
  std::int64_t steps = 0;
  std::int64_t grains = 0;  // mobile grains in the simulation (a state: retained)
  std::int64_t inserted = 0;
  double ke_per_grain = -1;  // checkpoints: the energy the static test reads; -1 unknown
  // checkpoints: the grain holding the most of that energy (id, -1 unknown), its share of
  // the mobile grains' energy of that kind and the rotational share of its own kinetic
  // energy (core::most_energetic)
  std::int64_t top_grain_id = -1;
  double top_grain_share = 0, top_grain_rotational_share = 0;
  double wall_seconds = 0;     // spent on it so far, summed over processes
  double checkpoint_age = -1;  // seconds since the checkpoint was written; -1 none
  std::string message;         // a state's message, or why a checkpoint is unreadable
  // the energy its static test reads and since when, where a run changed it from the
  // experiment's (`forceline run --stop-energy`); "" otherwise
  std::string static_energy;
  double static_energy_since = 0;
};

struct EnsembleStatus {
  std::string dir, experiment_name;
  std::int64_t realisations = 0;  // N of ensemble.json (or the highest realisation found + 1)
  double static_threshold = 0, static_window = 0, max_time = 0;
  bool translational_only = false;
  std::vector<RealisationStatus> rows;  // k = 0 .. N-1 in order
};

// Throws std::invalid_argument naming DIR where it is not an ensemble folder (no
// experiment.json). A realisation counts as running while a process holds its lock
// (DIR/realisation_K/.lock); the probe holds it for a few microseconds, and a `forceline
// run` starting in that instant retries.
EnsembleStatus ensemble_status(const std::string& dir);

const char* to_string(RealisationStatus::Kind k);
nlohmann::json to_json(const EnsembleStatus& s);
std::string format_status(const EnsembleStatus& s);  // the table `forceline status` prints

}  // namespace forceline::ensemble
