// forceline pipeline EXPERIMENT.json --out DIR: run -> analyse -> fit -> closure -> figures
// -> summary, each stage skipped when its inputs are unchanged. Thin: parses the options.
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "apps/cli.hpp"
#include "apps/verbs.hpp"
#include "pipeline/pipeline.hpp"

#ifndef FORCELINE_SOURCE_DIR
#define FORCELINE_SOURCE_DIR "."
#endif

namespace forceline::apps {

namespace {
const char* kHelp = R"(usage: forceline pipeline EXPERIMENT.json --out DIR [options]

The user's main job in one command: runs the ensemble (resumable: rerun the same command
after a crash), analyses its static states (force lines from normal and from total forces,
random walks, tractions, drift, diffusivity), fits the drift to the geometry's form of the
paper (eqs. 2.7-2.9), builds and solves the closure (eqs. 2.4-2.6) on the measured free
surface with the measured D and weight density, compares closure and random walks with the
DEM tractions, draws the figures and writes DIR/summary.md. A stage whose inputs have not
changed since it last ran is skipped (DIR/pipeline.json). docs/PIPELINE.md has the details.

  --realisations N    ensemble size (default 1, or what DIR holds)
  --threads T         total threads (default OMP_NUM_THREADS or all cores)
  --drift-form F      linear | sinh | power | exponential | exponential_axis | cubic
                      (default: funnel pile power, rained pile cubic, bumpy silo sinh,
                      smooth silo linear, cylindrical silo exponential)
  --drift-range LO:HI fit the drift on the bins with LO <= x <= HI only (x: distance from
                      the axis or centre line), e.g. to leave out the bin at a flat wall,
                      where the walks point inwards for want of grains beyond it
  --wall-alpha A      the closure's alpha at silo walls (eq. 2.6; default: -1 frictionless,
                      0 frictional, -1 where the fitted drift points away from the wall)
  --bin B             analysis bin size, d_p (default 2)
  --walks N           Monte-Carlo walks per start particle (default 20)
  --seed S            seed of the walks (default 1)
  --allow-not-static  analyse the not static states too (time limit, stalled deposition)
  --max-time T        the run's time limit instead of the experiment's; realisations
                      that ended not static at an earlier one go on (forceline run --help)
  --stop-energy E     total | translational: the run's static test instead of the
                      experiment's stop.energy (forceline run --help)
  --no-figures        skip the plotting script (python3 with matplotlib and h5py)
  --no-run            run no realisation: analyse those DIR holds finished (while the
                      others still run, e.g. as shards); DIR/summary.json is rewritten

Exit status: 0 done; 3 some realisations were not static or not finished (left out);
4 figures failed; 1 error; 130/143 interrupted (checkpoints written).
)";
}  // namespace

int verb_pipeline(const Args& args) {
  pipeline::PipelineOptions o;
  ArgCursor c(args, "pipeline");
  while (c.next()) {
    if (c.help()) {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (run_option(c, o.ensemble)) {  // as forceline run takes them (apps/cli.hpp)
    } else if (c.is("--drift-form")) {
      o.drift_form = c.value();
    } else if (c.is("--drift-range")) {
      const std::string v = c.value();
      const auto colon = v.find(':');
      if (colon == std::string::npos)
        throw std::invalid_argument("--drift-range: expected LO:HI, got '" + v + "'");
      o.drift_range = std::array<double, 2>{parse_number("--drift-range", v.substr(0, colon)),
                                            parse_number("--drift-range", v.substr(colon + 1))};
    } else if (c.is("--wall-alpha")) {
      o.wall_alpha = c.number();  // finite: parse_number rejects inf and nan
    } else if (c.is("--bin")) {
      o.analysis.bin = c.number();
      if (!(o.analysis.bin > 0)) throw std::invalid_argument("--bin must be > 0");
    } else if (c.is("--walks")) {
      o.analysis.walks_per_start =
          static_cast<int>(c.integer(2));  // the diffusivity needs a spread
    } else if (c.is("--seed")) {
      o.analysis.seed = static_cast<std::uint64_t>(c.integer(0, kMaxSeed));
    } else if (c.is("--allow-not-static")) {
      o.analysis.allow_not_static = true;
    } else if (c.is("--no-figures")) {
      o.figures = false;
    } else if (c.is("--no-run")) {
      o.run = false;
    } else if (c.positional()) {
      c.single(o.ensemble.experiment, "EXPERIMENT.json");
    } else {
      c.unknown();
    }
  }
  if (o.ensemble.experiment.empty()) throw c.missing("EXPERIMENT.json");
  if (o.ensemble.out.empty()) throw c.missing("--out DIR");
  // plot_pipeline.py: FORCELINE_SCRIPTS, else the source tree's scripts/
  const char* scripts = std::getenv("FORCELINE_SCRIPTS");
  o.scripts_dir = scripts ? scripts : std::string(FORCELINE_SOURCE_DIR) + "/scripts";
  o.ensemble.stop = install_interrupt_handler();
  const int code = pipeline::run_pipeline(o);
  if (interrupt_signal() != 0) return 128 + interrupt_signal();
  return code;
}

}  // namespace forceline::apps
