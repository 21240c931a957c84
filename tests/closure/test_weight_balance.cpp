// Base load + wall loads = weight (+ surcharge), to round-off, in every geometry: the
// finite-volume update is conservative, the moving free surfaces carry no flux relative to
// themselves (sigma_xz = sigma_zz dX/dz), and the source is the exact cell-volume integral.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "closure/solver.hpp"
#include "convergence.hpp"

using namespace forceline::closure;
using forceline::closure::test::observed_orders;
using forceline::closure::test::print_orders;

namespace {

constexpr double pi = std::numbers::pi;

Problem make(Geometry g, Field u, int n = 200, int nz = 400) {
  Problem p;
  p.geometry = std::move(g);
  p.drift = std::move(u);
  p.diffusivity = Field::constant(1.41);
  p.rho_g = 1.1459156;
  p.lateral_cells = n;
  p.depth_steps = nz;
  return p;
}

// The refined step leaves a residual of a few ulps of the load per step; over 400 steps and
// sums of 200 cells that is ~1e-14 (measured: <= 7.4e-15). 1e-13 leaves headroom, far below
// any discretisation error (>= 1e-4 here), so a leak at a boundary could not hide under it.
constexpr double round_off = 1e-13;

void check_balance(const char* what, const Problem& p) {
  for (DepthScheme scheme : {DepthScheme::crank_nicolson, DepthScheme::backward_euler}) {
    Problem q = p;
    q.scheme = scheme;
    const Solution s = solve(q);
    std::printf("weight balance %-34s %-15s base %.6e walls %.6e weight %.6e error %+.2e\n", what,
                to_string(scheme), s.base_load, s.wall_load_left + s.wall_load_right, s.weight,
                s.balance_error());
    CHECK(std::fabs(s.balance_error()) < round_off);
    CHECK(s.min_sigma_zz >= 0.0);
  }
}

}  // namespace

TEST_CASE("weight balance in every geometry") {
  check_balance(
      "Cartesian silo, bumpy (half)",
      make(Geometry::silo(Coordinates::cartesian, 10, 260, 0.0), Field::preset("bumpy_silo")));
  check_balance("Cartesian silo, full width, alpha 0.5",
                make(Geometry::silo(Coordinates::cartesian, 10, 260, 0.5, false),
                     Field::preset("bumpy_silo")));
  check_balance(
      "axisymmetric silo, alpha 0",
      make(Geometry::silo(Coordinates::axisymmetric, 10, 100, 0.0), Field::expression("0.02*r")));
  check_balance("periodic, u = 0.3, with surcharge", [] {
    Problem p = make(Geometry::periodic(-50, 50, 100), Field::constant(0.3));
    p.initial = [](double x) { return 1.0 + 0.5 * std::cos(2 * pi * x / 100); };
    return p;
  }());
  check_balance(
      "funnel cone pile (axisymmetric)",
      make(Geometry::cone_pile(Coordinates::axisymmetric, 90, 19.9), Field::preset("funnel_pile")));
  check_balance(
      "rained cone pile (axisymmetric)",
      make(Geometry::cone_pile(Coordinates::axisymmetric, 90, 17.3), Field::preset("rained_pile")));
  check_balance(
      "wedge pile (Cartesian, 2-D)",
      make(Geometry::cone_pile(Coordinates::cartesian, 90, 19.9), Field::preset("funnel_pile")));
  check_balance(
      "inward sloping silo (peripheral)",
      make(Geometry::inward_sloping_silo(40, 52, 23, 0.0), Field::preset("peripheral_silo")));
  // A measured, rounded mound standing 2 d_p high at the rim of its disk, and a measured
  // inward surface: the bounds are the inverse tables, with kinks inside depth steps.
  std::vector<double> x, h, hi;
  for (int i = 0; i <= 40; ++i) {
    x.push_back(i);
    h.push_back(2.0 +
                std::tan(20 * pi / 180) * (std::sqrt(40.0 * 40 + 64) - std::sqrt(i * i + 64.0)));
    hi.push_back(40.0 + 0.4 * i + 0.002 * i * i);
  }
  check_balance(
      "measured mound pile (table)",
      make(Geometry::surface_pile(Coordinates::axisymmetric, x, h), Field::preset("funnel_pile")));
  check_balance("measured inward surface (table)",
                make(Geometry::surface_inward_silo(x, hi, 0.0), Field::preset("peripheral_silo")));
}

