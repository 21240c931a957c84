// Reducers on a real static state: a 2-D bed rained between frictionless flat walls onto a
// bumpy base (SPEC section 5 checks that need a DEM packing).
#include <doctest/doctest.h>

#include <cmath>

#include "ensemble/experiment.hpp"
#include "ensemble/realisation_runner.hpp"
#include "ensemble/reducers/drift.hpp"
#include "ensemble/reducers/fields.hpp"

using namespace forceline;
using namespace forceline::ensemble::reducers;

namespace {

const ensemble::RealisationRunner& settled_bed() {
  static const ensemble::Experiment e = ensemble::read_experiment(nlohmann::json::parse(R"({
    "name": "bed", "geometry": "silo", "dimension": 2, "seed": 11,
    "box": {"lo": [-8, -1, -2], "hi": [8, 1, 40]},
    "walls": [{"type": "plane", "name": "left", "axis": "x", "position": -6, "mu": 0},
              {"type": "plane", "name": "right", "axis": "x", "position": 6, "mu": 0}],
    "bumpy_base": {"top": 0, "x": [-6, 6]},
    "deposition": {"region": {"shape": "cuboid", "x": [-4.5, 4.5], "z": [16, 36]},
                   "solid_fraction": 0.2, "count": 160},
    "stop": {"max_time": 300}
  })"),
                                                                  "bed.json");
  static ensemble::RealisationRunner run = [] {
    ensemble::RealisationRunner r(e, 0);
    r.run();
    r.simulation().evaluate_contacts();
    return r;
  }();
  return run;
}

}  // namespace

TEST_CASE("DEM weight balance with the residual accelerations holds to 1e-10") {
  const auto& run = settled_bed();
  REQUIRE(run.progress().is_static);
  const ContactNetwork n = from_simulation(run.simulation());
  const WeightBalance w = weight_balance(n);
  MESSAGE("weight " << w.weight << ", boundary load " << w.boundary << ", |sum m a_z| / weight "
                    << w.residual_fraction() << ", balance error " << w.error());
  // an identity of the recorded forces: only round-off of ~1e3 contact sums remains
  CHECK(std::fabs(w.error()) < 1e-10);
  // and at the 1e-10 KE threshold the residual itself is small (SPEC: ~1e-4)
  CHECK(w.residual_fraction() < 1e-2);
}

TEST_CASE("on a bed between frictionless walls force lines are vertical and the drift is zero") {
  const auto& run = settled_bed();
  const ContactNetwork n = from_simulation(run.simulation());
  NetworkOptions opt;
  const WalkGraph g = build_walk_graph(n, opt);
  const SweepResult s = exact_sweep(n, g);
  CHECK(std::fabs(s.conservation_error()) < 1e-12);
  // frictionless vertical walls are never "below": the random walks put nothing there
  CHECK(s.wall_load[0] == 0.0);
  CHECK(s.wall_load[1] == 0.0);

  BinGrid grid;
  grid.c0 = -6;
  grid.dc = 12;
  grid.nc = 1;
  grid.z0 = 0;
  grid.dz = 40;
  grid.nz = 1;
  Fields f(grid);
  f.add(n, s, g, opt);
  // mean lateral component of the unit force-line vectors: zero within its standard error
  // (sampled per particle: the unit vectors' lateral spread is at most 1)
  const double count = f.line_n[0];
  const double mean_c = f.line_c[0] / count;
  const double mean_z = f.line_z[0] / count;
  MESSAGE("force lines: mean unit vector (" << mean_c << ", " << mean_z << ") over " << count
                                            << " grains");
  CHECK(std::fabs(mean_c) < 3.0 / std::sqrt(count));
  CHECK(mean_z < -0.8);  // pointing down: the force a grain exerts on what is below it

  std::vector<std::int32_t> starts;
  for (std::size_t i = 0; i < n.particles(); ++i)
    if (!n.frozen[i]) starts.push_back(static_cast<std::int32_t>(i));
  const int per = 200;
  const Walks w = monte_carlo_walks(n, g, starts, per, 3);
  DriftField d(grid);
  d.add(w);
  const double u = d.u()[0];
  // standard error of <dx>/<dz>: steps are |dx| <= 1.2, so sigma(dx) <= 1.2; correlated
  // walks from the same start are counted as one sample (conservative)
  const double se =
      1.2 / std::sqrt(static_cast<double>(starts.size())) / (d.sum_dz[0] / d.steps[0]);
  MESSAGE("drift u = " << u << " +- " << se);
  CHECK(std::fabs(u) < 3 * se);
}

TEST_CASE(
    "3-D Cartesian bins span the period: coarse-grained stress agrees with the base traction") {
  // a layer of grains (radius r) resting on a floor in a box periodic along y (length L):
  // over the bottom bin (height dz) the coarse-grained sigma_zz integrates to the base
  // traction times r (the branch from the contact point to the centre): s_zz dz = t_zz r
  const double L = 4, r = 0.5;
  ContactNetwork n;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 4; ++j) {
      const auto a = static_cast<std::int32_t>(n.x.size());
      n.id.push_back(a + 1);
      n.x.push_back(0.5 + i);
      n.y.push_back(0.5 + j);
      n.z.push_back(r);
      n.radius.push_back(r);
      n.mass.push_back(1);
      n.fz.push_back(0);
      n.frozen.push_back(0);
      const double f = 1 + 0.1 * i;  // any load; the identity holds bin by bin
      n.a.push_back(a);
      n.b.push_back(-1);
      n.wall.push_back(0);
      n.nx.push_back(0);
      n.ny.push_back(0);
      n.nz.push_back(1);
      n.fnx.push_back(0);
      n.fny.push_back(0);
      n.fnz.push_back(f);
      n.ftx.push_back(0);
      n.fty.push_back(0);
      n.ftz.push_back(0);
    }
  n.wall_names = {"floor"};
  BinGrid g;
  g.c0 = 0;
  g.dc = 2;
  g.nc = 5;
  g.dz = 2;
  g.nz = 3;
  g.thickness = L;
  NetworkOptions opt;
  const WalkGraph wg = build_walk_graph(n, opt);
  const SweepResult sw = exact_sweep(n, wg);
  Fields fl(g);
  fl.add(n, sw, wg, opt);
  Tractions t;
  t.base_grid = g;
  t.base_grid.nz = 1;
  t.base_grid.z0 = -1e9;
  t.base_grid.dz = 2e9;
  t.period = L;
  t.resize();
  t.add(n, sw);
  for (int i = 0; i < g.nc; ++i) {
    CAPTURE(i);
    const double traction = t.base_zz[static_cast<std::size_t>(i)] / t.base_area(i, false);
    CHECK(fl.s_zz[static_cast<std::size_t>(i)] * g.dz ==
          doctest::Approx(traction * r).epsilon(1e-14));
  }
}
