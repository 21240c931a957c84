#include "pipeline/summary_stage.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "ensemble/state_file.hpp"
#include "io/atomic_write.hpp"
#include "pipeline/drift_expression.hpp"
#include "pipeline/fingerprints.hpp"
#include "pipeline/geometry.hpp"
#include "pipeline/text.hpp"

namespace forceline::pipeline {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

double worst(const std::vector<double>& v) {
  double w = 0;
  for (double x : v) w = std::max(w, std::fabs(x));
  return w;
}

json mean_se_json(const std::vector<double>& v) {
  return {mean_se(v).first, mean_se(v).second};
}

std::string static_tests_text(const std::map<std::string, std::vector<long long>>& tests) {
  std::string t;
  for (const auto& [test, ks] : tests) {
    t += (t.empty() ? "" : "; ") + test + ": realisation" + (ks.size() > 1 ? "s " : " ");
    for (std::size_t q = 0; q < ks.size(); ++q) t += (q ? ", " : "") + std::to_string(ks[q]);
  }
  return t;
}

// One parenthesis naming whatever was left out.
std::string realisations_row(const RunResult& run) {
  std::vector<std::string> left_out;
  if (run.not_static) left_out.push_back(std::to_string(run.not_static) + " not static");
  if (run.not_finished) left_out.push_back(std::to_string(run.not_finished) + " not finished");
  std::string s = "| realisations analysed | " + run.states_text;
  for (std::size_t k = 0; k < left_out.size(); ++k) s += (k == 0 ? " (" : " and ") + left_out[k];
  if (!left_out.empty())
    s += std::string(", left out") +
         (run.not_finished ? ": `--no-run`, the ensemble still incomplete" : "") + ")";
  return s + " |\n";
}

}  // namespace

RunStatistics read_run_statistics(const std::string& dir, bool allow_not_static) {
  RunStatistics s;
  const fs::path summary = fs::path(dir) / "summary.json";
  json run_summary = json::object();
  if (fs::exists(summary)) run_summary = json::parse(text_of(summary.string()));
  if (run_summary.contains("per_realisation"))
    for (const auto& pr : run_summary["per_realisation"]) {
      if (!pr.value("is_static", false) && !allow_not_static) continue;
      auto get = [&](const char* k) {
        return pr.contains(k) && pr[k].is_number() ? pr[k].get<double>() : NAN;
      };
      s.packing_fraction.push_back(get("packing_fraction"));
      s.coordination.push_back(get("coordination"));
      s.coordination_no_rattlers.push_back(get("coordination_no_rattlers"));
      s.angle.push_back(get("angle_of_repose"));
      s.wall_seconds.push_back(get("wall_seconds"));
      s.particles.push_back(get("particles"));
    }
  for (double w : s.wall_seconds)
    if (std::isfinite(w)) s.wall_total += w;
  return s;
}

std::map<std::string, std::vector<long long>> static_tests(const ensemble::Experiment& e,
                                                           const RunResult& run) {
  std::map<std::string, std::vector<long long>> tests;
  for (const auto& st : run.states) {
    const auto& h = run.headers.at(st);
    const auto& q = h.record;
    std::string test = q.static_energy.empty()
                           ? ensemble::static_energy_name(e.file_translational_only)
                           : q.static_energy;
    if (q.static_energy_since > 0) test += " from t = " + brief(q.static_energy_since);
    if (!h.is_static) test = "not static under the " + test + " test (--allow-not-static)";
    tests[test].push_back(h.provenance.realisation);
  }
  return tests;
}

json rows_json(const std::vector<closure::ComparisonRow>& rows) {
  json a = json::array();
  for (const auto& r : rows)
    a.push_back(
        {{"quantity", r.quantity},
         {"points", r.points},
         {"skipped", r.skipped},
         {"l2", r.l2},
         {"max_abs", r.max_abs},
         {"rms_measured", r.rms_measured},
         {"chi2_per_point", std::isfinite(r.chi2_per_point) ? json(r.chi2_per_point) : json()},
         {"chi2_points", r.chi2_points}});
  return a;
}

