// The reducers' reader of analysis.h5 round-trips what write_analysis writes, and reads the
// comparison layout of any HDF5 file as the closure's --compare did.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "closure/comparison.hpp"
#include "ensemble/reducers/analysis.hpp"
#include "ensemble/reducers/analysis_file.hpp"
#include "pipeline/observations.hpp"
#include "pipeline_support.hpp"

using namespace forceline;
using namespace forceline::ensemble::reducers;
namespace fs = std::filesystem;

namespace {

std::string scratch(const std::string& name) {
  const fs::path d = fs::path(FORCELINE_BINARY_DIR) / "test_scratch" / "pipeline" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

// A 4 x 3 bin result of two states with known tractions, drift profile, D and balances.
AnalysisResult synthetic_result(const ensemble::Experiment& e) {
  BinGrid g;
  g.c0 = -4;
  g.dc = 2;
  g.nc = 4;
  g.z0 = 0;
  g.dz = 2;
  g.nz = 3;
  AnalysisResult r(g, e, ForceChoice::normal);
  r.planar = true;
  r.states = {"a/state.h5", "b/state.h5"};
  r.height = 6;
  r.tractions.base_grid = g;
  r.tractions.base_grid.nz = 1;
  r.tractions.wall_dz = 2;
  r.tractions.wall_nz = 3;
  r.tractions.perimeter = 2;
  r.tractions.period = 1;
  r.base_zz = {{1, 2, 3, 4}, {3, 2, 1, 0}};
  r.base_cz = {{0.5, 0, 0, -0.5}, {0.25, 0, 0, -0.25}};
  r.base_rw = {{1.5, 2, 2.5, 3}, {2.5, 2, 1.5, 1}};
  r.wall_xz = {{0.1, 0.2, 0.3}, {0.3, 0.2, 0.1}};
  r.wall_rw = {{0.2, 0.2, 0.2}, {0.4, 0.4, 0.4}};
  r.layer_zz = {{8, 4, 2}, {6, 4, 2}};
  r.u_profile.coordinate = {-3, -1, 1, 3};
  r.u_profile.value = {-0.09, -0.03, 0.03, 0.09};
  r.u_profile.stderr_.assign(4, NAN);
  r.diffusivity.depth = {1, 3, 5};
  r.diffusivity.var_x = {1.6, 4.8, 8};
  r.diffusivity.var_y = {0.6, 1.8, 3};
  r.diffusivity.groups = {10, 10, 10};
  r.diffusivity.D_x = 0.8;
  r.diffusivity.D_y = 0.3;
  r.balance_error = {1e-12, -3e-12};
  r.residual_fraction = {2e-9, 1e-9};
  r.walk_conservation = {-4e-14, 5e-14};
  r.stranded_fraction = {0, 0};
  return r;
}

// mean over the states of v / area, as write_analysis reduces them
std::vector<double> mean_over(const std::vector<std::vector<double>>& per_state, double area) {
  std::vector<double> m(per_state[0].size(), 0.0);
  for (const auto& v : per_state)
    for (std::size_t q = 0; q < m.size(); ++q) m[q] += v[q] / area / per_state.size();
  return m;
}

void check_values(const std::vector<double>& got, const std::vector<double>& want) {
  REQUIRE(got.size() == want.size());
  for (std::size_t q = 0; q < got.size(); ++q)
    CHECK(got[q] == doctest::Approx(want[q]).epsilon(1e-14));
}

}  // namespace

TEST_CASE("analysis file: the reader returns what write_analysis wrote") {
  const auto e = test::example("00_tiny_2d_silo");
  const AnalysisResult r = synthetic_result(e);
  const std::string path = scratch("roundtrip") + "/analysis.h5";
  AnalysisOptions opt;
  write_analysis(path, r, opt);
  const AnalysisFile a = read_analysis(path);
  CHECK(a.u_profile_coordinate == r.u_profile.coordinate);
  CHECK(a.u_profile == r.u_profile.value);
  CHECK_FALSE(a.cubic.has_value());  // a silo: no eq. 2.7b fit
  CHECK(a.D_x == 0.8);
  CHECK(a.D_y == 0.3);
  CHECK(a.dem_error == r.balance_error);
  CHECK(a.residual_fraction == r.residual_fraction);
  CHECK(a.walk_conservation == r.walk_conservation);
  REQUIRE(a.dem.size() == 4);
  CHECK(a.dem[0].quantity == "base_sigma_zz");
  CHECK(a.dem[1].quantity == "base_sigma_xz");
  CHECK(a.dem[2].quantity == "wall_shear");
  CHECK(a.dem[3].quantity == "mean_sigma_zz");
  const double base_area = r.tractions.base_area(0, true), wall_area = r.tractions.wall_area();
  CHECK(a.dem[0].coordinate == std::vector<double>{-3, -1, 1, 3});
  check_values(a.dem[0].value, mean_over(r.base_zz, base_area));
  check_values(a.dem[1].value, mean_over(r.base_cz, base_area));
  check_values(a.dem[2].value, mean_over(r.wall_xz, wall_area));
  CHECK(a.dem[2].coordinate == std::vector<double>{1, 3, 5});  // heights above the base
  // the standard error of two states, |v1 - v2| / 2 (per area)
  REQUIRE(a.dem[0].standard_error.size() == 4);
  CHECK(a.dem[0].standard_error[0] == doctest::Approx(1.0 / base_area));
  REQUIRE(a.random_walks.size() == 2);  // under the DEM's names
  CHECK(a.random_walks[0].quantity == "base_sigma_zz");
  check_values(a.random_walks[0].value, mean_over(r.base_rw, base_area));
  CHECK(a.random_walks[1].quantity == "wall_shear");
  check_values(a.random_walks[1].value, mean_over(r.wall_rw, wall_area));
  CHECK_FALSE(a.random_walks[1].standard_error.empty());

  // the comparison layout read as the closure's --compare reads it: the same profiles
  const auto c = read_comparison_profiles(path, closure::comparison_quantities());
  REQUIRE(c.size() == a.dem.size());
  for (std::size_t k = 0; k < c.size(); ++k) {
    CHECK(c[k].quantity == a.dem[k].quantity);
    CHECK(c[k].coordinate == a.dem[k].coordinate);
    CHECK(c[k].value == a.dem[k].value);
    CHECK(c[k].standard_error == a.dem[k].standard_error);
  }
  const auto obs = pipeline::read_observations(path);
  REQUIRE(obs.size() == 4);
  CHECK(obs[3].quantity == "mean_sigma_zz");
  CHECK(obs[3].value == a.dem[3].value);
}

TEST_CASE("analysis file: what the comparison reader refuses, naming the file") {
  const std::string dir = scratch("refusals");
  { std::ofstream(dir + "/not.h5") << "not hdf5"; }
  CHECK_THROWS_WITH_AS(read_comparison_profiles(dir + "/not.h5", closure::comparison_quantities()),
                       (dir + "/not.h5: cannot open as HDF5").c_str(), std::runtime_error);
  CHECK_THROWS_WITH_AS(pipeline::read_observations(dir + "/missing.h5"),
                       (dir + "/missing.h5: cannot open as HDF5").c_str(), std::runtime_error);
  // an analysis file read for quantities it does not hold
  const auto e = test::example("00_tiny_2d_silo");
  write_analysis(dir + "/analysis.h5", synthetic_result(e), AnalysisOptions{});
  CHECK_THROWS_WITH_AS(read_comparison_profiles(dir + "/analysis.h5", {"wall_shear_left"}),
                       (dir + "/analysis.h5: no comparison groups (see docs/CLOSURE.md)").c_str(),
                       std::runtime_error);
  CHECK_THROWS_AS(read_analysis(dir + "/not.h5"), std::runtime_error);
  // CSV stays the closure's own reader
  { std::ofstream(dir + "/dem.csv") << "quantity,coordinate,value,stderr\nwall_shear,1,2,\n"; }
  const auto csv = pipeline::read_observations(dir + "/dem.csv");
  REQUIRE(csv.size() == 1);
  CHECK(csv[0].quantity == "wall_shear");
}
