#pragma once
// The run of one realisation of an experiment to its static state (SPEC section 2), staged
// as the experiment says (deposit -> static, then each lift -> static), and resumable
// bitwise from a checkpoint of its progress at any check point.
#include <cstdint>
#include <functional>
#include <string>

#include "core/bumpy_wall.hpp"
#include "core/deletion.hpp"
#include "core/depositor.hpp"
#include "core/simulation.hpp"
#include "ensemble/experiment.hpp"

namespace forceline::ensemble {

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
  // the steps of a check point, in order
  void insert_and_delete();
  void level_off(double t, std::int64_t mobile);
  void end_lift_when_clear();
  bool static_test(double t, std::int64_t mobile, bool insertion_done);
  bool time_limit(double t);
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
