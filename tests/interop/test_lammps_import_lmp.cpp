// Importing packings made by LAMMPS itself (issue 11): what compute pair/local gives for the
// gran/* pair styles and fix wall/gran's contacts (checked on two spheres and a wall against
// LAMMPS' own forces), a small slot silo with bumpy walls settled in `lmp`, imported and
// analysed (weight balances, the command line), and continued here with the shear history
// rebuilt from the tangential forces against LAMMPS continuing it. Each test skips with a
// visible message where `lmp` is missing (fails under FORCELINE_REQUIRE_LAMMPS=1).
#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ensemble/ensemble_support.hpp"
#include "ensemble/reducers/analysis.hpp"
#include "interop/lammps_import.hpp"
#include "lammps_support.hpp"

using namespace forceline;
namespace lmp = forceline::test::lammps;
using ensemble::reducers::ContactNetwork;

namespace {

// The frame of a dump as columns by name, rows sorted by the first column's id.
struct Named {
  std::map<std::string, std::vector<double>> col;
  const std::vector<double>& operator[](const std::string& c) const {
    const auto it = col.find(c);
    if (it == col.end()) throw std::runtime_error("test: no column " + c);
    return it->second;
  }
};
Named last_frame(const std::string& path) {
  const auto frames = interop::read_dump(path);
  REQUIRE(!frames.empty());
  const auto& f = frames.back();
  Named n;
  for (std::size_t c = 0; c < f.columns.size(); ++c) n.col[f.columns[c]] = f.values[c];
  return n;
}

// Two spheres in contact with tangential slip and spin, and a third one sliding on the plane
// z = -0.5, run long enough for the shear histories to grow; then the dumps are written at
// the setup force call of `run 0`, one force evaluation with the velocities it used.
std::string two_sphere_input(const std::string& model) {
  std::ostringstream s;
  s << "units lj\natom_style sphere\natom_modify map array sort 0 0\nboundary f f f\n"
       "newton on\ncomm_modify vel yes\n"
       "region box block -5 5 -5 5 -5 5\ncreate_box 1 box\n"
       "create_atoms 1 single 0 0 2\ncreate_atoms 1 single 0.97 0.1 2.15\n"
       "create_atoms 1 single 3 0 -0.02\n"
       "set atom 1 diameter 1.0\nset atom 2 diameter 1.1\nset atom 3 diameter 1.0\n"
       "set atom 1 mass 1.0\nset atom 2 mass 1.3\nset atom 3 mass 0.9\n"
       "velocity all set 0 0 0\nset atom 2 vx -0.02 vy 0.8 vz -0.5\n"
       "set atom 1 omega 0.4 1.1 -0.3\nset atom 3 vx 0.5 vy 0.2\n"
       "pair_style gran/"
    << model
    << "/history 2e5 NULL 50 NULL 0.5 0\npair_coeff * *\n"
       "neighbor 0.3 bin\ntimestep 1e-5\nfix 1 all nve/sphere\n"
       "fix w all wall/gran "
    << model
    << "/history 2e5 NULL 50 NULL 0.3 0 zplane -0.5 NULL contacts\n"
       "run 150\n"
       "compute pl all property/local patom1 patom2\n"
       "compute pp all pair/local dist fx fy fz p1 p2 p3 p4\n"
       "dump a all custom 1 atoms.dump id type x y z vx vy vz omegax omegay omegaz radius mass "
       "fx fy fz f_w[1] f_w[2] f_w[3] f_w[4] f_w[5] f_w[6] f_w[7] f_w[8]\n"
       "dump_modify a sort id format float %.17g\n"
       "dump c all local 1 contacts.dump c_pl[1] c_pl[2] c_pp[1] c_pp[2] c_pp[3] c_pp[4] "
       "c_pp[5] c_pp[6] c_pp[7] c_pp[8]\n"
       "dump_modify c format float %.17g\n"
       "run 0\n";
  return s.str();
}

}  // namespace

