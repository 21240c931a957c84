// forceline slurm EXPERIMENT.json --shards N --out DIR: the job scripts of an ensemble on a
// SLURM cluster. Thin: parses, prepares the ensemble folder, writes the scripts, submits.
#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "apps/cli.hpp"
#include "apps/verbs.hpp"
#include "ensemble/ensemble_runner.hpp"
#include "ensemble/slurm_job.hpp"

namespace forceline::apps {

namespace {

const char* kHelp = R"(usage: forceline slurm EXPERIMENT.json --shards N --out DIR [options]

Prepares DIR as the ensemble folder (DIR/experiment.json, DIR/ensemble.json, as forceline
run would) and writes into DIR/slurm/:
  run_shards.sbatch  a job array of N tasks; task K runs
                     forceline run DIR/experiment.json --out DIR --shard K/N
                     with K = SLURM_ARRAY_TASK_ID and SLURM_CPUS_PER_TASK OpenMP threads
  merge.sbatch       forceline merge DIR; forceline analyse DIR (DIR/summary.json and
                     DIR/analysis.h5), queued with afterok on the whole array
  submit.sh          submits both and prints array_job=ID and merge_job=ID
The shards share DIR: realisations have their own subfolders and locks, each shard its own
summary_shard_K_of_N.json. A task stopped at its time limit checkpoints (SIGTERM); run
submit.sh again to continue (scancel the old merge job, which then never starts).

  --shards N                   array tasks (1 <= N <= realisations)
  --realisations R             ensemble size (default: what DIR holds, else N)
  --cpus-per-task C            OpenMP threads of each task (default 1)
  --threads-per-realisation P  threads inside one realisation (default: the experiment's)
  --time HH:MM:SS              time limit of each array task (default 24:00:00)
  --merge-time HH:MM:SS        time limit of the merge job (default 02:00:00)
  --partition P, --account A   passed to sbatch (default: the cluster's)
  --max-time T                 passed to each shard's forceline run (forceline run --help)
  --stop-energy E              passed to each shard's forceline run: total | translational
  --job-name NAME              (default: the experiment's name)
  --forceline PATH             the binary the jobs run (default: this one)
  --submit                     run submit.sh now and print the job ids
)";

// Letters, digits and _ . + - of the experiment's name: a job name sbatch takes as it is.
std::string job_name(const std::string& name) {
  std::string s;
  for (const char c : name)
    s += std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-' ? c : '_';
  return s.empty() ? "forceline" : s;
}

void write_script(const std::filesystem::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::trunc);
  f << text;
  f.close();
  if (!f) throw std::runtime_error(path.string() + ": cannot write");
  ::chmod(path.c_str(), 0755);
}

}  // namespace

int verb_slurm(const Args& args) {
  namespace fs = std::filesystem;
  ensemble::EnsembleOptions run;
  ensemble::SlurmJob job;
  job.shards = 0;
  bool submit = false;
  std::string name;
  ArgCursor c(args, "slurm");
  while (c.next()) {
    if (c.help()) {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (c.is("--shards")) {
      job.shards = static_cast<int>(c.integer(1));
    } else if (c.is("--out")) {
      run.out = c.value();
    } else if (c.is("--realisations")) {
      run.realisations = c.integer(1);
    } else if (c.is("--cpus-per-task")) {
      job.cpus_per_task = static_cast<int>(c.integer(1));
    } else if (c.is("--threads-per-realisation")) {
      run.threads_per_realisation = static_cast<int>(c.integer(1));
    } else if (c.is("--time")) {
      job.time = c.value();
    } else if (c.is("--merge-time")) {
      job.merge_time = c.value();
    } else if (c.is("--max-time")) {
      job.max_time = c.number();
      if (!(job.max_time > 0))
        throw std::invalid_argument("--max-time must be a positive number of time units");
      run.max_time = job.max_time;
    } else if (c.is("--stop-energy")) {
      job.stop_energy = c.value();
      run.stop_energy = job.stop_energy;
    } else if (c.is("--partition")) {
      job.partition = c.value();
    } else if (c.is("--account")) {
      job.account = c.value();
    } else if (c.is("--job-name")) {
      name = c.value();
    } else if (c.is("--forceline")) {
      job.forceline = c.value();
    } else if (c.is("--submit")) {
      submit = true;
    } else if (c.positional()) {
      c.single(run.experiment, "EXPERIMENT.json");
    } else {
      c.unknown();
    }
  }
  if (run.experiment.empty()) throw c.missing("EXPERIMENT.json");
  if (job.shards < 1) throw c.missing("--shards N");
  if (run.out.empty()) throw c.missing("--out DIR");
  job.out = fs::absolute(run.out).lexically_normal().string();
  if (job.out.size() > 1 && job.out.back() == '/') job.out.pop_back();
  run.out = job.out;
  job.forceline = job.forceline.empty() ? fs::canonical("/proc/self/exe").string()
                                        : fs::absolute(job.forceline).string();
  // the scripts' options are checked before DIR is touched; N is known once DIR is read
  {
    ensemble::SlurmJob probe = job;
    probe.realisations = run.realisations > 0 ? run.realisations : job.shards;
    probe.name = name.empty() ? "forceline" : name;
    ensemble::validate(probe);
  }
  if (run.realisations < 0 && !fs::exists(fs::path(job.out) / "ensemble.json"))
    run.realisations = job.shards;
  const auto prepared = ensemble::prepare_ensemble(run);
  job.realisations = prepared.realisations;
  job.threads_per_realisation = prepared.experiment.model.threads;
  job.name = name.empty() ? job_name(prepared.experiment.name) : name;
  const auto scripts = ensemble::slurm_scripts(job);

  const fs::path dir = fs::path(job.out) / "slurm";
  fs::create_directories(dir);
  write_script(dir / "run_shards.sbatch", scripts.array);
  write_script(dir / "merge.sbatch", scripts.merge);
  write_script(dir / "submit.sh", scripts.submit);
  std::printf(
      "%s: %lld realisations in %d shards (array 1-%d, %d CPUs per task, %d threads "
      "per realisation)\n",
      job.out.c_str(), static_cast<long long>(job.realisations), job.shards, job.shards,
      job.cpus_per_task, job.threads_per_realisation);
  std::printf("wrote %s/{run_shards.sbatch,merge.sbatch,submit.sh}\n", dir.c_str());
  if (!submit) {
    std::printf("submit with: %s/submit.sh\n", dir.c_str());
    return 0;
  }
  const std::string cmd = "bash " + ensemble::shell_quote((dir / "submit.sh").string()) + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) throw std::runtime_error("cannot run " + cmd);
  std::string output;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), p)) output += buf.data();
  const int rc = ::pclose(p);
  if (rc != 0) throw std::runtime_error("submit.sh failed:\n" + output);
  std::fputs(output.c_str(), stdout);
  return 0;
}

}  // namespace forceline::apps
