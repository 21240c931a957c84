// forceline deposit: one realisation of an experiment, run to its static state in this
// process (no checkpoints: `forceline run` is the resumable ensemble), then its measures:
// packing fraction, coordination number, free surface and angle of repose.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "apps/cli.hpp"
#include "apps/verbs.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/measures.hpp"
#include "ensemble/realisation_runner.hpp"
#include "interop/lammps_dump.hpp"

namespace forceline::apps {

namespace {
const char* kHelp =
    R"(usage: forceline deposit EXPERIMENT.json [--realisation K] [--out DUMP] [--threads T]

Runs realisation K (default 0; seed derived from the experiment's seed) to its static
state, prints the progress on long runs, then N, steps, wall time, packing fraction, mean
coordination number (with and without rattlers) and the angle of repose, and writes the
final state as a LAMMPS dump.
)";
}  // namespace

int verb_deposit(const Args& args) {
  std::string path, out;
  std::int64_t k = 0;
  int threads = 0;
  ArgCursor c(args, "deposit");
  while (c.next()) {
    if (c.help()) {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (c.is("--realisation")) {
      k = c.integer(0, std::numeric_limits<std::int64_t>::max());
    } else if (c.is("--out")) {
      out = c.value();
    } else if (c.is("--threads")) {
      threads = static_cast<int>(c.integer(1));
    } else if (c.positional()) {
      c.single(path, "EXPERIMENT.json");
    } else {
      c.unknown();
    }
  }
  if (path.empty()) throw c.missing("EXPERIMENT.json");
  ensemble::Experiment e = ensemble::read_experiment(path);
  if (threads > 0) e.model.threads = threads;
  ensemble::RealisationRunner runner(e, k);
  const bool tty = isatty(fileno(stderr));
  auto last = std::chrono::steady_clock::now();
  const auto res = runner.run([&](const ensemble::RealisationRunner& r) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last > std::chrono::seconds(tty ? 1 : 30)) {
      std::fprintf(stderr, tty ? "\r%s   " : "%s\n", r.status_line().c_str());
      last = now;
    }
    return true;
  });
  if (tty) std::fputc('\n', stderr);
  core::Simulation& sim = runner.simulation();
  const auto report = ensemble::measure_packing(e, sim);
  const auto& p = sim.particles();
  std::printf("%s realisation %lld: %s\n", e.name.c_str(), static_cast<long long>(k),
              res.message.c_str());
  std::printf(
      "N retained %lld (inserted %lld, deleted %lld), steps %lld, simulated time %.2f, wall %.1f "
      "s\n",
      static_cast<long long>(res.retained), static_cast<long long>(res.inserted),
      static_cast<long long>(res.removed), static_cast<long long>(res.steps), res.time,
      res.wall_seconds);
  std::fputs(ensemble::format_packing(e, report).c_str(), stdout);
  std::fputs(sim.timers().table().c_str(), stdout);
  if (!out.empty()) {
    interop::write_dump_file(out, p, sim.config().box, sim.step_count());
    std::printf("wrote %s\n", out.c_str());
  }
  return res.is_static ? 0 : 3;
}

}  // namespace forceline::apps
