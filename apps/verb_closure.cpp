// forceline closure CLOSURE.json [--out DIR] [--compare FILE]: integrate the
// advection-diffusion closure (eqs. 2.4-2.6) and, optionally, compare it with measured
// tractions. Thin: parses arguments, calls closure/, prints a summary.
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "apps/cli.hpp"
#include "closure/comparison.hpp"
#include "closure/config.hpp"
#include "closure/output.hpp"
#include "closure/problem.hpp"
#include "closure/solver.hpp"
#include "ensemble/state_file.hpp"
#include "io/atomic_write.hpp"
#include "pipeline/observations.hpp"
#include "verbs.hpp"

namespace forceline::apps {

namespace {

void usage() {
  const closure::Problem d{};  // the defaults' one home (closure/problem.hpp)
  std::printf(
      "usage: forceline closure CLOSURE.json [--out DIR] [--compare FILE]\n\n"
      "Integrates d sigma_zz/dz = -div(u sigma_zz) + div(D grad sigma_zz) + rho g with\n"
      "sigma_xz = u sigma_zz - d(D sigma_zz)/dx (Krishnaraj & Nott 2024, eqs. 2.4-2.6) and writes\n"
      "DIR/NAME.h5 and DIR/NAME_{base,depth,summary}.csv (DIR defaults to '.').\n"
      "  --compare FILE  measured tractions, CSV (quantity,coordinate,value,stderr) or HDF5\n"
      "                  (groups base_sigma_zz, base_sigma_xz, wall_shear, wall_shear_left,\n"
      "                  mean_sigma_zz with datasets coordinate, value, stderr); writes\n"
      "                  DIR/NAME_compare.csv with L2 and max differences.\n\n"
      "CLOSURE.json's keys (each with its type, default and units in docs/CLOSURE.md):\n"
      "  name, description   output file stem (default: the file's), free text\n"
      "  geometry            kind (pile, silo, inward_silo, periodic), coordinates\n"
      "                      (axisymmetric, cartesian), radius or half_width, height,\n"
      "                      angle_of_repose_deg or surface {x, h}, surface_angle_deg,\n"
      "                      wall_alpha (eq. 2.6), symmetric, x_min and x_max (periodic)\n"
      "  drift               u: a number, {\"expression\": ...}, {\"preset\": ...} (funnel_pile,\n"
      "                      rained_pile, bumpy_silo, smooth_silo, peripheral_silo) or\n"
      "                      {\"table\": ...}\n"
      "  diffusivity         D (default %g), a number, expression or table\n"
      "  rho_g, top_load     the body force, and sigma_zz at the top\n"
      "  grid                lateral_cells (%d), depth_steps (%d), store_every (%d)\n"
      "  scheme              depth (crank_nicolson, backward_euler; default %s),\n"
      "                      startup_steps (%d)\n"
      "  output              hdf5, csv (true), csv_field (false)\n",
      d.diffusivity.source().value, d.lateral_cells, d.depth_steps, d.store_every,
      closure::to_string(d.scheme), d.startup_steps);
}

}  // namespace

int verb_closure(const Args& args) {
  std::string config_path, out_dir = ".", compare_path;
  ArgCursor c(args, "closure");
  while (c.next()) {
    if (c.help()) {
      usage();
      return 0;
    } else if (c.is("--out")) {
      out_dir = c.value();
    } else if (c.is("--compare")) {
      compare_path = c.value();
    } else if (c.positional()) {
      c.single(config_path, "CLOSURE.json");
    } else {
      c.unknown();
    }
  }
  if (config_path.empty()) {
    usage();
    return 2;
  }
  // Everything that can be rejected is read and checked before any output is written.
  const closure::ClosureConfig cfg = closure::load_config(config_path);
  std::vector<closure::Observation> observed;
  if (!compare_path.empty()) observed = pipeline::read_observations(compare_path);

  // a field that is valid JSON but not finite (or D < 0) somewhere: named with the file
  const closure::Solution s = [&] {
    try {
      return closure::solve(cfg.problem);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(config_path + ": " + e.what());
    }
  }();
  const std::string provenance =
      "forceline " + ensemble::code_version() + ", forceline closure " + config_path;
  const auto written = closure::write_outputs(s, cfg, out_dir, provenance);

  const Eigen::Index last = s.levels() - 1;
  std::printf("closure %s: %s, %d x %d cells, %s, solved in %.3f s\n", cfg.name.c_str(),
              closure::to_string(cfg.problem.geometry.kind), cfg.problem.lateral_cells,
              cfg.problem.depth_steps, s.scheme.c_str(), s.solve_seconds);
  std::printf("  drift: %s; diffusivity: %s; rho g = %g\n", cfg.problem.drift.description().c_str(),
              cfg.problem.diffusivity.description().c_str(), cfg.problem.rho_g);
  std::printf("  base sigma_zz: axis/left %.6g, right %.6g, max %.6g; mean at the base %.6g\n",
              s.sigma_zz(last, 0), s.sigma_zz(last, s.sigma_zz.cols() - 1),
              s.sigma_zz.row(last).maxCoeff(), s.mean_sigma_zz[last]);
  std::printf(
      "  weight %.10g = base %.10g + walls %.10g (left %.6g, right %.6g) - surcharge "
      "%.6g; balance error %.2e; min sigma_zz %.3g\n",
      s.weight, s.base_load, s.wall_load_left + s.wall_load_right, s.wall_load_left,
      s.wall_load_right, s.initial_load, s.balance_error(), s.min_sigma_zz);
  for (const auto& w : written) std::printf("  wrote %s\n", w.c_str());

  if (!observed.empty()) {
    const auto rows = closure::compare(s, cfg.problem.geometry.depth, observed);
    const std::string path = out_dir + "/" + cfg.name + "_compare.csv";
    io::write_text_atomically(path, closure::comparison_csv(rows));
    std::printf("  comparison with %s:\n", compare_path.c_str());
    for (const auto& r : rows)
      std::printf(
          "    %-16s n=%zu (skipped %zu) L2 %.4g  max %.4g  (rms measured %.4g)  chi2/n %.3g"
          " (%zu with errors)\n",
          r.quantity.c_str(), r.points, r.skipped, r.l2, r.max_abs, r.rms_measured,
          r.chi2_per_point, r.chi2_points);
    std::printf("  wrote %s\n", path.c_str());
  }
  return 0;
}

}  // namespace forceline::apps
