#pragma once
// Tridiagonal solves for the implicit depth step. The closure's matrices are M-matrices
// (positive diagonal, non-positive off-diagonals, column sums >= the cell measure > 0), so the
// Thomas algorithm needs no pivoting and is stable.
#include <Eigen/Core>

namespace forceline::closure {

// Solves lower[i] x[i-1] + diag[i] x[i] + upper[i] x[i+1] = rhs[i], i = 0..n-1 (lower[0] and
// upper[n-1] unused). scratch must have size n. x may alias rhs.
void solve_tridiagonal(const Eigen::VectorXd& lower, const Eigen::VectorXd& diag,
                       const Eigen::VectorXd& upper, const Eigen::VectorXd& rhs, Eigen::VectorXd& x,
                       Eigen::VectorXd& scratch);

// The cyclic system: lower[0] couples x[0] to x[n-1] and upper[n-1] couples x[n-1] to x[0]
// (periodic ends), by Sherman-Morrison on one Thomas solve of a modified system plus one more.
void solve_cyclic_tridiagonal(const Eigen::VectorXd& lower, const Eigen::VectorXd& diag,
                              const Eigen::VectorXd& upper, const Eigen::VectorXd& rhs,
                              Eigen::VectorXd& x);

}  // namespace forceline::closure
