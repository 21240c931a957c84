// forceline status DIR [--json]: where each realisation of an ensemble folder stands.
#include <cstdio>
#include <string>

#include "apps/cli.hpp"
#include "apps/verbs.hpp"
#include "ensemble/ensemble_status.hpp"

namespace forceline::apps {

namespace {
const char* kHelp = R"(usage: forceline status DIR [--json]

Says where each realisation of an ensemble folder (`forceline run` or `pipeline --out DIR`)
stands, without writing anything there: static or not static (ended, from its state.h5),
running (a process holds it now), paused (a checkpoint waits for the same command to resume
it), unreadable (a damaged state or checkpoint, named; `forceline run --restart-corrupt`
starts it again) or not started. For checkpoints: the simulated time, steps, grains in the
simulation and inserted, the kinetic energy per grain that the static test reads (against
the experiment's threshold), the wall time spent so far and how long ago it was written.
Shards sharing DIR and the tasks of `forceline slurm` show up alike. --json prints the
same as one JSON object (docs/FORMATS.md). Exit status 0; 1 if DIR is not an ensemble.
)";
}  // namespace

int verb_status(const Args& args) {
  std::string dir;
  bool json = false;
  ArgCursor c(args, "status");
  while (c.next()) {
    if (c.help()) {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (c.is("--json")) {
      json = true;
    } else if (c.positional()) {
      c.single(dir, "DIR");
    } else {
      c.unknown();
    }
  }
  if (dir.empty()) throw c.missing("DIR");
  const auto s = ensemble::ensemble_status(dir);
  if (json)
    std::printf("%s\n", ensemble::to_json(s).dump(1).c_str());
  else
    std::fputs(ensemble::format_status(s).c_str(), stdout);
  return 0;
}

}  // namespace forceline::apps
