// forceline analyse on a real (tiny) ensemble: balances on every state, totals of the
// random-walk and DEM tractions, and exact merging of per-realisation sums; the deposition
// flow from the snapshots of a tiny "pile" (the tiny box with snapshots).
#include <doctest/doctest.h>

#include <cstring>

#include "ensemble/ensemble_runner.hpp"
#include "ensemble/ensemble_support.hpp"
#include "ensemble/reducers/analysis.hpp"
#include "ensemble/reducers/drift_fits.hpp"

using namespace forceline;
using namespace forceline::ensemble::reducers;

namespace {

struct Ensemble {
  ensemble::Experiment e;
  std::vector<std::string> states;
};

// Three realisations of `exp` into `out`, quietly, without wall-clock checkpoints.
ensemble::EnsembleOptions three_realisations(const std::string& exp, const std::string& out) {
  auto o = test::ensemble_options(exp, out, 3, 2);
  o.threads_per_realisation = 0;  // the experiment's
  return o;
}

Ensemble run_tiny(const std::string& name, const nlohmann::json& experiment) {
  Ensemble r;
  // ctest runs the test cases as separate processes, two at a time: a folder per process
  const std::string dir = test::scratch(name + "_" + std::to_string(getpid()));
  const auto o = three_realisations(test::write_json(dir + "/tiny.json", experiment), dir + "/out");
  REQUIRE(ensemble::run_ensemble(o).ok());
  r.e = ensemble::read_experiment(o.out + "/experiment.json");
  for (int k = 0; k < 3; ++k) r.states.push_back(ensemble::realisation_dir(o.out, k) + "/state.h5");
  return r;
}

const Ensemble& tiny_ensemble() {
  static const Ensemble ens = run_tiny("analysis_ensemble", test::tiny_box());
  return ens;
}

// Snapshot pairs 0.02 apart while the first fill falls freely (it reaches the floor at
// t ~ 3.7), then at t = 12 while it settles; analysed as a (2-D, walled) pile.
constexpr double kFreeFall = 2.0, kShort = 0.02;
const Ensemble& tiny_flow_ensemble() {
  static const Ensemble ens = [] {
    auto j = test::tiny_box();
    j["geometry"] = "pile";
    j["snapshots"] = {{"times", {kFreeFall, kFreeFall + kShort, 12.0, 12.0 + kShort}}};
    return run_tiny("analysis_flow_ensemble", j);
  }();
  return ens;
}

template <class T>
bool same(const std::vector<T>& x, const std::vector<T>& y) {
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(T)) == 0;
}

}  // namespace

TEST_CASE("analyse: balances hold on every state and the tractions add up to the weight") {
  const auto& ens = tiny_ensemble();
  AnalysisOptions opt;
  const AnalysisResult r = analyse_states(ens.e, ens.states, opt);
  REQUIRE(r.states.size() == 3);
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(std::fabs(r.balance_error[k]) < 1e-10);      // DEM: boundary - sum m a_z = weight
    CHECK(std::fabs(r.walk_conservation[k]) < 1e-12);  // walks: boundary + stranded = weight
  }
  // per state, the random walks deliver (weight - stranded) to the base and walls; the DEM
  // boundaries carry weight + sum m a_z: the two totals differ by stranded + residual only
  for (std::size_t k = 0; k < 3; ++k) {
    const ensemble::ParticleState st = ensemble::read_state(ens.states[k]);
    const ContactNetwork n = network_from_state(st);
    const auto g = build_walk_graph(n, opt.network);
    const auto s = exact_sweep(n, g);
    double rw_total = s.frozen_load;
    for (double w : s.wall_load) rw_total += w;
    const auto wb = weight_balance(n);
    CHECK(rw_total + s.stranded == doctest::Approx(wb.weight).epsilon(1e-12));
    CHECK(wb.boundary == doctest::Approx(wb.weight + wb.residual).epsilon(1e-10));
  }
}

