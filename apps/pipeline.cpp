// forceline pipeline: run -> analyse -> surface -> fit -> closure -> figures -> summary, each
// stage skipped when the fingerprint of its inputs matches the one recorded when it last
// ran (DIR/pipeline.json). See apps/pipeline.hpp and docs/PIPELINE.md.
#include "apps/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "closure/comparison.hpp"
#include "closure/config.hpp"
#include "closure/expression.hpp"
#include "closure/output.hpp"
#include "closure/solver.hpp"
#include "ensemble/ensemble_runner.hpp"
#include "ensemble/hdf5_file.hpp"
#include "ensemble/measures.hpp"
#include "ensemble/reducers/drift_fits.hpp"
#include "ensemble/state_file.hpp"

#ifndef FORCELINE_SOURCE_DIR
#define FORCELINE_SOURCE_DIR "."
#endif

namespace forceline::apps {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ensemble::reducers::DriftFit;

// ---- fingerprints of stage inputs --------------------------------------------------------

std::uint64_t fnv1a(const std::string& s, std::uint64_t h = 1469598103934665603ull) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string hex(std::uint64_t h) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

// Name (relative to DIR, so that DIR may be named either way or moved), size and
// modification time of each file: a file rewritten (a realisation redone, an analysis with
// other settings) changes it.
std::string files_fingerprint(const std::vector<std::string>& paths, const fs::path& dir) {
  std::uint64_t h = fnv1a("files");
  for (const auto& p : paths) {
    std::error_code ec;
    const auto size = fs::file_size(p, ec);
    const auto mtime = fs::last_write_time(p, ec).time_since_epoch().count();
    const std::string name = fs::path(p).lexically_relative(dir).generic_string();
    h = fnv1a(name + "|" + std::to_string(ec ? 0 : size) + "|" + std::to_string(mtime), h);
  }
  return hex(h);
}

std::string text_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Stamps {
  std::string path;
  json j = json::object();
  explicit Stamps(const std::string& dir) : path((fs::path(dir) / "pipeline.json").string()) {
    if (!fs::exists(path)) return;
    try {
      j = json::parse(text_of(path));
    } catch (const std::exception&) {
      std::fprintf(stderr, "pipeline: %s unreadable, every stage runs again\n", path.c_str());
      j = json::object();
    }
  }
  bool matches(const std::string& stage, const std::string& fp,
               const std::vector<std::string>& outputs) const {
    if (!j.contains(stage) || j[stage].value("inputs", "") != fp) return false;
    return std::all_of(outputs.begin(), outputs.end(), [](const std::string& o) { return fs::exists(o); });
  }
  void record(const std::string& stage, const std::string& fp, double seconds) {
    j[stage] = {{"inputs", fp}, {"seconds", seconds}};
    ensemble::write_text_atomically(path, j.dump(1) + "\n");
  }
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

// shortest readable form, for messages (%g: "4", "0.5", "12.5")
std::string brief(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%g", x);
  return b;
}

std::string fixed(double x, int digits = 3) {
  if (!std::isfinite(x)) return "-";
  char b[40];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}

std::string sci(double x) {
  if (!std::isfinite(x)) return "-";
  char b[40];
  std::snprintf(b, sizeof b, "%.2e", x);
  return b;
}

// ---- what the geometry is -----------------------------------------------------------------

bool axisymmetric(const ensemble::Experiment& e) {
  return (e.geometry == ensemble::Geometry::pile && !e.planar) ||
         e.geometry == ensemble::Geometry::cylindrical_silo;
}

// A cylindrical silo's own wall: the cylinder without a lower end (a lifted tube has one).
const core::Wall* outer_cylinder(const ensemble::Experiment& e) {
  for (const auto& w : e.model.walls)
    if (w.kind == core::WallKind::cylinder && !std::isfinite(w.zlo)) return &w;
  return nullptr;
}

// Lateral extent: the deletion radius of a pile, the side walls' inner planes of a silo, the
// outer cylinder of a cylindrical silo.
double lateral_extent(const ensemble::Experiment& e) {
  if (e.deletion && e.deletion->radial) return e.deletion->radius;
  if (!e.side_walls.empty()) return std::fabs(e.side_walls.front().inner - e.axis_x);
  if (const auto* c = outer_cylinder(e)) return c->radius;
  for (const auto& w : e.model.walls)
    if (w.kind == core::WallKind::plane && w.axis == 0) return std::fabs(w.position - e.axis_x);
  return 0.5 * e.model.box.length(0);
}

// A pile is "funnel" when the deposition region is narrow against the pile (R_d < R / 2).
bool funnel_pile(const ensemble::Experiment& e) {
  const auto& r = e.deposition.region;
  const double half = r.shape == core::RegionShape::cuboid ? 0.5 * (r.hi[0] - r.lo[0]) : r.r_out;
  return half < 0.5 * lateral_extent(e);
}

bool smooth_side_walls(const ensemble::Experiment& e) {
  if (!e.side_walls.empty()) return false;
  for (const auto& w : e.model.walls)
    if (w.kind == core::WallKind::plane && w.axis == 0 && w.mu == 0.0) return true;
  return false;
}

}  // namespace

// The paper's form of the drift for each geometry (eqs. 2.7-2.9).
std::string drift_form_for(const ensemble::Experiment& e) {
  if (e.geometry == ensemble::Geometry::pile)
    return funnel_pile(e) ? "power" : "cubic";  // eq. 2.7a, 2.7b
  if (e.geometry == ensemble::Geometry::cylindrical_silo) return "exponential";
  if (e.geometry == ensemble::Geometry::silo) return smooth_side_walls(e) ? "linear" : "sinh";
  return "linear";
}

namespace {

std::string drift_expression(const DriftFit& f) {
  const auto& p = f.params;
  if (f.form == "linear") return num(p[0]) + "*x";
  if (f.form == "sinh") return num(p[0]) + "*sinh(" + num(p[1]) + "*x)";
  if (f.form == "power") return num(p[0]) + "*(x/R)^" + num(p[1]);
  if (f.form == "exponential") return num(p[0]) + "+" + num(p[1]) + "*exp(" + num(p[2]) + "*x)";
  if (f.form == "exponential_axis")
    return num(p[0]) + "*x+" + num(p[1]) + "*(exp(" + num(p[2]) + "*x)-1)";
  if (f.form == "cubic") {  // s = x / Rz, Rz the closure's lateral extent at the depth (0 at
                            // the apex, where x = 0 too: the 1e-300 makes s = 0 there)
    const std::string s = "(x/(Rz+1e-300))";
    return num(p[0]) + "*" + s + "+" + num(p[1]) + "*" + s + "^2+" + num(p[2]) + "*" + s + "^3";
  }
  throw std::runtime_error("no closure expression for the drift form '" + f.form + "'");
}

// The closure's condition at a silo's side walls, eq. 2.6: alpha = -D dsigma_zz/dx / (u
// sigma_zz) there, so the wall carries sigma_xz = (1 + alpha) u sigma_zz. Frictionless walls:
// alpha = -1 (no shear). Frictional walls: the paper's alpha = 0 (no diffusive flux), unless
// the fitted drift at the wall points away from it: then alpha = 0 would have the wall pull
// the grains down (sigma_xz < 0), and alpha = -1, the least it can carry, is taken.
// `override_alpha` (finite: --wall-alpha) wins. Piles have no side walls: alpha is unused.
struct WallCondition {
  double alpha = 0;
  std::string reason;
};

WallCondition wall_condition_for(const ensemble::Experiment& e, const DriftFit& fit,
                                 double override_alpha) {
  WallCondition w;
  if (e.geometry == ensemble::Geometry::pile) {
    w.reason = "a pile: no side walls";
    return w;
  }
  if (std::isfinite(override_alpha)) {
    w.alpha = override_alpha;
    w.reason = "given (--wall-alpha)";
    return w;
  }
  bool frictionless = false;
  if (e.geometry == ensemble::Geometry::cylindrical_silo) {
    const auto* c = outer_cylinder(e);
    frictionless = c && c->mu == 0.0;
  } else {
    frictionless = smooth_side_walls(e);
  }
  if (frictionless) {
    w.alpha = -1;
    w.reason = "frictionless walls: no shear";
    return w;
  }
  // the drift at the wall as the closure will read it: its own expression of the fit
  const double R = lateral_extent(e);
  closure::Variables at_wall;
  at_wall.x = at_wall.R = at_wall.Rz = R;
  const double u_wall = closure::Expression(drift_expression(fit))(at_wall);
  char b[320];
  if (u_wall >= 0) {
    w.alpha = 0;
    std::snprintf(b, sizeof b, "frictional walls: the paper's alpha = 0 (u at the wall %.3g)",
                  u_wall);
  } else {
    w.alpha = -1;
    std::snprintf(
        b, sizeof b,
        "frictional walls, but the fitted drift at the wall points away from it (u = "
        "%.3g): alpha = 0 would have the wall pull the grains down; alpha = -1, no shear, "
        "the least it can carry",
        u_wall);
  }
  w.reason = b;
  return w;
}

// ---- the surface stage: ensemble-mean free surface and the weight density --------------

struct SurfaceResult {
  std::vector<double> coord, height;  // mean free surface (bins of 1 d_p from the axis)
  double weight = 0;                  // mean weight of the mobile grains, m_p g
  double volume = 0;                  // under the closure's surface (3-D: whole; 2-D: per d_p)
  double rho_g = 0;                   // weight / volume
  double fill_height = 0;             // silos: mean surface height
};

// Integral of 2 pi r h(r) (axisymmetric) or 2 h(x) (symmetric Cartesian, both halves) over
// the piecewise-linear surface: Simpson per segment, exact for these quadratics.
double volume_under(const std::vector<double>& x, const std::vector<double>& h, bool axisym) {
  double v = 0;
  auto f = [&](double r, double hh) { return axisym ? 2 * M_PI * r * hh : 2 * hh; };
  for (std::size_t k = 0; k + 1 < x.size(); ++k) {
    const double a = x[k], b = x[k + 1], m = 0.5 * (a + b), hm = 0.5 * (h[k] + h[k + 1]);
    v += (b - a) / 6 * (f(a, h[k]) + 4 * f(m, hm) + f(b, h[k + 1]));
  }
  return v;
}

// The surface as the closure takes it: x from 0 (the axis) to the rim, heights made strictly
// monotone (decreasing for a pile, increasing for an inward silo) by at most 1e-3 d_p per
// point where the measured surface is flat or noisy.
void closure_surface(const SurfaceResult& s, double R, bool decreasing, std::vector<double>& x,
                     std::vector<double>& h) {
  x = {0.0};
  h = {s.height.front()};
  for (std::size_t k = 0; k < s.coord.size(); ++k) {
    if (s.coord[k] <= 0 || s.coord[k] >= R) continue;
    x.push_back(s.coord[k]);
    h.push_back(s.height[k]);
  }
  x.push_back(R);
  h.push_back(s.height.back());
  for (std::size_t k = 1; k < h.size(); ++k)
    h[k] = decreasing ? std::min(h[k], h[k - 1] - 1e-3) : std::max(h[k], h[k - 1] + 1e-3);
}

SurfaceResult measure_surface(const ensemble::Experiment& e, const std::vector<std::string>& states) {
  const bool axisym = axisymmetric(e);
  const double R = lateral_extent(e);
  const double base = e.base ? e.base->top : 0.0;
  double gravity = 1.0;
  if (e.source.contains("gravity")) gravity = -e.source["gravity"][2].get<double>();
  std::map<long, std::pair<double, int>> bins;  // bin -> (sum of heights, states)
  double weight = 0;
  for (const auto& path : states) {
    const ensemble::ParticleState st = ensemble::read_state(path);
    const auto& p = st.particles;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (!(p.flags[i] & core::kFrozen)) weight += p.mass[i] * gravity;
    for (const auto& sp : ensemble::free_surface(p, axisym, e.axis_x, e.axis_y, R, 1.0, true)) {
      auto& b = bins[std::lround(std::floor(sp.coord))];
      b.first += sp.height - base;
      b.second += 1;
    }
  }
  SurfaceResult s;
  const int n = static_cast<int>(states.size());
  s.weight = weight / n;
  for (const auto& [k, b] : bins)
    if (b.second == n) {  // bins every state reaches
      s.coord.push_back(static_cast<double>(k) + 0.5);
      s.height.push_back(b.first / n);
    }
  if (s.coord.size() < 2) throw std::runtime_error("free surface: fewer than 2 bins shared by every state");
  if (e.geometry == ensemble::Geometry::pile ||
      e.geometry == ensemble::Geometry::cylindrical_silo) {
    std::vector<double> x, h;
    closure_surface(s, R, e.geometry == ensemble::Geometry::pile, x, h);
    s.volume = volume_under(x, h, axisym);
    if (e.planar) s.volume *= 1.0;  // per unit thickness d_p
  } else {
    double sum = 0;
    for (double h : s.height) sum += h;
    s.fill_height = sum / static_cast<double>(s.height.size());
    const double width = 2 * R;
    const double depth = e.planar ? 1.0 : e.model.box.length(1);
    s.volume = width * s.fill_height * depth;
  }
  s.rho_g = s.weight / s.volume;
  return s;
}

// ---- the fit stage -------------------------------------------------------------------------

struct DriftProfile {
  std::vector<double> c, u;
};

// u(c) from the analysis; a Cartesian profile over -R..R is folded onto c > 0 as the odd
// part (u(c) - u(-c)) / 2, the drift of a symmetric packing being odd in x.
DriftProfile read_drift_profile(const std::string& analysis, bool axisym) {
  ensemble::h5::Lock lock;
  const auto f = ensemble::h5::File::open(analysis);
  const auto d = f.root().group("drift");
  DriftProfile p;
  const auto c = d.read<double>("u_profile_coordinate");
  const auto u = d.read<double>("u_profile");
  if (axisym) return {c, u};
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

// ---- closure -------------------------------------------------------------------------------

json closure_json(const ensemble::Experiment& e, const SurfaceResult& s, const DriftFit& fit,
                  double D, double wall_alpha) {
  const double R = lateral_extent(e);
  json geo;
  if (e.geometry == ensemble::Geometry::pile) {
    std::vector<double> x, h;
    closure_surface(s, R, true, x, h);
    geo = {{"kind", "pile"},
           {"coordinates", e.planar ? "cartesian" : "axisymmetric"},
           {"surface", {{"x", x}, {"h", h}}}};
  } else if (e.geometry == ensemble::Geometry::cylindrical_silo) {
    std::vector<double> x, h;
    closure_surface(s, R, false, x, h);
    geo = {{"kind", "inward_silo"}, {"surface", {{"x", x}, {"h", h}}}, {"wall_alpha", wall_alpha}};
  } else {
    geo = {{"kind", "silo"},
           {"coordinates", "cartesian"},
           {"half_width", R},
           {"height", s.fill_height},
           {"wall_alpha", wall_alpha},
           {"symmetric", true}};
  }
  json j = {{"name", "closure"},
            {"description",
             "built by forceline pipeline from the ensemble of " + e.name +
                 ": measured free surface, fitted drift (" + fit.form +
                 "), measured D, rho g = mean weight of the grains / volume under the surface"},
            {"geometry", geo},
            {"drift", {{"expression", drift_expression(fit)}}},
            {"diffusivity", D},
            {"rho_g", s.rho_g},
            {"grid", {{"lateral_cells", 200}, {"depth_steps", 1000}}}};
  return j;
}

// Random-walk tractions in the comparison layout (renamed to the DEM quantities).
std::vector<closure::Observation> rw_observations(const std::string& analysis) {
  ensemble::h5::Lock lock;
  const auto f = ensemble::h5::File::open(analysis);
  std::vector<closure::Observation> out;
  for (const auto& [group, quantity] :
       std::vector<std::pair<std::string, std::string>>{{"base_sigma_zz_rw", "base_sigma_zz"},
                                                        {"wall_shear_rw", "wall_shear"}}) {
    const auto g = f.root().group(group);
    closure::Observation o;
    o.quantity = quantity;
    o.coordinate = g.read<double>("coordinate");
    o.value = g.read<double>("value");
    if (g.has("stderr")) o.standard_error = g.read<double>("stderr");
    if (!o.coordinate.empty()) out.push_back(std::move(o));
  }
  return out;
}

// sqrt(mean((a - b)^2)) over points where both are finite, and the rms of b.
std::pair<double, double> l2_between(const closure::Observation& a, const closure::Observation& b) {
  double s = 0, s2 = 0;
  int n = 0;
  for (std::size_t k = 0; k < a.value.size() && k < b.value.size(); ++k)
    if (std::isfinite(a.value[k]) && std::isfinite(b.value[k])) {
      s += (a.value[k] - b.value[k]) * (a.value[k] - b.value[k]);
      s2 += b.value[k] * b.value[k];
      ++n;
    }
  if (n == 0) return {NAN, NAN};
  return {std::sqrt(s / n), std::sqrt(s2 / n)};
}

json rows_json(const std::vector<closure::ComparisonRow>& rows) {
  json a = json::array();
  for (const auto& r : rows)
    a.push_back({{"quantity", r.quantity},
                 {"points", r.points},
                 {"skipped", r.skipped},
                 {"l2", r.l2},
                 {"max_abs", r.max_abs},
                 {"rms_measured", r.rms_measured},
                 {"chi2_per_point", std::isfinite(r.chi2_per_point) ? json(r.chi2_per_point) : json()},
                 {"chi2_points", r.chi2_points}});
  return a;
}

// Mean and standard error over the finite values.
std::pair<double, double> mean_se(const std::vector<double>& v) {
  double s = 0, s2 = 0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      s += x;
      s2 += x * x;
      ++n;
    }
  if (n == 0) return {NAN, NAN};
  const double m = s / n;
  const double var = n > 1 ? (s2 - s * s / n) / (n - 1) : NAN;
  return {m, n > 1 ? std::sqrt(std::max(0.0, var) / n) : NAN};
}

std::string pm(std::pair<double, double> v, int digits = 3) {
  return fixed(v.first, digits) + (std::isfinite(v.second) ? " ± " + fixed(v.second, digits) : "");
}

std::string python() {
  if (const char* p = std::getenv("FORCELINE_PYTHON")) return p;
  return fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

int run_pipeline(const PipelineOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  // everything that can be rejected is checked before the run writes anything
  const ensemble::Experiment e = ensemble::read_experiment(o.experiment);
  std::string form = o.drift_form.empty() ? drift_form_for(e) : o.drift_form;
  {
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
  }
  std::string scripts = o.scripts_dir;
  if (scripts.empty()) {
    const char* env = std::getenv("FORCELINE_SCRIPTS");
    scripts = env ? env : std::string(FORCELINE_SOURCE_DIR) + "/scripts";
  }
  const std::string plot_script = scripts + "/plot_pipeline.py";
  if (o.figures && !fs::exists(plot_script))
    throw std::runtime_error(plot_script +
                             ": not found (set FORCELINE_SCRIPTS to forceline's scripts/ folder, "
                             "or pass --no-figures)");
  const fs::path dir(o.out);

  // ---- run
  std::printf("pipeline: [run] %s -> %s\n", o.experiment.c_str(), o.out.c_str());
  std::fflush(stdout);
  ensemble::EnsembleOptions eo;
  eo.experiment = o.experiment;
  eo.out = o.out;
  eo.realisations = o.realisations;
  eo.threads = o.threads;
  eo.stop = o.stop;
  eo.max_time = o.max_time;
  eo.stop_energy = o.stop_energy;
  eo.resume = !o.run;  // --no-run: DIR must already hold the ensemble
  int not_finished = 0;  // --no-run: realisations without a state yet, left out
  const auto report_failures = [](const ensemble::EnsembleReport& rep) {
    for (const auto& oc : rep.outcomes)
      if (oc.status == ensemble::RealisationOutcome::Status::failed)
        std::fprintf(stderr, "pipeline: realisation %lld failed: %s\n",
                     static_cast<long long>(oc.index), oc.message.c_str());
    if (rep.failed > 0)
      std::fprintf(stderr, "pipeline: stopped after the run (%d realisations failed)\n", rep.failed);
    return rep.failed > 0;
  };
  if (!o.run) {
    const auto rep = ensemble::summarise_ensemble(eo);
    not_finished = rep.interrupted;
    std::printf(
        "pipeline: [run] not run (--no-run): %d static, %d not static, %d not finished, %d failed\n",
        rep.done, rep.not_static, rep.interrupted, rep.failed);
    if (report_failures(rep)) return 1;
  } else {
    const auto rep = ensemble::run_ensemble(eo);
    std::printf(
        "pipeline: [run] %d static, %d not static, %d done earlier, %d failed, %d interrupted\n",
        rep.done, rep.not_static, rep.skipped, rep.failed, rep.interrupted);
    if (rep.interrupted > 0 || (o.stop && o.stop->load())) {
      std::fprintf(stderr, "pipeline: interrupted; rerun the same command to continue\n");
      return 130;
    }
    if (report_failures(rep)) return 1;
  }
  std::vector<std::string> states;
  std::map<std::string, ensemble::ParticleState> headers;  // of the states, for the summary
  int not_static = 0;           // left out
  int not_static_analysed = 0;  // taken in by --allow-not-static
  for (const auto& entry : fs::directory_iterator(dir)) {
    const auto name = entry.path().filename().string();
    if (!entry.is_directory() || name.rfind("realisation_", 0) != 0) continue;
    const auto st = (entry.path() / "state.h5").string();
    if (!fs::exists(st)) continue;
    auto header = ensemble::read_state_header(st);
    const bool is_static = header.is_static;
    if (is_static || o.analysis.allow_not_static) {
      states.push_back(st);
      headers.emplace(st, std::move(header));
      if (!is_static) ++not_static_analysed;
    } else {
      ++not_static;
    }
  }
  const std::string states_text =
      std::to_string(states.size() - not_static_analysed) +
      (states.size() - not_static_analysed == 1 ? " static state" : " static states") +
      (not_static_analysed
           ? " and " + std::to_string(not_static_analysed) + " not static (--allow-not-static)"
           : "");
  std::sort(states.begin(), states.end());
  if (states.empty()) throw std::runtime_error(o.out + ": no static state to analyse");
  Stamps stamps(o.out);

  // ---- analyse (normal-force lines) and the total-force lines for fig. 9
  const std::string analysis = (dir / "analysis.h5").string();
  const std::string analysis_total = (dir / "analysis_total.h5").string();
  auto options_text = [](const ensemble::reducers::AnalysisOptions& a) {
    return "bin " + num(a.bin) + " walks " + std::to_string(a.walks_per_start) + " starts " +
           std::to_string(a.max_starts) + " seed " + std::to_string(a.seed) + " walk_force " +
           std::to_string(static_cast<int>(a.network.walk_force)) + " line_force " +
           std::to_string(static_cast<int>(a.network.line_force)) + " window " +
           num(a.depth_window_lo) + " " + num(a.depth_window_hi) + " fit " + num(a.fit_lo) + " " +
           num(a.fit_hi);
  };
  const std::string states_fp = files_fingerprint(states, dir);
  ensemble::reducers::AnalysisOptions total_opt = o.analysis;
  total_opt.network.line_force = ensemble::reducers::ForceChoice::total;
  const std::string analyse_fp =
      hex(fnv1a(states_fp + options_text(o.analysis) + options_text(total_opt) + ensemble::code_version()));
  if (stamps.matches("analyse", analyse_fp, {analysis, analysis_total})) {
    std::printf("pipeline: [analyse] up to date (%s)\n", states_text.c_str());
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    std::printf("pipeline: [analyse] %s\n", states_text.c_str());
    std::fflush(stdout);
    const auto r = ensemble::reducers::analyse_states(e, states, o.analysis);
    ensemble::reducers::write_analysis(analysis, r, o.analysis);
    const auto rt = ensemble::reducers::analyse_states(e, states, total_opt);
    ensemble::reducers::write_analysis(analysis_total, rt, total_opt);
    stamps.record("analyse", analyse_fp, seconds_since(t0));
  }

  // ---- surface, fit, closure (cheap: always recomputed, the closure's outputs only
  // rewritten when its config changes)
  const SurfaceResult surf = measure_surface(e, states);
  {
    std::ostringstream csv;
    csv.precision(12);
    csv << "coordinate,height\n";
    for (std::size_t k = 0; k < surf.coord.size(); ++k) csv << surf.coord[k] << "," << surf.height[k] << "\n";
    ensemble::write_text_atomically((dir / "free_surface.csv").string(), csv.str());
  }
  const bool axisym = axisymmetric(e);
  const DriftProfile prof = read_drift_profile(analysis, axisym);
  // the bins the fits read (--drift-range; the others stay in drift_fits.json's profile)
  DriftProfile fitted = prof;
  if (o.drift_range) {
    fitted = {};
    for (std::size_t q = 0; q < prof.c.size(); ++q)
      if (prof.c[q] >= (*o.drift_range)[0] && prof.c[q] <= (*o.drift_range)[1]) {
        fitted.c.push_back(prof.c[q]);
        fitted.u.push_back(prof.u[q]);
      }
  }
  const std::string range_text =
      o.drift_range ? brief((*o.drift_range)[0]) + " <= x <= " + brief((*o.drift_range)[1]) : "";
  const double R = lateral_extent(e);
  std::vector<DriftFit> fits;
  std::vector<std::string> all_forms = ensemble::reducers::profile_forms(axisym);
  if (e.geometry == ensemble::Geometry::pile) all_forms.push_back("cubic");
  if (std::find(all_forms.begin(), all_forms.end(), form) == all_forms.end()) all_forms.push_back(form);
  DriftFit chosen;
  bool have_fit = false;
  for (const auto& f : all_forms) {
    if (f == "cubic") {  // fitted by the analysis on every bin (s = r / R_z needs the height)
      ensemble::h5::Lock lock;
      const auto h = ensemble::h5::File::open(analysis);
      const auto fg = h.root().group("drift");
      if (!fg.has("fits/cubic")) {
        std::fprintf(stderr, "pipeline: [fit] cubic: not in %s (too few bins with walks)\n",
                     analysis.c_str());
        continue;
      }
      const auto c = fg.group("fits/cubic");
      DriftFit fit;
      fit.form = "cubic";
      fit.params = c.read<double>("params");
      fit.rms = c.number_attribute("rms");
      fit.points = static_cast<int>(c.integer_attribute("points"));
      fits.push_back(fit);
      if (f == form) {
        chosen = fit;
        have_fit = true;
      }
      continue;
    }
    try {
      fits.push_back(ensemble::reducers::fit_drift(f, fitted.c, fitted.u, R));
      if (f == form) {
        chosen = fits.back();
        have_fit = true;
      }
    } catch (const std::runtime_error& ex) {
      std::fprintf(stderr, "pipeline: [fit] %s: %s\n", f.c_str(), ex.what());
    }
  }
  if (!have_fit) {
    const auto with_walks =
        std::count_if(fitted.u.begin(), fitted.u.end(), [](double u) { return std::isfinite(u); });
    throw std::runtime_error(
        "drift fit '" + form + "' failed: the drift profile in " + analysis + " has " +
        std::to_string(with_walks) + (with_walks == 1 ? " bin" : " bins") + " with walks (bin " +
        brief(o.analysis.bin) + " d_p over a half-width of " + brief(R) + " d_p" +
        (o.drift_range ? ", within --drift-range " + range_text : "") +
        ") and a fit needs 3 (cubic 4): rerun with a finer bin (--bin " +
        brief(0.5 * o.analysis.bin) + ")" + (o.drift_range ? ", a wider --drift-range" : "") +
        " or more realisations");
  }
  double D = NAN, D_y = NAN;
  {
    ensemble::h5::Lock lock;
    const auto f = ensemble::h5::File::open(analysis);
    D = f.root().group("diffusivity").number_attribute("D_x");
    D_y = f.root().group("diffusivity").number_attribute("D_y");
  }
  double D_closure = D;
  if (!(D > 0) || !std::isfinite(D)) {
    std::fprintf(stderr, "pipeline: [fit] measured D = %g unusable; the closure takes the paper's 1.41\n", D);
    D_closure = 1.41;
  }
  {
    json fj = json::object();
    for (const auto& f : fits) {
      fj[f.form] = {{"params", f.params}, {"rms", f.rms}, {"points", f.points}, {"scale_R", R}};
      if (f.search_hi > f.search_lo) {
        fj[f.form]["b_search_range"] = {f.search_lo, f.search_hi};
        fj[f.form]["b_at_search_bound"] = f.at_search_bound;
      }
    }
    json prof_j = {{"coordinate", prof.c}, {"u", prof.u}};
    ensemble::write_text_atomically(
        (dir / "drift_fits.json").string(),
        json({{"chosen", form},
              {"fit_range", o.drift_range ? json(*o.drift_range) : json(nullptr)},
              {"fits", fj},
              {"profile", prof_j},
              {"D_x", D},
              {"D_y", D_y},
              {"forms",
               "linear: a x; sinh: A sinh(b x); power: A (x/R)^b; exponential: A + B exp(b x); "
               "exponential_axis: a x + B (exp(b x) - 1); "
               "cubic: a s + b s^2 + c s^3, s = x / R_z (fitted on every bin)"}})
                .dump(1) +
            "\n");
  }
  std::printf("pipeline: [fit] u = %s (rms %.3g over %d points%s); D_x = %.3f\n",
              drift_expression(chosen).c_str(), chosen.rms, chosen.points,
              o.drift_range ? (" with " + range_text).c_str() : "", D);
  // what a fit whose b ran to the end of its range says, where it says it (stdout, summary.md)
  std::string bound_note;
  if (chosen.at_search_bound)
    bound_note = "b ran to the end of its search range (" + brief(chosen.search_lo) + ".." +
                 brief(chosen.search_hi) +
                 "): the form does not describe this profile, and its values between the last "
                 "bin and the wall are an extrapolation";
  if (!bound_note.empty()) std::printf("pipeline: [fit] warning: %s\n", bound_note.c_str());

  const fs::path cdir = dir / "closure";
  fs::create_directories(cdir);
  const std::string closure_cfg_path = (cdir / "closure.json").string();
  const WallCondition wall = wall_condition_for(e, chosen, o.wall_alpha);
  if (e.geometry != ensemble::Geometry::pile)
    std::printf("pipeline: [fit] closure wall condition alpha = %g: %s\n", wall.alpha,
                wall.reason.c_str());
  const json cj = closure_json(e, surf, chosen, D_closure, wall.alpha);
  const std::string cj_text = cj.dump(1) + "\n";
  const closure::ClosureConfig cfg = closure::parse_config(cj_text, closure_cfg_path);
  const closure::Solution sol = closure::solve(cfg.problem);
  const std::string closure_fp = hex(fnv1a(cj_text));
  if (!stamps.matches("closure", closure_fp, {closure_cfg_path, (cdir / "closure.h5").string()})) {
    ensemble::write_text_atomically(closure_cfg_path, cj_text);
    closure::write_outputs(sol, cfg, cdir.string(), "forceline pipeline " + o.experiment);
    stamps.record("closure", closure_fp, sol.solve_seconds);
  }
  const auto dem_obs = closure::read_observations(analysis);
  const auto rw_obs = rw_observations(analysis);
  const auto rows_dem = closure::compare(sol, cfg.problem.geometry.depth, dem_obs);
  const auto rows_rw = closure::compare(sol, cfg.problem.geometry.depth, rw_obs);
  closure::write_text_atomically((cdir / "compare_dem.csv").string(), closure::comparison_csv(rows_dem));
  closure::write_text_atomically((cdir / "compare_rw.csv").string(), closure::comparison_csv(rows_rw));
  json rw_vs_dem = json::object();
  for (const auto& r : rw_obs)
    for (const auto& d : dem_obs)
      if (d.quantity == r.quantity && d.coordinate == r.coordinate &&
          std::any_of(d.value.begin(), d.value.end(), [](double v) { return v != 0; })) {
        const auto [l2, rms] = l2_between(r, d);
        rw_vs_dem[r.quantity] = {{"l2", l2}, {"rms_dem", rms}};
      }
  std::printf("pipeline: [closure] weight %.6g = base %.6g + walls %.6g; balance %.1e\n", sol.weight,
              sol.base_load, sol.wall_load_left + sol.wall_load_right, sol.balance_error());
  for (const auto& r : rows_dem)
    if (r.points > 0)
      std::printf("pipeline: [closure] vs DEM %-14s L2 %.4g (rms DEM %.4g, %zu points)\n",
                r.quantity.c_str(), r.l2, r.rms_measured, r.points);
  for (const auto& [q, v] : rw_vs_dem.items())
    std::printf("pipeline: [random walks] vs DEM %-14s L2 %.4g (rms DEM %.4g)\n", q.c_str(),
                v["l2"].get<double>(), v["rms_dem"].get<double>());

  // ---- figures
  int code = not_static > 0 || not_finished > 0 ? 3 : 0;
  const fs::path figdir = dir / "figures";
  std::vector<std::string> figures;
  if (o.figures) {
    const std::string fig_fp = hex(fnv1a(analyse_fp + closure_fp + files_fingerprint({analysis, analysis_total}, dir) +
                                         text_of(plot_script) + text_of((dir / "free_surface.csv").string())));
    if (stamps.matches("figures", fig_fp, {(figdir / "force_lines.png").string()})) {
      std::printf("pipeline: [figures] up to date\n");
    } else {
      const auto t0 = std::chrono::steady_clock::now();
      const std::string cmd = quote(python()) + " " + quote(plot_script) + " " + quote(o.out);
      std::printf("pipeline: [figures] %s\n", cmd.c_str());
      std::fflush(stdout);
      const int rc = std::system(cmd.c_str());
      if (rc != 0) {
        std::fprintf(stderr,
                     "pipeline: [figures] failed (exit %d): needs python3 with matplotlib, numpy and "
                     "h5py (Debian: python3-matplotlib python3-h5py); everything else is done\n",
                     rc);
        code = 4;
      } else {
        stamps.record("figures", fig_fp, seconds_since(t0));
      }
    }
    if (fs::exists(figdir))
      for (const auto& entry : fs::directory_iterator(figdir))
        if (entry.path().extension() == ".png") figures.push_back(entry.path().filename().string());
    std::sort(figures.begin(), figures.end());
  }

  // ---- summary
  // the static test each analysed state passed: the experiment's, or a run's --stop-energy
  // (from the start, or from a time limit on), with the realisations that passed it
  std::map<std::string, std::vector<long long>> static_tests;
  for (const auto& st : states) {
    const auto& h = headers.at(st);
    const auto& q = h.record;
    std::string test = q.static_energy.empty()
                           ? ensemble::static_energy_name(e.file_translational_only)
                           : q.static_energy;
    if (q.static_energy_since > 0) test += " from t = " + brief(q.static_energy_since);
    if (!h.is_static) test = "not static under the " + test + " test (--allow-not-static)";
    static_tests[test].push_back(h.provenance.realisation);
  }
  const auto static_tests_text = [&] {
    std::string t;
    for (const auto& [test, ks] : static_tests) {
      t += (t.empty() ? "" : "; ") + test + ": realisation" + (ks.size() > 1 ? "s " : " ");
      for (std::size_t q = 0; q < ks.size(); ++q) t += (q ? ", " : "") + std::to_string(ks[q]);
    }
    return t;
  }();
  json run_summary = json::object();
  if (fs::exists(dir / "summary.json")) run_summary = json::parse(text_of((dir / "summary.json").string()));
  std::vector<double> phi, z, zr, angle, wall_s, particles;
  if (run_summary.contains("per_realisation"))
    for (const auto& pr : run_summary["per_realisation"]) {
      if (!pr.value("is_static", false) && !o.analysis.allow_not_static) continue;
      auto get = [&](const char* k) {
        return pr.contains(k) && pr[k].is_number() ? pr[k].get<double>() : NAN;
      };
      phi.push_back(get("packing_fraction"));
      z.push_back(get("coordination"));
      zr.push_back(get("coordination_no_rattlers"));
      angle.push_back(get("angle_of_repose"));
      wall_s.push_back(get("wall_seconds"));
      particles.push_back(get("particles"));
    }
  double worst_balance = 0, worst_resid = 0, worst_walk = 0;
  {
    ensemble::h5::Lock lock;
    const auto f = ensemble::h5::File::open(analysis);
    const auto b = f.root().group("balance");
    for (double x : b.read<double>("dem_error")) worst_balance = std::max(worst_balance, std::fabs(x));
    for (double x : b.read<double>("residual_fraction")) worst_resid = std::max(worst_resid, std::fabs(x));
    for (double x : b.read<double>("walk_conservation")) worst_walk = std::max(worst_walk, std::fabs(x));
  }
  double wall_total = 0;
  for (double w : wall_s)
    if (std::isfinite(w)) wall_total += w;

  json pj = {{"experiment", e.name},
             {"geometry", ensemble::to_string(e.geometry)},
             {"dimension", e.planar ? 2 : 3},
             {"scale", e.scale},
             {"realisations_analysed", states.size()},
             {"realisations_not_static", not_static},
             {"realisations_not_finished", not_finished},
             {"particles", mean_se(particles).first},
             {"packing_fraction", {mean_se(phi).first, mean_se(phi).second}},
             {"coordination", {mean_se(z).first, mean_se(z).second}},
             {"coordination_no_rattlers", {mean_se(zr).first, mean_se(zr).second}},
             {"rho_g", surf.rho_g},
             {"weight", surf.weight},
             {"static_tests", static_tests},
             {"drift_form", form},
             {"drift_params", chosen.params},
             {"drift_fit_range", o.drift_range ? json(*o.drift_range) : json(nullptr)},
             {"drift_rms", chosen.rms},
             {"D_x", D},
             {"D_y", D_y},
             {"closure_vs_dem", rows_json(rows_dem)},
             {"closure_vs_rw", rows_json(rows_rw)},
             {"rw_vs_dem", rw_vs_dem},
             {"dem_weight_balance_worst", worst_balance},
             {"residual_acceleration_fraction_worst", worst_resid},
             {"walk_conservation_worst", worst_walk},
             {"closure_weight_balance", sol.balance_error()},
             {"realisation_wall_seconds", wall_total},
             {"figures", figures}};
  if (e.geometry == ensemble::Geometry::pile) {
    pj["angle_of_repose"] = {mean_se(angle).first, mean_se(angle).second};
    pj["pile_kind"] = funnel_pile(e) ? "funnel" : "rained";
  } else {
    pj["wall_alpha"] = wall.alpha;
    pj["wall_alpha_reason"] = wall.reason;
  }
  ensemble::write_text_atomically((dir / "pipeline_summary.json").string(), pj.dump(1) + "\n");

  std::ostringstream md;
  md << "# " << e.name << ": forceline pipeline summary\n\n";
  md << "Experiment `" << o.experiment << "` (" << ensemble::to_string(e.geometry) << ", "
     << (e.planar ? "2-D" : "3-D") << ", geometric scale " << fixed(e.scale, 4)
     << " of the paper's case); " << ensemble::code_version()
     << ". Units: d_p, m_p g, stresses m_p g / d_p^2" << (e.planar ? " per unit thickness d_p" : "")
     << ".\n\n";
  md << "| quantity | value |\n|---|---|\n";
  {
    // one parenthesis naming whatever was left out
    std::vector<std::string> left_out;
    if (not_static) left_out.push_back(std::to_string(not_static) + " not static");
    if (not_finished) left_out.push_back(std::to_string(not_finished) + " not finished");
    md << "| realisations analysed | " << states_text;
    for (std::size_t k = 0; k < left_out.size(); ++k)
      md << (k == 0 ? " (" : " and ") << left_out[k];
    if (!left_out.empty())
      md << ", left out" << (not_finished ? ": `--no-run`, the ensemble still incomplete" : "")
         << ")";
    md << " |\n";
  }
  md << "| static test: kinetic energy per grain below " << brief(e.static_threshold) << " for "
     << brief(e.static_window) << " time units | " << static_tests_text << " |\n";
  md << "| grains per realisation (mean) | " << fixed(mean_se(particles).first, 0) << " |\n";
  md << "| packing fraction (probe, mean ± s.e.) | " << pm(mean_se(phi), 4) << " |\n";
  md << "| coordination number | " << pm(mean_se(z)) << " |\n";
  md << "| coordination without rattlers | " << pm(mean_se(zr)) << " |\n";
  if (e.geometry == ensemble::Geometry::pile)
    md << "| angle of repose (deg), " << (funnel_pile(e) ? "funnel" : "rained") << " pile | "
       << pm(mean_se(angle), 2) << " (paper, R = 90: " << (funnel_pile(e) ? "19.9" : "17.3")
       << ") |\n";
  md << "| weight of the grains (mean) | " << fixed(surf.weight, 1) << " m_p g |\n";
  md << "| rho g for the closure (weight / volume under the mean surface) | " << fixed(surf.rho_g, 4)
     << " |\n";
  md << "| drift fit (" << form << ") | u = " << drift_expression(chosen) << " (rms residual "
     << sci(chosen.rms) << ", " << chosen.points << " points"
     << (o.drift_range ? " with " + range_text + " (--drift-range)" : "") << ")"
     << (bound_note.empty() ? "" : "; warning: " + bound_note) << " |\n";
  if (e.geometry != ensemble::Geometry::pile)
    md << "| closure wall condition (eq. 2.6) | alpha = " << wall.alpha << ": " << wall.reason
       << " |\n";
  md << "| diffusivity D_x | " << fixed(D, 3) << " d_p" << (D_closure != D ? " (closure used 1.41)" : "")
     << " |\n";
  if (!e.planar) md << "| diffusivity D_y | " << fixed(D_y, 3) << " d_p |\n";
  md << "| DEM weight balance, worst relative error | " << sci(worst_balance) << " |\n";
  md << "| max abs(sum m a_z) / weight | " << sci(worst_resid) << " |\n";
  md << "| random-walk weight conservation, worst | " << sci(worst_walk) << " |\n";
  md << "| closure weight balance | " << sci(sol.balance_error()) << " |\n";
  md << "| DEM wall time (sum over realisations) | " << fixed(wall_total, 1) << " s |\n";
  md << "| pipeline wall time (this invocation) | " << fixed(seconds_since(t_start), 1) << " s |\n\n";
  md << "## Closure and random walks against the DEM\n\n";
  md << "L2 = sqrt(mean((model - DEM)^2)) at the DEM's bins; rms DEM sets the scale.\n\n";
  md << "| quantity | closure vs DEM L2 | random walks vs DEM L2 | closure vs random walks L2 | rms DEM | points |\n";
  md << "|---|---|---|---|---|---|\n";
  for (const auto& r : rows_dem) {
    if (r.points == 0) continue;  // e.g. wall shear of a pile
    std::string rw = "-", crw = "-";
    if (rw_vs_dem.contains(r.quantity)) rw = sci(rw_vs_dem[r.quantity]["l2"].get<double>());
    for (const auto& q : rows_rw)
      if (q.quantity == r.quantity) crw = sci(q.l2);
    md << "| " << r.quantity << " | " << sci(r.l2) << " | " << rw << " | " << crw << " | "
       << sci(r.rms_measured) << " | " << r.points << " |\n";
  }
  md << "\n## Figures\n\n";
  if (figures.empty()) md << "(none made)\n";
  for (const auto& f : figures) md << "![" << f << "](figures/" << f << ")\n\n";
  md << "## Files\n\n"
        "- `analysis.h5`, `analysis_*.csv`: the reducers' output (docs/FORMATS.md); "
        "`analysis_total.h5`: the same with force lines from total forces\n"
        "- `drift_fits.json`: the folded drift profile and every fit; `free_surface.csv`\n"
        "- `closure/closure.json` (rerun with `forceline closure`), `closure/closure*.csv|h5`, "
        "`closure/compare_dem.csv`, `closure/compare_rw.csv`\n"
        "- `pipeline_summary.json`: the numbers above; `pipeline.json`: stage fingerprints\n";
  ensemble::write_text_atomically((dir / "summary.md").string(), md.str());
  std::printf("pipeline: done in %.1f s: %s/summary.md, figures in %s/\n", seconds_since(t_start),
              o.out.c_str(), figdir.string().c_str());
  return code;
}

}  // namespace forceline::apps