TEST_CASE(
    "LAMMPS pair/local of gran/* styles: fx fy fz is the normal force, p1-p3 the tangential") {
  const std::string exe = lmp::lmp_or_skip();
  if (exe.empty()) return;
  for (const std::string model : {"hooke", "hertz"}) {
    CAPTURE(model);
    lmp::TempDir dir;
    std::ofstream(dir.path() + "/in.two") << two_sphere_input(model);
    lmp::run_lmp(exe, dir, "in.two");
    const Named a = last_frame(dir.path() + "/atoms.dump");
    const Named c = last_frame(dir.path() + "/contacts.dump");
    REQUIRE(c["c_pl[1]"].size() == 1);  // one neighbour pair, (1, 2); atom 3 is far away
    REQUIRE(c["c_pl[1]"][0] == 1);
    REQUIRE(c["c_pl[2]"][0] == 2);
    // the geometry and kinematics of the pair, atom 1 (index 0) minus atom 2 (index 1)
    double del[3], vr[3];
    const char* xs[3] = {"x", "y", "z"};
    const char* vs[3] = {"vx", "vy", "vz"};
    for (int k = 0; k < 3; ++k) {
      del[k] = a[xs[k]][0] - a[xs[k]][1];
      vr[k] = a[vs[k]][0] - a[vs[k]][1];
    }
    const double rsq = del[0] * del[0] + del[1] * del[1] + del[2] * del[2], r = std::sqrt(rsq);
    const double r1 = a["radius"][0], r2 = a["radius"][1], m1 = a["mass"][0], m2 = a["mass"][1];
    CHECK(c["c_pp[1]"][0] == doctest::Approx(r).epsilon(1e-15));  // dist
    REQUIRE(r < r1 + r2);
    // gran/*/history: the normal force on atom 1, spring and damping (gamma_n = 50), times
    // sqrt(delta R1 R2 / (R1 + R2)) for Hertz
    const double vnnr = vr[0] * del[0] + vr[1] * del[1] + vr[2] * del[2];
    double ccel = 2e5 * (r1 + r2 - r) / r - m1 * m2 / (m1 + m2) * 50 * vnnr / rsq;
    if (model == "hertz") ccel *= std::sqrt((r1 + r2 - r) * r1 * r2 / (r1 + r2));
    const double fn[3] = {c["c_pp[2]"][0], c["c_pp[3]"][0], c["c_pp[4]"][0]};
    const double ft[3] = {c["c_pp[5]"][0], c["c_pp[6]"][0], c["c_pp[7]"][0]};
    const double fscale = std::fabs(ccel) * r;
    // 1e-12: the expression above against LAMMPS' own, a few ulps of a force ~2e3
    for (int k = 0; k < 3; ++k) CHECK(std::fabs(fn[k] - del[k] * ccel) <= 1e-12 * fscale);
    // atom 2 touches only atom 1: LAMMPS' total force on it is minus (normal + tangential)
    const double f2[3] = {a["fx"][1], a["fy"][1], a["fz"][1]};
    double ftmag = 0, ftdot = 0;
    for (int k = 0; k < 3; ++k) {
      CHECK(std::fabs(f2[k] + fn[k] + ft[k]) <= 1e-12 * fscale);
      ftmag += ft[k] * ft[k];
      ftdot += ft[k] * del[k] / r;
    }
    ftmag = std::sqrt(ftmag);
    CHECK(ftmag > 1e-3 * fscale);               // the history has grown: friction acts
    CHECK(std::fabs(ftdot) <= 1e-12 * fscale);  // across the line of centres
    CHECK(c["c_pp[8]"][0] == doctest::Approx(ftmag).epsilon(1e-14));  // p4 = |F_t|
    // fix wall/gran contacts: atom 3 touches the plane, 1 and 2 do not
    CHECK(a["f_w[1]"][0] == 0);
    CHECK(a["f_w[1]"][1] == 0);
    CHECK(a["f_w[1]"][2] != 0);
    for (int k = 0; k < 3; ++k)
      CHECK(a["f_w[" + std::to_string(k + 2) + "]"][2] == a[std::string("f") + "xyz"[k]][2]);
    CHECK(a["f_w[5]"][2] == a["x"][2]);  // contact point below the centre, on the plane
    CHECK(a["f_w[7]"][2] == doctest::Approx(-0.5).epsilon(1e-15));
    CHECK(a["f_w[8]"][2] == a["radius"][2]);
    CHECK(std::fabs(a["f_w[2]"][2]) > 0);  // tangential: the sphere slides

    // the importer puts them together: every atom's force is the sum of its contacts
    const auto script = interop::read_lammps_script(dir.path() + "/in.two");
    interop::LammpsImportOptions opt;
    opt.script = &script;
    interop::LammpsImportReport rep;
    const auto st = interop::import_lammps(dir.path() + "/atoms.dump",
                                           dir.path() + "/contacts.dump", opt, &rep);
    CHECK(rep.pairs == 1);
    CHECK(rep.wall_contacts == 1);
    CHECK(rep.has_forces);
    // one force evaluation, 17 digits: the sums agree to round-off of the largest force
    CHECK(rep.force_mismatch < 1e-14);
    MESSAGE(model << ": contact sums vs LAMMPS' forces " << rep.force_mismatch
                  << " of the mean normal force");
  }
}