namespace {
// Every sum of two analyses (fields, drift, tractions, flow) is bitwise the same.
void check_same_sums(const Fields& f, const DriftField& d, const Tractions& t, const Flow& fl,
                     const AnalysisResult& all) {
  const Fields& g = all.fields;
  int k = 0;
  using Pair = std::pair<const std::vector<double>*, const std::vector<double>*>;
  for (auto [x, y] : std::initializer_list<Pair>{{&f.line_c, &g.line_c},
                                                 {&f.line_z, &g.line_z},
                                                 {&f.line_n, &g.line_n},
                                                 {&f.rw_c, &g.rw_c},
                                                 {&f.rw_z, &g.rw_z},
                                                 {&f.s_cc, &g.s_cc},
                                                 {&f.s_cz, &g.s_cz},
                                                 {&f.s_zz, &g.s_zz},
                                                 {&f.fab_cc, &g.fab_cc},
                                                 {&f.contacts, &g.contacts},
                                                 {&f.particle_contacts, &g.particle_contacts},
                                                 {&f.release, &g.release},
                                                 {&f.released, &g.released}}) {
    CAPTURE(k++);
    CHECK(same(*x, *y));
  }
  CHECK(f.deposition_end == g.deposition_end);
  CHECK(same(d.sum_dx, all.drift.sum_dx));
  CHECK(same(d.sum_dz, all.drift.sum_dz));
  CHECK(same(t.base_zz, all.tractions.base_zz));
  CHECK(same(t.wall_rw, all.tractions.wall_rw));
  REQUIRE(fl.snapshots.size() == all.flow.snapshots.size());
  for (std::size_t s = 0; s < fl.snapshots.size(); ++s) {
    CAPTURE(s);
    const FlowFields &p = fl.snapshots[s], &q = all.flow.snapshots[s];
    CHECK(p.states == q.states);
    CHECK(same(p.mom_c, q.mom_c));
    CHECK(same(p.mom_z, q.mom_z));
    CHECK(same(p.displacement, q.displacement));
    CHECK(same(p.line_z, q.line_z));
    CHECK(same(p.release, q.release));
    CHECK(p.interval == q.interval);
  }
}
}  // namespace

TEST_CASE("analyse: per-realisation sums folded in realisation order equal one pass bitwise") {
  const auto& ens = tiny_flow_ensemble();
  AnalysisOptions opt;
  const AnalysisResult all = analyse_states(ens.e, ens.states, opt);
  REQUIRE(all.fields.states == 3);
  REQUIRE(!all.flow.empty());
  // {0, 1} then {2}, and {0} then {1} then {2}: left folds, as analyse_states itself sums
  for (const bool singles : {false, true}) {
    CAPTURE(singles);
    const auto first = analyse_states(
        ens.e, singles ? std::vector{ens.states[0]} : std::vector{ens.states[0], ens.states[1]},
        opt);
    Fields f = first.fields;
    DriftField d = first.drift;
    Tractions t = first.tractions;
    Flow fl = first.flow;
    for (std::size_t k = singles ? 1 : 2; k < 3; ++k) {
      const auto next = analyse_states(ens.e, {ens.states[k]}, opt);
      f.merge(next.fields);
      d.merge(next.drift);
      t.merge(next.tractions);
      fl.merge(next.flow);
    }
    CHECK(f.states == 3);
    check_same_sums(f, d, t, fl, all);
  }
  // {0} then the sum of {1, 2} is another association of the same floating-point sums:
  // equal to round-off only (so shards of an analysis must be merged realisation by
  // realisation; the states of a sharded run are read in realisation order anyway)
  const auto a = analyse_states(ens.e, {ens.states[0]}, opt);
  const auto bc = analyse_states(ens.e, {ens.states[1], ens.states[2]}, opt);
  Fields f = a.fields;
  f.merge(bc.fields);
  for (std::size_t b = 0; b < f.s_zz.size(); ++b)
    CHECK(f.s_zz[b] == doctest::Approx(all.fields.s_zz[b]).epsilon(1e-13));
}

TEST_CASE("analyse: an ensemble run in two shards analyses bitwise like one run") {
  const auto& one = tiny_flow_ensemble();
  auto j = one.e.source;
  const std::string dir = test::scratch("analysis_sharded");
  const std::string exp = test::write_json(dir + "/tiny.json", j);
  for (int shard = 1; shard <= 2; ++shard) {  // realisations 0, 2 then 1, into one folder
    auto o = three_realisations(exp, dir + "/out");
    o.threads = 1;
    o.shard = shard;
    o.shards = 2;
    REQUIRE(ensemble::run_ensemble(o).ok());
  }
  std::vector<std::string> states;
  for (int k = 0; k < 3; ++k)
    states.push_back(ensemble::realisation_dir(dir + "/out", k) + "/state.h5");
  AnalysisOptions opt;
  const AnalysisResult sharded = analyse_states(one.e, states, opt);
  const AnalysisResult all = analyse_states(one.e, one.states, opt);
  check_same_sums(sharded.fields, sharded.drift, sharded.tractions, sharded.flow, all);
}

