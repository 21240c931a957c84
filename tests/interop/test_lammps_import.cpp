// Importing LAMMPS packings (issue 11), without LAMMPS itself: the dump parser on hand-made
// dumps (columns in any order, c_ID[k] through the input script, missing columns, dropped
// pairs, wall contacts, bad input), a forceline state written as LAMMPS dumps and imported
// back (the reducers agree to round-off), and the shear history rebuilt from the tangential
// forces (a continued state keeps its friction). tests/interop/test_lammps_import_lmp.cpp
// has the checks against packings made by `lmp`.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "core/shear_history.hpp"
#include "ensemble/ensemble_runner.hpp"
#include "ensemble/ensemble_support.hpp"
#include "ensemble/realisation_runner.hpp"
#include "ensemble/reducers/analysis.hpp"
#include "interop/lammps_dump.hpp"
#include "interop/lammps_export.hpp"
#include "interop/lammps_import.hpp"

using namespace forceline;
using interop::LammpsImportOptions;
using interop::LammpsImportReport;

namespace {

// One frame of a dump, written from a table: `item` is "ATOMS" or "ENTRIES".
void write_frame(const std::string& path, const char* item, const std::vector<std::string>& cols,
                 const std::vector<std::vector<double>>& rows, std::int64_t step = 100) {
  std::ofstream f(path);
  f << "ITEM: TIMESTEP\n"
    << step << "\nITEM: NUMBER OF " << (std::string(item) == "ATOMS" ? "ATOMS" : "ENTRIES") << "\n"
    << rows.size() << "\nITEM: BOX BOUNDS ff ff ff\n-5 5\n-5 5\n-5 5\nITEM: " << item;
  for (const auto& c : cols) f << ' ' << c;
  f << '\n';
  char buf[64];
  for (const auto& r : rows) {
    for (std::size_t k = 0; k < r.size(); ++k) {
      std::snprintf(buf, sizeof buf, "%s%.17g", k ? " " : "", r[k]);
      f << buf;
    }
    f << '\n';
  }
}

// A table with named columns, written in any column order.
struct Table {
  std::vector<std::string> cols;
  std::vector<std::vector<double>> rows;
  Table permuted(const std::vector<std::string>& order) const {
    Table t;
    t.cols = order;
    for (const auto& r : rows) {
      std::vector<double> q;
      for (const auto& c : order) {
        const auto it = std::find(cols.begin(), cols.end(), c);
        q.push_back(it == cols.end() ? 0.0 : r[static_cast<std::size_t>(it - cols.begin())]);
      }
      t.rows.push_back(q);
    }
    return t;
  }
  Table without(const std::string& col) const {
    std::vector<std::string> order;
    for (const auto& c : cols)
      if (c != col) order.push_back(c);
    return permuted(order);
  }
};

// Four atoms: 1 and 2 mobile and touching; 3 and 4 frozen (type 2), touching each other;
// 3 touches 1 from below; 1 and 4 are neighbours that do not touch.
Table atoms_table() {
  return {{"id", "type", "x", "y", "z", "radius", "mass"},
          {{1, 1, 0, 0, 0, 0.5, 1.0},
           {2, 1, 0.9, 0, 0, 0.5, 1.1},
           {3, 2, 0, 0, -0.95, 0.5, 1.0},
           {4, 2, -0.95, 0, -0.95, 0.5, 1.0}}};
}

// The pairs as compute property/local + pair/local list them: the normal force on patom1
// along r_1 - r_2, the tangential force across it.
Table contacts_table() {
  return {{"patom1", "patom2", "dist", "fx", "fy", "fz", "p1", "p2", "p3", "p4"},
          {{1, 2, 0.9, -18000, 0, 0, 0, 3, -2, std::sqrt(13.0)},
           {3, 1, 0.95, 0, 0, -10000, 1, 0, 0, 1},
           {3, 4, 0.95, 500, 0, 0, 0, 0, 0, 0},
           {1, 4, std::sqrt(2 * 0.95 * 0.95), 0, 0, 0, 0, 0, 0, 0}}};
}

struct Files {
  std::string dir, atoms, contacts, script;
};

Files write_case(const std::string& name, const Table& atoms, const Table& contacts,
                 const std::string& script = "") {
  Files f;
  f.dir = test::scratch("lammps_import_" + name);
  f.atoms = f.dir + "/atoms.dump";
  f.contacts = f.dir + "/contacts.dump";
  write_frame(f.atoms, "ATOMS", atoms.cols, atoms.rows);
  write_frame(f.contacts, "ENTRIES", contacts.cols, contacts.rows);
  if (!script.empty()) {
    f.script = f.dir + "/in.lammps";
    std::ofstream(f.script) << script;
  }
  return f;
}

// The error message of an import, "" when it succeeds.
std::string import_error(const Files& f, LammpsImportOptions opt,
                         const interop::LammpsScript* script = nullptr) {
  opt.script = script;
  try {
    interop::import_lammps(f.atoms, f.contacts, opt);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

LammpsImportOptions frozen_type_2() {
  LammpsImportOptions o;
  o.frozen_types = {2};
  o.assume_static = true;
  return o;
}

// The two contacts of the four-atom case, whatever order the columns came in.
void check_four_atom_state(const ensemble::ParticleState& s, const LammpsImportReport& rep) {
  CHECK(rep.rows == 4);
  CHECK(rep.pairs == 2);
  CHECK(rep.not_touching == 1);  // (1, 4): neighbours, 1.34 apart
  CHECK(rep.frozen_pairs == 1);  // (3, 4): both frozen
  REQUIRE(s.particles.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) CHECK(s.particles.id[i] == static_cast<std::int64_t>(i + 1));
  CHECK(s.particles.mass[1] == 1.1);
  CHECK(!s.particles.frozen(0));
  CHECK(s.particles.frozen(2));
  CHECK(s.particles.frozen(3));
  REQUIRE(s.contacts.size() == 2);
  const auto& a = s.contacts[0];  // (1, 2): in canonical order first (its atom 1 has index 0)
  CHECK(a.i == 0);
  CHECK(a.j == 1);
  CHECK(a.nx == -1.0);
  CHECK(a.fnx == -18000);
  CHECK(a.fty == 3);
  CHECK(a.ftz == -2);
  CHECK(a.overlap == doctest::Approx(0.1).epsilon(1e-15));
  const auto& b = s.contacts[1];  // (3, 1): force on atom 3, normal from 1 to 3
  CHECK(b.i == 2);
  CHECK(b.j == 0);
  CHECK(b.nz == -1.0);
  CHECK(b.fnz == -10000);
  CHECK(b.ftx == 1);
  // no fx fy fz in the atoms dump: atom 1's residual force is rebuilt from its contacts and
  // its weight (-18000 + 3 - 2 from atom 2; +10000 - 1 the reaction of atom 3's contact)
  CHECK(!rep.has_forces);
  CHECK(s.particles.fx[0] == -18000 - 1);
  CHECK(s.particles.fz[0] == -2 + 10000 - 1.0);
}

}  // namespace

TEST_CASE(
    "import-lammps parser: columns are found by name in any order, non-touching pairs dropped") {
  const Table atoms = atoms_table().permuted({"radius", "z", "id", "mass", "y", "type", "x"});
  const Table contacts = contacts_table().permuted(
      {"p3", "fz", "patom2", "dist", "p1", "index", "fx", "patom1", "p2", "fy", "p4"});
  const Files f = write_case("permuted", atoms, contacts);
  LammpsImportReport rep;
  const auto s = interop::import_lammps(f.atoms, f.contacts, frozen_type_2(), &rep);
  check_four_atom_state(s, rep);
  CHECK(s.is_static);  // --assume-static: the dump has no velocities
  // the same from the natural order
  const Files g = write_case("natural", atoms_table(), contacts_table());
  LammpsImportReport rep2;
  check_four_atom_state(interop::import_lammps(g.atoms, g.contacts, frozen_type_2(), &rep2), rep2);
}

TEST_CASE("import-lammps parser: c_ID[k] columns are named by the computes of the input script") {
  Table c = contacts_table();
  c.cols = {"c_pl[1]", "c_pl[2]", "c_pp[1]", "c_pp[2]", "c_pp[3]",
            "c_pp[4]", "c_pp[5]", "c_pp[6]", "c_pp[7]", "c_pp[8]"};
  const std::string script =
      "units lj  # reduced units\n"
      "compute pl all property/local patom1 patom2\n"
      "compute pp all pair/local dist fx fy fz &\n"
      "        p1 p2 p3 p4 cutoff radius\n"
      "group base id 3:4\n"
      "fix 1 base freeze\n"
      "fix g all gravity 1.0 vector 0 0 -1\n";
  const Files f = write_case("computes", atoms_table(), c, script);
  const auto sc = interop::read_lammps_script(f.script);
  LammpsImportOptions o;
  o.assume_static = true;
  o.script = &sc;
  LammpsImportReport rep;
  // frozen atoms: the group of fix freeze (ids 3:4), the default with a script
  check_four_atom_state(interop::import_lammps(f.atoms, f.contacts, o, &rep), rep);

  SUBCASE("without the script the error names the compute and the option") {
    const std::string e = import_error(f, frozen_type_2());
    CHECK(e.find(f.contacts) != std::string::npos);
    CHECK(e.find("c_pl[1]") != std::string::npos);
    CHECK(e.find("compute pl") != std::string::npos);
    CHECK(e.find("--lammps-input") != std::string::npos);
  }
  SUBCASE("a compute with fewer values than the header asks for") {
    const auto short_script = interop::parse_lammps_script(
        "compute pl all property/local patom1 patom2\ncompute pp all pair/local dist fx fy\n",
        "short.in");
    const std::string e = import_error(f, frozen_type_2(), &short_script);
    CHECK(e.find("c_pp[4]") != std::string::npos);
    CHECK(e.find("short.in:2") != std::string::npos);
  }
  SUBCASE("frozen by a group given by type") {
    const auto by_type = interop::parse_lammps_script(script + "group walls type <> 2 3\n", "t.in");
    LammpsImportOptions q;
    q.assume_static = true;
    q.frozen_group = "walls";
    q.script = &by_type;
    LammpsImportReport r2;
    check_four_atom_state(interop::import_lammps(f.atoms, f.contacts, q, &r2), r2);
  }
}

TEST_CASE("import-lammps parser: a missing required column is named with its file") {
  SUBCASE("contacts without p2 (the tangential force, y)") {
    const Files f = write_case("no_p2", atoms_table(), contacts_table().without("p2"));
    const std::string e = import_error(f, frozen_type_2());
    CHECK(e.find(f.contacts) != std::string::npos);
    CHECK(e.find("'p2'") != std::string::npos);
    CHECK(e.find("tangential") != std::string::npos);
  }
  SUBCASE("contacts without patom1") {
    const Files f = write_case("no_patom1", atoms_table(), contacts_table().without("patom1"));
    const std::string e = import_error(f, frozen_type_2());
    CHECK(e.find(f.contacts) != std::string::npos);
    CHECK(e.find("'patom1'") != std::string::npos);
  }
  SUBCASE("atoms without radius") {
    const Files f = write_case("no_radius", atoms_table().without("radius"), contacts_table());
    const std::string e = import_error(f, frozen_type_2());
    CHECK(e.find(f.atoms) != std::string::npos);
    CHECK(e.find("'radius'") != std::string::npos);
  }
  SUBCASE("atoms without type, frozen types asked for") {
    const Files f = write_case("no_type", atoms_table().without("type"), contacts_table());
    const std::string e = import_error(f, frozen_type_2());
    CHECK(e.find(f.atoms) != std::string::npos);
    CHECK(e.find("'type'") != std::string::npos);
  }
  SUBCASE("the dumps swapped") {
    Files f = write_case("swapped", atoms_table(), contacts_table());
    std::swap(f.atoms, f.contacts);
    const std::string e = import_error(f, frozen_type_2());
    CHECK(e.find("ITEM: ENTRIES") != std::string::npos);
  }
}

TEST_CASE("import-lammps parser: bad contact rows are refused naming the pair and the problem") {
  auto with_row = [](std::size_t k, std::vector<double> row) {
    Table t = contacts_table();
    t.rows[k] = std::move(row);
    return t;
  };
  struct Case {
    const char* name;
    Table contacts;
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"unknown_atom", with_row(0, {1, 9, 0.9, -1, 0, 0, 0, 0, 0, 0}), "atom id 9 is not in"},
      {"duplicate", with_row(3, {2, 1, 0.9, 18000, 0, 0, 0, -3, 2, 0}), "appears twice"},
      {"force_apart", with_row(3, {1, 4, std::sqrt(2 * 0.95 * 0.95), 5, 0, 0, 0, 0, 0, 0}),
       "does not touch"},
      {"not_normal", with_row(0, {1, 2, 0.9, -18000, 900, 0, 0, 3, -2, 0}),
       "not along the line of centres"},
      {"wrong_dist", with_row(0, {1, 2, 0.7, -18000, 0, 0, 0, 3, -2, 0}), "apart in"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.name);
    const Files f = write_case(std::string("bad_") + c.name, atoms_table(), c.contacts);
    const std::string e = import_error(f, frozen_type_2());
    CHECK(e.find(f.contacts) != std::string::npos);
    CHECK(e.find(c.expect) != std::string::npos);
  }
}

TEST_CASE("import-lammps parser: a pair with a force whose overlap the digits lost is a contact") {
  // 6-digit dumps round a tiny overlap away: distance == R1 + R2, yet LAMMPS gave a force
  // (gran/* styles give exactly zero beyond contact), so the pair touched
  Table atoms = atoms_table();
  atoms.rows[1][2] = 1.0;  // atom 2 at x = 1: |r_1 - r_2| = R_1 + R_2
  Table contacts = contacts_table();
  contacts.rows[0] = {1, 2, 1.0, -1e-3, 0, 0, 0, 1e-4, 0, 1e-4};
  const Files f = write_case("lost_overlap", atoms, contacts);
  LammpsImportReport rep;
  const auto s = interop::import_lammps(f.atoms, f.contacts, frozen_type_2(), &rep);
  CHECK(rep.pairs == 2);
  CHECK(rep.not_touching == 1);  // (1, 4): no force
  REQUIRE(s.contacts.size() == 2);
  CHECK(s.contacts[0].fnx == -1e-3);
  CHECK(s.contacts[0].overlap == 0.0);  // not negative: a Hertz history rebuild takes its root
}

TEST_CASE("import-lammps parser: fix wall/gran contacts become wall contacts of the right plane") {
  // atom 5 rests on the lower plane z = -2, atom 6 touches the upper one z = 3 (one fix, both)
  Table atoms{{"id", "type", "x", "y", "z", "radius", "mass", "f_w[1]", "f_w[2]", "f_w[3]",
               "f_w[4]", "f_w[5]", "f_w[6]", "f_w[7]", "f_w[8]"},
              {{5, 1, 2, 0, -1.55, 0.5, 1.0, 1, 0.3, 0, 2000, 2, 0, -2, 0.5},
               {6, 1, -2, 1, 2.6, 0.5, 1.0, 1, 0, 0, -3000, -2, 1, 3, 0.5},
               {7, 1, 0, 0, 0, 0.5, 1.0, 0, 0, 0, 0, 0, 0, 0, 0}}};
  Table contacts{{"patom1", "patom2", "fx", "fy", "fz", "p1", "p2", "p3"}, {}};
  const std::string script =
      "fix w all wall/gran hooke/history 2e5 NULL 50 NULL 0.3 0 zplane -2 3 contacts\n"
      "fix g all gravity 1 vector 0 0 -1\n";
  const Files f = write_case("walls", atoms, contacts, script);
  const auto sc = interop::read_lammps_script(f.script);
  LammpsImportOptions o;
  o.assume_static = true;
  o.script = &sc;
  LammpsImportReport rep;
  const auto s = interop::import_lammps(f.atoms, f.contacts, o, &rep);
  CHECK(rep.wall_contacts == 2);
  REQUIRE(s.walls.size() == 2);
  CHECK(s.walls[0].name == "w_lo");
  CHECK(s.walls[0].position == -2);
  CHECK(s.walls[0].mu == 0.3);
  CHECK(s.walls[1].name == "w_hi");
  REQUIRE(s.contacts.size() == 2);
  const auto& lo = s.contacts[0];
  CHECK(lo.j == -1);
  CHECK(lo.wall == 0);
  CHECK(lo.nz == 1.0);
  CHECK(lo.fnz == 2000);  // the normal part of the total force the fix reports
  CHECK(lo.ftx == 0.3);   // and the rest, across the normal
  CHECK(lo.overlap == doctest::Approx(0.05).epsilon(1e-13));
  const auto& hi = s.contacts[1];
  CHECK(hi.wall == 1);
  CHECK(hi.nz == -1.0);
  CHECK(hi.fnz == -3000);
  CHECK(s.wall_forces[0][2] == 2000);

  SUBCASE("a wall fix without the contacts keyword is refused") {
    const auto no_contacts = interop::parse_lammps_script(
        "fix w all wall/gran hooke/history 2e5 NULL 50 NULL 0.3 0 zplane -2 3\n", "nc.in");
    const std::string e = import_error(f, {}, &no_contacts);
    CHECK(e.find("nc.in") != std::string::npos);
    CHECK(e.find("contacts") != std::string::npos);
  }
  SUBCASE("the wall columns without the script are refused") {
    const std::string e = import_error(f, {});
    CHECK(e.find("f_w[1..8]") != std::string::npos);
  }
  SUBCASE("region walls are refused") {
    const auto region = interop::parse_lammps_script(
        script + "fix r all wall/gran/region hooke/history 2e5 NULL 50 NULL 0.3 0 region box\n",
        "r.in");
    CHECK(import_error(f, {}, &region).find("wall/gran/region") != std::string::npos);
  }
}

TEST_CASE("import-lammps: the documented LAMMPS example's experiment and input read") {
  const std::string dir = std::string(FORCELINE_SOURCE_DIR) + "/examples/lammps/";
  const auto e = ensemble::read_experiment(dir + "slot_silo.json");
  CHECK(e.geometry == ensemble::Geometry::silo);
  const auto s = interop::read_lammps_script(dir + "in.slot_silo");
  CHECK(s.freeze_group == "bumpy");
  REQUIRE(s.gravity);
  CHECK(*s.gravity == 1.0);
  REQUIRE(s.compute("pp"));
  CHECK(s.compute("pp")->keywords ==
        std::vector<std::string>{"dist", "fx", "fy", "fz", "p1", "p2", "p3", "p4"});
  REQUIRE(s.timestep);
  CHECK(*s.timestep == e.model.dt);
  REQUIRE(s.pair);
  CHECK(s.pair->kn == e.model.contact.kn);
  CHECK(s.pair->mu == e.model.contact.mu);
}

TEST_CASE("import-lammps script reader: unreadable commands are named with file and line") {
  CHECK_THROWS_WITH_AS(interop::parse_lammps_script("\n\nfix g all gravity 1 chute 20\n", "a.in"),
                       doctest::Contains("a.in:3"), std::runtime_error);
  CHECK_THROWS_WITH_AS(interop::parse_lammps_script(
                           "pair_style gran/hooke/history 2e5 NULL fifty NULL 0.5 0\n", "b.in"),
                       doctest::Contains("gamma_n"), std::runtime_error);
  // a line with a variable is left out (log.lammps echoes it again with the value)
  const auto s = interop::parse_lammps_script(
      "variable k equal 2e5\npair_style gran/hooke/history ${k} NULL 50 NULL 0.5 0\n"
      "pair_style gran/hooke/history 2e5 NULL 50 NULL 0.5 0\n",
      "c.in");
  REQUIRE(s.pair);
  CHECK(s.pair->kt == doctest::Approx(2.0 / 7.0 * 2e5));
  CHECK(s.pair->gamma_t == 0);  // dampflag 0
  CHECK(s.skipped_variable_lines == std::vector<int>{2});
}

// ---- a forceline state through LAMMPS dumps and back ---------------------------------------

namespace {

// tiny_box with a bumpy base of frozen spheres instead of the analytic floor: the state then
// has frozen particles (base tractions), analytic side walls (wall contacts) and friction.
nlohmann::json bumpy_box() {
  nlohmann::json j = test::tiny_box();
  j["name"] = "tiny_bumpy_box";
  j["walls"] = nlohmann::json::array({j["walls"][1], j["walls"][2]});
  j["bumpy_base"] = {{"top", 0}, {"x", {-4.5, 4.5}}};
  return j;
}

// Largest |a - b| relative to the largest |a| (absolute where a is all zeros).
template <class T>
double rel_diff(const std::vector<T>& a, const std::vector<T>& b) {
  if (a.size() != b.size()) return INFINITY;
  double d = 0, s = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double x = static_cast<double>(a[k]), y = static_cast<double>(b[k]);
    if (std::isnan(x) != std::isnan(y)) return INFINITY;
    if (std::isnan(x)) continue;
    d = std::max(d, std::fabs(x - y));
    s = std::max(s, std::fabs(x));
  }
  return s > 0 ? d / s : d;
}

struct Ensemble {
  ensemble::Experiment e;
  std::string state;
};

const Ensemble& bumpy_ensemble() {
  static const Ensemble ens = [] {
    // ctest runs the two test cases that share it as separate processes, possibly at once:
    // a folder per process (a shared one was removed under the other's feet)
    const std::string dir = test::scratch("lammps_roundtrip_run_" + std::to_string(getpid()));
    ensemble::EnsembleOptions o;
    o.experiment = test::write_json(dir + "/bumpy.json", bumpy_box());
    o.out = dir + "/out";
    o.realisations = 1;
    o.progress = nullptr;
    o.progress_mode = 0;
    o.checkpoint_wall = 0;
    REQUIRE(ensemble::run_ensemble(o).ok());
    return Ensemble{ensemble::read_experiment(o.out + "/experiment.json"),
                    ensemble::realisation_dir(o.out, 0) + "/state.h5"};
  }();
  return ens;
}

}  // namespace

