// The closure against the exact solutions of SPEC section 6, with measured orders of
// convergence over four resolutions each.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "closure/solver.hpp"
#include "convergence.hpp"

using namespace forceline::closure;
using forceline::closure::test::observed_orders;
using forceline::closure::test::print_orders;

namespace {

constexpr double pi = std::numbers::pi;
constexpr double D = 1.41;  // the paper's diffusivity, d_p

// Largest |numeric - exact| over the cells of the base level, relative to max |exact|.
template <class Exact>
double base_error(const Solution& s, Exact exact) {
  const Eigen::Index last = s.levels() - 1;
  double err = 0, scale = 0;
  for (Eigen::Index j = 0; j < s.sigma_zz.cols(); ++j) {
    const double e = exact(s.x_centres(last, j), s.z[last]);
    err = std::max(err, std::fabs(s.sigma_zz(last, j) - e));
    scale = std::max(scale, std::fabs(e));
  }
  return err / scale;
}

double gaussian_1d(double x, double z) {
  return std::exp(-x * x / (4 * D * z)) / std::sqrt(4 * pi * D * z);
}
double gaussian_2d(double r, double z) {
  return std::exp(-r * r / (4 * D * z)) / (4 * pi * D * z);
}

Problem point_load(Coordinates c, int n, int nz, DepthScheme scheme) {
  // Point load of unit weight: start from the exact Gaussian at z0 = 5 (the delta itself is
  // not representable) and integrate to z = 25; zero-flux ends at 60 d_p, where the Gaussian
  // of variance 2 D z is exp(-25) of its peak, far below every error measured here.
  Problem p;
  const double x_min = c == Coordinates::cartesian ? -60.0 : 0.0;
  p.geometry = Geometry::channel(c, x_min, 60.0, 25.0, Boundary{}, Boundary{});
  p.drift = Field::constant(0.0);
  p.diffusivity = Field::constant(D);
  p.rho_g = 0.0;
  p.z_start = 5.0;
  p.initial = [c](double x) {
    return c == Coordinates::cartesian ? gaussian_1d(x, 5.0) : gaussian_2d(x, 5.0);
  };
  p.lateral_cells = n;
  p.depth_steps = nz;
  p.scheme = scheme;
  return p;
}

}  // namespace

TEST_CASE(
    "point load, u = 0: Cartesian Gaussian of variance 2 D z, second order (Crank-Nicolson)") {
  std::vector<double> errors;
  for (int k : {1, 2, 4, 8}) {
    const Solution s =
        solve(point_load(Coordinates::cartesian, 60 * k, 20 * k, DepthScheme::crank_nicolson));
    errors.push_back(base_error(s, gaussian_1d));
    // The initial load is conserved: only round-off over the steps (conservative update).
    CHECK(std::fabs(s.base_load - s.initial_load) < 1e-12);
  }
  const auto p = observed_orders(errors, 2.0);
  print_orders("Gaussian, Cartesian, CN (h and dz halved)", errors, p);
  // Second order in h and dz: the last ratios approach 2; 0.15 allows the pre-asymptotic
  // drift visible at the coarsest pair (h = 2 d_p against a width of 3.75 d_p at z0).
  CHECK(p.back() == doctest::Approx(2.0).epsilon(0.075));
  CHECK(p[p.size() - 2] == doctest::Approx(2.0).epsilon(0.075));
}

TEST_CASE("point load, u = 0: Cartesian Gaussian, backward Euler is first order in depth") {
  std::vector<double> errors;
  for (int nz : {10, 20, 40, 80}) {
    // 2400 cells: the spatial error (~1e-6) stays well below the depth error (>1e-4).
    const Solution s =
        solve(point_load(Coordinates::cartesian, 2400, nz, DepthScheme::backward_euler));
    errors.push_back(base_error(s, gaussian_1d));
  }
  const auto p = observed_orders(errors, 2.0);
  print_orders("Gaussian, Cartesian, BE (dz halved)", errors, p);
  // First order: the ratio tends to 1 from above as the O(dz^2) terms fade; 0.15 covers it.
  CHECK(p.back() == doctest::Approx(1.0).epsilon(0.15));
}

