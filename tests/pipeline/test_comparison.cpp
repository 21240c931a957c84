// The closure stage's comparisons: a solution against observations equal to it gives L2 = 0
// and chi2 = 0; against the same shifted by a known offset, that offset.
#include <doctest/doctest.h>

#include <cmath>

#include "closure/solver.hpp"
#include "pipeline/closure_stage.hpp"
#include "pipeline/observations.hpp"
#include "pipeline_support.hpp"

using namespace forceline;

namespace {

// A small silo closure, solved: the model the observations are made from.
closure::Solution small_silo() {
  const auto e = test::example("00_tiny_2d_silo");
  ensemble::reducers::DriftFit fit;
  fit.form = "linear";
  fit.params = {0.03};
  pipeline::SurfaceResult surf;
  surf.fill_height = 20;
  surf.rho_g = 1;
  auto built = pipeline::build_closure(e, surf, fit, 1.41, 0, "c.json");
  built.config.problem.lateral_cells = 20;
  built.config.problem.depth_steps = 100;
  return closure::solve(built.config.problem);
}

// sigma_zz on the base at the model's cell centres, plus `offset`, with stderr 0.5.
ensemble::reducers::NamedProfile base_profile(const closure::Solution& s, double offset) {
  ensemble::reducers::NamedProfile p;
  p.quantity = "base_sigma_zz";
  const Eigen::Index last = s.levels() - 1;
  for (Eigen::Index j = 0; j < s.sigma_zz.cols(); ++j) {
    p.coordinate.push_back(s.x_centres(last, j));
    p.value.push_back(s.sigma_zz(last, j) + offset);
    p.standard_error.push_back(0.5);
  }
  return p;
}

}  // namespace

TEST_CASE(
    "pipeline stages: the closure against itself gives L2 0 and chi2 0, against an offset that "
    "offset") {
  const closure::Solution s = small_silo();
  const double depth = 20;
  const auto same = pipeline::observations({base_profile(s, 0.0)});
  REQUIRE(same.size() == 1);
  CHECK(same[0].quantity == "base_sigma_zz");
  const auto rows = closure::compare(s, depth, same);
  REQUIRE(rows.size() == 1);
  CHECK(rows[0].points == 20);
  CHECK(rows[0].skipped == 0);
  // at the model's own nodes the interpolation returns its values exactly
  CHECK(rows[0].l2 == 0);
  CHECK(rows[0].max_abs == 0);
  CHECK(rows[0].chi2_per_point == 0);
  CHECK(rows[0].chi2_points == 20);
  CHECK(rows[0].rms_measured > 0);

  const double offset = 0.25;
  const auto shifted = pipeline::observations({base_profile(s, offset)});
  const auto off = closure::compare(s, depth, shifted);
  // every point off by 0.25 (up to the rounding of value + 0.25 - value)
  CHECK(off[0].l2 == doctest::Approx(offset).epsilon(1e-12));
  CHECK(off[0].max_abs == doctest::Approx(offset).epsilon(1e-12));
  CHECK(off[0].chi2_per_point == doctest::Approx((offset / 0.5) * (offset / 0.5)).epsilon(1e-12));

  // the random walks against the DEM: the same offset, keyed by quantity
  const auto rw_vs_dem = pipeline::compare_walks(shifted, same);
  REQUIRE(rw_vs_dem.count("base_sigma_zz") == 1);
  CHECK(rw_vs_dem.at("base_sigma_zz").l2 == doctest::Approx(offset).epsilon(1e-12));
  CHECK(rw_vs_dem.at("base_sigma_zz").rms_dem == doctest::Approx(rows[0].rms_measured));
  // a DEM profile that is all zero (a pile's wall shear) is no scale: left out
  auto zero = same;
  for (auto& v : zero[0].value) v = 0;
  CHECK(pipeline::compare_walks(shifted, zero).empty());
}

TEST_CASE("pipeline stages: l2_between skips the points where either is not finite") {
  closure::Observation a{"q", {0, 1, 2, 3}, {1, 2, NAN, 4}, {}};
  closure::Observation b{"q", {0, 1, 2, 3}, {1, 4, 5, 4}, {}};
  const auto [l2, rms] = pipeline::l2_between(a, b);
  CHECK(l2 == doctest::Approx(std::sqrt(4.0 / 3)));
  CHECK(rms == doctest::Approx(std::sqrt((1.0 + 16 + 16) / 3)));
  closure::Observation none{"q", {0}, {NAN}, {}};
  CHECK(std::isnan(pipeline::l2_between(none, b).first));
}