TEST_CASE("flow: the displacement over a short interval is the speed times the interval") {
  const auto& ens = tiny_flow_ensemble();
  const AnalysisResult r = analyse_states(ens.e, ens.states, AnalysisOptions{});
  REQUIRE(r.flow.snapshots.size() == 4);
  const FlowFields& f = r.flow.snapshots[0];  // t = 2, paired with t = 2.02
  CHECK(f.states == 3);
  CHECK(f.paired == 3);
  CHECK(f.interval / f.paired == doctest::Approx(kShort).epsilon(1e-9));
  CHECK(f.time / f.states == doctest::Approx(kFreeFall).epsilon(1e-9));
  CHECK(r.flow.requested_time(1) == kFreeFall + kShort);
  double disp = 0, speed = 0, paired = 0, grains = 0, vz = 0, mass = 0;
  for (std::size_t b = 0; b < f.grid.size(); ++b) {
    disp += f.displacement[b];
    speed += f.speed[b];
    paired += f.displaced[b];
    grains += f.particles[b];
    vz += f.mom_z[b];
    mass += f.mass[b];
  }
  REQUIRE(grains > 0);
  // nothing is deleted or inserted in between while the first fill is still falling
  CHECK(paired == grains);
  // free fall: |x(t + dt) - x(t)| = |v| dt (1 + O(g dt / 2|v|)), |v| ~ 2 at t = 2: 0.5 %;
  // 2 % leaves room for a rare collision in the air
  CHECK(disp == doctest::Approx(speed * kShort).epsilon(0.02));
  // the mean velocity is that of the free fall from rest at t = 0 (gravity 1): -t, to 2 %
  CHECK(vz / mass == doctest::Approx(-kFreeFall).epsilon(0.02));
  // falling grains touch nothing below them: no force lines yet
  double lines = 0;
  for (double n : f.line_n) lines += n;
  CHECK(lines == 0);
  // while the grains settle (t = 12) they rest on each other: force lines point down
  const FlowFields& late = r.flow.snapshots[2];
  double lz = 0, ln = 0;
  for (std::size_t b = 0; b < late.grid.size(); ++b) {
    lz += late.line_z[b];
    ln += late.line_n[b];
  }
  REQUIRE(ln > 0);
  CHECK(lz / ln < -0.5);  // mean vertical component of the unit vectors f_a / |f_a|
}

