#pragma once
// An ensemble on a SLURM cluster: a job array with one shard per array task
// (`forceline run --shard K/N`, K = SLURM_ARRAY_TASK_ID, OpenMP threads from
// SLURM_CPUS_PER_TASK), all writing into one ensemble folder, and a merge job that starts
// once every task has succeeded (afterok) and runs `forceline merge DIR` and
// `forceline analyse DIR`. Only the scripts' text is made here; `forceline slurm` writes
// them into DIR/slurm/ and may submit them.
#include <cstdint>
#include <string>

namespace forceline::ensemble {

struct SlurmJob {
  std::string forceline;                // the binary the jobs run (absolute path)
  std::string out;                      // the ensemble folder DIR (absolute path)
  std::string name = "forceline";       // job name; the merge job's is NAME-merge
  std::int64_t realisations = 1;        // N of the ensemble
  int shards = 1;                       // array tasks
  int cpus_per_task = 1;                // OpenMP threads of each task
  int threads_per_realisation = 1;      // fixed for the ensemble (bitwise results)
  std::string time = "24:00:00";        // time limit of each array task
  std::string merge_time = "02:00:00";  // time limit of the merge job
  std::string partition, account;       // "" leaves them to the cluster's defaults
  // passed to each shard's `forceline run` (docs/FORMATS.md): a time limit instead of the
  // experiment's (> 0; 0: none) and a static test instead of its stop.energy ("": none)
  double max_time = 0;
  std::string stop_energy;
};

struct SlurmScripts {
  std::string array;   // DIR/slurm/run_shards.sbatch
  std::string merge;   // DIR/slurm/merge.sbatch
  std::string submit;  // DIR/slurm/submit.sh: sbatch both, prints array_job=ID, merge_job=ID
};

// Throws std::invalid_argument for options SLURM would reject or the shell would misread
// (a time that is not [D-]HH:MM:SS / MM:SS / MM, a partition or account with spaces or
// quotes, more shards than realisations, more threads per realisation than CPUs per task,
// a max_time that is not positive, a stop_energy that is not total or translational).
void validate(const SlurmJob& job);

SlurmScripts slurm_scripts(const SlurmJob& job);

// 'text' for a POSIX shell, with embedded single quotes escaped.
std::string shell_quote(const std::string& text);

}  // namespace forceline::ensemble
