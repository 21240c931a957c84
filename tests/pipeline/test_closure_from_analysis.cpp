// The fit and closure stages on synthetic analyses: a known drift profile gives the known
// fit, and the closure built from it has the geometry, drift, D and rho g it was given.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "closure/problem.hpp"
#include "closure/solver.hpp"
#include "pipeline/closure_stage.hpp"
#include "pipeline/fit_stage.hpp"
#include "pipeline/geometry.hpp"
#include "pipeline_support.hpp"

using namespace forceline;

namespace {

closure::Variables at(double x, double R, double z = 0, double Rz = 0) {
  closure::Variables v;
  v.x = x;
  v.R = R;
  v.z = z;
  v.Rz = Rz;
  return v;
}

}  // namespace

TEST_CASE(
    "pipeline stages: a linear drift in a bumpy silo gives its slope, and the closure built from "
    "it") {
  const auto e = test::example("00_tiny_2d_silo");
  REQUIRE(pipeline::lateral_extent(e) == 5.0);   // the side walls' inner planes
  CHECK(pipeline::drift_form_for(e) == "sinh");  // bumpy walls (eq. 2.9)
  // u = 0.03 x, odd about the axis: folded, the profile is 0.03 c on c > 0
  const auto a = test::synthetic_analysis(
      5.0, 1.0, [](double c) { return 0.03 * c; }, 0.7, 0.2);
  const pipeline::FitResult fit = pipeline::fit_stage({e, a, "analysis.h5", "linear", {}, 1.0});
  REQUIRE(fit.profile.c.size() == 5);
  CHECK(fit.profile.c.front() == 0.5);
  CHECK(fit.chosen.form == "linear");
  // a least-squares line through exact points: rounding only
  CHECK(fit.chosen.params[0] == doctest::Approx(0.03).epsilon(1e-12));
  CHECK(fit.chosen.points == 5);
  CHECK(fit.D == 0.7);
  CHECK(fit.D_y == 0.2);
  CHECK(fit.D_closure == 0.7);
  CHECK(fit.fits.size() == 3);  // linear, sinh, power: every Cartesian form

  pipeline::SurfaceResult surf;
  surf.coord = {0.5, 1.5, 2.5, 3.5, 4.5};
  surf.height = {20, 20, 20, 20, 20};
  surf.fill_height = 20;
  surf.rho_g = 0.9;
  // frictional walls and a drift pointing at them (u(R) = 0.15 > 0): the paper's alpha = 0
  const auto wall = pipeline::wall_condition_for(e, fit.chosen, NAN);
  CHECK(wall.alpha == 0);
  const auto built =
      pipeline::build_closure(e, surf, fit.chosen, fit.D_closure, wall.alpha, "c.json");
  const closure::Problem& p = built.config.problem;
  CHECK(p.geometry.kind == closure::GeometryKind::silo);
  CHECK(p.geometry.depth == 20);
  CHECK(p.geometry.radius == 5);
  CHECK(p.geometry.right_boundary.kind == closure::BoundaryKind::wall);
  CHECK(p.geometry.right_boundary.alpha == 0);
  CHECK(p.geometry.left_boundary.kind == closure::BoundaryKind::zero_flux);  // the axis
  // the expression keeps every digit of the fit (%.17g)
  CHECK(p.drift(at(2.0, 5.0)) == 2.0 * fit.chosen.params[0]);
  CHECK(p.diffusivity(at(2.0, 5.0)) == 0.7);
  CHECK(p.rho_g == 0.9);
  CHECK(p.lateral_cells == 200);
  CHECK(p.depth_steps == 1000);
}

