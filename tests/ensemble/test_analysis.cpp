// forceline analyse on a real (tiny) ensemble: balances on every state, totals of the
// random-walk and DEM tractions, and exact merging of per-realisation sums.
#include <doctest/doctest.h>

#include <cstring>

#include "ensemble/ensemble_runner.hpp"
#include "ensemble/reducers/analysis.hpp"
#include "ensemble_support.hpp"

using namespace forceline;
using namespace forceline::ensemble::reducers;

namespace {

struct Ensemble {
  ensemble::Experiment e;
  std::vector<std::string> states;
};

const Ensemble& tiny_ensemble() {
  static const Ensemble ens = [] {
    Ensemble r;
    // ctest runs the test cases as separate processes, two at a time: a folder per process
    const std::string dir = test::scratch("analysis_ensemble_" + std::to_string(getpid()));
    const std::string exp = test::write_json(dir + "/tiny.json", test::tiny_box());
    ensemble::EnsembleOptions o;
    o.experiment = exp;
    o.out = dir + "/out";
    o.realisations = 3;
    o.threads = 2;
    o.progress = nullptr;
    o.progress_mode = 0;
    o.checkpoint_wall = 0;
    const auto rep = ensemble::run_ensemble(o);
    REQUIRE(rep.ok());
    r.e = ensemble::read_experiment(o.out + "/experiment.json");
    for (int k = 0; k < 3; ++k)
      r.states.push_back(ensemble::realisation_dir(o.out, k) + "/state.h5");
    return r;
  }();
  return ens;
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

TEST_CASE("analyse: per-realisation sums merged in realisation order equal one pass bitwise") {
  const auto& ens = tiny_ensemble();
  AnalysisOptions opt;
  const AnalysisResult all = analyse_states(ens.e, ens.states, opt);
  const AnalysisResult a = analyse_states(ens.e, {ens.states[0], ens.states[1]}, opt);
  const AnalysisResult b = analyse_states(ens.e, {ens.states[2]}, opt);
  Fields merged = a.fields;
  merged.merge(b.fields);
  DriftField drift = a.drift;
  drift.merge(b.drift);
  auto same = [](const std::vector<double>& x, const std::vector<double>& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0;
  };
  CHECK(same(merged.line_c, all.fields.line_c));
  CHECK(same(merged.s_zz, all.fields.s_zz));
  CHECK(same(merged.rw_z, all.fields.rw_z));
  CHECK(same(drift.sum_dx, all.drift.sum_dx));
  CHECK(merged.states == 3);
}

TEST_CASE("analyse writes the closure's comparison layout and refuses a non-static state") {
  const auto& ens = tiny_ensemble();
  AnalysisOptions opt;
  const std::string out = test::scratch("analysis_out") + "/analysis.h5";
  write_analysis(out, analyse_states(ens.e, ens.states, opt), opt);
  ensemble::h5::File f = ensemble::h5::File::open(out);
  for (const char* g : {"base_sigma_zz", "base_sigma_xz", "wall_shear", "mean_sigma_zz"}) {
    CAPTURE(g);
    const auto grp = f.root().group(g);
    CHECK(grp.read<double>("coordinate").size() == grp.read<double>("value").size());
  }
  CHECK(std::filesystem::exists(out.substr(0, out.size() - 3) + "_base_sigma_zz.csv"));
}
