#include "pipeline/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <stdexcept>

#include "ensemble/reducers/analysis_file.hpp"
#include "ensemble/reducers/drift_fits.hpp"
#include "pipeline/analyse_stage.hpp"
#include "pipeline/closure_stage.hpp"
#include "pipeline/figures_stage.hpp"
#include "pipeline/fit_stage.hpp"
#include "pipeline/geometry.hpp"
#include "pipeline/run_stage.hpp"
#include "pipeline/summary_stage.hpp"
#include "pipeline/surface_stage.hpp"
#include "pipeline/text.hpp"

namespace forceline::pipeline {

namespace fs = std::filesystem;

std::string checked_drift_form(const PipelineOptions& o, const ensemble::Experiment& e) {
  const std::string form = o.drift_form.empty() ? drift_form_for(e) : o.drift_form;
  const auto& known = ensemble::reducers::drift_forms();
  if (std::find(known.begin(), known.end(), form) == known.end())
    throw std::invalid_argument("--drift-form: expected one of " +
                                ensemble::reducers::drift_forms_text() + ", got '" + form + "'");
  if (form == "cubic" && e.geometry != ensemble::Geometry::pile)
    throw std::invalid_argument("--drift-form cubic (eq. 2.7b, s = r / R_z) is for piles only");
  if (o.drift_range && form == "cubic")
    throw std::invalid_argument(
        "--drift-range does not apply to --drift-form cubic, which the analysis fits on every "
        "bin");
  if (o.drift_range && !((*o.drift_range)[0] >= 0 && (*o.drift_range)[1] > (*o.drift_range)[0]))
    throw std::invalid_argument("--drift-range LO:HI needs 0 <= LO < HI, got " +
                                brief((*o.drift_range)[0]) + ":" + brief((*o.drift_range)[1]));
  return form;
}

namespace {

RunInputs run_inputs(const PipelineOptions& o) {
  RunInputs in;
  in.ensemble = o.ensemble;
  in.run = o.run;
  in.allow_not_static = o.analysis.allow_not_static;
  return in;
}

}  // namespace

int run_pipeline(const PipelineOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  // everything that can be rejected is checked before the run writes anything
  const ensemble::Experiment e = ensemble::read_experiment(o.ensemble.experiment);
  const std::string form = checked_drift_form(o, e);
  const std::string plot_script = o.scripts_dir + "/plot_pipeline.py";
  if (o.figures && !fs::exists(plot_script))
    throw std::runtime_error(plot_script +
                             ": not found (set FORCELINE_SCRIPTS to forceline's scripts/ folder, "
                             "or pass --no-figures)");
  const fs::path dir(o.ensemble.out);

  const RunResult run = run_stage(run_inputs(o));
  if (run.exit_code >= 0) return run.exit_code;
  Stamps stamps(o.ensemble.out);
  const AnalyseResult an =
      analyse_stage({e, run.states, o.ensemble.out, o.analysis, run.states_text}, stamps);
  // surface, fit, closure: cheap, always recomputed (the closure's outputs only rewritten
  // when its config changes)
  const SurfaceResult surf = measure_surface(e, run.states);
  write_free_surface((dir / "free_surface.csv").string(), surf);
  const ensemble::reducers::AnalysisFile af = ensemble::reducers::read_analysis(an.analysis);
  const FitResult fit = fit_stage({e, af, an.analysis, form, o.drift_range, o.analysis.bin});
  write_drift_fits((dir / "drift_fits.json").string(), fit, form, o.drift_range);
  const ClosureResult cl = closure_stage(
      {e, surf, fit, af, o.wall_alpha, o.ensemble.out, o.ensemble.experiment}, stamps);

  int code = run.not_static > 0 || run.not_finished > 0 ? 3 : 0;
  FiguresResult figs;
  if (o.figures) {
    figs = figures_stage({o.ensemble.out, plot_script, an.analysis, an.analysis_total,
                          an.fingerprint, cl.fingerprint},
                         stamps);
    if (figs.failed) code = 4;
  }
  const RunStatistics stats = read_run_statistics(o.ensemble.out, o.analysis.allow_not_static);
  summary_stage({o.ensemble.experiment, o.ensemble.out, e, run, surf, form, o.drift_range, fit, cl,
                 af, stats, figs.figures, t_start});
  return code;
}

}  // namespace forceline::pipeline
