// forceline measure: the measures `forceline deposit` prints (packing fraction, coordination
// with and without rattlers, angle of repose), for a state read from a LAMMPS dump, so that
// a LAMMPS run of the same experiment (scripts/lammps_pile.py) is measured the same way.
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/cli.hpp"
#include "apps/verbs.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/measures.hpp"
#include "ensemble/state_file.hpp"
#include "interop/dump_simulation.hpp"

namespace forceline::apps {

namespace {
const char* kHelp =
    R"(usage: forceline measure DUMP|STATE.h5 --experiment EXPERIMENT.json
                         [--frozen-types T[,T...]] [--lammps-log LOG]

Reads the last frame of the LAMMPS dump DUMP (forceline's own dumps too), or a forceline
state file (state.h5, snapshot_SSSS.h5, with its frozen grains), rebuilds the experiment's
model around its particles (atoms of the frozen types, default 2, are the bumpy base and
walls), records the contact network and prints N, the packing fraction, the mean
coordination number with and without rattlers and, for piles, the angle of repose, as
`forceline deposit` does, so that both codes' packings are measured by one rule. With
--lammps-log, also the steps and the wall time of the run (the sum of LAMMPS' "Loop time"
lines); for a state file, the steps and wall time it records.
)";

std::vector<int> parse_types(const std::string& s) {
  std::vector<int> t;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    const int v = std::stoi(item, &used);
    if (used != item.size() || v < 1)
      throw std::invalid_argument("--frozen-types: bad type '" + item + "'");
    t.push_back(v);
  }
  if (t.empty()) throw std::invalid_argument("--frozen-types needs at least one type");
  return t;
}

bool is_hdf5(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {};
  in.read(sig, sizeof sig);
  return in.gcount() == 8 && std::string(sig, 8) == "\x89HDF\r\n\x1a\n";
}

struct LoopTotals {
  double seconds = 0;
  long long steps = 0;
  int runs = 0;
};

// "Loop time of T on P procs for N steps with A atoms", one line per run command.
LoopTotals read_loop_times(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open LAMMPS log");
  LoopTotals t;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("Loop time of ", 0) != 0) continue;
    double sec = 0;
    int procs = 0;
    long long steps = 0;
    if (std::sscanf(line.c_str(), "Loop time of %lf on %d procs for %lld steps", &sec, &procs,
                    &steps) == 3) {
      t.seconds += sec;
      t.steps += steps;
      ++t.runs;
    }
  }
  return t;
}
}  // namespace

int verb_measure(const Args& args) {
  std::string dump, experiment, log;
  std::vector<int> frozen{2};
  ArgCursor c(args, "measure");
  while (c.next()) {
    if (c.help()) {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (c.is("--experiment")) {
      experiment = c.value();
    } else if (c.is("--frozen-types")) {
      frozen = parse_types(c.value());
    } else if (c.is("--lammps-log")) {
      log = c.value();
    } else if (c.positional()) {
      c.single(dump, "DUMP");
    } else {
      c.unknown();
    }
  }
  if (dump.empty()) throw c.missing("DUMP");
  if (experiment.empty()) throw c.missing("--experiment EXPERIMENT.json");
  const ensemble::Experiment e = ensemble::read_experiment(experiment);
  std::int64_t step = 0;
  const bool state_file = is_hdf5(dump);
  ensemble::ParticleState st;
  if (state_file) {
    st = ensemble::read_state(dump);
    step = st.step;
  }
  core::Simulation sim = state_file ? core::Simulation(e.model, st.particles)
                                    : interop::simulation_from_dump(e, dump, frozen, &step);
  const auto report = ensemble::measure_packing(e, sim);
  const double ke = report.mobile ? sim.kinetic_energy() / static_cast<double>(report.mobile) : 0.0;
  std::printf("%s measured with experiment %s (%s step %lld)\n", dump.c_str(), e.name.c_str(),
              state_file ? "state" : "dump", static_cast<long long>(step));
  std::printf("N retained %zu (frozen %zu), kinetic energy per mobile grain %.3e\n", report.mobile,
              report.frozen, ke);
  if (!log.empty()) {
    const auto t = read_loop_times(log);
    std::printf("LAMMPS log %s: %d runs, steps %lld, wall %.1f s (sum of Loop times)\n",
                log.c_str(), t.runs, t.steps, t.seconds);
  }
  if (state_file && st.kind == "state")
    std::printf("forceline state: %s at t = %.2f, steps %lld, wall %.1f s\n",
                st.is_static ? "static" : "NOT static", st.time,
                static_cast<long long>(st.record.steps), st.record.wall_seconds);
  std::fputs(ensemble::format_packing(e, report).c_str(), stdout);
  return 0;
}

}  // namespace forceline::apps
