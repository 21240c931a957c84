// forceline merge DIR... [--out DIR_MERGED]: shards of an ensemble put back together.
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/cli.hpp"
#include "apps/verbs.hpp"
#include "ensemble/ensemble_merge.hpp"

namespace forceline::apps {

namespace {
const char* kHelp = R"(usage: forceline merge DIR [DIR...] [--out DIR_MERGED]

Puts the shards of one ensemble back together (forceline run --shard K/N, in one folder or
several, e.g. the tasks of a SLURM job array). The folders must hold the same experiment
(the same JSON: same seed) and the same threads per realisation; a realisation found in
several folders must be bitwise the same in each. DIR_MERGED receives every realisation
(hard links, or copies across file systems), experiment.json, ensemble.json and one
summary.json of all realisations in index order (sums and means over the states, and the
failures the shards' summaries report for realisations still missing). Without --out a
single DIR is merged in place: its summary_shard_K_of_N.json become one summary.json.
Then `forceline analyse DIR_MERGED` gives bitwise the analysis of the unsharded run.
Exit status: 0 every realisation 0..N-1 present; 3 some missing (listed); 1 an error.
)";
}  // namespace

int verb_merge(const Args& args) {
  std::vector<std::string> dirs;
  std::string out;
  ArgCursor c(args, "merge");
  while (c.next()) {
    if (c.help()) {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (c.is("--out")) {
      out = c.value();
    } else if (c.positional()) {
      dirs.push_back(c.arg());
    } else {
      c.unknown();
    }
  }
  if (dirs.empty()) throw c.missing("DIR");
  if (out.empty()) {
    if (dirs.size() > 1)
      throw std::invalid_argument("several folders: say where they go with --out DIR_MERGED");
    out = dirs.front();
  }
  const auto rep = ensemble::merge_ensembles(dirs, out);
  std::printf("merged %zu folder(s) into %s: %zu of %lld realisations (%zu added)\n", dirs.size(),
              out.c_str(), rep.gathered.index.size(),
              static_cast<long long>(rep.gathered.realisations), rep.added);
  std::printf("summary: %s\n", rep.summary_path.c_str());
  if (rep.missing.empty()) return 0;
  std::string list;
  for (const auto k : rep.missing) {
    if (!list.empty()) list += ' ';
    list += std::to_string(k);
  }
  std::fprintf(stderr, "forceline merge: realisations without a state: %s\n", list.c_str());
  return 3;
}

}  // namespace forceline::apps