TEST_CASE("point load, u = 0: axisymmetric Gaussian P/(4 pi D z) exp(-r^2/(4 D z)), second order") {
  std::vector<double> errors;
  for (int k : {1, 2, 4, 8}) {
    const Solution s =
        solve(point_load(Coordinates::axisymmetric, 30 * k, 20 * k, DepthScheme::crank_nicolson));
    errors.push_back(base_error(s, gaussian_2d));
    CHECK(std::fabs(s.base_load - s.initial_load) < 1e-12);  // as above, round-off
  }
  const auto p = observed_orders(errors, 2.0);
  print_orders("Gaussian, axisymmetric, CN (h and dz halved)", errors, p);
  CHECK(p.back() == doctest::Approx(2.0).epsilon(0.075));  // as for the Cartesian case
  CHECK(p[p.size() - 2] == doctest::Approx(2.0).epsilon(0.075));
}

TEST_CASE("u = 0 between frictionless walls: sigma_zz = rho g z exactly") {
  for (DepthScheme scheme : {DepthScheme::crank_nicolson, DepthScheme::backward_euler}) {
    for (Coordinates c : {Coordinates::cartesian, Coordinates::axisymmetric}) {
      Problem p;
      p.geometry = Geometry::silo(c, 10.0, 260.0, -1.0);
      p.drift = Field::constant(0.0);
      p.rho_g = 1.146;
      p.lateral_cells = 40;
      p.depth_steps = 100;
      p.scheme = scheme;
      const Solution s = solve(p);
      double err = 0;
      for (Eigen::Index l = 0; l < s.levels(); ++l)
        for (Eigen::Index j = 0; j < s.sigma_zz.cols(); ++j)
          err = std::max(err, std::fabs(s.sigma_zz(l, j) - p.rho_g * s.z[l]) / (p.rho_g * 260.0));
      // Exact in every scheme (uniform sigma, no flux, linear in z): round-off only.
      CHECK(err < 1e-13);
      CHECK(std::fabs(s.balance_error()) < 1e-13);
      CHECK(s.wall_load_right == 0.0);
    }
  }
}

namespace {

Problem janssen(Coordinates c, int nz, DepthScheme scheme, bool full_width = false) {
  Problem p;
  p.geometry = Geometry::silo(c, 10.0, 260.0, 0.0, !full_width);
  p.drift = Field::expression("0.02 * x");  // a = 0.02 per d_p: u = 0.2 at the wall
  p.diffusivity = Field::constant(D);
  p.rho_g = 1.0;
  p.lateral_cells = 20;
  p.depth_steps = nz;
  p.scheme = scheme;
  return p;
}

double janssen_error(const Solution& s, double rate) {
  double err = 0;
  for (Eigen::Index l = 0; l < s.levels(); ++l) {
    const double exact = (1.0 / rate) * (1.0 - std::exp(-rate * s.z[l]));
    for (Eigen::Index j = 0; j < s.sigma_zz.cols(); ++j)
      err = std::max(err, std::fabs(s.sigma_zz(l, j) - exact) * rate);
  }
  return err;
}

}  // namespace

