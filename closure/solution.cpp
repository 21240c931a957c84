#include "closure/solution.hpp"

namespace forceline::closure {

Eigen::VectorXd Solution::sigma_xz_centres(Eigen::Index level) const {
  const Eigen::Index n = sigma_zz.cols();
  Eigen::VectorXd out(n);
  for (Eigen::Index j = 0; j < n; ++j) out[j] = 0.5 * (sigma_xz(level, j) + sigma_xz(level, j + 1));
  return out;
}

}  // namespace forceline::closure
