#include "pipeline/closure_stage.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "closure/output.hpp"
#include "closure/solver.hpp"
#include "ensemble/state_file.hpp"
#include "io/atomic_write.hpp"
#include "pipeline/closure_config.hpp"
#include "pipeline/observations.hpp"

namespace forceline::pipeline {

namespace fs = std::filesystem;

BuiltClosure build_closure(const ensemble::Experiment& e, const SurfaceResult& s,
                           const ensemble::reducers::DriftFit& fit, double D, double wall_alpha,
                           const std::string& config_path) {
  BuiltClosure b;
  b.text = closure::to_json(closure_config(e, s, fit, D, wall_alpha)).dump(1) + "\n";
  // read back as `forceline closure` reads the file: the configuration solved is the file's
  b.config = closure::parse_config(b.text, config_path);
  return b;
}

std::map<std::string, L2> compare_walks(const std::vector<closure::Observation>& rw,
                                        const std::vector<closure::Observation>& dem) {
  std::map<std::string, L2> out;
  for (const auto& r : rw)
    for (const auto& d : dem)
      if (d.quantity == r.quantity && d.coordinate == r.coordinate &&
          std::any_of(d.value.begin(), d.value.end(), [](double v) { return v != 0; })) {
        const auto [l2, rms] = l2_between(r, d);
        out[r.quantity] = {l2, rms};
      }
  return out;
}

namespace {

void print_comparison(const ClosureResult& r) {
  const auto& sol = r.solution;
  std::printf("pipeline: [closure] weight %.6g = base %.6g + walls %.6g; balance %.1e\n",
              sol.weight, sol.base_load, sol.wall_load_left + sol.wall_load_right,
              sol.balance_error());
  for (const auto& row : r.rows_dem)
    if (row.points > 0)
      std::printf("pipeline: [closure] vs DEM %-14s L2 %.4g (rms DEM %.4g, %zu points)\n",
                  row.quantity.c_str(), row.l2, row.rms_measured, row.points);
  for (const auto& [q, v] : r.rw_vs_dem)
    std::printf("pipeline: [random walks] vs DEM %-14s L2 %.4g (rms DEM %.4g)\n", q.c_str(), v.l2,
                v.rms_dem);
}

}  // namespace

ClosureResult closure_stage(const ClosureInputs& in, Stamps& stamps) {
  const auto& e = in.experiment;
  const fs::path cdir = fs::path(in.dir) / "closure";
  fs::create_directories(cdir);
  const std::string cfg_path = (cdir / "closure.json").string();
  ClosureResult r;
  r.wall = wall_condition_for(e, in.fit.chosen, in.wall_alpha_override);
  if (e.geometry != ensemble::Geometry::pile)
    std::printf("pipeline: [fit] closure wall condition alpha = %g: %s\n", r.wall.alpha,
                r.wall.reason.c_str());
  const BuiltClosure built =
      build_closure(e, in.surface, in.fit.chosen, in.fit.D_closure, r.wall.alpha, cfg_path);
  r.config = built.config;
  r.solution = closure::solve(r.config.problem);
  r.fingerprint = hex(fnv1a(built.text));
  if (!stamps.matches("closure", r.fingerprint, {cfg_path, (cdir / "closure.h5").string()})) {
    io::write_text_atomically(cfg_path, built.text);
    closure::write_outputs(r.solution, r.config, cdir.string(),
                           "forceline pipeline " + in.experiment_path);
    stamps.record("closure", r.fingerprint, r.solution.solve_seconds);
  }
  const auto dem = observations(in.analysis.dem);
  const auto rw = observations(in.analysis.random_walks);
  const double depth = r.config.problem.geometry.depth;
  r.rows_dem = closure::compare(r.solution, depth, dem);
  r.rows_rw = closure::compare(r.solution, depth, rw);
  io::write_text_atomically((cdir / "compare_dem.csv").string(),
                            closure::comparison_csv(r.rows_dem));
  io::write_text_atomically((cdir / "compare_rw.csv").string(), closure::comparison_csv(r.rows_rw));
  r.rw_vs_dem = compare_walks(rw, dem);
  print_comparison(r);
  return r;
}

}  // namespace forceline::pipeline
