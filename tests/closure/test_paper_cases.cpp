// The paper's cases (Krishnaraj & Nott 2024, figs. 4 and 5) from examples/closure/*.json,
// with the fitted drifts of eqs. 2.7-2.9 and D = 1.41, asserted by numbers.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>

#include "closure/config.hpp"
#include "closure/solver.hpp"

using namespace forceline::closure;

namespace {

ClosureConfig example(const std::string& name) {
  return load_config(std::string(FORCELINE_SOURCE_DIR) + "/examples/closure/" + name + ".json");
}

Eigen::VectorXd base_sigma_zz(const Solution& s) {
  return s.sigma_zz.row(s.levels() - 1).transpose();
}

// Mean sigma_zz at depth z, linear between stored levels.
double mean_at(const Solution& s, double z) {
  for (Eigen::Index l = 1; l < s.levels(); ++l) {
    if (s.z[l] >= z) {
      const double w = (z - s.z[l - 1]) / (s.z[l] - s.z[l - 1]);
      return (1 - w) * s.mean_sigma_zz[l - 1] + w * s.mean_sigma_zz[l];
    }
  }
  return s.mean_sigma_zz[s.levels() - 1];
}

}  // namespace

TEST_CASE("funnel pile (eq. 2.7a): base sigma_zz dips at the axis, its peak is off-axis") {
  const ClosureConfig cfg = example("funnel_pile");
  const Solution s = solve(cfg.problem);
  const Eigen::VectorXd b = base_sigma_zz(s);
  Eigen::Index peak = 0;
  b.maxCoeff(&peak);
  const double dip = b[0] / b[peak];
  const double r_peak = s.x_centres(s.levels() - 1, peak);
  std::printf(
      "funnel pile: axis %.4f, peak %.4f at r = %.2f, dip depth (axis/peak) = %.4f, "
      "rho g H = %.3f, balance error %.2e\n",
      b[0], b[peak], r_peak, dip, cfg.problem.rho_g * cfg.problem.geometry.depth,
      s.balance_error());
  CHECK(b[0] < b[1]);  // a local minimum at the axis
  CHECK(peak > 0);
  CHECK(r_peak > 1.0);  // off-axis by more than a grain, not a one-cell artefact
  CHECK(dip < 1.0);
  CHECK(s.min_sigma_zz >= 0.0);
}

TEST_CASE("rained pile (eq. 2.7b): base sigma_zz is largest at the axis") {
  const Solution s = solve(example("rained_pile").problem);
  const Eigen::VectorXd b = base_sigma_zz(s);
  Eigen::Index peak = 0;
  b.maxCoeff(&peak);
  std::printf("rained pile: axis %.4f, max %.4f at cell %ld, balance error %.2e\n", b[0], b[peak],
              static_cast<long>(peak), s.balance_error());
  CHECK(peak == 0);
  CHECK(b[0] > b[1]);
  CHECK(s.min_sigma_zz >= 0.0);
}

TEST_CASE("bumpy silo (eq. 2.8a, alpha = 0): the mean sigma_zz saturates far below hydrostatic") {
  const ClosureConfig cfg = example("bumpy_silo");
  const Solution s = solve(cfg.problem);
  const double H = cfg.problem.geometry.depth, rg = cfg.problem.rho_g;
  const double m_end = mean_at(s, H), m_08 = mean_at(s, 0.8 * H);
  const double change = (m_end - m_08) / m_end;
  std::printf(
      "bumpy silo: mean sigma_zz at 0.8 H %.4f, at H %.4f (change %.2e), hydrostatic "
      "%.2f, ratio %.4f, wall load %.3f of weight, balance error %.2e\n",
      m_08, m_end, change, rg * H, m_end / (rg * H), s.wall_load_right / s.weight,
      s.balance_error());
  CHECK(std::fabs(change) < 0.05);  // the saturation criterion
  // Janssen-type estimate of the saturated mean: half-width / wall drift =
  // 10 / (0.17 sinh(1.35)) = 33 d_p, i.e. 0.13 rho g H; twice that bounds "far below".
  CHECK(m_end < 0.25 * rg * H);
  CHECK(s.min_sigma_zz >= 0.0);
}

TEST_CASE("smooth silo (eq. 2.8b, alpha = -1): the mean sigma_zz is hydrostatic") {
  const ClosureConfig cfg = example("smooth_silo");
  const Solution s = solve(cfg.problem);
  const double rg = cfg.problem.rho_g, H = cfg.problem.geometry.depth;
  double err = 0;
  for (Eigen::Index l = 0; l < s.levels(); ++l)
    err = std::max(err, std::fabs(s.mean_sigma_zz[l] - rg * s.z[l]) / (rg * H));
  const Eigen::VectorXd b = base_sigma_zz(s);
  std::printf(
      "smooth silo: max |mean - rho g z| / (rho g H) = %.2e, base sigma_zz from %.3f "
      "(axis) to %.3f (wall), hydrostatic %.3f\n",
      err, b[0], b[b.size() - 1], rg * H);
  // alpha = -1 makes the wall flux exactly zero, so the mean is rho g z to round-off.
  CHECK(err < 1e-12);
  CHECK(s.wall_load_right == 0.0);
  CHECK(b[b.size() - 1] > b[0]);  // the outward drift moves load towards the wall
}

TEST_CASE("peripheral silo (eq. 2.9): base sigma_zz is largest at the centre") {
  const ClosureConfig cfg = example("peripheral_silo");
  const Solution s = solve(cfg.problem);
  const Eigen::VectorXd b = base_sigma_zz(s);
  Eigen::Index peak = 0;
  b.maxCoeff(&peak);
  std::printf(
      "peripheral silo: centre %.4f, wall %.4f, max at cell %ld, rho g H = %.3f, wall "
      "load %.3f of weight, balance error %.2e\n",
      b[0], b[b.size() - 1], static_cast<long>(peak), cfg.problem.rho_g * 52.0,
      s.wall_load_right / s.weight, s.balance_error());
  CHECK(peak == 0);
  CHECK(b[0] > b[b.size() - 1]);
  CHECK(s.min_sigma_zz >= 0.0);
}

TEST_CASE("the expression form of eq. 2.7a gives the preset's solution") {
  const Solution a = solve(example("funnel_pile").problem);
  const Solution b = solve(example("funnel_pile_expression").problem);
  // Same arithmetic up to pow vs the parser's pow: differences are round-off.
  CHECK((a.sigma_zz - b.sigma_zz).cwiseAbs().maxCoeff() < 1e-12 * a.sigma_zz.maxCoeff());
}
