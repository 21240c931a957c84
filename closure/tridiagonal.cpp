#include "closure/tridiagonal.hpp"

#include <stdexcept>

namespace forceline::closure {

void solve_tridiagonal(const Eigen::VectorXd& lower, const Eigen::VectorXd& diag,
                       const Eigen::VectorXd& upper, const Eigen::VectorXd& rhs, Eigen::VectorXd& x,
                       Eigen::VectorXd& c) {
  const Eigen::Index n = diag.size();
  if (n == 0) return;
  double b = diag[0];
  if (b == 0) throw std::runtime_error("tridiagonal: zero pivot");
  c[0] = n > 1 ? upper[0] / b : 0.0;
  x[0] = rhs[0] / b;
  for (Eigen::Index i = 1; i < n; ++i) {
    b = diag[i] - lower[i] * c[i - 1];
    if (b == 0) throw std::runtime_error("tridiagonal: zero pivot");
    c[i] = i + 1 < n ? upper[i] / b : 0.0;
    x[i] = (rhs[i] - lower[i] * x[i - 1]) / b;
  }
  for (Eigen::Index i = n - 2; i >= 0; --i) x[i] -= c[i] * x[i + 1];
}

void solve_cyclic_tridiagonal(const Eigen::VectorXd& lower, const Eigen::VectorXd& diag,
                              const Eigen::VectorXd& upper, const Eigen::VectorXd& rhs,
                              Eigen::VectorXd& x) {
  const Eigen::Index n = diag.size();
  if (n < 3) throw std::invalid_argument("cyclic tridiagonal: need at least 3 unknowns");
  const double alpha = upper[n - 1];  // A(n-1, 0)
  const double beta = lower[0];       // A(0, n-1)
  const double gamma = -diag[0];
  Eigen::VectorXd d = diag;
  d[0] -= gamma;
  d[n - 1] -= alpha * beta / gamma;
  Eigen::VectorXd scratch(n), u = Eigen::VectorXd::Zero(n), z(n);
  solve_tridiagonal(lower, d, upper, rhs, x, scratch);
  u[0] = gamma;
  u[n - 1] = alpha;
  solve_tridiagonal(lower, d, upper, u, z, scratch);
  const double fact = (x[0] + beta * x[n - 1] / gamma) / (1.0 + z[0] + beta * z[n - 1] / gamma);
  x -= fact * z;
}

}  // namespace forceline::closure