TEST_CASE("LAMMPS: grains on fix wall/gran planes: wall loads imported, balances exact") {
  const std::string exe = lmp::lmp_or_skip();
  if (exe.empty()) return;
  // 60 grains (d = 0.95) dropped between x = 0 and x = 3.2 (one fix, lo and hi) onto z = 0
  // (another)
  lmp::TempDir dir;
  std::ostringstream in;
  in << "units lj\natom_style sphere\natom_modify map array sort 0 0\nboundary f p f\n"
        "newton on\ncomm_modify vel yes\n"
        "region box block -1 4.2 0 6 -1 12 units box\ncreate_box 1 box\n"
        "lattice sc 0.8 origin 0.5 0.3 0.5\nregion fill block 0 3 0 5.5 0 4 units box\n"
        "create_atoms 1 region fill\n"
        "set group all diameter 0.95\nset group all mass 0.857375\n"
        "velocity all create 0.01 5 loop geom\n"
        "pair_style gran/hooke/history 2e5 NULL 50 NULL 0.5 0\npair_coeff * *\n"
        "neighbor 0.2 bin\ntimestep 1e-4\nfix 1 all nve/sphere\n"
        "fix g all gravity 1 vector 0 0 -1\n"
        "fix sides all wall/gran hooke/history 2e5 NULL 50 NULL 0.4 0 xplane 0 3.2 contacts\n"
        "fix floor all wall/gran hooke/history 2e5 NULL 50 NULL 0.5 0 zplane 0 NULL contacts\n"
        "run 100000\n"
        "compute pl all property/local patom1 patom2\n"
        "compute pp all pair/local dist fx fy fz p1 p2 p3 p4\n"
        "dump a all custom 1 atoms.dump id type x y z vx vy vz radius mass fx fy fz "
        "f_sides[1] f_sides[2] f_sides[3] f_sides[4] f_sides[5] f_sides[6] f_sides[7] f_sides[8] "
        "f_floor[1] f_floor[2] f_floor[3] f_floor[4] f_floor[5] f_floor[6] f_floor[7] "
        "f_floor[8]\n"
        "dump_modify a sort id format float %.17g\n"
        "dump c all local 1 contacts.dump c_pl[1] c_pl[2] c_pp[1] c_pp[2] c_pp[3] c_pp[4] "
        "c_pp[5] c_pp[6] c_pp[7] c_pp[8]\n"
        "dump_modify c format float %.17g\nrun 0\n";
  std::ofstream(dir.path() + "/in.walls") << in.str();
  lmp::run_lmp(exe, dir, "in.walls");
  const auto script = interop::read_lammps_script(dir.path() + "/log.lammps");  // echoed input
  interop::LammpsImportOptions opt;
  opt.script = &script;
  opt.static_threshold = 1e300;  // a short settling: moving grains, the identities still hold
  interop::LammpsImportReport rep;
  const auto st =
      interop::import_lammps(dir.path() + "/atoms.dump", dir.path() + "/contacts.dump", opt, &rep);
  REQUIRE(st.walls.size() == 3);
  CHECK(st.walls[0].name == "sides_lo");
  CHECK(st.walls[1].name == "sides_hi");
  CHECK(st.walls[2].name == "floor");
  std::vector<int> per_wall(3, 0);
  for (const auto& c : st.contacts)
    if (c.j < 0) ++per_wall[static_cast<std::size_t>(c.wall)];
  MESSAGE("wall contacts: left " << per_wall[0] << ", right " << per_wall[1] << ", floor "
                                 << per_wall[2] << "; " << rep.pairs << " pairs");
  CHECK(per_wall[2] > 0);
  CHECK(per_wall[0] + per_wall[1] > 0);
  CHECK(rep.force_mismatch < 1e-13);  // one force evaluation, 17 digits: round-off
  const ContactNetwork n = ensemble::reducers::network_from_state(st);
  CHECK(n.gravity == 1.0);
  const auto wb = ensemble::reducers::weight_balance(n);
  // boundary load - sum m a_z = weight: Newton's third law over the dumped forces, round-off
  CHECK(std::fabs(wb.error()) < 1e-12);
  const auto g = ensemble::reducers::build_walk_graph(n, {});
  const auto sw = ensemble::reducers::exact_sweep(n, g);
  CHECK(std::fabs(sw.conservation_error()) < 1e-12);  // walls + stranded = weight
  CHECK(sw.wall_load[2] > 0.5 * sw.weight);           // the floor carries most
}