json summary_json(const SummaryInputs& in) {
  const auto& e = in.experiment;
  const auto& st = in.statistics;
  json rw_vs_dem = json::object();
  for (const auto& [q, v] : in.closure.rw_vs_dem)
    rw_vs_dem[q] = {{"l2", v.l2}, {"rms_dem", v.rms_dem}};
  json pj = {{"experiment", e.name},
             {"geometry", ensemble::to_string(e.geometry)},
             {"dimension", e.planar ? 2 : 3},
             {"scale", e.scale},
             {"realisations_analysed", in.run.states.size()},
             {"realisations_not_static", in.run.not_static},
             {"realisations_not_finished", in.run.not_finished},
             {"particles", mean_se(st.particles).first},
             {"packing_fraction", mean_se_json(st.packing_fraction)},
             {"coordination", mean_se_json(st.coordination)},
             {"coordination_no_rattlers", mean_se_json(st.coordination_no_rattlers)},
             {"rho_g", in.surface.rho_g},
             {"weight", in.surface.weight},
             {"static_tests", static_tests(e, in.run)},
             {"drift_form", in.form},
             {"drift_params", in.fit.chosen.params},
             {"drift_fit_range", in.drift_range ? json(*in.drift_range) : json(nullptr)},
             {"drift_rms", in.fit.chosen.rms},
             {"D_x", in.fit.D},
             {"D_y", in.fit.D_y},
             {"closure_vs_dem", rows_json(in.closure.rows_dem)},
             {"closure_vs_rw", rows_json(in.closure.rows_rw)},
             {"rw_vs_dem", rw_vs_dem},
             {"dem_weight_balance_worst", worst(in.analysis.dem_error)},
             {"residual_acceleration_fraction_worst", worst(in.analysis.residual_fraction)},
             {"walk_conservation_worst", worst(in.analysis.walk_conservation)},
             {"closure_weight_balance", in.closure.solution.balance_error()},
             {"realisation_wall_seconds", st.wall_total},
             {"figures", in.figures}};
  if (e.geometry == ensemble::Geometry::pile) {
    pj["angle_of_repose"] = mean_se_json(st.angle);
    pj["pile_kind"] = funnel_pile(e) ? "funnel" : "rained";
  } else {
    pj["wall_alpha"] = in.closure.wall.alpha;
    pj["wall_alpha_reason"] = in.closure.wall.reason;
  }
  return pj;
}