TEST_CASE("Janssen: u_x = a x, alpha = 0 gives the uniform (rho g / a)(1 - exp(-a z))") {
  // The lateral discretisation is exact for a uniform field (the Scharfetter-Gummel flux of
  // a uniform profile is u sigma, and the wall flux (1 + alpha) u sigma), so the only error is
  // the depth step: order 2 for Crank-Nicolson, 1 for backward Euler.
  for (Coordinates c : {Coordinates::cartesian, Coordinates::axisymmetric}) {
    const double rate = c == Coordinates::cartesian ? 0.02 : 0.04;  // a, or 2a for u_r = a r
    for (DepthScheme scheme : {DepthScheme::crank_nicolson, DepthScheme::backward_euler}) {
      std::vector<double> errors;
      for (int nz : {50, 100, 200, 400})
        errors.push_back(janssen_error(solve(janssen(c, nz, scheme)), rate));
      const auto p = observed_orders(errors, 2.0);
      print_orders(std::string("Janssen ") +
                       (c == Coordinates::cartesian ? "Cartesian " : "axisym. ") +
                       to_string(scheme),
                   errors, p);
      const double expected = scheme == DepthScheme::crank_nicolson ? 2.0 : 1.0;
      // The ODE error is smooth in dz; 5% covers the next term of its expansion at nz = 200.
      CHECK(p.back() == doctest::Approx(expected).epsilon(0.05));
      // Uniform across the section to round-off (the flux divergence is exactly a sigma).
      const Solution s = solve(janssen(c, 100, scheme));
      const Eigen::Index last = s.levels() - 1;
      CHECK(s.sigma_zz.row(last).maxCoeff() - s.sigma_zz.row(last).minCoeff() <
            1e-12 * s.sigma_zz(last, 0));
      CHECK(std::fabs(s.balance_error()) < 1e-13);
    }
  }
  // The full width with two walls is the same solution as the half with the axis, to
  // round-off (the same depth recurrence runs in every cell).
  const Solution half = solve(janssen(Coordinates::cartesian, 400, DepthScheme::crank_nicolson));
  const Solution full =
      solve(janssen(Coordinates::cartesian, 400, DepthScheme::crank_nicolson, true));
  CHECK(std::fabs(janssen_error(full, 0.02) - janssen_error(half, 0.02)) < 1e-12);
  CHECK(full.wall_load_left == doctest::Approx(full.wall_load_right).epsilon(1e-12));
  CHECK(full.wall_load_right == doctest::Approx(half.wall_load_right).epsilon(1e-12));
}

namespace {

double periodic_gaussian(double x, double z, double u, double x0, double period) {
  double v = 0;
  for (int k = -4; k <= 4; ++k) v += gaussian_1d(x - x0 - u * z + k * period, z);
  return v;
}

}  // namespace

TEST_CASE("constant u with periodic ends: the translated Gaussian, second order") {
  const double u = 0.3, period = 100.0;
  std::vector<double> errors;
  for (int k : {1, 2, 4, 8}) {
    Problem p;
    p.geometry = Geometry::periodic(-50.0, 50.0, 105.0);
    p.drift = Field::constant(u);
    p.rho_g = 0.0;
    p.z_start = 5.0;
    p.initial = [&](double x) { return periodic_gaussian(x, 5.0, u, 0.0, period); };
    p.lateral_cells = 50 * k;
    p.depth_steps = 25 * k;
    const Solution s = solve(p);
    errors.push_back(
        base_error(s, [&](double x, double z) { return periodic_gaussian(x, z, u, 0.0, period); }));
    CHECK(std::fabs(s.base_load - s.initial_load) < 1e-12);  // conservative, round-off
  }
  const auto p = observed_orders(errors, 2.0);
  print_orders("translated Gaussian, periodic, CN", errors, p);
  CHECK(p.back() == doctest::Approx(2.0).epsilon(0.075));  // second order, as above
  CHECK(p[p.size() - 2] == doctest::Approx(2.0).epsilon(0.075));
}

TEST_CASE("advection-dominated transport: backward Euler stays positive and bounded") {
  // Cell Peclet number u h / D = 1 * 0.5 / 1e-3 = 500: a central scheme would oscillate.
  Problem p;
  p.geometry = Geometry::periodic(-50.0, 50.0, 60.0);
  p.drift = Field::constant(1.0);
  p.diffusivity = Field::constant(1e-3);
  p.rho_g = 0.0;
  p.z_start = 0.0;
  p.initial = [](double x) { return std::fabs(x) < 10 ? 1.0 : 0.0; };  // a square pulse
  p.lateral_cells = 200;
  p.depth_steps = 120;
  p.scheme = DepthScheme::backward_euler;
  const Solution s = solve(p);
  CHECK(s.min_sigma_zz >= 0.0);  // M-matrix step: positivity is exact, not approximate
  CHECK(s.sigma_zz.maxCoeff() <= 1.0 + 1e-12);   // no new maximum (discrete maximum principle)
  CHECK(std::fabs(s.base_load - 20.0) < 1e-10);  // the pulse's load, round-off over 120 steps
}
