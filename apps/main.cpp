// forceline: thin front end. Parses the verb, hands the rest to it, and turns every
// exception into one line on stderr and a non-zero exit code.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "core/kernel_isa.hpp"
#include "ensemble/state_file.hpp"
#include "verbs.hpp"

namespace {

struct Verb {
  const char* name;
  int (*run)(const forceline::apps::Args&);
  const char* summary;
};

const Verb verbs[] = {
    {"advance", forceline::apps::verb_advance,
     "advance a state (LAMMPS dump or lattice) by N steps under a JSON contact model"},
    {"deposit", forceline::apps::verb_deposit,
     "run one realisation of an experiment to its static state and measure it"},
    {"measure", forceline::apps::verb_measure,
     "measure a packing from a LAMMPS dump (fraction, coordination, angle of repose)"},
    {"run", forceline::apps::verb_run,
     "run an ensemble of realisations with checkpoints, resumable after a kill"},
    {"import-lammps", forceline::apps::verb_import_lammps,
     "a LAMMPS packing (dump of atoms + dump local of contacts) as a forceline static state"},
    {"analyse", forceline::apps::verb_analyse,
     "force lines, random walks, tractions, drift and diffusivity of an ensemble's static states"},
    {"status", forceline::apps::verb_status,
     "where each realisation of an ensemble folder stands: static, running, paused, not started"},
    {"merge", forceline::apps::verb_merge,
     "put the shards of an ensemble (one folder or several) back together, with one summary"},
    {"slurm", forceline::apps::verb_slurm,
     "write (and --submit) a SLURM job array of shards and a dependent merge + analyse job"},
    {"closure", forceline::apps::verb_closure,
     "integrate the advection-diffusion closure for the vertical stress (eq. 2.4-2.6)"},
    {"pipeline", forceline::apps::verb_pipeline,
     "run -> analyse -> fit -> closure -> figures -> summary.md, each stage resumable"},
};

void usage() {
  std::printf("forceline %s: static granular stress, DEM and closure\n\n",
              forceline::ensemble::code_version().c_str());
  std::printf("usage: forceline VERB [options]   (forceline VERB --help for each)\n\n");
  for (const auto& v : verbs) std::printf("  %-13s %s\n", v.name, v.summary);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    usage();
    return argc < 2 ? 2 : 0;
  }
  if (std::string(argv[1]) == "--version") {
    std::printf("forceline %s\n", forceline::ensemble::code_version().c_str());
    // which build of the hot loops runs here (core/kernel_isa.hpp); an unknown
    // FORCELINE_KERNEL is reported as the error it would be in a run
    try {
      const auto k = forceline::core::resolve_kernel_isa(forceline::core::KernelIsa::automatic);
      std::printf("hot loops: %s (AVX-512 build %s on this CPU)\n",
                  forceline::core::kernel_isa_name(k),
                  forceline::core::avx512_kernels_available() ? "available" : "not available");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "forceline: %s\n", e.what());
      return 2;
    }
    return 0;
  }
  const std::string name = argv[1];
  forceline::apps::Args args(argv + 2, argv + argc);
  for (const auto& v : verbs) {
    if (name != v.name) continue;
    try {
      return v.run(args);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "forceline %s: error: %s\n", v.name, e.what());
      return 1;
    }
  }
  std::fprintf(stderr, "forceline: unknown verb '%s'\n\n", name.c_str());
  usage();
  return 2;
}