TEST_CASE("a forceline state written as LAMMPS dumps and imported back gives the same analysis") {
  const auto& ens = bumpy_ensemble();
  const auto& e = ens.e;
  // the reference: forceline's own state, in the canonical order an import produces (the
  // Monte-Carlo walks follow the order of particles and contacts)
  ensemble::ParticleState ref = ensemble::read_state(ens.state);
  REQUIRE(ref.is_static);
  interop::canonical_order(ref);
  const std::string a = test::scratch("lammps_roundtrip_a_" + std::to_string(getpid()));
  const std::string b = test::scratch("lammps_roundtrip_b_" + std::to_string(getpid()));
  std::filesystem::create_directories(ensemble::realisation_dir(a, 0));
  std::filesystem::create_directories(ensemble::realisation_dir(b, 0));
  const std::string state_a = ensemble::realisation_dir(a, 0) + "/state.h5";
  const std::string state_b = ensemble::realisation_dir(b, 0) + "/state.h5";
  ensemble::write_state(state_a, ref);

  const std::string atoms = b + "/atoms.dump", contacts = b + "/contacts.dump",
                    script = b + "/in.forceline";
  interop::write_lammps_dumps(ref, e.model.contact, 1.0, atoms, contacts, script);
  const auto sc = interop::read_lammps_script(script);
  LammpsImportOptions opt;
  opt.script = &sc;  // the frozen base: its fix freeze group; the side walls: fix wall/gran
  opt.experiment = &e;
  LammpsImportReport rep;
  const ensemble::ParticleState imp = interop::import_lammps(atoms, contacts, opt, &rep);
  ensemble::write_state(state_b, imp);

  std::size_t frozen = 0, wall_contacts = 0;
  for (std::size_t i = 0; i < ref.particles.size(); ++i) frozen += ref.particles.frozen(i);
  for (const auto& c : ref.contacts) wall_contacts += c.j < 0;
  REQUIRE(frozen > 0);
  REQUIRE(wall_contacts > 0);
  CHECK(rep.frozen == frozen);
  CHECK(rep.wall_contacts == wall_contacts);
  CHECK(imp.is_static);
  REQUIRE(imp.contacts.size() == ref.contacts.size());
  REQUIRE(imp.particles.size() == ref.particles.size());
  // forces written with 17 digits read back exactly; the normals are rebuilt from positions by
  // the force loop's own arithmetic; wall contacts go through LAMMPS' total force and contact
  // point, which rounds (a few ulps)
  double dn = 0, df = 0;
  for (std::size_t k = 0; k < ref.contacts.size(); ++k) {
    const auto &p = ref.contacts[k], &q = imp.contacts[k];
    REQUIRE(p.i == q.i);
    REQUIRE(p.j == q.j);
    REQUIRE(p.wall == q.wall);
    dn = std::max({dn, std::fabs(p.nx - q.nx), std::fabs(p.ny - q.ny), std::fabs(p.nz - q.nz)});
    df = std::max(
        {df, std::fabs(p.fnx + p.ftx - q.fnx - q.ftx), std::fabs(p.fnz + p.ftz - q.fnz - q.ftz)});
  }
  MESSAGE("round trip: largest normal difference " << dn << ", total force difference " << df
                                                   << " (forces up to ~10 m_p g)");
  CHECK(rep.force_mismatch < 1e-12);  // the dumped forces are those of the same evaluation

  ensemble::reducers::AnalysisOptions aopt;
  const auto ra = ensemble::reducers::analyse_states(e, {state_a}, aopt);
  const auto rb = ensemble::reducers::analyse_states(e, {state_b}, aopt);
  // round-off of the wall contacts' normal/tangential split only: 1e-12 relative
  constexpr double tol = 1e-12;
  double worst = 0;
  auto same = [&](const char* what, double d) {
    CAPTURE(what);
    CHECK(d <= tol);
    worst = std::max(worst, d);
  };
  same("fields.line_c", rel_diff(ra.fields.line_c, rb.fields.line_c));
  same("fields.line_z", rel_diff(ra.fields.line_z, rb.fields.line_z));
  same("fields.rw_c", rel_diff(ra.fields.rw_c, rb.fields.rw_c));
  same("fields.rw_z", rel_diff(ra.fields.rw_z, rb.fields.rw_z));
  same("fields.s_zz", rel_diff(ra.fields.s_zz, rb.fields.s_zz));
  same("fields.s_cz", rel_diff(ra.fields.s_cz, rb.fields.s_cz));
  same("fields.s_cc", rel_diff(ra.fields.s_cc, rb.fields.s_cc));
  same("fields.fab_zz", rel_diff(ra.fields.fab_zz, rb.fields.fab_zz));
  same("fields.contacts", rel_diff(ra.fields.contacts, rb.fields.contacts));
  same("tractions.base_zz", rel_diff(ra.tractions.base_zz, rb.tractions.base_zz));
  same("tractions.base_cz", rel_diff(ra.tractions.base_cz, rb.tractions.base_cz));
  same("tractions.base_rw", rel_diff(ra.tractions.base_rw, rb.tractions.base_rw));
  same("tractions.wall_xz", rel_diff(ra.tractions.wall_xz, rb.tractions.wall_xz));
  same("tractions.wall_rw", rel_diff(ra.tractions.wall_rw, rb.tractions.wall_rw));
  same("drift.sum_dx", rel_diff(ra.drift.sum_dx, rb.drift.sum_dx));
  same("drift.sum_dz", rel_diff(ra.drift.sum_dz, rb.drift.sum_dz));
  same("drift.steps", rel_diff(ra.drift.steps, rb.drift.steps));
  same("diffusivity.var_x", rel_diff(ra.diffusivity.var_x, rb.diffusivity.var_x));
  same("u_profile", rel_diff(ra.u_profile.value, rb.u_profile.value));
  same("residual_fraction", rel_diff(ra.residual_fraction, rb.residual_fraction));
  // the balances are themselves round-off (~1e-16): compared absolutely
  CHECK(std::fabs(ra.balance_error[0] - rb.balance_error[0]) <= tol);
  CHECK(std::fabs(ra.walk_conservation[0] - rb.walk_conservation[0]) <= tol);
  CHECK(ra.height == rb.height);
  MESSAGE("round trip: largest relative difference of the reducers " << worst);
}

