#pragma once
// An experiment: one geometry and deposition protocol of the paper (SPEC sections 3-4),
// read from a JSON file (every key in docs/CONFIG.md), and the run of one realisation to its
// static state. Protocols are staged: deposit -> static, then optional stages (lift the
// peripheral tube until it has left the grains -> static).
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/bumpy_wall.hpp"
#include "core/deletion.hpp"
#include "core/depositor.hpp"
#include "core/simulation.hpp"
#include "ensemble/json_reader.hpp"

namespace forceline::ensemble {

struct BumpyBase {
  double top = 0.0;                       // reference plane: the spheres' tops
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // rectangle covered
  double disk_radius = 0;                 // > 0: a disk about the axis instead
  double diameter = 1.0;
};
struct BumpySideWall {
  double inner = 0;  // reference plane x = inner (the spheres' inner surface)
  int side = 1;      // +1: wall on the right (spheres at x > inner); -1 on the left
  double y0 = 0, y1 = 0, z0 = 0, z1 = 0;
  double diameter = 1.0;
};
struct LiftStage {
  std::string wall;       // name of a cylinder wall
  double velocity = 0.8;  // sqrt(g d_p)
};

struct Experiment {
  std::string file;  // where it was read from (for messages)
  std::string name;
  std::string geometry;   // "pile", "silo", "cylindrical_silo", "bed"
  nlohmann::json source;  // the JSON as read, stored with every state
  double scale = 1.0;     // geometric scale relative to the paper's case
  bool planar = false;    // 2-D monolayer in y = 0
  std::uint64_t seed = 1;
  core::SimulationConfig model;
  std::optional<BumpyBase> base;
  std::vector<BumpySideWall> side_walls;
  core::DepositionSpec deposition;
  std::optional<core::DeletionRule> deletion;
  // stop pouring when the retained count grows by less than `level_growth` over `level_window`
  double level_window = 0, level_growth = 0.01;
  double level_start = 0;        // no level-off test before this time
  double check_interval = 0.01;  // time between insertion/deletion/static checks
  double static_threshold = 1e-10, static_window = 1.0;
  // the energy the static test reads: translational plus rotational (SPEC, the default), or
  // translational only ("stop": {"energy": "translational"}, LAMMPS' `compute ke`), for
  // which a grain spinning in place about its contact normals (an undamped mode of the
  // law: docs/DEPOSITION.md) does not hold the state open
  bool static_translational_only = false;
  // ... as the experiment file says it, whatever a run's --stop-energy makes of the above
  bool file_translational_only = false;
  double max_time = 1000.0;
  std::vector<LiftStage> lifts;
  // analysis axis / centre (piles and cylindrical silos: the z axis through (cx, cy))
  double axis_x = 0, axis_y = 0;
  // snapshots during the run (optional "snapshots": {"every": dt} or {"times": [t, ...]}),
  // taken at the first check point at or after each time; used by `forceline run`
  double snapshot_every = 0;
  std::vector<double> snapshot_times;
};

Experiment read_experiment(const std::string& path);
Experiment read_experiment(const nlohmann::json& j, const std::string& path);

// "translational" or "total": the energy a static test reads.
const char* static_energy_name(bool translational_only);
// The static tests' names, "total" first: what "stop": {"energy"}, --stop-energy and a
// checkpoint's static_energy may say; and them as "total or translational", for messages.
const std::vector<std::string>& static_energy_names();
bool is_static_energy_name(const std::string& name);
std::string static_energy_names_text();

// Seed of realisation k: splitmix64 of (experiment seed, k), documented in docs/CONFIG.md
// so realisation k can be rerun alone.
std::uint64_t realisation_seed(std::uint64_t experiment_seed, std::int64_t k);

// The frozen bodies of an experiment (bumpy base and side walls).
core::Particles initial_particles(const Experiment& e, std::int64_t& next_id);

// The progress of one realisation, enough to resume it bitwise (with the simulation's
// particles and SimulationState, and the depositor's state).
struct RunProgress {
  int stage = 0;  // 0: deposit; 1..: lift stages, then final static
  bool lifting = false;
  bool pouring_done = false;     // levelled off (piles)
  double level_time = 0;         // start of the current levelling window
  std::int64_t level_count = 0;  // retained count at its start
  double below_since = -1;       // static-state window start
  std::int64_t removed = 0;      // deleted grains, the fallen ones included
  std::int64_t fallen = 0;       // grains removed below the box (core::remove_fallen_below_box)
  bool finished = false, is_static = false;
  bool time_limited = false;  // finished by max_time: a later limit continues it
  // the energy the static window (below_since) is measured with, "total" or
  // "translational" (static_energy_name), and the time from which it applies: 0 from the
  // start, > 0 where a realisation stopped by a time limit was continued under the other
  // criterion (`forceline run --stop-energy`); "" in checkpoints written before it was
  // recorded, which all measured the experiment file's
  std::string static_energy;
  double static_energy_since = 0;
  std::string message;
};

// Why a realisation with `progress`, resumed at `time`, cannot go on under e's static
// criterion: its checkpoint was measured under the other one and is not at a time limit
// being raised (the state would then depend on when the checkpoint happened to be
// written). "" when it can.
std::string static_energy_change_refusal(const Experiment& e, const RunProgress& progress,
                                         double time);

struct RealisationResult {
  bool is_static = false;
  std::string message;
  double time = 0;
  std::int64_t steps = 0, inserted = 0, removed = 0, retained = 0;
  double ke_per_particle = 0;
  double wall_seconds = 0;
};

// Runs one realisation from `progress` to its end; `on_check` is called at every check
// point (the place where checkpoints may be written: the state is then complete) and may
// return false to stop (e.g. on SIGTERM) with the progress left resumable.
class RealisationRunner {
 public:
  RealisationRunner(const Experiment& e, std::int64_t index);
  // From a checkpoint: the simulation, depositor and progress are restored by the caller.
  RealisationRunner(const Experiment& e, std::int64_t index, core::Simulation sim,
                    core::Depositor dep, RunProgress progress);

  using CheckFn = std::function<bool(const RealisationRunner&)>;
  RealisationResult run(const CheckFn& on_check = {});

  core::Simulation& simulation() { return sim_; }
  const core::Simulation& simulation() const { return sim_; }
  const core::Depositor& depositor() const { return dep_; }
  const RunProgress& progress() const { return progress_; }
  const Experiment& experiment() const { return e_; }
  std::int64_t index() const { return index_; }
  std::uint64_t seed() const { return seed_; }

  // One-line progress: phase, inserted, retained, time, KE per particle vs threshold.
  std::string status_line() const;

 private:
  bool check();  // one check point; returns true when finished
  const Experiment& e_;
  std::int64_t index_;
  std::uint64_t seed_;
  core::Simulation sim_;
  core::Depositor dep_;
  RunProgress progress_;
  std::int64_t check_steps_ = 100;
  double last_ke_ = 0;
  bool resumed_ = false;  // skip the check point already done before the checkpoint
};

}  // namespace forceline::ensemble
