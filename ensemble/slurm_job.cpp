#include "ensemble/slurm_job.hpp"

#include <cmath>
#include <cstdio>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "ensemble/experiment.hpp"

namespace forceline::ensemble {

std::string shell_quote(const std::string& text) {
  std::string q = "'";
  for (const char c : text) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

void validate(const SlurmJob& job) {
  // sbatch --time: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS
  static const std::regex time(R"(^(\d+-)?\d+(:\d+){0,2}$)");
  static const std::regex word(R"(^[A-Za-z0-9_.,+-]+$)");
  for (const auto& [opt, v] : {std::pair{"--time", job.time}, {"--merge-time", job.merge_time}})
    if (!std::regex_match(v, time))
      throw std::invalid_argument(std::string(opt) + ": expected [D-]HH:MM:SS, MM:SS or MM, got '" +
                                  v + "'");
  for (const auto& [opt, v] : {std::pair{"--partition", job.partition}, {"--account", job.account}})
    if (!v.empty() && !std::regex_match(v, word))
      throw std::invalid_argument(std::string(opt) + ": '" + v +
                                  "' is not a SLURM name (letters, digits, _ . , + -)");
  if (!std::regex_match(job.name, word))
    throw std::invalid_argument("job name '" + job.name + "': letters, digits, _ . , + - only");
  if (job.shards < 1) throw std::invalid_argument("--shards must be >= 1");
  if (job.shards > job.realisations)
    throw std::invalid_argument("--shards " + std::to_string(job.shards) + " exceeds the " +
                                std::to_string(job.realisations) +
                                " realisations: some array tasks would have nothing to run");
  if (job.cpus_per_task < 1) throw std::invalid_argument("--cpus-per-task must be >= 1");
  if (job.threads_per_realisation > job.cpus_per_task)
    throw std::invalid_argument("--threads-per-realisation " +
                                std::to_string(job.threads_per_realisation) + " exceeds " +
                                "--cpus-per-task " + std::to_string(job.cpus_per_task));
  if (job.forceline.empty() || job.out.empty())
    throw std::invalid_argument("the forceline binary and the ensemble folder are needed");
  if (job.max_time < 0 || !std::isfinite(job.max_time))
    throw std::invalid_argument("--max-time must be a positive number of time units");
  if (!job.stop_energy.empty() && !is_static_energy_name(job.stop_energy))
    throw std::invalid_argument("--stop-energy must be " + static_energy_names_text() + ", not '" +
                                job.stop_energy + "'");
  // #SBATCH lines are split at blanks, and --output expands % patterns
  if (job.out.find_first_of(" \t\n'\"%\\") != std::string::npos)
    throw std::invalid_argument("--out " + job.out +
                                ": SLURM's #SBATCH lines cannot hold a folder name with blanks, "
                                "quotes, backslashes or %");
}

SlurmScripts slurm_scripts(const SlurmJob& job) {
  validate(job);
  const std::string dir = shell_quote(job.out), bin = shell_quote(job.forceline);
  auto header = [&](std::ostringstream& s, const std::string& name, const std::string& time,
                    const std::string& output) {
    s << "#!/bin/bash\n"
      << "#SBATCH --job-name=" << name << "\n"
      << "#SBATCH --ntasks=1\n"
      << "#SBATCH --cpus-per-task=" << job.cpus_per_task << "\n"
      << "#SBATCH --time=" << time << "\n"
      << "#SBATCH --output=" << job.out << "/slurm/" << output << "\n";
    if (!job.partition.empty()) s << "#SBATCH --partition=" << job.partition << "\n";
    if (!job.account.empty()) s << "#SBATCH --account=" << job.account << "\n";
  };
  std::string run_overrides;  // the run's --max-time and --stop-energy, where given
  if (job.max_time > 0) {
    char t[40];
    std::snprintf(t, sizeof t, " --max-time %.17g", job.max_time);
    run_overrides += t;
  }
  if (!job.stop_energy.empty()) run_overrides += " --stop-energy " + job.stop_energy;
  SlurmScripts out;
  {
    std::ostringstream s;
    header(s, job.name, job.time, "shard_%a_job%A.out");
    s << "#SBATCH --array=1-" << job.shards << "\n"
      << "# Written by forceline slurm: shard K of " << job.shards
      << " of the ensemble in the folder below, K = SLURM_ARRAY_TASK_ID.\n"
      << "# Shards share the folder (each realisation has its own subfolder and lock). At the\n"
      << "# time limit SLURM's SIGTERM makes forceline checkpoint and exit; rerun submit.sh\n"
      << "# to continue bitwise from the checkpoints.\n"
      << "threads=${SLURM_CPUS_PER_TASK:-1}\n"
      << "export OMP_NUM_THREADS=$threads\n"
      << bin << " run " << shell_quote(job.out + "/experiment.json") << " --out " << dir
      << " --realisations " << job.realisations << " --shard \"${SLURM_ARRAY_TASK_ID}/"
      << job.shards << "\" --threads \"$threads\" --threads-per-realisation "
      << job.threads_per_realisation << run_overrides << " --log\n"
      << "rc=$?\n"
      << "# 3: the shard finished, some realisations reached stop/max_time (stored as not\n"
      << "# static): its work is done, so the merge may run (analyse refuses such states\n"
      << "# unless given --allow-not-static)\n"
      << "if [ \"$rc\" -eq 3 ]; then exit 0; fi\n"
      << "exit \"$rc\"\n";
    out.array = s.str();
  }
  {
    std::ostringstream s;
    header(s, job.name + "-merge", job.merge_time, "merge_job%j.out");
    s << "# Written by forceline slurm: once every shard has succeeded, one summary of the\n"
      << "# ensemble and its analysis (DIR/summary.json, DIR/analysis.h5).\n"
      << "set -eu\n"
      << "export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}\n"
      << bin << " merge " << dir << "\n"
      << bin << " analyse " << dir << "\n";
    out.merge = s.str();
  }
  {
    std::ostringstream s;
    s << "#!/bin/bash\n"
      << "# Written by forceline slurm: submits the " << job.shards
      << " shards as a job array and the merge as a job\n"
      << "# that starts once every array task has succeeded (afterok).\n"
      << "set -euo pipefail\n"
      << "here=" << shell_quote(job.out + "/slurm") << "\n"
      << "array=$(sbatch --parsable \"$here/run_shards.sbatch\")\n"
      << "array=${array%%;*}  # --parsable prints ID or ID;CLUSTER\n"
      << "merge=$(sbatch --parsable --dependency=afterok:\"$array\" \"$here/merge.sbatch\")\n"
      << "merge=${merge%%;*}\n"
      << "echo \"array_job=$array\"\n"
      << "echo \"merge_job=$merge\"\n";
    out.submit = s.str();
  }
  return out;
}

}  // namespace forceline::ensemble