TEST_CASE("the shear history rebuilt from tangential forces continues the run with its friction") {
  const auto& ens = bumpy_ensemble();
  // the same realisation run again in memory, to keep its live history
  ensemble::RealisationRunner runner(ens.e, 0);
  const auto res = runner.run();
  REQUIRE(res.is_static);
  core::Simulation& original = runner.simulation();
  original.evaluate_contacts();
  const ensemble::ParticleState st = ensemble::capture_state(original, ens.e.planar);
  const core::SimulationConfig& cfg = original.config();
  double ft_max = 0;
  for (const auto& c : st.contacts) ft_max = std::max(ft_max, std::hypot(c.ftx, c.ftz));
  REQUIRE(ft_max > 0);  // there is friction to keep

  // through LAMMPS dumps, as a LAMMPS packing would come
  const std::string dir = test::scratch("lammps_shear_history");
  interop::write_lammps_dumps(st, cfg.contact, 1.0, dir + "/atoms.dump", dir + "/contacts.dump",
                              dir + "/in.forceline");
  const auto sc = interop::read_lammps_script(dir + "/in.forceline");
  LammpsImportOptions opt;
  opt.script = &sc;
  opt.experiment = &ens.e;
  const auto imp = interop::import_lammps(dir + "/atoms.dump", dir + "/contacts.dump", opt);

  core::Simulation rebuilt(cfg, imp.particles);
  rebuilt.setup();
  const core::ShearRestore rs = core::restore_shear_history(rebuilt, imp.particles, imp.contacts);
  CHECK(rs.missing == 0);
  CHECK(rs.pairs + rs.walls == imp.contacts.size());
  core::Simulation reset(cfg, imp.particles);
  reset.setup();
  reset.evaluate_contacts();

  // the rebuilt network carries the original tangential forces: s = -F_t / k_t inverts
  // F_t = -k_t s to a few ulps
  auto by_ids = [](const core::Particles& p, const std::vector<core::Contact>& cs) {
    std::map<std::pair<std::int64_t, std::int64_t>, std::array<double, 3>> m;
    for (const auto& c : cs) {
      const std::int64_t a = p.id[static_cast<std::size_t>(c.i)];
      const std::int64_t b = c.j < 0 ? -1 - c.wall : p.id[static_cast<std::size_t>(c.j)];
      const double s = a < b || c.j < 0 ? 1.0 : -1.0;  // as the force on the smaller id
      m[{c.j < 0 ? a : std::min(a, b), c.j < 0 ? b : std::max(a, b)}] = {s * c.ftx, s * c.fty,
                                                                         s * c.ftz};
    }
    return m;
  };
  const auto want = by_ids(st.particles, st.contacts);
  const auto got = by_ids(rebuilt.particles(), rebuilt.contacts());
  const auto none = by_ids(reset.particles(), reset.contacts());
  REQUIRE(got.size() == want.size());
  double d_ft = 0, reset_ft = 0;
  for (const auto& [k, v] : want) {
    REQUIRE(got.count(k) == 1);
    for (int a = 0; a < 3; ++a) {
      d_ft = std::max(d_ft, std::fabs(got.at(k)[a] - v[a]));
      reset_ft = std::max(reset_ft, std::fabs(none.at(k)[a]));
    }
  }
  MESSAGE("rebuilt tangential forces differ by " << d_ft / ft_max
                                                 << " of the largest; reset: " << reset_ft);
  CHECK(d_ft <= 1e-12 * ft_max);
  CHECK(reset_ft == 0);

  // continued: the rebuilt run follows the original; the reset one slips
  const std::int64_t steps = 2000;  // 0.8 time units, several contact times
  original.run(steps);
  rebuilt.run(steps);
  reset.run(steps);
  auto max_displacement_difference = [&](const core::Simulation& s) {
    std::map<std::int64_t, std::size_t> at;
    for (std::size_t i = 0; i < original.particles().size(); ++i)
      at[original.particles().id[i]] = i;
    double d = 0;
    const auto& p = s.particles();
    const auto& o = original.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::size_t k = at.at(p.id[i]);
      d = std::max({d, std::fabs(p.x[i] - o.x[k]), std::fabs(p.z[i] - o.z[k])});
    }
    return d;
  };
  const double d_rebuilt = max_displacement_difference(rebuilt);
  const double d_reset = max_displacement_difference(reset);
  MESSAGE("after " << steps << " steps: rebuilt history " << d_rebuilt
                   << " d_p from the original run, reset history " << d_reset << " d_p");
  // rebuilt: the histories differ by ulps, which a static packing does not amplify; 1e-12 d_p
  // leaves three orders of magnitude above double round-off of positions ~5 d_p
  CHECK(d_rebuilt <= 1e-12);
  // reset: the grains slip until the springs reload, by about F_t / k_t (~1e-5 d_p here)
  CHECK(d_reset > 1e3 * std::max(d_rebuilt, 1e-15));
}