TEST_CASE(
    "pipeline stages: a power drift in a funnel pile gives A and b, and the closure on the "
    "measured surface") {
  const auto e = test::example("00_tiny_2d_funnel_pile_flow");
  const double R = pipeline::lateral_extent(e);
  REQUIRE(R == 20.0);  // the deletion radius
  CHECK(pipeline::funnel_pile(e));
  CHECK(pipeline::drift_form_for(e) == "power");  // eq. 2.7a
  const double A = 0.2, b = 1.5;
  const auto a = test::synthetic_analysis(
      R, 2.0, [&](double c) { return std::copysign(A * std::pow(std::fabs(c) / R, b), c); }, 1.2,
      0.0);
  const pipeline::FitResult fit = pipeline::fit_stage({e, a, "analysis.h5", "power", {}, 2.0});
  CHECK(fit.chosen.form == "power");
  // b is found by a bracketed search, A then by least squares: both to the search's tolerance
  CHECK(fit.chosen.params[0] == doctest::Approx(A).epsilon(1e-5));
  CHECK(fit.chosen.params[1] == doctest::Approx(b).epsilon(1e-5));
  CHECK(fit.chosen.rms < 1e-6);
  // the cubic is the analysis' own fit: absent here, so left out, the others still made
  CHECK(fit.fits.size() == 3);

  pipeline::SurfaceResult surf;
  for (int k = 0; k < 20; ++k) {
    surf.coord.push_back(k + 0.5);
    surf.height.push_back(8.0 - 0.35 * (k + 0.5));
  }
  surf.rho_g = 0.85;
  const auto built = pipeline::build_closure(e, surf, fit.chosen, fit.D_closure, 0, "c.json");
  const closure::Problem& p = built.config.problem;
  CHECK(p.geometry.kind == closure::GeometryKind::surface_pile);
  CHECK(p.geometry.coordinates == closure::Coordinates::cartesian);
  // closure_surface: x from the axis (h of the first bin) to R (h of the last)
  CHECK(p.geometry.depth == doctest::Approx(8.0 - 0.35 * 0.5));
  CHECK(p.drift(at(10.0, R)) == doctest::Approx(A * std::pow(0.5, b)).epsilon(1e-5));
  CHECK(p.diffusivity(at(1.0, R)) == 1.2);
  CHECK(p.rho_g == 0.85);
}

TEST_CASE("pipeline stages: an unusable measured D gives the closure its own default") {
  const auto e = test::example("00_tiny_2d_silo");
  // the closure's default (closure/problem.hpp), written nowhere else
  CHECK(pipeline::fallback_diffusivity() == closure::Problem{}.diffusivity(closure::Variables{}));
  CHECK(pipeline::fallback_diffusivity() == 1.41);  // the paper's value for every case
  for (const double D : std::vector<double>{NAN, -0.3, 0.0, INFINITY}) {
    const auto a = test::synthetic_analysis(
        5.0, 1.0, [](double c) { return 0.03 * c; }, D, 0.1);
    const auto fit = pipeline::fit_stage({e, a, "analysis.h5", "linear", {}, 1.0});
    CHECK(fit.D_closure == pipeline::fallback_diffusivity());
    CHECK((std::isnan(D) ? std::isnan(fit.D) : fit.D == D));  // the measured one still reported
  }
}

TEST_CASE(
    "pipeline stages: a --drift-range fits its bins only, and too few bins say what to change") {
  const auto e = test::example("00_tiny_2d_silo");
  // linear to 3, something else beyond: the range 0..2.5 (bins 0.5, 1.5, 2.5) sees the line only
  const auto a = test::synthetic_analysis(
      5.0, 1.0, [](double c) { return std::fabs(c) < 3 ? 0.05 * c : std::copysign(9.0, c); }, 1, 1);
  const auto fit = pipeline::fit_stage({e, a, "analysis.h5", "linear", {{0.0, 2.5}}, 1.0});
  CHECK(fit.chosen.points == 3);
  CHECK(fit.chosen.params[0] == doctest::Approx(0.05).epsilon(1e-12));
  CHECK(fit.range_text == "0 <= x <= 2.5");
  CHECK(fit.profile.c.size() == 5);  // drift_fits.json keeps every bin
  CHECK_THROWS_WITH_AS(
      pipeline::fit_stage({e, a, "A.h5", "sinh", {{0.0, 1.0}}, 1.0}),
      doctest::Contains("drift fit 'sinh' failed: the drift profile in A.h5 has 1 bin"),
      std::runtime_error);
}
