// forceline run EXPERIMENT.json --out DIR: an ensemble of realisations, resumable after a
// kill. Thin: parses the options, installs the SIGINT/SIGTERM handler, calls ensemble/.
#include <csignal>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "apps/cli.hpp"
#include "apps/verbs.hpp"
#include "ensemble/ensemble_runner.hpp"

namespace forceline::apps {

namespace {

const char* kHelp = R"(usage: forceline run EXPERIMENT.json --out DIR [options]
       forceline run --resume --out DIR [options]

Runs N realisations of an experiment to their static states, scheduled over OpenMP threads,
and keeps each one in DIR/realisation_KKKKK/ (checkpoint.h5 while running; state.h5 and
state.xdmf when done; snapshot_SSSS.h5 at the experiment's "snapshots" times). Rerunning
the same command (or --resume) skips finished realisations and continues the others
bitwise from their checkpoints. Layout and schema: docs/FORMATS.md.

  --realisations N             ensemble size (default 1, or what DIR holds)
  --threads T                  total threads (default OMP_NUM_THREADS or all cores)
  --threads-per-realisation P  threads inside one realisation (default: the experiment's
                               "threads", 1); results are bitwise reproducible for fixed P
  --resume                     DIR must hold an ensemble; EXPERIMENT.json may be left out
  --checkpoint-every SIMTIME   checkpoint every SIMTIME of simulated time (default off)
  --checkpoint-wall SECONDS    checkpoint every SECONDS of wall time (default 600; 0 off)
  --max-time T                 the time limit instead of the experiment's stop.max_time,
                               for this run; realisations that ended not static at an
                               earlier limit go on from there, as if it had never been
  --stop-energy total|translational
                               the energy the static test reads instead of the
                               experiment's stop.energy, for this run: new realisations
                               use it from the start; ones stopped at an earlier limit
                               that --max-time raises use it from there on (a grain
                               spinning about its contact normals holds the total
                               criterion open for ever: docs/DEPOSITION.md)
  --shard K/N                  run only realisations k with k mod N = K-1 (1 <= K <= N);
                               shards may share DIR; `forceline merge` joins them
  --restart-corrupt            a realisation whose checkpoint is unreadable starts again
                               from scratch (the bad file is kept as checkpoint.h5.corrupt)
  --log                        log lines instead of the live display even on a terminal

Ctrl-C or SIGTERM writes a checkpoint of every running realisation and exits (a second one
kills at once). Exit status: 0 all static; 3 some reached the time limit or their
deposition stalled (stored as not static); 1 some failed (named on stderr); 130/143
interrupted.
)";

}  // namespace

int verb_run(const Args& args) {
  ensemble::EnsembleOptions o;
  ArgCursor c(args, "run");
  while (c.next()) {
    if (c.help()) {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (run_option(c, o)) {  // --out, --realisations, --threads, --max-time, --stop-energy
    } else if (c.is("--threads-per-realisation")) {
      o.threads_per_realisation = static_cast<int>(c.integer(1));
    } else if (c.is("--resume")) {
      o.resume = true;
    } else if (c.is("--restart-corrupt")) {
      o.restart_corrupt = true;
    } else if (c.is("--log")) {
      o.progress_mode = 0;
    } else if (c.is("--checkpoint-every")) {
      o.checkpoint_every = c.number();
      if (!(o.checkpoint_every >= 0))
        throw std::invalid_argument("--checkpoint-every must be >= 0");
    } else if (c.is("--checkpoint-wall")) {
      o.checkpoint_wall = c.number();
      if (!(o.checkpoint_wall >= 0)) throw std::invalid_argument("--checkpoint-wall must be >= 0");
    } else if (c.is("--shard")) {
      const std::string v = c.value();
      const auto slash = v.find('/');
      if (slash == std::string::npos)
        throw std::invalid_argument("--shard: expected K/N, got '" + v + "'");
      o.shard = static_cast<int>(parse_integer("--shard", v.substr(0, slash)));
      o.shards = static_cast<int>(parse_integer("--shard", v.substr(slash + 1)));
    } else if (c.positional()) {
      c.single(o.experiment, "EXPERIMENT.json");
    } else {
      c.unknown();
    }
  }
  if (o.experiment.empty() && !o.resume) throw c.missing("EXPERIMENT.json");

  o.stop = install_interrupt_handler();

  const auto rep = ensemble::run_ensemble(o);
  std::printf("%s: %d static, %d not static, %d done earlier, %d failed, %d interrupted\n",
              o.out.c_str(), rep.done, rep.not_static, rep.skipped, rep.failed, rep.interrupted);
  for (const auto& oc : rep.outcomes)
    if (oc.status == ensemble::RealisationOutcome::Status::failed)
      std::fprintf(stderr, "forceline run: realisation %lld failed: %s\n",
                   static_cast<long long>(oc.index), oc.message.c_str());
  std::printf("summary: %s\n", rep.summary_path.c_str());
  if (rep.interrupted > 0 || interrupt_signal() != 0) {
    std::fprintf(
        stderr,
        "forceline run: interrupted; checkpoints written, rerun the same command to continue\n");
    return 128 + (interrupt_signal() ? static_cast<int>(interrupt_signal()) : SIGINT);
  }
  if (rep.failed > 0) return 1;
  return rep.not_static > 0 ? 3 : 0;
}

}  // namespace forceline::apps
