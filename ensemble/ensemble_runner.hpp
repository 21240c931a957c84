#pragma once
// An ensemble: N independent realisations of one experiment, scheduled over worker threads
// (each realisation runs its own OpenMP team of threads_per_realisation),
// each kept safe on disk in DIR/realisation_KKKKK/ (checkpoint.h5 while it runs, state.h5 +
// state.xdmf when it is done, snapshot_SSSS.h5 during deposition). Rerunning the same
// command resumes: finished realisations are skipped, unfinished ones continue bitwise from
// their checkpoint. Results depend only on the experiment, the realisation index and the
// threads per realisation: not on the checkpoint interval, the number of realisations run at
// once, interruptions, or the shard. Layout and rules in docs/FORMATS.md.
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "ensemble/ensemble_report.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/realisation_folder.hpp"

namespace forceline::ensemble {

struct EnsembleOptions {
  std::string experiment;           // EXPERIMENT.json; empty with resume: DIR/experiment.json
  std::string out;                  // DIR
  std::int64_t realisations = -1;   // N; -1: 1, or as many as DIR already holds on resume
  int threads = 0;                  // total OpenMP threads; 0: omp_get_max_threads()
  int threads_per_realisation = 0;  // 0: the experiment's "threads" (default 1)
  bool resume = false;              // demand an existing ensemble in DIR
  bool restart_corrupt = false;     // a corrupt checkpoint: set it aside, start from scratch
  double checkpoint_every = 0;      // simulated time between checkpoints; 0: off
  double checkpoint_wall = 600;     // wall seconds between checkpoints; 0: off
  int shard = 1, shards = 1;        // run realisations k with k % shards == shard - 1
  // the time limit instead of the experiment's stop.max_time, for this run only (> 0); a
  // realisation that ended not static at an earlier limit continues from the checkpoint it
  // kept there, bitwise as if it had never had that limit
  std::optional<double> max_time;
  // the energy the static test reads instead of the experiment's stop.energy, for this run
  // only ("total" or "translational"); realisations not yet started use it from the
  // start, ones that ended not static at a time limit that max_time raises from there on
  // (the state records which, and since when: RunRecord). A realisation paused mid-run
  // under the other criterion is refused, as its state would depend on where its
  // checkpoint happened to be written. Finished states are left as they are.
  std::optional<std::string> stop_energy;
  // Progress: one line per running realisation, redrawn (terminal) or log lines.
  std::FILE* progress = stderr;
  int progress_mode = -1;                   // -1: isatty(progress); 0: log lines; 1: terminal
  double log_interval = 30;                 // seconds between log lines of a running realisation
  const std::atomic<bool>* stop = nullptr;  // set (SIGINT/SIGTERM): checkpoint and return
};

// Realisations of shard K of N (1-based K), in index order: k = K-1, K-1+N, ...
std::vector<std::int64_t> shard_realisations(std::int64_t n, int shard, int shards);

struct PreparedEnsemble {
  Experiment experiment;  // with model.threads = threads per realisation
  std::int64_t realisations = 0;
};

// Makes DIR an ensemble folder of the options' experiment, or checks that it is one:
// DIR/experiment.json (created exclusively by the first process; a different experiment is
// refused) and DIR/ensemble.json (N, only ever growing, and the threads per realisation,
// fixed once set; rewritten under a lock). run_ensemble starts with it; `forceline slurm`
// calls it before any job is queued.
PreparedEnsemble prepare_ensemble(const EnsembleOptions& options);

// The ensemble as DIR holds it, nothing run: DIR/summary.json rewritten from the finished
// realisations' states (the unfinished ones counted as interrupted), so that an ensemble
// can be analysed while its realisations still run (`forceline pipeline --no-run`). DIR
// must hold the options' experiment (prepare_ensemble).
EnsembleReport summarise_ensemble(const EnsembleOptions& options);

// An ensemble folder belongs to one experiment: creates DIR and, when it is absent,
// DIR/experiment.json from `e` (exclusively: processes starting at once cannot each write
// their own); throws when the copy holds a different experiment than `e` (read from
// `source`). prepare_ensemble and `forceline import-lammps` start with it.
void adopt_experiment_copy(const std::string& dir, const Experiment& e, const std::string& source);

// Runs (or resumes) the ensemble; errors of one realisation are reported in its outcome
// and the others go on. Throws only for problems with the ensemble itself (unreadable
// experiment, DIR holding a different experiment, bad options).
EnsembleReport run_ensemble(const EnsembleOptions& options);

}  // namespace forceline::ensemble
