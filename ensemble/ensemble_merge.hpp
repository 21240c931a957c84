#pragma once
// An ensemble run in pieces (the shards of `forceline run --shard K/N`, in one folder or in
// several: the tasks of a SLURM job array) put back together exactly. The folders must hold
// the same experiment (the same JSON, so the same seed) and the same threads per
// realisation; a realisation index found in several folders must have the same content
// there. Realisations are then taken in index order, so an analysis of the merged states
// sums exactly what the unsharded run sums, in the same order: bitwise the same fields.
#include <cstdint>
#include <string>
#include <vector>

#include "ensemble/experiment.hpp"
#include "ensemble/state_file.hpp"

namespace forceline::ensemble {

struct GatheredStates {
  Experiment experiment;            // the folders' experiment (model.threads = P)
  std::int64_t realisations = 0;    // N: the largest of the folders' ensemble.json
  std::vector<std::int64_t> index;  // realisations with a state.h5, increasing
  std::vector<std::string> states;  // their state.h5 (in the first folder holding each)
  std::vector<std::string> dirs;    // the folders, as given
};

// The state files of realisation folders DIR/realisation_K/state.h5 of every folder, in
// index order. Throws, naming both folders and the first difference, where experiments or
// threads per realisation differ, where a state belongs to another experiment or
// realisation, or where one index has different content in two folders.
GatheredStates gather_states(const std::vector<std::string>& dirs);

// Empty when two states hold the same realisation bitwise (provenance, clock, every
// particle field, contact network, wall loads; not the run record, whose wall time
// differs between runs); else the first thing that differs ("particles/x").
std::string state_difference(const ParticleState& a, const ParticleState& b);

struct MergeReport {
  GatheredStates gathered;
  std::string summary_path;
  std::vector<std::int64_t> missing;  // realisations 0..N-1 without a state in any folder
  std::size_t added = 0;              // realisation folders linked or copied into `out`
};

// Merges the folders into `out` (which may be one of them, or hold an earlier merge): the
// realisation folders of the others are hard-linked there (copied across file systems),
// experiment.json and ensemble.json written or checked as by `forceline run`, and one
// out/summary.json written from every state, with the failures that the folders' own
// summaries (summary.json, summary_shard_K_of_N.json) report for realisations still missing.
MergeReport merge_ensembles(const std::vector<std::string>& dirs, const std::string& out);

}  // namespace forceline::ensemble