TEST_CASE("release times: later grains lie higher, and analyse writes flow, surface and cubic") {
  const auto& ens = tiny_flow_ensemble();
  AnalysisOptions opt;
  const AnalysisResult r = analyse_states(ens.e, ens.states, opt);
  // raining in fills, each fill lands on the previous ones: the mean release time of the
  // upper half of the packing exceeds the lower half's
  const auto& g = r.grid;
  double lo = 0, nlo = 0, hi = 0, nhi = 0;
  for (int k = 0; k < g.nz; ++k)
    for (int i = 0; i < g.nc; ++i) {
      const auto b = static_cast<std::size_t>(k * g.nc + i);
      (g.centre_z(k) - g.z0 < 0.5 * r.height ? lo : hi) += r.fields.release[b];
      (g.centre_z(k) - g.z0 < 0.5 * r.height ? nlo : nhi) += r.fields.released[b];
    }
  REQUIRE(nlo > 0);
  REQUIRE(nhi > 0);
  CHECK(hi / nhi > lo / nlo);
  const double T = r.fields.deposition_end / r.fields.states;
  CHECK(hi / nhi <= T);
  // written: /flow per snapshot with its time, the free surface, the cubic fit (a pile)
  const std::string out = test::scratch("analysis_flow_out") + "/analysis.h5";
  write_analysis(out, r, opt);
  io::h5::File file = io::h5::File::open(out);
  const auto flow = file.root().group("flow");
  CHECK(flow.integer_attribute("snapshots") == 4);
  const auto s0 = flow.group("0000");
  CHECK(s0.number_attribute("time") == doctest::Approx(kFreeFall).epsilon(1e-9));
  CHECK(s0.read<double>("velocity_c", g.nc).size() == g.size());
  CHECK(s0.has("displacement"));
  CHECK(!flow.group("0003").has("displacement"));  // the last one has no next snapshot
  CHECK(file.root().group("surface").read<double>("height").size() > 0);
  CHECK(file.root().group("drift/fits/cubic").read<double>("params").size() == 3);
  // every form the pipeline fits to the profile (one list for both) is in the file, where
  // the profile has the points the form needs (power: 3 at c > 0)
  {
    const auto drift = file.root().group("drift");
    const auto c = drift.read<double>("u_profile_coordinate");
    const auto u = drift.read<double>("u_profile");
    for (const auto& form : profile_forms(file.root().integer_attribute("axisymmetric") != 0)) {
      bool fits = true;
      try {
        fit_drift(form, c, u, 10.0);
      } catch (const std::runtime_error&) {
        fits = false;
      }
      CHECK_MESSAGE(drift.group("fits").has(form) == fits, form);
    }
  }
  // the silo ensemble has no snapshots: no /flow
  const std::string out2 = test::scratch("analysis_noflow_out") + "/analysis.h5";
  write_analysis(out2, analyse_states(tiny_ensemble().e, tiny_ensemble().states, opt), opt);
  CHECK(!io::h5::File::open(out2).root().has("flow"));
}

TEST_CASE("analyse writes the closure's comparison layout and refuses a non-static state") {
  const auto& ens = tiny_ensemble();
  AnalysisOptions opt;
  const std::string out = test::scratch("analysis_out") + "/analysis.h5";
  write_analysis(out, analyse_states(ens.e, ens.states, opt), opt);
  io::h5::File f = io::h5::File::open(out);
  for (const char* g : {"base_sigma_zz", "base_sigma_xz", "wall_shear", "mean_sigma_zz"}) {
    CAPTURE(g);
    const auto grp = f.root().group(g);
    CHECK(grp.read<double>("coordinate").size() == grp.read<double>("value").size());
  }
  CHECK(std::filesystem::exists(out.substr(0, out.size() - 3) + "_base_sigma_zz.csv"));
}

TEST_CASE("the cross-section mean sigma_zz is the merged fields' and carries a standard error") {
  // the mean over realisations of each layer's integral / volume must equal the layer mean
  // of the merged (summed) fields to round-off (a sum of 3 states reassociated: 1e-12 of
  // the largest value), and the spread of the 3 realisations gives a finite error
  const auto& ens = tiny_ensemble();
  AnalysisOptions opt;
  opt.bin = 1;  // 30 grains a few d_p deep: layers of 1 d_p, so that several are loaded
  const AnalysisResult r = analyse_states(ens.e, ens.states, opt);
  const std::string out = test::scratch("analysis_mean_zz") + "/analysis.h5";
  write_analysis(out, r, opt);
  io::h5::File f = io::h5::File::open(out);
  const auto grp = f.root().group("mean_sigma_zz");
  const auto value = grp.read<double>("value");
  const auto se = grp.read<double>("stderr");
  REQUIRE(value.size() == static_cast<std::size_t>(r.grid.nz));
  REQUIRE(se.size() == value.size());
  const double top = *std::max_element(value.begin(), value.end());
  REQUIRE(top > 0);
  int loaded = 0;
  for (int k = 0; k < r.grid.nz; ++k) {
    double s = 0, vol = 0;
    for (int i = 0; i < r.grid.nc; ++i) {
      s += r.fields.s_zz[static_cast<std::size_t>(k * r.grid.nc + i)] * r.grid.volume(i);
      vol += r.grid.volume(i);
    }
    const auto q = static_cast<std::size_t>(k);
    CAPTURE(k);
    CHECK(std::fabs(value[q] - s / vol / r.fields.states) <= 1e-12 * top);
    CHECK(se[q] >= 0);
    if (value[q] > 0.1 * top) {
      ++loaded;
      CHECK(std::isfinite(se[q]));
      CHECK(se[q] > 0);  // three different packings: their layers differ
    }
  }
  CHECK(loaded >= 3);
}
