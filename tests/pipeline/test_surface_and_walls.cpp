// The surface stage's geometry and the closure's wall condition (eq. 2.6), on surfaces and
// fits whose answers are known.
#include <doctest/doctest.h>

#include <cmath>

#include "pipeline/geometry.hpp"
#include "pipeline/surface_stage.hpp"
#include "pipeline_support.hpp"

using namespace forceline;

TEST_CASE("pipeline stages: the volume under a cone and a wedge, exact by Simpson's rule") {
  // h = H (1 - x / R): 2 pi r h(r) is quadratic in r, so Simpson per segment is exact
  const double R = 10, H = 4;
  std::vector<double> x, h;
  for (int k = 0; k <= 7; ++k) {
    x.push_back(R * k / 7.0);
    h.push_back(H * (1 - x.back() / R));
  }
  CHECK(pipeline::volume_under(x, h, true) == doctest::Approx(M_PI * R * R * H / 3).epsilon(1e-14));
  CHECK(pipeline::volume_under(x, h, false) ==
        doctest::Approx(R * H).epsilon(1e-14));  // both halves
}

TEST_CASE(
    "pipeline stages: the closure's surface runs from the axis to the rim, strictly monotone") {
  pipeline::SurfaceResult s;
  s.coord = {0.5, 1.5, 2.5, 3.5, 12.5};  // the last beyond the rim: left out
  s.height = {5, 5, 4, 4.5, 1};
  const auto l = pipeline::closure_surface(s, 10, true);
  CHECK(l.x == std::vector<double>{0, 0.5, 1.5, 2.5, 3.5, 10});
  // flat and rising stretches lowered by 1e-3 per point; the rim takes the last bin's height
  CHECK(l.h[0] == 5);
  CHECK(l.h[1] == doctest::Approx(5 - 1e-3));
  CHECK(l.h[2] == doctest::Approx(5 - 2e-3));
  CHECK(l.h[3] == 4);
  CHECK(l.h[4] == doctest::Approx(4 - 1e-3));
  CHECK(l.h[5] == 1);
  const auto up = pipeline::closure_surface(s, 10, false);  // an inward silo's surface rises
  for (std::size_t k = 1; k < up.h.size(); ++k) CHECK(up.h[k] > up.h[k - 1]);
}

TEST_CASE("pipeline stages: the wall condition follows the walls and the fitted drift at them") {
  const auto silo = test::example("00_tiny_2d_silo");  // bumpy, frictional side walls
  ensemble::reducers::DriftFit towards;
  towards.form = "linear";
  towards.params = {0.02};
  CHECK(pipeline::wall_condition_for(silo, towards, NAN).alpha == 0);  // the paper's
  auto away = towards;
  away.params = {-0.02};  // u(R) < 0: alpha = 0 would have the wall pull the grains down
  const auto w = pipeline::wall_condition_for(silo, away, NAN);
  CHECK(w.alpha == -1);
  CHECK(w.reason.find("points away from it (u = -0.1)") != std::string::npos);
  CHECK(pipeline::wall_condition_for(silo, away, 0.5).alpha == 0.5);  // --wall-alpha wins
  const auto pile = test::example("00_tiny_2d_funnel_pile_flow");
  CHECK(pipeline::wall_condition_for(pile, away, 0.5).reason == "a pile: no side walls");
  CHECK_FALSE(pipeline::axisymmetric(pile));  // 2-D
  CHECK_FALSE(pipeline::smooth_side_walls(silo));
}