TEST_CASE("geometry volumes are exact for the cone, the wedge and the inward silo") {
  const Geometry cone = Geometry::cone_pile(Coordinates::axisymmetric, 90, 19.9);
  // per radian: the cone's volume / (2 pi) = R^2 H / 6
  CHECK(cone.volume(0, cone.depth) == doctest::Approx(90.0 * 90 * cone.depth / 6).epsilon(1e-14));
  const Geometry wedge = Geometry::cone_pile(Coordinates::cartesian, 90, 19.9);
  CHECK(wedge.volume(0, wedge.depth) == doctest::Approx(90.0 * wedge.depth / 2).epsilon(1e-14));
  const Geometry in = Geometry::inward_sloping_silo(40, 52, 23, 0.0);
  // cylinder minus the inverted cone of height R tan(23 deg): R^2/2 (H - R tan(a)/3) per radian
  const double za = 40 * std::tan(23 * pi / 180);
  CHECK(in.volume(0, 52) == doctest::Approx(800.0 * (52 - za / 3)).epsilon(1e-14));
}

TEST_CASE("pile self-convergence (no exact solution): observed order of the base profile") {
  // Errors against the next finer grid (Richardson), h and dz halved together; the moving
  // free surface, the r^0.29 drift (unbounded du/dr at the axis) and the apex start are all
  // in this measurement. Measured: funnel ~1 (the r^0.29 drift), rained and the same cone with
  // a smooth drift ~1.9 (so the moving surface itself keeps second order).
  for (const char* preset : {"funnel_pile", "rained_pile", "linear"}) {
    const double phi = std::string(preset) == "rained_pile" ? 17.3 : 19.9;
    // "linear": the funnel cone with a smooth drift 0.28 r/R, to separate the free surface's
    // effect from that of the r^0.29 drift.
    const Field u =
        std::string(preset) == "linear" ? Field::expression("0.28*r/R") : Field::preset(preset);
    std::vector<Eigen::VectorXd> base;
    for (int k : {1, 2, 4, 8, 16}) {
      Problem p = make(Geometry::cone_pile(Coordinates::axisymmetric, 90, phi), u, 25 * k, 50 * k);
      const Solution s = solve(p);
      base.push_back(s.sigma_zz.row(s.levels() - 1).transpose());
    }
    std::vector<double> diffs;
    for (std::size_t i = 0; i + 1 < base.size(); ++i) {
      // The finer grid's pairs of cells average to the coarser cells (equal halves in xi,
      // weighted by their annular measures).
      const Eigen::VectorXd& c = base[i];
      const Eigen::VectorXd& f = base[i + 1];
      const Eigen::Index n = c.size();
      double err = 0, scale = c.cwiseAbs().maxCoeff();
      for (Eigen::Index j = 0; j < n; ++j) {
        const double w0 = (2 * j + 1) * 1.0, w1 = (2 * j + 3) * 1.0;  // measures of the two halves
        const double avg = (w0 * f[2 * j] + w1 * f[2 * j + 1]) / (w0 + w1);
        err = std::max(err, std::fabs(c[j] - avg));
      }
      diffs.push_back(err / scale);
    }
    const auto p = observed_orders(diffs, 2.0);
    print_orders(std::string("pile self-convergence ") + preset, diffs, p);
    // First order where du/dr is unbounded at the axis, else approaching 2 (0.2 below it: the
    // last measured pair is still pre-asymptotic, 1.75 -> 1.9 over the last two).
    if (std::string(preset) == "funnel_pile") {
      CHECK(p.back() > 0.8);
    } else {
      CHECK(p.back() > 1.8);
    }
  }
}
