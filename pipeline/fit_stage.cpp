#include "pipeline/fit_stage.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "closure/problem.hpp"
#include "ensemble/state_file.hpp"
#include "io/atomic_write.hpp"
#include "pipeline/drift_expression.hpp"
#include "pipeline/geometry.hpp"
#include "pipeline/text.hpp"

namespace forceline::pipeline {

namespace {

using ensemble::reducers::DriftFit;
using nlohmann::json;

// The bins the fits read (--drift-range; the others stay in drift_fits.json's profile).
DriftProfile in_range(const DriftProfile& p, const std::optional<std::array<double, 2>>& range) {
  if (!range) return p;
  DriftProfile f;
  for (std::size_t q = 0; q < p.c.size(); ++q)
    if (p.c[q] >= (*range)[0] && p.c[q] <= (*range)[1]) {
      f.c.push_back(p.c[q]);
      f.u.push_back(p.u[q]);
    }
  return f;
}

// Every form of the geometry and the chosen one; false when the chosen one failed.
bool fit_forms(const FitInputs& in, const DriftProfile& fitted, FitResult& r) {
  std::vector<std::string> forms = ensemble::reducers::profile_forms(axisymmetric(in.experiment));
  if (in.experiment.geometry == ensemble::Geometry::pile) forms.push_back("cubic");
  if (std::find(forms.begin(), forms.end(), in.form) == forms.end()) forms.push_back(in.form);
  bool have_fit = false;
  for (const auto& f : forms) {
    if (f == "cubic") {  // fitted by the analysis on every bin (s = r / R_z needs the height)
      if (!in.analysis.cubic) {
        std::fprintf(stderr, "pipeline: [fit] cubic: not in %s (too few bins with walks)\n",
                     in.analysis_path.c_str());
        continue;
      }
      r.fits.push_back(*in.analysis.cubic);
    } else {
      try {
        r.fits.push_back(ensemble::reducers::fit_drift(f, fitted.c, fitted.u, r.R));
      } catch (const std::runtime_error& ex) {
        std::fprintf(stderr, "pipeline: [fit] %s: %s\n", f.c_str(), ex.what());
        continue;
      }
    }
    if (f == in.form) {
      r.chosen = r.fits.back();
      have_fit = true;
    }
  }
  return have_fit;
}

std::runtime_error no_fit(const FitInputs& in, const DriftProfile& fitted, const FitResult& r) {
  const auto with_walks =
      std::count_if(fitted.u.begin(), fitted.u.end(), [](double u) { return std::isfinite(u); });
  return std::runtime_error(
      "drift fit '" + in.form + "' failed: the drift profile in " + in.analysis_path + " has " +
      std::to_string(with_walks) + (with_walks == 1 ? " bin" : " bins") + " with walks (bin " +
      brief(in.bin) + " d_p over a half-width of " + brief(r.R) + " d_p" +
      (in.drift_range ? ", within --drift-range " + r.range_text : "") +
      ") and a fit needs 3 (cubic 4): rerun with a finer bin (--bin " + brief(0.5 * in.bin) + ")" +
      (in.drift_range ? ", a wider --drift-range" : "") + " or more realisations");
}

}  // namespace

DriftProfile fold_drift_profile(const std::vector<double>& c, const std::vector<double>& u,
                                bool axisym) {
  if (axisym) return {c, u};
  DriftProfile p;
  const std::size_t n = c.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (c[i] <= 0) continue;
    const std::size_t m = n - 1 - i;  // the mirror bin (the grid is symmetric about the axis)
    const bool a = std::isfinite(u[i]), b = std::isfinite(u[m]) && std::fabs(c[m] + c[i]) < 1e-9;
    if (!a && !b) continue;
    p.c.push_back(c[i]);
    p.u.push_back(a && b ? 0.5 * (u[i] - u[m]) : (a ? u[i] : -u[m]));
  }
  return p;
}

double fallback_diffusivity() {
  return closure::Problem{}.diffusivity(closure::Variables{});
}

FitResult fit_stage(const FitInputs& in) {
  FitResult r;
  r.profile = fold_drift_profile(in.analysis.u_profile_coordinate, in.analysis.u_profile,
                                 axisymmetric(in.experiment));
  const DriftProfile fitted = in_range(r.profile, in.drift_range);
  if (in.drift_range)
    r.range_text = brief((*in.drift_range)[0]) + " <= x <= " + brief((*in.drift_range)[1]);
  r.R = lateral_extent(in.experiment);
  if (!fit_forms(in, fitted, r)) throw no_fit(in, fitted, r);
  r.D = in.analysis.D_x;
  r.D_y = in.analysis.D_y;
  r.D_closure = r.D;
  if (!(r.D > 0) || !std::isfinite(r.D)) {
    r.D_closure = fallback_diffusivity();
    std::fprintf(stderr,
                 "pipeline: [fit] measured D = %g unusable; the closure takes the paper's %g\n",
                 r.D, r.D_closure);
  }
  std::printf("pipeline: [fit] u = %s (rms %.3g over %d points%s); D_x = %.3f\n",
              drift_expression(r.chosen).c_str(), r.chosen.rms, r.chosen.points,
              in.drift_range ? (" with " + r.range_text).c_str() : "", r.D);
  // what a fit whose b ran to the end of its range says, where it says it (stdout, summary.md)
  if (r.chosen.at_search_bound)
    r.bound_note = "b ran to the end of its search range (" + brief(r.chosen.search_lo) + ".." +
                   brief(r.chosen.search_hi) +
                   "): the form does not describe this profile, and its values between the last "
                   "bin and the wall are an extrapolation";
  if (!r.bound_note.empty()) std::printf("pipeline: [fit] warning: %s\n", r.bound_note.c_str());
  return r;
}

void write_drift_fits(const std::string& path, const FitResult& r, const std::string& form,
                      const std::optional<std::array<double, 2>>& drift_range) {
  json fj = json::object();
  for (const auto& f : r.fits) {
    fj[f.form] = {{"params", f.params}, {"rms", f.rms}, {"points", f.points}, {"scale_R", r.R}};
    if (f.search_hi > f.search_lo) {
      fj[f.form]["b_search_range"] = {f.search_lo, f.search_hi};
      fj[f.form]["b_at_search_bound"] = f.at_search_bound;
    }
  }
  const json prof_j = {{"coordinate", r.profile.c}, {"u", r.profile.u}};
  const json j = {{"chosen", form},
                  {"fit_range", drift_range ? json(*drift_range) : json(nullptr)},
                  {"fits", fj},
                  {"profile", prof_j},
                  {"D_x", r.D},
                  {"D_y", r.D_y},
                  {"forms",
                   "linear: a x; sinh: A sinh(b x); power: A (x/R)^b; exponential: A + B exp(b x); "
                   "exponential_axis: a x + B (exp(b x) - 1); "
                   "cubic: a s + b s^2 + c s^3, s = x / R_z (fitted on every bin)"}};
  io::write_text_atomically(path, j.dump(1) + "\n");
}

}  // namespace forceline::pipeline