// ---- a slot silo settled in LAMMPS ------------------------------------------------------

namespace {

// The documented example (examples/lammps/in.slot_silo, slot_silo.json), run as shipped: a
// slot 8 d_p wide, bumpy base and walls of frozen type-2 spheres, 168 grains settled for
// 200000 steps (kinetic energy printed every 100 steps over the last 10000), both dumps at the
// setup of `run 0` with newton on. Appended here: LAMMPS continues for kContinue steps.
constexpr std::int64_t kContinue = 2000;
constexpr double kPeriod = 6;  // the example's box along y

std::string example(const char* name) {
  return std::string(FORCELINE_SOURCE_DIR) + "/examples/lammps/" + name;
}

std::string silo_input() {
  std::ostringstream s;
  s << test::read_text(example("in.slot_silo"))
    << "# appended by the test: LAMMPS continues the snapshot\nundump atoms\nundump contacts\n"
    << "dump b all custom " << kContinue
    << " continued.dump id x y z\ndump_modify b sort id format float %.17g\n"
    << "run " << kContinue << "\n";
  return s.str();
}

// The largest total kinetic energy (translational + rotational) printed after the marker.
double window_max_ke(const std::string& log) {
  std::ifstream in(log);
  std::string line;
  bool after = false, table = false;
  double m = 0;
  while (std::getline(in, line)) {
    if (line.rfind("FORCELINE_WINDOW", 0) == 0) after = true;
    if (!after) continue;
    if (line.rfind("Step", 0) == 0 || line.find(" Step ") != std::string::npos) {
      table = true;
      continue;
    }
    if (line.rfind("Loop time", 0) == 0) break;
    if (!table) continue;
    std::istringstream ss(line);
    double step = 0, tke = 0, rke = 0;
    if (ss >> step >> tke >> rke) m = std::max(m, tke + rke);
  }
  return m;
}

}  // namespace

