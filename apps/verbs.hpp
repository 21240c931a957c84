#pragma once
// The verbs of the forceline command line. Each lives in apps/verb_<name>.cpp and returns
// the process exit code; errors it cannot handle propagate as exceptions to main().
#include <string>
#include <vector>

namespace forceline::apps {

using Args = std::vector<std::string>;

int verb_advance(const Args& args);        // advance a state (dump or lattice) by N steps
int verb_run(const Args& args);            // an ensemble with checkpoints, resumable
int verb_closure(const Args& args);        // integrate the advection-diffusion closure
int verb_deposit(const Args& args);        // one realisation of an experiment to its static state
int verb_analyse(const Args& args);        // reducers over the static states of an ensemble
int verb_pipeline(const Args& args);       // run -> analyse -> fit -> closure -> figures -> summary
int verb_measure(const Args& args);        // the measures of a packing read from a LAMMPS dump
int verb_merge(const Args& args);          // shards of an ensemble put back together
int verb_status(const Args& args);         // where each realisation of an ensemble folder stands
int verb_slurm(const Args& args);          // job array + merge job scripts for a SLURM cluster
int verb_import_lammps(const Args& args);  // a LAMMPS packing (atoms + contacts) as a state

}  // namespace forceline::apps