namespace {

// The table of the ensemble, the fit and the balances.
void quantities_table(std::ostringstream& md, const SummaryInputs& in) {
  const auto& e = in.experiment;
  const auto& st = in.statistics;
  const auto& fit = in.fit;
  const auto& wall = in.closure.wall;
  md << "| quantity | value |\n|---|---|\n";
  md << realisations_row(in.run);
  md << "| static test: kinetic energy per grain below " << brief(e.static_threshold) << " for "
     << brief(e.static_window) << " time units | " << static_tests_text(static_tests(e, in.run))
     << " |\n";
  md << "| grains per realisation (mean) | " << fixed(mean_se(st.particles).first, 0) << " |\n";
  md << "| packing fraction (probe, mean ± s.e.) | " << pm(mean_se(st.packing_fraction), 4)
     << " |\n";
  md << "| coordination number | " << pm(mean_se(st.coordination)) << " |\n";
  md << "| coordination without rattlers | " << pm(mean_se(st.coordination_no_rattlers)) << " |\n";
  if (e.geometry == ensemble::Geometry::pile)
    md << "| angle of repose (deg), " << (funnel_pile(e) ? "funnel" : "rained") << " pile | "
       << pm(mean_se(st.angle), 2) << " (paper, R = 90: " << (funnel_pile(e) ? "19.9" : "17.3")
       << ") |\n";
  md << "| weight of the grains (mean) | " << fixed(in.surface.weight, 1) << " m_p g |\n";
  md << "| rho g for the closure (weight / volume under the mean surface) | "
     << fixed(in.surface.rho_g, 4) << " |\n";
  md << "| drift fit (" << in.form << ") | u = " << drift_expression(fit.chosen)
     << " (rms residual " << sci(fit.chosen.rms) << ", " << fit.chosen.points << " points"
     << (in.drift_range ? " with " + fit.range_text + " (--drift-range)" : "") << ")"
     << (fit.bound_note.empty() ? "" : "; warning: " + fit.bound_note) << " |\n";
  if (e.geometry != ensemble::Geometry::pile)
    md << "| closure wall condition (eq. 2.6) | alpha = " << wall.alpha << ": " << wall.reason
       << " |\n";
  md << "| diffusivity D_x | " << fixed(fit.D, 3) << " d_p"
     << (fit.D_closure != fit.D ? " (closure used " + brief(fit.D_closure) + ")" : "") << " |\n";
  if (!e.planar) md << "| diffusivity D_y | " << fixed(fit.D_y, 3) << " d_p |\n";
  md << "| DEM weight balance, worst relative error | " << sci(worst(in.analysis.dem_error))
     << " |\n";
  md << "| max abs(sum m a_z) / weight | " << sci(worst(in.analysis.residual_fraction)) << " |\n";
  md << "| random-walk weight conservation, worst | " << sci(worst(in.analysis.walk_conservation))
     << " |\n";
  md << "| closure weight balance | " << sci(in.closure.solution.balance_error()) << " |\n";
  md << "| DEM wall time (sum over realisations) | " << fixed(st.wall_total, 1) << " s |\n";
  md << "| pipeline wall time (this invocation) | " << fixed(seconds_since(in.start), 1)
     << " s |\n\n";
}

void comparison_table(std::ostringstream& md, const ClosureResult& c) {
  md << "## Closure and random walks against the DEM\n\n";
  md << "L2 = sqrt(mean((model - DEM)^2)) at the DEM's bins; rms DEM sets the scale.\n\n";
  md << "| quantity | closure vs DEM L2 | random walks vs DEM L2 | closure vs random walks L2 | "
        "rms DEM | points |\n";
  md << "|---|---|---|---|---|---|\n";
  for (const auto& r : c.rows_dem) {
    if (r.points == 0) continue;  // e.g. wall shear of a pile
    std::string rw = "-", crw = "-";
    if (const auto it = c.rw_vs_dem.find(r.quantity); it != c.rw_vs_dem.end())
      rw = sci(it->second.l2);
    for (const auto& q : c.rows_rw)
      if (q.quantity == r.quantity) crw = sci(q.l2);
    md << "| " << r.quantity << " | " << sci(r.l2) << " | " << rw << " | " << crw << " | "
       << sci(r.rms_measured) << " | " << r.points << " |\n";
  }
}

}  // namespace

std::string summary_markdown(const SummaryInputs& in) {
  const auto& e = in.experiment;
  std::ostringstream md;
  md << "# " << e.name << ": forceline pipeline summary\n\n";
  md << "Experiment `" << in.experiment_path << "` (" << ensemble::to_string(e.geometry) << ", "
     << (e.planar ? "2-D" : "3-D") << ", geometric scale " << fixed(e.scale, 4)
     << " of the paper's case); " << ensemble::code_version()
     << ". Units: d_p, m_p g, stresses m_p g / d_p^2" << (e.planar ? " per unit thickness d_p" : "")
     << ".\n\n";
  quantities_table(md, in);
  comparison_table(md, in.closure);
  md << "\n## Figures\n\n";
  if (in.figures.empty()) md << "(none made)\n";
  for (const auto& f : in.figures) md << "![" << f << "](figures/" << f << ")\n\n";
  md << "## Files\n\n"
        "- `analysis.h5`, `analysis_*.csv`: the reducers' output (docs/FORMATS.md); "
        "`analysis_total.h5`: the same with force lines from total forces\n"
        "- `drift_fits.json`: the folded drift profile and every fit; `free_surface.csv`\n"
        "- `closure/closure.json` (rerun with `forceline closure`), `closure/closure*.csv|h5`, "
        "`closure/compare_dem.csv`, `closure/compare_rw.csv`\n"
        "- `pipeline_summary.json`: the numbers above; `pipeline.json`: stage fingerprints\n";
  return md.str();
}

void summary_stage(const SummaryInputs& in) {
  const fs::path dir(in.out);
  io::write_text_atomically((dir / "pipeline_summary.json").string(),
                            summary_json(in).dump(1) + "\n");
  io::write_text_atomically((dir / "summary.md").string(), summary_markdown(in));
  std::printf("pipeline: done in %.1f s: %s/summary.md, figures in %s/\n", seconds_since(in.start),
              in.out.c_str(), (dir / "figures").string().c_str());
}

}  // namespace forceline::pipeline