TEST_CASE("LAMMPS slot silo with bumpy walls: imported, analysed, weight on the frozen spheres") {
  const std::string exe = lmp::lmp_or_skip();
  if (exe.empty()) return;
  const auto t0 = std::chrono::steady_clock::now();
  lmp::TempDir dir;
  std::ofstream(dir.path() + "/in.silo") << silo_input();
  lmp::run_lmp(exe, dir, "in.silo");
  const auto t1 = std::chrono::steady_clock::now();
  const std::string atoms = dir.path() + "/atoms.dump", contacts = dir.path() + "/contacts.dump";
  const std::string exp_path = example("slot_silo.json");
  const std::string ens = dir.path() + "/ensemble";
  const std::string state = ens + "/realisation_00000/state.h5";

  // the command line, as a user would: import into an ensemble folder, then analyse it
  const std::string log1 = dir.path() + "/import.log";
  const int rc = test::wait_exit(
      test::spawn({"import-lammps", atoms, contacts, "--out", state, "--lammps-input",
                   dir.path() + "/in.silo", "--experiment", exp_path},
                  log1));
  REQUIRE_MESSAGE(rc == 0, test::read_text(log1));
  MESSAGE("forceline import-lammps:\n" << test::read_text(log1));
  CHECK(std::filesystem::exists(ens + "/experiment.json"));
  const std::string log2 = dir.path() + "/analyse.log";
  const int rc2 = test::wait_exit(test::spawn({"analyse", ens}, log2));
  CHECK_MESSAGE(rc2 == 0, test::read_text(log2));
  CHECK(std::filesystem::exists(ens + "/analysis.h5"));

  const ensemble::ParticleState st = ensemble::read_state(state);
  const ensemble::Experiment e = ensemble::read_experiment(ens + "/experiment.json");
  std::size_t frozen = 0;
  for (std::size_t i = 0; i < st.particles.size(); ++i) frozen += st.particles.frozen(i);
  CHECK(st.particles.size() - frozen == static_cast<std::size_t>(e.deposition.count));
  CHECK(st.is_static);  // KE per grain below the experiment's 1e-8 at the snapshot
  const ContactNetwork n = ensemble::reducers::network_from_state(st);
  const auto wb = ensemble::reducers::weight_balance(n);
  const double W = wb.weight;

  // (1) Newton over the dumped forces: boundary load B = W + sum_i m_i a_z,i. One force
  // evaluation, newton on, 17 digits: round-off of sums of ~1e3 forces of O(1-10), 1e-12 of W
  CHECK(std::fabs(wb.error()) < 1e-12);
  // (2) the static balance, B = W, holds to what the motion left allows. A grain whose
  // residual force is F_i sits off its equilibrium by F_i / k, with k at most z_max k_n in
  // the stiffest direction of its cage of contacts (z_max: the most contacts of any grain),
  // so it stores at least F_i^2 / (2 z_max k_n); in the damped oscillations of the settled
  // packing that energy and the kinetic energy trade places, so it is below the largest
  // kinetic energy over the last window (1.5 time units, hundreds of contact times), doubled
  // for safety: E. Summing, |B - W| = |sum F_i| <= sum sqrt(2 z_max k_n E_i)
  // <= sqrt(2 z_max k_n N E) (Cauchy-Schwarz).
  const double ke_max = window_max_ke(dir.path() + "/log.lammps");
  REQUIRE(ke_max > 0);
  std::vector<int> z(n.particles(), 0);
  for (std::size_t k = 0; k < n.contacts(); ++k) {
    ++z[static_cast<std::size_t>(n.a[k])];
    if (n.b[k] >= 0) ++z[static_cast<std::size_t>(n.b[k])];
  }
  int z_max = 0;
  for (std::size_t i = 0; i < n.particles(); ++i)
    if (!n.frozen[i]) z_max = std::max(z_max, z[i]);
  const double N = static_cast<double>(st.particles.size() - frozen);
  const double tol = std::sqrt(2 * z_max * e.model.contact.kn * N * 2 * ke_max) / W;
  const double balance = (wb.boundary - W) / W;
  MESSAGE("LAMMPS silo: N " << N << ", z_max " << z_max << ", largest KE over the last window "
                            << ke_max << ", (B - W)/W " << balance << " (bound " << tol
                            << "), Newton identity " << wb.error());
  CHECK(std::fabs(balance) <= tol);
  CHECK(std::fabs(balance - wb.residual / W) < 1e-12);  // it is the residual, exactly
  // (3) the random walks deliver all the weight to the frozen spheres (there is no analytic
  // wall), less what is stranded on grains with nothing below: one top-down sweep, round-off
  const auto g = ensemble::reducers::build_walk_graph(n, {});
  const auto sw = ensemble::reducers::exact_sweep(n, g);
  CHECK(sw.wall_load.empty());
  CHECK(std::fabs(sw.frozen_load + sw.stranded - W) <= 1e-12 * W);
  MESSAGE("random walks: frozen load + stranded - weight = "
          << (sw.frozen_load + sw.stranded - W) / W << " of the weight; stranded "
          << sw.stranded / W << " (" << sw.stranded_particles << " grains)");
  // analyse reports the same balances
  const auto r = ensemble::reducers::analyse_states(e, {state}, {});
  CHECK(std::fabs(r.balance_error[0]) < 1e-12);
  CHECK(std::fabs(r.walk_conservation[0]) < 1e-12);

  // (4) continued: forceline advance from the imported dumps with the shear history rebuilt
  // from the tangential forces, against LAMMPS continuing the same state; and with the history
  // reset, for scale
  nlohmann::json cfg = e.source;  // the model keys of the experiment
  for (const char* k : {"name", "geometry", "dimension", "scale", "seed", "axis", "bumpy_base",
                        "bumpy_side_walls", "deposition", "stop"})
    cfg.erase(k);
  cfg["steps"] = kContinue;
  const std::string cfg_path = test::write_json(dir.path() + "/advance.json", cfg);
  auto advance = [&](bool rebuild, const std::string& out) {
    std::vector<std::string> a{"advance", cfg_path, "--in",           atoms,
                               "--out",   out,      "--frozen-types", "2"};
    if (rebuild)
      a.insert(a.end(), {"--contacts", contacts, "--lammps-input", dir.path() + "/in.silo"});
    const std::string log = out + ".log";
    const int code = test::wait_exit(test::spawn(a, log));
    REQUIRE_MESSAGE(code == 0, test::read_text(log));
    return test::read_text(log);
  };
  const std::string with = advance(true, dir.path() + "/rebuilt.dump");
  const std::string without = advance(false, dir.path() + "/reset.dump");
  CHECK(with.find("shear history rebuilt") != std::string::npos);
  CHECK(without.find("shear history starts at zero") != std::string::npos);
  const Named ref = last_frame(dir.path() + "/continued.dump");
  auto deviation = [&](const std::string& path) {
    const Named f = last_frame(path);
    REQUIRE(f["id"] == ref["id"]);
    double d = 0;
    for (const char* x : {"x", "y", "z"})
      for (std::size_t i = 0; i < ref["id"].size(); ++i) {
        double e = f[x][i] - ref[x][i];
        if (std::string(x) == "y") e -= kPeriod * std::round(e / kPeriod);
        d = std::max(d, std::fabs(e));
      }
    return d;
  };
  const double d_rebuilt = deviation(dir.path() + "/rebuilt.dump");
  const double d_reset = deviation(dir.path() + "/reset.dump");
  MESSAGE("continued " << kContinue << " steps: forceline with the rebuilt history is " << d_rebuilt
                       << " d_p from LAMMPS, with the history reset " << d_reset << " d_p");
  // the same model and state; the codes differ in summation order and in the history's last
  // ulp (s = -F_t / k_t), which a settled packing does not amplify over 2000 steps: 1e-10 d_p
  CHECK(d_rebuilt < 1e-10);
  // reset: the tangential springs start from zero and the grains slip by ~F_t / k_t
  CHECK(d_reset > 100 * d_rebuilt);
  const auto t2 = std::chrono::steady_clock::now();
  MESSAGE("LAMMPS settling " << std::chrono::duration<double>(t1 - t0).count()
                             << " s, import + analysis + continuation "
                             << std::chrono::duration<double>(t2 - t1).count() << " s");
}
